"""Integration from any full state (shaftpad.integrate, simulate(start=...)): to a time, to
the next stick onset, to a hyperplane crossing; and restarting a run from its last row."""

import dataclasses

import numpy as np
import pytest

import shaftpad
from shaftpad.model.modes import Mode
from shaftpad.model.run import STOP_AT_STICK, HybridState, Hyperplane

ACCEL = shaftpad.Parameters(t_end=60.0)  # the paper's acceleration case: sticks from 9.755


def test_a_run_continued_from_its_final_state_is_the_same_run():
    """Run to τ = 30, then on to 60 from the final state: the switches match one run to 60.
    The restart resets IDA's order and step history, so the event times move by a few local
    errors (rtol = 1e-6 of τ ~ 40 gives ~4e-5): 1e-4 is the bound."""
    whole = shaftpad.integrate(ACCEL, HybridState.at_rest(ACCEL, Mode.SLIP_FORWARD))
    first = shaftpad.integrate(ACCEL, HybridState.at_rest(ACCEL, Mode.SLIP_FORWARD), 30.0)
    assert first.info["stop"] == "t_end" and first.final.t == 30.0
    rest = shaftpad.integrate(ACCEL, first.final)
    assert rest.time[0] == 30.0 and rest.time[-1] == 60.0
    joined = first.events + rest.events
    assert [e[1:] for e in joined] == [e[1:] for e in whole.events]
    np.testing.assert_allclose([e[0] for e in joined], [e[0] for e in whole.events], atol=1e-4)
    # the rows after the restart follow the single run
    i = np.searchsorted(whole.time, rest.time[-1])
    assert rest.fields["pressure"][-1] == pytest.approx(whole.fields["pressure"][i], abs=1e-4)


def test_simulate_from_a_result_row():
    """The last row of a result file, through the Dataset, restarts the run (what
    ``run --restart-from`` uses)."""
    half = shaftpad.simulate(ACCEL.replace(t_end=30.0))
    start = shaftpad.state_from_dataset(half, ACCEL)
    assert start.t == 30.0 and start.mode is Mode(int(half["mode"][-1]))
    rest = shaftpad.simulate(ACCEL, start=start)
    full = shaftpad.simulate(ACCEL)
    late = full.event_time.values[full.event_time.values > 30.0]
    np.testing.assert_allclose(rest.event_time.values, late, atol=1e-4)
    assert float(rest.tau[0]) == 30.0


def test_until_the_next_stick_onset():
    result = shaftpad.integrate(ACCEL, HybridState.at_rest(ACCEL, Mode.SLIP_FORWARD),
                                until=STOP_AT_STICK)
    full = shaftpad.simulate(ACCEL)
    assert result.info["stop"] == "stick"
    assert result.final.mode is Mode.STICK and result.final.w == 0.0
    assert result.final.t == pytest.approx(float(full.event_time[0]), abs=1e-9)
    assert result.events[-1][2] == Mode.STICK
    # from there, the next stick onset is the second one of the full run
    again = shaftpad.integrate(ACCEL, result.final, until=STOP_AT_STICK)
    assert again.final.t == pytest.approx(float(full.event_time[2]), abs=1e-4)


def test_until_a_hyperplane_crossing():
    """Stop where the pad speed ω2 first rises through 0.2; the full run's output crosses
    0.2 there too (linear interpolation of the 0.01 grid: error ~ 0.01² |ω̈2|)."""
    plane = Hyperplane({"omega2": 1.0}, offset=0.2, direction=1)
    result = shaftpad.integrate(ACCEL, HybridState.at_rest(ACCEL, Mode.SLIP_FORWARD),
                                until=plane)
    assert result.info["stop"] == "section"
    assert result.final.omega2 == pytest.approx(0.2, abs=1e-6)
    full = shaftpad.simulate(ACCEL)
    om2 = full.omega2.values
    k = int(np.argmax(om2 >= 0.2))
    t_cross = np.interp(0.2, om2[k - 1:k + 1], full.tau.values[k - 1:k + 1])
    assert result.final.t == pytest.approx(t_cross, abs=1e-3)
    # a combination of variables, falling: ω1 − ω2 = w through 0.5 on the way into stick
    falling = Hyperplane({"omega1": 1.0, "omega2": -1.0}, offset=0.5, direction=-1)
    slowing = shaftpad.integrate(ACCEL, result.final, until=falling)
    assert slowing.info["stop"] == "section"
    assert slowing.final.w == pytest.approx(0.5, abs=1e-6)
    assert slowing.final.t < float(full.event_time[0])  # before the first stick


def test_the_forcing_is_taken_at_the_true_time():
    """From rest at τ0 = 100 the moment is already saturated (h_M = 1): the shaft at once
    accelerates as a_M m0 − … , unlike the τ² ramp of a start at 0."""
    at_rest = HybridState.at_rest(ACCEL, Mode.SLIP_FORWARD)
    late = dataclasses.replace(at_rest, t=100.0)
    early = shaftpad.integrate(ACCEL, at_rest, 0.01)
    later = shaftpad.integrate(ACCEL, late, 100.01)
    # ω1(0.01) ≈ a_M m0 ∫ h_M: ~0.005 saturated, ~δ 0.01³/3 · a_M m0 ramped
    assert later.final.omega1 == pytest.approx(0.005, rel=0.05)
    assert abs(early.final.omega1) < 1e-5


def test_bad_start_states_are_refused():
    start = HybridState.at_rest(ACCEL, Mode.SLIP_FORWARD)
    with pytest.raises(shaftpad.ParameterError, match="n_cells"):
        shaftpad.integrate(ACCEL.replace(n_cells=20), start)
    with pytest.raises(shaftpad.ParameterError, match="start time"):
        shaftpad.integrate(ACCEL, dataclasses.replace(start, t=70.0))
    with pytest.raises(shaftpad.ParameterError, match="start mode"):
        shaftpad.integrate(ACCEL.replace(friction="regularized"),
                           dataclasses.replace(start, mode=Mode.STICK))
    with pytest.raises(shaftpad.ParameterError, match="hyperplane"):
        Hyperplane({"speed": 1.0})
    with pytest.raises(shaftpad.ParameterError, match="kernel"):
        shaftpad.simulate(ACCEL, method="kernel", start=start)
