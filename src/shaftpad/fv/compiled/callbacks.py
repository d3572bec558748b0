"""The compiled backend's C entry points, compiled by numba: IDA's callbacks of the shaft–pad
DAE (residual, roots, dense, band and bordered Jacobians), the bordered LU as a SUNDIALS
linear solver's operations, the step loop and the output rows' Hermite interpolation.

The callbacks call the kernels of :mod:`shaftpad.fv.compiled.kernels` on the arrays behind
IDA's vectors and matrix; the problem reaches them only through the user data
(:mod:`shaftpad.fv.compiled.layout`), so one compiled set serves every parameter set, mesh,
mode and layout. The step loop and the interpolation take one frame of addresses and sizes
(:data:`~shaftpad.fv.compiled.layout.FRAME`), so that Python calls them through ctypes.

Importing this module compiles them. Only :mod:`shaftpad.fv.compiled.image` does, once per
machine: it keeps their machine code (:func:`objects`) and later processes load that
without importing numba.
"""

from __future__ import annotations

import re

import numpy as np
from numba import carray, cfunc, njit, types

from shaftpad.fv.compiled import bordered, kernels
from shaftpad.fv.compiled import layout as L
from shaftpad.fv.compiled.native import (
    JAC_SIGNATURE,
    LS_SETUP_SIGNATURE,
    LS_SOLVE_SIGNATURE,
    LS_TYPE_SIGNATURE,
    RES_SIGNATURE,
    ROOT_SIGNATURE,
    array_at,
    bordered_args,
    ida_solve,
    int_call,
    jacobian_args,
    linear_solver_args,
    residual_args,
    roots_args,
    vector_of,
)
from shaftpad.fv.sundae import IDA_ROOT_RETURN, IDA_SUCCESS, MAX_STALLED_STEPS

__all__ = ["ENTRIES", "objects"]

#: IDA's return code for a step that succeeded with a warning, and its one-step task
#: (sundials/ida.h)
IDA_WARNING = 99
IDA_ONE_STEP = 2
#: the C signatures of the step loop, ``int loop(double t1, int64_t *frame)``, and of the
#: interpolation, ``int rows(int64_t *frame)``
LOOP_SIGNATURE = types.int32(types.double, types.CPointer(types.int64))
HERMITE_SIGNATURE = types.int32(types.CPointer(types.int64))


@cfunc(RES_SIGNATURE)
def _residual(t, yy, yp, rr, user_data):
    kernels.residual(t, *residual_args(user_data, yy, yp, rr))
    return 0


@cfunc(ROOT_SIGNATURE)
def _roots(t, yy, yp, gout, user_data):
    kernels.roots(t, *roots_args(user_data, yy, yp, gout))
    return 0


@cfunc(JAC_SIGNATURE)
def _jac_dense(t, cj, yy, yp, rr, jac, user_data, tmp1, tmp2, tmp3):
    y, ydot, J, _, data = jacobian_args(user_data, yy, yp, jac)
    kernels.jac_dense(t, cj, y, ydot, J, data)
    return 0


@cfunc(JAC_SIGNATURE)
def _jac_band(t, cj, yy, yp, rr, jac, user_data, tmp1, tmp2, tmp3):
    kernels.jac_band(t, cj, *jacobian_args(user_data, yy, yp, jac))
    return 0


@cfunc(JAC_SIGNATURE)
def _jac_bordered(t, cj, yy, yp, rr, jac, user_data, tmp1, tmp2, tmp3):
    kernels.jac_bordered(t, cj, *bordered_args(user_data, yy, yp))
    return 0


#: SUNDIALS' type of a direct linear solver (SUNLINEARSOLVER_DIRECT, sundials_linearsolver.h)
SUNLINEARSOLVER_DIRECT = 0


@cfunc(LS_TYPE_SIGNATURE)
def _ls_gettype(solver):
    return SUNLINEARSOLVER_DIRECT


@cfunc(LS_SETUP_SIGNATURE)
def _ls_setup(solver, matrix):
    M, data, _ = linear_solver_args(solver)
    return bordered.factor(M, int(data[L.N_CELLS]))


@cfunc(LS_SOLVE_SIGNATURE)
def _ls_solve(solver, matrix, x, b, tol):
    M, data, head = linear_solver_args(solver)
    bordered.solve(M, int(data[L.N_CELLS]), int(data[L.THETA0]),
                   vector_of(head, b), vector_of(head, x))
    return 0


