"""Parameter sweeps: every combination of some grids, on a local process pool or on dask.

A sweep runs :func:`shaftpad.simulate` once per point of the Cartesian product of one grid
per swept parameter and reduces each result Dataset to the summary metrics of
:data:`METRICS` (stick phases from the event table, the pressure peak, contact loss, final
wear and shaft speed, …). The sweep Dataset has one dimension per swept parameter, named as
the parameter, the metrics as variables on those dimensions, and the base parameters as
global attributes with ``kind = "sweep"``. With ``trajectories=True`` it also holds the
one-dimensional time series of every run on a common time grid.

Execution: in this process (``workers=1``), on a local process pool (``workers=N``, the
default is one worker per core) or on a dask.distributed cluster (``scheduler=`` an address
or a :class:`distributed.Client`). A run that raises :class:`~shaftpad.SimulationError` or
:class:`~shaftpad.ParameterError` is recorded with ``status = "failed"`` and its message;
the sweep goes on. The output netCDF is rewritten atomically at checkpoints (at most every
:data:`CHECKPOINT_INTERVAL` seconds and at the end, also on an interrupt), so it is never
half-written; unfinished runs have ``status = "pending"``. Running the same sweep again
with the same output file resumes: stored runs (completed or failed) are not recomputed.

Grid syntax (command line ``--grid`` and the ``[sweep]`` table of a case file):
``NAME=V1,V2,...`` (values read as TOML scalars) or ``NAME=START:STOP:COUNT`` (COUNT
evenly spaced values including both ends).
"""

from __future__ import annotations

import functools
import math
import multiprocessing
import os
import sys
import time as _time
import uuid
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import xarray as xr

from shaftpad.io.dataset import (
    VARIABLES,
    coordinate_attrs,
    mode_intervals,
    netcdf_attr,
    write_netcdf,
)
from shaftpad.io.provenance import parameters_doc, provenance_attrs, python_history
from shaftpad.model.modes import FLAG_MEANINGS, FLAG_VALUES, Mode
from shaftpad.model.parameters import (
    CaseFileError,
    ParameterError,
    Parameters,
    parse_value,
    read_case_toml,
)
from shaftpad.model.switching import SimulationError, output_times
from shaftpad.simulation import simulate

__all__ = [
    "Axis",
    "CHECKPOINT_INTERVAL",
    "METRICS",
    "TRAJECTORY_VARIABLES",
    "evaluate_point",
    "parse_grid",
    "point_parameters",
    "read_sweep_case",
    "run_metrics",
    "run_sweep",
    "stick_intervals",
]

#: seconds between two checkpoint writes of the output file (also written at the end)
CHECKPOINT_INTERVAL = 10.0
#: a checkpoint may take at most this fraction of the sweep's time (slow, large files)
CHECKPOINT_SHARE = 0.1
#: seconds between two redraws of the progress bar on a terminal
PROGRESS_REFRESH = 0.2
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

#: a runner: parameters in, a result Dataset of the schema of :mod:`shaftpad.io.dataset` out
Runner = Callable[[Parameters], xr.Dataset]


# --- grids ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Axis:
    """One swept parameter and its values (a dimension of the sweep Dataset)."""

    name: str
    values: tuple[Any, ...]

    def __post_init__(self) -> None:
        if self.name not in Parameters.names():
            raise ParameterError(f"--grid: unknown parameter {self.name!r}; known parameters: "
                                 + ", ".join(Parameters.names()))
        if not self.values:
            raise ParameterError(f"--grid {self.name}: no values")
        if len(set(self.values)) != len(self.values):
            raise ParameterError(f"--grid {self.name}: repeated values in {list(self.values)}")

    def validated(self, base: Parameters) -> Axis:
        """The values as the parameter stores them (ints of float parameters become floats);
        a value invalid on the base parameters raises :class:`ParameterError` now."""
        cleaned = []
        for value in self.values:
            try:
                cleaned.append(getattr(base.replace(**{self.name: value}), self.name))
            except ParameterError as exc:
                raise ParameterError(f"--grid {self.name}: {exc}") from None
        return Axis(self.name, tuple(cleaned))


