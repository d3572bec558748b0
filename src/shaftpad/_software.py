"""What shaftpad runs on, found without importing it: the user cache directory of its
compiled code, and the SUNDIALS build that scikit-sundae reports.

The cache directory is ``$SHAFTPAD_CACHE_DIR``, else ``$XDG_CACHE_HOME/shaftpad/numba``,
else ``~/.cache/shaftpad/numba`` (``%LOCALAPPDATA%`` on Windows), falling back to the
temporary directory when none of them can be written: numba's default, beside the source
files, is not writable in a read-only install.

Importing scikit-sundae imports scipy.optimize, most of a second that a run on the compiled
route never needs; so its build (:func:`reported_build`) is asked once and then kept in the
cache directory. Nothing of shaftpad is imported here.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import json
import os
import sys
import tempfile
from pathlib import Path

__all__ = ["BUILD_CACHE", "cache_dir", "replace_file", "reported_build"]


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


#: the files in the user cache directory that remember what scikit-sundae's build reports:
#: one per installation (``sundials-build-<hash of its path>.json``), so that environments
#: used in turn do not ask again at every switch
BUILD_CACHE = "sundials-build"


def reported_build() -> tuple[str | None, str | None, str | None]:
    """(SUNDIALS version, index type, real type) of scikit-sundae's build.

    Importing scikit-sundae imports scipy.optimize, most of a second that a compiled run
    never needs otherwise; so the answer is kept in the user cache directory, keyed by the
    size and modification time of the extension module that reports it, and read from
    there while that file is unchanged."""
    key = _build_key()
    cache = _build_cache_file(key)
    if key is not None and cache is not None:
        try:
            saved = json.loads(cache.read_text())
            if saved.get("key") == key:
                return tuple(saved["build"])  # type: ignore[return-value]
        except (OSError, ValueError, KeyError, TypeError):
            pass  # no cache, or an unreadable one: ask scikit-sundae
    from sksundae import _cy_common  # (ImportError: the caller says what it means)

    build = tuple(getattr(_cy_common, name, None) for name in (
        "SUNDIALS_VERSION", "SUNDIALS_INT_TYPE", "SUNDIALS_FLOAT_TYPE"))
    if key is not None and cache is not None:
        try:
            replace_file(cache, json.dumps({"key": key, "build": build}).encode())
        except OSError:
            pass  # a read-only cache: ask again next time
    return build  # type: ignore[return-value]


def replace_file(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file beside it and a rename, so that
    a process reading it meanwhile (another worker, another command) sees the old file or
    the new one whole. OSError if it cannot be written; no temporary file is left."""
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data)
        os.replace(temporary, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        raise


def _build_key() -> list | None:
    """The identity of scikit-sundae's ``_cy_common`` extension file, found without
    importing the package; None if it cannot be found."""
    spec = importlib.util.find_spec("sksundae")
    if spec is None or not spec.submodule_search_locations:
        return None
    package = Path(next(iter(spec.submodule_search_locations)))
    found = sorted(package.glob("_cy_common*"))
    found = [f for f in found if f.suffix in (".so", ".pyd", ".dylib")]
    if len(found) != 1:
        return None
    stat = found[0].stat()
    return [str(found[0]), stat.st_size, stat.st_mtime_ns]


def _build_cache_file(key: list | None = None) -> Path | None:
    """The cache file of the installation ``key`` identifies (:func:`_build_key`)."""
    directory = cache_dir()
    key = _build_key() if key is None else key
    if directory is None or key is None:
        return None
    digest = hashlib.sha256(str(key[0]).encode()).hexdigest()[:16]
    return directory / f"{BUILD_CACHE}-{digest}.json"
