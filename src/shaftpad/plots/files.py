"""Which figure a shaftpad file gets: the kind of file, told from its attributes and variables.

Every file kind shaftpad writes is drawn by ``shaftpad plot``: run results (``run``), sweep
tables (``kind = "sweep"``), branch, diagram and orbit files (``kind`` = ``"branch"``,
``"bifurcation"``, ``"orbit"``), and three kinds told by their variables: a stability map
(``case`` and ``sliding_stable`` on (m0, γ)), a fit (``estimate`` and ``data_time``) and a
comparison (``pressure_fv`` and ``pressure_kernel``, from ``shaftpad compare``).
:func:`compare_runs` splits a comparison file back into its two runs, so that the
comparison figure is the one ``compare`` draws.
"""

from __future__ import annotations

import xarray as xr

__all__ = ["compare_runs", "file_kind"]

#: a file kind → variables that only that kind holds
_SIGNATURES = {
    "stability_map": ("case", "sliding_stable"),
    "fit": ("estimate", "data_time"),
    "compare": ("pressure_fv", "pressure_kernel"),
}


def file_kind(ds: xr.Dataset) -> str:
    """``"sweep"``, ``"branch"``, ``"bifurcation"``, ``"orbit"``, ``"codim2"``,
    ``"stability_map"``,
    ``"fit"``, ``"compare"``, or ``"run"`` for everything else (a run result, or a file
    that :func:`shaftpad.plots.runs.check_result` then refuses by name)."""
    kind = ds.attrs.get("kind")
    if kind in ("sweep", "branch", "bifurcation", "orbit", "codim2"):
        return str(kind)
    for name, needed in _SIGNATURES.items():
        if all(v in ds.variables for v in needed):
            return name
    return "run"


def compare_runs(ds: xr.Dataset) -> tuple[xr.Dataset, xr.Dataset]:
    """The FV and kernel runs of a comparison file (variables ``<name>_fv``,
    ``<name>_kernel`` on the common grid; the event tables on ``event_fv``, ``event_kernel``)
    as two run Datasets with the plain variable names, ``method`` set to each."""
    runs = []
    for tag in ("fv", "kernel"):
        suffix = f"_{tag}"
        names = {v: v.removesuffix(suffix) for v in ds.data_vars if v.endswith(suffix)}
        run = ds[list(names)].rename(names)
        if f"event{suffix}" in run.dims:
            run = run.rename({f"event{suffix}": "event"})
        runs.append(run.assign_attrs(method=tag))
    return runs[0], runs[1]