def _scalar(text: str, where: str) -> Any:
    """A TOML scalar (number, boolean, quoted string) or a bare word taken as a string."""
    text = text.strip()
    if not text:
        raise ParameterError(f"{where}: empty value")
    value = parse_value(text)
    if isinstance(value, list | dict):
        raise ParameterError(f"{where}: {text!r} is not a single value")
    return value


def _range(name: str, text: str) -> tuple[Any, ...]:
    where = f"--grid {name}={text}"
    parts = text.split(":")
    if len(parts) != 3:
        raise ParameterError(f"{where}: a range is START:STOP:COUNT, e.g. {name}=0:0.1:11")
    start, stop, count = (_scalar(p, where) for p in parts)
    for label, v in (("START", start), ("STOP", stop)):
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ParameterError(f"{where}: {label} = {v!r} must be a finite number")
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ParameterError(f"{where}: COUNT = {count!r} must be an integer >= 1")
    if count == 1 and start != stop:
        raise ParameterError(f"{where}: COUNT = 1 needs START = STOP")
    values = np.linspace(start, stop, count)
    if isinstance(start, int) and isinstance(stop, int):
        if not np.allclose(values, np.round(values)):
            raise ParameterError(f"{where}: integer START and STOP give non-integer values "
                                 f"{values.tolist()}; choose COUNT so that the step is whole")
        return tuple(int(v) for v in np.round(values))
    # 12 significant digits: 0.2:0.8:7 gives 0.3, not 0.30000000000000004, so that a value
    # can be selected (ds.sel(m0=0.3)) and matched on resume as the user wrote it
    return tuple(float(f"{v:.12g}") for v in values)


def parse_grid(text: str) -> Axis:
    """Parse ``NAME=V1,V2,...`` or ``NAME=START:STOP:COUNT`` into an :class:`Axis`.

    >>> parse_grid("k_z=0:0.1:3").values
    (0.0, 0.05, 0.1)
    >>> parse_grid("friction=hybrid,regularized").values
    ('hybrid', 'regularized')
    """
    name, sep, raw = text.partition("=")
    name, raw = name.strip(), raw.strip()
    if not sep or not name or not raw:
        raise ParameterError(f"--grid expects NAME=V1,V2,... or NAME=START:STOP:COUNT, "
                             f"got {text!r}")
    if ":" in raw and "," not in raw and not raw.startswith(('"', "'")):
        return Axis(name, _range(name, raw))
    return Axis(name, tuple(_scalar(v, f"--grid {text}") for v in raw.split(",")))


def _grid_from_toml(name: str, value: Any, where: str) -> Axis:
    if isinstance(value, list):
        if any(isinstance(v, list | dict) for v in value):
            raise CaseFileError(f"{where}: [sweep] {name} must be a list of single values")
        return Axis(name, tuple(value))
    if isinstance(value, str):
        return parse_grid(f"{name}={value}")
    raise CaseFileError(f"{where}: [sweep] {name} = {value!r} must be a list of values or a "
                        "string 'START:STOP:COUNT'")


def read_sweep_case(path: str | Path) -> tuple[dict[str, Any], list[Axis]]:
    """Read a sweep case file: flat ``name = value`` pairs and an optional ``[sweep]`` table.

    The ``[sweep]`` table gives one grid per swept parameter, as a TOML list
    (``k_z = [0.0, 0.05, 0.1]``) or a range string (``m0 = "0.3:0.7:9"``). Returns the flat
    part (for :meth:`Parameters.from_mapping`) and the grids, in file order. A plain case
    file (no table) gives no grids. Nothing is evaluated as Python.
    """
    path = Path(path)
    values = read_case_toml(path)
    sweep = values.pop("sweep", {})
    tables = [k for k, v in values.items() if isinstance(v, dict)]
    if tables or not isinstance(sweep, dict):
        bad = tables[0] if tables else "sweep"
        raise CaseFileError(f"case file '{path}': unexpected table or value [{bad}]; give "
                            "parameters as 'name = value' pairs and grids in a [sweep] table")
    try:
        axes = [_grid_from_toml(k, v, f"case file '{path}'") for k, v in sweep.items()]
    except ParameterError as exc:
        raise CaseFileError(f"{path}: {exc}") from None
    return values, axes


