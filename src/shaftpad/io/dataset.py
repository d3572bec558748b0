"""The result schema: one variable-metadata table, the Dataset builder and atomic netCDF output.

Every solver (``method="fv"`` or ``"kernel"``) returns the same :class:`xarray.Dataset`:

coordinates ``time`` (τ) and ``r`` (cell centres); variables ``phi1``, ``omega1``, ``phi2``,
``omega2``, ``slip_velocity``, ``pressure``, ``wear``, ``friction_force``, ``theta(time, r)``,
``theta_surface``, ``mode`` (CF flags); the event table ``event_time``,
``event_mode_before``, ``event_mode_after`` on dimension ``event``. Every parameter is a
global attribute under its own name, with ``method``, ``shaftpad_version`` and
``Conventions = "CF-1.10"``. The names are an interface: keep them.
"""

from __future__ import annotations

import errno
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from shaftpad.io.files import atomic_write, check_output_path
from shaftpad.model.modes import FLAG_MEANINGS, FLAG_VALUES, Mode
from shaftpad.model.parameters import Parameters
from shaftpad.model.run import RunResult

__all__ = [
    "EVENT_VARIABLES",
    "VARIABLES",
    "build_dataset",
    "result_dataset",
    "check_output_path",
    "mode_intervals",
    "netcdf_attr",
    "write_netcdf",
]

#: name → (long_name, units, standard symbol); all dimensionless ("1").
VARIABLES: dict[str, tuple[str, str, str]] = {
    "phi1": ("shaft rotation angle", "1", "φ1"),
    "omega1": ("shaft angular speed", "1", "ω1 = φ̇1"),
    "phi2": ("pad rotation angle", "1", "φ2"),
    "omega2": ("pad angular speed", "1", "ω2 = φ̇2"),
    "slip_velocity": ("slip velocity between shaft and pad", "1", "w = φ̇1 − φ̇2"),
    "pressure": ("contact pressure", "1", "p"),
    "wear": ("pad wear", "1", "u_z"),
    "friction_force": ("friction force on the pad", "1", "λ = F(w) p"),
    "theta": ("shaft temperature", "1", "θ"),
    "theta_surface": ("shaft surface temperature", "1", "θ(1, τ)"),
    "mode": ("contact mode", "1", "mode"),
}

EVENT_VARIABLES: dict[str, tuple[str, str]] = {
    "event_time": ("time of a mode switch", "1"),
    "event_mode_before": ("contact mode before the switch", "1"),
    "event_mode_after": ("contact mode after the switch", "1"),
}

_FLAG_ATTRS = {"flag_values": np.array(FLAG_VALUES, dtype=np.int8), "flag_meanings": FLAG_MEANINGS}


def mode_intervals(ds: xr.Dataset, keep_empty: bool = False) -> list[tuple[float, float, Mode]]:
    """Contiguous (start, end, mode) intervals covering the run's time span.

    ``keep_empty`` keeps phases of zero length (two switches at one instant, e.g. a slip
    that touches stick and leaves it at once); figures drop them, counts keep them.

    The switch times come from the event table (``event_time``, exact root-found times);
    without events the runs of the sampled ``mode`` variable are used.
    """
    if "mode" not in ds.variables:
        raise ValueError("the Dataset has no variable 'mode': not a shaftpad result")
    t = ds["time"].values
    if t.size == 0:
        return []
    t0, t1 = float(t[0]), float(t[-1])
    if "event_time" in ds.variables and ds.sizes.get("event", 0) > 0:
        times = ds["event_time"].values.astype(float)
        after = ds["event_mode_after"].values.astype(int)
        first = int(ds["event_mode_before"].values[0])
        bounds = [t0, *np.clip(times, t0, t1).tolist(), t1]
        modes = [first, *after.tolist()]
    else:
        m = ds["mode"].values.astype(int)
        change = np.flatnonzero(np.diff(m)) + 1
        bounds = [t0, *(0.5 * (t[change - 1] + t[change])).tolist(), t1]
        modes = [int(m[0]), *m[change].tolist()]
    return [(a, b, Mode(k)) for a, b, k in zip(bounds[:-1], bounds[1:], modes, strict=True)
            if b > a or keep_empty]


def netcdf_attr(value: Any) -> Any:
    """A value as netCDF can store it in an attribute (bool → int, None → "")."""
    if isinstance(value, bool | np.bool_):
        return int(value)
    if value is None:
        return ""
    return value


