"""Maps of sweep metrics over two swept parameters (or curves over one), from a sweep Dataset.

:func:`plot_sweep` takes the Dataset of :func:`shaftpad.analysis.studies.sweep.run_sweep`
(global attribute ``kind = "sweep"``) and returns a new :class:`matplotlib.figure.Figure`
with one panel per metric, for example the final wear u_z (18) and the contact-loss time
(p → 0 in (8), (10), (14)) over (k_z, m0). Cells without a value are drawn in light grey and
labelled (no contact loss by τ_end, no stick phase); failed runs are crossed out. Nothing
here imports a solver or pyplot; ``shaftpad plot SWEEP.nc`` draws the default figure.
"""

from __future__ import annotations

import textwrap
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import xarray as xr
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from shaftpad.model.parameters import ParameterError
from shaftpad.plots.runs import COLUMN_WIDTH, FONT_SIZE, OKABE_ITO
from shaftpad.plots.style import styled

__all__ = ["CANDIDATE_METRICS", "DEFAULT_METRICS", "plot_sweep", "varying_metrics"]

#: the metrics drawn first when they vary (the paper's claim: wear causes contact loss)
DEFAULT_METRICS = ("final_wear", "contact_loss_time")
#: the metrics a default figure chooses from, in this order: those that vary over the sweep
CANDIDATE_METRICS = (*DEFAULT_METRICS, "p_max", "n_stick", "stick_time", "first_stick_start",
                     "final_omega1", "n_events")
#: panels of a default figure (two a row)
_MAX_DEFAULT_PANELS = 4

#: what an empty cell (NaN) means, per metric
_EMPTY = {
    "contact_loss_time": "no contact loss by the end of the run",
    "first_stick_start": "no stick phase",
}
_EMPTY_COLOUR = "0.88"
_ANNOTATE_MAX = 8  # write the values into the cells up to this many rows and columns (the
#                   most that fit one column's width at FONT_SIZE - 1)
_FONT = FONT_SIZE
_TITLE_CHARS = 48  # characters of a title line at FONT_SIZE in one column
_FAILED = {"marker": "x", "color": OKABE_ITO["vermillion"], "ms": 7, "mew": 2,
           "ls": "none", "label": "failed run"}


def _swept(ds: xr.Dataset) -> list[str]:
    if ds.attrs.get("kind") != "sweep":
        raise ParameterError("plot_sweep needs a sweep Dataset (global attribute "
                             "kind = 'sweep', from `shaftpad sweep`)")
    return str(ds.attrs.get("swept_parameters", "")).split()


def _tick(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float | np.floating) else str(value)


def _label(ds: xr.Dataset, name: str) -> str:
    """The panel title: the metric and its long name, wrapped to one column's width."""
    long_name = ds[name].attrs.get("long_name", name)
    long_name = long_name.split(" (")[0]
    return "\n".join(textwrap.wrap(f"{name}: {long_name}", _TITLE_CHARS))


def _value_label(ds: xr.Dataset, name: str) -> str:
    """The metric's name with its units, for a colour bar or a y axis."""
    units = ds[name].attrs.get("units", "1")
    return name if units in ("1", "") else f"{name} [{units}]"


def _values(ds: xr.Dataset, metric: str) -> np.ndarray:
    values = ds[metric].values.astype(float)
    if ds[metric].dtype.kind in "iu":
        values[values < 0] = np.nan  # -1: no value
    return values


def _select(ds: xr.Dataset, keep: Sequence[str], select: Mapping[str, Any]) -> tuple[
        xr.Dataset, str]:
    """Reduce the sweep to the dimensions ``keep``; the others at ``select`` or their first
    value. Returns the reduced Dataset and a note of the fixed values for the title."""
    fixed = {}
    for name in _swept(ds):
        if name in keep:
            continue
        fixed[name] = select[name] if name in select else ds[name].values[0]
    unknown = sorted(set(select) - set(fixed))
    if unknown:
        raise ParameterError(f"plot_sweep: select= names {unknown} that are not other swept "
                             f"parameters of this sweep ({_swept(ds)})")
    reduced = ds.sel(fixed) if fixed else ds
    note = ", ".join(f"{k} = {_tick(v)}" for k, v in fixed.items())
    return reduced, note