def merge_axes(case_axes: Sequence[Axis], cli_axes: Sequence[Axis],
               fixed: Iterable[str] = ()) -> list[Axis]:
    """The grids of a sweep: the case file's, replaced by name by the command line's, minus
    the parameters fixed by ``--set`` (``fixed``); new command-line grids come last."""
    fixed = set(fixed)
    names = [a.name for a in cli_axes]
    for name in names:
        if names.count(name) > 1:
            raise ParameterError(f"--grid {name} is given more than once")
        if name in fixed:
            raise ParameterError(f"parameter {name!r} is given both by --grid and --set")
    cli = {a.name: a for a in cli_axes}
    axes = [cli.pop(a.name, a) for a in case_axes if a.name not in fixed]
    return axes + list(cli.values())


# --- metrics of one run --------------------------------------------------------------------


def stick_intervals(ds: xr.Dataset) -> list[tuple[float, float]]:
    """The stick phases (start, end) of a result Dataset, from its event table
    (:func:`shaftpad.io.dataset.mode_intervals`)."""
    return [(a, b) for a, b, m in mode_intervals(ds, keep_empty=True) if m is Mode.STICK]


def _final_mode(ds: xr.Dataset) -> int:
    after = ds["event_mode_after"].values
    return int(after[-1]) if after.size else int(ds["mode"].values[0])


def run_metrics(ds: xr.Dataset) -> dict[str, Any]:
    """The summary metrics of :data:`METRICS` (except ``wall_time``) of one result Dataset.

    Stick phases come from the event table (:func:`stick_intervals`; phases of zero length
    are not counted), so a stick shorter than the output step is not missed; ``p_max`` is
    the largest pressure on the output rows (the uniform grid plus every switch time).
    ``contact_loss_time`` is the time of the last switch if the run ends separated (p = 0,
    eqs. (8), (10), (14)): the contact loss caused by wear (18) in the paper's Section 3.
    """
    time = ds["time"].values
    if time.size == 0:
        raise SimulationError("the result has no output times")
    sticks = [(a, b) for a, b in stick_intervals(ds) if b > a]
    pressure = ds["pressure"].values
    i_max = int(np.argmax(pressure))
    loss = math.nan
    if _final_mode(ds) == Mode.SEPARATED:
        events = ds["event_time"].values
        loss = float(events[-1]) if events.size else float(time[0])
    return {
        "n_stick": len(sticks),
        "stick_time": float(sum(b - a for a, b in sticks)),
        "first_stick_start": sticks[0][0] if sticks else math.nan,
        "p_max": float(pressure[i_max]),
        "p_max_time": float(time[i_max]),
        "contact_loss_time": loss,
        "final_wear": float(ds["wear"].values[-1]),
        "final_omega1": float(ds["omega1"].values[-1]),
        "n_events": int(ds.sizes["event"]),
        "status": COMPLETED,
        "message": "",
    }


def _no_metrics(status: str, message: str) -> dict[str, Any]:
    record: dict[str, Any] = {}
    for name, (_, kind) in METRICS.items():
        record[name] = {"f": math.nan, "i": MISSING_INT, "s": ""}[kind]
    record.update(status=status, message=message)
    return record


def _resample(ds: xr.Dataset, grid: np.ndarray) -> dict[str, np.ndarray]:
    """The 1-D time series of ``ds`` on ``grid`` (linear; the mode of the row at or before
    each grid time); NaN (mode -1) outside the run's time span."""
    time = ds["time"].values
    out = {}
    for name in TRAJECTORY_VARIABLES:
        if name == "mode":
            row = np.searchsorted(time, grid, side="right") - 1
            ok = (row >= 0) & (grid <= time[-1])
            mode = np.full(grid.shape, MISSING_INT, dtype=np.int8)
            mode[ok] = ds["mode"].values[row[ok]]
            out[name] = mode
        else:
            out[name] = np.interp(grid, time, ds[name].values, left=np.nan, right=np.nan)
    return out


