"""Special points located on their test functions: the one-stick orbit's period doubling
in m0 (8 cells, near m0 = 0.8277), checked by independent shooting either side of it."""

from __future__ import annotations

import numpy as np
import pytest

from shaftpad.analysis.orbits.continuation import continue_orbit, special_function
from shaftpad.analysis.orbits.orbits import find_orbit, refine_multipliers, settle
from shaftpad.model.parameters import Parameters

CYCLE = Parameters(m0=0.826, omega1_0=0.0, k_z=0.0, n_cells=8, output_step=0.05)
#: the distance either side of the located point at which independent shooting must find
#: the multiplier on either side of −1: twice the 1e-6 asked for
SIDE = 2e-6

pytestmark = pytest.mark.slow  # a continuation locating its point (each iterate with the
# central-difference multipliers) and two more orbits: about 60 s


@pytest.fixture(scope="module")
def branch():
    # the one-stick orbit near the end of a 300 τ run (from rest it settles on the long one)
    return continue_orbit(CYCLE, "m0", 0.832, ds=0.004, max_points=6, returns=1,
                          guess=settle(CYCLE, 300.0, returns=1).state,
                          until_special="period_doubling")


def test_period_doubling_is_located_to_1e_6(branch):
    pd = next(p for p in branch if p.special == "period_doubling")
    assert pd.special == "period_doubling" and pd.located
    assert abs(special_function("period_doubling", pd.orbit, np.zeros(1))) <= 1e-5
    for side in (-1.0, 1.0):
        near = refine_multipliers(find_orbit(CYCLE.replace(m0=pd.value + side * SIDE),
                                             guess=pd.orbit.state, returns=1))
        f = special_function("period_doubling", near, np.zeros(1))
        # μ decreases through −1 as m0 grows (the orbit loses stability upward)
        assert np.sign(f) == -side, (side, f)
