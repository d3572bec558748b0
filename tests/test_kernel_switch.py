"""The kernel's surface temperature across a stick onset when heat is slow (ω̃ ≪ 1).

The SI case ``cases/steel_shaft_bronze_bush.toml`` (ω̃ = 1.9e-5, γ = 1.5e5, Bi ≈ 2) cut to
τ = 240 (0.14 s): the shaft slips, heats and seizes at τ ≈ 223.16. Just before the seizure
the boundary input g = Bi h_T + γ λ w of (11) falls steeply (ġ ≈ −2e5) and then stops
falling, within a time far shorter than the relaxation time 1/κ_{M+1} ≈ 0.5 of the first
truncated mode of (20): the case for the grouped tail of :mod:`shaftpad.kernel.kernels`."""

from pathlib import Path

import numpy as np
import pytest

from shaftpad import simulate
from shaftpad.fv.mesh import RadialMesh
from shaftpad.kernel import HeatKernel, KernelStepper, characteristic_roots
from shaftpad.kernel.kernels import TAIL_FACTOR, TAIL_GROUPS
from shaftpad.model.casefile import load_case
from shaftpad.model.modes import Mode

CASE = Path(__file__).resolve().parents[1] / "cases" / "steel_shaft_bronze_bush.toml"
#: FV reference grid: its own θ_s error is ≤ 1e-3 here (second order, 320 → 640 cells)
FINE_CELLS = 640
#: kernel − fine FV in θ_s (θ_s ≈ 91 at the seizure): about twice the measured 1.5e-3 of the
#: kernel at the switch row (its grouped tail) plus 1.2e-3 of the 640-cell FV elsewhere
THETA_TOL = 5e-3
#: the same for θ(r) inside: measured 5.6e-3 at τ = 224, r = 0.93, where the groups keep
#: only the static moment of c_m(r) (M = 200 gives 2e-4)
THETA_R_TOL = 1e-2


def _both(t_end: float, fine_cells: int):
    """(parameters, the fine FV Dataset, the kernel RunResult, every kernel state seen)."""
    # the kernel's radii: the centres of 40 cells, on which THETA_R_TOL was measured
    pr = load_case(CASE, t_end=t_end, n_cells=40)
    fv = simulate(pr, "fv", n_cells=fine_cells, rtol=1e-9, atol=1e-11)
    seen: list[tuple[float, float, Mode, float]] = []
    stepper = KernelStepper(pr)
    tail = stepper.kernel.radial_tails(np.array([1.0]))[0][0]
    # (τ, θ_s, mode, the quasi-static remainder's share T1 γ |λ w| of θ_s)
    stepper.observer = lambda y, mode: seen.append(
        (y.t, stepper.surface_temperature(y), mode, tail * pr.gamma * abs(y.lam * y.w)))
    kernel = stepper.run(RadialMesh.graded(pr.n_cells).centres)
    return pr, fv, kernel, seen


def _switch_jumps(kernel, seen) -> list[tuple[float, float]]:
    """(|θ_s after − θ_s before|, the remainder's share T1 γ |λ w| before) at each switch."""
    t = np.array([s[0] for s in seen])
    out = []
    for t_switch, *_ in kernel.events:
        at = np.flatnonzero(np.abs(t - t_switch) < 1e-12)
        assert at.size >= 2
        out.append((abs(seen[at[-1]][1] - seen[at[0]][1]), seen[at[0]][3]))
    return out


@pytest.fixture(scope="module")
def seizure():
    return _both(240.0, FINE_CELLS)


def test_seizure_is_in_the_run(seizure):
    _, fv, kernel, _ = seizure
    assert len(kernel.events) == 1 and fv.event_time.size == 1
    assert abs(kernel.events[0][0] - float(fv.event_time[0])) < 1e-3


def test_surface_temperature_at_every_row_matches_fine_fv(seizure):
    _, fv, kernel, _ = seizure
    tau, theta = kernel.time, kernel.fields["theta_surface"]
    ref = np.interp(tau, fv.tau.values, fv.theta_surface.values)
    err = np.abs(theta - ref)
    at_switch = np.argmin(np.abs(tau - kernel.events[0][0]))
    assert err[at_switch] < THETA_TOL, (tau[at_switch], theta[at_switch], ref[at_switch])
    assert np.max(err) < THETA_TOL, (tau[np.argmax(err)], np.max(err))


