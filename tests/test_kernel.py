"""Tests of the Green's-function solver (17)–(21): roots, kernels, truncation, time steps.

Reference problem (``sol_*``): the pure heat problem, γ = 0 and k_z = 0, where the input
g = Bi h_T(τ) is prescribed and every modal convolution has a closed form,

    ∫₀^τ e^{−κ(τ−ξ)} h_T(ξ) dξ = 2 (1 − e^{−κτ})/κ − 2 ∫₀^τ e^{−κ(τ−ξ)} e^{−δξ²} dξ,

the last integral by the scaled complementary error function (no overflow for any κ).
"""

import math

import numpy as np
import pytest
from scipy.special import erfcx, j0, j1, jn_zeros

import shaftpad
from shaftpad import Parameters, simulate
from shaftpad.fv.mesh import RadialMesh
from shaftpad.io.dataset import VARIABLES
from shaftpad.kernel import HeatKernel, KernelStepper, characteristic_roots
from shaftpad.kernel.stepper import KernelState
from shaftpad.model.forcing import h_T

HEAT = dict(gamma=0.0, k_z=0.0, m0=0.0, omega1_0=1.0, t_end=1.0)


def _gauss_convolution(kappa: np.ndarray, tau: float, delta: float) -> np.ndarray:
    """∫₀^τ e^{−κ(τ−ξ)} e^{−δξ²} dξ for every κ (closed form with erfcx)."""
    sd = math.sqrt(delta)
    v0 = kappa / (2.0 * delta)
    y = sd * (v0 - tau)
    first = np.where(y >= 0, erfcx(np.abs(y)) * math.exp(-delta * tau * tau),
                     2.0 * np.exp(np.minimum(delta * v0 * v0 - kappa * tau, 700.0))
                     - erfcx(np.abs(y)) * math.exp(-delta * tau * tau))
    return 0.5 * math.sqrt(math.pi / delta) * (first - erfcx(sd * v0) * np.exp(-kappa * tau))


def sol_modes(params: Parameters, mu: np.ndarray, tau: float) -> np.ndarray:
    """ω̃ a_m(τ) for g = Bi h_T, exactly."""
    kappa = mu * mu * params.omega_tilde
    conv = 2.0 * (-np.expm1(-kappa * tau)) / kappa - 2.0 * _gauss_convolution(
        kappa, tau, params.delta)
    return params.omega_tilde * params.Bi * conv


def sol_accumulators(params: Parameters, kernel: HeatKernel, tau: float) -> np.ndarray:
    """ω̃ a of every accumulator of ``kernel`` (modes, then groups) for g = Bi h_T, exactly."""
    return sol_modes(params, np.concatenate([kernel.mu, kernel.group_mu]), tau)


def sol_pressure(params: Parameters, tau: float, n_modes: int = 4000) -> float:
    """p(τ) = ∫θ r dr of the pure heat problem (series converging like M⁻³ without tail)."""
    mu = characteristic_roots(params.Bi, n_modes)
    b = 2.0 * params.Bi / (params.Bi**2 + mu**2)
    return float(b @ sol_modes(params, mu, tau))


def sol_surface(params: Parameters, tau: float) -> float:
    """θ(1, τ) of the pure heat problem: the bare series S_N (error ~ C/N), Richardson in N.

    Independent of the solver's quasi-static tail: S_N for N = 8000 and 16000,
    extrapolated as 2 S_{2N} − S_N (remaining error O(N⁻²) ~ 1e-8).
    """
    mu = characteristic_roots(params.Bi, 16000)
    terms = 2.0 * mu**2 / (params.Bi**2 + mu**2) * sol_modes(params, mu, tau)
    s1, s2 = terms[:8000].sum(), terms.sum()
    return float(2.0 * s2 - s1)


# --- roots (21) ------------------------------------------------------------------------------


def test_roots_against_tables():
    # Carslaw & Jaeger, table of the roots of β J1(β) = Bi J0(β) (4 decimals, docs/model.md)
    table = {1.0: [1.2558, 4.0795, 7.1558], 0.1: [0.4417, 3.8577, 7.0298],
             10.0: [2.1795, 5.0332, 7.9569]}
    for Bi, roots in table.items():
        np.testing.assert_allclose(characteristic_roots(Bi, 3), roots, atol=6e-5)