def evaluate_point(values: Mapping[str, Any], runner: Runner = simulate,
                   time_grid: np.ndarray | None = None) -> dict[str, Any]:
    """Run one sweep point (a full parameter mapping) and return its metrics record.

    A :class:`SimulationError` or :class:`ParameterError` gives ``status = "failed"`` with
    the message; with ``time_grid`` the record also holds ``"trajectory"``
    (:data:`TRAJECTORY_VARIABLES` resampled on the grid) for a completed run.
    """
    start = _time.perf_counter()
    try:
        params = Parameters.from_mapping(values, source="sweep point")
        ds = runner(params)
        record = run_metrics(ds)
        if time_grid is not None:
            record["trajectory"] = _resample(ds, np.asarray(time_grid, dtype=float))
    except (SimulationError, ParameterError) as exc:
        record = _no_metrics(FAILED, " ".join(f"{type(exc).__name__}: {exc}".split()))
    record["wall_time"] = _time.perf_counter() - start
    return record


# --- the sweep Dataset ---------------------------------------------------------------------


def _time_grid(base: Parameters, axes: Sequence[Axis]) -> np.ndarray:
    """The common output grid: the base output step up to the largest t_end of the sweep."""
    swept = {a.name: a.values for a in axes}
    t_end = max(swept.get("t_end", (base.t_end,)))
    step = min(swept.get("output_step", (base.output_step,)))
    return output_times(base.replace(t_end=t_end, output_step=min(step, t_end)))


