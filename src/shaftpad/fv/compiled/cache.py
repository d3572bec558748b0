"""Where numba keeps the compiled backend's machine code: a user cache directory.

numba's default puts its cache beside the source files, which a read-only install (a system
package, a container image) cannot write. :func:`configure` points numba at
``$SHAFTPAD_CACHE_DIR``, else ``$XDG_CACHE_HOME/shaftpad/numba``, else
``~/.cache/shaftpad/numba`` (``%LOCALAPPDATA%`` on Windows), falling back to the temporary
directory when none of them can be written. It must run before numba is imported, as numba
reads ``NUMBA_CACHE_DIR`` once, at import; a numba imported earlier is set through its
``config`` instead. A ``NUMBA_CACHE_DIR`` the user set is kept.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

__all__ = ["cache_dir", "configure"]


def _candidates() -> list[Path]:
    own = os.environ.get("SHAFTPAD_CACHE_DIR")
    if own:
        return [Path(own)]
    if sys.platform == "win32" and os.environ.get("LOCALAPPDATA"):
        base = Path(os.environ["LOCALAPPDATA"])
    elif os.environ.get("XDG_CACHE_HOME"):
        base = Path(os.environ["XDG_CACHE_HOME"])
    else:
        base = Path.home() / ".cache"
    user = f"shaftpad-{os.getuid()}" if hasattr(os, "getuid") else "shaftpad"
    return [base / "shaftpad" / "numba", Path(tempfile.gettempdir()) / user / "numba"]


def _writable(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(path, os.W_OK | os.X_OK)


def cache_dir() -> Path | None:
    """The first writable cache directory (created), or None if none can be written."""
    for path in _candidates():
        if _writable(path):
            return path
    return None


def configure() -> Path | None:
    """Point numba's cache at :func:`cache_dir` (unless ``NUMBA_CACHE_DIR`` is set);
    returns the directory used, None if numba's own choice is kept."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    path = cache_dir()
    if path is None:
        return None
    os.environ["NUMBA_CACHE_DIR"] = str(path)
    config = sys.modules.get("numba.core.config")
    if config is not None:  # numba was imported before shaftpad: set what it read
        config.CACHE_DIR = str(path)
    return path
