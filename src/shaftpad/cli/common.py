"""Pieces shared by the sub-commands: case and ``--set`` arguments, output paths."""

from __future__ import annotations

import argparse
from pathlib import Path

from shaftpad.model.casefile import load_case
from shaftpad.model.parameters import Parameters, parse_assignment
from shaftpad.model.work import DEFAULT_MAX_OUTPUT, format_size, parse_size

__all__ = ["CommandFailed", "add_case_arguments", "add_max_output_argument", "case_inputs",
           "default_output", "max_output", "parameters_from_args"]


class CommandFailed(RuntimeError):
    """A command ran but its outcome is a failure (exit code 1)."""


def add_case_arguments(parser: argparse.ArgumentParser, case_required: bool = True) -> None:
    """The positional CASE.toml and the repeatable ``--set NAME=VALUE``."""
    parser.add_argument("case", metavar="CASE.toml", nargs=None if case_required else "?",
                        help="case file: flat TOML 'name = value' pairs")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="NAME=VALUE",
                        help="override a parameter (repeatable), e.g. --set k_z=0.1; NAME "
                             "is one of " + ", ".join(Parameters.names())
                             + " (`shaftpad params` gives defaults, ranges, meanings)")


def parameters_from_args(args: argparse.Namespace) -> Parameters:
    """The parameter set of the case file (or the defaults) with the ``--set`` overrides."""
    overrides = dict(parse_assignment(text) for text in args.overrides)
    for name, value in overrides.items():  # a bad --set is reported as such
        Parameters.check_value(name, value, source="--set")
    if getattr(args, "case", None):
        return load_case(args.case, **overrides)
    return Parameters.from_mapping(overrides, source="--set")


def default_output(args: argparse.Namespace, suffix: str, tag: str = "") -> Path:
    """``args.output`` if given, else ``output/<case stem><tag><suffix>``."""
    if getattr(args, "output", None):
        return Path(args.output)
    stem = Path(args.case).stem if getattr(args, "case", None) else "default"
    return Path("output") / f"{stem}{tag}{suffix}"


def add_max_output_argument(parser: argparse.ArgumentParser) -> None:
    """``--max-output SIZE``: the limit of the estimated output, checked before any work."""
    parser.add_argument("--max-output", metavar="SIZE", default=None,
                        help="refuse, before any work, a run whose estimated output (for a "
                             "sweep: its table, or one point) is larger, e.g. 500MB, 4GB "
                             f"(default {format_size(DEFAULT_MAX_OUTPUT)})")


def max_output(args: argparse.Namespace) -> int:
    """The ``--max-output`` limit in bytes (a ParameterError names a bad SIZE)."""
    text = getattr(args, "max_output", None)
    return DEFAULT_MAX_OUTPUT if text is None else parse_size(text)


def case_inputs(args: argparse.Namespace) -> list[Path]:
    """The files a command reads, which none of its outputs may be: the case file."""
    return [Path(args.case)] if getattr(args, "case", None) else []
