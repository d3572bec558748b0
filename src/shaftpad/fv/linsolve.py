"""The linear algebra of IDA's Newton iterations: dense LU for small grids, sparse LU above.

Each Newton iteration of IDA solves (∂F/∂y + cj ∂F/∂ẏ) δ = −F. The matrix of the
finite-volume DAE (:mod:`shaftpad.fv.dae`) is tridiagonal in the cells, bordered by the dense
pressure row p − Σ V_i θ_i + u_z and a few mechanical rows and columns, so

* up to :data:`DENSE_LIMIT` cells IDA's own dense LU with the analytic Jacobian is fastest;
* above it, a plain band solver does not fit (the pressure row couples every cell), and
  SUNDIALS' SuperLU_MT as bound by scikit-sundae costs ~8 ms a factorisation whatever the
  size. shaftpad then runs IDA's GMRES with an *exact* preconditioner: the setup factorises
  the analytic sparse Jacobian with SciPy's SuperLU (fill-reducing COLAMD order; the
  bordered pattern gives O(N) fill), the solve applies it, and the matrix–vector product is
  the analytic sparse Jacobian too. GMRES then converges in one iteration, so each Newton
  step costs one sparse triangular solve, O(N), and the cost per step grows linearly with
  the grid.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse.linalg as spla
from sksundae.ida import IDAJacTimes, IDAPrecond

from shaftpad.fv.dae import ShaftPadDAE

__all__ = [
    "DENSE_LIMIT",
    "ExactSparsePreconditioner",
    "linear_solver_name",
    "linear_solver_options",
]

#: the largest number of cells solved with IDA's dense LU (the exact-preconditioned GMRES
#: above); measured on the acceleration case (2 cores): dense 0.19 s, GMRES 0.30 s at
#: 320 cells; 0.81 s and 0.38 s at 640
DENSE_LIMIT = 400


class ExactSparsePreconditioner:
    """P = ∂F/∂y + cj ∂F/∂ẏ itself, factorised by SciPy's SuperLU at each IDA setup."""

    def __init__(self, dae: ShaftPadDAE) -> None:
        self.dae = dae
        self.matrix = None
        self.lu = None
        self.cj = 0.0
        self.n_setups = 0
        #: ∂F/∂ẏ is the identity on the differential unknowns and 0 on the algebraic ones
        self.mass = np.ones(dae.layout.size)
        self.mass[dae.layout.algebraic] = 0.0

    def setup(self, t, y, yp, res, cj) -> None:
        """IDA preconditioner setup: assemble and factorise the iteration matrix."""
        self.matrix = self.dae.jacobian_matrix(t, y, cj)
        self.cj = cj
        self.lu = spla.splu(self.matrix, permc_spec="COLAMD")
        self.n_setups += 1

    def solve(self, t, y, yp, res, rvec, zvec, cj, delta) -> None:
        """IDA preconditioner solve: z = P⁻¹ r."""
        zvec[:] = self.lu.solve(np.asarray(rvec))

    def jac_times(self, t, y, yp, res, v, Jv, cj) -> None:
        """J v = (∂F/∂y + cj ∂F/∂ẏ) v: ∂F/∂y of the last setup, the current cj."""
        v = np.asarray(v)
        Jv[:] = self.matrix @ v + (cj - self.cj) * self.mass * v


def linear_solver_name(n_cells: int) -> str:
    """The linear solver used for ``n_cells`` cells, as recorded in the output attributes."""
    if n_cells <= DENSE_LIMIT:
        return "dense LU (IDA), analytic Jacobian"
    return "GMRES (IDA) with an exact sparse-LU preconditioner (SciPy SuperLU), analytic Jacobian"


def linear_solver_options(dae: ShaftPadDAE) -> dict[str, Any]:
    """The IDA options of the linear solver for this DAE (see the module docstring)."""
    if dae.mesh.n_cells <= DENSE_LIMIT:
        return {"linsolver": "dense", "jacfn": dae.jacobian_dense}
    pre = ExactSparsePreconditioner(dae)
    return {
        "linsolver": "gmres",
        "krylov_dim": 5,
        "precond": IDAPrecond(pre.setup, pre.solve),
        "jactimes": IDAJacTimes(None, pre.jac_times),
    }
