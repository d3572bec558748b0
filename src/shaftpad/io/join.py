"""Pieces of one run joined into one result: a run and its continuations by
``shaftpad run --restart-from`` (:func:`join_results`, ``shaftpad join``).

A continuation starts with the row its source ended on, so the joined rows are the first
piece's and every later piece's but its first row; the events are concatenated; the counts
of work (steps, evaluations, restarts, wall time) are summed; ``t_end``, ``status`` and
``stop`` are the last piece's. Pieces are joined only if each starts where the one before
ends, with the same state there, and with the same parameters but ``t_end`` and the changes
the continuation records in ``restart_changes`` (given on purpose with ``--set``).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import xarray as xr

from shaftpad.io.dataset import netcdf_attr, upgrade_time_coordinate
from shaftpad.io.files import check_input_file
from shaftpad.io.provenance import date_created
from shaftpad.model.parameters import ParameterError, Parameters

__all__ = ["JOIN_STATE", "SUMMED_ATTRS", "join_results", "restart_attrs"]

#: variables that must agree at the joining row: the state a continuation starts from
JOIN_STATE = ("phi1", "omega1", "phi2", "omega2", "slip_velocity", "wear", "theta", "mode")
#: attributes that count a piece's work: summed over the pieces
SUMMED_ATTRS = ("n_events", "n_restarts", "n_steps", "n_residual_evals", "n_jacobian_evals",
                "wall_time")
#: relative tolerance of the joining state: a continuation stores its start state as read
#: from its source's last row, in double precision (float32 files round it to 6e-8)
JOIN_RTOL = 1e-6


def restart_attrs(source: str | os.PathLike[str], time: float,
                  changes: Mapping[str, tuple[Any, Any]]) -> dict[str, Any]:
    """The attributes of a run continued from the result ``source`` at ``time``, with the
    parameters changed on purpose, {name: (the source's, this run's)}."""
    return {"restart_from": os.fspath(source), "restart_time": float(time),
            "restart_changes": "; ".join(f"{name}: {old!r} -> {new!r}"
                                         for name, (old, new) in changes.items())}


def _changed(ds: xr.Dataset) -> set[str]:
    text = str(ds.attrs.get("restart_changes", ""))
    return {item.split(":", 1)[0].strip() for item in text.split(";") if item.strip()}


def _check_pair(a: xr.Dataset, b: xr.Dataset, name_a: str, name_b: str) -> None:
    """ParameterError with one line unless ``b`` continues ``a``."""
    where = f"cannot join '{name_b}' after '{name_a}'"
    for ds, name in ((a, name_a), (b, name_b)):
        if ds.attrs.get("kind") is not None or "method" not in ds.attrs or not ds.sizes.get(
                "tau", 0):
            raise ParameterError(f"cannot join '{name}': not the result of a shaftpad run "
                                 "with rows")
    if a.attrs["method"] != b.attrs["method"] or a.sizes.get("r") != b.sizes.get("r"):
        raise ParameterError(f"{where}: method {a.attrs['method']} with {a.sizes.get('r')} "
                             f"cells, then {b.attrs['method']} with {b.sizes.get('r')}")
    if set(a.data_vars) != set(b.data_vars):
        extra = sorted(set(a.data_vars) ^ set(b.data_vars))
        raise ParameterError(f"{where}: one holds '{extra[0]}', the other not")
    end, start = float(a.tau[-1]), float(b.tau[0])
    if end != start:
        raise ParameterError(f"{where}: the first ends at tau = {end!r}, the second starts at "
                             f"tau = {start!r}; they are not contiguous")
    free = {"t_end", *_changed(b)}
    for key in Parameters.names():
        if key in free or key not in a.attrs or key not in b.attrs:
            continue
        x, y = (getattr(v, "item", lambda v=v: v)() for v in (a.attrs[key], b.attrs[key]))
        if x != y:
            raise ParameterError(f"{where}: {key} = {x!r}, then {y!r} (not a change recorded "
                                 "by the restart)")
    for var in JOIN_STATE:
        if var not in a.variables:
            continue
        x, y = a[var].isel(tau=-1).values, b[var].isel(tau=0).values
        if not np.allclose(x, y, rtol=JOIN_RTOL, atol=JOIN_RTOL):
            raise ParameterError(f"{where}: '{var}' differs at tau = {end!r}; the second does "
                                 "not continue the first")


def join_results(pieces: Sequence[xr.Dataset | str | os.PathLike[str]]) -> xr.Dataset:
    """One result from a run and its continuations, in time order (see the module
    docstring); a ParameterError with one line names the first pair that does not join."""
    names = [os.fspath(p) if not isinstance(p, xr.Dataset) else f"piece {k + 1}"
             for k, p in enumerate(pieces)]
    datasets = [upgrade_time_coordinate(
        p if isinstance(p, xr.Dataset) else xr.load_dataset(check_input_file(p, "join")))
        for p in pieces]
    if len(datasets) < 2:
        raise ParameterError(f"join needs at least two results, got {len(datasets)}")
    for k in range(len(datasets) - 1):
        _check_pair(datasets[k], datasets[k + 1], names[k], names[k + 1])
    first, last = datasets[0], datasets[-1]
    on_tau = [n for n in first.variables if "tau" in first[n].dims and n != "tau"]
    on_event = [n for n in first.variables if "event" in first[n].dims]
    parts = [first[on_tau]] + [ds[on_tau].isel(tau=slice(1, None)) for ds in datasets[1:]]
    rows = xr.concat(parts, dim="tau", data_vars="all", coords="minimal", compat="override",
                     join="exact")
    events = xr.concat([ds[on_event] for ds in datasets], dim="event", data_vars="all",
                       coords="minimal", compat="override")
    static = first.drop_vars([*on_tau, *on_event, "tau"])
    joined = xr.merge([static, rows, events], combine_attrs="override")
    attrs = dict(first.attrs)
    for key in SUMMED_ATTRS:
        if all(key in ds.attrs for ds in datasets):
            attrs[key] = netcdf_attr(sum(ds.attrs[key] for ds in datasets))
    for key in ("t_end", "status", "stop"):
        if key in last.attrs:
            attrs[key] = last.attrs[key]
    changes = [f"at tau = {float(ds.tau[0])!r}: {ds.attrs['restart_changes']}"
               for ds in datasets[1:] if ds.attrs.get("restart_changes")]
    attrs["joined_changes"] = "; ".join(changes)
    attrs["joined_from"] = " ".join(names)
    attrs["date_created"] = date_created()
    attrs["history"] = "\n".join([*(str(ds.attrs.get("history", "")) for ds in datasets),
                                  f"{attrs['date_created']} shaftpad.join_results("
                                  f"{names!r})"])
    joined.attrs = attrs
    for name in joined.variables:  # the files' chunk sizes do not fit the joined rows
        joined[name].encoding = {}
    return joined
