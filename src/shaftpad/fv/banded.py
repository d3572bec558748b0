"""The finite-volume DAE in banded form, for IDA's band LU: cumulative-sum unknowns.

The Jacobian of :class:`~shaftpad.fv.dae.ShaftPadDAE` is tridiagonal in the cells but
bordered by the pressure row p − (Σ V_i θ_i − u_z) of (8), (10), (14), which couples every
cell, so no ordering of its unknowns is banded. With one cumulative sum per block of B
cells (:data:`BLOCK`),

    S_k = S_(k−1) + Σ_(i in block k) V_i θ_i,   S_0 = 0   (K = ⌈N/B⌉ algebraic unknowns),

the pressure row becomes p − (S_K − u_z), and with each S_k placed after its block,

    z = [θ_1 … θ_B, S_1, θ_(B+1) … θ_2B, S_2, …, θ_N, S_K, θ_s, p, λ, u_z, w, ω2, φ2, φ1],

every entry of the Jacobian lies within max(B + 1, 4) places below and 6 above the diagonal
(:attr:`lband`, :attr:`uband`) whatever N, so that IDA factors and solves it in O(N).
B = 1 would give the smallest band but twice the unknowns, and IDA's own vector work per
step grows with the unknowns (benchmarks/bench_linear_algebra.py).

The S_k are linear functions of θ, exact after every Newton iteration; they carry no error
of their own, so they are left out of IDA's error test (an absolute tolerance so large
that their weight vanishes), and the tolerances of the other unknowns are scaled by
√(m / (m + K)) (m unknowns of y) so that IDA's weighted RMS norm of y's error is the one of
the plain DAE: the same error test, only the linear algebra changes.

The residual is A_mode z + M ż plus the DAE's own scalar terms
(:meth:`ShaftPadDAE.add_sources`); the Jacobian is the DAE's, moved; the root functions
are the DAE's, on y = :meth:`to_y` (z).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from shaftpad.fv.dae import OMEGA2, PHI1, PHI2, UZ, ShaftPadDAE, W
from shaftpad.fv.matvec import CSRProduct
from shaftpad.model.modes import Mode

if TYPE_CHECKING:
    import scipy.sparse as sp

__all__ = ["BandedSystem"]

#: the absolute tolerance of the S_k: large enough that their error weight is 0
S_ATOL = 1e30
#: cells per cumulative sum: 8 and 16 measured best (within noise) at 200–2560 cells
BLOCK = 16


class BandedSystem:
    """The cumulative-sum form of one :class:`ShaftPadDAE`, in banded order, with one
    cumulative sum per ``block`` cells."""

    def __init__(self, dae: ShaftPadDAE, block: int = BLOCK) -> None:
        self.dae = dae
        lay, n = dae.layout, dae.mesh.n_cells
        m = lay.size
        starts = np.arange(0, n, block)  # the first cell of each block
        k = starts.size
        #: unknowns of y, of z (y and the K cumulative sums)
        self.m, self.size = m, m + k
        theta = np.arange(lay.theta.start, lay.theta.stop)
        order = np.insert(theta, starts[1:], m + np.arange(k - 1))  # S_k after its block
        tail = [m + k - 1, lay.theta_s, lay.p, lay.lam, UZ, W, OMEGA2, PHI2, PHI1]
        inverse = np.empty(m + k, dtype=int)
        inverse[np.concatenate([order, tail])] = np.arange(m + k)
        #: the positions in z of y's unknowns and of the S_k
        self.pos_y, self.pos_s = inverse[:m], inverse[m:]
        self._starts = starts
        self._z_p, self._z_sK = int(self.pos_y[lay.p]), int(self.pos_s[-1])
        self._volumes = dae.mesh.volumes
        # the Jacobian: the DAE's pattern without the p row's θ entries, the S rows, and
        # (p, S_K); its values in this order are those of :meth:`jacobian_values`
        rows, cols = dae.jac_rows, dae.jac_cols
        in_theta = (cols >= lay.theta.start) & (cols < lay.theta.stop)
        self._keep = ~((rows == lay.p) & in_theta)
        self._n_dae = int(self._keep.sum())
        self._kept = np.flatnonzero(self._keep)
        s = self.pos_s
        cell_block = np.repeat(np.arange(k), np.diff(np.append(starts, n)))
        jac_rows = np.concatenate([self.pos_y[rows[self._keep]], s, s[1:], s[cell_block],
                                   [self._z_p]])
        jac_cols = np.concatenate([self.pos_y[cols[self._keep]], s, s[:-1],
                                   self.pos_y[lay.theta], [self._z_sK]])
        self._values = np.empty(jac_rows.size)
        self._values[self._n_dae:-1] = np.concatenate([np.ones(k), -np.ones(k - 1),
                                                       -self._volumes])
        #: the half-bandwidths of the Jacobian in z
        self.lband = int(np.max(jac_rows - jac_cols))
        self.uband = int(np.max(jac_cols - jac_rows))
        self._jac_rows, self._jac_cols = jac_rows, jac_cols
        # the matrix IDA gets is a dense (m + K)² array: writing its entries in memory order
        # touches each row once, where the pattern's order jumps a row per entry
        flat = jac_rows * self.size + jac_cols
        self._write_order = np.argsort(flat)
        self._flat = flat[self._write_order]
        #: the algebraic unknowns in z: θ_s, p, λ and the S_k
        self.algebraic = sorted([*self.pos_y[lay.algebraic].tolist(), *s.tolist()])
        #: ∂F/∂ż: 1 on the differential unknowns (those of y but θ_s, p, λ)
        self._mass = np.zeros(self.size)
        self._mass[self.pos_y] = 1.0
        self._mass[self.algebraic] = 0.0
        self._mass_zp = np.empty(self.size)
        self._source_rows = tuple(int(self.pos_y[i]) for i in dae._source_rows)
        self._z_ts, self._z_lam = int(self.pos_y[lay.theta_s]), int(self.pos_y[lay.lam])
        self._z_w = int(self.pos_y[W])
        self._linear: dict[Mode, CSRProduct] = {}
        self._y = np.empty(m)

    # --- conversions -----------------------------------------------------------------
    def to_z(self, y: np.ndarray, yp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(z, ż) of a consistent (y, ẏ): S_k and Ṡ_k the block sums of V_i θ_i, V_i θ̇_i."""
        z, zp = np.empty(self.size), np.empty(self.size)
        th = self.dae.layout.theta
        z[self.pos_y], zp[self.pos_y] = y, yp
        z[self.pos_s] = np.cumsum(np.add.reduceat(self._volumes * y[th], self._starts))
        zp[self.pos_s] = np.cumsum(np.add.reduceat(self._volumes * yp[th], self._starts))
        return z, zp

    def to_y(self, z: np.ndarray) -> np.ndarray:
        """The y rows of z rows (the last axis)."""
        return np.take(z, self.pos_y, axis=-1)

    def tolerances(self, rtol: float, atol: float) -> tuple[float, np.ndarray]:
        """(rtol, atol vector) for IDA on z with the error test of the plain DAE on y."""
        scale = np.sqrt(self.m / self.size)
        atols = np.full(self.size, S_ATOL)
        atols[self.pos_y] = scale * atol
        return scale * rtol, atols

    # --- IDA's functions on z ----------------------------------------------------------
    def residual(self, t: float, z: np.ndarray, zp: np.ndarray, res: np.ndarray) -> None:
        """F on z (IDA's ``resfn``): A_mode z + M ż, A_mode the Jacobian at z = 0, cj = 0
        (the DAE's rows, with p − (S_K − u_z) for the pressure, and the sum rows
        S_k − S_(k−1) − Σ V_i θ_i),
        plus the DAE's scalar terms (:meth:`ShaftPadDAE.add_sources`)."""
        dae = self.dae
        product = self._linear.get(dae.mode)
        if product is None:
            product = self._linear[dae.mode] = CSRProduct(self._linear_part())
        product(z, res)
        res += np.multiply(self._mass, zp, out=self._mass_zp)
        ts, p, lam = z[self._z_ts:self._z_lam + 1].tolist()
        dae.add_sources(t, res, z.item(self._z_w), p, lam, ts, self._source_rows)

    def _linear_part(self) -> sp.csr_matrix:
        """A_mode of :meth:`residual` in the DAE's current mode."""
        import scipy.sparse as sp

        values = self.jacobian_values(0.0, np.zeros(self.size), 0.0)
        return sp.csr_matrix((values.copy(), (self._jac_rows, self._jac_cols)),
                             shape=(self.size, self.size))

    def jacobian_values(self, t: float, z: np.ndarray, cj: float) -> np.ndarray:
        """∂F/∂z + cj ∂F/∂ż at the pattern entries in z: the DAE's own, moved."""
        y, values = self._y, self._values
        z.take(self.pos_y, out=y, mode="clip")  # (mode "raise" would buffer ``out``)
        self.dae.jacobian_values(t, y, cj).take(self._kept, out=values[:self._n_dae], mode="clip")
        values[-1] = 0.0 if self.dae.mode is Mode.SEPARATED else -1.0
        return values

    def jacobian(self, t: float, z: np.ndarray, zp: np.ndarray, res: np.ndarray, cj: float,
                 JJ: np.ndarray) -> None:
        """IDA ``jacfn`` for the band solver (scikit-sundae hands over a dense 2-D array and
        copies its band into IDA's band matrix)."""
        JJ.ravel()[self._flat] = self.jacobian_values(t, z, cj).take(self._write_order, mode="clip")

    def events(self, events: Callable) -> Callable:
        """The root functions ``events(t, y, yp, ev)`` of y, called on z.

        The switching functions read the state only, never its rate, so ż is passed on
        as it is, not converted: ``events`` must not read ``yp``."""
        y, pos = np.empty(self.m), self.pos_y

        def on_z(t, z, zp, ev):
            z.take(pos, out=y, mode="clip")
            events(t, y, zp, ev)

        return on_z
