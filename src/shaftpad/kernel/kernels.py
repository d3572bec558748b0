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
lives in the fast modes m > M. Their sums use the exact static identities (the steady
solution for constant g is θ ≡ g/Bi, so ∫₀¹ θ r dr = g/(2Bi))

    Σ_{m≥1} b_m / μ_m² = 1/(2 Bi),     Σ_{m≥1} c_m(r) / μ_m² = 1/Bi   (every r).

*Grouped tail.* The modes M < m ≤ K M (K = :data:`TAIL_FACTOR`) are split into
:data:`TAIL_GROUPS` log-spaced groups of κ, of ratio ρ = K^(2/G) = √2 each. A group j is
one more accumulator, advanced exactly like the M modes, with the equivalent rate
κ̄_j = μ̄_j² ω̃ and surface weight C_j that keep the group's two surface moments,

    C_j / μ̄_j² = Σ_{m∈j} c_m(1) / μ_m²,     C_j / μ̄_j⁴ = Σ_{m∈j} c_m(1) / μ_m⁴,

(pressure weight μ̄_j² Σ b_m/μ_m², radial weight μ̄_j² Σ c_m(r)/μ_m²). So a group is exact
for slowly varying g (its static and lag responses g/κ − ġ/κ² are those of its modes),
and, unlike a quasi-static lag term −ġ/κ², it is continuous in time whatever g does: the
modes' amplitudes lag behind a fast fall of g and carry over a switch unchanged. Since κ̄_j
is the mean of the group's κ_m under the weights w_m = c_m(1)/μ_m⁴, the error of the
groups' θ(1) after a ramp g = ġ₀ (τ − τ₀)₊ is Σ_m w_m (e^{−κ_m t} − e^{−κ̄ t})/ω̃, at most
(ρ − 1)² / (2 e²) ≈ 0.012 of T2_G |ġ₀| (0.0022 measured), with
T2_G = Σ_{M<m≤KM} c_m(1)/(μ_m⁴ ω̃) ≈ 2/(3 π⁴ ω̃ M³); for any g (from rest) it is at most
0.012 T2_G times the total variation of ġ. On the stick onset of
``cases/steel_shaft_bronze_bush.toml`` (ω̃ = 1.9e-5, ġ falling to −2e5 within 0.01 and then
0; T2_G ġ ≈ 70) the measured error of θ_s is 1.5e-3 of θ_s ≈ 91; a quasi-static lag term
for all m > M puts it 73 too high.

*Quasi-static remainder.* The modes m > K M relax within 1/κ_{KM+1} (K² = 1024 times
faster than the first truncated mode) and are summed as a_m ≈ g/κ_m − ġ/κ_m²: θ(1) gets
T1 g − T2 ġ, T1 = 1/Bi − Σ_{m≤KM} c_m(1)/μ_m², T2 = 2 / (3 π⁴ ω̃ (K M)³) (the integral
remainder of c_m → 2, μ_m ~ m π). Its error is of the order of T2 times the largest |ġ|
of the last 1/κ_{KM+1}; T2 is K³ = 32768 times below T2_G (1e-8 at ω̃ = 1.9e-5, M = 100).
For a slowly varying g the error after M modes falls like M⁻⁷ at the surface, as measured
(a quasi-static tail from m = M + 1 gives about M⁻⁵, its static part alone M⁻³, the bare
series M⁻¹).

The mechanics (15)–(16) and the wear (18) are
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

__all__ = ["TAIL_FACTOR", "TAIL_GROUPS", "HeatKernel", "characteristic_roots"]

#: roots M+1 … TAIL_FACTOR·M are carried in groups; beyond them the tail is quasi-static
TAIL_FACTOR = 32
#: log-spaced groups of κ over the roots M+1 … TAIL_FACTOR·M
TAIL_GROUPS = 20
#: roots per slice when the groups' radial moments are summed
_SLICE = 4096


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


def _group_edges(mu_rest: np.ndarray, n_groups: int) -> np.ndarray:
    """Indices splitting the roots ``mu_rest`` into ``n_groups`` log-spaced bins of κ ∝ μ²."""
    log_k = np.log(mu_rest * mu_rest)
    cuts = np.linspace(log_k[0], log_k[-1], n_groups + 1)[1:-1]
    return np.unique(np.concatenate([[0], np.searchsorted(log_k, cuts), [mu_rest.size]]))


