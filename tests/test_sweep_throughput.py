"""Sweep throughput: metrics from the run itself (no Dataset), the pool kept between calls."""

from __future__ import annotations

import math
import os
import threading

import numpy as np
import pytest

import shaftpad
from shaftpad.analysis.studies import sweep
from shaftpad.analysis.studies.sweep import (
    evaluate_point,
    executors,
    run_metrics,
    run_sweep,
    stick_intervals,
)
from shaftpad.analysis.studies.sweep.grid import parse_grid
from shaftpad.model.parameters import Parameters
from shaftpad.simulation import run_result

#: stick phases from τ ≈ 0.73 on (braking)
STICKING = Parameters(m0=0.0, omega1_0=4.0, k_z=0.01, t_end=12.0, n_cells=10)
#: contact lost by wear near τ = 50.6 (acceleration, the paper's k_z = 0.1 run)
SEPARATING = Parameters(m0=0.5, omega1_0=0.0, k_z=0.1, t_end=60.0, n_cells=10)
DETERMINISTIC = [m for m in sweep.METRICS if m != "wall_time"]


def _same(a: object, b: object) -> bool:
    return a == b or (isinstance(a, float) and math.isnan(a) and math.isnan(b))


@pytest.mark.parametrize("params", [STICKING, SEPARATING], ids=["stick", "separation"])
def test_metrics_of_the_run_equal_those_of_its_dataset(params):
    run = run_result(params)
    ds = shaftpad.simulate(params)
    from_run, from_ds = run_metrics(run), run_metrics(ds)
    for name in DETERMINISTIC:
        assert _same(from_run[name], from_ds[name]), name
    assert stick_intervals(run) == stick_intervals(ds)
    if params is SEPARATING:  # the case is what it claims: the run ends separated
        assert 50.0 < from_run["contact_loss_time"] < 51.0
    else:
        assert from_run["n_stick"] > 0


def test_trajectories_of_the_run_equal_those_of_its_dataset():
    grid = np.linspace(0.0, 14.0, 141)  # beyond t_end: NaN and mode -1 in both
    values = STICKING.as_dict()
    a = evaluate_point(values, time_grid=grid)["trajectory"]
    b = evaluate_point(values, runner=shaftpad.simulate, time_grid=grid)["trajectory"]
    assert set(a) == set(sweep.TRAJECTORY_VARIABLES)
    for name in a:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)


def test_a_sweep_builds_no_result_dataset(monkeypatch):
    def refused(*args, **kwargs):
        raise AssertionError("a sweep without trajectories built a result Dataset")

    monkeypatch.setattr(shaftpad.simulation, "result_dataset", refused)
    ds = run_sweep(STICKING, [parse_grid("k_z=0,0.1")], workers=1, progress=None,
                   trajectories=True)
    assert (ds.status == "completed").all()


def _pid(values: dict) -> dict:
    return {"pid": os.getpid()}


def test_the_pool_is_kept_between_calls_and_ended_after_an_interrupt():
    tasks = [((i,), {}) for i in range(6)]
    first = {r["pid"] for _, r in executors.run_pool(tasks, _pid, 2)}
    second = {r["pid"] for _, r in executors.run_pool(tasks, _pid, 2)}
    assert second <= first and os.getpid() not in first  # the same worker processes
    kept = executors.shared_pool(2)
    outcomes = executors.run_pool(tasks, _pid, 2)
    next(outcomes)
    outcomes.close()  # a consumer that stops early (an interrupt) kills the workers
    assert executors.shared_pool(2) is not kept
    executors.close_shared_pool()


def test_workers_are_forked_only_from_a_process_without_other_threads():
    assert executors._context().get_start_method() == "fork" or threading.active_count() > 1
    stop = threading.Event()
    other = threading.Thread(target=stop.wait)
    other.start()
    try:
        assert executors._context().get_start_method() == "forkserver"
    finally:
        stop.set()
        other.join()
