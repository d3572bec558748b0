"""The 41 × 41 stability map: serial against 2 workers, in one process.

Run with ``.venv/bin/python benchmarks/bench_stability_map.py``. It computes the map of
``shaftpad stability --map`` (the default parameters over
:data:`~shaftpad.analysis.stability.stability_map.M0_RANGE` × ``GAMMA_RANGE``) in this process and
on 2 local workers (one row of m0 per task: on the pool the map starts, and on the pool kept
from the map before), checks that the maps are equal, and prints the best wall time of
:data:`ROUNDS` alternating rounds and the ratios, with the machine's load average (other
processes on the two cores lower the ratio). A small map first keeps the imports out of
the timings.
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np
import xarray as xr

from shaftpad.analysis.stability.stability_map import GAMMA_RANGE, M0_RANGE, compute_map
from shaftpad.analysis.studies.sweep.executors import close_shared_pool
from shaftpad.model.parameters import Parameters

SIZE = 41
#: rounds of the three maps; the best time of each is printed
ROUNDS = 2


def _timed(params: Parameters, workers: int) -> tuple[float, xr.Dataset]:
    m0, gamma = np.linspace(*M0_RANGE, SIZE), np.linspace(*GAMMA_RANGE, SIZE)
    t0 = time.perf_counter()
    ds = compute_map(params, m0, gamma, workers=workers)
    return time.perf_counter() - t0, ds


def main() -> int:
    params = Parameters()
    compute_map(params, [0.5], [20.0])  # imports out of the timings
    print(f"stability map {SIZE} x {SIZE} ({SIZE * SIZE} points), {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.2f} at the start")
    best: dict[str, float] = {}
    ref = None
    for _ in range(ROUNDS):  # alternating, the best of each: the same load for every route
        close_shared_pool()
        for name, workers in (("serial", 1), ("cold", 2), ("warm", 2)):  # cold: starts it
            seconds, ds = _timed(params, workers)
            ref = ds if ref is None else ref
            xr.testing.assert_equal(ds, ref)
            best[name] = min(best.get(name, seconds), seconds)
    close_shared_pool()
    serial, cold, warm = best["serial"], best["cold"], best["warm"]
    print(f"  best of {ROUNDS} rounds")
    print(f"  serial                               {serial:7.2f} s")
    print(f"  2 workers, pool started by the map   {cold:7.2f} s   {serial / cold:5.2f}x")
    print(f"  2 workers, pool kept from before     {warm:7.2f} s   {serial / warm:5.2f}x")
    print(f"  the maps are equal; load average {os.getloadavg()[0]:.2f} at the end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
