"""The finite-volume DAE: analytic Jacobian, consistent states, root functions."""

from __future__ import annotations

import numpy as np
import pytest

import shaftpad
from shaftpad.fv.dae import ShaftPadDAE, W
from shaftpad.model.forcing import h_T
from shaftpad.model.hybrid import (
    CONTACT,
    RUNAWAY,
    SLIP_END,
    SLIP_END_ATOLS,
    SLOTS,
    STICK_FORWARD,
)
from shaftpad.model.modes import Mode
from shaftpad.model.run import RUNAWAY_PRESSURE, HybridState


def random_state(dae: ShaftPadDAE, rng) -> np.ndarray:
    y = rng.normal(size=dae.layout.size)
    y[dae.layout.p] = abs(y[dae.layout.p]) + 0.5
    return y


#: the wear law (4) with every term of the general form (κ > 0, m, n ≠ 1)
WEAR_LAW = dict(wear_m=1.5, wear_n=2.0, wear_kappa=0.8, k_z=0.3)


@pytest.mark.parametrize("law", [{}, WEAR_LAW], ids=["archard", "wear_law_4"])
@pytest.mark.parametrize("friction", ["hybrid", "regularized"])
@pytest.mark.parametrize("mode", list(Mode))
def test_jacobian_matches_finite_differences(friction, mode, law):
    """∂F/∂y + cj ∂F/∂ẏ against central differences (error O(h²) ≈ 1e-9 relative)."""
    if friction == "regularized" and mode in (Mode.STICK, Mode.SLIP_BACKWARD):
        pytest.skip("the regularised model has only contact and separated modes")
    dae = ShaftPadDAE(shaftpad.Parameters(n_cells=7, friction=friction, **law))
    dae.mode = mode
    rng = np.random.default_rng(1)
    y, yp, t, cj = random_state(dae, rng), rng.normal(size=dae.layout.size), 0.7, 3.0
    if mode is Mode.SLIP_BACKWARD:
        y[W] = -abs(y[W])
    if mode is Mode.SLIP_FORWARD:
        y[W] = abs(y[W])
    J = dae.jacobian_matrix(t, y, cj).toarray()
    n = y.size
    fd = np.empty((n, n))
    r1, r2 = np.empty(n), np.empty(n)
    for j in range(n):
        e = np.zeros(n)
        e[j] = 1e-6
        dae.residual(t, y + e, yp + cj * e, r1)
        dae.residual(t, y - e, yp - cj * e, r2)
        fd[:, j] = (r1 - r2) / 2e-6
    np.testing.assert_allclose(J, fd, atol=1e-6 * max(1.0, np.abs(fd).max()))
    # the pattern holds every non-zero
    outside = dae.sparsity.toarray() == 0
    assert np.all(fd[outside] == 0.0)


@pytest.mark.parametrize("mode", list(Mode))
def test_consistent_state_solves_the_residual(mode):
    dae = ShaftPadDAE(shaftpad.Parameters(n_cells=9))
    rng = np.random.default_rng(2)
    y0 = random_state(dae, rng)
    y0[dae.layout.theta] = np.abs(y0[dae.layout.theta]) + 1.0
    y, yp = dae.consistent(1.3, y0, mode)
    res = np.empty_like(y)
    dae.residual(1.3, y, yp, res)
    np.testing.assert_allclose(res, 0.0, atol=1e-12)
    if mode is Mode.STICK:
        assert y[W] == 0.0 and yp[W] == pytest.approx(0.0, abs=1e-12)
    if mode is Mode.SEPARATED:
        assert y[dae.layout.p] == 0.0 and y[dae.layout.lam] == 0.0


