"""Where numba keeps its cache of the compiled kernels: the user cache directory of
:func:`shaftpad._software.cache_dir`, beside the image of the machine code
(:mod:`shaftpad.fv.compiled.image`). numba compiles only when the image is built: with its
cache, a new image (another version of shaftpad's sources) compiles only what changed.

:func:`configure` must run before numba is imported, as numba reads ``NUMBA_CACHE_DIR``
once, at import; a numba imported earlier is set through its ``config`` instead. A
``NUMBA_CACHE_DIR`` the user set is kept.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from shaftpad._software import cache_dir

__all__ = ["cache_dir", "configure"]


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