def _map_panel(fig: Figure, ax, ds: xr.Dataset, metric: str, x: str, y: str) -> list:
    """One metric as a map over (x, y); returns the legend handles of its special cells."""
    values = _values(ds[[metric]].transpose(y, x), metric)
    failed = (ds["status"].transpose(y, x).values == "failed")
    pending = (ds["status"].transpose(y, x).values == "pending")
    # one equal cell per grid point (grids are often uneven, e.g. k_z = 0, 0.005, 0.01, ...)
    xv, yv = ds[x].values, ds[y].values
    xi, yi = np.arange(len(xv)), np.arange(len(yv))
    ax.set_facecolor(_EMPTY_COLOUR)
    mesh = ax.pcolormesh(np.arange(len(xv) + 1) - 0.5, np.arange(len(yv) + 1) - 0.5,
                         np.ma.masked_invalid(values), cmap="viridis", shading="flat")
    if np.isfinite(values).any():  # a colour bar over no value would show a made-up range
        bar = fig.colorbar(mesh, ax=ax)
        bar.set_label(_value_label(ds, metric), fontsize=_FONT)
        bar.ax.tick_params(labelsize=_FONT - 1)
    if len(xv) <= _ANNOTATE_MAX and len(yv) <= _ANNOTATE_MAX:
        finite = values[np.isfinite(values)]
        mid = 0.5 * (finite.min() + finite.max()) if finite.size else 0.0
        tiny = 1e-9 * np.abs(finite).max() if finite.size else 0.0  # round-off: print 0
        for j in yi:
            for i in xi:
                if failed[j, i] or pending[j, i] or not np.isfinite(values[j, i]):
                    continue
                colour = "black" if values[j, i] > mid else "white"
                v = 0.0 if abs(values[j, i]) <= tiny else values[j, i]
                ax.text(i, j, f"{v:.3g}", ha="center", va="center",
                        fontsize=_FONT - 1, color=colour)
    handles = []
    jj, ii = np.nonzero(failed)
    if jj.size:
        handles += ax.plot(ii, jj, **_FAILED)
    if not np.all(np.isfinite(values) | failed | pending):
        handles.append(Patch(facecolor=_EMPTY_COLOUR, edgecolor="0.5",
                             label=_EMPTY.get(metric, "no value")))
    if pending.any():
        handles.append(Patch(facecolor=_EMPTY_COLOUR, edgecolor="0.5", hatch="//",
                             label="pending"))
        ax.pcolormesh(np.arange(len(xv) + 1) - 0.5, np.arange(len(yv) + 1) - 0.5,
                      np.ma.masked_where(~pending, np.ones(pending.shape)), shading="flat",
                      cmap="Greys", vmin=0, vmax=4, hatch="//")
    ax.set_title(_label(ds, metric), fontsize=_FONT)
    ax.set_xlabel(x, fontsize=_FONT)
    ax.set_ylabel(y, fontsize=_FONT)
    ax.set_xticks(xi, [_tick(v) for v in xv])
    ax.set_yticks(yi, [_tick(v) for v in yv])
    ax.tick_params(labelsize=_FONT - 1)
    ax.tick_params(axis="x", labelrotation=90 if len(xv) > 6 else 0)
    return handles


def _line_panel(ax, ds: xr.Dataset, metric: str, x: str) -> None:
    """A metric against one swept parameter: a line through the points, the x axis spanning
    the grid even where the metric has no value (so the panel never collapses)."""
    values = _values(ds, metric)
    xv = ds[x].values.astype(float)
    ax.plot(xv, values, "o-", color=OKABE_ITO["blue"], ms=4, lw=1.2)
    failed = ds["status"].values == "failed"
    finite = values[np.isfinite(values)]
    base = float(finite.min()) if finite.size else 0.0
    if failed.any():
        ax.plot(xv[failed], np.full(failed.sum(), base), **_FAILED)
        ax.legend(fontsize=_FONT - 1)
    if np.isnan(values).any():
        what = _EMPTY.get(metric, "no value")
        head = "no point has a value" if not finite.size else "missing points"
        ax.text(0.02, 0.95, "\n".join(textwrap.wrap(f"{head}: {what}", _TITLE_CHARS)),
                transform=ax.transAxes, fontsize=_FONT - 1, va="top")
    span = float(xv.max() - xv.min()) if xv.size else 0.0
    pad = 0.05 * span if span > 0 else 0.5 * max(abs(float(xv[0])), 1.0)
    ax.set_xlim(float(xv.min()) - pad, float(xv.max()) + pad)
    if not finite.size:
        ax.set_ylim(0.0, 1.0)
        ax.set_yticks([])
    ax.set_title(_label(ds, metric), fontsize=_FONT)
    ax.set_xlabel(x, fontsize=_FONT)
    ax.set_ylabel(_value_label(ds, metric), fontsize=_FONT)
    ax.tick_params(labelsize=_FONT - 1)
    ax.grid(alpha=0.3)


