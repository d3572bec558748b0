"""IDA driven from compiled code: one SUNDIALS IDA object per solver, compiled callbacks, and a
compiled step loop that collects every step's (τ, y, ẏ).

:class:`CompiledSegmentSolver` mirrors :class:`shaftpad.fv.sundae.SegmentSolver`: one
``solve`` per segment returns a :class:`~shaftpad.fv.sundae.Segment` (every step, the roots
found, how it ended), with the same rules:

* the IDA object is created once and re-initialised (``IDAReInit``) at every segment, with
  the end time as IDA's stop time;
* IDA runs in ``IDA_ONE_STEP`` mode inside the compiled step loop
  (:func:`shaftpad.fv.compiled.callbacks.step_loop`), which calls ``IDASolve`` through its
  address: no Python runs during a segment;
* a root of a non-terminal function is recorded and the loop goes on; a terminal one ends
  the segment with status ``IDA_ROOT_RETURN``, its state the segment's last row;
* ``budget`` steps, or more than :data:`~shaftpad.fv.sundae.MAX_STALLED_STEPS` steps in a
  row that do not advance τ, end the segment with status ``IDA_ROOT_RETURN`` and no
  terminal root, as the step-budget root function of the Python route does.

The problem is a :class:`Problem`: the addresses of its compiled residual, root and
Jacobian callbacks (C functions with IDA's signatures, whose user data is laid out in
:mod:`shaftpad.fv.compiled.layout`) and its data buffer. The step loop and the
interpolation come from the image of :mod:`shaftpad.fv.compiled.image` and are called
through ctypes, so this module imports no numba.
"""

from __future__ import annotations

import ctypes
import functools
import weakref
from collections.abc import Callable, Sequence
from ctypes import byref, c_double, c_int32, c_long, c_void_p
from dataclasses import dataclass

import numpy as np

from shaftpad.fv.compiled import layout as L
from shaftpad.fv.compiled.image import entries
from shaftpad.fv.compiled.sundials import linear_solver_ops, load
from shaftpad.fv.sundae import (
    IDA_ROOT_RETURN,
    IDA_SUCCESS,
    IDA_TSTOP_RETURN,
    Segment,
)
from shaftpad.model.errors import SimulationError

__all__ = ["CompiledSegmentSolver", "Problem", "hermite_rows", "problem"]

#: IDA's return code for a step that succeeded with a warning (sundials/ida.h)
IDA_WARNING = 99
#: the root arrays' first capacity (doubled when full)
ROOT_CAPACITY = 16
#: the step arrays' first capacity (doubled when full, up to the segment's budget): a
#: segment between two switches takes tens to hundreds of steps, and arrays of the whole
#: budget would be allocated (and their pages mapped) at every segment
ROW_CAPACITY = 256


@functools.cache
def _calls() -> tuple[Callable[..., int], Callable[..., int]]:
    """The compiled step loop and interpolation as ctypes functions."""
    found = entries()
    loop = ctypes.CFUNCTYPE(c_int32, c_double, c_void_p)(found["step_loop"])
    rows = ctypes.CFUNCTYPE(c_int32, c_void_p)(found["hermite_rows"])
    return loop, rows


@dataclass(frozen=True)
class Problem:
    """A DAE in compiled form: the addresses of its callbacks (``jacobian`` for the layout
    asked for: dense or band) and the data buffer they read."""

    residual: int
    roots: int
    jacobian: int
    data: np.ndarray
    n_roots: int


#: the compiled Jacobian of each linear solver (:data:`shaftpad.fv.linsolve.LINEAR_SOLVERS`)
JACOBIANS = {"dense": "jac_dense", "band": "jac_band", "bordered": "jac_bordered"}


def problem(data: np.ndarray, linear_solver: str) -> Problem:
    """The shaft–pad DAE of the data buffer ``data`` (:func:`~shaftpad.fv.compiled.pack.pack`)
    as a :class:`Problem`, with the Jacobian of the compiled image for ``linear_solver``
    (``"dense"``, ``"band"`` or ``"bordered"``)."""
    found = entries()
    return Problem(found["residual"], found["roots"], found[JACOBIANS[linear_solver]], data,
                   L.N_ROOTS)


@functools.cache
def _ida_messages() -> dict[int, str]:
    """scikit-sundae's text of IDA's flags, read only for a failure: importing it costs
    most of a second (scipy.optimize), which a run that succeeds never pays."""
    try:
        from sksundae._cy_ida import IDAMESSAGES
    except ImportError:  # only the messages' text is lost
        return {}
    return dict(IDAMESSAGES)


#: how a segment that did not fail ended, in IDA's words
_ENDINGS = {IDA_SUCCESS: "Successful function return.",
            IDA_TSTOP_RETURN: "Reached specified tstop.",
            IDA_ROOT_RETURN: "Detected one or more events.",
            IDA_WARNING: "Succeeded but something unusual happened."}


