"""Pieces shared by the sub-commands: case and ``--set`` arguments, output paths."""

from __future__ import annotations

import argparse
from pathlib import Path

from shaftpad.model.parameters import Parameters, load_case, parse_assignment

__all__ = ["CommandFailed", "add_case_arguments", "parameters_from_args", "default_output"]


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
