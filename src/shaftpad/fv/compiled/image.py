"""The compiled backend's machine code, built once and loaded without numba.

numba compiles the entry points of :mod:`shaftpad.fv.compiled.callbacks` (IDA's callbacks,
the step loop, the Hermite rows). Importing numba and loading its own cache costs most of a
second per process, paid by every command and every worker of a sweep; the code itself
needs none of it. So the first process builds an *image*: each entry point's object file,
its symbol and the symbols it needs, kept in the user cache directory
(:func:`shaftpad._software.cache_dir`). Every later process links that image with llvmlite's
MCJIT (tens of milliseconds) and never imports numba. The image is used only under the key
it was built for (:func:`key`): this format, the Python, numba and llvmlite versions, the
host CPU and its features, and the source of every module whose code or constants are
compiled into it (:data:`SOURCES`); any change builds it again.

The symbols the code needs from outside are those numba itself provides: the Python C API
(in the process), numba's C helpers (its ``_helperlib``, ``_dynfunc`` and ``_nrt_python``
extension modules, loaded here as plain extension modules, without the numba package) and
the C math library. Each is checked before linking, since LLVM aborts the process on a
symbol it cannot resolve; a missing one makes the image unusable (:class:`ImageUnavailable`).
"""

from __future__ import annotations

import builtins
import functools
import hashlib
import importlib.machinery
import importlib.metadata
import importlib.util
import json
import sys
from pathlib import Path
from types import ModuleType

from shaftpad._software import cache_dir, replace_file

__all__ = ["ENTRY_NAMES", "SOURCES", "ImageUnavailable", "entries", "image_path", "key"]

#: the entry points the image holds (:data:`shaftpad.fv.compiled.callbacks.ENTRIES`)
ENTRY_NAMES = ("residual", "roots", "jac_dense", "jac_band", "jac_bordered", "ls_gettype",
               "ls_setup", "ls_solve", "step_loop", "hermite_rows")
#: the modules (paths below the package) whose code or constants the image compiles
SOURCES = ("fv/compiled/bordered.py", "fv/compiled/callbacks.py", "fv/compiled/kernels.py",
           "fv/compiled/layout.py", "fv/compiled/native.py", "fv/sundae.py", "model/formulas.py",
           "model/hybrid.py")
#: the image's format, part of its key, and the first bytes of its file
FORMAT = 1
MAGIC = b"shaftpad compiled image %d\n" % FORMAT
#: numba's C extension modules that define the helpers the compiled code calls, by the
#: prefix numba gives their symbols
_HELPERS = {"numba_": ("_helperlib", "_dynfunc"), "NRT_": ("core/runtime/_nrt_python",)}

#: the execution engines holding loaded images: kept for the life of the process, since
#: the solvers hold addresses into them
_engines: list = []


class ImageUnavailable(RuntimeError):
    """The compiled code can be neither loaded nor built here; the message says why."""


def _package() -> Path:
    return Path(__file__).resolve().parents[2]


def key() -> str:
    """The hex digest under which an image is valid (see the module docstring)."""
    import llvmlite
    import llvmlite.binding as llb

    try:
        numba_version = importlib.metadata.version("numba")
    except importlib.metadata.PackageNotFoundError as exc:
        raise ImageUnavailable("numba cannot be imported (it is not installed)") from exc
    digest = hashlib.sha256()
    for part in (FORMAT, sys.version_info[:2], numba_version, llvmlite.__version__,
                 llb.get_process_triple(), llb.get_host_cpu_name(),
                 llb.get_host_cpu_features().flatten()):
        digest.update(repr(part).encode())
    root = _package()
    for name in SOURCES:
        digest.update(name.encode())
        digest.update((root / name).read_bytes())
    return digest.hexdigest()


def image_path(digest: str) -> Path | None:
    """The cache file of the image with key ``digest``; None without a cache directory."""
    folder = cache_dir()
    return None if folder is None else folder / f"compiled-{digest[:32]}.image"


@functools.cache
def entries() -> dict[str, int]:
    """The address of each entry point (:data:`ENTRY_NAMES`) in this process: the cached
    image linked, or built first (numba compiles it, a few seconds to a minute).

    Raises :class:`ImageUnavailable` where it can be neither loaded nor built."""
    if importlib.util.find_spec("numba") is None:
        raise ImageUnavailable("numba cannot be imported (it is not installed)")
    try:
        import llvmlite.binding  # noqa: F401
    except ImportError as exc:
        raise ImageUnavailable(f"llvmlite cannot be imported ({exc})") from exc
    digest = key()
    path = image_path(digest)
    image = _read(path, digest) if path is not None else None
    if image is None:
        image = _build()
        if path is not None:
            _write(path, digest, image)
    return _link(image)


