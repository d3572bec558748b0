"""IDA's C callbacks of the shaft–pad DAE: numba ``cfunc``\\ s that call the kernels of
:mod:`shaftpad.fv.compiled.kernels` on the arrays behind IDA's vectors and matrix.

Each is compiled once and kept in numba's cache; the problem reaches them only through the
user data (:mod:`shaftpad.fv.compiled.native`), so one compiled set serves every parameter
set, mesh, mode and layout.
"""

from __future__ import annotations

import numpy as np
from numba import cfunc

from shaftpad.fv.compiled import kernels
from shaftpad.fv.compiled.engine import JAC_SIGNATURE, RES_SIGNATURE, ROOT_SIGNATURE, Problem
from shaftpad.fv.compiled.native import jacobian_args, residual_args, roots_args

__all__ = ["problem"]


@cfunc(RES_SIGNATURE, cache=True)
def _residual(t, yy, yp, rr, user_data):
    kernels.residual(t, *residual_args(user_data, yy, yp, rr))
    return 0


@cfunc(ROOT_SIGNATURE, cache=True)
def _roots(t, yy, yp, gout, user_data):
    kernels.roots(t, *roots_args(user_data, yy, yp, gout))
    return 0


@cfunc(JAC_SIGNATURE, cache=True)
def _jac_dense(t, cj, yy, yp, rr, jac, user_data, tmp1, tmp2, tmp3):
    y, ydot, J, _, data = jacobian_args(user_data, yy, yp, jac)
    kernels.jac_dense(t, cj, y, ydot, J, data)
    return 0


@cfunc(JAC_SIGNATURE, cache=True)
def _jac_band(t, cj, yy, yp, rr, jac, user_data, tmp1, tmp2, tmp3):
    kernels.jac_band(t, cj, *jacobian_args(user_data, yy, yp, jac))
    return 0


def problem(data: np.ndarray, band: bool) -> Problem:
    """The shaft–pad DAE of the data buffer ``data`` (:func:`~shaftpad.fv.compiled.pack.pack`)
    as a :class:`~shaftpad.fv.compiled.engine.Problem`, with the band or dense Jacobian."""
    return Problem(_residual.address, _roots.address,
                   (_jac_band if band else _jac_dense).address, data, kernels.N_ROOTS)
