"""The bifurcation diagram of a branch table (:func:`shaftpad.analysis.continuation.
branch_dataset`): the period and the pressure range along the branch, stable solid, unstable
dashed, special points marked by type."""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

__all__ = ["branch_figure"]

#: marker of each special-point type of the branch's ``special`` flags
_MARKERS = {"fold": "s", "period_doubling": "D", "neimark_sacker": "^", "stick_change": "o"}


def _stability_segments(ax, x: np.ndarray, y: np.ndarray, stable: np.ndarray, **kw) -> None:
    """Draw y(x) solid where stable, dashed where not (segments share their end points)."""
    for k in range(x.size - 1):
        ax.plot(x[k:k + 2], y[k:k + 2], "-" if stable[k] and stable[k + 1] else "--", **kw)


def branch_figure(ds: xr.Dataset) -> Figure:
    """Two panels over the branch's parameter: the period, and min/max of the pressure."""
    name = str(ds.attrs["parameter"])
    x, stable = ds[name].values, ds.stable.values.astype(bool)
    meanings = str(ds.special.attrs["flag_meanings"]).split()
    fig = Figure(figsize=(7.0, 6.0), layout="constrained")
    ax_t, ax_p = fig.subplots(2, 1, sharex=True)
    _stability_segments(ax_t, x, ds.period.values, stable, color="C0")
    _stability_segments(ax_p, x, ds.p_max.values, stable, color="C1")
    _stability_segments(ax_p, x, ds.p_min.values, stable, color="C2")
    for flag in np.unique(ds.special.values):
        kind = meanings[int(flag)]
        if kind == "none":
            continue
        at = ds.special.values == flag
        for ax, var in ((ax_t, "period"), (ax_p, "p_max")):
            ax.plot(x[at], ds[var].values[at], _MARKERS.get(kind, "x"), color="k", mfc="none",
                    ms=8, label=kind.replace("_", " "))
    ax_t.set_ylabel("period τ_p")
    ax_p.set_ylabel("pressure p: max (C1), min (C2)")
    ax_p.set_xlabel(f"parameter {name}")
    ax_t.set_title("periodic orbits: stable solid, unstable dashed")
    if ax_t.get_legend_handles_labels()[0]:
        ax_t.legend()
    return fig