def _check(flag: int, call: str) -> None:
    if flag is not None and flag < 0:
        raise RuntimeError(f"{call} failed with flag {flag}")


class CompiledSegmentSolver:
    """One IDA object, called once per segment from compiled code.

    ``size`` unknowns (those IDA integrates: ``to_z`` maps the caller's (y, ẏ) to them and
    ``to_y`` rows back), ``algebraic`` their algebraic indices, ``atol`` a scalar or one per
    unknown; ``band`` = (mu, ml) for the band LU, None for the dense LU, unless
    ``bordered``: the bordered LU of :mod:`shaftpad.fv.compiled.bordered` on the dense
    layout, given to IDA as a linear solver of shaftpad's own. ``before_solve``,
    if given, runs before each segment (to write the mode into the data buffer);
    ``on_failure``, if given, solves again a segment that failed or left the finite numbers
    (same arguments as :meth:`solve`) and its segment is returned instead: compiled code
    raises no floating-point errors, another route may.
    """

    def __init__(self, problem: Problem, size: int, *, rtol: float, atol: float | np.ndarray,
                 algebraic: Sequence[int], directions: Sequence[int],
                 terminal: Sequence[bool], band: tuple[int, int] | None = None,
                 bordered: bool = False, to_z: Callable | None = None, to_y: Callable | None = None,
                 before_solve: Callable[[], None] | None = None,
                 on_failure: Callable[..., Segment] | None = None) -> None:
        lib = load()
        self.lib, self.problem, self.size = lib, problem, size
        self.n_roots = len(directions)
        if self.n_roots != problem.n_roots or len(terminal) != self.n_roots:
            raise ValueError(f"{self.n_roots} root directions for {problem.n_roots} roots")
        self.to_z, self.to_y, self.before_solve = to_z, to_y, before_solve
        self.on_failure = on_failure
        #: the output rows' interpolant, compiled like the step loop
        self.hermite_rows = hermite_rows
        self.budget = 0
        # every array C reads or writes is owned here, for the life of the IDA object
        self.y, self.yp = np.zeros(size), np.zeros(size)
        self.id = np.ones(size)
        self.id[list(algebraic)] = 0.0
        self.atol = np.broadcast_to(np.asarray(atol, dtype=float), (size,)).copy()
        self.flags = np.zeros(self.n_roots, dtype=np.int32)
        self.directions = np.asarray(directions, dtype=np.int32)
        self.terminal = np.asarray(terminal, dtype=np.uint8)
        self.tret = np.zeros(2)  # [IDASolve's returned time, the furthest time reached]
        self.state = np.zeros(L.COUNTERS, dtype=np.int64)

        ctx = c_void_p()
        _check(lib.SUNContext_Create(0, byref(ctx)), "SUNContext_Create")
        self._ctx = ctx
        lib.SUNContext_ClearErrHandlers(ctx)  # IDA's failures come back as flags, unprinted
        vec = [lib.N_VMake_Serial(size, a.ctypes.data, ctx)
               for a in (self.y, self.yp, self.id, self.atol)]
        self._vectors = vec
        self.header = np.zeros(L.USER_DATA, dtype=np.int64)
        self.linear = np.zeros(L.bordered_size(size - L.BORDER) if bordered else 0)
        if bordered:
            # IDA's matrix interface wants a matrix; the Jacobian lives in self.linear
            matrix = lib.SUNDenseMatrix(1, 1, ctx)
            solver = _bordered_solver(lib, ctx, self.header)
            data_fn, smu, ldim = "SUNDenseMatrix_Data", 0, 0
        elif band is None:
            matrix = lib.SUNDenseMatrix(size, size, ctx)
            solver = lib.SUNLinSol_Dense(vec[0], matrix, ctx)
            data_fn, smu, ldim = "SUNDenseMatrix_Data", 0, 0
        else:
            mu, ml = band
            matrix = lib.SUNBandMatrix(size, mu, ml, ctx)
            solver = lib.SUNLinSol_Band(vec[0], matrix, ctx)
            data_fn = "SUNBandMatrix_Data"
            smu = min(size - 1, mu + ml)  # SUNBandMatrix's storage upper bandwidth
            ldim = smu + ml + 1
        self._matrix, self._linsol = matrix, solver
        self.header[[L.H_GET_ARRAY, L.H_MATRIX_DATA, L.H_DATA, L.H_N_DATA,
                     L.H_SIZE, L.H_ROOTS, L.H_SMU, L.H_LDIM, L.H_LINEAR, L.H_N_LINEAR]] = [
            lib.address("N_VGetArrayPointer"), lib.address(data_fn),
            problem.data.ctypes.data, problem.data.size, size, self.n_roots, smu, ldim,
            self.linear.ctypes.data, self.linear.size]
        mem = c_void_p(lib.IDACreate(ctx))
        self._mem = mem
        _check(lib.IDASetUserData(mem, self.header.ctypes.data), "IDASetUserData")
        _check(lib.IDAInit(mem, problem.residual, 0.0, vec[0], vec[1]), "IDAInit")
        _check(lib.IDASVtolerances(mem, rtol, vec[3]), "IDASVtolerances")
        _check(lib.IDASetLinearSolver(mem, solver, matrix), "IDASetLinearSolver")
        _check(lib.IDASetJacFn(mem, problem.jacobian), "IDASetJacFn")
        _check(lib.IDARootInit(mem, self.n_roots, problem.roots), "IDARootInit")
        _check(lib.IDASetRootDirection(mem, self.directions.ctypes.data), "IDASetRootDirection")
        _check(lib.IDASetNoInactiveRootWarn(mem), "IDASetNoInactiveRootWarn")
        _check(lib.IDASetId(mem, vec[2]), "IDASetId")
        self.addr = np.array([lib.address("IDASolve"), lib.address("IDAGetRootInfo"),
                              mem.value, vec[0], vec[1],
                              self.tret.ctypes.data, self.flags.ctypes.data], dtype=np.int64)
        #: the step loop's frame: the addresses of the arrays above, then per call those
        #: of the output arrays (:meth:`_point`)
        self.frame = np.zeros(L.FRAME, dtype=np.int64)
        self.frame[[L.F_ADDRESSES, L.F_Y, L.F_YP, L.F_FLAGS, L.F_TERMINAL, L.F_CLOCK,
                    L.F_STATE, L.F_SIZE, L.F_N_ROOTS]] = [
            self.addr.ctypes.data, self.y.ctypes.data, self.yp.ctypes.data,
            self.flags.ctypes.data, self.terminal.ctypes.data, self.tret.ctypes.data,
            self.state.ctypes.data, size, self.n_roots]
        self._free = weakref.finalize(self, _free, lib, mem, solver, matrix, vec, ctx,
                                      bordered, self.header, problem.data, self.linear)

    def _point(self, out_t: np.ndarray, out_y: np.ndarray, out_yp: np.ndarray,
               roots: tuple[np.ndarray, ...]) -> None:
        """Point the frame at the output arrays of this call of the loop (C-contiguous, as
        allocated by :meth:`solve`)."""
        frame = self.frame
        frame[[L.F_OUT_T, L.F_OUT_Y, L.F_OUT_YP, L.F_ROOT_T, L.F_ROOT_Y, L.F_ROOT_YP,
               L.F_ROOT_FLAGS, L.F_ROWS, L.F_ROOT_ROWS]] = [
            out_t.ctypes.data, out_y.ctypes.data, out_yp.ctypes.data,
            *(a.ctypes.data for a in roots), out_t.size, roots[0].size]

    def solve(self, t0: float, t1: float, y0: np.ndarray, yp0: np.ndarray, budget: int,
              where: str) -> Segment:
        """Integrate from (t0, y0, ẏ0) (consistent) to t1, a terminal root, or ``budget``
        steps; ``where`` describes the mode for error messages."""
        lib, mem, n = self.lib, self._mem, self.size
        t0, t1, budget = float(t0), float(t1), int(budget)  # the C loop's types
        if self.before_solve is not None:
            self.before_solve()
        given = (t0, t1, y0, yp0, budget, where)
        if self.to_z is not None:
            y0, yp0 = self.to_z(y0, yp0)
        self.y[:], self.yp[:] = y0, yp0
        _check(lib.IDAReInit(mem, t0, self._vectors[0], self._vectors[1]), "IDAReInit")
        _check(lib.IDASetStopTime(mem, t1), "IDASetStopTime")
        self.budget = budget
        capacity = min(budget + 2, ROW_CAPACITY)  # the start, the steps, a terminal root
        out_t, out_y, out_yp = np.empty(capacity), np.empty((capacity, n)), np.empty((capacity, n))
        out_t[0], out_y[0], out_yp[0] = t0, y0, yp0
        roots = (np.empty(ROOT_CAPACITY), np.empty((ROOT_CAPACITY, n)),
                 np.empty((ROOT_CAPACITY, n)), np.empty((ROOT_CAPACITY, self.n_roots), np.int32))
        state = self.state
        state[:] = 0
        state[L.S_ROWS] = 1  # one row: the start
        self.tret[:] = t0
        frame = self.frame
        frame[L.F_BUDGET] = budget
        loop = _calls()[0]
        while True:
            self._point(out_t, out_y, out_yp, roots)
            code = loop(t1, frame.ctypes.data)
            if code == L.LOOP_DONE:
                break
            if code == L.LOOP_ROOTS_FULL:
                roots = tuple(np.concatenate([a, np.empty_like(a)]) for a in roots)
            elif out_t.size < budget + 2:
                capacity = min(budget + 2, 2 * out_t.size)
                out_t, out_y, out_yp = (_grown(a, capacity) for a in (out_t, out_y, out_yp))
            else:  # (cannot happen: the rows hold every step of the budget)
                raise SimulationError(f"IDA took more steps than its budget in {where}")
        rows, n_roots = int(state[L.S_ROWS]), int(state[L.S_ROOTS])
        to_y = self.to_y
        found = []
        for t, y, yp, info in zip(*(a[:n_roots] for a in roots), strict=True):
            if to_y is not None:
                y, yp = to_y(y), to_y(yp)
            found.append((float(t), y, yp, info))
        status = int(state[L.S_STATUS])
        if self.on_failure is not None and (status < 0
                                            or not np.isfinite(out_y[rows - 1]).all()):
            return self.on_failure(*given)
        nfev, njev = c_long(), c_long()
        lib.IDAGetNumResEvals(mem, byref(nfev))
        lib.IDAGetNumJacEvals(mem, byref(njev))
        message = (_ida_messages().get(status, f"IDA flag {status}") if status < 0
                   else _ENDINGS.get(status, f"IDA flag {status}"))
        return Segment(out_t[:rows], out_y[:rows], out_yp[:rows], status, message, found,
                       bool(state[L.S_STALLED]), nfev.value, njev.value,
                       *(() if to_y is None else (to_y,)))


