"""Measurement: which linear solve should IDA get for the finite-volume DAE, and why the
first band formulation (one cumulative sum per cell) was slow.

Run with ``.venv/bin/python benchmarks/bench_linear_algebra.py``. Every variant runs the
whole hybrid acceleration case (m0 = 0.5, φ̇1(0) = 0, k_z = 0.01, τ from 0 to 60, rtol 1e-6,
six switches) through :class:`shaftpad.fv.driver.FVIntegrator`, alternated in one process
(fastest of three), and prints the time per step, the steps, the unknowns IDA integrates
and the largest difference of the switch times from the dense LU's:

* ``dense``       IDA's dense LU with the analytic Jacobian, on the DAE itself;
* ``gmres``       IDA's GMRES with the exact sparse-LU preconditioner of
  :mod:`shaftpad.fv.linsolve` (the only way to put a linear solve of our own into
  scikit-sundae, which takes no custom SUNLinearSolver);
* ``band``        IDA's band LU on :mod:`shaftpad.fv.banded`, one cumulative sum per 16 cells
  (shaftpad's choice above ``DENSE_LU_MAX_CELLS`` cells);
* ``band/1``      the same with one cumulative sum per cell: 2N + 8 unknowns;
* ``band/1 err``  per-cell sums that stay in IDA's error test with the plain tolerances (the
  first prototype's choice): more steps.

scikit-sundae hands a band Jacobian to Python as a dense 2-D array of the system's size
(53 MB at 1280 cells with per-cell sums) and copies its band out; each new solver object
pays the first touch of that array's pages.
"""

from __future__ import annotations

import sys
import time

import numpy as np

import shaftpad
import shaftpad.fv.banded as banded
from shaftpad.fv.driver import FVIntegrator

CASE = dict(m0=0.5, omega1_0=0.0, k_z=0.01, t_end=60.0, rtol=1e-6, atol=1e-8, output_step=0.1)
#: variant → (linear solver, cells per cumulative sum, sums in the error test)
VARIANTS = {
    "dense": ("dense", banded.BLOCK, False),
    "gmres": ("gmres", banded.BLOCK, False),
    "band": ("band", banded.BLOCK, False),
    "band/1": ("band", 1, False),
    "band/1 err": ("band", 1, True),
}


def run(params: shaftpad.Parameters, variant: str) -> tuple[float, int, int, np.ndarray]:
    """One run: (wall time, steps, unknowns IDA integrates, switch times)."""
    kind, block, in_error_test = VARIANTS[variant]
    init, tolerances = banded.BandedSystem.__init__, banded.BandedSystem.tolerances
    banded.BandedSystem.__init__.__defaults__ = (block,)
    if in_error_test:
        banded.BandedSystem.tolerances = lambda self, rtol, atol: (rtol, atol)
    try:
        integ = FVIntegrator(params, linear_solver=kind)
        size = (banded.BandedSystem(integ.dae, block).size if kind == "band"
                else integ.dae.layout.size)
        start = time.perf_counter()
        result = integ.run(integ.model.rest_state(params.n_cells))
        wall = time.perf_counter() - start
    finally:
        init.__defaults__ = (banded.BLOCK,)
        banded.BandedSystem.tolerances = tolerances
    return wall, result.counters["n_steps"], size, np.array([e[0] for e in result.events])


def main() -> int:
    print("time per step, hybrid acceleration case, rtol 1e-6 (fastest of 3, alternated)")
    print(f"{'n_cells':>8} {'variant':>11} {'unknowns':>8} {'steps':>6} {'us/step':>8} "
          f"{'vs dense':>8} {'switch-time diff':>16}")
    for n in (40, 160, 320, 640, 1280):
        params = shaftpad.Parameters(**CASE, n_cells=n)
        names = [v for v in VARIANTS if not (v == "dense" and n > 640)]
        best: dict[str, tuple[float, int, int, np.ndarray]] = {}
        for _ in range(3):
            for v in names:
                out = run(params, v)
                if v not in best or out[0] < best[v][0]:
                    best[v] = out
        ref_name = "dense" if "dense" in best else "band"
        ref = best[ref_name]
        for v in names:
            wall, steps, size, events = best[v]
            diff = (np.max(np.abs(events - ref[3])) if events.size == ref[3].size
                    else float("inf"))
            print(f"{n:8d} {v:>11} {size:8d} {steps:6d} {wall / steps * 1e6:8.1f} "
                  f"{(wall / steps) / (ref[0] / ref[1]):8.2f} {diff:16.1e}", flush=True)
    print("(vs dense: time per step over the dense LU's, over the band LU's above 640 cells)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
