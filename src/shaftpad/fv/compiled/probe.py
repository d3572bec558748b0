"""A linear index-1 DAE with a known solution and two roots, in compiled form: the check that
IDA driven through ctypes works (tests), and the compiled floor of the benchmark (callbacks
that cost next to nothing, on the same loop and linear solvers).

With m pairs of unknowns y = [x_0, z_0, x_1, z_1, …] and rates k_i:

    ẋ_i + k_i x_i = 0,   z_i − 2 x_i = 0,   so  x_i(t) = x_i(0) e^(−k_i t),  z_i = 2 x_i,

roots g_0 = x_0 − c (direction −1, terminal in the tests) and g_1 = z_1 − d (direction 0),
at t = ln(x_0(0)/c)/k_0 and ln(2 x_1(0)/d)/k_1. The Jacobian is lower bidiagonal (band
mu = 0, ml = 1). The data buffer is [m, c, d, k_0, …, k_(m−1)].
"""

from __future__ import annotations

import numpy as np
from numba import cfunc, njit

from shaftpad.fv.compiled.engine import Problem
from shaftpad.fv.compiled.native import (
    JAC_SIGNATURE,
    RES_SIGNATURE,
    ROOT_SIGNATURE,
    jacobian_args,
    residual_args,
    roots_args,
)

__all__ = ["N_ROOTS", "data", "problem"]

N_ROOTS = 2
#: the probe's band (mu, ml)
BAND = (0, 1)


def data(rates: np.ndarray, c: float, d: float) -> np.ndarray:
    """The data buffer of the probe with rates k_i and root levels c, d."""
    return np.concatenate([[len(rates), c, d], rates]).astype(float)


@njit(cache=True)
def residual(t, y, yp, res, data):
    m = int(data[0])
    for i in range(m):
        res[2 * i] = yp[2 * i] + data[3 + i] * y[2 * i]
        res[2 * i + 1] = y[2 * i + 1] - 2.0 * y[2 * i]


@njit(cache=True)
def roots(t, y, yp, gout, data):
    gout[0] = y[0] - data[1]
    gout[1] = y[3] - data[2]


@njit(cache=True)
def jac_dense(t, cj, y, yp, J, data):
    for i in range(int(data[0])):
        J[2 * i, 2 * i] = data[3 + i] + cj
        J[2 * i, 2 * i + 1] = -2.0
        J[2 * i + 1, 2 * i + 1] = 1.0


@njit(cache=True)
def jac_band(t, cj, y, yp, B, smu, data):
    for i in range(int(data[0])):
        B[2 * i, smu] = data[3 + i] + cj
        B[2 * i, smu + 1] = -2.0
        B[2 * i + 1, smu] = 1.0


@cfunc(RES_SIGNATURE, cache=True)
def _residual(t, yy, yp, rr, user_data):
    residual(t, *residual_args(user_data, yy, yp, rr))
    return 0


@cfunc(ROOT_SIGNATURE, cache=True)
def _roots(t, yy, yp, gout, user_data):
    roots(t, *roots_args(user_data, yy, yp, gout))
    return 0


@cfunc(JAC_SIGNATURE, cache=True)
def _jac_dense(t, cj, yy, yp, rr, jac, user_data, tmp1, tmp2, tmp3):
    y, ydot, J, _, data = jacobian_args(user_data, yy, yp, jac)
    jac_dense(t, cj, y, ydot, J, data)
    return 0


@cfunc(JAC_SIGNATURE, cache=True)
def _jac_band(t, cj, yy, yp, rr, jac, user_data, tmp1, tmp2, tmp3):
    jac_band(t, cj, *jacobian_args(user_data, yy, yp, jac))
    return 0


def problem(buffer: np.ndarray, band: bool = False) -> Problem:
    """The probe as a :class:`Problem` on ``buffer`` (:func:`data`)."""
    return Problem(_residual.address, _roots.address,
                   (_jac_band if band else _jac_dense).address, buffer, N_ROOTS)
