"""The edges of the parameter space: every physical parameter at the extremes of its range,
at ±inf, NaN, huge and tiny exponents. The only outcomes allowed are a completed run, a
documented SimulationError subclass, or a ParameterError (refused up front, one line);
never another exception, and never a wear that decreases."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import shaftpad
from shaftpad.model.modes import Mode

#: a short braking start, small grid, bounded work: each run is milliseconds
BASE = dict(m0=0.0, omega1_0=4.0, k_z=0.01, t_end=0.5, n_cells=8, output_step=0.05,
            max_steps=3000, max_events=200)
PHYSICAL = [f.name for f in dataclasses.fields(shaftpad.Parameters)
            if f.type in ("float", float) and f.name not in
            ("t_end", "output_step", "rtol", "atol")]
EXTREMES = [0.0, -0.0, 5e-324, -5e-324, 1e-300, 1e-12, 1.0 - 1e-16, 1e12, -1e12, 1e300,
            -1e300, math.inf, -math.inf, math.nan, 0.5, -1.0, 1.0]
DOCUMENTED = (shaftpad.TooManyStepsError, shaftpad.TooManyEventsError,
              shaftpad.ChatteringError, shaftpad.ThermalRunawayError,
              shaftpad.NumericalOverflowError, shaftpad.SimulationError)


def outcome(values: dict, method: str = "fv") -> str:
    try:
        params = shaftpad.Parameters(**values)
    except shaftpad.ParameterError as exc:
        assert "\n" not in str(exc) and str(exc)
        return "refused"
    try:
        ds = shaftpad.simulate(params, method=method)
    except shaftpad.ParameterError:
        return "refused"
    except DOCUMENTED as exc:
        if exc.dataset is not None:
            check_wear(exc.dataset, params)
        return type(exc).__name__
    assert ds.attrs["status"] == "completed"
    check_wear(ds, params)
    return "completed"


def check_wear(ds, params) -> None:
    """Exactly non-decreasing, and exactly constant across stick and separated rows."""
    wear, mode = ds.wear.values, ds["mode"].values
    assert np.all(np.diff(wear) >= 0.0), "wear decreased"
    if params.friction == "hybrid":
        idle = (mode[1:] == mode[:-1]) & ((mode[1:] == Mode.STICK) | (mode[1:] == Mode.SEPARATED))
        assert np.all(np.diff(wear)[idle] == 0.0), "wear changed in stick or separation"


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(name=st.sampled_from(PHYSICAL), value=st.sampled_from(EXTREMES),
       method=st.sampled_from(["fv", "kernel"]))
def test_extreme_values_end_in_a_documented_way(name, value, method):
    outcome({**BASE, name: value}, method)


@pytest.mark.parametrize("name", PHYSICAL)
def test_each_parameter_refuses_nan_and_inf(name):
    for value in (math.nan, math.inf, -math.inf):
        assert outcome({**BASE, name: value}) == "refused"


def test_wear_is_exact_on_the_paper_cases():
    for values in (dict(m0=0.0, omega1_0=4.0, k_z=0.1, t_end=40.0),
                   dict(m0=0.5, k_z=0.1, t_end=60.0)):
        params = shaftpad.Parameters(**values)
        ds = shaftpad.simulate(params)
        check_wear(ds, params)
        assert (ds["mode"].values == Mode.STICK).any()  # the rule was exercised
