"""The orbit branch born at the sliding state's Hopf point: its small orbits never stick, and
as their amplitude goes to 0 the parameter and the period go to the Hopf point's value and
2π/Im s1 of the linearised DAE on the same mesh, in γ (the slow mode, Im s1 = 0.27) and in
Bi (the fast one, Im s1 = 1.06)."""

from __future__ import annotations

import numpy as np
import pytest

from shaftpad.analysis.orbits.hopf import (
    HOPF_SECTION,
    amplitude,
    extrapolate,
    hopf_branch,
    hopf_guess,
    leading_eigenvalue,
    sliding_hopf,
)
from shaftpad.analysis.orbits.orbits import Section, return_map
from shaftpad.model.parameters import ParameterError, Parameters

#: m0 = 0.5 without wear, 8 cells: the sliding state loses its stability in γ near 12.37
#: (at Bi = 1) and in Bi near 1.59 (at γ = 20)
BASE = Parameters(m0=0.5, omega1_0=0.0, k_z=0.0, n_cells=8)


@pytest.fixture(scope="module", params=[("gamma", 12.0, 13.0), ("Bi", 1.4, 2.0)],
                ids=["gamma", "Bi"])
def hopf(request):
    return sliding_hopf(BASE, *request.param)


@pytest.fixture(scope="module")
def small(hopf):
    return hopf_branch(BASE, hopf)


def test_hopf_point_is_where_re_s1_changes_sign(hopf):
    """Re s1 = 0 to Brent's tolerance, and of opposite signs 1e-6 either side."""
    assert abs(hopf.s1.real) < 1e-9
    below = leading_eigenvalue(BASE.replace(**{hopf.name: hopf.value - 1e-6}))[0].real
    above = leading_eigenvalue(BASE.replace(**{hopf.name: hopf.value + 1e-6}))[0].real
    assert below * above < 0.0
    assert hopf.period == pytest.approx(2 * np.pi / abs(hopf.s1.imag), rel=1e-15)


def test_guess_is_on_the_section(hopf):
    s = hopf_guess(hopf, BASE.n_cells, 0.01)
    assert s.omega2 == 0.0
    assert s.phi2 == pytest.approx(hopf.state.phi2 - 0.01, abs=1e-15)
    assert Section(BASE, HOPF_SECTION).coords(s)[0] == s.phi2


def test_branch_meets_the_hopf_point(hopf, small):
    """Extrapolated to amplitude 0, the orbits' parameter and period equal the Hopf point's
    and 2π/|Im s1| within 1e-3 (absolute; measured: within 3e-7 and 2e-5). The orbits
    slide all the time, and they lie on the side where the sliding state is stable and
    are unstable: both Hopf bifurcations are subcritical (as the γ diagram's hysteresis
    between 10 and 13 says)."""
    value, period = extrapolate(small)
    assert abs(value - hopf.value) <= 1e-3
    assert abs(period - hopf.period) <= 1e-3
    for point in small:
        assert point.orbit.sticks_per_period == 0
        assert leading_eigenvalue(BASE.replace(**{hopf.name: point.value}))[0].real < 0.0
        assert not point.orbit.stable
    np.testing.assert_allclose([amplitude(p) for p in small], (0.002, 0.004, 0.008, 0.012),
                               rtol=1e-6)


def test_small_orbit_is_periodic(small):
    """The largest orbit, integrated over one period again, returns to its section point
    within Newton's tolerance (times the scale max(1, |x|) < 5)."""
    orbit = small[-1].orbit
    sec = Section(orbit.params, orbit.section)
    end = return_map(orbit.params, orbit.state, orbit.section, orbit.returns)[-1].final
    assert np.max(np.abs(sec.coords(end) - sec.coords(orbit.state))) <= 5e-8
    assert end.t - orbit.state.t == pytest.approx(orbit.period, rel=1e-9)


def test_no_sign_change_is_refused():
    with pytest.raises(ParameterError, match="no Hopf point"):
        sliding_hopf(BASE, "gamma", 8.0, 10.0)
    with pytest.raises(ParameterError, match="delta"):
        sliding_hopf(BASE, "delta", 8.0, 10.0)
