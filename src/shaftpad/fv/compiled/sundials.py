"""SUNDIALS through ctypes: the shared libraries scikit-sundae's wheels bundle, found, checked
and loaded once per process, with the C signatures of the calls the compiled backend makes.

scikit-sundae's wheels carry SUNDIALS as shared libraries that export the whole C API:
``scikit_sundae.libs/`` with hashed file names on Linux and Windows, ``sksundae/.dylibs/``
on macOS. Only the Linux layout is exercised by the test suite; on the other two a missing
or different library is one of the reasons :func:`load` gives for the Python route.

The compiled code is built for one ABI: SUNDIALS :data:`SUNDIALS_VERSION`, double
precision, 32-bit indices (``sunindextype``); :func:`load` refuses anything else by name.
"""

from __future__ import annotations

import ctypes
import functools
import glob
import importlib.util
import os
import sys
from ctypes import POINTER, c_double, c_int, c_int32, c_long, c_void_p
from dataclasses import dataclass
from pathlib import Path

from shaftpad._software import reported_build

__all__ = ["LINEAR_SOLVER_OPS", "SUNDIALS_VERSION", "Sundials", "SundialsUnavailable",
           "library_dirs", "linear_solver_ops", "load"]

#: the SUNDIALS release the compiled backend is built against
SUNDIALS_VERSION = "7.9.0"
#: scikit-sundae's name of the index type the compiled code assumes (C ``int``: int32)
INDEX_TYPE = "int"
#: the libraries used, by their SUNDIALS name
LIBRARIES = ("core", "nvecserial", "sunmatrixdense", "sunmatrixband", "sunlinsoldense",
             "sunlinsolband", "ida")

index_t = c_int32

#: the C signatures (result, arguments) of every call, by library
SIGNATURES: dict[str, dict[str, tuple]] = {
    "core": {
        "SUNDIALSGetVersion": (c_int, [ctypes.c_char_p, c_int]),
        "SUNContext_Create": (c_int, [c_int, POINTER(c_void_p)]),
        "SUNContext_Free": (c_int, [POINTER(c_void_p)]),
        "SUNContext_ClearErrHandlers": (c_int, [c_void_p]),
        "N_VGetArrayPointer": (c_void_p, [c_void_p]),
        "N_VDestroy": (None, [c_void_p]),
        "SUNMatDestroy": (None, [c_void_p]),
        "SUNLinSolFree": (c_int, [c_void_p]),
        "SUNLinSolNewEmpty": (c_void_p, [c_void_p]),
        "SUNLinSolFreeEmpty": (None, [c_void_p]),
    },
    "nvecserial": {"N_VMake_Serial": (c_void_p, [index_t, c_void_p, c_void_p])},
    "sunmatrixdense": {
        "SUNDenseMatrix": (c_void_p, [index_t, index_t, c_void_p]),
        "SUNDenseMatrix_Data": (c_void_p, [c_void_p]),
    },
    "sunmatrixband": {
        "SUNBandMatrix": (c_void_p, [index_t, index_t, index_t, c_void_p]),
        "SUNBandMatrix_Data": (c_void_p, [c_void_p]),
    },
    "sunlinsoldense": {
        "SUNLinSol_Dense": (c_void_p, [c_void_p, c_void_p, c_void_p]),
        # (only their addresses are used: they locate the operations' slots, LINEAR_SOLVER_OPS)
        "SUNLinSolGetType_Dense": (c_int, [c_void_p]),
        "SUNLinSolSetup_Dense": (c_int, [c_void_p, c_void_p]),
        "SUNLinSolSolve_Dense": (c_int, [c_void_p, c_void_p, c_void_p, c_void_p, c_double]),
        "SUNLinSolFree_Dense": (c_int, [c_void_p]),
    },
    "sunlinsolband": {"SUNLinSol_Band": (c_void_p, [c_void_p, c_void_p, c_void_p])},
    "ida": {
        "IDACreate": (c_void_p, [c_void_p]),
        "IDAInit": (c_int, [c_void_p, c_void_p, c_double, c_void_p, c_void_p]),
        "IDAReInit": (c_int, [c_void_p, c_double, c_void_p, c_void_p]),
        "IDASVtolerances": (c_int, [c_void_p, c_double, c_void_p]),
        "IDASetUserData": (c_int, [c_void_p, c_void_p]),
        "IDASetId": (c_int, [c_void_p, c_void_p]),
        "IDASetLinearSolver": (c_int, [c_void_p, c_void_p, c_void_p]),
        "IDASetJacFn": (c_int, [c_void_p, c_void_p]),
        "IDARootInit": (c_int, [c_void_p, c_int, c_void_p]),
        "IDASetRootDirection": (c_int, [c_void_p, c_void_p]),
        "IDASetNoInactiveRootWarn": (c_int, [c_void_p]),
        "IDASetStopTime": (c_int, [c_void_p, c_double]),
        "IDAClearStopTime": (c_int, [c_void_p]),
        "IDASolve": (c_int, [c_void_p, c_double, POINTER(c_double), c_void_p, c_void_p,
                             c_int]),
        "IDAGetRootInfo": (c_int, [c_void_p, c_void_p]),
        "IDAGetNumResEvals": (c_int, [c_void_p, POINTER(c_long)]),
        "IDAGetNumJacEvals": (c_int, [c_void_p, POINTER(c_long)]),
        "IDAFree": (None, [POINTER(c_void_p)]),
    },
}


