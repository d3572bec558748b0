"""The paper's Figs. 2–4 from the four paper cases' results.

Each figure has the paper's two panels, (a) acceleration (m0 = 0.5, φ̇1(0) = 0) and
(b) braking (m0 = 0, φ̇1(0) = 4), with curve 1 for k_z = 0.01 and curve 2 for k_z = 0.1:

- ``fig2``: ω1 = φ̇1 (dashed) and ω2 = φ̇2 (solid) against τ, eqs. (15)–(16), with the
  stick intervals as numbered horizontal bars ("horizontal intervals 1 and 2");
- ``fig3``: the contact pressure p(τ), eq. (13);
- ``fig4``: the wear u_z(τ), eq. (14).

The inputs are the netCDF files ``make run`` writes (``output/acceleration.nc``,
``acceleration_wear.nc``, ``braking.nc``, ``braking_wear.nc``); the figures are drawn by
:mod:`shaftpad.plots.runs` from those Datasets only.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path

import xarray as xr
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from shaftpad.io.dataset import upgrade_time_coordinate
from shaftpad.plots.runs import (
    COLUMN_WIDTH,
    FONT_SIZE,
    check_result,
    plot_pressure,
    plot_velocities,
    plot_wear,
    run_labels,
    save_figure,
)
from shaftpad.plots.style import styled

__all__ = ["PAPER_CASES", "PAPER_FIGURES", "load_paper_results", "paper_figures",
           "write_paper_figures"]

#: panel → the result files of its two curves (k_z = 0.01, k_z = 0.1)
PAPER_CASES: dict[str, tuple[str, str]] = {
    "acceleration": ("acceleration.nc", "acceleration_wear.nc"),
    "braking": ("braking.nc", "braking_wear.nc"),
}

_Panel = Callable[[Axes, Sequence[xr.Dataset], Sequence[str] | None], None]

#: figure name → (panel function, caption after the paper's)
PAPER_FIGURES: dict[str, tuple[_Panel, str]] = {
    "fig2": (plot_velocities, "Fig. 2: angular speeds of the pad $\\dot{\\varphi}_2$ (solid)\n"
                              "and the shaft $\\dot{\\varphi}_1$ (dashed)"),
    "fig3": (plot_pressure, "Fig. 3: contact pressure $p$"),
    "fig4": (plot_wear, "Fig. 4: wear $u_z$"),
}

_PANEL_TITLES = {
    "acceleration": r"(a) acceleration",
    "braking": r"(b) braking",
}


def load_paper_results(folder: str | os.PathLike[str]) -> dict[str, list[xr.Dataset]]:
    """The four paper results in ``folder``, as {"acceleration": [...], "braking": [...]}.

    Each list is ordered by k_z (curve 1 the smaller). A missing file raises
    FileNotFoundError naming it and the command that writes it (``make run``).
    """
    folder = Path(folder)
    results: dict[str, list[xr.Dataset]] = {}
    for panel, names in PAPER_CASES.items():
        runs = []
        for name in names:
            path = folder / name
            if not path.is_file():
                raise FileNotFoundError(
                    2, f"paper result missing (write it with `make run` or `shaftpad run "
                       f"cases/{Path(name).stem}.toml -o {path}`)", str(path))
            runs.append(check_result(upgrade_time_coordinate(xr.load_dataset(path)), f"'{path}'"))
        results[panel] = sorted(runs, key=lambda ds: float(ds.attrs.get("k_z", 0.0)))
    return results


@styled
def paper_figures(acceleration: Sequence[xr.Dataset],
                  braking: Sequence[xr.Dataset]) -> dict[str, Figure]:
    """Figs. 2–4 as {"fig2": Figure, "fig3": ..., "fig4": ...}.

    Each Figure has two Axes, (a) ``acceleration`` above (b) ``braking``; within a panel
    the runs are curves 1, 2, ... in the order given, labelled by the parameters that
    differ between them (k_z for the paper's cases).
    """
    panels = {"acceleration": list(acceleration), "braking": list(braking)}
    figures: dict[str, Figure] = {}
    for fig_name, (draw, caption) in PAPER_FIGURES.items():
        fig = Figure(figsize=(COLUMN_WIDTH, 6.0), layout="constrained")
        axes = fig.subplots(2, 1)
        for ax, (panel, runs) in zip(axes, panels.items(), strict=True):
            draw(ax, runs, run_labels(runs))
            d = runs[0]
            ax.set_title(
                f"{_PANEL_TITLES[panel]}:  $m_0$ = {float(d.attrs.get('m0', float('nan'))):g},"
                rf"  $\dot{{\varphi}}_1(0)$ = {float(d.attrs.get('omega1_0', float('nan'))):g}",
                fontsize=FONT_SIZE, loc="left")
        fig.suptitle(caption, fontsize=FONT_SIZE)
        figures[fig_name] = fig
    return figures


def write_paper_figures(folder: str | os.PathLike[str],
                        out_dir: str | os.PathLike[str] | None = None,
                        fmt: str = "png", dpi: int = 150) -> list[Path]:
    """Draw Figs. 2–4 from the results in ``folder``; write ``fig2.<fmt>`` … into ``out_dir``.

    ``out_dir`` defaults to ``folder``; files are written atomically. Returns the paths.
    """
    out = Path(out_dir) if out_dir is not None else Path(folder)
    results = load_paper_results(folder)
    figures = paper_figures(results["acceleration"], results["braking"])
    return [save_figure(fig, out / f"{name}.{fmt}", dpi=dpi) for name, fig in figures.items()]