def varying_metrics(ds: xr.Dataset, limit: int = _MAX_DEFAULT_PANELS) -> tuple[str, ...]:
    """The first ``limit`` of :data:`CANDIDATE_METRICS` that take more than one value over the
    completed runs (NaN, e.g. "no contact loss", counts as a value); the first candidate
    present if none varies, so that the figure still says what every run gave."""
    present = [m for m in CANDIDATE_METRICS if m in ds.data_vars]
    varying = []
    for m in present:
        values = ds[m]
        if "status" in ds:  # a failed run's NaN is not a value of the metric
            values, status = xr.broadcast(values, ds["status"])
            values = values.values[status.values == "completed"]
        values = np.nan_to_num(np.asarray(values, dtype=float).ravel(), nan=np.inf)
        if np.unique(values).size > 1:
            varying.append(m)
    return tuple(varying[:limit]) or tuple(present[:1])


@styled
def plot_sweep(
    ds: xr.Dataset,
    metrics: Sequence[str] | None = None,
    x: str | None = None,
    y: str | None = None,
    select: Mapping[str, Any] | None = None,
) -> Figure:
    """Maps (two swept parameters) or curves (one) of sweep metrics, one panel per metric.

    Parameters
    ----------
    ds
        A sweep Dataset (``kind = "sweep"``).
    metrics
        Numeric metric names of :data:`shaftpad.analysis.studies.sweep.METRICS` (default: those of
        :data:`CANDIDATE_METRICS` that vary over the sweep, :func:`varying_metrics`; a grid
        convergence sweep over ``n_cells`` then shows p_max and the stick times, not an
        empty wear panel).
    x, y
        The swept parameters on the axes (default: the first two, in sweep order).
    select
        Values of the other swept parameters (default: their first values).
    """
    swept = _swept(ds)
    if metrics is None:
        metrics = varying_metrics(ds)
    for name in metrics:
        if name not in ds.data_vars or ds[name].dtype.kind not in "fiu" or (
                set(ds[name].dims) - set(swept)):
            numeric = [v for v in ds.data_vars if ds[v].dtype.kind in "fiu"
                       and set(ds[v].dims) <= set(swept)]
            raise ParameterError(f"plot_sweep: {name!r} is not a numeric metric of this "
                                 f"sweep; choose from {numeric}")
    if not metrics:
        raise ParameterError("plot_sweep: give at least one metric")
    x = x or swept[0]
    if y is None and len(swept) > 1:
        y = next(n for n in swept if n != x)
    keep = [n for n in (x, y) if n is not None]
    for name in keep:
        if name not in swept:
            raise ParameterError(f"plot_sweep: {name!r} is not a swept parameter ({swept})")
    if x == y:
        raise ParameterError("plot_sweep: x and y must be different swept parameters")
    reduced, note = _select(ds, keep, select or {})
    if y is not None and reduced.sizes[y] == 1:  # one row is a line, not a map
        note = ", ".join(filter(None, [note, f"{y} = {_tick(reduced[y].values[0])}"]))
        reduced, y = reduced.isel({y: 0}), None
    n = len(metrics)
    rows, cols = (n + 1) // 2, min(n, 2)  # two panels a row: each one column wide
    fig = Figure(figsize=(COLUMN_WIDTH * cols, (3.4 if y else 2.6) * rows),
                 layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    for ax in axes[n:]:
        ax.remove()
    keys: dict[str, Any] = {}
    for ax, metric in zip(axes[:n], metrics, strict=True):
        if y is None:
            _line_panel(ax, reduced, metric, x)
        else:
            for handle in _map_panel(fig, ax, reduced, metric, x, y):
                keys.setdefault(handle.get_label(), handle)
    if keys:  # one legend for all panels, below them, where it cannot cover a label
        fig.legend(handles=list(keys.values()), loc="outside lower center", ncols=3,
                   fontsize=_FONT - 1, frameon=False)
    a = ds.attrs
    base = ", ".join(f"{k} = {a[k]:g}" for k in ("omega1_0", "m0", "k_z", "gamma", "t_end")
                     if k in a and k not in swept)
    counts = f"{a.get('n_completed', '?')} completed, {a.get('n_failed', '?')} failed"
    fig.suptitle(f"shaftpad sweep ({counts})\n{base}" + (f"; {note}" if note else ""),
                 fontsize=_FONT)
    return fig