#: the operations of a SUNLinearSolver that a solver of shaftpad's own sets, by the dense
#: solver's function that fills the same slot
LINEAR_SOLVER_OPS = {"gettype": "SUNLinSolGetType_Dense", "setup": "SUNLinSolSetup_Dense",
                     "solve": "SUNLinSolSolve_Dense"}
#: the operation table's last slot (``free``), where the search stops, and its bound
_LAST_OP, _MAX_OPS = "SUNLinSolFree_Dense", 64
#: the bound of the search for the table's pointer among a SUNLinearSolver's fields
_MAX_FIELDS = 4


class SundialsUnavailable(RuntimeError):
    """The bundled SUNDIALS cannot serve the compiled backend; the message says why."""


@dataclass(frozen=True)
class Sundials:
    """The loaded libraries: every function of :data:`SIGNATURES` as an attribute."""

    libraries: dict[str, ctypes.CDLL]
    functions: dict[str, ctypes._CFuncPtr]

    def __getattr__(self, name: str):
        try:
            return self.functions[name]
        except KeyError:
            raise AttributeError(name) from None

    def address(self, name: str) -> int:
        """The address of a C function, for compiled code to call (ctypes objects inside
        compiled code would defeat numba's cache)."""
        return ctypes.cast(self.functions[name], c_void_p).value


def library_dirs() -> list[Path]:
    """Where scikit-sundae's wheels keep SUNDIALS on this platform (may not exist)."""
    spec = importlib.util.find_spec("sksundae")
    if spec is None or not spec.submodule_search_locations:
        return []
    package = Path(next(iter(spec.submodule_search_locations)))
    if sys.platform == "darwin":
        return [package / ".dylibs"]
    return [package.parent / "scikit_sundae.libs"]  # auditwheel (Linux), delvewheel (Windows)


def _library_file(directory: Path, name: str) -> Path:
    """The one file of library ``name`` in ``directory`` (its name is hashed by the wheel)."""
    if sys.platform == "darwin":
        pattern = f"libsundials_{name}*.dylib"
    elif sys.platform == "win32":
        pattern = f"*sundials_{name}*.dll"
    else:
        pattern = f"libsundials_{name}-*.so*"
    found = sorted(glob.glob(str(directory / pattern)))
    if len(found) != 1:
        raise SundialsUnavailable(
            f"{len(found)} files match {pattern} in {directory}, expected one")
    return Path(found[0])


def _check_build() -> None:
    """The version and index type scikit-sundae reports (its own build of SUNDIALS)."""
    try:
        version, index, precision = reported_build()
    except ImportError as exc:
        raise SundialsUnavailable(f"scikit-sundae cannot be imported ({exc})") from None
    if version != SUNDIALS_VERSION:
        raise SundialsUnavailable(
            f"scikit-sundae's SUNDIALS is {version}, the compiled backend needs "
            f"{SUNDIALS_VERSION}")
    if index != INDEX_TYPE or precision != "double":
        raise SundialsUnavailable(
            f"scikit-sundae's SUNDIALS uses index type {index!r} and {precision!r} reals, "
            f"the compiled backend needs {INDEX_TYPE!r} (int32) and 'double'")


