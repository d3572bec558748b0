"""Accurate Floquet multipliers: Richardson-extrapolated central differences of the return
map, checked by a second pair of steps and against the slope of the 1-D return map along
the leading eigenvector, on the one-stick orbit at m0 = 0.8 (8 cells), whose leading
multiplier is real and near −1 (the period doubling is close)."""

from __future__ import annotations

import numpy as np
import pytest

from shaftpad.analysis.orbits.orbits import (
    MU_RTOL,
    MU_STEP,
    Section,
    central_jacobian,
    find_orbit,
    refine_multipliers,
    return_map,
    settle,
)
from shaftpad.model.parameters import Parameters

NEAR_DOUBLING = Parameters(m0=0.8, omega1_0=0.0, k_z=0.0, n_cells=8, output_step=0.05)


@pytest.fixture(scope="module")
def orbit():
    """The one-stick orbit, from the end of a 300 τ run (not settled: it passes near the
    period-2 orbits), refined."""
    guess = settle(NEAR_DOUBLING, 300.0, returns=1).state
    return refine_multipliers(find_orbit(NEAR_DOUBLING, guess=guess, returns=1))


def test_two_step_pairs_agree_to_1e_5(orbit):
    """The extrapolation from steps (2h, h) and from (h, h/2): their difference is the
    O(h⁴) error left, which must be below the 1e-5 claimed."""
    sec = Section(orbit.params, orbit.section)
    x = sec.coords(orbit.state)
    coarse = central_jacobian(orbit.params, sec, x, orbit.state, 1, 2.0 * MU_STEP, MU_RTOL)
    mu = np.linalg.eigvals(coarse)
    lead = mu[np.argmin(np.abs(mu - orbit.multipliers[0]))]
    assert abs(lead - orbit.multipliers[0]) <= 1e-5
    assert orbit.multipliers[0].imag == 0.0 and -1.0 < orbit.multipliers[0].real < -0.98


def test_leading_multiplier_is_the_slope_of_the_1d_map(orbit):
    """Along the leading eigenvector v (left eigenvector u, u·v = 1) the return map is the
    1-D map s ↦ u·(P(x* + s v) − x*) = μ s + O(s²): a cubic fitted through ±1, ±2, ±3 × 1e-3
    gives μ with an error O(s⁴) (5e-8 at the largest s by the h² law measured for
    MU_STEP), far below 1e-5."""
    sec = Section(orbit.params, orbit.section)
    x = sec.coords(orbit.state)
    mu, right = np.linalg.eig(orbit.jacobian)
    k = int(np.argmax(np.abs(mu)))
    v = np.real(right[:, k])
    v /= np.max(np.abs(v))
    mu_left, left = np.linalg.eig(orbit.jacobian.T)
    u = np.real(left[:, int(np.argmin(np.abs(mu_left - mu[k])))])
    u /= u @ v
    pr = orbit.params.replace(rtol=MU_RTOL, atol=1e-2 * MU_RTOL)
    scale = max(1.0, float(np.max(np.abs(x))))
    s = scale * 1e-3 * np.array([-3.0, -2.0, -1.0, 1.0, 2.0, 3.0])
    f = [u @ (sec.coords(return_map(pr, sec.state(x + si * v, orbit.state))[-1].final) - x)
         for si in s]
    slope = np.polynomial.polynomial.polyfit(s, f, 3)[1]
    assert slope == pytest.approx(orbit.multipliers[0].real, abs=1e-5)
