"""Writing files so that nothing a user has is lost: check the path first, write atomically.

Every file shaftpad writes (netCDF results, figures, maps) goes through
:func:`atomic_write`: the content is written into a temporary folder
``.NAME.<pid>-<random>.tmp`` in the target's folder and renamed over the target only when
complete, so a failed or interrupted write leaves any existing file untouched. Before it
writes, it removes the temporaries of the same target left by a process that no longer runs
(killed during a write).

A signal (SIGINT, SIGTERM, SIGHUP) never interrupts the writing library: the write runs in a
thread while this one waits, so the signal's handler runs here, outside the library's locks.
The write is then given :data:`WRITE_GRACE` seconds to end and is abandoned after that; in
either case its temporary is removed and the old file stays. The rename and the clean-up
run with the signals deferred (:func:`deferred_signals`).

:func:`check_output_path` refuses, before any work, an output that is a folder or not a
regular file, a read-only existing file, a missing or read-only folder, and an output that
is one of the command's inputs (the same file under any name, hard links included). A
symbolic link is written through: its target is replaced atomically, the link stays.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import signal
import stat
import tempfile
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from pathlib import Path

from shaftpad.model.parameters import ParameterError

__all__ = ["OutputPathError", "WRITE_GRACE", "atomic_write", "check_input_file",
           "check_output_path", "check_outputs", "deferred_signals", "partial_path",
           "remove_stale_temporaries"]

#: the part between ``.NAME.`` and ``.tmp``: the writer's process id and mkdtemp's letters
_OWNER = re.compile(r"^(?P<pid>[0-9]+)-[A-Za-z0-9_]+$")
#: signals that stop a command; held back while a file is renamed into place
DEFERRED_SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP")
                         if hasattr(signal, name))
#: seconds an interrupted write may take to end before it is abandoned (its result is
#: discarded either way; waiting lets a short write release the library's lock)
WRITE_GRACE = 1.0


class OutputPathError(OSError):
    """An output path that must not or cannot be written (exit code 2)."""


def _target(path: Path) -> Path:
    """The file a write to ``path`` replaces: the end of its chain of symbolic links."""
    return Path(os.path.realpath(path)) if path.is_symlink() else path


def _same_file(a: Path, b: Path) -> bool:
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:  # one of them does not exist (yet): not the same file
        return False


def _kind(mode: int) -> str:
    """What a file that is not a regular file is, for a message."""
    return ("a folder" if stat.S_ISDIR(mode) else "a FIFO (named pipe)" if stat.S_ISFIFO(mode)
            else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else
            "a socket" if stat.S_ISSOCK(mode) else "not a regular file")


def check_input_file(path: str | os.PathLike[str], what: str) -> Path:
    """``path`` if it names an existing regular file; else a :class:`ParameterError` naming
    ``what`` (e.g. ``"--restart-from"``): an empty path, a missing file, a folder or a FIFO
    (whose open would block until someone writes to it)."""
    if not os.fspath(path).strip():
        raise ParameterError(f"{what} is an empty path: give a file")
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        raise ParameterError(f"{what} '{path}' does not exist") from None
    except OSError as exc:
        raise ParameterError(f"cannot read {what} '{path}': {exc.strerror or exc}") from None
    if not stat.S_ISREG(mode):
        raise ParameterError(f"{what} '{path}' is {_kind(mode)}: it must be a regular file")
    return Path(path)


def check_output_path(path: str | os.PathLike[str],
                      inputs: Iterable[str | os.PathLike[str]] = ()) -> Path:
    """The folder that a write to ``path`` writes in; else an :class:`OutputPathError`.

    ``inputs`` are the files the command reads (case file, data file, another output of
    the same command): an output that is one of them is refused. Called before the work, so
    that a bad output path fails in milliseconds.
    """
    if not os.fspath(path).strip():
        raise OutputPathError("cannot write '': an empty output path; give a file name")
    path = Path(path)
    target = _target(path)
    folder = target.parent if str(target.parent) else Path(".")
    for source in inputs:
        if _same_file(path, Path(source)):
            raise OutputPathError(f"cannot write '{path}': it is the input '{source}' of this "
                                  "command; choose another output path")
    if not folder.is_dir():
        raise OutputPathError(f"cannot write '{path}': folder '{folder}' does not exist")
    if target.is_dir():
        raise OutputPathError(f"cannot write '{path}': it is a folder")
    if target.exists():
        mode = target.stat().st_mode
        if not stat.S_ISREG(mode):
            raise OutputPathError(f"cannot write '{path}': it is {_kind(mode)}, not a "
                                  "regular file")
        # the write bits, not os.access: root may write anything, but a file made read-only
        # says that its owner wants it kept
        if not mode & 0o222 or not os.access(target, os.W_OK):
            raise OutputPathError(f"cannot write '{path}': the existing file is read-only; "
                                  "make it writable, remove it or choose another output path")
    if not os.access(folder, os.W_OK):
        raise OutputPathError(f"cannot write '{path}': folder '{folder}' is not writable")
    return folder


def check_outputs(outputs: Sequence[str | os.PathLike[str]],
                  inputs: Iterable[str | os.PathLike[str]] = ()) -> None:
    """:func:`check_output_path` for every output of a command: none may be an input or
    another of the outputs."""
    inputs = list(inputs)
    for k, output in enumerate(outputs):
        for other in outputs[:k]:
            if _same_file(Path(output), Path(other)):
                raise OutputPathError(f"cannot write '{output}': it is also the output "
                                      f"'{other}' of this command; choose another path")
        check_output_path(output, inputs)


def partial_path(path: str | os.PathLike[str]) -> Path:
    """Where a run that stopped early goes when ``path`` already holds a file:
    ``NAME.partial.SUFFIX`` beside it (``result.nc`` → ``result.partial.nc``)."""
    path = Path(path)
    return path.with_name(f"{path.stem}.partial{path.suffix}")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    return True


def remove_stale_temporaries(path: str | os.PathLike[str]) -> list[Path]:
    """Remove the temporary files ``.NAME.*.tmp`` of the target ``path`` whose writer no
    longer runs (a write killed midway); returns what was removed.

    A temporary file of a live process (a concurrent writer) is kept; one without a process
    id in its name (an older shaftpad) is stale by definition.
    """
    target = _target(Path(path))
    folder = target.parent if str(target.parent) else Path(".")
    prefix, removed = f".{target.name}.", []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        name = entry.name
        if not (name.startswith(prefix) and name.endswith(".tmp")) or entry.is_symlink():
            continue
        owner = _OWNER.match(name[len(prefix):-len(".tmp")])
        if owner and _alive(int(owner["pid"])):
            continue
        try:
            if entry.is_dir():
                shutil.rmtree(entry.path)
            else:  # the temporary file of an older shaftpad
                os.unlink(entry.path)
            removed.append(Path(entry.path))
        except OSError:  # gone already, or not ours to remove: leave it
            pass
    return removed


@contextlib.contextmanager
def deferred_signals() -> Iterator[list[int]]:
    """Hold SIGINT, SIGTERM and SIGHUP back for the block, which gets the list of those that
    arrived; the first is then handed to the handler that was in place (which stops the
    command). Outside the main thread, where handlers cannot be set, the block just runs."""
    pending: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield pending
        return
    previous = {s: signal.signal(s, lambda signum, frame: pending.append(signum))
                for s in DEFERRED_SIGNALS}
    try:
        yield pending
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        if pending:
            handler = previous[pending[0]]
            if callable(handler):
                handler(pending[0], None)
            elif handler == signal.SIG_DFL:
                signal.raise_signal(pending[0])


def _remove(folder: str) -> None:
    """Remove the temporary ``folder``; retried, as an abandoned writer may still be
    creating its file there (once the folder is gone it cannot create anything)."""
    for _ in range(100):
        shutil.rmtree(folder, ignore_errors=True)
        if not os.path.lexists(folder):
            return
        time.sleep(0.01)


def _run_writer(write: Callable[[str], None], tmp: str) -> None:
    """``write(tmp)`` in a thread, waited for here, where a signal's handler then runs; an
    interrupted write gets :data:`WRITE_GRACE` seconds to end, then it is abandoned."""
    if threading.current_thread() is not threading.main_thread():
        write(tmp)  # no handler can run in this thread: nothing to keep the library from
        return
    failure: list[BaseException] = []

    def target() -> None:
        try:
            write(tmp)
        except BaseException as exc:  # handed to the waiting thread, never printed
            failure.append(exc)

    writer = threading.Thread(target=target, name="shaftpad-write", daemon=True)
    writer.start()
    try:
        while writer.is_alive():
            writer.join(0.05)
    except BaseException:
        with deferred_signals():
            writer.join(WRITE_GRACE)
        raise
    if failure:
        raise failure[0]


def _user_error(exc: OSError, path: Path, folder: str) -> OSError | None:
    """``exc`` naming the user's ``path`` if it names none or the temporary ``folder``."""
    named = str(exc.filename) if exc.filename is not None else None
    if named is not None and not named.startswith(folder):
        return None
    return OSError(exc.errno, exc.strerror or str(exc), str(path))


