"""Prototype measurement: which O(N) linear solve should IDA get for the finite-volume DAE?

Run with ``.venv/bin/python benchmarks/bench_linear_algebra.py``. Every variant integrates
the same DAE (:class:`shaftpad.fv.dae.ShaftPadDAE`, regularised law, one slip segment of the
acceleration case, τ from 0 to 60, rtol 1e-6) with plain IDA, no switching, and prints the
time per step at 40, 160 and 640 cells, in one process:

* ``dense``   IDA's dense LU with the analytic Jacobian (shaftpad up to 400 cells);
* ``gmres``   IDA's GMRES with the exact sparse-LU preconditioner of
  :mod:`shaftpad.fv.linsolve` (shaftpad above 400 cells): the only way to put a linear solve
  of our own into scikit-sundae, which takes no custom SUNLinearSolver, so it is also the
  measure of way (b), a bordered-band solve behind the preconditioner interface;
* ``band``    way (a): cumulative-sum unknowns S_i = S_(i−1) + V_i θ_i, the pressure row
  p − (S_N − u_z), the unknowns ordered θ_1, S_1, …, θ_N, S_N, θ_s, p, λ, u_z, w, ω2, φ2,
  φ1, so that the Jacobian is banded; IDA's band LU (``linsolver="band"``).

The band variant wraps the existing residual and Jacobian (one extra permutation per call),
so its time per step is an upper bound of what a native implementation in ``fv/dae.py``
would cost. The event times of each variant are checked against the dense one (printed).
"""

from __future__ import annotations

import sys
import time

import numpy as np
from sksundae.ida import IDA, IDAJacTimes, IDAPrecond

import shaftpad
from shaftpad.fv.dae import UZ, ShaftPadDAE
from shaftpad.fv.linsolve import ExactSparsePreconditioner
from shaftpad.model.modes import Mode
from shaftpad.model.run import HybridState

CASE = dict(m0=0.5, omega1_0=0.0, k_z=0.01, t_end=60.0, friction="regularized")
RTOL = 1e-6


class CumulativeSumBand:
    """The DAE in cumulative-sum unknowns and banded order, wrapping :class:`ShaftPadDAE`."""

    def __init__(self, dae: ShaftPadDAE) -> None:
        self.dae = dae
        lay, n = dae.layout, dae.mesh.n_cells
        m = lay.size
        self.m, self.n, self.size = m, n, m + n
        th = np.arange(lay.theta.start, lay.theta.stop)
        s = m + np.arange(n)  # the S_i in the extended numbering
        order = np.empty(2 * n, dtype=int)
        order[0::2], order[1::2] = th, s
        tail = [lay.theta_s, lay.p, lay.lam, UZ, 3, 2, 1, 0]  # θ_s p λ u_z w ω2 φ2 φ1
        self.order = np.concatenate([order, tail])  # new position -> extended index
        self.inv = np.empty_like(self.order)
        self.inv[self.order] = np.arange(self.size)
        self.pos_y = self.inv[:m]  # new positions of the original unknowns
        self.pos_s = self.inv[m:]
        self.pos_th = self.inv[th]
        self.i_p = lay.p
        self.vol = dae.mesh.volumes
        # the pattern: the DAE's own, without the p row's θ entries, plus the S rows
        rows, cols = dae.jac_rows, dae.jac_cols
        self.keep = ~((rows == lay.p) & (cols >= lay.theta.start) & (cols < lay.theta.stop))
        self.r_new, self.c_new = self.inv[rows[self.keep]], self.inv[cols[self.keep]]
        sr = self.pos_s
        self.const_rows = np.concatenate([sr, sr[1:], sr])
        self.const_cols = np.concatenate([sr, sr[:-1], self.pos_th])
        self.const_vals = np.concatenate([np.ones(n), -np.ones(n - 1), -self.vol])
        self.p_new, self.sN_new = self.inv[lay.p], self.pos_s[-1]
        all_r = np.concatenate([self.r_new, self.const_rows, [self.p_new]])
        all_c = np.concatenate([self.c_new, self.const_cols, [self.sN_new]])
        self.lband = int(np.max(all_r - all_c))
        self.uband = int(np.max(all_c - all_r))
        self._y, self._yp, self._r = np.empty(m), np.empty(m), np.empty(m)
        self.algebraic = sorted([*self.inv[lay.algebraic].tolist(), *self.pos_s.tolist()])

    def to_new(self, y: np.ndarray) -> np.ndarray:
        z = np.empty(self.size)
        z[self.pos_y] = y
        z[self.pos_s] = np.cumsum(self.vol * y[self.dae.layout.theta])
        return z

    def residual(self, t, z, zp, res) -> None:
        y, yp, r = self._y, self._yp, self._r
        np.take(z, self.pos_y, out=y)
        np.take(zp, self.pos_y, out=yp)
        self.dae.residual(t, y, yp, r)
        s = z[self.pos_s]
        th = y[self.dae.layout.theta]
        if self.dae.mode is not Mode.SEPARATED:
            r[self.i_p] += th @ self.vol - s[-1]  # p − (S_N − u_z), not p − (Σ V θ − u_z)
        res[self.pos_y] = r
        res[self.pos_s] = s - self.vol * th
        res[self.pos_s[1:]] -= s[:-1]

    def jacobian(self, t, z, zp, res, cj, JJ) -> None:
        np.take(z, self.pos_y, out=self._y)
        vals = self.dae.jacobian_values(t, self._y, cj)
        JJ[self.r_new, self.c_new] = vals[self.keep]
        JJ[self.const_rows, self.const_cols] = self.const_vals
        JJ[self.p_new, self.sN_new] = 0.0 if self.dae.mode is Mode.SEPARATED else -1.0


