"""Prototype measurement: does a first-step hint at each restart save IDA work?

Run with ``.venv/bin/python benchmarks/bench_restart_hint.py``. After a switch the driver
restarts the one IDA object of the run, and IDA starts again from its own small initial
step and order 1. scikit-sundae takes the initial step (``first_step``) only when an IDA
object is built, so this prototype builds a new one at every restart with
``first_step = factor × h``, h the last full step before the switch, and compares steps,
residual calls, wall time and switch times with the unchanged driver on the case files,
alternating the variants in one process (median of five runs each). It patches
:class:`shaftpad.fv.sundae.SegmentSolver` for the measurement only.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np
from sksundae.ida import IDA

import shaftpad.fv.sundae as sundae
from shaftpad.fv.driver import integrate_fv
from shaftpad.model.casefile import load_case

CASES = ("acceleration", "acceleration_wear", "braking", "braking_wear",
         "steel_shaft_bronze_bush")
FACTORS = (0.0, 1.0, 0.5)  # 0: the unchanged driver
REPEATS = 5
_state = {"factor": 0.0}
_init, _solve = sundae.SegmentSolver.__init__, sundae.SegmentSolver.solve


def _patched_init(self, residual, size, events, directions, terminal, *, rtol, atol,
                  algebraic, linear_solver, system=None):
    _init(self, residual, size, events, directions, terminal, rtol=rtol, atol=atol,
          algebraic=algebraic, linear_solver=linear_solver, system=system)
    if system is not None:  # IDA integrates the banded system: its functions and tolerances
        residual, algebraic = system.residual, system.algebraic
        rtol, atol = system.tolerances(rtol, atol)
    self._hint_args = dict(rtol=rtol, atol=atol, algebraic_idx=list(algebraic),
                           eventsfn=self._eventsfn, num_events=self.n_events + 1,
                           calc_initcond=None, **linear_solver)
    self._hint_residual, self._hint_h = residual, 0.0


def _patched_solve(self, t0, t1, y0, yp0, budget, where):
    factor = _state["factor"]
    if factor > 0.0 and self._hint_h > 0.0:
        self.solver = IDA(self._hint_residual, first_step=factor * self._hint_h,
                          **self._hint_args)
    seg = _solve(self, t0, t1, y0, yp0, budget, where)
    if seg.t.size >= 3:  # the last step may be cut short by the root: take the one before
        self._hint_h = float(seg.t[-2] - seg.t[-3])
    return seg


def main() -> int:
    sundae.SegmentSolver.__init__ = _patched_init
    sundae.SegmentSolver.solve = _patched_solve
    root = Path(__file__).resolve().parent.parent / "cases"
    print(f"{'case':>24} {'factor':>6} {'wall s':>8} {'ratio':>6} {'steps':>6} {'res':>6}  "
          "max rel. change of the switch times")
    for name in CASES:
        params = load_case(root / f"{name}.toml")
        walls: dict[float, list[float]] = {f: [] for f in FACTORS}
        out: dict[float, object] = {}
        for _ in range(REPEATS):
            for f in FACTORS:
                _state["factor"] = f
                start = time.perf_counter()
                out[f] = integrate_fv(params)
                walls[f].append(time.perf_counter() - start)
        base = np.array([e[0] for e in out[0.0].events])
        base_wall = statistics.median(walls[0.0])
        for f in FACTORS:
            r = out[f]
            ev = np.array([e[0] for e in r.events])
            change = (np.max(np.abs(ev - base) / np.abs(base)) if ev.size == base.size
                      else float("inf"))
            wall = statistics.median(walls[f])
            print(f"{name:>24} {f:6.1f} {wall:8.4f} {wall / base_wall:6.2f} "
                  f"{r.counters['n_steps']:6d} {r.counters['n_residual_evals']:6d}  {change:.1e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
