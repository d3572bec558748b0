"""The figure of a parameter fit: the measured records with the fitted model, and the
residuals, from the Dataset of :func:`shaftpad.io.fit_dataset.fit_dataset` (read from the
netCDF file of ``shaftpad fit -o``). Nothing here imports a solver or pyplot.
"""

from __future__ import annotations

import xarray as xr
from matplotlib.figure import Figure

from shaftpad.model.parameters import ParameterError
from shaftpad.plots.runs import COLUMN_WIDTH, FONT_SIZE, LABELS, OKABE_ITO
from shaftpad.plots.style import styled

__all__ = ["fit_figure"]

#: inches of height per measured variable: its record panel and its residual panel
_ROW_HEIGHT = (1.5, 0.8)


def _measured(ds: xr.Dataset) -> list[str]:
    names = [str(v) for v in ds.coords.get("variable", xr.DataArray([])).values]
    if not names or any(f"data_{n}" not in ds.variables for n in names):
        raise ParameterError("the Dataset is not the result of a fit: it needs 'variable' "
                             "and 'data_NAME' (written by shaftpad fit -o)")
    return names


@styled
def fit_figure(ds: xr.Dataset) -> Figure:
    """For each measured variable: the data (dots) with the fitted model (line; the run's
    own rows when stored, else the model at the data times), and below it the residuals
    model − data with the ±σ band of the stated noise level."""
    names = _measured(ds)
    ratios = [h for _ in names for h in _ROW_HEIGHT]
    fig = Figure(figsize=(COLUMN_WIDTH, sum(ratios)), layout="constrained")
    axes = fig.subplots(2 * len(names), 1, sharex=True, height_ratios=ratios)
    t = ds["data_time"].values
    for k, name in enumerate(names):
        top, bottom = axes[2 * k], axes[2 * k + 1]
        label = LABELS.get(name, name)
        top.plot(t, ds[f"data_{name}"].values, ".", ms=2, color=OKABE_ITO["sky_blue"],
                 label="data")
        if f"trajectory_{name}" in ds.variables:
            top.plot(ds["trajectory_time"].values, ds[f"trajectory_{name}"].values, "-",
                     lw=1, color=OKABE_ITO["vermillion"], label="fitted model")
        else:
            top.plot(t, ds[f"model_{name}"].values, "-", lw=1,
                     color=OKABE_ITO["vermillion"], label="fitted model")
        sigma = float(ds["sigma"].sel(variable=name))
        bottom.axhspan(-sigma, sigma, color="0.85", lw=0, label=r"$\pm\sigma$")
        bottom.plot(t, ds[f"residual_{name}"].values, ".", ms=2, color=OKABE_ITO["black"])
        bottom.axhline(0.0, lw=0.5, color="0.4")
        for ax, ylabel in ((top, label), (bottom, "model − data")):
            ax.set_ylabel(ylabel, fontsize=FONT_SIZE)
            ax.tick_params(labelsize=FONT_SIZE - 1)
            ax.grid(True, lw=0.4, alpha=0.5)
        if k == 0:
            top.legend(fontsize=FONT_SIZE - 1, framealpha=0.85, loc="best")
    axes[-1].set_xlabel(LABELS["tau"], fontsize=FONT_SIZE)
    free = ", ".join(f"{n} = {float(v):.4g}" for n, v in
                     zip(ds["parameter"].values, ds["estimate"].values, strict=True))
    fig.suptitle(f"fit: {free}", fontsize=FONT_SIZE)
    return fig
