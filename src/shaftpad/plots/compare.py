"""The comparison figure of the two methods: the finite-volume run and the Green's-function
(kernel) run of one case overlaid, with their difference (``shaftpad compare``,
``shaftpad plot FV.nc KERNEL.nc --kind compare``)."""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from shaftpad.plots.labels import _labels, _require
from shaftpad.plots.panels import _legend, _new_figure, _style, _title
from shaftpad.plots.style import DOUBLE_WIDTH, FONT_SIZE, RUN_COLOURS, styled

__all__ = ["COMPARED", "compare_figure"]

#: quantities overlaid by :func:`compare_figure`
COMPARED = ("pressure", "omega1", "omega2", "wear", "theta_surface")


@styled
def compare_figure(fv: xr.Dataset, kernel: xr.Dataset) -> Figure:
    """FV against kernel: p, ω1, ω2, u_z and θ(1, τ) overlaid, and their difference.

    Left column: both methods against τ (FV solid, kernel dashed). Right column: kernel − FV
    on a common time grid, the FV output times inside the overlap of both runs, with the
    kernel result interpolated linearly onto them (all five quantities are continuous in τ;
    only their slopes jump at mode switches). Axes: 5 rows × 2 columns.
    """
    for ds in (fv, kernel):
        _require(ds, COMPARED)
    name_a = str(fv.attrs.get("method", "fv"))
    name_b = str(kernel.attrs.get("method", "kernel"))
    if name_b == name_a:
        name_a, name_b = f"{name_a} (1st)", f"{name_b} (2nd)"
    ta, tb = fv["tau"].values, kernel["tau"].values
    lo, hi = max(ta[0], tb[0]), min(ta[-1], tb[-1])
    common = ta[(ta >= lo) & (ta <= hi)]
    fig = _new_figure(DOUBLE_WIDTH, 8.5)
    axes = fig.subplots(len(COMPARED), 2, sharex=True, squeeze=False)
    colour_a, colour_b = RUN_COLOURS[:2]
    labels = _labels(fv)
    for row, name in enumerate(COMPARED):
        left, right = axes[row]
        left.plot(ta, fv[name].values, color=colour_a, lw=1.2, label=name_a)
        left.plot(tb, kernel[name].values, color=colour_b, ls="--", lw=1.2, label=name_b)
        last = row == len(COMPARED) - 1
        _style(left, labels[name], xlabel=labels["tau"] if last else None)
        _legend(left)
        diff = np.interp(common, tb, kernel[name].values) - fv[name].values[
            (ta >= lo) & (ta <= hi)]
        right.plot(common, diff, color="k", lw=0.9, label=f"{name_b} − {name_a}")
        right.axhline(0.0, color="0.5", lw=0.6)
        worst = float(np.max(np.abs(diff))) if diff.size else float("nan")
        right.set_title(f"max |difference| = {worst:.3g}", fontsize=FONT_SIZE)
        _style(right, "Δ" + labels[name], xlabel=labels["tau"] if last else None)
        _legend(right)
    _title(fig, [fv], f"{name_a} against {name_b}")
    return fig
