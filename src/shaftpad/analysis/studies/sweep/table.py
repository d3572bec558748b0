"""The result table of a sweep: arrays filled in run by run, the sweep Dataset, resume.

The sweep Dataset has one dimension per swept parameter, named as the parameter, the
metrics of :data:`~shaftpad.analysis.studies.sweep.metrics.METRICS` as variables on those
dimensions, and the base parameters as global attributes with ``kind = "sweep"``. With
trajectories it also holds the one-dimensional time series of every run on a common time
grid. Unfinished runs have ``status = "pending"``; an earlier sweep file of the same sweep
gives back its finished runs (:meth:`Table.reuse`).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from shaftpad.analysis.studies.sweep.grid import Axis
from shaftpad.analysis.studies.sweep.metrics import (
    COMPLETED,
    FAILED,
    METRICS,
    MISSING_INT,
    PENDING,
    TRAJECTORY_VARIABLES,
)
from shaftpad.io.dataset import netcdf_attr, upgrade_time_coordinate
from shaftpad.io.sweep_dataset import sweep_dataset
from shaftpad.model.parameters import ParameterError, Parameters
from shaftpad.model.run import output_times

__all__ = ["Table", "grid_span", "point_parameters", "read_sweep_file", "time_grid"]


def grid_span(base: Parameters, axes: Sequence[Axis]) -> tuple[float, float]:
    """(t_end, output_step) of the common time grid: the largest t_end of the sweep and the
    smallest output step (at most that t_end)."""
    swept = {a.name: a.values for a in axes}
    t_end = max(swept.get("t_end", (base.t_end,)))
    step = min(swept.get("output_step", (base.output_step,)))
    return t_end, min(step, t_end)


def time_grid(base: Parameters, axes: Sequence[Axis]) -> np.ndarray:
    """The common output grid: the base output step up to the largest t_end of the sweep."""
    t_end, step = grid_span(base, axes)
    return output_times(base.replace(t_end=t_end, output_step=step))


def read_sweep_file(path: Path) -> xr.Dataset:
    """The earlier sweep in ``path``; :class:`ParameterError` if it cannot be read as one."""
    try:
        return upgrade_time_coordinate(xr.load_dataset(path))
    except (OSError, ValueError, RuntimeError) as exc:
        raise ParameterError(f"output '{path}' exists and is not a readable netCDF sweep file "
                             f"({type(exc).__name__}); choose another -o PATH or remove "
                             "it") from None


class Table:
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
        """The sweep Dataset of the runs so far (:mod:`shaftpad.io.sweep_dataset`)."""
        return sweep_dataset([(a.name, np.asarray(a.values)) for a in self.axes], self.base,
                             METRICS, self.data, self.counts(), MISSING_INT, self.time_grid,
                             self.traj)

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
        status = old["status"].values
        finished = np.isin(status.astype(str), (COMPLETED, FAILED))
        with_traj = self.time_grid is not None
        if with_traj and finished.any() and not (
                int(old.attrs.get("trajectories", 0)) and "tau" in old.coords
                and np.array_equal(old["tau"].values, self.time_grid)):
            raise ParameterError(f"output '{path}' holds {int(finished.sum())} finished runs "
                                 "without trajectories on this time grid: rewriting it would "
                                 "drop them; choose another -o PATH")
        self._check_contains(old, finished, path)
        where = [{v: i for i, v in enumerate(old[name].values.tolist())} for name in dims]
        keep = (COMPLETED,) if retry_failed else (COMPLETED, FAILED)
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


    def _check_contains(self, old: xr.Dataset, finished: np.ndarray, path: Path) -> None:
        """ParameterError unless every finished run of ``old`` is a point of this sweep: a
        smaller grid would rewrite the file without them."""
        ours = [set(a.values) for a in self.axes]
        coords = [old[a.name].values.tolist() for a in self.axes]
        outside = [index for index in zip(*np.nonzero(finished), strict=True)
                   if any(c[i] not in values for c, i, values in zip(coords, index, ours,
                                                                     strict=True))]
        if outside:
            first = ", ".join(f"{a.name}={c[i]}" for a, c, i in zip(self.axes, coords,
                                                                    outside[0], strict=True))
            raise ParameterError(
                f"output '{path}' holds {len(outside)} finished runs outside the new grid "
                f"(first: {first}): a resume never drops them; give a grid that contains "
                "them, or another -o PATH")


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
