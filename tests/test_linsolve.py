"""The two linear solvers of IDA's Newton iterations give the same solution."""

from __future__ import annotations

import numpy as np
import pytest

import shaftpad
from shaftpad.fv import linsolve


@pytest.mark.parametrize("friction", ["hybrid", "regularized"])
def test_gmres_with_exact_preconditioner_matches_dense(monkeypatch, friction):
    """Above DENSE_LIMIT cells IDA runs GMRES preconditioned by the exact sparse LU of the
    analytic Jacobian; it solves the same Newton systems as the dense LU, so the two runs
    agree to the integrator's tolerance (rtol 1e-8 here; 1e-6 of the range allowed)."""
    params = shaftpad.Parameters(n_cells=60, t_end=20.0, rtol=1e-8, atol=1e-10,
                                 output_step=0.05, friction=friction)
    dense = shaftpad.simulate(params)
    monkeypatch.setattr(linsolve, "DENSE_LIMIT", 10)
    krylov = shaftpad.simulate(params)
    assert "GMRES" in krylov.attrs["linear_solver"] and "dense" in dense.attrs["linear_solver"]
    assert krylov.sizes["event"] == dense.sizes["event"] >= 1
    np.testing.assert_allclose(krylov.event_time, dense.event_time, rtol=1e-6)
    common = np.intersect1d(dense.tau.values, krylov.tau.values)
    for name in ("pressure", "omega1", "theta_surface"):
        a, b = dense[name].sel(tau=common), krylov[name].sel(tau=common)
        scale = float(np.ptp(a.values))
        assert float(np.max(np.abs(a - b))) <= 1e-6 * scale
