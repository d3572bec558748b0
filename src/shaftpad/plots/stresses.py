"""The stress field of the shaft from a result Dataset (:mod:`shaftpad.model.stresses`).

:func:`stress_figure` draws three panels: the von Mises stress σ_vM(r, τ) on a log time axis,
the profiles σ_r, σ_φ, σ_z and σ_vM over r at the time of the peak of σ_vM, and that peak
over time. Stresses are in units of the pressure scale P* = 2 E1 α1 T0 / (1 − 2ν) (eq. (14)).
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.colors import PowerNorm
from matplotlib.figure import Figure

from shaftpad.model.parameters import ParameterError
from shaftpad.plots.labels import LABELS, _require
from shaftpad.plots.panels import _legend, _log_time_window, _new_figure, _style
from shaftpad.plots.style import DOUBLE_WIDTH, FONT_SIZE, OKABE_ITO, styled

__all__ = ["STRESS_LABELS", "peak_row", "stress_figure"]

#: axis labels of the stress variables (units of P*)
STRESS_LABELS: dict[str, str] = {
    "sigma_r": r"$\sigma_r$",
    "sigma_phi": r"$\sigma_\varphi$",
    "sigma_z": r"$\sigma_z$",
    "von_mises": r"$\sigma_{vM}$",
}
_COLOURS = {"sigma_r": OKABE_ITO["blue"], "sigma_phi": OKABE_ITO["vermillion"],
            "sigma_z": OKABE_ITO["bluish_green"], "von_mises": OKABE_ITO["black"]}


def _require_stresses(ds: xr.Dataset, names: list[str]) -> None:
    """One line when a run result was made without its stresses, else :func:`_require`."""
    missing = [n for n in names if n not in ds.variables]
    if missing and "theta" in ds.variables:
        raise ParameterError(
            f"the result has no stress variable(s) {missing}: it was run without stresses "
            "(run --no-stresses, simulate(stresses=False)); run it again without that option")
    _require(ds, names)


def peak_row(ds: xr.Dataset) -> int:
    """The output row where the von Mises stress is largest over r and τ."""
    _require_stresses(ds, ["von_mises_max"])
    return int(np.nanargmax(ds["von_mises_max"].values))


@styled
def stress_figure(ds: xr.Dataset) -> Figure:
    """σ_vM(r, τ), the stress profiles at its peak and the peak over time, for one run."""
    _require_stresses(ds, [*STRESS_LABELS, "von_mises_max", "von_mises_max_r"])
    fig = _new_figure(DOUBLE_WIDTH, 2.4)
    ax_map, ax_prof, ax_peak = fig.subplots(1, 3, width_ratios=[1.3, 1.0, 1.0])
    vm = ds["von_mises"].transpose("tau", "r").values
    rows = _log_time_window(ds, vm)
    t, r = ds["tau"].values, ds["r"].values
    mesh = ax_map.pcolormesh(t[rows], r, vm[rows].T, shading="nearest", cmap="magma",
                             rasterized=True, norm=PowerNorm(0.5, vmin=0.0,
                                                             vmax=max(float(np.nanmax(vm)),
                                                                      1e-12)))
    ax_map.set_xscale("log")
    cbar = fig.colorbar(mesh, ax=ax_map, pad=0.01)
    cbar.set_label(STRESS_LABELS["von_mises"] + r" / $P^*$", fontsize=FONT_SIZE)
    cbar.ax.tick_params(labelsize=FONT_SIZE - 1)
    _style(ax_map, LABELS["r"], LABELS["tau"])
    ax_map.grid(False)
    i = peak_row(ds)
    t_peak, r_peak = float(t[i]), float(ds["von_mises_max_r"].values[i])
    ax_map.plot([t_peak], [r_peak], marker="x", color=OKABE_ITO["sky_blue"], ms=6)
    for name, label in STRESS_LABELS.items():
        ax_prof.plot(r, ds[name].values[i], color=_COLOURS[name], lw=1.2, label=label)
    ax_prof.plot([r_peak], [float(ds["von_mises_max"].values[i])], marker="o", ms=3,
                 color=_COLOURS["von_mises"], ls="none")
    _style(ax_prof, r"stress / $P^*$", xlabel=LABELS["r"])
    ax_prof.set_title(rf"$\tau$ = {t_peak:.3g}", fontsize=FONT_SIZE)
    _legend(ax_prof, ncols=2)
    ax_peak.plot(t[rows], ds["von_mises_max"].values[rows], color=_COLOURS["von_mises"], lw=1.2)
    ax_peak.set_xscale("log")
    _style(ax_peak, r"$\max_r\,\sigma_{vM}$ / $P^*$", LABELS["tau"])
    return fig
