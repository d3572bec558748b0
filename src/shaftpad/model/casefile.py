"""The one reader of case files: read, decode, parse TOML, split off the ``[physical]`` table.

A case file is UTF-8 TOML: flat ``name = value`` pairs of :class:`Parameters`, and optionally
a ``[physical]`` table of SI values from which the dimensionless groups of eqs. (5)–(14) are
derived (:mod:`shaftpad.model.units`). Every failure is a :class:`CaseFileError` (or a
:class:`ParameterError` for a bad value) naming the file; nothing is read from anything but
a regular file of at most :data:`MAX_CASE_BYTES`, so a FIFO cannot block and a device
cannot fill the memory.
"""

from __future__ import annotations

import os
import stat
import tomllib
from pathlib import Path
from typing import Any

from shaftpad.model.parameters import CaseFileError, ParameterError, Parameters, parse_toml
from shaftpad.model.units import TABLE, PhysicalParameters, merge_physical

__all__ = [
    "MAX_CASE_BYTES",
    "load_case",
    "load_case_and_physical",
    "load_physical",
    "physical_from_table",
    "read_case",
    "read_case_toml",
]

#: largest case file read (1 MiB): a case holds a few dozen short lines
MAX_CASE_BYTES = 1 << 20


def _check_file(info: os.stat_result, path: Path) -> None:
    if not stat.S_ISREG(info.st_mode):
        kind = ("a folder" if stat.S_ISDIR(info.st_mode) else
                "a FIFO" if stat.S_ISFIFO(info.st_mode) else
                "a device" if stat.S_ISCHR(info.st_mode) or stat.S_ISBLK(info.st_mode) else
                "not a regular file")
        raise CaseFileError(f"case file '{path}' is {kind}: it must be a regular file")
    if info.st_size > MAX_CASE_BYTES:
        raise CaseFileError(f"case file '{path}' has {info.st_size} bytes: it must have at most "
                            f"{MAX_CASE_BYTES} (1 MiB)")


def _read_bytes(path: Path) -> bytes:
    """The content of a regular file of at most MAX_CASE_BYTES, checked before it is opened
    and again on the open descriptor (the path may have changed in between)."""
    try:
        _check_file(os.stat(path), path)
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise CaseFileError(f"cannot read case file '{path}': {exc.strerror or exc}") from None
    with os.fdopen(fd, "rb") as f:
        _check_file(os.fstat(f.fileno()), path)
        data = f.read(MAX_CASE_BYTES + 1)
    if len(data) > MAX_CASE_BYTES:
        raise CaseFileError(f"case file '{path}' has more than {MAX_CASE_BYTES} bytes: it must "
                            f"have at most {MAX_CASE_BYTES} (1 MiB)")
    return data


def read_case_toml(path: str | Path) -> dict[str, Any]:
    """The parsed TOML of a case file; :class:`CaseFileError` naming the file otherwise."""
    path = Path(path)
    data = _read_bytes(path)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise CaseFileError(
            f"case file '{path}' is not UTF-8 text (byte {exc.start}): "
            "a case file is TOML, flat 'name = value' pairs"
        ) from None
    try:
        return parse_toml(text, f"case file '{path}'")
    except tomllib.TOMLDecodeError as exc:
        raise CaseFileError(f"case file '{path}' is not valid TOML: {exc}") from None
    except ParameterError as exc:
        raise CaseFileError(str(exc)) from None


def read_case(path: str | Path) -> tuple[dict[str, Any], dict[str, Any] | None]:
    """The top-level values of a case file and its ``[physical]`` table (None if absent)."""
    path = Path(path)
    values = read_case_toml(path)
    table = values.pop(TABLE, None)
    if table is not None and not isinstance(table, dict):
        raise CaseFileError(f"case file '{path}': '{TABLE}' must be a table [{TABLE}]")
    return values, table


def physical_from_table(table: dict[str, Any] | None, path: str | Path
                        ) -> PhysicalParameters | None:
    """The :class:`PhysicalParameters` of the ``[physical]`` table of :func:`read_case`
    (None without one); errors name the table and the file ``path``."""
    if table is None:
        return None
    return PhysicalParameters.from_mapping(table, source=f"[{TABLE}] of case file '{path}'")


def load_case_and_physical(path: str | Path, **overrides: Any
                           ) -> tuple[Parameters, PhysicalParameters | None]:
    """The :class:`Parameters` of a case file with ``overrides`` applied, and its
    :class:`PhysicalParameters` (None without a ``[physical]`` table), from one read.

    Raises
    ------
    CaseFileError
        The file cannot be read, is not a regular file, is too large, is not UTF-8 or not
        valid TOML, or has an unexpected table (the message names the file).
    ParameterError
        A key is unknown, or a value has the wrong type or is out of range.
    """
    path = Path(path)
    values, table = read_case(path)
    physical = physical_from_table(table, path)
    if physical is not None:  # SI values → groups
        values = merge_physical(values, physical, path)
    tables = [k for k, v in values.items() if isinstance(v, dict)]
    if tables:
        raise CaseFileError(
            f"case file '{path}': unexpected table [{tables[0]}]; "
            "give parameters as top-level 'name = value' pairs"
        )
    values.update(overrides)
    try:
        return Parameters.from_mapping(values, source=f"case file '{path}'"), physical
    except ParameterError as exc:
        raise ParameterError(f"{path}: {exc}") from None


def load_case(path: str | Path, **overrides: Any) -> Parameters:
    """Read a TOML case file (flat ``name = value`` pairs, or a ``[physical]`` table of SI
    values, eqs. (5)–(14)) and apply ``overrides``; see :func:`load_case_and_physical`."""
    return load_case_and_physical(path, **overrides)[0]


def load_physical(path: str | Path) -> PhysicalParameters | None:
    """The :class:`PhysicalParameters` of a case file, or None if it has no [physical] table."""
    path = Path(path)
    return physical_from_table(read_case(path)[1], path)