@pytest.mark.parametrize("Bi", np.logspace(-3, 3, 13))
def test_roots_separated_and_none_skipped(Bi):
    M = 400
    mu = characteristic_roots(float(Bi), M)
    f = Bi * j0(mu) - mu * j1(mu)
    scale = np.sqrt(mu) * (Bi + mu)  # |f| scale: |J| ~ 1/sqrt(μ)
    assert np.all(np.abs(f) * np.sqrt(mu) <= 1e-12 * scale)
    # exactly one root in every interval (j_{1,m-1}, j_{0,m}]: none skipped or doubled
    j1z = np.concatenate([[0.0], jn_zeros(1, M - 1)])
    assert np.all(mu > j1z) and np.all(mu < jn_zeros(0, M) + 1e-12)
    assert np.all(np.diff(mu) > 1.0)  # consecutive roots are about π apart


def test_roots_reject_bad_biot():
    from shaftpad.model.parameters import ParameterError

    with pytest.raises(ParameterError, match="Bi"):
        characteristic_roots(-1.0, 3)


# --- kernels (20) and truncation -----------------------------------------------------------


def test_static_identities_of_the_kernels():
    # Σ b_m/μ² = 1/(2Bi) and Σ c_m(r)/μ² = 1/Bi: the steady state for constant g.
    Bi = 1.0
    mu = characteristic_roots(Bi, 20000)
    b = 2 * Bi / (Bi**2 + mu**2)
    assert abs(np.sum(b / mu**2) - 1 / (2 * Bi)) < 1e-12
    c = HeatKernel(Bi, 0.1, 1000).radial_coefficients(np.array([0.0, 0.5, 0.9]))
    np.testing.assert_allclose((1 / mu[:1000] ** 2) @ c, 1 / Bi, atol=2e-3)  # bare tail ~ 1/M


def test_kernels_at_surface_and_pressure():
    kernel = HeatKernel(1.0, 0.1, 2000)
    # G_θ(1, τ) ~ 1/√(π ω̃ τ) as τ → 0 (half-space limit); the next term is O(1)
    tau = np.array([1e-3, 4e-3])
    g = kernel.G_theta(1.0, tau)[:, 0]
    half = 1.0 / np.sqrt(np.pi * 0.1 * tau)
    assert np.all(np.abs(g / half - 1) < 0.1)
    # G_p is finite at τ = 0 and is ∫ G_θ(r, τ) r dr
    r = RadialMesh.graded(400)
    g_r = kernel.G_theta(r.centres, 0.5)[0]
    assert abs(g_r @ r.volumes - kernel.G_p(0.5)) < 1e-4 * kernel.G_p(0.5)


def test_truncation_error_in_modes():
    """Kernel truncation with the grouped and closed-form tails: fast in M, negligible at
    M = 100."""
    pr = Parameters(**HEAT)
    tau = 0.3
    ref_p, ref_s = sol_pressure(pr, tau), sol_surface(pr, tau)
    g = pr.Bi * float(h_T(tau, pr.delta))
    dg = pr.Bi * 4 * pr.delta * tau * math.exp(-pr.delta * tau * tau)
    err_p, err_s = [], []
    for M in (12, 25, 50, 100):
        k = HeatKernel(pr.Bi, pr.omega_tilde, M)
        acc = sol_accumulators(pr, k, tau)
        t1, t2 = k.radial_tails(np.array([1.0]))
        err_s.append(abs(acc @ k.surface_weights + t1[0] * g - t2[0] * dg - ref_s))
        err_p.append(abs(acc @ k.pressure_weights + k.tail_p * g - ref_p))
    # observed order between M = 12 and 25 (from M = 50 on the reference's own ~5e-10 floor):
    # about 7 with the grouped tail, 5 with a quasi-static O(ġ) tail alone, 3 without it
    order = math.log2(err_s[0] / err_s[1])
    assert order > 5.0, (err_s, order)
    # default M = 100: truncation ≤ 1e-8 absolute, far below rtol = 1e-6 (θ_s ≈ 0.2 here)
    assert err_s[-1] < 1e-8 and err_p[-1] < 1e-10, (err_s, err_p)


# --- time stepping ----------------------------------------------------------------------


def _fixed_steps(pr: Parameters, n: int, extrapolate: bool) -> float:
    run = KernelStepper(pr, 100, 1.0)
    y = KernelState(0.0, 0.0, 0.0, 0.0, pr.omega1_0, 0.0, 0.0, 0.0, 0.0, 0.0,
                    np.zeros(run.kernel.n_accumulators))
    y = run.consistent(y, run.model.initial_mode(pr.omega1_0))
    for _ in range(n):
        y = run.double_step(y, pr.t_end / n)[0] if extrapolate else run.take_step(y, pr.t_end / n)
    return y.p