class _Table:
    """The arrays of a sweep being filled in, and the Dataset built from them."""

    def __init__(self, base: Parameters, axes: Sequence[Axis],
                 time_grid: np.ndarray | None) -> None:
        self.base, self.axes, self.time_grid = base, list(axes), time_grid
        self.shape = tuple(len(a.values) for a in axes)
        dtypes = {"f": float, "i": np.int32, "s": object}
        self.data = {}
        for name, (_, kind) in METRICS.items():
            fill = {"f": np.nan, "i": MISSING_INT, "s": ""}[kind]
            self.data[name] = np.full(self.shape, fill, dtype=dtypes[kind])
        self.data["status"][...] = PENDING
        self.traj = {}
        if time_grid is not None:
            for name in TRAJECTORY_VARIABLES:
                if name == "mode":
                    arr = np.full(self.shape + time_grid.shape, MISSING_INT, dtype=np.int8)
                else:
                    arr = np.full(self.shape + time_grid.shape, np.nan)
                self.traj[name] = arr

    def points(self) -> Iterator[tuple[tuple[int, ...], dict[str, Any]]]:
        """(index, full parameter mapping) of every point, in C order."""
        base = self.base.as_dict()
        for index in np.ndindex(*self.shape):
            point = {a.name: a.values[i] for a, i in zip(self.axes, index, strict=True)}
            yield index, {**base, **point}

    def store(self, index: tuple[int, ...], record: Mapping[str, Any]) -> None:
        for name in METRICS:
            self.data[name][index] = record[name]
        for name, series in record.get("trajectory", {}).items():
            self.traj[name][index] = series

    def status(self, index: tuple[int, ...]) -> str:
        return str(self.data["status"][index])

    def counts(self) -> dict[str, int]:
        status = self.data["status"]
        return {s: int(np.count_nonzero(status == s)) for s in (COMPLETED, FAILED, PENDING)}

    def dataset(self) -> xr.Dataset:
        from shaftpad import __version__

        dims = tuple(a.name for a in self.axes)
        coords: dict[str, Any] = {
            a.name: (a.name, np.asarray(a.values),
                     {"long_name": Parameters.describe(a.name), "units": "1"})
            for a in self.axes}
        data_vars: dict[str, Any] = {}
        for name, (long_name, kind) in METRICS.items():
            attrs = {"long_name": long_name}
            if kind != "s":
                attrs["units"] = "s" if name == "wall_time" else "1"
            if kind == "i":
                attrs["comment"] = f"{MISSING_INT}: no value (run failed or pending)"
            data_vars[name] = (dims, self.data[name], attrs)
        if self.time_grid is not None:
            coords["time"] = ("time", self.time_grid, coordinate_attrs()["time"])
            for name, arr in self.traj.items():
                long_name, units, symbol = VARIABLES[name]
                attrs = {"long_name": long_name, "units": units, "symbol": symbol}
                if name == "mode":
                    attrs.update(flag_values=np.array(FLAG_VALUES, dtype=np.int8),
                                 flag_meanings=FLAG_MEANINGS,
                                 comment=f"{MISSING_INT}: no value (outside the run, failed "
                                         "or pending)")
                data_vars[name] = (dims + ("time",), arr, attrs)
        counts = self.counts()
        attrs: dict[str, Any] = {
            "title": "shaftpad parameter sweep: thermoelastic frictional contact of a shaft "
                     "and a braking pad",
            "kind": "sweep",
            "Conventions": "CF-1.10",
            "method": "fv",
            "shaftpad_version": __version__,
            **provenance_attrs(python_history("shaftpad.analysis.sweep.run_sweep(...)")),
            "parameters_doc": parameters_doc(Parameters),
            "swept_parameters": " ".join(dims),
            "trajectories": int(self.time_grid is not None),
            "n_runs": int(np.prod(self.shape)),
            "n_completed": counts[COMPLETED],
            "n_failed": counts[FAILED],
            "n_pending": counts[PENDING],
        }
        attrs.update({k: netcdf_attr(v) for k, v in self.base.as_dict().items()
                      if k not in dims})
        return xr.Dataset(data_vars=data_vars, coords=coords, attrs=attrs)

    def reuse(self, old: xr.Dataset, path: Path, retry_failed: bool) -> int:
        """Copy the finished runs of an earlier sweep ``old`` (file ``path``) that are points
        of this one; returns how many. A different sweep in the file is an error."""
        if old.attrs.get("kind") != "sweep":
            raise ParameterError(f"output '{path}' exists and is not a sweep file; choose "
                                 "another -o PATH or remove it")
        dims = [a.name for a in self.axes]
        old_dims = str(old.attrs.get("swept_parameters", "")).split()
        if old_dims != dims:
            raise ParameterError(f"output '{path}' holds a sweep over {old_dims}, not {dims}; "
                                 "choose another -o PATH or remove it")
        for name, value in self.base.as_dict().items():
            if name in dims:
                continue
            stored = old.attrs.get(name)
            stored = stored.item() if isinstance(stored, np.generic) else stored
            if stored != netcdf_attr(value):
                raise ParameterError(
                    f"output '{path}' holds a sweep with {name} = {stored!r}, not {value!r}; "
                    "choose another -o PATH or remove it")
        with_traj = self.time_grid is not None
        if with_traj and not (int(old.attrs.get("trajectories", 0)) and "time" in old.coords
                              and np.array_equal(old["time"].values, self.time_grid)):
            return 0  # the stored runs lack the requested time series: compute again
        where = [{v: i for i, v in enumerate(old[name].values.tolist())} for name in dims]
        keep = (COMPLETED,) if retry_failed else (COMPLETED, FAILED)
        status = old["status"].values
        reused = 0
        for index in np.ndindex(*self.shape):
            key = [a.values[i] for a, i in zip(self.axes, index, strict=True)]
            try:
                old_index = tuple(w[v] for w, v in zip(where, key, strict=True))
            except KeyError:
                continue
            if str(status[old_index]) not in keep:
                continue
            for name in METRICS:
                value = old[name].values[old_index]
                self.data[name][index] = str(value) if METRICS[name][1] == "s" else value
            for name in self.traj:
                self.traj[name][index] = old[name].values[old_index]
            reused += 1
        return reused