def atomic_write(path: str | os.PathLike[str], write: Callable[[str], None],
                 inputs: Iterable[str | os.PathLike[str]] = ()) -> Path:
    """Call ``write(tmp)`` on a path in a temporary folder beside ``path``'s target, then
    rename it over the target; returns ``path``. A symbolic link ``path`` stays, its target
    is replaced. A signal during the write abandons it (see the module docstring); a write
    that must be completed (a sweep's checkpoint) runs inside :func:`deferred_signals`."""
    path = Path(path)
    folder = check_output_path(path, inputs)
    target = _target(path)
    remove_stale_temporaries(target)
    tmp_folder = tempfile.mkdtemp(dir=folder, prefix=f".{target.name}.{os.getpid()}-",
                                  suffix=".tmp")
    tmp = os.path.join(tmp_folder, target.name)
    try:
        _run_writer(write, tmp)
        with deferred_signals():
            os.chmod(tmp, 0o644)
            os.replace(tmp, target)
            _remove(tmp_folder)
    except OSError as exc:
        with deferred_signals():
            _remove(tmp_folder)
        mapped = _user_error(exc, path, tmp_folder)
        if mapped is not None:  # a library's error without a path, or the temporary's
            raise mapped from exc
        raise
    except BaseException:
        with deferred_signals():
            _remove(tmp_folder)
        raise
    return path
