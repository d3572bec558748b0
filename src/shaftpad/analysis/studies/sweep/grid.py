"""Sweep grids: the ``--grid`` syntax, the ``[sweep]`` table of a case file, their merging.

``NAME=V1,V2,...`` (values read as TOML scalars) or ``NAME=START:STOP:COUNT`` (COUNT evenly
spaced values including both ends, at most :data:`MAX_GRID_COUNT`). A case file gives one
grid per swept parameter in a ``[sweep]`` table, as a TOML list or a range string.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from shaftpad.model.casefile import physical_from_table, read_case
from shaftpad.model.parameters import (
    CaseFileError,
    ParameterError,
    Parameters,
    parse_value,
)
from shaftpad.model.units import PhysicalParameters, merge_physical

__all__ = ["MAX_GRID_COUNT", "Axis", "check_dimensionless_axes", "merge_axes", "parse_grid",
           "read_sweep_case"]

#: the most values of one range grid: its values are built in memory before any check of
#: the whole sweep, so a range of a hundred million values must be refused first
MAX_GRID_COUNT = 1_000_000


@dataclass(frozen=True)
class Axis:
    """One swept parameter and its values (a dimension of the sweep Dataset)."""

    name: str
    values: tuple[Any, ...]

    def __post_init__(self) -> None:
        if self.name not in Parameters.names():
            raise Parameters.unknown(self.name, "--grid")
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
    if count > MAX_GRID_COUNT:
        raise ParameterError(f"{where}: COUNT = {count} is over the limit of "
                             f"{MAX_GRID_COUNT} values per grid; split the sweep")
    if count == 1 and start != stop:
        raise ParameterError(f"{where}: COUNT = 1 needs START = STOP")
    values = np.linspace(start, stop, count)
    if isinstance(start, int) and isinstance(stop, int):
        if not np.allclose(values, np.round(values)):
            shown = ", ".join(f"{v:g}" for v in values[:4]) + (", ..." if count > 4 else "")
            raise ParameterError(f"{where}: integer START and STOP give non-integer values "
                                 f"[{shown}]; choose COUNT so that the step is whole")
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


def read_sweep_case(path: str | Path, physical: PhysicalParameters | None = None
                    ) -> tuple[dict[str, Any], list[Axis]]:
    """Read a sweep case file: flat ``name = value`` pairs and an optional ``[sweep]`` table.

    The ``[sweep]`` table gives one grid per swept parameter, as a TOML list
    (``k_z = [0.0, 0.05, 0.1]``) or a range string (``m0 = "0.3:0.7:9"``). Returns the flat
    part (for :meth:`Parameters.from_mapping`) and the grids, in file order. A plain case
    file (no table) gives no grids. Nothing is evaluated as Python.

    A case with a ``[physical]`` table has its groups derived from the SI inputs, those of
    ``physical`` when given (the table after ``--set R1=0.025``, say), as a run of it has.
    The grids are over dimensionless parameters; in such a case ``t_end``, ``phi1_0`` and
    ``omega1_0`` are SI inputs (s, rad, rad s-1), so a grid of them is refused rather than
    read in units other than ``--set`` reads them.
    """
    path = Path(path)
    values, table = read_case(path)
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
    if table is not None:
        physical = physical or physical_from_table(table, path)  # the table already read
        check_dimensionless_axes(axes, physical, f"case file '{path}' [sweep]")
        values = merge_physical(values, physical, path)
    return values, axes


def check_dimensionless_axes(axes: Sequence[Axis], physical: PhysicalParameters | None,
                             source: str = "--grid") -> None:
    """ParameterError if a grid of a case with a ``[physical]`` table is over a name that
    the case reads as an SI input (``t_end`` in s, say): a grid is of a dimensionless value."""
    if physical is None:
        return
    si_names = set(PhysicalParameters.names())
    for axis in axes:
        if axis.name in si_names:
            raise ParameterError(
                f"{source} {axis.name}: in a case with a [physical] table '{axis.name}' is an "
                f"SI input [{PhysicalParameters.units()[axis.name]}]; sweep the "
                "dimensionless parameters (grids), and fix SI inputs with --set")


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