def test_temperature_profile_at_every_row_matches_fine_fv(seizure):
    pr, fv, kernel, _ = seizure
    r = RadialMesh.graded(pr.n_cells).centres
    r_fv = np.append(fv.r.values, 1.0)
    theta_fv = np.hstack([fv.theta.values, fv.theta_surface.values[:, None]])
    worst = 0.0
    for tau, theta in zip(kernel.time, kernel.fields["theta"], strict=True):
        # the same output time, or the same switch (the event rows lie 2e-4 apart)
        j = int(np.argmin(np.abs(fv.tau.values - tau)))
        assert abs(fv.tau.values[j] - tau) < 1e-3
        worst = max(worst, float(np.max(np.abs(theta - np.interp(r, r_fv, theta_fv[j])))))
    assert worst < THETA_R_TOL, worst


def test_surface_temperature_is_continuous_across_the_switch(seizure):
    _, _, kernel, seen = seizure
    t_switch = kernel.events[0][0]
    t = np.array([s[0] for s in seen])
    theta = np.array([s[1] for s in seen])
    stick = np.array([s[2] is Mode.STICK for s in seen])
    # the states just before (slip) and just after (stick) at the switch time: the
    # accumulators are carried over, so θ_s moves only by the quasi-static remainder's
    # response to the reset of g by γ λ w (w at the root is of the order of atol)
    for jump, share in _switch_jumps(kernel, seen):
        assert jump <= share * (1 + 1e-6) + 1e-12, (jump, share)
    after = np.flatnonzero((np.abs(t - t_switch) < 1e-12) & stick)
    # and the limit: after the switch θ_s falls no faster than it did just before it. In the
    # half-space picture dθ_s/dτ ∝ ∫ ġ(ξ) (τ − ξ)^(−1/2) dξ, continuous at the switch and
    # shrinking after it, since ġ ≈ 0 in stick; a quasi-static lag term jumps instead.
    def slopes(idx: np.ndarray) -> np.ndarray:
        dt, dtheta = np.diff(t[idx]), np.diff(theta[idx])
        return np.abs(dtheta[dt > 0] / dt[dt > 0])

    pre = np.flatnonzero((t > t_switch - 0.5) & (t <= t_switch) & ~stick)
    post = np.concatenate([after[:1], np.flatnonzero((t > t_switch) & (t < t_switch + 0.5))])
    assert pre.size > 5 and post.size > 5
    assert np.max(slopes(post)) <= 2.0 * np.max(slopes(pre)), (slopes(pre), slopes(post))


@pytest.mark.parametrize("Bi, omega_tilde, n_modes", [(1.96, 1.9e-5, 100), (1.0, 0.1, 40)])
def test_grouped_tail_error_after_a_ramp_within_the_stated_bound(Bi, omega_tilde, n_modes):
    """θ(1) of the grouped modes M < m ≤ K M after g = (τ − τ₀)₊ against the modes summed
    one by one: the error is below (ρ − 1)²/(2 e²) T2_G (module docstring of the kernels)."""
    k = HeatKernel(Bi, omega_tilde, n_modes)
    mu = characteristic_roots(Bi, n_modes * TAIL_FACTOR)[n_modes:]
    c = 2.0 * mu**2 / (Bi**2 + mu**2)
    t2_groups = float(np.sum(c / (mu**4 * omega_tilde)))
    kappa_bar = k.rates[n_modes:]
    weight = k.surface_weights[n_modes:] * omega_tilde / kappa_bar**2
    t = np.concatenate([[0.0], np.logspace(-3, 3, 400) / (mu[0] ** 2 * omega_tilde)])
    # the ramp response ω̃ c (t/κ − 1/κ² + e^{−κt}/κ²) of each: only e^{−κt} can differ
    exact = np.exp(-np.outer(t, mu**2 * omega_tilde)) @ (c / (mu**4 * omega_tilde))
    grouped = np.exp(-np.outer(t, kappa_bar)) @ weight
    rho = TAIL_FACTOR ** (2.0 / TAIL_GROUPS)
    assert abs(grouped[0] - exact[0]) < 1e-9 * t2_groups  # the lag moment Σ c/μ⁴ is kept
    assert np.max(np.abs(grouped - exact)) <= (rho - 1) ** 2 / (2 * np.e**2) * t2_groups


@pytest.mark.slow(reason="the kernel to τ = 4600 (~5 s) and 1280-cell FV (~3 s)")
def test_breakaway_and_reseizure_match_fine_fv():
    """Stick → slip at τ ≈ 4479 (g rises at once by γ λ w) and the next seizure at 4546."""
    _, fv, kernel, seen = _both(4600.0, 2 * FINE_CELLS)
    assert len(kernel.events) == 3
    ref = np.interp(kernel.time, fv.tau.values, fv.theta_surface.values)
    # measured 0.013 (at τ = 4480), 0.064 with 640 cells: the FV's own error, order 2
    assert np.max(np.abs(kernel.fields["theta_surface"] - ref)) < 0.03
    for jump, share in _switch_jumps(kernel, seen):
        assert jump <= share * (1 + 1e-6) + 1e-12, (jump, share)
