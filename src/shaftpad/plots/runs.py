"""Figures from result Datasets only: the paper's Figs. 2–4 kinds, θ(r, τ), phase portraits.

Every public ``*_figure`` function takes one or more result Datasets (the schema of
:mod:`shaftpad.io.dataset`) and returns a new :class:`matplotlib.figure.Figure`; nothing here
touches pyplot's global state or imports a solver, so the functions work headless (Agg),
in a notebook (``display(fig)``) and from the CLI (``shaftpad plot``). The ``plot_*``
functions draw one panel on a given Axes and are the building blocks of the figures and of
:mod:`shaftpad.plots.paper`.

Quantities and symbols (paper, Section 2): τ time, ω1 = φ̇1 shaft speed and ω2 = φ̇2 pad
speed (15)–(16), w = φ̇1 − φ̇2 slip velocity, p contact pressure (13), u_z wear (14),
θ(r, τ) shaft temperature (9) with θ(1, τ) its surface value (11), λ = F(w) p the friction
force with the law (22); in stick |λ| ≤ F0 p.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Patch, Rectangle
from matplotlib.transforms import blended_transform_factory

from shaftpad.io.dataset import mode_intervals
from shaftpad.io.files import atomic_write
from shaftpad.model.modes import Mode
from shaftpad.model.parameters import ParameterError, Parameters

__all__ = [
    "KINDS",
    "LABELS",
    "PARAMETER_SYMBOLS",
    "MODE_COLOURS",
    "FIGURE_FORMATS",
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
    "save_figure",
    "temperature_figure",
    "velocities_figure",
    "wear_figure",
]

#: axis labels with the paper's symbols (mathtext)
LABELS: dict[str, str] = {
    "time": r"$\tau$",
    "omega": r"$\omega_1 = \dot{\varphi}_1$,  $\omega_2 = \dot{\varphi}_2$",
    "omega1": r"$\omega_1 = \dot{\varphi}_1$",
    "omega2": r"$\omega_2 = \dot{\varphi}_2$",
    "phi2": r"$\varphi_2$",
    "slip_velocity": r"$w = \dot{\varphi}_1 - \dot{\varphi}_2$",
    "pressure": r"$p$",
    "wear": r"$u_z$",
    "theta": r"$\theta(r, \tau)$",
    "theta_surface": r"$\theta(1, \tau)$",
    "friction_force": r"$\lambda = F(w)\,p$",
    "r": r"$r$",
}

#: one colour per contact mode (bands and bars)
MODE_COLOURS: dict[Mode, str] = {
    Mode.SEPARATED: "0.6",
    Mode.STICK: "tab:red",
    Mode.SLIP_FORWARD: "tab:blue",
    Mode.SLIP_BACKWARD: "tab:green",
}

#: one colour per file (curve 1, 2, ... of the paper)
RUN_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:pink")

#: figure file formats, chosen by the output file's suffix
FIGURE_FORMATS = ("png", "pdf", "svg")

#: kinds drawn by :func:`figure_for_kind`; "compare" takes exactly two runs
KINDS = ("velocities", "pressure", "wear", "temperature", "friction", "phase", "overview",
         "compare")

#: kinds that draw a single run
SINGLE_RUN_KINDS = ("temperature", "friction", "overview")

#: quantities overlaid by :func:`compare_figure`
COMPARED = ("pressure", "omega1", "omega2", "wear", "theta_surface")

_FONT = 10  # points: readable at print size for a 16–18 cm wide figure
_BAR_HEIGHT = 0.025  # axes fraction per stick-bar row


# --- helpers on Datasets ------------------------------------------------------------------


def _require(ds: xr.Dataset, names: Sequence[str]) -> None:
    missing = [n for n in names if n not in ds.variables]
    if missing:
        raise ParameterError(
            f"the Dataset has no variable(s) {missing}: not a shaftpad result "
            "(see shaftpad.io.dataset.VARIABLES)"
        )


def contact_loss_times(ds: xr.Dataset) -> list[float]:
    """Times of the switches into the separated mode (p → 0, contact lost)."""
    if "event_time" not in ds.variables or ds.sizes.get("event", 0) == 0:
        return []
    after = ds["event_mode_after"].values.astype(int)
    before = ds["event_mode_before"].values.astype(int)
    mask = (after == Mode.SEPARATED) & (before != Mode.SEPARATED)
    return ds["event_time"].values[mask].astype(float).tolist()


def run_labels(datasets: Sequence[xr.Dataset]) -> list[str]:
    """Legend labels that tell the runs apart: the parameters whose values differ.

    Two runs differing only in k_z give ``"$k_z$ = 0.01"`` and ``"$k_z$ = 0.1"`` (symbols
    as mathtext, :data:`PARAMETER_SYMBOLS`); runs that
    differ in nothing are told apart by their ``method`` or their position.
    """
    if len(datasets) == 1:
        return [_describe(datasets[0], ["k_z"])]
    names = [f.name for f in dataclasses.fields(Parameters)
             if all(f.name in ds.attrs for ds in datasets)]
    differ = [n for n in names
              if len({str(ds.attrs[n]) for ds in datasets}) > 1 and n not in ("t_end",)]
    if not differ:
        methods = [str(ds.attrs.get("method", "")) for ds in datasets]
        if len(set(methods)) == len(methods):
            return methods
        return [f"run {k + 1}" for k in range(len(datasets))]
    return [_describe(ds, differ[:3]) for ds in datasets]


#: display symbols (mathtext) of the parameters most often told apart in a legend
PARAMETER_SYMBOLS: dict[str, str] = {
    "k_z": r"$k_z$", "m0": r"$m_0$", "omega1_0": r"$\dot{\varphi}_1(0)$",
    "phi1_0": r"$\varphi_1(0)$", "epsilon": r"$\varepsilon$", "a_M": r"$a_M$", "Bi": "Bi",
    "gamma": r"$\gamma$", "h": r"$h$", "omega_tilde": r"$\tilde{\omega}$",
    "delta": r"$\delta$", "F0": r"$F_0$", "alpha": r"$\alpha$", "beta": r"$\beta$",
    "eps0": r"$\varepsilon_0$",
}


def _describe(ds: xr.Dataset, names: Sequence[str]) -> str:
    parts = [f"{PARAMETER_SYMBOLS.get(n, n)} = {_fmt(ds.attrs[n])}" for n in names
             if n in ds.attrs]
    return ", ".join(parts) if parts else str(ds.attrs.get("method", "run"))


def _fmt(value: object) -> str:
    if isinstance(value, float | np.floating):
        return f"{float(value):g}"
    return str(value)


# --- panel builders -----------------------------------------------------------------------


def _new_figure(width: float, height: float) -> Figure:
    fig = Figure(figsize=(width, height), layout="constrained")
    return fig


def _style(ax: Axes, ylabel: str, xlabel: str | None = LABELS["time"]) -> None:
    if xlabel:
        ax.set_xlabel(xlabel, fontsize=_FONT + 1)
    ax.set_ylabel(ylabel, fontsize=_FONT + 1)
    ax.tick_params(labelsize=_FONT)
    ax.grid(True, lw=0.4, alpha=0.5)


def _stick_bars(ax: Axes, datasets: Sequence[xr.Dataset], colours: Sequence[str],
                numbers: bool = True) -> None:
    """Stick intervals as horizontal bars at the bottom of ``ax``, one row per run.

    Like the paper's "horizontal intervals 1 and 2" of Fig. 2; the row is numbered after
    the curve when ``numbers``. The bars live in axes-fraction y so they do not move the
    data limits.
    """
    trans = blended_transform_factory(ax.transData, ax.transAxes)
    for k, (ds, colour) in enumerate(zip(datasets, colours, strict=True)):
        y = 0.02 + k * (_BAR_HEIGHT + 0.012)
        spans = [(a, b - a) for a, b, m in mode_intervals(ds) if m is Mode.STICK]
        for start, width in spans:  # patches, so that legend loc="best" avoids them
            ax.add_patch(Rectangle((start, y), width, _BAR_HEIGHT, transform=trans,
                                   facecolor=colour, edgecolor="none", alpha=0.8,
                                   gid="stick-bar"))
        if spans:
            if numbers:
                ax.annotate(str(k + 1), xy=(spans[0][0], y + 0.5 * _BAR_HEIGHT),
                            xycoords=trans, xytext=(-3, 0), textcoords="offset points",
                            fontsize=_FONT - 1, color=colour, va="center", ha="right")
    # leave room for the bars below the curves
    lo, hi = ax.get_ylim()
    pad = (len(datasets) * (_BAR_HEIGHT + 0.012) + 0.03) * (hi - lo)
    ax.set_ylim(lo - pad, hi)


def _contact_loss(ax: Axes, datasets: Sequence[xr.Dataset], colours: Sequence[str]) -> bool:
    """Vertical dotted lines at the switches into separation; True if any was drawn."""
    drawn = False
    for ds, colour in zip(datasets, colours, strict=True):
        for tc in contact_loss_times(ds):
            ax.axvline(tc, color=colour, ls=":", lw=1.2, gid="contact-loss")
            ax.annotate(rf"$\tau_c = {tc:.1f}$", xy=(tc, 0.97), xycoords=("data", "axes fraction"),
                        xytext=(3, 0), textcoords="offset points", fontsize=_FONT - 1,
                        color=colour, va="top", ha="left",
                        bbox={"fc": "white", "ec": "none", "alpha": 0.8, "pad": 1.0})
            drawn = True
    return drawn


def _colours(n: int) -> list[str]:
    return [RUN_COLOURS[k % len(RUN_COLOURS)] for k in range(n)]


def plot_velocities(ax: Axes, datasets: Sequence[xr.Dataset],
                    labels: Sequence[str] | None = None) -> None:
    """Fig. 2: ω1 = φ̇1 (dashed) and ω2 = φ̇2 (solid) against τ, eqs. (15)–(16).

    One colour per run; stick intervals as bars, contact loss as dotted verticals.
    """
    labels = list(labels) if labels is not None else run_labels(datasets)
    colours = _colours(len(datasets))
    for k, (ds, label, c) in enumerate(zip(datasets, labels, colours, strict=True)):
        _require(ds, ["omega1", "omega2"])
        ax.plot(ds["time"], ds["omega2"], color=c, ls="-", lw=1.4,
                label=f"{k + 1}: {label}")
        ax.plot(ds["time"], ds["omega1"], color=c, ls="--", lw=1.4)
    _style(ax, LABELS["omega"])
    _stick_bars(ax, datasets, colours)
    loss = _contact_loss(ax, datasets, colours)
    handles, texts = ax.get_legend_handles_labels()
    key = [ax.plot([], [], color="k", ls="--", lw=1.4)[0], ax.plot([], [], color="k", lw=1.4)[0],
           Patch(color="0.4", alpha=0.8)]
    key_text = [r"$\omega_1$ (shaft)", r"$\omega_2$ (pad)", "stick"]
    if loss:
        key.append(ax.plot([], [], color="k", ls=":", lw=1.2)[0])
        key_text.append("contact lost")
    ax.legend(handles + key, texts + key_text, fontsize=_FONT - 1, loc="best",
              ncols=2, framealpha=0.85)


def _plot_series(ax: Axes, datasets: Sequence[xr.Dataset], name: str,
                 labels: Sequence[str] | None) -> None:
    labels = list(labels) if labels is not None else run_labels(datasets)
    colours = _colours(len(datasets))
    for k, (ds, label, c) in enumerate(zip(datasets, labels, colours, strict=True)):
        _require(ds, [name])
        ax.plot(ds["time"], ds[name], color=c, lw=1.4, label=f"{k + 1}: {label}")
    _style(ax, LABELS[name])
    _stick_bars(ax, datasets, colours)
    loss = _contact_loss(ax, datasets, colours)
    handles, texts = ax.get_legend_handles_labels()
    handles.append(Patch(color="0.4", alpha=0.8))
    texts.append("stick")
    if loss:
        handles.append(ax.plot([], [], color="k", ls=":", lw=1.2)[0])
        texts.append("contact lost")
    ax.legend(handles, texts, fontsize=_FONT - 1, loc="best", framealpha=0.85)


def plot_pressure(ax: Axes, datasets: Sequence[xr.Dataset],
                  labels: Sequence[str] | None = None) -> None:
    """Fig. 3: the contact pressure p(τ) of eq. (13), one curve per run."""
    _plot_series(ax, datasets, "pressure", labels)


def plot_wear(ax: Axes, datasets: Sequence[xr.Dataset],
              labels: Sequence[str] | None = None) -> None:
    """Fig. 4: the wear u_z(τ) of eq. (14), one curve per run (flat in stick)."""
    _plot_series(ax, datasets, "wear", labels)


def _plot_mode_band(ax: Axes, ds: xr.Dataset) -> None:
    """The contact modes as a coloured band across ``ax`` (y hidden)."""
    present = []
    for a, b, m in mode_intervals(ds):
        ax.axvspan(a, b, color=MODE_COLOURS[m], alpha=0.85, lw=0, gid="mode-band")
        if m not in present:
            present.append(m)
    ax.set_yticks([])
    ax.set_ylabel("mode", fontsize=_FONT)
    ax.tick_params(labelsize=_FONT)
    ax.set_xlabel(LABELS["time"], fontsize=_FONT + 1)
    ax.legend([Patch(color=MODE_COLOURS[m]) for m in present],
              [m.label.replace("_", " ") for m in present], fontsize=_FONT - 1,
              ncols=len(present), loc="upper center", bbox_to_anchor=(0.5, -1.8),
              frameon=False)


def _plot_friction(ax: Axes, ds: xr.Dataset) -> None:
    _require(ds, ["friction_force", "pressure"])
    F0 = float(ds.attrs.get("F0", np.nan))
    t = ds["time"]
    ax.plot(t, ds["friction_force"], color="k", lw=1.3, label=LABELS["friction_force"])
    env = F0 * ds["pressure"]
    ax.plot(t, env, color="tab:red", ls="--", lw=1.0, label=rf"$\pm F_0\,p$ ($F_0$ = {F0:g})")
    ax.plot(t, -env, color="tab:red", ls="--", lw=1.0)
    _style(ax, r"$\lambda$")
    # A fast slip start (braking, w = 4 gives F(w) = 18.3) can spike λ far above the
    # stick bound; keep the scale of the bound and most of λ, and say where the peak went.
    lam = np.abs(ds["friction_force"].values)
    if lam.size:
        lim = max(1.25 * float(np.max(env.values, initial=0.0)),
                  1.1 * float(np.quantile(lam, 0.99)))
        peak = int(np.argmax(lam))
        if lim > 0 and lam[peak] > lim:
            ax.set_ylim(-lim, lim)
            ax.annotate(f"peak |λ| = {lam[peak]:.3g} at τ = {float(t[peak]):.2f} (off scale)",
                        xy=(0.99, 0.03), xycoords="axes fraction", ha="right", va="bottom",
                        fontsize=_FONT - 1)
    ax.legend(fontsize=_FONT - 1, loc="best", framealpha=0.85)


def _plot_temperature_map(ax: Axes, ds: xr.Dataset, fig: Figure) -> None:
    _require(ds, ["theta"])
    theta = ds["theta"].transpose("time", "r").values
    # The flash temperature of a fast slip start (braking: θ(1) ≈ 80 near τ = 0.1) would
    # leave the rest of the map black; the colour scale stops at the 99.5th percentile.
    finite = theta[np.isfinite(theta)]
    vmax = float(np.quantile(finite, 0.995)) if finite.size else None
    clipped = vmax is not None and float(finite.max()) > vmax
    mesh = ax.pcolormesh(ds["time"].values, ds["r"].values, theta.T, shading="nearest",
                         cmap="inferno", rasterized=True, vmax=vmax)
    cbar = fig.colorbar(mesh, ax=ax, pad=0.01, extend="max" if clipped else "neither")
    cbar.set_label(LABELS["theta"], fontsize=_FONT + 1)
    cbar.ax.tick_params(labelsize=_FONT)
    _style(ax, LABELS["r"], xlabel=None)
    ax.grid(False)


def _plot_phase(ax: Axes, datasets: Sequence[xr.Dataset], labels: Sequence[str]) -> None:
    for ds, label, c in zip(datasets, labels, _colours(len(datasets)), strict=True):
        _require(ds, ["phi2", "omega2"])
        ax.plot(ds["phi2"], ds["omega2"], color=c, lw=1.0, label=label)
        ax.plot(ds["phi2"][:1], ds["omega2"][:1], "o", color=c, ms=4)
    _style(ax, LABELS["omega2"], xlabel=LABELS["phi2"])
    ax.legend(fontsize=_FONT - 1, loc="best", framealpha=0.85)


def _plot_slip(ax: Axes, datasets: Sequence[xr.Dataset], labels: Sequence[str]) -> None:
    colours = _colours(len(datasets))
    for ds, label, c in zip(datasets, labels, colours, strict=True):
        _require(ds, ["slip_velocity"])
        ax.plot(ds["time"], ds["slip_velocity"], color=c, lw=1.2, label=label)
    ax.axhline(0.0, color="k", lw=0.6)
    _style(ax, LABELS["slip_velocity"])
    _stick_bars(ax, datasets, colours)
    ax.legend(fontsize=_FONT - 1, loc="best", framealpha=0.85)


# --- figures ------------------------------------------------------------------------------


def _as_list(datasets: xr.Dataset | Sequence[xr.Dataset]) -> list[xr.Dataset]:
    if isinstance(datasets, xr.Dataset):
        return [datasets]
    datasets = list(datasets)
    if not datasets:
        raise ParameterError("no Dataset given: need at least one result")
    return datasets


def _title(fig: Figure, datasets: Sequence[xr.Dataset], what: str) -> None:
    d = datasets[0]
    if "m0" in d.attrs and "omega1_0" in d.attrs:
        what += (rf" ($m_0$ = {_fmt(d.attrs['m0'])}, "
                 rf"$\dot{{\varphi}}_1(0)$ = {_fmt(d.attrs['omega1_0'])})")
    fig.suptitle(what, fontsize=_FONT + 1)


def _one_panel_figure(draw, datasets, labels, title: str) -> Figure:
    datasets = _as_list(datasets)
    fig = _new_figure(7.0, 4.2)
    draw(fig.add_subplot(), datasets, labels)
    _title(fig, datasets, title)
    return fig


def velocities_figure(datasets: xr.Dataset | Sequence[xr.Dataset],
                      labels: Sequence[str] | None = None) -> Figure:
    """Like Fig. 2: ω1 (dashed) and ω2 (solid) against τ, one colour per run."""
    return _one_panel_figure(plot_velocities, datasets, labels, "angular speeds")


def pressure_figure(datasets: xr.Dataset | Sequence[xr.Dataset],
                    labels: Sequence[str] | None = None) -> Figure:
    """Like Fig. 3: the contact pressure p(τ), one colour per run."""
    return _one_panel_figure(plot_pressure, datasets, labels, "contact pressure")


def wear_figure(datasets: xr.Dataset | Sequence[xr.Dataset],
                labels: Sequence[str] | None = None) -> Figure:
    """Like Fig. 4: the wear u_z(τ), one colour per run."""
    return _one_panel_figure(plot_wear, datasets, labels, "wear")


def temperature_figure(ds: xr.Dataset) -> Figure:
    """θ(r, τ) of eq. (9) as a heat map (r up, τ across) with θ(1, τ) of (11) below.

    Axes: [heat map, surface temperature, colour bar].
    """
    fig = _new_figure(7.0, 5.0)
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=[2.2, 1.0])
    _plot_temperature_map(top, ds, fig)
    _require(ds, ["theta_surface"])
    bottom.plot(ds["time"], ds["theta_surface"], color="tab:red", lw=1.3,
                label=LABELS["theta_surface"])
    _style(bottom, LABELS["theta_surface"])
    _title(fig, [ds], "shaft temperature")
    return fig


def friction_figure(ds: xr.Dataset) -> Figure:
    """The friction force λ = F(w) p of (15)–(16), (22) with the stick bound ±F0 p, and modes.

    Axes: [friction force, mode band].
    """
    fig = _new_figure(7.0, 4.6)
    top, band = fig.subplots(2, 1, sharex=True, height_ratios=[5.0, 0.45])
    _plot_friction(top, ds)
    top.set_xlabel("")
    _plot_mode_band(band, ds)
    _title(fig, [ds], "friction force")
    return fig


def phase_figure(datasets: xr.Dataset | Sequence[xr.Dataset],
                 labels: Sequence[str] | None = None) -> Figure:
    """The pad's phase portrait (φ2, ω2) and the slip velocity w = φ̇1 − φ̇2 against τ."""
    datasets = _as_list(datasets)
    labels = list(labels) if labels is not None else run_labels(datasets)
    fig = _new_figure(9.0, 4.0)
    left, right = fig.subplots(1, 2)
    _plot_phase(left, datasets, labels)
    _plot_slip(right, datasets, labels)
    _title(fig, datasets, "pad phase portrait and slip velocity")
    return fig


