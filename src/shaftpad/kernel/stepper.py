"""The Green's-function (kernel) solution (17)–(21): an independent check of the FV DAE.

The heat problem (9), (11), (12) with θ(r, 0) = 0 and the boundary input

    g(τ) = Bi h_T(τ) + γ F(w) w p = Bi h_T(τ) + γ λ w            (Robin data of (11))

has the exact solution θ(r, τ) = ω̃ ∫₀^τ G_θ(r, τ − ξ) g(ξ) dξ, and the pressure (17) is
p = ω̃ ∫₀^τ G_p(τ − ξ) g(ξ) dξ − u_z, with the kernels (20)

    G_θ(r, τ) = Σ_m c_m(r) e^{−κ_m τ},   c_m(r) = 2 J0(μ_m r) J0(μ_m) / (J0(μ_m)² + J1(μ_m)²),
    G_p(τ)    = Σ_m b_m e^{−κ_m τ},      b_m = 2 Bi / (Bi² + μ_m²),        κ_m = μ_m² ω̃,

μ_m the positive roots of (21), Bi J0(μ) − μ J1(μ) = 0 (so c_m(1) = 2 μ_m² / (Bi² + μ_m²)).

**Product quadrature.** Each kernel term is an exponential, so the convolution is carried
by M accumulators a_m(τ) = ∫₀^τ e^{−κ_m (τ−ξ)} g(ξ) dξ. Over a step [τ_n, τ_n + s] with g
linear in the step, a_m is advanced exactly:

    a_m(τ_n + s) = e^{−κ_m s} a_m(τ_n) + A_m(s) g_n + B_m(s) g_{n+1},

A_m = s ∫₀¹ e^{−x v} v dv, B_m = s ∫₀¹ e^{−x v} (1 − v) dv, x = κ_m s: a step costs O(M).

**Truncation and the weak singularity.** G_θ(1, τ) ~ 1/√(π ω̃ τ) as τ → 0: the singular part
lives in the fast modes m > M. These are summed in closed form as quasi-static responses,
a_m ≈ g/κ_m − ġ/κ_m², using the exact static identities (the steady solution for constant g
is θ ≡ g/Bi, so ∫₀¹ θ r dr = g/(2Bi))

    Σ_{m≥1} b_m / μ_m² = 1/(2 Bi),     Σ_{m≥1} c_m(r) / μ_m² = 1/Bi   (every r);

the remainder after M modes is then O(M⁻³) at the surface (O(M⁻⁵) in p) instead of the
O(M⁻¹) of the bare truncated series. The mechanics (15)–(16) and the wear (18) are
integrated by the trapezoidal rule, implicitly together with (17) in each step; in slip
the step reduces to one scalar Newton iteration for λ_{n+1}. The scheme is of second
order in the step.

**Modes and events** follow the FV path (:mod:`shaftpad.fv.driver`): slip ends at w = 0 (stick
if |λ_st| ≤ F0 p, else slip in the sign of λ_st); stick ends when |λ_st| reaches F0 p;
separation at p = 0; re-contact when ∫θ r dr − u_z rises through 0. Events are located by
Brent's method on the step size, to :data:`EVENT_XTOL`.

**Bounded work and failures** follow :mod:`shaftpad.model.switching` and the FV driver. Every stop
raises a :class:`SimulationError` subclass whose ``partial`` is the run and whose ``dataset``
holds every row computed so far plus the last state reached, with
``status = "failed: <message>"``:

* at most ``max_events`` switches (:class:`TooManyEventsError`) and the dense-switching rule
  (:class:`ChatteringError`), both counted by :class:`SwitchBook`;
* at most ``max_steps`` accepted steps over the whole run, a step ended at an event included
  (:class:`TooManyStepsError`); rejected trial steps are bounded too, by :data:`MIN_STEP`;
* thermal runaway, the frictional thermoelastic instability: the pressure of an accepted
  state exceeds :data:`RUNAWAY_PRESSURE` → :class:`ThermalRunawayError`; the last row kept
  is that first state beyond the bound;
* the step size falling below :data:`MIN_STEP` (the implicit step (17) fails to converge, or
  the error test cannot be met) → :class:`SimulationError`. A step with a non-finite state
  or error estimate is rejected, so no NaN reaches the output.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike
from scipy.optimize import brentq
from scipy.special import j0, j1, jn_zeros

from shaftpad.fv.mesh import RadialMesh  # output grid only: θ is evaluated at the FV cell centres
from shaftpad.io.dataset import build_dataset
from shaftpad.model.forcing import h_M, h_T
from shaftpad.model.friction import (
    friction_branch,
    friction_branch_slope,
    friction_regularized,
    friction_regularized_slope,
)
from shaftpad.model.modes import Mode, slip_mode, slip_sign
from shaftpad.model.parameters import ParameterError, Parameters
from shaftpad.model.switching import (
    RUNAWAY_PRESSURE,
    SimulationError,
    SwitchBook,
    ThermalRunawayError,
    TooManyStepsError,
    band_label,
    contact_entry_mode,
    initial_mode,
    output_times,
    stick_force,
    stick_test,
    wear_speed,
)

__all__ = [
    "DEFAULT_MODES",
    "DEFAULT_STEP",
    "HeatKernel",
    "characteristic_roots",
    "simulate_kernel",
]

#: number of kernel modes M (truncation error in p ~ 1e-12, at the surface ~ 1e-9)
DEFAULT_MODES = 100
#: the largest time step (the steps adapt to rtol, atol of the parameter set below it)
DEFAULT_STEP = 0.05
#: first trial step and the smallest step allowed
INITIAL_STEP = 1e-4
MIN_STEP = 1e-14
#: absolute accuracy of an event time (Brent's method on the step size)
EVENT_XTOL = 1e-12
#: extra roots used to sum the O(ġ) part of the modal tail
TAIL_FACTOR = 8
#: Newton iteration limits of the implicit step
NEWTON_TOL = 1e-13
NEWTON_MAXITER = 30


# --- roots and kernels (20)–(21) -----------------------------------------------------------


def characteristic_roots(Bi: float, n_roots: int) -> np.ndarray:
    """The first ``n_roots`` positive roots μ_m of Bi J0(μ) − μ J1(μ) = 0, eq. (21).

    f(0) = Bi > 0 and f(j_{1,k}) = Bi J0(j_{1,k}) alternates in sign, so each interval
    (j_{1,m−1}, j_{1,m}) between consecutive zeros of J1 (j_{1,0} = 0) holds exactly one
    root: vectorised bisection in every bracket, polished by Newton steps with
    f'(μ) = −Bi J1(μ) − μ J0(μ). None is skipped or doubled for any Bi > 0.
    """
    if not (isinstance(Bi, int | float) and math.isfinite(Bi) and Bi > 0):
        raise ParameterError(f"parameter 'Bi' = {Bi!r} is out of range: must be > 0")
    if n_roots < 1:
        raise ParameterError(f"number of kernel modes = {n_roots!r} must be >= 1")
    edges = np.concatenate([[0.0], jn_zeros(1, n_roots)])
    lo, hi = edges[:-1].copy(), edges[1:].copy()

    def f(mu: np.ndarray) -> np.ndarray:
        return Bi * j0(mu) - mu * j1(mu)

    f_lo = f(lo)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        f_mid = f(mid)
        same = np.sign(f_mid) == np.sign(f_lo)
        lo = np.where(same, mid, lo)
        f_lo = np.where(same, f_mid, f_lo)
        hi = np.where(same, hi, mid)
    mu = 0.5 * (lo + hi)
    for _ in range(2):
        step = f(mu) / (-Bi * j1(mu) - mu * j0(mu))
        mu = np.where(np.abs(step) < hi - lo + 1e-12 * mu, mu - step, mu)
    return mu


def _radial_coefficients(mu: np.ndarray, r: np.ndarray) -> np.ndarray:
    """c_m(r) = 2 J0(μ_m r) J0(μ_m) / (J0(μ_m)² + J1(μ_m)²), shape (M, len(r)).

    Equal to 2 μ² J0(μ r) / ((Bi² + μ²) J0(μ)) by (21), but free of division by a small J0.
    """
    J0, J1 = j0(mu), j1(mu)
    return 2.0 * j0(np.outer(mu, r)) * (J0 / (J0 * J0 + J1 * J1))[:, None]


@dataclass(frozen=True, eq=False)
class HeatKernel:
    """The truncated kernels (20) with their closed-form tails, for given Bi, ω̃ and M."""

    Bi: float
    omega_tilde: float
    n_modes: int
    mu: np.ndarray = field(init=False)
    kappa: np.ndarray = field(init=False)
    b: np.ndarray = field(init=False)
    c_surface: np.ndarray = field(init=False)
    tail_p: float = field(init=False)

    def __post_init__(self) -> None:
        n_all = self.n_modes * TAIL_FACTOR
        mu_all = characteristic_roots(self.Bi, n_all)
        mu = mu_all[: self.n_modes]
        Bi = self.Bi
        b = 2.0 * Bi / (Bi * Bi + mu * mu)
        set_ = object.__setattr__
        set_(self, "_mu_all", mu_all)
        set_(self, "mu", mu)
        set_(self, "kappa", mu * mu * self.omega_tilde)
        set_(self, "b", b)
        set_(self, "c_surface", 2.0 * mu * mu / (Bi * Bi + mu * mu))
        set_(self, "tail_p", 1.0 / (2.0 * Bi) - float(np.sum(b / (mu * mu))))

    # kernels as functions of time -----------------------------------------------------
    def G_p(self, tau: ArrayLike) -> np.ndarray:
        """G_p(τ) of (20), truncated to M terms (finite at τ = 0)."""
        tau = np.asarray(tau, dtype=float)
        return np.exp(-np.multiply.outer(tau, self.kappa)) @ self.b

    def G_theta(self, r: ArrayLike, tau: ArrayLike) -> np.ndarray:
        """G_θ(r, τ) of (20) for any r in [0, 1] (r = 1 the surface), M terms, τ > 0.

        Shape (len(τ), len(r)). At r = 1 the series behaves like 1/√(π ω̃ τ) as τ → 0 and
        needs M ≫ 1/√(ω̃ τ) terms; the solver never evaluates it pointwise.
        """
        r = np.atleast_1d(np.asarray(r, dtype=float))
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        return np.exp(-np.multiply.outer(tau, self.kappa)) @ _radial_coefficients(self.mu, r)

    # quasi-static tails ---------------------------------------------------------------
    def radial_tails(self, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(T1(r), T2(r)): θ of the modes m > M is T1 g − T2 ġ (quasi-static response).

        T1 = 1/Bi − Σ_{m≤M} c_m(r)/μ_m² exactly; T2 = Σ_{m>M} c_m(r)/(μ_m⁴ ω̃), summed over
        the next (TAIL_FACTOR − 1) M roots plus, at r = 1, the integral remainder
        2 / (3 π⁴ ω̃ M'³) of the asymptotic terms c_m → 2, μ_m ~ m π.
        """
        mu_all = self._mu_all  # type: ignore[attr-defined]
        mu, rest = mu_all[: self.n_modes], mu_all[self.n_modes:]
        t1 = 1.0 / self.Bi - (1.0 / mu**2) @ _radial_coefficients(mu, r)
        t2 = (1.0 / (rest**4 * self.omega_tilde)) @ _radial_coefficients(rest, r)
        t2 = t2 + np.where(r >= 1.0, 2.0 / (3.0 * np.pi**4 * self.omega_tilde
                                            * mu_all.size**3), 0.0)
        return t1, t2

    def radial_coefficients(self, r: np.ndarray) -> np.ndarray:
        """c_m(r) for the M modes, shape (M, len(r))."""
        return _radial_coefficients(self.mu, np.asarray(r, dtype=float))

    def weights(self, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(e^{−κ s}, A(s), B(s)): the exact step of every accumulator for g linear in s."""
        x = self.kappa * s
        E = np.exp(-x)
        em1 = -np.expm1(-x)  # 1 − e^{−x}
        small = x < 1e-3
        xs = np.where(small, 1.0, x)
        A = np.where(small, 0.5 - x / 3 + x * x / 8 - x**3 / 30, (em1 - x * E) / (xs * xs))
        B = np.where(small, 0.5 - x / 6 + x * x / 24 - x**3 / 120, (x - em1) / (xs * xs))
        return E, s * A, s * B


# --- the state and one implicit step -------------------------------------------------------


@dataclass
class _State:
    """Everything at one instant: mechanics, pressure, force, boundary input, accumulators."""

    t: float
    phi1: float
    phi2: float
    omega2: float
    w: float
    uz: float
    p: float
    lam: float
    g: float
    gap: float
    a: np.ndarray
    g_slope: float = 0.0


class _NewtonFailure(ArithmeticError):
    """The implicit step did not converge (the step is rejected and retried smaller)."""


class _KernelRun:
    """One run of the kernel solver: the implicit step, events, switching, output rows."""

    def __init__(self, params: Parameters, n_modes: int, step: float) -> None:
        self.params = params
        self.kernel = HeatKernel(params.Bi, params.omega_tilde, n_modes)
        self.step_max = step
        self.regularized = params.friction == "regularized"
        self.mode = Mode.SLIP_FORWARD
        self.label = Mode.SLIP_FORWARD
        self._cache: dict[float, tuple[np.ndarray, np.ndarray, np.ndarray, float, float]] = {}
        self.rows: list[tuple[_State, int]] = []
        self.events: list[tuple[float, int, int]] = []
        self.book = SwitchBook(params, self.events)
        self.n_steps = 0
        #: accepted steps (the ones that ``max_steps`` bounds), a step ended at an event too
        self.n_accepted = 0
        #: the latest accepted (or switched) state: kept as the last row if a run stops
        self.front: _State | None = None
        self.n_rejected = 0
        self.n_newton = 0

    # friction in the current mode ------------------------------------------------------
    def friction(self, w: float) -> tuple[float, float]:
        """(F(w), F'(w)) on the current slip branch, or of the regularised law (23)."""
        pr = self.params
        if self.regularized:
            return float(friction_regularized(w, pr)), float(friction_regularized_slope(w, pr))
        return (float(friction_branch(w, slip_sign(self.mode), pr)),
                float(friction_branch_slope(w, pr)))

    def wear_speed(self, w: float) -> tuple[float, float]:
        """(v, dv/dw), u̇_z = k_z v p (:func:`shaftpad.model.switching.wear_speed`)."""
        return wear_speed(self.mode, w)

    def weights(self, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float]:
        cached = self._cache.get(s)
        if cached is None:
            E, A, B = self.kernel.weights(s)
            beta = self.params.omega_tilde * float(self.kernel.b @ B) + self.kernel.tail_p
            cached = (E, A, B, beta, 0.0)
            if len(self._cache) > 16:
                self._cache.clear()
            self._cache[s] = cached
        return cached

    def take_step(self, y: _State, s: float) -> _State:
        """Advance ``y`` by ``s`` in the current mode (trapezoidal mechanics + exact modes)."""
        pr, mode = self.params, self.mode
        t1 = y.t + s
        E, A, B, beta, _ = self.weights(s)
        a_pred = E * y.a + A * y.g
        wt = pr.omega_tilde
        gap0 = wt * float(self.kernel.b @ a_pred)  # heat content without the new input
        hm1, ht1 = float(h_M(t1, pr.delta)), float(h_T(t1, pr.delta))
        hm0 = float(h_M(y.t, pr.delta))
        # pad (15) by the trapezoidal rule: (φ2, ω2)_{n+1} = X0 + λ_{n+1} Xλ
        hs = 0.5 * s
        det = 1.0 + pr.h * s + hs * hs
        r_phi = y.phi2 + hs * y.omega2
        r_om = y.omega2 + hs * (-y.phi2 - 2.0 * pr.h * y.omega2 + pr.epsilon * y.lam)
        x0_phi = ((1.0 + pr.h * s) * r_phi + hs * r_om) / det
        x0_om = (-hs * r_phi + r_om) / det
        xl_phi = hs * pr.epsilon * hs / det
        xl_om = hs * pr.epsilon / det
        pad0 = pr.epsilon * y.lam - 2.0 * pr.h * y.omega2 - y.phi2
        f0 = pr.a_M * (pr.m0 * hm0 - y.lam) - pad0
        if mode is Mode.STICK or (mode is Mode.SEPARATED):
            if mode is Mode.STICK:
                rhs = pr.a_M * pr.m0 * hm1 + 2.0 * pr.h * x0_om + x0_phi
                lam = rhs / (pr.a_M + pr.epsilon - 2.0 * pr.h * xl_om - xl_phi)
            else:
                lam = 0.0
            phi2, omega2 = x0_phi + lam * xl_phi, x0_om + lam * xl_om
            if mode is Mode.STICK:
                w = 0.0
            else:
                pad1 = -2.0 * pr.h * omega2 - phi2
                w = y.w + hs * (f0 + pr.a_M * pr.m0 * hm1 - pad1)
            g1 = pr.Bi * ht1
            uz = y.uz
            gap = gap0 + beta * g1 - uz
            p = gap if mode is Mode.STICK else 0.0
        else:
            # slip: w_{n+1} = W0 + W1 λ, p_{n+1} = N(λ)/D(λ); solve λ − F(w) p = 0 (Newton)
            q0 = -2.0 * pr.h * x0_om - x0_phi
            q1 = pr.epsilon - 2.0 * pr.h * xl_om - xl_phi
            W0 = y.w + hs * (f0 + pr.a_M * pr.m0 * hm1 - q0)
            W1 = -hs * (pr.a_M + q1)
            v0, _ = self.wear_speed(y.w)
            kw = hs * pr.k_z
            C0 = gap0 + beta * pr.Bi * ht1 - y.uz - kw * v0 * y.p
            lam = y.lam
            for _ in range(NEWTON_MAXITER):
                self.n_newton += 1
                w = W0 + W1 * lam
                v1, dv1 = self.wear_speed(w)
                N = C0 + beta * pr.gamma * lam * w
                D = 1.0 + kw * v1
                p = N / D
                dp = (beta * pr.gamma * (w + lam * W1) * D - N * kw * dv1 * W1) / (D * D)
                F, dF = self.friction(w)
                res = lam - F * p
                jac = 1.0 - dF * W1 * p - F * dp
                delta = res / jac
                lam -= delta
                if abs(delta) <= NEWTON_TOL * (1.0 + abs(lam)):
                    break
            else:
                raise _NewtonFailure(t1)
            w = W0 + W1 * lam
            v1, _ = self.wear_speed(w)
            p = (C0 + beta * pr.gamma * lam * w) / (1.0 + kw * v1)
            phi2, omega2 = x0_phi + lam * xl_phi, x0_om + lam * xl_om
            uz = y.uz + kw * (v0 * y.p + v1 * p)
            g1 = pr.Bi * ht1 + pr.gamma * lam * w
            gap = p
        phi1 = y.phi1 + hs * (y.w + y.omega2 + w + omega2)
        a = a_pred + B * g1
        self.n_steps += 1
        return _State(t1, phi1, phi2, omega2, w, uz, p, lam, g1, gap, a,
                      (g1 - y.g) / s if s > 0 else y.g_slope)

    def advance(self, y: _State, s: float) -> tuple[_State, float]:
        """One step by step doubling: (the extrapolated state, its scaled error estimate).

        Two trapezoidal half steps y_h and one full step y_f; the local error of y_h is
        (y_h − y_f)/3 (second-order scheme), measured against rtol |y| + atol on φ2, ω2, w,
        p and u_z. The returned state is the local Richardson extrapolation
        y_h + (y_h − y_f)/3 (accumulators included), made consistent again (p = gap, λ, g).
        """
        try:
            y_f = self.take_step(y, s)
            y_m = self.take_step(y, 0.5 * s)
            y_h = self.take_step(y_m, s - 0.5 * s)
        except _NewtonFailure:
            return y, math.inf
        rtol, atol = self.params.rtol, self.params.atol
        err = 0.0
        for name in ("phi2", "omega2", "w", "p", "uz"):
            vh, vf = getattr(y_h, name), getattr(y_f, name)
            err = max(err, abs(vh - vf) / (3.0 * (atol + rtol * max(abs(vh), abs(vf)))))
        ext = _State(y_h.t, *(
            (4.0 * getattr(y_h, n) - getattr(y_f, n)) / 3.0
            for n in ("phi1", "phi2", "omega2", "w", "uz", "p", "lam", "g", "gap")),
            (4.0 * y_h.a - y_f.a) / 3.0, y_h.g_slope)
        pr, mode = self.params, self.mode
        if mode is Mode.STICK:
            ext.w, ext.p = 0.0, ext.gap
            ext.lam = stick_force(pr, ext.t, ext.phi2, ext.omega2)
        elif mode is Mode.SEPARATED:
            ext.p = ext.lam = 0.0
        else:
            ext.p = ext.gap
            ext.lam = ext.p * self.friction(ext.w)[0]
        ext.g = pr.Bi * float(h_T(ext.t, pr.delta)) + pr.gamma * ext.lam * ext.w
        return ext, err

    # events ----------------------------------------------------------------------------
    def event_values(self, y: _State) -> dict[str, float]:
        """Root functions of the current mode, each positive on its armed side."""
        pr, mode = self.params, self.mode
        if mode is Mode.SEPARATED:
            return {"contact": -y.gap}
        ev = {"contact": y.p}
        if self.regularized:
            # |w| = ε0 crossings only relabel the output (stick inside the band)
            inside = self.label is Mode.STICK
            ev["label"] = (pr.eps0 - abs(y.w)) if inside else (abs(y.w) - pr.eps0)
        elif mode is Mode.STICK:
            ev["stick_forward"] = pr.F0 * y.p - y.lam
            ev["stick_backward"] = pr.F0 * y.p + y.lam
        else:
            ev["slip_end"] = slip_sign(mode) * y.w
        return ev

    def locate(
        self, y0: _State, s: float, e0: dict[str, float], e1: dict[str, float]
    ) -> tuple[str, _State] | None:
        """The earliest root in (0, s] of a root function that went from > 0 to ≤ 0.

        A root function that starts at 0 exactly is never armed: a slip from w = 0 (from
        rest) whose w moves against the slip direction at once (m0 ~ 1e-313, the FV path's
        regression), or a stick entered at τ = 0 with p = λ_st = 0 whose |λ_st| then outgrows
        F0 p (φ̇1(0) ~ −1e-302, m0 = 1). As the FV path does for the slip end, a root
        function beyond ``atol`` on the wrong side after a step that began on it (or at 0)
        is taken as a root at the start of the step: the mode held there was wrong.
        """
        best: tuple[float, str] | None = None
        for name, v1 in e1.items():
            v0 = e0.get(name, 0.0)
            if v0 <= 0.0 and v1 < -self.params.atol:
                root = 0.0
            elif not (v0 > 0.0 and v1 <= 0.0):
                continue
            else:

                def fun(x: float, name: str = name) -> float:
                    return self.event_values(self.advance(y0, x)[0])[name]

                root = s if v1 == 0.0 else brentq(fun, 0.0, s, xtol=EVENT_XTOL,
                                                   rtol=4 * np.finfo(float).eps)
            # contact has priority over a (nearly) simultaneous friction event
            if best is None or root < best[0] - EVENT_XTOL or (
                name == "contact" and root <= best[0] + EVENT_XTOL
            ):
                best = (root, name)
        if best is None:
            return None
        root, name = best
        return name, self.advance(y0, root)[0]

    # mode decisions --------------------------------------------------------------------
    def stick_test(self, y: _State) -> Mode:
        """Stick if |λ_st| ≤ F0 p at w = 0, else slip in the sign of λ_st (shared rule)."""
        return stick_test(self.params, y.t, y.phi2, y.omega2, max(y.gap, 0.0))

    def contact_mode(self, y: _State) -> Mode:
        """The mode on re-entering contact: slip in the sign of w, or by the stick test."""
        return contact_entry_mode(self.params, y.t, y.w, y.phi2, y.omega2, y.gap)

    def next_mode(self, name: str, y: _State) -> Mode:
        """The mode after root function ``name`` reached zero at y."""
        if name == "contact":
            return self.contact_mode(y) if self.mode is Mode.SEPARATED else Mode.SEPARATED
        if name == "stick_forward":
            return Mode.SLIP_FORWARD
        if name == "stick_backward":
            return Mode.SLIP_BACKWARD
        return self.stick_test(y)  # slip_end

    def consistent(self, y: _State, mode: Mode) -> _State:
        """Set the mode and make p, λ, g (and w in stick) consistent with it at y.t."""
        pr = self.params
        self.mode = mode
        if mode is Mode.STICK:
            y.w = 0.0
        if mode is Mode.SEPARATED:
            y.p, y.lam = 0.0, 0.0
        else:
            y.p = max(y.gap, 0.0)
            if mode is Mode.STICK:
                y.lam = stick_force(pr, y.t, y.phi2, y.omega2)
            else:
                y.lam = y.p * self.friction(y.w)[0]
        y.g = pr.Bi * float(h_T(y.t, pr.delta)) + pr.gamma * y.lam * y.w
        return y

    def band_label(self, y: _State) -> Mode:
        """Output label of the regularised law: stick inside |w| < ε0, else slip."""
        if self.mode is Mode.SEPARATED:
            return Mode.SEPARATED
        return band_label(y.w, self.params.eps0)

    def record(self, y: _State) -> None:
        """Add an output row (a row at the time of the last one replaces it)."""
        if self.rows and y.t <= self.rows[-1][0].t:
            if y.t == self.rows[-1][0].t:
                self.rows[-1] = (y, int(self.label))
            return
        self.rows.append((y, int(self.label)))

    def record_switch(self, t: float, before: Mode, after: Mode) -> None:
        """Add to the event table; the bounded-work rules of :mod:`shaftpad.model.switching`."""
        self.book.record(t, before, after)

    def switch(self, name: str, y: _State) -> _State:
        """Apply the root ``name`` found at y: new mode (or label), event row."""
        before = self.label
        if name == "label":
            self.label = slip_mode(y.w) if before is Mode.STICK else Mode.STICK
        else:
            y = self.consistent(y, self.next_mode(name, y))
            self.label = self.band_label(y) if self.regularized else self.mode
        self.front = y
        if self.label is not before:
            self.record_switch(y.t, before, self.label)
        self.record(y)
        return y

    def accept(self, y: _State) -> _State:
        """Count an accepted step ending at ``y``; the runaway rule of the module docstring."""
        self.n_accepted += 1
        self.front = y
        if y.p > RUNAWAY_PRESSURE:
            raise ThermalRunawayError(
                f"thermal runaway at τ = {y.t:.6g}: pressure p = {y.p:.4g} exceeds "
                f"{RUNAWAY_PRESSURE:g} (frictional thermoelastic instability; "
                "reduce 'gamma' or the sliding speed)", self)
        return y

    # the run ---------------------------------------------------------------------------
    def run(self) -> None:
        """Integrate over the output grid; rows at every output time and every switch.

        Adaptive steps (:meth:`advance`), never longer than ``step_max`` and landing on every
        output time; the step size follows the usual rule s · 0.9 err^(−1/3), bounded. A
        stop (:class:`SimulationError`) keeps the last state reached as the final row.
        """
        try:
            self._integrate()
        except SimulationError as exc:
            if self.front is not None:
                self.record(self.front)
            if exc.partial is None:
                exc.partial = self
            raise

    def _integrate(self) -> None:
        pr = self.params
        y = _State(0.0, pr.phi1_0, 0.0, 0.0, pr.omega1_0, 0.0, 0.0, 0.0, 0.0, 0.0,
                   np.zeros(self.kernel.n_modes))
        y = self.consistent(y, initial_mode(pr))
        self.label = self.band_label(y) if self.regularized else self.mode
        self.record(y)
        self.front = y
        s_try = min(self.step_max, INITIAL_STEP)
        for t_out in output_times(pr)[1:]:
            while y.t < t_out:
                if self.n_accepted >= pr.max_steps:
                    raise TooManyStepsError(
                        f"more than max_steps = {pr.max_steps} kernel steps by τ = "
                        f"{y.t:.6g}; raise 'max_steps' or check the parameters", self)
                remaining = t_out - y.t
                s = min(s_try, self.step_max)
                if s >= remaining * (1.0 - 1e-12):
                    s = remaining
                elif s > 0.5 * remaining:
                    s = 0.5 * remaining
                y1, err = self.advance(y, s)
                if not (math.isfinite(err) and math.isfinite(y1.p) and math.isfinite(y1.lam)):
                    err = math.inf  # a non-finite state: reject, retry smaller
                if err > 1.0:
                    self.n_rejected += 1
                    s_try = s * (0.25 if math.isinf(err) else max(0.2, 0.9 * err ** (-1 / 3)))
                    if s_try < MIN_STEP:
                        raise SimulationError(
                            f"kernel solver: step size {s_try:.3g} below {MIN_STEP:g} at "
                            f"τ = {y.t:.6g} in mode {self.mode.label}", self)
                    continue
                if s == remaining:
                    y1.t = t_out  # exactly on the output grid
                s_try = s * min(4.0, max(0.2, 0.9 * (err + 1e-12) ** (-1.0 / 3.0)))
                hit = self.locate(y, y1.t - y.t, self.event_values(y), self.event_values(y1))
                if hit is not None:
                    name, y_root = hit
                    self.accept(y_root)
                    y = self.switch(name, y_root)
                    continue
                y = self.accept(y1)
                if self.regularized and self.band_label(y) is not self.label:
                    # a crossing of the band missed by the root test: relabel here
                    self.record_switch(y.t, self.label, self.band_label(y))
                    self.label = self.band_label(y)
            self.record(y)


# --- the public entry point ------------------------------------------------------------------


def _check_settings(n_modes: int, step: float, params: Parameters) -> None:
    if isinstance(n_modes, bool) or not isinstance(n_modes, int) or not 1 <= n_modes <= 100_000:
        raise ParameterError(
            f"kernel setting 'n_modes' = {n_modes!r} is out of range: "
            "must be an integer in [1, 100000]")
    if not (isinstance(step, int | float) and math.isfinite(step) and 0 < step):
        raise ParameterError(f"kernel setting 'step' = {step!r} is out of range: must be > 0")


def _dataset(run: _KernelRun, status: str, wall: float) -> xr.Dataset:
    pr, kernel = run.params, run.kernel
    r = RadialMesh.graded(pr.n_cells).centres
    rows = run.rows
    n = len(rows)
    col = {name: np.array([getattr(y, name) for y, _ in rows]) for name in
           ("t", "phi1", "phi2", "omega2", "w", "uz", "p", "lam", "g", "g_slope")}
    a = np.vstack([y.a for y, _ in rows]) if n else np.zeros((0, kernel.n_modes))
    r_all = np.append(r, 1.0)
    t1, t2 = kernel.radial_tails(r_all)
    theta_all = (pr.omega_tilde * a @ kernel.radial_coefficients(r_all)
                 + np.outer(col["g"], t1) - np.outer(col["g_slope"], t2))
    if n:
        theta_all[0] = 0.0  # θ(r, 0) = 0 (the tail formula assumes g has acted for a while)
    fields = {
        "phi1": col["phi1"],
        "omega1": col["w"] + col["omega2"],
        "phi2": col["phi2"],
        "omega2": col["omega2"],
        "slip_velocity": col["w"],
        "pressure": col["p"],
        "wear": col["uz"],
        "friction_force": col["lam"],
        "theta": theta_all[:, :-1],
        "theta_surface": theta_all[:, -1],
        "mode": np.array([m for _, m in rows], dtype=np.int8),
    }
    extra = {
        "status": status,
        "n_events": len(run.events),
        "n_restarts": len(run.events),
        "n_residual_evals": run.n_newton,
        "n_jacobian_evals": run.n_newton,
        "wall_time": wall,
        "kernel_modes": kernel.n_modes,
        "kernel_max_step": run.step_max,
        "kernel_steps": run.n_accepted,
        "kernel_rejected_steps": run.n_rejected,
        "kernel_step_evals": run.n_steps,
        "integrator": "Green's function (17)-(21): exponential product quadrature, "
                      "trapezoidal mechanics, quasi-static modal tail",
        "mesh": "output r = cell centres of the graded FV mesh (no FV discretisation used)",
    }
    return build_dataset(col["t"], r, fields, run.events, pr, method="kernel",
                         extra_attrs=extra, r_faces=RadialMesh.graded(pr.n_cells).faces)


def simulate_kernel(
    params: Parameters, n_modes: int = DEFAULT_MODES, step: float = DEFAULT_STEP
) -> xr.Dataset:
    """Solve (15)–(19) with the kernels (20)–(21) over [0, ``t_end``]; the result Dataset.

    The schema is that of :func:`shaftpad.simulate` (``theta`` on the cell centres of the
    FV mesh of ``n_cells`` cells, evaluated from (19)); ``method = "kernel"`` and the
    settings ``kernel_modes`` (M) and ``kernel_max_step`` are global attributes.

    Raises
    ------
    SimulationError
        The run stopped early; ``exc.dataset`` holds the rows computed so far.
    ParameterError
        ``n_modes`` or ``step`` is out of range.
    """
    _check_settings(n_modes, step, params)
    return _execute(_KernelRun(params, n_modes, float(step)))


def _execute(run: _KernelRun) -> xr.Dataset:
    """Run ``run`` and return its Dataset; on a stop, attach the partial one to the error."""
    start = _time.perf_counter()
    try:
        run.run()
    except SimulationError as exc:
        exc.dataset = _dataset(run, f"failed: {exc}", _time.perf_counter() - start)
        raise
    return _dataset(run, "completed", _time.perf_counter() - start)
