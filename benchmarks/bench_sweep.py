"""Sweep throughput: 1 against 2 workers, and the per-run work outside the solver.

Run with ``.venv/bin/python benchmarks/bench_sweep.py``. The sweep is the braking case over
``k_z = 0:0.1:25`` and ``m0 = 0,0.1,0.2,0.3`` (100 runs). Everything is timed in this one
process:

1. the per-run work outside the solver, serially: the time of
   :func:`~shaftpad.analysis.studies.sweep.evaluate_point` minus that inside
   :func:`shaftpad.fv.driver.integrate_fv` (IDA's set-up, the integration and its rows),
   for the sweep's runner (:func:`shaftpad.simulation.run_result`: metrics from the
   RunResult) and, as the baseline, for :func:`shaftpad.simulate` (metrics from the full
   Dataset with its stresses);
2. :func:`~shaftpad.analysis.studies.sweep.run_sweep` wall times with ``workers=1`` and
   ``workers=2``: the pool started by this sweep (cold) and the pool kept from it (warm);
   and the baseline route (``simulate`` per run, a new ``forkserver`` pool per sweep);
   the best of :data:`ROUNDS` rounds that alternate the routes. The CPU seconds of all
   processes (this one and the reaped workers) show what the pool itself costs, whatever
   the load;
3. the one-worker sweep on each backend, Python route against compiled, alternating.

The machine's load average is printed: other processes on the two cores lower the ratio.
"""

from __future__ import annotations

import os
import resource
import statistics
import sys
import time
from pathlib import Path

import shaftpad.simulation as simulation
from shaftpad.analysis.studies.sweep import evaluate_point, executors, parse_grid, run_sweep
from shaftpad.fv.compiled.backend import BACKEND_ENV
from shaftpad.model.casefile import load_case

AXES = [parse_grid("k_z=0:0.1:25"), parse_grid("m0=0,0.1,0.2,0.3")]
#: rounds of all the sweeps; the best time of each route is printed
ROUNDS = 2
_inside: list[float] = []
_integrate_fv = simulation.integrate_fv


def _timed_integrate_fv(*args, **kwargs):
    t0 = time.perf_counter()
    try:
        return _integrate_fv(*args, **kwargs)
    finally:
        _inside.append(time.perf_counter() - t0)


def _outside_share(base, runner) -> tuple[float, float]:
    """(median solver seconds per run, total outside / total inside) over the sweep's points."""
    _inside.clear()
    total = 0.0
    values = base.as_dict()
    for k_z in AXES[0].values:
        for m0 in AXES[1].values:
            t0 = time.perf_counter()
            record = evaluate_point({**values, "k_z": k_z, "m0": m0}, runner=runner)
            total += time.perf_counter() - t0
            assert record["status"] == "completed", record["message"]
    inside = sum(_inside)
    return statistics.median(_inside), (total - inside) / inside


def _sweep_time(base, workers: int, runner=None) -> float:
    kwargs = {} if runner is None else {"runner": runner}
    t0 = time.perf_counter()
    ds = run_sweep(base, AXES, workers=workers, progress=None, **kwargs)
    elapsed = time.perf_counter() - t0
    assert int(ds.attrs["n_completed"]) == ds.attrs["n_runs"] == 100
    return elapsed


def _forkserver_context():
    ctx = executors.multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["shaftpad.analysis.studies.sweep"])
    return ctx


def _cpu() -> float:
    """CPU seconds of this process and of its ended (reaped) children."""
    own, children = (resource.getrusage(who) for who in (resource.RUSAGE_SELF,
                                                          resource.RUSAGE_CHILDREN))
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def _nothing(values: dict) -> dict:
    return {}


def _sweep_round(base) -> dict[str, float]:
    """One wall time of each route, and the CPU seconds of the first two (``cpu_*``)."""
    executors.close_shared_pool()
    cpu = _cpu()
    times = {"serial": _sweep_time(base, 1)}
    times["cpu_serial"], cpu = _cpu() - cpu, _cpu()
    times["cold"] = _sweep_time(base, 2)  # starts the pool
    executors.close_shared_pool()  # reaps the workers: their CPU time is counted
    times["cpu_cold"] = _cpu() - cpu
    list(executors.run_pool([((0,), {}), ((1,), {})], _nothing, 2))  # a pool to keep
    times["warm"] = _sweep_time(base, 2)  # the pool kept from the call before
    executors.close_shared_pool()
    times["old_serial"] = _sweep_time(base, 1, simulation.simulate)
    context, executors._context = executors._context, _forkserver_context
    try:
        times["old_pool"] = _sweep_time(base, 2, simulation.simulate)
    finally:
        executors.close_shared_pool()  # the baseline had no kept pool
        executors._context = context
    return times


