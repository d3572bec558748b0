"""The metrics of one sweep run, and the run of one sweep point.

:func:`run_metrics` reduces a run (its :class:`~shaftpad.model.run.RunResult`, or the result
Dataset) to the summary metrics of :data:`METRICS`
(stick phases from the event table, the pressure peak, contact loss, final wear and shaft
speed, …); :func:`evaluate_point` runs one point and returns its record, ``status =
"failed"`` with the message for any exception of the run (a documented
:class:`~shaftpad.SimulationError`, a :class:`~shaftpad.ParameterError`, but also an
OverflowError or a MemoryError), so that one bad point never stops a sweep.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import xarray as xr

from shaftpad.io.dataset import VARIABLES, switch_intervals
from shaftpad.model.errors import SimulationError
from shaftpad.model.modes import Mode
from shaftpad.model.parameters import Parameters
from shaftpad.model.run import RunResult
from shaftpad.model.work import DEFAULT_MAX_OUTPUT, check_output_size
from shaftpad.simulation import run_result

__all__ = [
    "COMPLETED",
    "FAILED",
    "METRICS",
    "MISSING_INT",
    "PENDING",
    "TRAJECTORY_VARIABLES",
    "evaluate_point",
    "failed_record",
    "run_metrics",
    "stick_intervals",
]

#: status values of a run
COMPLETED, FAILED, PENDING = "completed", "failed", "pending"
#: stored in integer metrics and in the trajectory ``mode`` when there is no value
MISSING_INT = -1

#: name → (long_name, kind) of the per-run metrics; kind "f" float (NaN: no value),
#: "i" integer (-1: no value), "s" text. All quantities are dimensionless (units "1").
METRICS: dict[str, tuple[str, str]] = {
    "n_stick": ("number of stick phases of positive length", "i"),
    "stick_time": ("total time in stick", "f"),
    "first_stick_start": ("start of the first stick phase (NaN: no stick)", "f"),
    "p_max": ("maximum contact pressure", "f"),
    "p_max_time": ("time of the maximum contact pressure", "f"),
    "contact_loss_time": ("start of the separation that lasts to the end of the run "
                          "(NaN: in contact at t_end)", "f"),
    "final_wear": ("pad wear u_z at the end of the run", "f"),
    "final_omega1": ("shaft angular speed at the end of the run", "f"),
    "n_events": ("number of mode switches", "i"),
    "wall_time": ("wall-clock time of the run, simulation and metrics", "f"),
    "status": ("run status: completed, failed or pending", "s"),
    "message": ("error message of a failed run", "s"),
}

#: the time series kept with ``trajectories=True`` (θ(r) is left out: n_cells times larger)
TRAJECTORY_VARIABLES = tuple(name for name in VARIABLES if name != "theta")

#: a runner: parameters in, a run out: a :class:`~shaftpad.model.run.RunResult` (the default,
#: :func:`shaftpad.simulation.run_result`) or a result Dataset of :mod:`shaftpad.io.dataset`
Runner = Callable[[Parameters], "RunResult | xr.Dataset"]


class _Run:
    """The 1-D series, switch table and time of a run, read alike from a RunResult or from a
    result Dataset, so that a sweep need not build the Dataset (θ(r, τ), stresses)."""

    def __init__(self, run: RunResult | xr.Dataset) -> None:
        if isinstance(run, RunResult):
            self.time = np.asarray(run.time, dtype=float)
            self.series: Mapping[str, np.ndarray] = run.fields
            self.events = np.asarray(run.events, dtype=float).reshape(-1, 3)
        else:
            self.time = run["tau"].values
            self.series = {name: run[name].values for name in TRAJECTORY_VARIABLES}
            self.events = np.empty((0, 3))
            if run.sizes.get("event", 0) > 0:
                self.events = np.column_stack([run["event_time"].values.astype(float),
                                               run["event_mode_before"].values,
                                               run["event_mode_after"].values])

    def intervals(self) -> list[tuple[float, float, Mode]]:
        return switch_intervals(self.time, self.events, self.series["mode"], keep_empty=True)


def stick_intervals(ds: RunResult | xr.Dataset) -> list[tuple[float, float]]:
    """The stick phases (start, end) of a run (a RunResult or its Dataset), from its event
    table (:func:`shaftpad.io.dataset.mode_intervals`)."""
    return [(a, b) for a, b, m in _Run(ds).intervals() if m is Mode.STICK]


def run_metrics(ds: RunResult | xr.Dataset) -> dict[str, Any]:
    """The summary metrics of :data:`METRICS` (except ``wall_time``) of one run: a
    :class:`~shaftpad.model.run.RunResult` or its result Dataset (the same numbers).

    Stick phases come from the event table (:func:`stick_intervals`; phases of zero length
    are not counted), so a stick shorter than the output step is not missed; ``p_max`` is
    the largest pressure on the output rows (the uniform grid plus every switch time).
    ``contact_loss_time`` is the time of the last switch if the run ends separated (p = 0,
    eqs. (8), (10), (14)): the contact loss caused by wear (18) in the paper's Section 3.
    """
    run = _Run(ds)
    time = run.time
    if time.size == 0:
        raise SimulationError("the result has no output times")
    sticks = [(a, b) for a, b, m in run.intervals() if m is Mode.STICK and b > a]
    pressure = np.asarray(run.series["pressure"], dtype=float)
    i_max = int(np.argmax(pressure))
    loss = math.nan
    final_mode = int(run.events[-1, 2]) if run.events.size else int(run.series["mode"][0])
    if final_mode == Mode.SEPARATED:
        loss = float(run.events[-1, 0]) if run.events.size else float(time[0])
    return {
        "n_stick": len(sticks),
        "stick_time": float(sum(b - a for a, b in sticks)),
        "first_stick_start": sticks[0][0] if sticks else math.nan,
        "p_max": float(pressure[i_max]),
        "p_max_time": float(time[i_max]),
        "contact_loss_time": loss,
        "final_wear": float(run.series["wear"][-1]),
        "final_omega1": float(run.series["omega1"][-1]),
        "n_events": int(run.events.shape[0]),
        "status": COMPLETED,
        "message": "",
    }


def _no_metrics(status: str, message: str) -> dict[str, Any]:
    record: dict[str, Any] = {}
    for name, (_, kind) in METRICS.items():
        record[name] = {"f": math.nan, "i": MISSING_INT, "s": ""}[kind]
    record.update(status=status, message=message)
    return record


def _resample(run: _Run, grid: np.ndarray) -> dict[str, np.ndarray]:
    """The 1-D time series of ``run`` on ``grid`` (linear; the mode of the row at or before
    each grid time); NaN (mode -1) outside the run's time span."""
    time = run.time
    out = {}
    for name in TRAJECTORY_VARIABLES:
        if name == "mode":
            row = np.searchsorted(time, grid, side="right") - 1
            ok = (row >= 0) & (grid <= time[-1])
            mode = np.full(grid.shape, MISSING_INT, dtype=np.int8)
            mode[ok] = np.asarray(run.series["mode"])[row[ok]]
            out[name] = mode
        else:
            out[name] = np.interp(grid, time, np.asarray(run.series[name], dtype=float),
                                  left=np.nan, right=np.nan)
    return out