def point_parameters(ds: xr.Dataset, **point: Any) -> Parameters:
    """The parameters of one point of a sweep Dataset: base attributes plus the coordinates
    named in ``point`` (one value per swept parameter, e.g. ``k_z=0.1, m0=0.5``)."""
    dims = str(ds.attrs["swept_parameters"]).split()
    missing = [d for d in dims if d not in point]
    if missing:
        raise ParameterError(f"point_parameters: give a value for {missing}")
    values = {k: v for k, v in ds.attrs.items() if k in Parameters.names()}
    for name in dims:
        values[name] = ds[name].sel({name: point[name]}).item()
    return Parameters.from_mapping(values, source="sweep Dataset")


# --- progress ------------------------------------------------------------------------------


class Progress:
    """A one-line progress bar on ``stream``: runs done, failed, throughput and time left.

    On a terminal the line is redrawn in place; otherwise a line is printed at every tenth
    of the sweep.
    """

    def __init__(self, total: int, done: int, failed: int, stream: TextIO | None,
                 width: int = 28) -> None:
        self.total, self.done, self.failed, self.stream, self.width = total, done, failed, \
            stream, width
        self.start_done, self.start = done, _time.perf_counter()
        self.tty = bool(stream is not None and getattr(stream, "isatty", lambda: False)())
        self.last_draw, self.last_tenth = -math.inf, 10 * done // max(total, 1)

    def update(self, failed: bool) -> None:
        self.done += 1
        self.failed += int(failed)
        now = _time.perf_counter()
        tenth = 10 * self.done // max(self.total, 1)
        if self.tty and (now - self.last_draw >= PROGRESS_REFRESH or self.done == self.total):
            self.draw(end="")
            self.last_draw = now
        elif not self.tty and tenth > self.last_tenth:
            self.draw(end="\n")
            self.last_tenth = tenth

    def line(self) -> str:
        elapsed = _time.perf_counter() - self.start
        ran = self.done - self.start_done
        rate = ran / elapsed if elapsed > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else math.nan
        filled = self.width * self.done // max(self.total, 1)
        eta = "--:--" if math.isnan(left) else _clock(left)
        return (f"sweep [{'#' * filled}{'.' * (self.width - filled)}] "
                f"{self.done}/{self.total} runs, {self.failed} failed, "
                f"{rate:.2f} runs/s, {eta} left")

    def draw(self, end: str) -> None:
        if self.stream is None:
            return
        prefix = "\r" if self.tty else ""
        self.stream.write(prefix + self.line() + end)
        self.stream.flush()

    def close(self) -> None:
        """End the bar with a summary: runs computed now, reused from the file, time."""
        if self.stream is None:
            return
        ran = self.done - self.start_done
        elapsed = _time.perf_counter() - self.start
        self.stream.write(("\n" if self.tty and ran else "")
                          + f"sweep: {ran} runs computed in {elapsed:.1f} s, "
                          f"{self.start_done} taken from the output file, "
                          f"{self.done}/{self.total} done, {self.failed} failed\n")
        self.stream.flush()


def _clock(seconds: float) -> str:
    seconds = int(round(seconds))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


# --- execution -----------------------------------------------------------------------------


Job = Callable[[Mapping[str, Any]], dict[str, Any]]
Task = tuple[tuple[int, ...], dict[str, Any]]


def _run_serial(tasks: Sequence[Task], job: Job) -> Iterator[tuple[tuple[int, ...], dict]]:
    for index, values in tasks:
        yield index, job(values)


def _run_pool(tasks: Sequence[Task], job: Job,
              workers: int) -> Iterator[tuple[tuple[int, ...], dict]]:
    # forkserver: children fork from a clean server (no inherited threads or open files)
    # that has imported shaftpad once, so a worker starts in milliseconds.
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["shaftpad.analysis.sweep"])
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx)
    try:
        futures = {pool.submit(job, values): index for index, values in tasks}
        for future in as_completed(futures):
            yield futures[future], future.result()
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _run_dask(tasks: Sequence[Task], job: Job,
              scheduler: Any) -> Iterator[tuple[tuple[int, ...], dict]]:
    from distributed import Client  # noqa: PLC0415  (only when a cluster is asked for)
    from distributed import as_completed as dask_completed  # noqa: PLC0415

    client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
    token = uuid.uuid4().hex[:12]
    keys = [f"shaftpad-sweep-{token}-{n}" for n in range(len(tasks))]
    index_of = {key: index for key, (index, _) in zip(keys, tasks, strict=True)}
    futures = client.map(job, [values for _, values in tasks], key=keys, pure=False)
    try:
        for future in dask_completed(futures):
            yield index_of[future.key], future.result()
    finally:
        client.cancel(futures)
        if client is not scheduler:
            client.close()