def _grown(a: np.ndarray, capacity: int) -> np.ndarray:
    """``a`` in a new array of ``capacity`` rows, its rows first."""
    out = np.empty((capacity, *a.shape[1:]), dtype=a.dtype)
    out[:a.shape[0]] = a
    return out


def hermite_rows(t: np.ndarray, y: np.ndarray, yp: np.ndarray,
                 times: np.ndarray) -> np.ndarray:
    """:func:`shaftpad.fv.driver.hermite_rows` compiled
    (:func:`shaftpad.fv.compiled.callbacks.hermite_rows`): the same interpolant, the same
    floating-point operations in the same order, one pass over the output with no
    temporaries (the numpy version makes eleven over blocks of rows)."""
    t, times = (np.ascontiguousarray(a, dtype=float) for a in (t, times))
    y, yp = (np.ascontiguousarray(a, dtype=float) for a in (y, yp))
    out = np.empty((times.size, y.shape[1]))
    frame = np.zeros(L.HERMITE_FRAME, dtype=np.int64)
    frame[[L.R_T, L.R_Y, L.R_YP, L.R_TIMES, L.R_OUT, L.R_STEPS, L.R_COLUMNS, L.R_N_TIMES]] = [
        t.ctypes.data, y.ctypes.data, yp.ctypes.data, times.ctypes.data, out.ctypes.data,
        t.size, y.shape[1], times.size]
    _calls()[1](frame.ctypes.data)
    return out