@functools.cache
def load() -> Sundials:
    """The bundled SUNDIALS, checked and loaded once per process; raises
    :class:`SundialsUnavailable` with the reason when it cannot be used."""
    _check_build()
    dirs = [d for d in library_dirs() if d.is_dir()]
    if not dirs:
        where = ", ".join(str(d) for d in library_dirs()) or "(scikit-sundae not found)"
        raise SundialsUnavailable(f"no SUNDIALS library directory at {where}")
    directory = dirs[0]
    if sys.platform == "win32":  # the libraries' own dependencies sit beside them
        os.add_dll_directory(str(directory))
    libraries, functions = {}, {}
    for name in LIBRARIES:
        path = _library_file(directory, name)
        try:
            lib = libraries[name] = ctypes.CDLL(str(path))
        except OSError as exc:
            raise SundialsUnavailable(f"cannot load {path.name}: {exc}") from None
        for fname, (restype, argtypes) in SIGNATURES[name].items():
            try:
                fn = getattr(lib, fname)
            except AttributeError:
                raise SundialsUnavailable(f"{path.name} does not export {fname}") from None
            fn.restype, fn.argtypes = restype, argtypes
            functions[fname] = fn
    text = ctypes.create_string_buffer(32)
    functions["SUNDIALSGetVersion"](text, 32)
    if text.value.decode() != SUNDIALS_VERSION:
        raise SundialsUnavailable(
            f"the SUNDIALS library is {text.value.decode()}, the compiled backend needs "
            f"{SUNDIALS_VERSION}")
    return Sundials(libraries, functions)


@functools.cache
def linear_solver_ops() -> dict[str, int]:
    """The slot of each of :data:`LINEAR_SOLVER_OPS` in a SUNLinearSolver's table of
    operations, and (``"ops"``) the slot of that table's pointer in the solver, found in a
    dense solver (whose table holds the dense functions' addresses), so that the layout is
    read from the library, not assumed (SUNDIALS 7.9 put a field between ``content``, the
    first, and ``ops``). Raises :class:`SundialsUnavailable` if none holds those functions."""
    lib = load()
    ctx = c_void_p()
    if lib.SUNContext_Create(0, ctypes.byref(ctx)) != 0:
        raise SundialsUnavailable("SUNContext_Create failed")
    data = (c_double * 2)()
    vector = lib.N_VMake_Serial(2, ctypes.addressof(data), ctx)
    matrix = lib.SUNDenseMatrix(2, 2, ctx)
    solver = lib.SUNLinSol_Dense(vector, matrix, ctx)
    word = ctypes.sizeof(c_void_p)
    found: dict[str, int] = {}
    try:
        gettype = lib.address(LINEAR_SOLVER_OPS["gettype"])
        for field in range(1, _MAX_FIELDS):  # the ops field: the table that starts so
            ops = c_void_p.from_address(solver + field * word).value
            if ops and c_void_p.from_address(ops).value == gettype:
                found["ops"] = field
                break
        else:
            ops = None
        wanted = {lib.address(f): op for op, f in LINEAR_SOLVER_OPS.items()}
        last = lib.address(_LAST_OP)
        for slot in range(_MAX_OPS if ops else 0):
            address = c_void_p.from_address(ops + slot * word).value
            if address in wanted:
                found[wanted[address]] = slot
            if address == last:
                break
    finally:
        lib.SUNLinSolFree(solver)
        lib.SUNMatDestroy(matrix)
        lib.N_VDestroy(vector)
        lib.SUNContext_Free(ctypes.byref(ctx))
    if len(found) != len(LINEAR_SOLVER_OPS) + 1:
        raise SundialsUnavailable("the SUNLinearSolver operation table is not laid out as "
                                  f"SUNDIALS {SUNDIALS_VERSION}'s")
    return found
