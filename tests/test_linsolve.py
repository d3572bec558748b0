"""The linear solvers of IDA's Newton iterations give the same solution."""

from __future__ import annotations

import numpy as np
import pytest

import shaftpad
from shaftpad.fv import linsolve
from shaftpad.fv.driver import FVIntegrator


def run(params: shaftpad.Parameters, linear_solver: str):
    integ = FVIntegrator(params, linear_solver=linear_solver)
    return integ.run(integ.model.rest_state(params.n_cells))


@pytest.mark.parametrize("output_step", [0.05, 0.002])
@pytest.mark.parametrize("kind", ["gmres", "band"])
@pytest.mark.parametrize("friction", ["hybrid", "regularized"])
def test_each_linear_solver_matches_dense(friction, kind, output_step):
    """GMRES preconditioned by the exact sparse LU of the analytic Jacobian, and the band LU
    of the cumulative-sum form, solve the same Newton systems as the dense LU, so the runs
    agree to the integrator's tolerance (rtol 1e-8 here; 1e-6 of the range allowed); with
    fewer output rows than steps and with more (the band rows are then converted from the
    band unknowns before the interpolation, not after)."""
    params = shaftpad.Parameters(n_cells=60, t_end=20.0, rtol=1e-8, atol=1e-10,
                                 output_step=output_step, friction=friction)
    dense, other = run(params, "dense"), run(params, kind)
    assert other.info["linear_solver"] == linsolve.LINEAR_SOLVERS[kind]
    assert dense.info["linear_solver"] == linsolve.LINEAR_SOLVERS["dense"]
    assert len(other.events) == len(dense.events) >= 1
    np.testing.assert_allclose([e[0] for e in other.events], [e[0] for e in dense.events],
                               rtol=1e-6)
    assert [e[1:] for e in other.events] == [e[1:] for e in dense.events]
    common, ia, ib = np.intersect1d(dense.time, other.time, return_indices=True)
    assert common.size > 300
    for name in ("pressure", "omega1", "theta_surface"):
        a, b = dense.fields[name][ia], other.fields[name][ib]
        assert float(np.max(np.abs(a - b))) <= 1e-6 * float(np.ptp(a))


def test_band_error_test_is_the_dense_one():
    """The band LU leaves the cumulative sums out of IDA's error test and scales the other
    tolerances so that the weighted norm is the plain DAE's: on the acceleration case both
    take the same number of steps and the switch times agree far inside rtol (1e-6)."""
    params = shaftpad.Parameters(m0=0.5, omega1_0=0.0, k_z=0.01, t_end=40.0, n_cells=48,
                                 rtol=1e-6, atol=1e-8, output_step=0.1)
    dense, band = run(params, "dense"), run(params, "band")
    assert band.counters["n_steps"] == pytest.approx(dense.counters["n_steps"], rel=0.01)
    np.testing.assert_allclose([e[0] for e in band.events], [e[0] for e in dense.events],
                               rtol=1e-8)


def test_solver_choice_is_automatic_and_can_be_forced():
    """Dense LU up to DENSE_LU_MAX_CELLS cells, band LU above while scikit-sundae's dense copy of
    the band Jacobian fits BAND_MATRIX_BYTES (64 MiB: about 2700 cells), GMRES beyond; an
    unknown name is refused."""
    assert linsolve.linear_solver_kind(linsolve.DENSE_LU_MAX_CELLS) == "dense"
    assert linsolve.linear_solver_kind(linsolve.DENSE_LU_MAX_CELLS + 1) == "band"
    assert linsolve.linear_solver_kind(2560) == "band"
    assert linsolve.linear_solver_kind(3000) == linsolve.linear_solver_kind(100_000) == "gmres"
    params = shaftpad.Parameters(n_cells=20)
    assert FVIntegrator(params).linear_solver == "dense"
    assert FVIntegrator(params, linear_solver="band").linear_solver == "band"
    with pytest.raises(ValueError, match="linear_solver = 'lu'"):
        FVIntegrator(params, linear_solver="lu")


def test_band_through_contact_loss():
    """The paper's acceleration run with k_z = 0.1 loses contact at τ ≈ 50.6: through the
    separated mode (p = 0, the sums still tracking the gap) and its switches the band LU
    gives the dense LU's switch table, times to the integrator's tolerance (1e-6)."""
    params = shaftpad.Parameters(m0=0.5, omega1_0=0.0, k_z=0.1, t_end=60.0, n_cells=40,
                                 rtol=1e-7, atol=1e-9)
    dense, band = run(params, "dense"), run(params, "band")
    separated = int(shaftpad.Mode.SEPARATED)
    assert any(after == separated for _, _, after in dense.events)
    assert [e[1:] for e in band.events] == [e[1:] for e in dense.events]
    np.testing.assert_allclose([e[0] for e in band.events], [e[0] for e in dense.events],
                               rtol=1e-6)
