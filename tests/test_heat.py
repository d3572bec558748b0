"""The finite-volume heat problem (9), (11), (12) against exact solutions.

With γ = 0 the heat equation decouples from the mechanics: θ is driven by h_T alone
through the Robin condition (11). Its exact solution, by Duhamel's principle and the
eigenfunctions J0(μ_m r) of (21) (integrated by parts, so the series converges fast):

    θ(r, τ) = h_T(τ) − Σ_m c_m J0(μ_m r) ∫₀^τ exp(−μ_m² ω̃ (τ − ξ)) h_T'(ξ) dξ,
    c_m = 2 Bi / ((Bi² + μ_m²) J0(μ_m)),
    ∫₀¹ θ r dr = h_T/2 − Σ_m 2 Bi² / ((Bi² + μ_m²) μ_m²) ∫₀^τ … dξ.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate, optimize, special

import shaftpad
from shaftpad.fv.heat import HeatOperator
from shaftpad.fv.mesh import RadialMesh


def robin_roots(Bi: float, M: int) -> np.ndarray:
    """First M roots of Bi J0(μ) − μ J1(μ), one between consecutive zeros of J1."""
    edges = np.concatenate([[0.0], special.jn_zeros(1, M)])
    f = lambda mu: Bi * special.j0(mu) - mu * special.j1(mu)  # noqa: E731
    return np.array([optimize.brentq(f, a + 1e-12, b) for a, b in zip(edges[:-1], edges[1:],
                                                                       strict=True)])


def exact_heat(Bi: float, omega_tilde: float, delta: float, tau: float, M: int = 60):
    """(θ(1, τ), ∫θ r dr) of the exact series above."""
    mu = robin_roots(Bi, M)
    hT = lambda s: 2.0 * (1.0 - np.exp(-delta * s * s))  # noqa: E731
    dhT = lambda s: 4.0 * delta * s * np.exp(-delta * s * s)  # noqa: E731
    conv = np.array([integrate.quad(lambda s, a=m * m * omega_tilde: np.exp(-a * (tau - s))
                                    * dhT(s), 0.0, tau, limit=200, epsabs=1e-14,
                                    epsrel=1e-12)[0] for m in mu])
    surface = hT(tau) - np.sum(2.0 * Bi / (Bi**2 + mu**2) * conv)
    mean = hT(tau) / 2 - np.sum(2.0 * Bi**2 / ((Bi**2 + mu**2) * mu**2) * conv)
    return surface, mean


def heat_only(Bi: float, omega_tilde: float, n_cells: int, t_end: float, **kw):
    """A run with γ = 0 and k_z = 0 (pure heat problem); returns the Dataset."""
    return shaftpad.simulate(shaftpad.Parameters(
        gamma=0.0, k_z=0.0, Bi=Bi, omega_tilde=omega_tilde, n_cells=n_cells, t_end=t_end,
        output_step=0.5, **kw))


def test_robin_roots_tabulated():
    # docs/model.md: Bi = 1 → 1.2558, 4.0795, 7.1558; Bi = 10 → 2.1795, 5.0332, 7.9569
    np.testing.assert_allclose(robin_roots(1.0, 3), [1.2558, 4.0795, 7.1558], atol=1e-4)
    np.testing.assert_allclose(robin_roots(10.0, 3), [2.1795, 5.0332, 7.9569], atol=1e-4)


def test_steady_limit_pressure_one_temperature_two():
    """γ = k_z = 0, h_T → 2: θ → 2 everywhere and p = ∫θ r dr → 1 (the paper, after (14)).
    The slowest mode decays like exp(−μ1² ω̃ τ) = exp(−0.158 τ): at τ = 150 that is 5e-11,
    so only the integrator's tolerance (rtol 1e-8) limits the error."""
    ds = shaftpad.simulate(shaftpad.Parameters(gamma=0.0, k_z=0.0, t_end=150.0,
                                               output_step=1.0, rtol=1e-8, atol=1e-10))
    assert float(ds.pressure[-1]) == pytest.approx(1.0, abs=1e-6)
    np.testing.assert_allclose(ds.theta.values[-1], 2.0, atol=1e-6)
    assert float(ds.theta_surface[-1]) == pytest.approx(2.0, abs=1e-6)


@pytest.mark.parametrize(("Bi", "omega_tilde"), [(1.0, 0.1), (5.0, 0.5)])
def test_pure_heat_against_exact_series(Bi, omega_tilde):
    """80 graded cells: the spatial error is about 1e-5 (see the order test), the temporal
    one is set below it by rtol = 1e-9; 2e-4 of the O(1) surface temperature leaves room
    for both at τ = 0.5 (steepest surface gradients) and τ = 3."""
    ds = heat_only(Bi, omega_tilde, 80, 3.0, rtol=1e-9, atol=1e-11)
    for tau in (0.5, 3.0):
        surface, mean = exact_heat(Bi, omega_tilde, 10.0, tau)
        row = ds.sel(tau=tau, method="nearest")
        assert float(row.theta_surface) == pytest.approx(surface, abs=2e-4)
        assert float(row.pressure) == pytest.approx(mean, abs=2e-4)


@pytest.mark.parametrize("graded", [True, False])
def test_spatial_order_at_least_1_8(graded):
    """Error of θ(1, τ) at τ = 1 for 20, 40, 80, 160 cells; observed order ≥ 1.8 (the
    scheme is second order: two-point interior fluxes and a quadratic boundary gradient;
    the uniform mesh is still pre-asymptotic at 10 cells, order 1.69 from 10 to 20)."""
    surface, _ = exact_heat(1.0, 0.1, 10.0, 1.0)
    errors = []
    for n in (20, 40, 80, 160):
        mesh = RadialMesh.graded(n) if graded else RadialMesh.uniform(n)
        errors.append(abs(_surface_at(mesh, 1.0) - surface))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders >= 1.8), (errors, orders)


def _surface_at(mesh: RadialMesh, tau: float) -> float:
    """θ_s(τ) of the semi-discrete heat problem with q_f = 0, integrated very accurately
    (Radau, rtol 1e-12), so that only the spatial error remains."""
    op = HeatOperator(mesh, 0.1, 1.0)
    lower, diag, upper = op.rate_jacobian_bands()  # the cell coupling the DAE uses
    coupling = np.diag(diag) + np.diag(lower, -1) + np.diag(upper, 1)

    def rhs(t, theta):
        hT = 2.0 * (1.0 - np.exp(-10.0 * t * t))
        ts = op.surface_temperature(theta, 0.0, hT)
        rates = coupling @ theta
        rates[-1] += op.rate_factor[-1] * op.surface_flux(ts, 0.0, hT)  # flux through r = 1
        return rates

    # the problem is linear in θ: its constant Jacobian, column by column
    jac = np.column_stack([rhs(0.0, e) for e in np.eye(mesh.n_cells)])
    sol = integrate.solve_ivp(rhs, (0.0, tau), np.zeros(mesh.n_cells), method="Radau",
                              rtol=1e-12, atol=1e-14, jac=jac)
    hT = 2.0 * (1.0 - np.exp(-10.0 * tau * tau))
    return op.surface_temperature(sol.y[:, -1], 0.0, hT)


def test_heat_content_is_exact_integral():
    """Σ V_i θ_i = ∫₀¹ θ r dr exactly for a θ constant per cell, and = 1/2 for θ ≡ 1."""
    mesh = RadialMesh.graded(17)
    assert np.ones(17) @ mesh.volumes == pytest.approx(0.5, rel=1e-14)
    assert mesh.volumes.sum() == pytest.approx(0.5, rel=1e-14)