@njit(cache=True)
def step_loop(addr, t1, y, yp, flags, terminal, budget, clock, state, out_t, out_y, out_yp,
              root_t, root_y, root_yp, root_flags):
    """IDA's steps toward t1, each appended to ``out_*``, until the segment ends (returns
    :data:`L.LOOP_DONE`) or an output array is full (:data:`L.LOOP_ROWS_FULL`,
    :data:`L.LOOP_ROOTS_FULL`: call again with room, the counters in ``state`` carry on).

    ``y``, ``yp``, ``flags`` are the arrays behind IDA's output vectors and root flags
    (addresses ``addr``); ``clock`` = [the returned time, the furthest time reached]."""
    rows, n_roots = state[L.S_ROWS], state[L.S_ROOTS]
    steps, still = state[L.S_STEPS], state[L.S_STILL]
    code = L.LOOP_DONE
    while True:
        if rows >= out_t.size:
            code = L.LOOP_ROWS_FULL
            break
        if n_roots >= root_t.size:
            code = L.LOOP_ROOTS_FULL
            break
        flag = ida_solve(addr[L.A_SOLVE], addr[L.A_MEM], t1, addr[L.A_TRET], addr[L.A_Y],
                         addr[L.A_YP], IDA_ONE_STEP)
        t = clock[0]
        if flag == IDA_ROOT_RETURN:
            int_call(addr[L.A_ROOT_INFO], addr[L.A_MEM], addr[L.A_ROOTS])
            root_t[n_roots] = t
            root_y[n_roots] = y
            root_yp[n_roots] = yp
            root_flags[n_roots] = flags
            n_roots += 1
            ends = False
            for i in range(terminal.size):
                ends = ends or (flags[i] != 0 and terminal[i] != 0)
            if not ends:  # a non-terminal root lies inside the step: go on
                continue
        out_t[rows] = t
        out_y[rows] = y
        out_yp[rows] = yp
        rows += 1
        if flag != IDA_SUCCESS and flag != IDA_WARNING:  # the stop time, a root, a failure
            state[L.S_STATUS] = flag
            break
        steps += 1
        if t > clock[1]:
            clock[1] = t
            still = 0
        else:
            still += 1
        if still > MAX_STALLED_STEPS:
            state[L.S_STATUS], state[L.S_STALLED] = IDA_ROOT_RETURN, 1
            break
        if steps >= budget:
            state[L.S_STATUS], state[L.S_SPENT] = IDA_ROOT_RETURN, 1
            break
    state[L.S_ROWS], state[L.S_ROOTS] = rows, n_roots
    state[L.S_STEPS], state[L.S_STILL] = steps, still
    return code


@cfunc(LOOP_SIGNATURE)
def _step_loop(t1, frame):
    f = carray(frame, L.FRAME)
    n, m, rows, found = f[L.F_SIZE], f[L.F_N_ROOTS], f[L.F_ROWS], f[L.F_ROOT_ROWS]
    return step_loop(array_at(f[L.F_ADDRESSES], L.ADDRESSES, np.int64), t1,
                     array_at(f[L.F_Y], n, np.float64), array_at(f[L.F_YP], n, np.float64),
                     array_at(f[L.F_FLAGS], m, np.int32), array_at(f[L.F_TERMINAL], m, np.uint8),
                     f[L.F_BUDGET], array_at(f[L.F_CLOCK], 2, np.float64),
                     array_at(f[L.F_STATE], L.COUNTERS, np.int64),
                     array_at(f[L.F_OUT_T], rows, np.float64),
                     array_at(f[L.F_OUT_Y], (rows, n), np.float64),
                     array_at(f[L.F_OUT_YP], (rows, n), np.float64),
                     array_at(f[L.F_ROOT_T], found, np.float64),
                     array_at(f[L.F_ROOT_Y], (found, n), np.float64),
                     array_at(f[L.F_ROOT_YP], (found, n), np.float64),
                     array_at(f[L.F_ROOT_FLAGS], (found, m), np.int32))


@njit(cache=True)
def hermite_rows(t, y, yp, times, out):
    """:func:`shaftpad.fv.driver.hermite_rows` compiled, into ``out``: the same interpolant,
    the same floating-point operations in the same order, one pass over the output with no
    temporaries (the numpy version makes eleven over blocks of rows)."""
    last = t.size - 1
    for k in range(times.size):
        i = min(max(np.searchsorted(t, times[k]), 1), last)
        ta = t[i - 1]
        h = t[i] - ta
        x = (times[k] - ta) / h if h > 0.0 else 0.0
        x2, x1 = x * x, 1.0 - x
        w0, w1 = (1.0 + 2.0 * x) * x1 * x1, x * x1 * x1 * h
        w2, w3 = x2 * (3.0 - 2.0 * x), x2 * (x - 1.0) * h
        for c in range(y.shape[1]):
            out[k, c] = (y[i - 1, c] * w0 + yp[i - 1, c] * w1 + y[i, c] * w2
                         + yp[i, c] * w3)


@cfunc(HERMITE_SIGNATURE)
def _hermite_rows(frame):
    f = carray(frame, L.HERMITE_FRAME)
    steps, columns, n = f[L.R_STEPS], f[L.R_COLUMNS], f[L.R_N_TIMES]
    hermite_rows(array_at(f[L.R_T], steps, np.float64),
                 array_at(f[L.R_Y], (steps, columns), np.float64),
                 array_at(f[L.R_YP], (steps, columns), np.float64),
                 array_at(f[L.R_TIMES], n, np.float64),
                 array_at(f[L.R_OUT], (n, columns), np.float64))
    return 0


#: the entry points, by the name :mod:`shaftpad.fv.compiled.image` gives their addresses
ENTRIES = {"residual": _residual, "roots": _roots, "jac_dense": _jac_dense,
           "jac_band": _jac_band, "jac_bordered": _jac_bordered, "ls_gettype": _ls_gettype,
           "ls_setup": _ls_setup, "ls_solve": _ls_solve, "step_loop": _step_loop,
           "hermite_rows": _hermite_rows}

# a function or global that a module declares and another defines (LLVM IR)
_DECLARED = re.compile(r'^(?:declare [^@]*@|@)"?([^"(\s=]+)"?(?:\(| = external )', re.M)


def objects() -> dict[str, tuple[bytes, str, list[str]]]:
    """Each entry point's machine code: (an object file, its symbol, the symbols it needs
    from the process: the Python C API, numba's C helpers, the C math library)."""
    out = {}
    for name, entry in ENTRIES.items():
        # numba keeps an entry's object file to cache it; this keeps it for the image
        _, _, (code, _) = entry._library.serialize_using_object_code()
        needed = sorted({s for s in _DECLARED.findall(entry.inspect_llvm())
                         if not s.startswith("llvm.")})
        out[name] = (bytes(code), entry.native_name, needed)
    return out