def _check_workers(workers: int | None) -> int:
    if workers is None:
        return max(1, os.cpu_count() or 1)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ParameterError(f"--workers = {workers!r} must be an integer >= 1")
    return workers


def run_sweep(
    base: Parameters,
    axes: Sequence[Axis],
    output: str | os.PathLike[str] | None = None,
    *,
    workers: int | None = None,
    scheduler: Any = None,
    trajectories: bool = False,
    retry_failed: bool = False,
    runner: Runner = simulate,
    progress: TextIO | None = sys.stderr,
    checkpoint_interval: float = CHECKPOINT_INTERVAL,
) -> xr.Dataset:
    """Run every combination of the grids ``axes`` around ``base``; return the sweep Dataset.

    Parameters
    ----------
    base
        The parameters of every run, except the swept ones.
    axes
        One :class:`Axis` per swept parameter (see :func:`parse_grid`); each becomes a
        dimension of the result, in this order.
    output
        netCDF file written at checkpoints and at the end (atomically). If it holds the
        same sweep (same swept names, same base parameters), its finished runs are reused.
    workers
        Local execution: 1 runs in this process, N > 1 on a pool of N processes; default
        one per core. Ignored when ``scheduler`` is given.
    scheduler
        A dask.distributed scheduler address (``"tcp://host:8786"``) or a ``Client``.
    trajectories
        Also keep the 1-D time series (:data:`TRAJECTORY_VARIABLES`) of every run on the
        common grid (the base output step up to the largest ``t_end``).
    retry_failed
        Recompute the stored runs that failed (by default they are kept).
    runner
        The function run per point (default :func:`shaftpad.simulate`); it must be
        picklable (module level) for the process pool.
    progress
        Stream for the progress bar (default stderr); None for silence.
    """
    if not axes:
        raise ParameterError("a sweep needs at least one grid: --grid NAME=V1,V2,...")
    names = [a.name for a in axes]
    for name in names:
        if names.count(name) > 1:
            raise ParameterError(f"--grid {name} is given more than once")
    axes = [a.validated(base) for a in axes]
    n_workers = _check_workers(workers) if scheduler is None else 0
    grid = _time_grid(base, axes) if trajectories else None
    table = _Table(base, axes, grid)
    path = Path(output) if output is not None else None
    if path is not None and path.exists():
        table.reuse(xr.load_dataset(path), path, retry_failed)
    tasks = [(index, values) for index, values in table.points()
             if table.status(index) == PENDING]
    counts = table.counts()
    bar = Progress(int(np.prod(table.shape)), counts[COMPLETED] + counts[FAILED],
                   counts[FAILED], progress)
    job = functools.partial(evaluate_point, runner=runner, time_grid=grid)
    if scheduler is not None:
        results = _run_dask(tasks, job, scheduler)
    elif n_workers == 1 or len(tasks) <= 1:
        results = _run_serial(tasks, job)
    else:
        results = _run_pool(tasks, job, min(n_workers, len(tasks)))
    last_write, write_cost, dirty = _time.perf_counter(), 0.0, False
    try:
        for index, record in results:
            table.store(index, record)
            bar.update(record["status"] == FAILED)
            dirty = True
            now = _time.perf_counter()
            if path is not None and now - last_write >= max(checkpoint_interval,
                                                            write_cost / CHECKPOINT_SHARE):
                write_netcdf(table.dataset(), path)
                last_write = _time.perf_counter()
                write_cost, dirty = last_write - now, False
    finally:
        results.close()
        bar.close()
        if path is not None and (dirty or not path.exists()):
            write_netcdf(table.dataset(), path)
    return table.dataset()
