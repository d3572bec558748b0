"""Measured records for a fit: the variables of the output schema on their own time grid,
read from CSV or netCDF and converted to the model's dimensionless variables.

A CSV file has a header row: a time column, ``tau`` (dimensionless τ; ``time`` is read as
its alias) or ``time_s`` (seconds, for a case with a ``[physical]`` table), then one column
per measured variable, each ``NAME`` or ``NAME [UNITS]``; a netCDF file has the same names
as 1-D variables with ``units`` attributes. SI units are those of the dimensional output
(:data:`shaftpad.model.units.DIMENSIONAL_VARIABLES`: ``rad s-1``, ``Pa``, ``m``, ``K``, …),
divided by the case's scales of Section 2 (t = t* τ, P = P* p, U_z = U* u_z, T1 = T0 θ);
``theta_surface`` in K is the rise of the surface temperature above its initial value.
"""

from __future__ import annotations

import csv
import re
from array import array
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from shaftpad.io.files import check_input_file
from shaftpad.model.parameters import ParameterError
from shaftpad.model.units import DIMENSIONAL_VARIABLES, PhysicalParameters
from shaftpad.schema import VARIABLES

__all__ = ["MEASURABLE", "SI_UNITS", "Measurements", "read_measurements"]

#: the schema variables a record may hold (the 1-D time series of the output)
MEASURABLE = tuple(name for name in VARIABLES if name not in ("theta", "mode"))
#: the SI unit of each variable and the name of its scale among the case's ``Scales``
SI_UNITS = {source: (units, scale) for source, scale, units, _ in DIMENSIONAL_VARIABLES.values()}
#: the names a column of dimensionless time τ may have (``time`` is the older name)
TAU_COLUMNS = ("tau", "time")
#: longest CSV cell read (characters): a number needs a few dozen
MAX_FIELD = 1000
#: a CSV header cell: ``NAME`` or ``NAME [UNITS]``
_HEADER = re.compile(r"^\s*(?P<name>[A-Za-z_][A-Za-z0-9_]*)\s*(?:\[(?P<units>[^\]]*)\])?\s*$")


@dataclass(frozen=True)
class Measurements:
    """Measured records in the model's dimensionless variables: ``time`` (τ, increasing)
    and ``values[name]`` on it, for names of :data:`MEASURABLE`; ``source`` names the file."""

    time: np.ndarray
    values: Mapping[str, np.ndarray]
    source: str = "data"

    def __post_init__(self) -> None:
        t = np.asarray(self.time, dtype=float)
        where = self.source
        if t.ndim != 1 or t.size < 2:
            raise ParameterError(f"{where}: needs at least 2 times, has {t.size}")
        if not np.all(np.isfinite(t)):
            raise ParameterError(f"{where}: 'time' has NaN or infinite values")
        if np.any(np.diff(t) <= 0):
            k = int(np.flatnonzero(np.diff(t) <= 0)[0]) + 1
            raise ParameterError(f"{where}: times are not increasing: row {k + 1} has time "
                                 f"{t[k]!r} after {t[k - 1]!r}")
        if not self.values:
            raise ParameterError(f"{where}: no measured variable: give one of {MEASURABLE}")
        for name, v in self.values.items():
            if name not in MEASURABLE:
                raise ParameterError(f"{where}: unknown variable {name!r}: must be one of "
                                     + ", ".join(MEASURABLE))
            if np.shape(v) != t.shape:
                raise ParameterError(f"{where}: variable {name!r} has {np.size(v)} values "
                                     f"for {t.size} times")
            if not np.all(np.isfinite(v)):
                raise ParameterError(f"{where}: variable {name!r} has NaN or infinite values")
        object.__setattr__(self, "time", t)
        object.__setattr__(self, "values", {k: np.asarray(v, dtype=float)
                                            for k, v in self.values.items()})

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.values)


def _to_model(name: str, units: str | None, data: np.ndarray,
              physical: PhysicalParameters | None, where: str) -> np.ndarray:
    """``data`` of variable ``name`` in ``units`` as the dimensionless model variable."""
    if units in (None, "", "1"):
        return data
    si = SI_UNITS.get(name)
    if si is None or units != si[0] or physical is None:
        allowed = "'1' (dimensionless)"
        if si is not None:
            allowed += f", or '{si[0]}' for a case with a [physical] table"
        raise ParameterError(f"{where}: variable {name!r} has units {units!r}: must be "
                             + allowed)
    return data / getattr(physical.scales(), si[1])


def _time_from(column: str, units: str | None, data: np.ndarray,
               physical: PhysicalParameters | None, where: str) -> np.ndarray:
    if column in TAU_COLUMNS:
        return _to_model("tau", units, data, physical, where)
    if physical is None:
        raise ParameterError(f"{where}: 'time_s' (seconds) needs a case with a [physical] "
                             "table; give 'tau' (dimensionless τ) instead")
    if units not in (None, "", "s"):
        raise ParameterError(f"{where}: 'time_s' has units {units!r}: must be 's'")
    return data / physical.scales().t_star