def _attrs(name: str) -> dict[str, Any]:
    long_name, units, symbol = VARIABLES[name]
    attrs = {"long_name": long_name, "units": units, "symbol": symbol}
    if name == "mode":
        attrs.update(_FLAG_ATTRS)
    return attrs


def build_dataset(
    time: np.ndarray,
    r: np.ndarray,
    fields: Mapping[str, np.ndarray],
    events: Sequence[tuple[float, int, int]],
    params: Parameters,
    method: str,
    extra_attrs: Mapping[str, Any] | None = None,
) -> xr.Dataset:
    """Assemble the result Dataset from time series ``fields`` (the names of :data:`VARIABLES`).

    ``fields["theta"]`` has shape (time, r); the others are 1-D over time. ``events`` holds
    (time, mode before, mode after) triples.
    """
    from shaftpad import __version__

    missing = set(VARIABLES) - set(fields)
    if missing:
        raise ValueError(f"missing result fields: {sorted(missing)}")
    data_vars: dict[str, Any] = {}
    for name in VARIABLES:
        values = np.asarray(fields[name])
        if name == "theta":
            data_vars[name] = (("time", "r"), values.astype(float), _attrs(name))
        elif name == "mode":
            data_vars[name] = (("time",), values.astype(np.int8), _attrs(name))
        else:
            data_vars[name] = (("time",), values.astype(float), _attrs(name))
    ev = np.array(events, dtype=float).reshape(-1, 3)
    data_vars["event_time"] = (("event",), ev[:, 0], dict(zip(("long_name", "units"),
                                                               EVENT_VARIABLES["event_time"],
                                                               strict=True)))
    for col, name in ((1, "event_mode_before"), (2, "event_mode_after")):
        long_name, units = EVENT_VARIABLES[name]
        data_vars[name] = (("event",), ev[:, col].astype(np.int8),
                           {"long_name": long_name, "units": units, **_FLAG_ATTRS})
    coords = {
        "time": ("time", np.asarray(time, dtype=float),
                 {"long_name": "dimensionless time", "units": "1", "symbol": "τ",
                  "axis": "T"}),
        "r": ("r", np.asarray(r, dtype=float),
              {"long_name": "dimensionless radius (cell centre)", "units": "1", "symbol": "r"}),
    }
    attrs: dict[str, Any] = {
        "title": "shaftpad: thermoelastic frictional contact of a shaft and a braking pad",
        "Conventions": "CF-1.10",
        "method": method,
        "shaftpad_version": __version__,
        "source": "shaftpad " + __version__,
    }
    attrs.update({k: netcdf_attr(v) for k, v in params.as_dict().items()})
    if extra_attrs:
        attrs.update({k: netcdf_attr(v) for k, v in extra_attrs.items()})
    return xr.Dataset(data_vars=data_vars, coords=coords, attrs=attrs)


def result_dataset(result: RunResult, params: Parameters, r: np.ndarray) -> xr.Dataset:
    """The Dataset of a run of either method: its rows, switch table, status, the counters
    the method has and its description, on the radii ``r`` (cell centres)."""
    extra: dict[str, Any] = {"status": result.status, "n_events": len(result.events)}
    extra.update(result.counters)
    extra["wall_time"] = result.wall_time
    extra.update(result.info)
    return build_dataset(result.time, r, result.fields, result.events, params,
                         method=result.method, extra_attrs=extra)


def write_netcdf(ds: xr.Dataset, path: str | os.PathLike[str],
                 inputs: Sequence[str | os.PathLike[str]] = ()) -> Path:
    """Write ``ds`` to ``path`` atomically: a temporary file in the same folder, renamed.

    A failed write leaves any existing file at ``path`` untouched. ``inputs`` are files the
    command read, which ``path`` must not be (see :func:`shaftpad.io.files.check_output_path`).
    The netCDF library reports a failed write (a full disk, say) as a RuntimeError; it is
    raised as an :class:`OSError` naming ``path``.
    """
    encoding = {name: {"_FillValue": None} for name in ds.variables
                if ds[name].dtype.kind == "f"}

    def write(tmp: str) -> None:
        try:
            ds.to_netcdf(tmp, engine="netcdf4", encoding=encoding)
        except RuntimeError as exc:
            raise OSError(errno.EIO, f"the netCDF library failed ({exc})", str(path)) from None

    return atomic_write(path, write, inputs)