def test_time_step_observed_order():
    pr = Parameters(**HEAT)
    k = HeatKernel(1.0, 0.1, 100)  # the time-continuous limit of the same accumulators
    ref = float(sol_accumulators(pr, k, pr.t_end) @ k.pressure_weights) + k.tail_p * (
        pr.Bi * float(h_T(pr.t_end, pr.delta)))
    errs = [abs(_fixed_steps(pr, n, False) - ref) for n in (40, 80, 160)]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(orders - 2.0) < 0.15), orders  # product trapezoidal rule: order 2
    errs_x = [abs(_fixed_steps(pr, n, True) - ref) for n in (40, 80, 160)]
    orders_x = np.log2(np.array(errs_x[:-1]) / np.array(errs_x[1:]))
    assert np.all(orders_x > 2.8), orders_x  # local extrapolation: at least order 3


def test_pure_heat_problem_against_exact_series():
    pr = Parameters(**HEAT, output_step=0.05)
    ds = shaftpad.simulate(pr, method="kernel")
    for tau in (0.3, 1.0):
        i = int(np.argmin(np.abs(ds.tau.values - tau)))
        assert abs(float(ds.pressure[i]) - sol_pressure(pr, tau)) < 1e-5 * sol_pressure(pr, tau)
        surf = sol_surface(pr, tau)
        assert abs(float(ds.theta_surface[i]) - surf) < 1e-5 * surf


def test_fv_converges_to_the_kernel_on_the_pure_heat_problem():
    """FV (9), (11) against the exact series: error falls ~4× per doubling of cells."""
    errors = []
    for n in (20, 40, 80):
        ds = simulate(Parameters(**HEAT, n_cells=n, output_step=0.05), method="fv")
        p = ds.pressure.sel(tau=0.3, method="nearest").item()
        s = ds.theta_surface.sel(tau=0.3, method="nearest").item()
        pr = Parameters(**HEAT)
        errors.append((abs(p - sol_pressure(pr, 0.3)), abs(s - sol_surface(pr, 0.3))))
    e = np.array(errors)
    orders = np.log2(e[:-1] / e[1:])
    assert np.all(orders > 1.6), orders  # second order in space (docs/model.md), some pre-asymptote


# --- the full solver ---------------------------------------------------------------------


def test_schema_and_balances_on_a_short_braking_run():
    pr = Parameters(m0=0.0, omega1_0=4.0, t_end=2.0, n_cells=12, k_z=0.1)
    ds = simulate(pr, method="kernel")
    for name in VARIABLES:
        assert name in ds
    assert ds.attrs["method"] == "kernel" and ds.attrs["kernel_modes"] == 100
    np.testing.assert_array_equal(ds.r.values, RadialMesh.graded(12).centres)
    assert ds.theta.dims == ("tau", "r")
    assert np.all(np.diff(ds.tau.values) > 0)
    assert np.all(ds.pressure.values >= 0.0)
    assert np.all(np.diff(ds.wear.values) >= -1e-15)
    stick = ds["mode"].values == 1
    assert stick.any() and np.all(ds.slip_velocity.values[stick] == 0.0)
    # p = ∫θ r dr − u_z: the θ field of (19) on the output grid against the pressure (17)
    heat = ds.theta.values @ RadialMesh.graded(12).volumes
    assert np.max(np.abs(heat - ds.wear.values - ds.pressure.values)) < 0.05 * float(
        ds.pressure.max())  # 12-cell midpoint quadrature of a smooth profile


def test_regularized_friction_runs_and_matches_fv():
    pr = Parameters(m0=0.5, omega1_0=0.0, t_end=1.0, friction="regularized", n_cells=40)
    a, b = simulate(pr, method="fv"), simulate(pr, method="kernel")
    grid = np.linspace(0, 1, 101)
    pa = np.interp(grid, a.tau.values, a.pressure.values)
    pb = np.interp(grid, b.tau.values, b.pressure.values)
    assert np.max(np.abs(pa - pb)) < 1e-3 * pa.max()
    np.testing.assert_allclose(b.event_time.values, a.event_time.values, rtol=1e-3)


def test_bad_kernel_settings():
    from shaftpad.model.parameters import ParameterError

    with pytest.raises(ParameterError, match="n_modes"):
        KernelStepper(Parameters(t_end=1.0), n_modes=0)
    with pytest.raises(ParameterError, match="step"):
        KernelStepper(Parameters(t_end=1.0), step=-1.0)
