"""Figures from result Datasets only: the paper's Figs. 2–4 kinds, θ(r, τ), phase portraits.

Every public ``*_figure`` function takes one or more result Datasets (the schema of
:mod:`shaftpad.io.dataset`) and returns a new :class:`matplotlib.figure.Figure`; nothing here
touches pyplot's global state or imports a solver, so the functions work headless (Agg),
in a notebook (``display(fig)``) and from the CLI (``shaftpad plot``). The ``plot_*``
functions draw one panel on a given Axes and are the building blocks of the figures and of
:mod:`shaftpad.plots.paper`. The labels and the SI view live in :mod:`shaftpad.plots.labels`,
the look in :mod:`shaftpad.plots.style`, the figure files in :mod:`shaftpad.plots.output`;
every name is also importable from here and from :mod:`shaftpad.plots`.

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
from matplotlib.axes import Axes
from matplotlib.colors import PowerNorm
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle

from shaftpad.io.dataset import mode_intervals
from shaftpad.model.modes import Mode
from shaftpad.model.parameters import ParameterError
from shaftpad.plots.labels import (
    LABELS,
    PARAMETER_SYMBOLS,
    SI_LABELS,
    SI_PARAMETERS,
    UNITS,
    _baseline,
    _labels,
    _parameter_text,
    _require,
    check_result,
    contact_loss_times,
    is_si,
    run_labels,
    si_view,
)
from shaftpad.plots.output import DPI_RANGE, FIGURE_FORMATS, check_dpi, figure_format, save_figure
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

#: quantities overlaid by :func:`compare_figure`
COMPARED = ("pressure", "omega1", "omega2", "wear", "theta_surface")


_STRIP_ROW = 0.07  # height of one stick-bar row above a panel, as a fraction of the panel
_LEGEND_ROW = 0.075  # the height of one legend row, as a fraction of a single-column panel
#: wear curves whose final values differ by more than this factor get a log axis
_LOG_WEAR_RATIO = 5.0
#: the log axis of wear spans this many decades below the largest value
_LOG_WEAR_DECADES = 3.0


# --- helpers on Datasets ------------------------------------------------------------------




# --- panel builders -----------------------------------------------------------------------


def _new_figure(width: float, height: float) -> Figure:
    return Figure(figsize=(width, height), layout="constrained")


def _style(ax: Axes, ylabel: str, xlabel: str | None) -> None:
    if xlabel:
        ax.set_xlabel(xlabel, fontsize=FONT_SIZE)
    ax.set_ylabel(ylabel, fontsize=FONT_SIZE)
    ax.tick_params(labelsize=FONT_SIZE - 1)
    ax.grid(True, lw=0.4, alpha=0.5)


def _legend(ax: Axes, handles=None, texts=None, **kwargs) -> None:
    args = () if handles is None else (handles, texts)
    ax.legend(*args, fontsize=FONT_SIZE - 1, framealpha=0.85, **{"loc": "best", **kwargs})


def _headroom(ax: Axes, rows: int) -> None:
    """Raise the top of a linear y axis by about one legend row's height per ``rows``, so
    that the legend finds a place above the curves at single-column size."""
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, hi + _LEGEND_ROW * rows * (hi - lo))


def stick_strip(ax: Axes) -> Axes | None:
    """The strip of stick bars above ``ax`` (drawn by the panel functions), if any."""
    return next((c for c in ax.child_axes if c.get_gid() == "stick-strip"), None)


def _stick_bars(ax: Axes, datasets: Sequence[xr.Dataset], colours: Sequence[str],
                numbers: bool = True) -> None:
    """Stick intervals as horizontal bars in a strip above ``ax``, one row per run.

    Like the paper's "horizontal intervals 1 and 2" of Fig. 2; each row is labelled with
    its curve number when ``numbers``. A strip of its own keeps the bars off the data and
    leaves the panel's y axis to the data (p starts at 0).
    """
    spans = [[(a, b - a) for a, b, m in mode_intervals(ds) if m is Mode.STICK]
             for ds in datasets]
    if not any(spans):
        return
    rows = len(datasets)
    strip = ax.inset_axes((0.0, 1.02, 1.0, _STRIP_ROW * rows), sharex=ax)
    strip.set_gid("stick-strip")
    for k, (row, colour) in enumerate(zip(spans, colours, strict=True)):
        y = rows - 1 - k  # curve 1 on top
        for start, width in row:
            strip.add_patch(Rectangle((start, y + 0.15), width, 0.7, facecolor=colour,
                                      edgecolor="none", gid="stick-bar"))
    strip.set_ylim(0, rows)
    strip.set_yticks([rows - 0.5 - k for k in range(rows)],
                     [str(k + 1) if numbers else "" for k in range(rows)])
    for label, colour in zip(strip.get_yticklabels(), colours, strict=True):
        label.set_color(colour)
    strip.tick_params(labelsize=FONT_SIZE - 1, length=0, labelbottom=False, bottom=False)
    strip.set_ylabel("stick", fontsize=FONT_SIZE - 1, rotation=0, ha="right", va="center",
                     labelpad=8)
    for side in ("top", "right"):
        strip.spines[side].set_visible(False)


def _contact_loss(ax: Axes, datasets: Sequence[xr.Dataset],
                  colours: Sequence[str]) -> list[tuple[Line2D, str]]:
    """Vertical dotted lines at the switches into separation; their legend entries.

    The times go into the legend (whose placement avoids the curves), not onto the data.
    """
    entries = []
    for ds, colour in zip(datasets, colours, strict=True):
        symbol, unit = _labels(ds)["t"], _labels(ds)["t_unit"]
        for tc in contact_loss_times(ds):
            line = ax.axvline(tc, color=colour, ls=":", lw=1.2, gid="contact-loss")
            when = f"{tc:.4g}" if unit else f"{tc:.1f}"
            entries.append((line, f"contact lost, {symbol[:-1]}_c$ = {when}{unit}"))
    return entries


def _colours(n: int) -> list[str]:
    return [RUN_COLOURS[k % len(RUN_COLOURS)] for k in range(n)]


def _stick_key() -> Patch:
    return Patch(color="0.4", label="stick (bars above)")


def plot_velocities(ax: Axes, datasets: Sequence[xr.Dataset],
                    labels: Sequence[str] | None = None) -> None:
    """Fig. 2: ω1 = φ̇1 (dashed) and ω2 = φ̇2 (solid) against τ, eqs. (15)–(16).

    One colour per run; stick intervals as bars above the panel, contact loss as dotted
    verticals.
    """
    labels = list(labels) if labels is not None else run_labels(datasets)
    colours = _colours(len(datasets))
    for k, (ds, label, c) in enumerate(zip(datasets, labels, colours, strict=True)):
        _require(ds, ["omega1", "omega2"])
        ax.plot(ds["tau"], ds["omega2"], color=c, ls="-", lw=1.2,
                label=f"{k + 1}: {label}")
        ax.plot(ds["tau"], ds["omega1"], color=c, ls="--", lw=1.2)
    labels_of = _labels(datasets[0])
    _style(ax, labels_of["omega"], labels_of["tau"])
    _stick_bars(ax, datasets, colours)
    loss = _contact_loss(ax, datasets, colours)
    handles, texts = ax.get_legend_handles_labels()
    key = [Line2D([], [], color="k", ls="--", lw=1.2), Line2D([], [], color="k", lw=1.2)]
    key_text = [r"$\omega_1$ (shaft)", r"$\omega_2$ (pad)"]
    if stick_strip(ax) is not None:
        key.append(_stick_key())
        key_text.append(_stick_key().get_label())
    handles, texts = handles + key + [h for h, _ in loss], texts + key_text + [t for _, t in loss]
    # one column in the corner away from the speeds' peak: two columns span the panel
    # and cover a slip start's spike
    _headroom(ax, len(handles))
    _legend(ax, handles, texts, loc=_clear_corner(datasets, ("omega1", "omega2")))


def _clear_corner(datasets: Sequence[xr.Dataset], names: Sequence[str]) -> str:
    """``"upper right"`` when the curves peak in the left half of the time axis (a slip
    start's spike), else ``"upper left"``: the legend goes where the curves stay low."""
    t_peak, peak = 0.0, -np.inf
    lo = min(float(ds["tau"].values[0]) for ds in datasets)
    hi = max(float(ds["tau"].values[-1]) for ds in datasets)
    for ds in datasets:
        for name in names:
            values = ds[name].values
            if values.size and np.nanmax(values) > peak:
                peak, t_peak = float(np.nanmax(values)), float(ds["tau"].values[
                    int(np.nanargmax(values))])
    return "upper right" if t_peak < 0.5 * (lo + hi) else "upper left"


def _plot_series(ax: Axes, datasets: Sequence[xr.Dataset], name: str,
                 labels: Sequence[str] | None) -> None:
    labels = list(labels) if labels is not None else run_labels(datasets)
    colours = _colours(len(datasets))
    for k, (ds, label, c) in enumerate(zip(datasets, labels, colours, strict=True)):
        _require(ds, [name])
        ax.plot(ds["tau"], ds[name], color=c, lw=1.2, label=f"{k + 1}: {label}")
    _style(ax, _labels(datasets[0])[name], _labels(datasets[0])["tau"])
    _stick_bars(ax, datasets, colours)
    loss = _contact_loss(ax, datasets, colours)
    handles, texts = ax.get_legend_handles_labels()
    if stick_strip(ax) is not None:
        handles.append(_stick_key())
        texts.append(_stick_key().get_label())
    _legend(ax, handles + [h for h, _ in loss], texts + [t for _, t in loss])


def plot_pressure(ax: Axes, datasets: Sequence[xr.Dataset],
                  labels: Sequence[str] | None = None) -> None:
    """Fig. 3: the contact pressure p(τ) of eq. (13), one curve per run; p ≥ 0, so the
    axis starts at 0."""
    _plot_series(ax, datasets, "pressure", labels)
    ax.set_ylim(bottom=0.0)
    _headroom(ax, len(ax.get_legend().get_texts()))


def plot_wear(ax: Axes, datasets: Sequence[xr.Dataset],
              labels: Sequence[str] | None = None) -> None:
    """Fig. 4: the wear u_z(τ) of eq. (14), one curve per run (flat in stick).

    When the runs' final wear differs by more than :data:`_LOG_WEAR_RATIO` (k_z = 0.01
    against 0.1), the axis is logarithmic so that the small curve is not flattened.
    """
    _plot_series(ax, datasets, "wear", labels)
    finals = [float(ds["wear"].values[-1]) for ds in datasets if ds.sizes["tau"]]
    if len(finals) > 1 and min(finals) > 0 and max(finals) / min(finals) > _LOG_WEAR_RATIO:
        top = max(float(np.nanmax(ds["wear"].values)) for ds in datasets)
        ax.set_yscale("log")
        ax.set_ylim(top * 10 ** -_LOG_WEAR_DECADES, top * 1.5)
    else:
        ax.set_ylim(bottom=0.0)


def _plot_mode_band(ax: Axes, ds: xr.Dataset) -> None:
    """The contact modes as a coloured band across ``ax`` (y hidden)."""
    present = []
    for a, b, m in mode_intervals(ds):
        ax.axvspan(a, b, color=MODE_COLOURS[m], lw=0, gid="mode-band")
        if m not in present:
            present.append(m)
    ax.set_yticks([])
    ax.set_ylabel("mode", fontsize=FONT_SIZE - 1, rotation=0, ha="right", va="center")
    ax.tick_params(labelsize=FONT_SIZE - 1)
    ax.set_xlabel(_labels(ds)["tau"], fontsize=FONT_SIZE)
    ax.legend([Patch(color=MODE_COLOURS[m]) for m in present],
              [m.label.replace("_", " ") for m in present], fontsize=FONT_SIZE - 1,
              ncols=min(len(present), 4), loc="upper center", bbox_to_anchor=(0.5, -2.2),
              frameon=False, handlelength=1.2, columnspacing=1.0)


def _plot_friction(ax: Axes, ds: xr.Dataset) -> None:
    _require(ds, ["friction_force", "pressure"])
    F0 = float(ds.attrs.get("F0", np.nan))
    t = ds["tau"]
    labels = _labels(ds)
    # λ is F(w) p only in slip: in stick it is the reaction that holds w = 0
    ax.plot(t, ds["friction_force"], color="k", lw=1.1,
            label=f"{labels['friction_force']} in slip, the reaction in stick")
    env = ds["stick_bound"] if "stick_bound" in ds.variables else F0 * ds["pressure"]
    ax.plot(t, env, color=BOUND_COLOUR, ls="--", lw=1.0,
            label=rf"{labels['stick_bound']} ($F_0$ = {F0:g})")
    ax.plot(t, -env, color=BOUND_COLOUR, ls="--", lw=1.0)
    _style(ax, r"$\lambda$" if labels is LABELS else labels["friction_force"],
           labels["tau"])
    # A fast slip start (braking, w = 4 gives F(w) = 18.3) can spike λ far above the
    # stick bound; keep the scale of the bound and most of λ, and say where the peak went.
    lam = np.abs(ds["friction_force"].values)
    if lam.size:
        lim = max(1.25 * float(np.max(env.values, initial=0.0)),
                  1.1 * float(np.quantile(lam, 0.99)))
        peak = int(np.argmax(lam))
        if lim > 0 and lam[peak] > lim:
            ax.set_ylim(-lim, lim)
            when = float(t[peak])
            when_text = f"{when:.4g}" if labels["t_unit"] else f"{when:.2f}"
            ax.annotate(f"peak |λ| = {lam[peak]:.3g} at {labels['t']} = {when_text}"
                        f"{labels['t_unit']} (off scale)",
                        xy=(0.99, 0.03), xycoords="axes fraction", ha="right", va="bottom",
                        fontsize=FONT_SIZE - 1)
    _legend(ax)


def _log_time_window(ds: xr.Dataset, theta: np.ndarray) -> np.ndarray:
    """The output rows drawn on a log time axis: τ > 0, from half the time at which θ first
    reaches 1 % of its maximum (earlier rows hold nothing to see)."""
    t = ds["tau"].values
    keep = t > 0
    peak = np.nanmax(theta - _baseline(ds), axis=1) if theta.size else np.zeros(0)
    if peak.size and np.nanmax(peak) > 0:
        first = t[np.argmax(peak >= 0.01 * np.nanmax(peak))]
        keep &= t >= 0.5 * first
    return keep


def _plot_temperature_map(ax: Axes, ds: xr.Dataset, fig: Figure) -> np.ndarray:
    """θ(r, τ) on a log time axis, colour scale to the true maximum; returns the rows drawn.

    Log time shows the flash heating of a fast slip start (braking: θ(1) ≈ 80 within
    τ ≈ 0.1) beside the slow relaxation; a square-root colour scale keeps the later, cooler
    map readable without capping the peak.
    """
    _require(ds, ["theta"])
    theta = ds["theta"].transpose("tau", "r").values
    rows = _log_time_window(ds, theta)
    shown = theta[rows]
    finite = shown[np.isfinite(shown)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    mesh = ax.pcolormesh(ds["tau"].values[rows], ds["r"].values, shown.T, shading="nearest",
                         cmap="inferno", rasterized=True,
                         norm=PowerNorm(0.5, vmin=min(lo, _baseline(ds)),
                                        vmax=max(hi, lo + 1e-12)))
    ax.set_xscale("log")
    cbar = fig.colorbar(mesh, ax=ax, pad=0.01)
    cbar.set_label(_labels(ds)["theta"], fontsize=FONT_SIZE)
    cbar.ax.tick_params(labelsize=FONT_SIZE - 1)
    _style(ax, _labels(ds)["r"], xlabel=None)
    ax.grid(False)
    return rows


def _plot_phase(ax: Axes, datasets: Sequence[xr.Dataset], labels: Sequence[str]) -> None:
    for ds, label, c in zip(datasets, labels, _colours(len(datasets)), strict=True):
        _require(ds, ["phi2", "omega2"])
        ax.plot(ds["phi2"], ds["omega2"], color=c, lw=0.9, label=label)
        ax.plot(ds["phi2"][:1], ds["omega2"][:1], "o", color=c, ms=3)
    _style(ax, _labels(datasets[0])["omega2"], xlabel=_labels(datasets[0])["phi2"])
    _legend(ax)


def _plot_slip(ax: Axes, datasets: Sequence[xr.Dataset], labels: Sequence[str]) -> None:
    colours = _colours(len(datasets))
    for ds, label, c in zip(datasets, labels, colours, strict=True):
        _require(ds, ["slip_velocity"])
        ax.plot(ds["tau"], ds["slip_velocity"], color=c, lw=1.0, label=label)
    ax.axhline(0.0, color="k", lw=0.6)
    _style(ax, _labels(datasets[0])["slip_velocity"], _labels(datasets[0])["tau"])
    _stick_bars(ax, datasets, colours)
    _legend(ax)


# --- figures ------------------------------------------------------------------------------


def _as_list(datasets: xr.Dataset | Sequence[xr.Dataset]) -> list[xr.Dataset]:
    if isinstance(datasets, xr.Dataset):
        return [check_result(datasets)]
    datasets = [check_result(ds) for ds in datasets]
    if not datasets:
        raise ParameterError("no Dataset given: need at least one result")
    return datasets


def _title(fig: Figure, datasets: Sequence[xr.Dataset], what: str) -> None:
    d = datasets[0]
    if "m0" in d.attrs and "omega1_0" in d.attrs:
        what += f" ({_parameter_text(d, 'm0')}, {_parameter_text(d, 'omega1_0')})"
    fig.suptitle(what, fontsize=FONT_SIZE)


def _one_panel_figure(draw, datasets, labels, title: str) -> Figure:
    datasets = _as_list(datasets)
    fig = _new_figure(COLUMN_WIDTH, 2.9)
    draw(fig.add_subplot(), datasets, labels)
    _title(fig, datasets, title)
    return fig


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