def _read(path: Path, digest: str) -> dict | None:
    """The image kept at ``path`` if it is whole and has the key ``digest``, else None."""
    try:
        blob = path.read_bytes()
    except OSError:
        return None  # none yet
    if not blob.startswith(MAGIC) or len(blob) < len(MAGIC) + 8:
        return None
    start = len(MAGIC) + 8
    size = int.from_bytes(blob[len(MAGIC):start], "little")
    try:
        header = json.loads(blob[start:start + size].decode())
        if header["key"] != digest or list(header["entries"]) != list(ENTRY_NAMES):
            return None
        image, at = {}, start + size
        for name, entry in header["entries"].items():
            code = blob[at:at + int(entry["size"])]
            at += len(code)
            image[name] = (code, str(entry["symbol"]), [str(s) for s in entry["needed"]])
    except (ValueError, KeyError, TypeError, AttributeError):
        return None  # not an image of this format
    whole = at == len(blob) and all(code for code, _, _ in image.values())
    return image if whole else None  # (a write cut short: None)


def _write(path: Path, digest: str, image: dict) -> None:
    """Write atomically: a process that reads at the same time sees the whole image or none.

    The format is :data:`MAGIC`, the header's length (8 bytes, little-endian), the header
    (JSON: the key, and each entry's symbol, needed symbols and size) and the object files
    in the header's order: data only, nothing that runs when read."""
    header = {"key": digest, "entries": {
        name: {"symbol": symbol, "needed": needed, "size": len(code)}
        for name, (code, symbol, needed) in image.items()}}
    encoded = json.dumps(header).encode()
    blob = b"".join([MAGIC, len(encoded).to_bytes(8, "little"), encoded,
                     *(code for code, _, _ in image.values())])
    try:
        replace_file(path, blob)
    except OSError:  # an unwritable cache: the next process builds the image again
        pass


def _build() -> dict[str, tuple[bytes, str, list[str]]]:
    try:
        import numba  # noqa: F401
    except ImportError as exc:
        raise ImageUnavailable(f"numba cannot be imported ({exc})") from exc
    try:
        from shaftpad.fv.compiled import callbacks

        return callbacks.objects()
    except Exception as exc:  # any failure to compile here is a reason to fall back
        first = next(iter(str(exc).splitlines()), "")
        raise ImageUnavailable("the compiled code cannot be built here "
                               f"({type(exc).__name__}: {first})") from exc


def _numba_extension(name: str) -> ModuleType:
    """numba's C extension module ``name`` (a path below the package), without importing
    the numba package: its helpers are plain C functions."""
    dotted = "numba." + name.replace("/", ".")
    if sys.modules.get(dotted) is not None:
        return sys.modules[dotted]
    spec = importlib.util.find_spec("numba")
    folder = Path(next(iter(spec.submodule_search_locations or ()), "")) if spec else None
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        path = None if folder is None else folder / (name + suffix)
        if path is not None and path.is_file():
            spec = importlib.util.spec_from_file_location(dotted, path)
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
            return module
    raise ImageUnavailable(f"numba's extension module {dotted} is not found")


def _helper(symbol: str) -> int | None:
    """The address numba would give ``symbol``, None if it is not one of numba's."""
    if symbol == "_Py_NoneStruct":
        return id(None)
    if symbol.startswith("PyExc_"):
        value = getattr(builtins, symbol[len("PyExc_"):], None)
        if isinstance(value, type) and issubclass(value, BaseException):
            return id(value)
        return None
    for prefix, modules in _HELPERS.items():
        if symbol.startswith(prefix):
            for module in modules:
                helpers = _numba_extension(module).c_helpers
                if symbol[len(prefix):] in helpers:
                    return helpers[symbol[len(prefix):]]
            return None
    # the C math functions numba binds to CPython's own C runtime
    return _numba_extension("_helperlib").c_helpers.get(symbol)


def _link(image: dict[str, tuple[bytes, str, list[str]]]) -> dict[str, int]:
    import llvmlite.binding as llb

    llb.initialize_native_target()
    llb.initialize_native_asmprinter()
    machine = llb.Target.from_default_triple().create_target_machine(codemodel="jitdefault")
    # (creating the engine also makes the process's own symbols, the Python C API, visible)
    engine = llb.create_mcjit_compiler(llb.parse_assembly(""), machine)
    for symbol in sorted({s for _, _, needed in image.values() for s in needed}):
        address = _helper(symbol)
        if address is not None:
            llb.add_symbol(symbol, address)
        elif not llb.address_of_symbol(symbol):
            raise ImageUnavailable(f"the compiled code needs the symbol {symbol}, which this "
                                   "process does not have")
    try:
        for code, _, _ in image.values():
            engine.add_object_file(llb.ObjectFileRef.from_data(code))
        engine.finalize_object()
    except (OSError, RuntimeError) as exc:  # an object file this platform cannot load
        raise ImageUnavailable(f"the compiled code cannot be linked here ({exc})") from exc
    _engines.append(engine)
    addresses = {name: engine.get_function_address(symbol)
                 for name, (_, symbol, _) in image.items()}
    missing = [name for name, address in addresses.items() if not address]
    if missing:
        raise ImageUnavailable(f"the compiled image lacks {', '.join(missing)}")
    return addresses
