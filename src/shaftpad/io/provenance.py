"""Provenance of a result file: the CF global attributes ``history``, ``date_created``,
``references``, ``source`` and the parameter table ``parameters_doc``.

CF-1.10 §2.6.2 asks for ``history`` (one line per program that made or changed the file),
``source`` (how the data were produced) and ``references``; ``date_created`` is the
ACDD attribute, an ISO 8601 time in UTC. Nothing here reads the clock or runs ``git`` at
import time.
"""

from __future__ import annotations

import functools
import shlex
import subprocess
from collections.abc import Sequence
from datetime import UTC, datetime
from pathlib import Path

from shaftpad.model.units import parameters_doc

__all__ = [
    "REFERENCES",
    "command_history",
    "date_created",
    "git_describe",
    "parameters_doc",
    "provenance_attrs",
    "python_history",
    "source",
]

#: the paper the model and its equation numbers come from, cited by its title
REFERENCES = ("Tribological periodic processes exhibited by acceleration or braking of a "
              "shaft–pad system")

#: seconds ``git describe`` may take before it is given up (a slow network file system)
GIT_TIMEOUT = 2.0


def date_created() -> str:
    """The current time in UTC as ISO 8601 to the second, e.g. ``2026-01-31T12:00:00Z``."""
    return datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def command_history(argv: Sequence[str], program: str = "shaftpad",
                    when: str | None = None) -> str:
    """The ``history`` line of a command-line run: the time (``when``, e.g. the file's
    ``date_created``; default now), then the command as typed.

    ``argv`` are the arguments after the program name (every ``--set`` included); they are
    quoted with :func:`shlex.join`, so the line can be pasted into a shell to run it again.
    """
    return f"{when or date_created()} {shlex.join([program, *map(str, argv)])}"


def python_history(call: str = "shaftpad.simulate(...)") -> str:
    """The ``history`` line of a result made through the Python API: the time and ``call``.

    True of a command-line run as well (it calls the same function) until the CLI replaces
    it with :func:`command_history`.
    """
    return f"{date_created()} {call}"


@functools.cache
def git_describe(root: Path | None = None) -> str | None:
    """``git describe --always --dirty --tags`` of the checkout ``root``, else None.

    ``root`` defaults to the source tree shaftpad is imported from. Only tried when it has
    a ``.git`` entry (an installed wheel has none); any failure or a run longer than
    :data:`GIT_TIMEOUT` gives None. The answer is cached: a sweep writes many files.
    """
    if root is None:
        root = Path(__file__).resolve().parents[3]  # src/shaftpad/io/provenance.py → checkout
    if not (root / ".git").exists():
        return None
    try:
        done = subprocess.run(["git", "-C", str(root), "describe", "--always", "--dirty",
                               "--tags"], capture_output=True, text=True, timeout=GIT_TIMEOUT,
                              check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() or None


def source() -> str:
    """The software that made the file: shaftpad (and its git state), scikit-sundae,
    SUNDIALS and numpy versions, e.g. ``shaftpad 0.1.0 (git 298ef32); scikit-sundae 1.2.0;
    SUNDIALS 7.1.1; numpy 2.1.0``."""
    import numpy  # imported by every caller already

    from shaftpad import __version__  # the package imports this module

    described = git_describe()
    parts = [f"shaftpad {__version__}" + (f" (git {described})" if described else "")]
    try:
        import sksundae  # the kernel method runs without it
    except ImportError:
        pass
    else:
        parts.append(f"scikit-sundae {sksundae.__version__}")
        sundials = getattr(sksundae, "SUNDIALS_VERSION", None)
        if sundials:
            parts.append(f"SUNDIALS {sundials}")
    parts.append(f"numpy {numpy.__version__}")
    return "; ".join(parts)


def provenance_attrs(history: str) -> dict[str, str]:
    """The global attributes ``history`` (the line given), ``date_created``, ``references``
    and ``source`` that every file shaftpad writes carries."""
    return {"history": history, "date_created": date_created(), "references": REFERENCES,
            "source": source()}
