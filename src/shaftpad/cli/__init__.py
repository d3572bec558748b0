"""The ``shaftpad`` command line: ``shaftpad COMMAND ...`` (argument parsing and printing only).

Exit codes: 0 success; 1 the computation ran but its result is a failure (a simulation
stopped early — the partial result is still written — a comparison worse than its
tolerance, a sweep whose every run failed, or no memory left); 2 bad input (usage, case
file, parameter value, output path, an output that cannot be written), with a one-line
message and no traceback; 128 + N after signal N: SIGINT, SIGTERM and SIGHUP all stop a
command the same way (a sweep writes its final checkpoint, temporary files are removed);
141 (128 + SIGPIPE), silently, when the reader of stdout goes away (``| head``).
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
import signal
import sys
import threading
import warnings
from collections.abc import Sequence
from pathlib import Path

from shaftpad._version import __version__
from shaftpad.cli.common import CommandFailed, backend_environment
from shaftpad.cli.paths import check_path_arguments
from shaftpad.model.errors import SimulationError
from shaftpad.model.parameters import ParameterError

__all__ = ["main", "COMMANDS"]

#: sub-command modules of this package, each with ``add_parser(subparsers)``
COMMANDS = ("run", "compare", "stability", "plot", "groups", "sweep", "params", "cycles",
            "continuation", "bifurcation", "fit", "join", "report")
#: the command a module adds, where it is not the module's name
_COMMAND_OF = {"continuation": "continue"}

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2

#: signals that stop a command as Ctrl-C (SIGINT) does
STOP_SIGNALS = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP")
                     if hasattr(signal, name))


class Stopped(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised where Python raises KeyboardInterrupt for SIGINT."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _stop(signum: int, frame: object) -> None:
    raise Stopped(signum)


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser of every command, or of ``command`` alone: :func:`main` builds only the
    one a command line names, as importing and building all of them costs about 50 ms of
    every command's start-up (the help, and anything else, gets the whole parser)."""
    parser = argparse.ArgumentParser(
        prog="shaftpad",
        description="Thermoelastic frictional contact of a rotating shaft in a braking pad.",
    )
    parser.add_argument("--version", action="version", version=f"shaftpad {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        if command is None or _COMMAND_OF.get(name, name) == command:
            importlib.import_module(f"{__name__}.{name}").add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (see the module docstring)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    named = argv[0] if argv and argv[0] in {_COMMAND_OF.get(n, n) for n in COMMANDS} else None
    parser = build_parser(named)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse has printed its message
        return int(exc.code or 0) and EXIT_USAGE
    args.argv = [str(a) for a in argv]  # the command line as typed, for the files' history
    in_main_thread = threading.current_thread() is threading.main_thread()
    previous = {s: signal.signal(s, _stop) for s in STOP_SIGNALS} if in_main_thread else {}
    try:
        check_path_arguments(args)
        with backend_environment(args), warnings.catch_warnings():
            # an overflow in our own arithmetic ends as a documented error or a rejected
            # step; numpy's warning about it on the way is not a message for the user
            warnings.filterwarnings("ignore", category=RuntimeWarning, module=r"shaftpad\.")
            code = int(args.func(args) or EXIT_OK)
        sys.stdout.flush()  # a closed pipe shows here, not at the interpreter's exit
        return code
    except BrokenPipeError:  # the reader of stdout went away (`| head`): stop quietly
        _drop_stdout()
        return 128 + EPIPE_SIGNAL
    except (ParameterError, OSError) as exc:
        print(f"shaftpad {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except (SimulationError, CommandFailed) as exc:
        print(f"shaftpad {args.command}: failed: {_one_line(exc)}", file=sys.stderr)
        return EXIT_FAILED
    except MemoryError:
        print(f"shaftpad {args.command}: failed: out of memory; reduce the output (a larger "
              "output_step, a shorter t_end, fewer cells or grid values)", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", signal.SIGINT)
        print(f"shaftpad {args.command}: interrupted ({signal.Signals(signum).name})",
              file=sys.stderr)
        return 128 + signum
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


#: the signal a write to a closed pipe raises (Python ignores it and raises BrokenPipeError)
EPIPE_SIGNAL = getattr(signal, "SIGPIPE", 13)


def _drop_stdout() -> None:
    """Point stdout at the null device, so that the interpreter's last flush of what the
    closed pipe did not take fails no more."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # no file descriptor (a captured stream)
        pass


#: the temporary file that :func:`shaftpad.io.dataset.write_netcdf` writes beside NAME
_TEMPORARY = re.compile(r"^\.(?P<name>.+)\.[^./]+\.tmp$")


def _one_line(exc: BaseException) -> str:
    """The message of ``exc`` on one line; an OS error names the user's path.

    Output is written to a temporary ``.NAME.*.tmp`` beside NAME and renamed; an error on
    the temporary file (or on the rename, whose target is ``filename2``) is reported for
    NAME, the path the user gave.
    """
    if isinstance(exc, OSError) and exc.filename and exc.strerror:
        path = Path(str(exc.filename2 or exc.filename))
        match = _TEMPORARY.match(path.name)
        if match:
            path = path.with_name(match["name"])
        return f"cannot write or read '{path}': {exc.strerror}"
    return " ".join(str(exc).split())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
