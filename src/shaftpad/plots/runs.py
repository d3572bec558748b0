"""Figures from result Datasets only: the paper's Figs. 2–4 kinds, θ(r, τ), phase portraits.

Every public ``*_figure`` function takes one or more result Datasets (the schema of
:mod:`shaftpad.io.dataset`) and returns a new :class:`matplotlib.figure.Figure`; nothing here
touches pyplot's global state or imports a solver, so the functions work headless (Agg),
in a notebook (``display(fig)``) and from the CLI (``shaftpad plot``). The ``plot_*``
functions draw one panel on a given Axes and are the building blocks of the figures and of
:mod:`shaftpad.plots.paper`. The labels and the SI view live in :mod:`shaftpad.plots.labels`,
the look in :mod:`shaftpad.plots.style`, the figure files in :mod:`shaftpad.plots.output`,
the panels in :mod:`shaftpad.plots.panels` and the comparison in
:mod:`shaftpad.plots.compare`; every name is also importable from here and from
:mod:`shaftpad.plots`.

Quantities and symbols (paper, Section 2): τ time, ω1 = φ̇1 shaft speed and ω2 = φ̇2 pad
speed (15)–(16), w = φ̇1 − φ̇2 slip velocity, p contact pressure (13), u_z wear (14),
θ(r, τ) shaft temperature (9) with θ(1, τ) its surface value (11), λ = F(w) p the friction
force with the law (22); in stick |λ| ≤ F0 p. The result of an SI case can be drawn in its
dimensional variables (:func:`si_view`, ``units="si"``): t, ω, V_w, P, U_z, M_t, R and the
temperature T in K.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from shaftpad.io.dataset import mode_intervals
from shaftpad.model.parameters import ParameterError
from shaftpad.plots.compare import COMPARED, compare_figure
from shaftpad.plots.labels import (
    LABELS,
    PARAMETER_SYMBOLS,
    SI_LABELS,
    SI_PARAMETERS,
    UNITS,
    _baseline,
    _labels,
    _require,
    check_result,
    contact_loss_times,
    is_si,
    run_labels,
    si_view,
)
from shaftpad.plots.output import DPI_RANGE, FIGURE_FORMATS, check_dpi, figure_format, save_figure
from shaftpad.plots.panels import (
    _as_list,
    _new_figure,
    _one_panel_figure,
    _plot_friction,
    _plot_mode_band,
    _plot_phase,
    _plot_slip,
    _plot_temperature_map,
    _style,
    _title,
    plot_pressure,
    plot_velocities,
    plot_wear,
    stick_strip,
)
from shaftpad.plots.style import (
    BOUND_COLOUR,
    COLUMN_WIDTH,
    DOUBLE_WIDTH,
    FONT_SIZE,
    MODE_COLOURS,
    OKABE_ITO,
    RUN_COLOURS,
    styled,
)

__all__ = [
    "BOUND_COLOUR",
    "RUN_COLOURS",
    "COLUMN_WIDTH",
    "DPI_RANGE",
    "FONT_SIZE",
    "KINDS",
    "LABELS",
    "OKABE_ITO",
    "SI_LABELS",
    "SI_PARAMETERS",
    "UNITS",
    "PARAMETER_SYMBOLS",
    "MODE_COLOURS",
    "FIGURE_FORMATS",
    "COMPARED",
    "check_dpi",
    "check_result",
    "figure_format",
    "compare_figure",
    "contact_loss_times",
    "figure_for_kind",
    "friction_figure",
    "mode_intervals",
    "overview_figure",
    "phase_figure",
    "plot_pressure",
    "plot_velocities",
    "plot_wear",
    "pressure_figure",
    "run_labels",
    "is_si",
    "save_figure",
    "si_view",
    "stick_strip",
    "temperature_figure",
    "velocities_figure",
    "wear_figure",
]



#: kinds drawn by :func:`figure_for_kind`; "compare" takes exactly two runs
KINDS = ("velocities", "pressure", "wear", "temperature", "friction", "phase", "overview",
         "compare")

#: kinds that draw a single run
SINGLE_RUN_KINDS = ("temperature", "friction", "overview")



@styled
def velocities_figure(datasets: xr.Dataset | Sequence[xr.Dataset],
                      labels: Sequence[str] | None = None) -> Figure:
    """Like Fig. 2: ω1 (dashed) and ω2 (solid) against τ, one colour per run."""
    return _one_panel_figure(plot_velocities, datasets, labels, "angular speeds")


@styled
def pressure_figure(datasets: xr.Dataset | Sequence[xr.Dataset],
                    labels: Sequence[str] | None = None) -> Figure:
    """Like Fig. 3: the contact pressure p(τ), one colour per run."""
    return _one_panel_figure(plot_pressure, datasets, labels, "contact pressure")


@styled
def wear_figure(datasets: xr.Dataset | Sequence[xr.Dataset],
                labels: Sequence[str] | None = None) -> Figure:
    """Like Fig. 4: the wear u_z(τ), one colour per run."""
    return _one_panel_figure(plot_wear, datasets, labels, "wear")


@styled
def temperature_figure(ds: xr.Dataset) -> Figure:
    """θ(r, τ) of eq. (9) as a heat map (r up, log τ across) with θ(1, τ) of (11) below.

    Axes: [heat map, surface temperature, colour bar].
    """
    ds = check_result(ds)
    fig = _new_figure(COLUMN_WIDTH, 3.6)
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=[2.0, 1.0])
    rows = _plot_temperature_map(top, ds, fig)
    _require(ds, ["theta_surface"])
    bottom.plot(ds["tau"].values[rows], ds["theta_surface"].values[rows],
                color=OKABE_ITO["vermillion"], lw=1.1, label=_labels(ds)["theta_surface"])
    base = _baseline(ds)
    bottom.set_ylim(bottom=min(base, float(np.nanmin(ds["theta_surface"].values[rows],
                                                     initial=base))))
    _style(bottom, _labels(ds)["theta_surface"], xlabel=_labels(ds)["tau"] + " (log scale)")
    _title(fig, [ds], "shaft temperature")
    return fig


@styled
def friction_figure(ds: xr.Dataset) -> Figure:
    """The friction force λ = F(w) p of (15)–(16), (22) with the stick bound ±F0 p, and modes.

    Axes: [friction force, mode band].
    """
    ds = check_result(ds)
    fig = _new_figure(COLUMN_WIDTH, 3.2)
    top, band = fig.subplots(2, 1, sharex=True, height_ratios=[5.0, 0.45])
    _plot_friction(top, ds)
    top.set_xlabel("")
    _plot_mode_band(band, ds)
    _title(fig, [ds], "friction force")
    return fig


@styled
def phase_figure(datasets: xr.Dataset | Sequence[xr.Dataset],
                 labels: Sequence[str] | None = None) -> Figure:
    """The pad's phase portrait (φ2, ω2) and the slip velocity w = φ̇1 − φ̇2 against τ."""
    datasets = _as_list(datasets)
    labels = list(labels) if labels is not None else run_labels(datasets)
    fig = _new_figure(COLUMN_WIDTH, 5.0)
    top, bottom = fig.subplots(2, 1)
    _plot_phase(top, datasets, labels)
    _plot_slip(bottom, datasets, labels)
    _title(fig, datasets, "pad phase portrait and slip velocity")
    return fig


