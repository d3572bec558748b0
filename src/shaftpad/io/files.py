"""Writing files so that nothing a user has is lost: check the path first, write atomically.

Every file shaftpad writes (netCDF results, figures, maps) goes through
:func:`atomic_write`: the content is written to a temporary file ``.NAME.<pid>-<random>.tmp``
in the target's folder and renamed over the target only when complete, so a failed or
interrupted write leaves any existing file untouched. Before it writes, it removes the
temporary files of the same target left by a process that no longer runs (killed during a
write).

:func:`check_output_path` refuses, before any work, an output that is a folder or not a
regular file, a read-only existing file, a missing or read-only folder, and an output that
is one of the command's inputs (the same file under any name, hard links included). A
symbolic link is written through: its target is replaced atomically, the link stays.
"""

from __future__ import annotations

import os
import re
import stat
import tempfile
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

__all__ = ["OutputPathError", "atomic_write", "check_output_path", "check_outputs",
           "partial_path", "remove_stale_temporaries"]

#: the part between ``.NAME.`` and ``.tmp``: the writer's process id and mkstemp's letters
_OWNER = re.compile(r"^(?P<pid>[0-9]+)-[A-Za-z0-9_]+$")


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


def check_output_path(path: str | os.PathLike[str],
                      inputs: Iterable[str | os.PathLike[str]] = ()) -> Path:
    """The folder that a write to ``path`` writes in; else an :class:`OutputPathError`.

    ``inputs`` are the files the command reads (case file, data file, another output of
    the same command): an output that is one of them is refused. Called before the work, so
    that a bad output path fails in milliseconds.
    """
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
            raise OutputPathError(f"cannot write '{path}': it is not a regular file")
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
        if not (name.startswith(prefix) and name.endswith(".tmp")) or not entry.is_file(
                follow_symlinks=False):
            continue
        owner = _OWNER.match(name[len(prefix):-len(".tmp")])
        if owner and _alive(int(owner["pid"])):
            continue
        try:
            os.unlink(entry.path)
            removed.append(Path(entry.path))
        except OSError:  # gone already, or not ours to remove: leave it
            pass
    return removed


def atomic_write(path: str | os.PathLike[str], write: Callable[[str], None],
                 inputs: Iterable[str | os.PathLike[str]] = ()) -> Path:
    """Call ``write(tmp)`` on a temporary file beside ``path``'s target, then rename it over
    the target; returns ``path``. A symbolic link ``path`` stays, its target is replaced."""
    path = Path(path)
    folder = check_output_path(path, inputs)
    target = _target(path)
    remove_stale_temporaries(target)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{target.name}.{os.getpid()}-",
                               suffix=".tmp")
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o644)
        os.replace(tmp, target)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        if exc.filename is None:  # a library's error without a path: name the user's
            raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from exc
        raise
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