def overview_figure(ds: xr.Dataset) -> Figure:
    """One page for one run: speeds, pressure, wear, friction, phase portrait and θ(r, τ).

    Axes: 6 panels, then the mode band and the temperature colour bar (8 in all).
    """
    fig = _new_figure(8.3, 11.0)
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
    ax_t = fig.add_subplot(grid[4, :], sharex=ax_v)
    _plot_temperature_map(ax_t, ds, fig)
    ax_t.set_xlabel(LABELS["time"], fontsize=_FONT + 1)
    _title(fig, [ds], f"overview, {label[0]}, method {ds.attrs.get('method', '?')}")
    return fig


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
    ta, tb = fv["time"].values, kernel["time"].values
    lo, hi = max(ta[0], tb[0]), min(ta[-1], tb[-1])
    common = ta[(ta >= lo) & (ta <= hi)]
    fig = _new_figure(9.0, 10.0)
    axes = fig.subplots(len(COMPARED), 2, sharex=True, squeeze=False)
    for row, name in enumerate(COMPARED):
        left, right = axes[row]
        left.plot(ta, fv[name].values, color="tab:blue", lw=1.4, label=name_a)
        left.plot(tb, kernel[name].values, color="tab:orange", ls="--", lw=1.4, label=name_b)
        _style(left, LABELS[name], xlabel=LABELS["time"] if row == len(COMPARED) - 1 else None)
        left.legend(fontsize=_FONT - 1, loc="best", framealpha=0.85)
        diff = np.interp(common, tb, kernel[name].values) - fv[name].values[
            (ta >= lo) & (ta <= hi)]
        right.plot(common, diff, color="k", lw=1.0, label=f"{name_b} − {name_a}")
        right.axhline(0.0, color="0.5", lw=0.6)
        worst = float(np.max(np.abs(diff))) if diff.size else float("nan")
        right.set_title(f"max |difference| = {worst:.3g}", fontsize=_FONT)
        _style(right, "Δ" + LABELS[name],
               xlabel=LABELS["time"] if row == len(COMPARED) - 1 else None)
        right.legend(fontsize=_FONT - 1, loc="best", framealpha=0.85)
    _title(fig, [fv], f"{name_a} against {name_b}")
    return fig


def figure_for_kind(kind: str, datasets: Sequence[xr.Dataset]) -> Figure:
    """The figure of ``kind`` (one of :data:`KINDS`) for the given runs."""
    if kind not in KINDS:
        raise ParameterError(f"unknown plot kind '{kind}': choose one of {', '.join(KINDS)}")
    datasets = _as_list(datasets)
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


def figure_format(path: str | os.PathLike[str]) -> str:
    """The format of a figure file from its suffix; ParameterError if not PNG, PDF or SVG."""
    suffix = Path(path).suffix.lower().lstrip(".")
    if suffix not in FIGURE_FORMATS:
        raise ParameterError(
            f"figure file '{path}' has suffix '.{suffix}': must be one of "
            + ", ".join("." + s for s in FIGURE_FORMATS)
        )
    return suffix


def save_figure(fig: Figure, path: str | os.PathLike[str], dpi: int = 150) -> Path:
    """Write ``fig`` to ``path`` atomically (temporary file in the same folder, renamed).

    The format is the suffix's (.png, .pdf, .svg).
    """
    fmt = figure_format(path)
    return atomic_write(path, lambda tmp: fig.savefig(tmp, format=fmt, dpi=dpi))