def test_root_functions_per_mode():
    pr = shaftpad.Parameters(n_cells=5)
    dae = ShaftPadDAE(pr)
    y = dae.state_vector(HybridState.at_rest(pr, Mode.SLIP_FORWARD))
    y[dae.layout.theta] = 1.0
    y[W] = 0.3
    ev = np.empty(len(SLOTS))
    dae.mode = Mode.SLIP_FORWARD
    y, yp = dae.consistent(2.0, y, Mode.SLIP_FORWARD)
    dae.events(2.0, y, yp, ev)
    assert ev[SLIP_END] == pytest.approx(0.3 + SLIP_END_ATOLS * pr.atol)
    assert ev[CONTACT] == pytest.approx(0.5)
    y, yp = dae.consistent(2.0, y, Mode.STICK)
    dae.events(2.0, y, yp, ev)
    lam, p = y[dae.layout.lam], y[dae.layout.p]
    assert ev[STICK_FORWARD] == pytest.approx(0.3 * p - lam)
    assert ev[RUNAWAY] == pytest.approx(RUNAWAY_PRESSURE - p)


def reference_residual(pr: shaftpad.Parameters, dae: ShaftPadDAE, mode: Mode, t: float,
                       y: np.ndarray, yp: np.ndarray) -> np.ndarray:
    """F(τ, y, ẏ) written row by row from the equations of the module docstring, with a
    loop over the cells: an oracle that shares nothing with the fast residual (which is
    built from the analytic Jacobian) but the mesh factors."""
    n, heat = dae.mesh.n_cells, dae.heat
    phi1, phi2, omega2, w, uz = y[:5]
    theta, ts, p, lam = y[5:5 + n], y[5 + n], y[6 + n], y[7 + n]
    hm = 1.0 - np.exp(-pr.delta * t * t)
    ht = 2.0 * hm
    s = {Mode.SLIP_FORWARD: 1.0, Mode.SLIP_BACKWARD: -1.0}.get(mode, 0.0)
    slipping = mode in (Mode.SLIP_FORWARD, Mode.SLIP_BACKWARD)
    pad = pr.epsilon * lam - 2 * pr.h * omega2 - phi2
    F = [yp[0] - (w + omega2), yp[1] - omega2, yp[2] - pad,
         yp[3] - (pr.a_M * (pr.m0 * hm - lam) - pad),
         yp[4] - pr.k_z * (abs(w) if slipping else 0.0) * p]
    q = pr.gamma * lam * w
    for i in range(n):
        right = (q - pr.Bi * (ts - ht) if i == n - 1
                 else heat.conductance[i] * (theta[i + 1] - theta[i]))
        left = 0.0 if i == 0 else heat.conductance[i - 1] * (theta[i] - theta[i - 1])
        F.append(yp[5 + i] - heat.rate_factor[i] * (right - left))
    F.append(heat.c_s * ts + heat.c_N * theta[-1] + heat.c_Nm1 * theta[-2]
             + pr.Bi * (ts - ht) - q)
    if mode is Mode.SEPARATED:
        return np.array(F + [p, lam])
    F.append(p - (np.dot(dae.mesh.volumes, theta) - uz))
    if mode is Mode.STICK:
        F.append((pr.a_M + pr.epsilon) * lam
                 - (pr.a_M * pr.m0 * hm + 2 * pr.h * omega2 + phi2))
    elif pr.friction == "regularized":
        sgn = np.sign(w) if abs(w) > pr.eps0 else (2 - abs(w) / pr.eps0) * w / pr.eps0
        F.append(lam - (pr.F0 * sgn - pr.alpha * w + pr.beta * w**3) * p)
    else:
        F.append(lam - (pr.F0 * s - pr.alpha * w + pr.beta * w**3) * p)
    return np.array(F)


