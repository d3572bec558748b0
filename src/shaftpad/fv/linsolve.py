"""The linear algebra of IDA's Newton iterations: dense LU for small grids, band LU above
(the Python route), the bordered LU (the compiled route).

Each Newton iteration of IDA solves (∂F/∂y + cj ∂F/∂ẏ) δ = −F. The matrix of the
finite-volume DAE (:mod:`shaftpad.fv.dae`) is tridiagonal in the cells, bordered by the dense
pressure row p − Σ V_i θ_i + u_z and a few mechanical rows and columns. Four solvers:

* ``"dense"``: IDA's dense LU with the analytic Jacobian, on the DAE itself; O(N³) a
  factorisation and O(N²) a solve, fastest up to :data:`DENSE_LU_MAX_CELLS` cells (that
  bound and the residual's :data:`~shaftpad.fv.dae.DENSE_PRODUCT_MAX_CELLS` count cells);
* ``"band"``: IDA's band LU on the cumulative-sum form of :mod:`shaftpad.fv.banded`, whose
  Jacobian is banded with half-bandwidths independent of N: O(N) a factorisation and a
  solve, chosen above :data:`DENSE_LU_MAX_CELLS` cells. scikit-sundae hands a band Jacobian to
  Python as a dense 2-D array of the system's size and copies its band out, so the band LU
  is used only while that array fits in :data:`BAND_MATRIX_BYTES` (about 2700 cells);
* ``"gmres"``: IDA's GMRES with an *exact* preconditioner, the analytic sparse Jacobian
  factorised by SciPy's SuperLU (COLAMD order, O(N) fill): one Krylov iteration per Newton
  step, but two Python calls per iteration; slower than the band LU at every size measured
  (640–2560 cells), chosen only above the band LU's memory bound;
* ``"bordered"``: the compiled backend's own, and its default at every size
  (:mod:`shaftpad.fv.compiled.bordered`): the tridiagonal block of the cells by the Thomas
  algorithm, the eight other unknowns by their Schur complement; O(N) a factorisation and
  a solve, with no matrix of N² or N × bandwidth entries.

SUNDIALS' SuperLU_MT (scikit-sundae's ``"sparse"``) costs ~0.6 ms a step whatever the size,
and LAPACK's dense LU is slower than IDA's own at every size measured: neither is used.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from shaftpad.fv.banded import BLOCK, BandedSystem
from shaftpad.fv.dae import Layout, ShaftPadDAE

__all__ = [
    "BAND_MATRIX_BYTES",
    "DENSE_LU_MAX_CELLS",
    "KRYLOV_DIM",
    "LINEAR_SOLVERS",
    "ExactSparsePreconditioner",
    "linear_solver_kind",
    "linear_solver_setup",
]

#: the largest number of cells solved with IDA's dense LU (the band LU above); measured on
#: the acceleration case (benchmarks/bench_solvers.py): dense and band per step alike at
#: 120 cells, band 1.5x faster at 200, 2x at 320
DENSE_LU_MAX_CELLS = 120

#: the largest dense array scikit-sundae may allocate to hand over a band Jacobian
BAND_MATRIX_BYTES = 64 * 2**20

#: the Krylov subspace of GMRES: room beyond the one iteration the exact preconditioner needs
KRYLOV_DIM = 5

#: the linear solvers, by name, as recorded in the output attributes
LINEAR_SOLVERS = {
    "dense": "dense LU (IDA), analytic Jacobian",
    "band": "band LU (IDA) on cumulative-sum unknowns, analytic Jacobian",
    "gmres": "GMRES (IDA) with an exact sparse-LU preconditioner (SciPy SuperLU), "
             "analytic Jacobian",
    "bordered": "bordered LU (compiled; the cells' tridiagonal block, then the Schur "
                "complement on the mechanical unknowns), analytic Jacobian",
}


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
        import scipy.sparse.linalg as spla  # (GMRES runs only: a quarter second to import)

        self.lu = spla.splu(self.matrix, permc_spec="COLAMD")
        self.n_setups += 1

    def solve(self, t, y, yp, res, rvec, zvec, cj, delta) -> None:
        """IDA preconditioner solve: z = P⁻¹ r."""
        zvec[:] = self.lu.solve(np.asarray(rvec))

    def jac_times(self, t, y, yp, res, v, Jv, cj) -> None:
        """J v = (∂F/∂y + cj ∂F/∂ẏ) v: ∂F/∂y of the last setup, the current cj."""
        v = np.asarray(v)
        Jv[:] = self.matrix @ v + (cj - self.cj) * self.mass * v


def linear_solver_kind(n_cells: int) -> str:
    """The linear solver chosen for ``n_cells`` cells (a key of :data:`LINEAR_SOLVERS`)."""
    if n_cells <= DENSE_LU_MAX_CELLS:
        return "dense"
    unknowns = Layout(n_cells).size + -(-n_cells // BLOCK)  # y and the cumulative sums
    dense_bytes = np.dtype(float).itemsize * unknowns**2  # the array handed to Python
    return "band" if dense_bytes <= BAND_MATRIX_BYTES else "gmres"


def linear_solver_setup(dae: ShaftPadDAE, kind: str | None = None
                        ) -> tuple[dict[str, Any], BandedSystem | None]:
    """The IDA options of the linear solver ``kind`` (default: :func:`linear_solver_kind`)
    for this DAE, and the banded system IDA integrates instead of the DAE itself (None: the
    DAE as it is)."""
    kind = kind or linear_solver_kind(dae.mesh.n_cells)
    if kind == "dense":
        return {"linsolver": "dense", "jacfn": dae.jacobian_dense}, None
    if kind == "band":
        system = BandedSystem(dae)
        return {"linsolver": "band", "lband": system.lband, "uband": system.uband,
                "jacfn": system.jacobian}, system
    if kind == "bordered":
        raise ValueError("linear solver 'bordered': the compiled backend's only "
                         "(shaftpad.fv.compiled.bordered)")
    if kind != "gmres":
        raise ValueError(f"linear solver {kind!r}: must be one of {', '.join(LINEAR_SOLVERS)}")
    from shaftpad.fv.sundae import IDAJacTimes, IDAPrecond

    pre = ExactSparsePreconditioner(dae)
    return {
        "linsolver": "gmres",
        "krylov_dim": KRYLOV_DIM,
        "precond": IDAPrecond(pre.setup, pre.solve),
        "jactimes": IDAJacTimes(None, pre.jac_times),
    }, None
