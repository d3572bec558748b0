"""The path arguments of every command, checked once after parsing: an empty string
(``run ""``, ``-o ""``) is refused by name, where it would otherwise mean "not given" and
fall back to the defaults without a word."""

from __future__ import annotations

import argparse

from shaftpad.model.parameters import ParameterError

__all__ = ["PATH_OPTIONS", "check_path_arguments"]

#: the argparse destination of each path argument and how the user spells it
PATH_OPTIONS = {"case": "CASE.toml", "output": "-o/--output", "restart_from": "--restart-from",
                "data": "--data", "figure": "--figure", "map": "--map",
                "results": "RESULT.nc"}


def check_path_arguments(args: argparse.Namespace) -> None:
    """ParameterError naming the first path argument given as an empty string."""
    for dest, option in PATH_OPTIONS.items():
        value = getattr(args, dest, None)
        for path in value if isinstance(value, list) else [value]:
            if path is not None and not str(path).strip():
                raise ParameterError(f"{option} is an empty path {path!r}: give a file name"
                                     + (", or leave the argument out" if dest != "results"
                                        else ""))
