"""The figure of a stability map
(:func:`shaftpad.analysis.stability.stability_map.compute_map`): the paper's cases of
(24)–(25) as colours, hatched where no state is stable by (26)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import xarray as xr

from shaftpad.io.files import atomic_write
from shaftpad.plots.runs import OKABE_ITO
from shaftpad.plots.style import styled

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["map_figure", "stability_map_figure"]

#: one colour per case 0–4 of the map's ``case`` flags
#: the cases' colours: grey and four of the Okabe–Ito palette, told apart with any colour vision
_CASE_COLOURS = ["#d9d9d9", OKABE_ITO["sky_blue"], OKABE_ITO["orange"],
                 OKABE_ITO["bluish_green"], OKABE_ITO["reddish_purple"]]
_CASE_LABELS = ["0: no stationary state", "1: one sliding, F'>0", "2: three states",
                "3: stick only", "4: one sliding, F'<0"]


@styled
def map_figure(ds: xr.Dataset, path: str | Path) -> Path:
    """Draw the map (:func:`stability_map_figure`) and save it atomically as PNG."""
    path = Path(path)
    fig = stability_map_figure(ds)
    path.parent.mkdir(parents=True, exist_ok=True)
    return atomic_write(path, lambda tmp: fig.savefig(tmp, format="png"))


@styled
def stability_map_figure(ds: xr.Dataset) -> Figure:
    """The map: cases as colours, hatched where stick–slip is expected, check runs as
    markers (○ agrees, × disagrees)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.figure import Figure
    fig = Figure(figsize=(8.5, 5.0), dpi=120, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    cmap = ListedColormap(_CASE_COLOURS)
    norm = BoundaryNorm([-0.5, 0.5, 1.5, 2.5, 3.5, 4.5], cmap.N)
    g, m = ds.gamma.values, ds.m0.values
    mesh = ax.pcolormesh(g, m, ds.case.values, cmap=cmap, norm=norm, shading="nearest")
    cbar = fig.colorbar(mesh, ax=ax, ticks=[0, 1, 2, 3, 4])
    cbar.ax.set_yticklabels(_CASE_LABELS)
    if ds.stick_slip_expected.values.any() and min(g.size, m.size) > 1:
        ax.contourf(g, m, ds.stick_slip_expected.values, levels=[0.5, 1.5], colors="none",
                    hatches=["//"])
        ax.contour(g, m, ds.stick_slip_expected.values, levels=[0.5], colors="k",
                   linewidths=1.0)
    if "check" in ds.dims:
        from matplotlib.lines import Line2D

        for gm, mm, ok in zip(ds.check_gamma.values, ds.check_m0.values,
                              ds.check_agrees.values, strict=True):
            ax.plot(gm, mm, "o" if ok else "x", color="k", mfc="none", ms=8)
        keys = [Line2D([], [], marker="o", ls="none", color="k", mfc="none",
                       label="run from rest agrees with the map"),
                Line2D([], [], marker="x", ls="none", color="k",
                       label="run from rest disagrees")]
        ax.legend(handles=keys, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncols=2,
                  frameon=False)
    ax.set_xlabel("thermomechanical parameter γ")
    ax.set_ylabel("applied moment m0")
    ax.set_title(f"stationary states and stability, Bi = {ds.attrs['Bi']:g} "
                 "(hatched: no stable state)")
    return fig