def _bordered_solver(lib, ctx: c_void_p, header: np.ndarray) -> int:
    """A SUNLinearSolver whose operations are the bordered LU's compiled gettype, setup
    and solve (slots read from the library: :func:`~shaftpad.fv.compiled.sundials.
    linear_solver_ops`), and whose content is the user data ``header``, where they find
    the storage and the problem."""
    slots, found = linear_solver_ops(), entries()
    solver = lib.SUNLinSolNewEmpty(ctx)
    if not solver:
        raise RuntimeError("SUNLinSolNewEmpty failed")
    word = ctypes.sizeof(c_void_p)
    ops = c_void_p.from_address(solver + slots["ops"] * word).value
    for op in ("gettype", "setup", "solve"):
        c_void_p.from_address(ops + slots[op] * word).value = found[f"ls_{op}"]
    c_void_p.from_address(solver).value = header.ctypes.data  # the content
    return solver


def _free(lib, mem, solver, matrix, vectors, ctx, own_solver, *owned) -> None:
    """Release one solver's SUNDIALS objects (``owned``: the arrays C read, kept alive
    until here); ``own_solver``: the linear solver is :func:`_bordered_solver`'s, whose
    content is not SUNDIALS' to free."""
    lib.IDAFree(byref(mem))
    if own_solver:
        c_void_p.from_address(solver).value = None
        lib.SUNLinSolFreeEmpty(solver)
    else:
        lib.SUNLinSolFree(solver)
    lib.SUNMatDestroy(matrix)
    for v in vectors:
        lib.N_VDestroy(v)
    lib.SUNContext_Free(byref(ctx))