@pytest.mark.parametrize("n_cells", [6, 40, 150])  # dense and CSR linear parts
@pytest.mark.parametrize("friction", ["hybrid", "regularized"])
def test_residual_against_a_row_by_row_oracle(n_cells, friction):
    """The fast residual (A_mode y from the Jacobian + scalar terms) equals the equations
    written out row by row, in every mode, for states inside and outside the regularised
    band, to round-off (1e-12 of the largest term)."""
    pr = shaftpad.Parameters(n_cells=n_cells, friction=friction, m0=0.7, k_z=0.05, h=0.1,
                             gamma=0.8)
    dae = ShaftPadDAE(pr)
    modes = [Mode.SLIP_FORWARD, Mode.SEPARATED] if friction == "regularized" else list(Mode)
    rng = np.random.default_rng(n_cells)
    res = np.empty(dae.layout.size)
    for mode in modes:
        dae.mode = mode
        for w in (0.37, -0.21, 0.3 * pr.eps0, 0.0):
            y, yp = random_state(dae, rng), rng.normal(size=dae.layout.size)
            y[W] = w
            t = float(rng.uniform(0.0, 3.0))
            dae.residual(t, y, yp, res)
            ref = reference_residual(pr, dae, mode, t, y, yp)
            scale = max(1.0, np.max(np.abs(ref)))
            assert np.max(np.abs(res - ref)) <= 1e-12 * scale, (mode, w)


def test_layout_names_every_unknown_once():
    """The public layout: the named positions and slices cover y = [φ1, φ2, ω2, w, u_z,
    θ_1 … θ_N, θ_s, p, λ] exactly once, and a full state lands where they say."""
    from shaftpad.fv.dae import Layout

    lay = Layout(6)
    named = [lay.phi1, lay.phi2, lay.omega2, lay.w, lay.u_z,
             *range(lay.size)[lay.theta], lay.theta_s, lay.p, lay.lam]
    assert named == list(range(lay.size)) and lay.size == 6 + 8
    assert list(range(lay.size)[lay.mechanics]) == named[:5]
    assert list(range(lay.size)[lay.differential]) + lay.algebraic == named
    dae = ShaftPadDAE(shaftpad.Parameters(n_cells=6))
    state = HybridState(0.0, Mode.STICK, 0.1, 0.2, 0.3, 0.4, 0.5, np.arange(6.0))
    y = dae.state_vector(state)
    assert [y[lay.phi1], y[lay.phi2], y[lay.omega2], y[lay.w], y[lay.u_z]] == \
        [0.1, 0.2, 0.3, 0.4, 0.5]
    np.testing.assert_array_equal(y[lay.theta], state.theta)


@pytest.mark.parametrize("current", list(Mode))
def test_queries_about_another_mode_keep_the_mode(current):
    """separated_gap_rate, rates and jacobian_matrix(mode=...) answer for a mode without
    switching the DAE to it: the mode stays, and the answers are those of the DAE in that
    mode (the same floating-point operations, so equal to the last bit)."""
    params = shaftpad.Parameters(n_cells=9, k_z=0.2)
    dae = ShaftPadDAE(params)
    dae.mode = current
    rng = np.random.default_rng(3)
    y, t = random_state(dae, rng), 1.1
    rate = dae.separated_gap_rate(t, y)
    J = {m: dae.jacobian_matrix(t, y, 2.0, m).toarray() for m in Mode}
    rates = {m: dae.rates(t, y, m) for m in Mode}
    assert dae.mode is current
    for mode in Mode:
        other = ShaftPadDAE(params)
        y_m, yp_m = other.consistent(t, y, mode)
        assert other.mode is mode
        np.testing.assert_array_equal(J[mode], other.jacobian_matrix(t, y, 2.0).toarray())
        np.testing.assert_array_equal(rates[mode][0], y_m)
        np.testing.assert_array_equal(rates[mode][1], yp_m)
    yp_sep = rates[Mode.SEPARATED][1]
    assert rate == float(yp_sep[dae.layout.theta] @ dae.mesh.volumes - yp_sep[dae.layout.u_z])
    # the discrete heat balance: Σ V_i θ̇_i = ω̃ (−Bi (θ_s − h_T)) apart, no wear
    y_sep = rates[Mode.SEPARATED][0]
    flux = -params.Bi * (y_sep[dae.layout.theta_s] - float(h_T(t, params.delta)))
    assert rate == pytest.approx(params.omega_tilde * flux, rel=1e-12, abs=1e-14)
