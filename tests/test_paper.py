"""The paper's reported numbers (table in docs/model.md), reproduced by the hybrid FV–IDA solver.

Tolerances: 3 % for values the paper prints or that are clear on its figures,
5 % for the two speed maxima read off Fig. 2a and for the time of the braking pressure
peak (printed to two digits: 0.26 means anything in [0.255, 0.265), already ±2 %). The
paper's own numerics (a regularised law and Runge–Kutta) and the reading of its figures
leave a gap of 1–2 % that does not shrink under refinement (docs/model.md).
"""

from __future__ import annotations

import numpy as np
import pytest

from analysis_helpers import first_local_max, intervals, zero_crossings
from shaftpad.model.modes import Mode


def close(value: float, paper: float, rel: float) -> bool:
    return abs(value - paper) <= rel * abs(paper)


def contact_loss_time(ds) -> float:
    lost = [t for t, a in zip(ds.event_time.values, ds.event_mode_after.values, strict=True)
            if a == Mode.SEPARATED]
    return float(lost[0])


def test_acceleration_speed_maxima(paper_runs):
    ds = paper_runs["acceleration"]
    t = ds.tau.values
    assert close(first_local_max(t, ds.omega1.values), 4.27, 0.05)
    assert close(first_local_max(t, ds.omega2.values), 4.76, 0.05)


def test_acceleration_pressure_peak(paper_runs):
    ds = paper_runs["acceleration"]
    assert close(float(ds.tau[int(np.argmax(ds.pressure.values))]), 8.95, 0.03)


def test_acceleration_stick_phases(paper_runs):
    sticks = intervals(paper_runs["acceleration"], Mode.STICK)
    for (start, end), (p_start, p_end) in zip(sticks[:2], [(9.54, 17.5), (29.7, 37.3)],
                                              strict=True):
        assert close(start, p_start, 0.03) and close(end, p_end, 0.03)


def test_acceleration_wear_stick_and_contact_loss(paper_runs):
    ds = paper_runs["acceleration_wear"]
    (start, end), *_ = intervals(ds, Mode.STICK)
    assert close(start, 11.7, 0.03) and close(end, 13.3, 0.03)
    assert close(contact_loss_time(ds), 50.6, 0.03)


def test_braking_pressure_peak(paper_runs):
    ds = paper_runs["braking"]
    i = int(np.argmax(ds.pressure.values))
    assert close(float(ds.pressure[i]), 6.72, 0.03)
    assert close(float(ds.tau[i]), 0.26, 0.05)


def test_braking_first_stick_and_friction_sign(paper_runs):
    ds = paper_runs["braking"]
    start, end = intervals(ds, Mode.STICK)[0]
    assert close(start, 0.75, 0.03) and close(end, 5.9, 0.03)
    t = ds.tau.values
    first_sign_change = zero_crossings(t[t > 0.5], ds.friction_force.values[t > 0.5])[0]
    assert close(first_sign_change, 4.57, 0.03)


def test_braking_final_stick(paper_runs):
    """The last stick visible in Fig. 2b starts at 26.0.

    After it the solver finds short slips with |w| below 0.01 — 0.25 % of the initial
    speed 4, invisible at the figure's scale — so "final" means: after the last slip phase
    whose peak |w| exceeds 1 % of φ̇1(0).
    """
    ds = paper_runs["braking"]
    w = np.abs(ds.slip_velocity)
    visible_end = max(end for start, end in intervals(ds, Mode.SLIP_BACKWARD)
                      + intervals(ds, Mode.SLIP_FORWARD)
                      if float(w.sel(tau=slice(start, end)).max()) > 0.04)
    assert close(visible_end, 26.0, 0.03)


def test_braking_wear_contact_loss(paper_runs):
    assert close(contact_loss_time(paper_runs["braking_wear"]), 33.3, 0.03)


@pytest.mark.parametrize("case", ["acceleration", "braking"])
def test_regularized_matches_hybrid(paper_runs, paper_runs_regularized, case):
    """First four switches within 1 %: the regularised law (23) with ε0 = 1e-4 approximates
    the hybrid model; its labels switch where |w| crosses ε0, at most ε0/|ẇ| from the
    hybrid switch. Its first label change at τ ≈ 0.04 (|w| leaving the band) has no hybrid
    counterpart (the hybrid run starts in slip) and is skipped."""
    hyb = paper_runs[case]
    reg = paper_runs_regularized[case]
    keep = reg.event_time.values > 0.1
    t_h = hyb.event_time.values[:4]
    t_r = reg.event_time.values[keep][:4]
    assert np.array_equal(hyb.event_mode_after.values[:4], reg.event_mode_after.values[keep][:4])
    np.testing.assert_allclose(t_r, t_h, rtol=0.01)