@styled
def overview_figure(ds: xr.Dataset) -> Figure:
    """One page for one run: speeds, pressure, wear, friction, phase portrait and θ(r, τ).

    Axes: 6 panels, then the mode band and the temperature colour bar (8 in all); the
    temperature map has its own log time axis (see :func:`temperature_figure`).
    """
    ds = check_result(ds)
    fig = _new_figure(DOUBLE_WIDTH, 9.0)
    grid = fig.add_gridspec(5, 2, height_ratios=[1, 1, 1, 0.12, 1.1])
    label = run_labels([ds])
    ax_v = fig.add_subplot(grid[0, 0])
    plot_velocities(ax_v, [ds], label)
    ax_p = fig.add_subplot(grid[0, 1], sharex=ax_v)
    plot_pressure(ax_p, [ds], label)
    ax_w = fig.add_subplot(grid[1, 0], sharex=ax_v)
    plot_wear(ax_w, [ds], label)
    ax_ph = fig.add_subplot(grid[1, 1])
    _plot_phase(ax_ph, [ds], label)
    ax_f = fig.add_subplot(grid[2, :], sharex=ax_v)
    _plot_friction(ax_f, ds)
    ax_f.set_xlabel("")
    ax_band = fig.add_subplot(grid[3, :], sharex=ax_v)
    _plot_mode_band(ax_band, ds)
    ax_band.get_legend().set_bbox_to_anchor((0.5, 1.0))
    ax_band.get_legend().set_loc("lower center")
    ax_t = fig.add_subplot(grid[4, :])
    _plot_temperature_map(ax_t, ds, fig)
    ax_t.set_xlabel(_labels(ds)["tau"] + " (log scale)", fontsize=FONT_SIZE)
    _title(fig, [ds], f"overview, {label[0]}, method {ds.attrs.get('method', '?')}")
    return fig


def figure_for_kind(kind: str, datasets: Sequence[xr.Dataset],
                    units: str = "dimensionless") -> Figure:
    """The figure of ``kind`` (one of :data:`KINDS`) for the given runs, drawn in ``units``
    (one of :data:`UNITS`: "si" draws the :func:`si_view` of each run)."""
    if kind not in KINDS:
        raise ParameterError(f"unknown plot kind '{kind}': choose one of {', '.join(KINDS)}")
    if units not in UNITS:
        raise ParameterError(f"units = {units!r} is not allowed: must be one of {UNITS}")
    datasets = _as_list(datasets)
    if units == "si":
        datasets = [si_view(ds) for ds in datasets]
    if kind == "compare":
        if len(datasets) != 2:
            raise ParameterError(
                f"kind 'compare' needs exactly two results (FV then kernel), got {len(datasets)}"
            )
        return compare_figure(datasets[0], datasets[1])
    if kind in SINGLE_RUN_KINDS:
        if len(datasets) != 1:
            raise ParameterError(
                f"kind '{kind}' draws one run, got {len(datasets)} results: give one file"
            )
        return {"temperature": temperature_figure, "friction": friction_figure,
                "overview": overview_figure}[kind](datasets[0])
    return {"velocities": velocities_figure, "pressure": pressure_figure,
            "wear": wear_figure, "phase": phase_figure}[kind](datasets)


