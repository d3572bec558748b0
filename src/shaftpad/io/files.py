"""Writing files so that nothing a user has is lost: check the path first, write atomically.

Every file shaftpad writes (netCDF results, figures, maps) goes through
:func:`atomic_write`: the content is written to a temporary file in the target's folder and
renamed over the target only when complete, so a failed or interrupted write leaves any
existing file untouched.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

__all__ = ["atomic_write", "check_output_path"]


def check_output_path(path: str | os.PathLike[str]) -> Path:
    """The folder of ``path`` if a file can be written there; else an OSError naming it.

    Called before a run as well, so that a bad output path fails before the work.
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise OSError(f"cannot write '{path}': folder '{folder}' does not exist")
    if path.is_dir():
        raise OSError(f"cannot write '{path}': it is a folder")
    if not os.access(folder, os.W_OK):
        raise OSError(f"cannot write '{path}': folder '{folder}' is not writable")
    return folder


def atomic_write(path: str | os.PathLike[str], write: Callable[[str], None]) -> Path:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then rename it to ``path``."""
    path = Path(path)
    folder = check_output_path(path)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
