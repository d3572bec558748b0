"""The panels of the run figures, each drawn on a given Axes from result Datasets: the
speeds with their stick bars (15)–(16), the pressure (13), the wear (14), the friction force
with the law (22) and the contact modes, θ(r, τ) of (9) on a log time axis, the phase
portrait and the slip velocity; and the small helpers the figures share (a new Figure, an
axis's style and legend, the title). :mod:`shaftpad.plots.runs` puts them together."""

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
    _baseline,
    _labels,
    _parameter_text,
    _require,
    check_result,
    contact_loss_times,
    run_labels,
)
from shaftpad.plots.style import BOUND_COLOUR, COLUMN_WIDTH, FONT_SIZE, MODE_COLOURS, RUN_COLOURS

__all__ = ["plot_pressure", "plot_velocities", "plot_wear", "stick_strip"]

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