def failed_record(exc: BaseException, wall_time: float = math.nan) -> dict[str, Any]:
    """The record of a run that raised ``exc``: no metrics, ``status = "failed"`` and the
    message ``"TypeName: text"`` on one line."""
    record = _no_metrics(FAILED, " ".join(f"{type(exc).__name__}: {exc}".split()))
    record["wall_time"] = wall_time
    return record


def evaluate_point(values: Mapping[str, Any], runner: Runner = run_result,
                   time_grid: np.ndarray | None = None,
                   max_output: float = DEFAULT_MAX_OUTPUT) -> dict[str, Any]:
    """Run one sweep point (a full parameter mapping) and return its metrics record.

    Any exception of the run gives ``status = "failed"`` with the message (see
    :func:`failed_record`); so does a point whose estimated output is over ``max_output``
    bytes (:func:`shaftpad.model.work.check_output_size`), before it runs. With
    ``time_grid`` the record also holds ``"trajectory"`` (:data:`TRAJECTORY_VARIABLES`
    resampled on the grid) for a completed run.
    """
    start = _time.perf_counter()
    try:
        params = Parameters.from_mapping(values, source="sweep point")
        check_output_size(params, max_output)
        run = runner(params)
        record = run_metrics(run)
        if time_grid is not None:
            record["trajectory"] = _resample(_Run(run), np.asarray(time_grid, dtype=float))
    except Exception as exc:  # a point's failure is data, not a crash
        return failed_record(exc, _time.perf_counter() - start)
    record["wall_time"] = _time.perf_counter() - start
    return record
