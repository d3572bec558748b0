"""Options shared by ``shaftpad cycles``, ``continue`` and ``bifurcation``: the parameter of
a branch or diagram, the Poincaré section, the guess read from a saved orbit, branch point or
run, and the progress lines on stderr (``-q`` silences them)."""

from __future__ import annotations

import argparse
import sys
import time

from shaftpad.model.parameters import ParameterError, Parameters
from shaftpad.schema import CONTINUATION_PARAMETERS, SECTION_NAMES

__all__ = ["CONTINUATION_PARAMETERS", "SECTION_HELP", "SECTION_NAMES", "Progress",
           "add_guess_arguments", "add_quiet_argument", "guess_state", "parse_param",
           "parse_section", "parse_values", "split_numbers"]

DIRECTIONS = {"up": 1, "down": -1, "": 0}
SECTION_HELP = ("Poincare section: the hyperplane NAME = VALUE (NAME one of "
                + ", ".join(SECTION_NAMES) + "), crossed up, down or, without the suffix, "
                "either way; e.g. omega2=0:up for a cycle that never sticks (default: the "
                "stick onset)")




def add_quiet_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("-q", "--quiet", action="store_true",
                        help="no progress lines on stderr")


class Progress:
    """Progress lines on stderr, at most one per :data:`PROGRESS_INTERVAL` seconds (every
    line when ``always``); silent when ``quiet``."""

    def __init__(self, command: str, quiet: bool) -> None:
        self.command, self.quiet = command, quiet
        self.last = -float("inf")

    def __call__(self, text: str, always: bool = False) -> None:
        now = time.monotonic()
        if self.quiet or not (always or now - self.last >= PROGRESS_INTERVAL):
            return
        self.last = now
        print(f"shaftpad {self.command}: {text}", file=sys.stderr, flush=True)


#: seconds between two progress lines
PROGRESS_INTERVAL = 2.0


def add_guess_arguments(parser: argparse.ArgumentParser, option: str, what: str) -> None:
    """``OPTION FILE.nc`` with ``--point K`` (an orbit file's section point, a branch point
    or a run's row) or ``--at TAU`` (a run's row nearest τ)."""
    parser.add_argument(option, metavar="FILE.nc", help=what,
                        dest=option.lstrip("-").replace("-", "_") + ("_" if option == "--from"
                                                                     else ""))
    parser.add_argument("--point", type=int, metavar="K",
                        help=f"with {option}: the branch point or the row of a run K "
                             "(negative counts from the end; default: the last row of a "
                             "run, the section point of an orbit file; required for a branch)")
    parser.add_argument("--at", type=float, metavar="TAU",
                        help=f"with {option}: the row of a run nearest time TAU")


def guess_state(path: str, option: str, params: Parameters, section, point: int | None,
                at: float | None):
    """The state on Σ and the crossings per period (None when the file does not say) of the
    guess ``path``: an orbit file of ``shaftpad cycles`` (its section point), a branch of
    ``shaftpad continue`` (point ``point``) or a run (row ``point`` or nearest ``at``, then
    carried to Σ); ParameterError naming ``option`` for a file that is none of these."""
    import numpy as np

    from shaftpad.analysis.orbits.orbits import to_section
    from shaftpad.cli.common import load_result
    from shaftpad.io.orbit_dataset import branch_point
    from shaftpad.simulation import state_from_dataset

    where = f"{option} '{path}'"
    if point is not None and at is not None:
        raise ParameterError(f"--point {point} and --at {at:g}: give one of them, not both")
    ds = load_result(path)
    kind = ds.attrs.get("kind")
    try:
        if kind == "branch":
            if point is None or at is not None:
                raise ParameterError("a branch file needs --point K (and no --at)")
            return branch_point(ds, point, params)
        if kind == "orbit":
            returns = int(ds.attrs["returns"]) if "returns" in ds.attrs else None
            return state_from_dataset(ds, params, 0), returns
        if "tau" not in ds.sizes:
            raise ParameterError("not an orbit, branch or run file of shaftpad")
        n = ds.sizes["tau"]
        if at is not None:
            index = int(np.argmin(np.abs(ds.tau.values - at)))
        else:
            index = -1 if point is None else point
            if not -n <= index < n:
                raise ParameterError(f"--point {index} is out of range: the run has {n} rows")
        return to_section(params, state_from_dataset(ds, params, index), section), None
    except ParameterError as exc:
        raise ParameterError(f"{where}: {exc}") from None


def split_numbers(option: str, text: str, form: str, example: str,
                  kinds: tuple[type, ...]) -> tuple[str, list]:
    """NAME=A:B[:C] of ``option``, the numbers converted by ``kinds``; ParameterError naming
    the option for another form or a NAME not in :data:`CONTINUATION_PARAMETERS`."""
    name, sep, span = text.partition("=")
    parts = span.split(":")
    try:
        if not sep or len(parts) != len(kinds):
            raise ValueError
        numbers = [kind(part) for kind, part in zip(kinds, parts, strict=True)]
    except ValueError:
        raise ParameterError(f"{option} {text!r}: must be {form}, e.g. {example}") from None
    if name not in CONTINUATION_PARAMETERS:
        raise ParameterError(f"{option} {name!r} is not allowed: must be one of "
                             f"{CONTINUATION_PARAMETERS}")
    return name, numbers


def parse_param(text: str) -> tuple[str, float, float]:
    """NAME=START:STOP of ``--param``; ParameterError naming the option otherwise."""
    name, (start, stop) = split_numbers("--param", text, "NAME=START:STOP", "m0=0.5:0.9",
                                        (float, float))
    return name, start, stop


def parse_section(text: str | None):
    """The section of ``--section NAME=VALUE[:up|down]``: a Hyperplane, or the stick onset
    when not given; ParameterError naming the option otherwise."""
    from shaftpad.model.run import STOP_AT_STICK, Hyperplane

    if text is None:
        return STOP_AT_STICK
    name, sep, rest = text.partition("=")
    value, _, direction = rest.partition(":")
    if name not in SECTION_NAMES:
        raise ParameterError(f"--section {text!r}: NAME {name!r} is not allowed: must be one "
                             f"of {SECTION_NAMES}")
    try:
        if not sep or direction not in DIRECTIONS:
            raise ValueError
        offset = float(value)
    except ValueError:
        raise ParameterError(f"--section {text!r}: must be NAME=VALUE, NAME=VALUE:up or "
                             "NAME=VALUE:down, e.g. omega2=0:up") from None
    if not abs(offset) < float("inf"):
        raise ParameterError(f"--section {text!r}: VALUE = {offset!r} must be finite")
    return Hyperplane({name: 1.0}, offset, DIRECTIONS[direction])


def parse_values(text: str) -> tuple[str, list[float]]:
    """NAME=START:STOP:N of ``bifurcation --param``: N ≥ 1 equally spaced values."""
    name, (start, stop, count) = split_numbers("--param", text, "NAME=START:STOP:N",
                                               "m0=0.3:1.0:141", (float, float, int))
    if not 1 <= count <= 100_000 or (count > 1 and start == stop):
        raise ParameterError(f"--param {text!r}: N = {count} must be in [1, 100000], with "
                             "START != STOP when N > 1")
    for value in (start, stop):
        Parameters.check_value(name, value, source="--param")
    step = (stop - start) / (count - 1) if count > 1 else 0.0
    return name, [start + k * step for k in range(count)]
