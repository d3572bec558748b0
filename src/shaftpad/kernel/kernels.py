"""The roots of (21) and the heat kernels (20) of the Green's-function solution (17)–(21).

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
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike
from scipy.special import j0, j1, jn_zeros

from shaftpad.model.parameters import ParameterError

__all__ = ["TAIL_FACTOR", "HeatKernel", "characteristic_roots"]

#: extra roots used to sum the O(ġ) part of the modal tail
TAIL_FACTOR = 8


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