def run(n_cells: int, variant: str, repeats: int = 3) -> tuple[float, int, np.ndarray]:
    params = shaftpad.Parameters(**CASE, n_cells=n_cells)
    dae = ShaftPadDAE(params)
    start = HybridState.at_rest(params, Mode.SLIP_FORWARD, n_cells)
    y0, yp0 = dae.consistent(0.0, dae.state_vector(start), Mode.SLIP_FORWARD)
    lay = dae.layout
    eps0 = params.eps0

    if variant == "band":
        band = CumulativeSumBand(dae)
        z0, zp0 = band.to_new(y0), band.to_new(yp0)
        zp0[band.pos_s] = np.cumsum(dae.mesh.volumes * yp0[lay.theta])
        iw = band.inv[3]
        resfn, y0, yp0, alg = band.residual, z0, zp0, band.algebraic
        opts = {"linsolver": "band", "lband": band.lband, "uband": band.uband,
                "jacfn": band.jacobian}
    else:
        iw, resfn, alg = 3, dae.residual, lay.algebraic
        if variant == "dense":
            opts = {"linsolver": "dense", "jacfn": dae.jacobian_dense}
        else:
            pre = ExactSparsePreconditioner(dae)
            opts = {"linsolver": "gmres", "krylov_dim": 5,
                    "precond": IDAPrecond(pre.setup, pre.solve),
                    "jactimes": IDAJacTimes(None, pre.jac_times)}

    walls, out = [], None
    for _ in range(repeats):
        def events(t, y, yp, ev):
            ev[0] = y[iw] - eps0
            ev[1] = y[iw] + eps0

        # a new function each time: scikit-sundae keeps the roots found on it
        events.terminal = [False, False]
        events.direction = [0, 0]
        solver = IDA(resfn, rtol=RTOL, atol=RTOL * 1e-2, algebraic_idx=alg, eventsfn=events,
                     num_events=2, calc_initcond=None, max_num_steps=200_000, **opts)
        t0 = time.perf_counter()
        out = solver.solve(np.array([0.0, params.t_end]), y0, yp0)
        walls.append(time.perf_counter() - t0)
    steps = out.t.size - 1
    roots = np.asarray(out.t_events) if out.t_events is not None else np.zeros(0)
    roots = roots[roots > 0.1][:4]
    return float(np.median(walls)) / steps, steps, roots


def main() -> int:
    variants = ("dense", "gmres", "band")
    print(f"time per step, plain IDA, one regularised segment, rtol {RTOL:g}")
    print(f"{'n_cells':>8} " + " ".join(f"{v:>22}" for v in variants) + "   band/dense  band/gmres")
    for n in (40, 160, 640):
        cells, per = [], {}
        ref = None
        for v in variants:
            per_step, steps, roots = run(n, v)
            per[v] = per_step
            if ref is None:
                ref = roots
            err = np.max(np.abs(roots - ref) / ref) if roots.size == ref.size else np.inf
            cells.append(f"{per_step * 1e6:8.1f} us {steps:5d} st {err:5.0e}")
        print(f"{n:8d} " + " ".join(f"{c:>22}" for c in cells)
              + f"   {per['band'] / per['dense']:10.2f}  {per['band'] / per['gmres']:10.2f}",
              flush=True)
    dae = ShaftPadDAE(shaftpad.Parameters(**CASE, n_cells=40))
    band = CumulativeSumBand(dae)
    print(f"band variant: lband = {band.lband}, uband = {band.uband}, size {band.size}")
    print("(columns: time per step, steps, max rel. difference of the first four |w| = ε0 "
          "crossings from the dense variant)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