@dataclass(frozen=True, eq=False)
class HeatKernel:
    """The truncated kernels (20) with their grouped and quasi-static tails, for given Bi,
    ω̃ and M (module docstring): M exact accumulators, then :data:`TAIL_GROUPS` grouped
    ones for the roots M+1 … TAIL_FACTOR·M, the rest quasi-static."""

    Bi: float
    omega_tilde: float
    n_modes: int
    mu: np.ndarray = field(init=False)
    kappa: np.ndarray = field(init=False)
    b: np.ndarray = field(init=False)
    c_surface: np.ndarray = field(init=False)
    #: equivalent roots μ̄_j of the groups (κ̄_j = μ̄_j² ω̃)
    group_mu: np.ndarray = field(init=False)
    #: every accumulator's decay rate, pressure weight and surface weight: M modes, groups
    rates: np.ndarray = field(init=False)
    pressure_weights: np.ndarray = field(init=False)
    surface_weights: np.ndarray = field(init=False)
    tail_p: float = field(init=False)

    def __post_init__(self) -> None:
        mu_all = characteristic_roots(self.Bi, self.n_modes * TAIL_FACTOR)
        mu = mu_all[: self.n_modes]
        Bi = self.Bi
        b_all = 2.0 * Bi / (Bi * Bi + mu_all * mu_all)
        c1_all = 2.0 * mu_all * mu_all / (Bi * Bi + mu_all * mu_all)  # c_m(1) by (21)
        edges = self.n_modes + _group_edges(mu_all[self.n_modes:], TAIL_GROUPS)
        # the surface moments Σ c/μ² and Σ c/μ⁴ of each group fix its μ̄² and weight
        m0 = np.add.reduceat(c1_all / mu_all**2, edges[:-1])
        m1 = np.add.reduceat(c1_all / mu_all**4, edges[:-1])
        group_mu2 = m0 / m1
        group_b = group_mu2 * np.add.reduceat(b_all / mu_all**2, edges[:-1])
        set_ = object.__setattr__
        set_(self, "_mu_all", mu_all)
        set_(self, "_edges", edges)
        set_(self, "mu", mu)
        set_(self, "kappa", mu * mu * self.omega_tilde)
        set_(self, "b", b_all[: self.n_modes])
        set_(self, "c_surface", c1_all[: self.n_modes])
        set_(self, "group_mu", np.sqrt(group_mu2))
        set_(self, "rates", np.concatenate([mu, np.sqrt(group_mu2)]) ** 2 * self.omega_tilde)
        set_(self, "pressure_weights", np.concatenate([b_all[: self.n_modes], group_b]))
        set_(self, "surface_weights", np.concatenate([c1_all[: self.n_modes],
                                                      group_mu2 * m0]))
        set_(self, "tail_p", 1.0 / (2.0 * Bi) - float(np.sum(b_all / mu_all**2)))

    @property
    def n_accumulators(self) -> int:
        """M + the number of groups: the length of the accumulator vector."""
        return self.rates.size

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

    # tails ------------------------------------------------------------------------------
    def radial_tails(self, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(T1(r), T2(r)): θ of the modes beyond TAIL_FACTOR·M is T1 g − T2 ġ (quasi-static).

        T1 = 1/Bi − Σ_{m≤K M} c_m(r)/μ_m² exactly (the groups carry the static moment of
        their modes); T2 = 2 / (3 π⁴ ω̃ (K M)³) at r = 1, the integral remainder of the
        asymptotic terms c_m → 2, μ_m ~ m π, and 0 inside, where it is smaller still.
        """
        r = np.asarray(r, dtype=float)
        n_all = self._mu_all.size  # type: ignore[attr-defined]
        t1 = (1.0 / self.Bi - (1.0 / self.mu**2) @ self.radial_coefficients(r)
              - self._group_moments(r).sum(axis=0))
        t2 = np.where(r >= 1.0, 2.0 / (3.0 * np.pi**4 * self.omega_tilde * n_all**3), 0.0)
        return t1, t2

    def radial_coefficients(self, r: np.ndarray) -> np.ndarray:
        """c_m(r) for the M modes, shape (M, len(r))."""
        return _radial_coefficients(self.mu, np.asarray(r, dtype=float))

    def accumulator_coefficients(self, r: np.ndarray) -> np.ndarray:
        """θ(r) per unit ω̃ a of every accumulator, shape (M + groups, len(r)): c_m(r) for
        the modes, μ̄_j² Σ_{m∈j} c_m(r)/μ_m² for group j (its static moment at r)."""
        r = np.asarray(r, dtype=float)
        groups = self._group_moments(r) * (self.group_mu**2)[:, None]
        return np.vstack([self.radial_coefficients(r), groups])

    def _group_moments(self, r: np.ndarray) -> np.ndarray:
        """Σ_{m∈j} c_m(r)/μ_m² of every group j, shape (groups, len(r)), in slices of roots
        so that memory stays O(len(r)) per root whatever M."""
        mu_all, edges = self._mu_all, self._edges  # type: ignore[attr-defined]
        out = np.zeros((edges.size - 1, r.size))
        for j, (lo, hi) in enumerate(zip(edges[:-1], edges[1:], strict=True)):
            for start in range(lo, hi, _SLICE):
                mu = mu_all[start:min(hi, start + _SLICE)]
                out[j] += (1.0 / mu**2) @ _radial_coefficients(mu, r)
        return out

    def weights(self, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(e^{−κ s}, A(s), B(s)): the exact step of every accumulator for g linear in s."""
        x = self.rates * s
        E = np.exp(-x)
        em1 = -np.expm1(-x)  # 1 − e^{−x}
        small = x < 1e-3
        xs = np.where(small, 1.0, x)
        A = np.where(small, 0.5 - x / 3 + x * x / 8 - x**3 / 30, (em1 - x * E) / (xs * xs))
        B = np.where(small, 0.5 - x / 6 + x * x / 24 - x**3 / 120, (x - em1) / (xs * xs))
        return E, s * A, s * B