def _header(row: list[str], where: str) -> list[tuple[str, str | None]]:
    """The (name, units) of each header cell; a repeated name is refused."""
    columns = []
    for cell in row:
        match = _HEADER.match(cell)
        if match is None:
            raise ParameterError(f"{where}: header cell {cell!r} is not NAME or NAME [UNITS]")
        if any(match["name"] == name for name, _ in columns):
            raise ParameterError(f"{where}: column {match['name']!r} is given twice in the "
                                 "header")
        columns.append((match["name"], match["units"]))
    return columns


def _read_csv(path: Path, physical: PhysicalParameters | None) -> Measurements:
    """The CSV records, read row by row into float arrays (8 bytes a value, whatever the
    file's size); UTF-8 text, with or without a byte-order mark."""
    where = f"data file '{path}'"
    previous = csv.field_size_limit(MAX_FIELD)  # the module's limit is global: restored
    columns: list[tuple[str, str | None]] | None = None
    values: list[array] = []
    line = 0
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            reader = csv.reader(f)
            for row in reader:
                line = reader.line_num
                if not row or row[0].lstrip().startswith("#"):
                    continue
                if columns is None:
                    columns = _header(row, where)
                    values = [array("d") for _ in columns]
                    continue
                if len(row) != len(columns):
                    raise ParameterError(f"{where}: line {line} has {len(row)} values for "
                                         f"{len(columns)} header names")
                for column, cell in zip(values, row, strict=True):
                    column.append(float(cell))
    except UnicodeDecodeError as exc:
        raise ParameterError(f"{where} is not UTF-8 text (byte {exc.object[exc.start]:#04x} "
                             f"near line {line + 1}): save it as UTF-8 CSV") from None
    except csv.Error as exc:
        raise ParameterError(f"{where}: line {line + 1} is not CSV ({exc}; a cell may have "
                             f"at most {MAX_FIELD} characters)") from None
    except ValueError as exc:
        raise ParameterError(f"{where}: line {line}: a value is not a number ({exc})"
                             ) from None
    finally:
        csv.field_size_limit(previous)
    if columns is None or not len(values[0]):
        raise ParameterError(f"{where}: needs a header row and data rows")
    return _assemble({name: np.frombuffer(v, dtype=float)
                      for (name, _), v in zip(columns, values, strict=True)},
                     dict(columns), physical, where)


def _read_netcdf(path: Path, physical: PhysicalParameters | None) -> Measurements:
    where = f"data file '{path}'"
    try:
        with xr.open_dataset(path) as ds:
            kind = ds.attrs.get("kind")
            if kind is not None:  # a sweep, branch, orbit, fit … file: no time series
                raise ParameterError(f"{where} is a shaftpad {kind} file, not measured "
                                     "records: give a CSV or netCDF file of time series")
            ds.load()
    except (OSError, ValueError) as exc:
        raise ParameterError(f"{where}: cannot be read as netCDF ({exc})") from None
    names = [str(n) for n in ds.variables if ds[n].ndim == 1]
    for name in names:
        if ds[name].dtype.kind not in "biuf":
            raise ParameterError(f"{where}: variable {name!r} is not numeric "
                                 f"({ds[name].dtype}): measured records are numbers")
    return _assemble({n: ds[n].values.astype(float) for n in names},
                     {n: ds[n].attrs.get("units") for n in names}, physical, where)


def _assemble(columns: Mapping[str, np.ndarray], units: Mapping[str, str | None],
              physical: PhysicalParameters | None, where: str) -> Measurements:
    """Measurements from named columns: one time column, every other a variable."""
    times = [c for c in (*TAU_COLUMNS, "time_s") if c in columns]
    if len(times) != 1:
        raise ParameterError(f"{where}: needs exactly one time column, 'tau' (τ) or "
                             f"'time_s' (seconds), has {times or 'none'}")
    t = _time_from(times[0], units.get(times[0]), columns[times[0]], physical, where)
    values = {name: _to_model(name, units.get(name), np.asarray(v, dtype=float), physical,
                              where)
              for name, v in columns.items() if name not in times}
    for name in values:
        if name not in MEASURABLE:
            raise ParameterError(f"{where}: unknown variable {name!r}: must be one of "
                                 + ", ".join(MEASURABLE))
    return Measurements(t, values, where)


def read_measurements(path: str | Path, physical: PhysicalParameters | None = None
                      ) -> Measurements:
    """The records of a CSV (header row: ``tau`` or ``time_s``, then variables, each
    ``NAME`` or ``NAME [UNITS]``) or netCDF file (1-D variables with ``units`` attributes
    on a ``tau`` or ``time_s`` coordinate), converted to the dimensionless model variables.

    SI units (those of the dimensional output, e.g. ``omega1 [rad s-1]``, ``time_s`` in s)
    need the case's ``physical`` parameters; unitless columns are taken as dimensionless.
    """
    path = check_input_file(path, "data file")
    if path.suffix.lower() == ".csv":
        return _read_csv(path, physical)
    if path.suffix.lower() in (".nc", ".nc4", ".netcdf"):
        return _read_netcdf(path, physical)
    raise ParameterError(f"data file '{path}' has suffix {path.suffix!r}: must be .csv or .nc")