def _backend_times(base) -> dict[str, float]:
    """The one-worker sweep on each backend (``$SHAFTPAD_BACKEND``, which every run of this
    process reads), alternating, the best of :data:`ROUNDS` each."""
    best: dict[str, float] = {}
    saved = os.environ.get(BACKEND_ENV)
    try:
        for _ in range(ROUNDS):
            for backend in ("python", "compiled"):
                os.environ[BACKEND_ENV] = backend
                seconds = _sweep_time(base, 1)
                best[backend] = min(best.get(backend, seconds), seconds)
    finally:
        if saved is None:
            os.environ.pop(BACKEND_ENV, None)
        else:
            os.environ[BACKEND_ENV] = saved
    return best


def main() -> int:
    base = load_case(Path(__file__).resolve().parent.parent / "cases" / "braking.toml")
    print(f"sweep: braking case, {' x '.join(f'{a.name} ({len(a.values)})' for a in AXES)} "
          f"= 100 runs; {os.cpu_count()} cores, load average "
          f"{os.getloadavg()[0]:.2f} at the start")
    simulation.integrate_fv = _timed_integrate_fv
    try:
        evaluate_point(base.as_dict())  # imports and first-call set-up out of the timings
        solver, share = _outside_share(base, simulation.run_result)
        solver_old, share_old = _outside_share(base, simulation.simulate)
    finally:
        simulation.integrate_fv = _integrate_fv
    print("\nper-run work outside the solver (serial, this process)")
    print(f"  {'route':<44} {'solver/run':>10} {'outside/solver':>14}")
    print(f"  {'run_result + metrics from the RunResult':<44} {solver * 1e3:8.1f}ms "
          f"{share:13.1%}")
    print(f"  {'baseline: simulate + metrics from the Dataset':<44} "
          f"{solver_old * 1e3:8.1f}ms {share_old:13.1%}")
    print(f"  outside-the-solver work cut by {share_old / share:.2f}x")

    best: dict[str, float] = {}
    for _ in range(ROUNDS):  # alternating, the best of each: the same load for every route
        for name, seconds in _sweep_round(base).items():
            best[name] = min(best.get(name, seconds), seconds)
    serial, cold, warm = best["serial"], best["cold"], best["warm"]
    old_serial, old_pool = best["old_serial"], best["old_pool"]
    print(f"\nrun_sweep wall time, 100 runs, best of {ROUNDS}")
    print(f"  {'route':<52} {'1 worker':>9} {'2 workers':>9} {'ratio':>6}")
    print(f"  {'sweep runner, pool started by the sweep (fork)':<52} {serial:8.2f}s "
          f"{cold:8.2f}s {serial / cold:5.2f}x")
    print(f"  {'sweep runner, pool kept from an earlier call':<52} {serial:8.2f}s "
          f"{warm:8.2f}s {serial / warm:5.2f}x")
    print(f"  {'baseline: simulate, new forkserver pool':<52} {old_serial:8.2f}s "
          f"{old_pool:8.2f}s {old_serial / old_pool:5.2f}x")
    print(f"  CPU seconds, all processes: {best['cpu_serial']:.2f} on 1 worker, "
          f"{best['cpu_cold']:.2f} on 2 (pool started by the sweep): the pool adds "
          f"{best['cpu_cold'] / best['cpu_serial'] - 1:+.1%}")
    print(f"  1 worker: the sweep runner takes {serial / old_serial:.2f} of the baseline's "
          f"time")

    by_backend = _backend_times(base)
    print(f"\nrun_sweep wall time on 1 worker by backend, 100 runs, best of {ROUNDS}")
    for backend, seconds in by_backend.items():
        print(f"  {backend:<10} {seconds:8.2f}s")
    print(f"  python / compiled = {by_backend['python'] / by_backend['compiled']:.2f}x "
          f"(target >= 5x); load average {os.getloadavg()[0]:.2f} at the end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
