"""Cost of one call of the compiled FV kernels against the Python route's same call.

For each grid and layout it prints, in µs per call, the kernels' residual, roots and
Jacobian called in a compiled loop (as IDA calls them through the engine's C callbacks: no
Python between calls), the same called from Python (with numba's dispatch), and the Python
route's ShaftPadDAE / BandedSystem methods (its roots without the driver's section
slot), with the ratio Python route / compiled loop. Each figure is the best of
``--repeat`` timings of CPU time in one process, in forward slip with the general wear law
(every term of the residual and Jacobian active).

    .venv/bin/python benchmarks/bench_kernels.py [--repeat 7]
"""

from __future__ import annotations

import argparse
import os
import time

import numba
import numpy as np

import shaftpad
from shaftpad.fv.banded import BandedSystem
from shaftpad.fv.compiled import kernels
from shaftpad.fv.compiled.pack import N_ROOTS, pack
from shaftpad.fv.dae import N_EVENTS, ShaftPadDAE, W
from shaftpad.model.modes import Mode

GRIDS = [(40, "dense"), (160, "dense"), (160, "band"), (640, "band")]
T, CJ = 0.7, 3.0


@numba.njit
def _loop_residual(count, t, y, yp, res, data):
    for _ in range(count):
        kernels.residual(t, y, yp, res, data)


@numba.njit
def _loop_roots(count, t, y, yp, gout, data):
    for _ in range(count):
        kernels.roots(t, y, yp, gout, data)


@numba.njit
def _loop_jac_dense(count, t, cj, y, yp, J, data):
    for _ in range(count):
        kernels.jac_dense(t, cj, y, yp, J, data)


@numba.njit
def _loop_jac_band(count, t, cj, y, yp, B, smu, data):
    for _ in range(count):
        kernels.jac_band(t, cj, y, yp, B, smu, data)


def best(call, count: int, repeat: int) -> float:
    """The best time of ``count`` calls over ``repeat`` timings, µs per call."""
    call(1)  # warm-up (and compile)
    times = []
    for _ in range(repeat):
        start = time.process_time()
        call(count)
        times.append(time.process_time() - start)
    return 1e6 * min(times) / count


def python_loop(func, *args):
    def run(count):
        for _ in range(count):
            func(*args)
    return run


def measure(n_cells: int, layout: str, repeat: int) -> dict[str, tuple[float, float, float]]:
    params = shaftpad.Parameters(n_cells=n_cells, wear_m=1.5, wear_n=2.0, wear_kappa=0.3)
    dae = ShaftPadDAE(params)
    y = np.abs(np.random.default_rng(0).normal(size=dae.layout.size)) + 0.5
    y[W] = 0.3
    y, yp = dae.consistent(T, y, Mode.SLIP_FORWARD)
    system = BandedSystem(dae) if layout == "band" else None
    if system is not None:
        u, up = system.to_z(y, yp)
        data = pack(system, Mode.SLIP_FORWARD)
    else:
        u, up, data = y, yp, pack(dae, Mode.SLIP_FORWARD)
    size = u.size
    count = max(200, 400_000 // size)
    res, gout, ev = np.empty(size), np.empty(N_ROOTS), np.empty(N_EVENTS)
    out = {}
    py_res = system.residual if system is not None else dae.residual
    out["residual"] = (
        best(lambda c: _loop_residual(c, T, u, up, res, data), count, repeat),
        best(python_loop(kernels.residual, T, u, up, res, data), count // 10, repeat),
        best(python_loop(py_res, T, u, up, res), count // 10, repeat))
    py_events = system.events(dae.events) if system is not None else dae.events
    out["roots"] = (
        best(lambda c: _loop_roots(c, T, u, up, gout, data), count, repeat),
        best(python_loop(kernels.roots, T, u, up, gout, data), count // 10, repeat),
        best(python_loop(py_events, T, u, up, ev), count // 10, repeat))
    if system is None:
        J = np.zeros((size, size))
        out["jacobian"] = (
            best(lambda c: _loop_jac_dense(c, T, CJ, u, up, J, data), count, repeat),
            best(python_loop(kernels.jac_dense, T, CJ, u, up, J, data), count // 10, repeat),
            best(python_loop(dae.jacobian_dense, T, u, up, res, CJ, J), count // 10, repeat))
    else:
        mu, ml = system.uband, system.lband
        B = np.zeros((size, mu + 2 * ml + 1))
        JJ = np.zeros((size, size))
        out["jacobian"] = (
            best(lambda c: _loop_jac_band(c, T, CJ, u, up, B, mu + ml, data), count, repeat),
            best(python_loop(kernels.jac_band, T, CJ, u, up, B, mu + ml, data), count // 10,
                 repeat),
            best(python_loop(system.jacobian, T, u, up, res, CJ, JJ), count // 10, repeat))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    print(f"load average at start: {os.getloadavg()[0]:.2f}")
    print("µs per call: compiled loop | from Python | Python route | route / compiled")
    for n_cells, layout in GRIDS:
        for name, (loop, dispatch, route) in measure(n_cells, layout, args.repeat).items():
            print(f"{n_cells:5d} {layout:5s} {name:9s} {loop:9.3f} {dispatch:9.3f} "
                  f"{route:9.2f} {route / loop:9.1f}×")
    print(f"load average at end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
