"""Stationary sliding states (24)–(25), the paper's four cases, and their stability (26)–(27).

With no wear (k_z = 0) and the forcing saturated (h_M = 1, h_T = 2), the shaft turns at a
constant slip speed ω_st, the pad is at rest, and all time derivatives vanish (Section 3):

* pad (15) at rest: φ2 = ε λ; shaft (16): λ = m0; so φ_st = ε m0;
* heat (9), (11): θ uniform, Bi (θ_st − 2) = γ λ ω_st, so θ_st = 2 + γ m0 ω_st / Bi;
* pressure p = ∫₀¹ θ r dr = θ_st / 2, and λ = F(ω_st) p, which gives (25)
  F(ω) = m0 / (1 + γ m0 ω / (2Bi)) and (24) p_st = 1 / (1 − ν), ν = γ ω_st F(ω_st) / (2Bi).

Linearising about such a state with perturbations ∝ e^{sτ} (Θ = A I0(√(s/ω̃) r) in the
shaft, ∫Θ r dr = A Δ2, the Robin condition gives A Δ1) leads to the characteristic function

    D(s) = s (Δ1 Ω2 − 2Bi ν Δ2 Ω1) + a_M p_st (s² + 2hs + 1)(β2 Δ1 + 2Bi ν β1 Δ2)      (26)

which we derived independently and found equal to the paper's (26). D is entire in s (Δ1, Δ2
are power series in s/ω̃), real on the real axis, so its roots come in conjugate pairs and
are counted by the argument principle. Its Taylor series is (27); the paper prints
c_0 = Bi p_st (β2 + ν β1), but the expansion of (26) gives c_0 = Bi (β2 + ν β1) (the p_st is
already in b_0 = a_M p_st c_0): :func:`series_coefficients` uses the general recursion with
d_{−1} = d_{−2} = 0, which reproduces b_0, b_1, d_0, d_1 as printed apart from that p_st.

The stick state of the paper's third case, ω_st ≈ ε0 m0 / (2F0), is a root of (25) with the
regularised law (23) inside |ω| < ε0.

The linearised finite-volume DAE (:func:`dae_eigenvalues`) is the pencil (∂F/∂y, ∂F/∂ẏ) of
:class:`~shaftpad.fv.dae.ShaftPadDAE` at the same state: an exact equilibrium of the discrete
equations for every mesh (uniform θ has zero discrete flux and Σ V_i = 1/2 exactly).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
import scipy.special as sc

from shaftpad.fv.dae import PHI1, PHI2, UZ, ShaftPadDAE, W
from shaftpad.model.friction import RegularizedFriction
from shaftpad.model.modes import Mode
from shaftpad.model.parameters import ParameterError, Parameters

__all__ = [
    "Box",
    "StabilityReport",
    "StationaryState",
    "analyse",
    "characteristic",
    "characteristic_series",
    "classify",
    "count_roots",
    "dae_eigenvalues",
    "find_roots",
    "parse_box",
    "series_coefficients",
    "stationary_dae_state",
    "stationary_states",
    "unstable_count",
]

#: the default search rectangle (re_min, re_max, im_max) of ``shaftpad stability``
DEFAULT_BOX = (-0.5, 1.0, 2.0)
#: time at which the DAE is linearised: exp(−δ τ²) underflows to 0, so h_M = 1, h_T = 2
T_STATIONARY = 1.0e3
#: order of the truncated series (27) used for the cross-check
SERIES_ORDER = 60
#: largest |Δ log D| between neighbouring samples on a contour (argument principle)
_MAX_LOG_STEP = 0.25
_MAX_CONTOUR_POINTS = 400_000
_MAX_DEPTH = 40
_NEWTON_STEPS = 60


class ContourError(ArithmeticError):
    """D(s) vanishes on (or too close to) a counting contour; move the rectangle."""


@dataclass(frozen=True)
class Box:
    """The rectangle re_min ≤ Re s ≤ re_max, |Im s| ≤ im_max (symmetric: real roots inside)."""

    re_min: float
    re_max: float
    im_max: float

    def __post_init__(self) -> None:
        vals = (self.re_min, self.re_max, self.im_max)
        if not all(math.isfinite(v) for v in vals):
            raise ParameterError(f"--box {vals} must be finite numbers")
        if not self.re_min < self.re_max:
            raise ParameterError(
                f"--box RE_MIN = {self.re_min!r} must be < RE_MAX = {self.re_max!r}")
        if not self.im_max > 0.0:
            raise ParameterError(f"--box IM_MAX = {self.im_max!r} is out of range: must be > 0")

    @property
    def corners(self) -> tuple[complex, complex, complex, complex]:
        """Counter-clockwise corners (lower-left first)."""
        a, b, c = self.re_min, self.re_max, self.im_max
        return complex(a, -c), complex(b, -c), complex(b, c), complex(a, c)


def parse_box(text: str) -> Box:
    """``"RE_MIN,RE_MAX,IM_MAX"`` → :class:`Box` (ParameterError naming ``--box``)."""
    parts = text.split(",")
    try:
        values = [float(x) for x in parts]
    except ValueError:
        values = []
    if len(values) != 3:
        raise ParameterError(f"--box expects RE_MIN,RE_MAX,IM_MAX (three numbers), got {text!r}")
    return Box(*values)


# --- stationary states (24)-(25) ---------------------------------------------------------


@dataclass(frozen=True)
class StationaryState:
    """One solution of (25) and the quantities (24) that go with it.

    ``kind`` is ``"slip"`` (ω > ε0, the branch F0 − αω + βω³ of (22)) or ``"stick"``
    (0 ≤ ω ≤ ε0, the regularised law (23): the stick state ω ≈ ε0 m0 / (2F0)).
    ``slope`` is β2 = F′(ω_st), ``beta1`` is β1 = F(ω_st)/ω_st (F′(0) at ω = 0).
    """

    omega: float
    p: float
    theta: float
    phi2: float
    friction_force: float
    nu: float
    slope: float
    beta1: float
    kind: str


def _real_roots_in(coeffs: np.ndarray, lo: float, hi: float,
                   f: Callable[[float], float]) -> list[float]:
    """Real roots in [lo, hi] of the polynomial ``coeffs`` (highest first), polished by Newton."""
    coeffs = np.trim_zeros(np.asarray(coeffs, dtype=float), "f")
    if coeffs.size <= 1:
        return []
    dcoeffs = np.polyder(coeffs)
    out = []
    scale = max(1.0, hi)
    for z in np.roots(coeffs):
        if abs(z.imag) > 1e-7 * max(1.0, abs(z)):
            continue
        x = z.real
        for _ in range(8):
            d = np.polyval(dcoeffs, x)
            if d == 0.0:
                break
            x -= np.polyval(coeffs, x) / d
        if lo - 1e-12 * scale <= x <= hi + 1e-12 * scale and abs(f(x)) < 1e-9:
            out.append(min(max(x, lo), hi))
    return sorted(set(out))


def stationary_states(params: Parameters) -> list[StationaryState]:
    """All solutions ω_st ≥ 0 of (25), with p_st, θ_st, φ_st, ν of (24), sorted by ω.

    (25) times 1 + cω (c = γ m0 / 2Bi > 0) is a polynomial equation on each piece of the
    law: the quartic (F0 − αω + βω³)(1 + cω) = m0 on ω > ε0 and, with (23), the quartic
    (F0(2 − ω/ε0)ω/ε0 − αω + βω³)(1 + cω) = m0 on [0, ε0]. Their real roots in range are
    all the states: none can be missed (no grid search is needed).

    Raises ParameterError for m0 < 0 (by the symmetry F(−y) = −F(y) the states are then
    the mirror images ω → −ω of those for −m0).
    """
    pr = params
    if pr.m0 < 0.0:
        raise ParameterError(
            f"parameter 'm0' = {pr.m0!r} is out of range for the stationary analysis: must be "
            ">= 0 (for m0 < 0 the states are the mirror images ω → −ω of those for −m0)")
    c = pr.gamma * pr.m0 / (2.0 * pr.Bi)
    e = pr.eps0
    lin = np.array([c, 1.0])

    law = RegularizedFriction(pr)  # equal to the forward slip branch of (22) for ω > ε0

    def residual(x: float) -> float:
        return float(law.coefficient(x) * (1.0 + c * x) - pr.m0)

    slip_poly = np.polysub(np.polymul([pr.beta, 0.0, -pr.alpha, pr.F0], lin), [pr.m0])
    stick_poly = np.polysub(
        np.polymul([pr.beta, -pr.F0 / e**2, 2.0 * pr.F0 / e - pr.alpha, 0.0], lin), [pr.m0])
    states = []
    for x in _real_roots_in(stick_poly, 0.0, e, residual):
        states.append(_state(x, "stick", pr))
    for x in _real_roots_in(slip_poly, e, math.inf, residual):
        if x > e:
            states.append(_state(x, "slip", pr))
    return states


def _state(omega: float, kind: str, pr: Parameters) -> StationaryState:
    law = RegularizedFriction(pr)  # on the forward slip branch of (22) for ω > ε0
    F, slope = float(law.coefficient(omega)), float(law.slope(omega))
    beta1 = F / omega if omega > 0.0 else slope
    nu = pr.gamma * omega * F / (2.0 * pr.Bi)
    p = 1.0 / (1.0 - nu)
    return StationaryState(omega=float(omega), p=float(p), theta=float(2.0 * p),
                           phi2=pr.epsilon * pr.m0, friction_force=pr.m0, nu=float(nu),
                           slope=slope, beta1=float(beta1), kind=kind)


def classify(states: Sequence[StationaryState]) -> int:
    """The paper's case (Section 3, after (25)) of a set of stationary states.

    1: one sliding state with F′ > 0; 2: three (or more) states (the stick state or a slow
    sliding state, one with F′ < 0, one faster); 3: only the stick state; 4: one sliding
    state with F′ < 0. Counting the stick state, the number of states is odd (generic).
    """
    if not states:
        raise ValueError("no stationary state: cannot classify")
    if len(states) >= 2:
        return 2
    (s,) = states
    if s.kind == "stick":
        return 3
    return 1 if s.slope > 0.0 else 4


# --- the characteristic function (26) and its series (27) -------------------------------


def _bessel_terms(s: np.ndarray, omega_tilde: float, derivative: bool):
    """Δ1, Δ2 (and d/ds) at s, all times exp(−|Re q|), q = √(s/ω̃) (a positive factor)."""
    x = s / omega_tilde
    q = np.sqrt(x)
    small = np.abs(q) < 1e-4
    qs = np.where(small, 1.0, q)
    i0 = sc.ive(0, q)
    d2 = np.where(small, (0.5 + x / 16.0) * np.exp(-np.abs(q.real)), sc.ive(1, qs) / qs)
    if not derivative:
        return x, i0, d2, None
    d2p = np.where(small, (0.125 + x / 96.0) * np.exp(-np.abs(q.real)),
                   sc.ive(2, qs) / qs**2) / (2.0 * omega_tilde)
    return x, i0, d2, d2p


def characteristic(s: complex | np.ndarray, state: StationaryState, params: Parameters,
                   derivative: bool = False):
    """D(s) of (26) times exp(−|Re √(s/ω̃)|) (same zeros, same argument; no overflow).

    With ``derivative=True`` returns (D, D′) with the same factor, so D/D′ is exact.
    """
    pr, st = params, state
    s = np.asarray(s, dtype=complex)
    x, i0, d2, d2p = _bessel_terms(s, pr.omega_tilde, derivative)
    d1 = x * d2 + pr.Bi * i0
    b1, b2, p = st.beta1, st.slope, st.p
    two_bi_nu = 2.0 * pr.Bi * st.nu
    Q = s * s + 2.0 * pr.h * s + 1.0
    omega1 = s * s + (2.0 * pr.h - p * pr.epsilon * b1) * s + 1.0
    omega2 = s * s + (2.0 * pr.h + p * pr.epsilon * b2) * s + 1.0
    D = s * (d1 * omega2 - two_bi_nu * d2 * omega1) + pr.a_M * p * Q * (
        b2 * d1 + two_bi_nu * b1 * d2)
    if not derivative:
        return D
    d1p = d2 / pr.omega_tilde + x * d2p + pr.Bi * d2 / (2.0 * pr.omega_tilde)
    heat = d1 - two_bi_nu * d2
    heatp = d1p - two_bi_nu * d2p
    fric = b2 * d1 + two_bi_nu * b1 * d2
    fricp = b2 * d1p + two_bi_nu * b1 * d2p
    mech = pr.a_M * Q + pr.epsilon * s * s
    mechp = pr.a_M * (2.0 * s + 2.0 * pr.h) + 2.0 * pr.epsilon * s
    Qp = 2.0 * s + 2.0 * pr.h
    Dp = (Q + s * Qp) * heat + s * Q * heatp + p * (mechp * fric + mech * fricp)
    return D, Dp


def series_coefficients(state: StationaryState, params: Parameters,
                        order: int = SERIES_ORDER) -> np.ndarray:
    """b_0 … b_order of the series (27): D(s) = Σ b_m (s/ω̃)^m (unscaled D of (26)).

    d_m^(1) = (Bi + 2m) / (2^{2m} (m!)²), d_m^(2) = 1 / (2^{2m+1} m! (m+1)!); then
    c_m, d_m, b_m by the recursion printed under (27), with negative indices zero.
    """
    pr, st = params, state
    w, h, eps, p = pr.omega_tilde, pr.h, pr.epsilon, st.p
    b1, b2, tbn = st.beta1, st.slope, 2.0 * pr.Bi * st.nu
    m = np.arange(order + 1)
    lg = sc.gammaln(m + 1.0)
    d_1 = (pr.Bi + 2.0 * m) * np.exp(-2.0 * m * math.log(2.0) - 2.0 * lg)
    d_2 = np.exp(-(2.0 * m + 1.0) * math.log(2.0) - lg - sc.gammaln(m + 2.0))

    def at(a: np.ndarray, k: int) -> float:
        return float(a[k]) if k >= 0 else 0.0

    e = d_1 - tbn * d_2        # the heat combination d^(1) − 2Biν d^(2)
    f = b2 * d_1 + tbn * b1 * d_2  # the friction combination β2 d^(1) + 2Biν β1 d^(2)
    c = np.array([at(f, k) + 2 * h * w * at(f, k - 1) + w * w * at(f, k - 2) for k in m])
    d = np.array([at(e, k) + w * eps * p * at(f, k - 1) + w * w * at(e, k - 2)
                  + 2 * h * w * at(e, k - 1) for k in m])
    b = pr.a_M * p * c
    b[1:] += w * d[:-1]
    return b


def characteristic_series(s: complex | np.ndarray, state: StationaryState, params: Parameters,
                          order: int = SERIES_ORDER) -> np.ndarray:
    """The truncated series (27) Σ_{m ≤ order} b_m (s/ω̃)^m (not scaled)."""
    b = series_coefficients(state, params, order)
    return np.polyval(b[::-1], np.asarray(s, dtype=complex) / params.omega_tilde)


def _unscale(s: np.ndarray, omega_tilde: float) -> np.ndarray:
    """exp(|Re √(s/ω̃)|): the factor that turns :func:`characteristic` into D itself."""
    return np.exp(np.abs(np.sqrt(np.asarray(s, dtype=complex) / omega_tilde).real))


# --- argument principle and root location ------------------------------------------------


def _edge_log_change(f: Callable[[np.ndarray], np.ndarray], a: complex, b: complex,
                     omega_tilde: float) -> float:
    """Change of arg f along the segment a → b, sampled until |Δ log f| ≤ _MAX_LOG_STEP.

    The first samples are dense enough not to alias the oscillation of the Bessel terms:
    along a segment of length L, q = √(s/ω̃) moves by at most √(L/ω̃), so e^{±q} turns by
    at most that many radians; 8 samples per radian, plus 32.
    """
    n0 = 33 + int(8.0 * math.sqrt(abs(b - a) / omega_tilde))
    t = np.linspace(0.0, 1.0, n0)
    v = f(a + (b - a) * t)
    while True:
        if not np.all(np.isfinite(v)) or np.any(v == 0):
            raise ContourError(f"D(s) is zero or not finite on the edge {a} → {b}")
        step = np.log(v[1:] / v[:-1])
        bad = np.abs(step) > _MAX_LOG_STEP
        if not bad.any():
            return float(step.imag.sum())
        if t.size > _MAX_CONTOUR_POINTS:
            raise ContourError(f"D(s) has a zero on or very near the edge {a} → {b}")
        tm = 0.5 * (t[:-1][bad] + t[1:][bad])
        vm = f(a + (b - a) * tm)
        t = np.concatenate([t, tm])
        v = np.concatenate([v, vm])
        order = np.argsort(t)
        t, v = t[order], v[order]


def winding_number(f: Callable[[np.ndarray], np.ndarray], corners: Sequence[complex],
                   omega_tilde: float = 1.0) -> int:
    """(1/2π) Δ arg f around the closed polygon ``corners`` (counter-clockwise): the number
    of zeros of an entire f inside (argument principle). ``omega_tilde`` sets the initial
    sampling of the Bessel terms of (26) (see :func:`_edge_log_change`)."""
    total = sum(_edge_log_change(f, corners[k], corners[(k + 1) % len(corners)], omega_tilde)
                for k in range(len(corners)))
    n = total / (2.0 * math.pi)
    if abs(n - round(n)) > 1e-3:
        raise ContourError(f"winding number {n:.4f} is not an integer")
    return int(round(n))


def _rect(x0: float, x1: float, y0: float, y1: float) -> list[complex]:
    return [complex(x0, y0), complex(x1, y0), complex(x1, y1), complex(x0, y1)]


def count_roots(state: StationaryState, params: Parameters, box: Box) -> int:
    """Number of roots of (26) in ``box`` (with multiplicity), by the argument principle."""
    return winding_number(lambda s: characteristic(s, state, params), box.corners,
                          params.omega_tilde)


def _newton(state: StationaryState, params: Parameters, s0: complex) -> complex | None:
    s = complex(s0)
    for _ in range(_NEWTON_STEPS):
        D, Dp = characteristic(s, state, params, derivative=True)
        if Dp == 0 or not np.isfinite(Dp):
            return None
        ds = complex(D / Dp)
        s -= ds
        if abs(ds) <= 1e-14 * max(1.0, abs(s)):
            return s
    return None


def _locate(state, params, rect, n, depth, shift) -> list[complex]:
    """Roots in rect = (x0, x1, y0, y1) known to hold n of them: Newton or bisection."""
    x0, x1, y0, y1 = rect
    if n == 0:
        return []
    if n == 1:
        s = _newton(state, params, complex(0.5 * (x0 + x1), 0.5 * (y0 + y1)))
        tol = 1e-9 * max(1.0, abs(x1 - x0), abs(y1 - y0))
        if s is not None and x0 - tol <= s.real <= x1 + tol and y0 - tol <= s.imag <= y1 + tol:
            return [s]
    size = max(x1 - x0, y1 - y0)
    if depth >= _MAX_DEPTH or size < 1e-10 * max(1.0, abs(x0), abs(y0)):
        s = _newton(state, params, complex(0.5 * (x0 + x1), 0.5 * (y0 + y1)))
        centre = complex(0.5 * (x0 + x1), 0.5 * (y0 + y1))
        return [s if s is not None else centre] * n  # a multiple root
    f = lambda s: characteristic(s, state, params)  # noqa: E731
    for attempt in range(6):
        frac = 0.5 + shift * (attempt + 1) * (-1) ** attempt
        if x1 - x0 >= y1 - y0:
            cut = x0 + frac * (x1 - x0)
            halves = [(x0, cut, y0, y1), (cut, x1, y0, y1)]
        else:
            cut = y0 + frac * (y1 - y0)
            halves = [(x0, x1, y0, cut), (x0, x1, cut, y1)]
        try:
            counts = [winding_number(f, _rect(*r), params.omega_tilde) for r in halves]
        except ContourError:
            continue
        if sum(counts) == n:
            break
    else:
        raise ContourError(f"cannot split the rectangle {rect} without a root on the cut")
    roots = []
    for r, k in zip(halves, counts, strict=True):
        roots += _locate(state, params, r, k, depth + 1, shift)
    return roots


def find_roots(state: StationaryState, params: Parameters, box: Box,
               count: int | None = None) -> np.ndarray:
    """All roots of (26) in ``box``, sorted by decreasing real part (then decreasing Im).

    The argument principle counts them (``count``, or :func:`count_roots`); the box is
    bisected (cuts moved off-centre when a root lies on them) until each part holds one
    root, which Newton's method refines from the part's centre. The number of roots
    returned equals the count (ContourError otherwise).
    """
    n = count_roots(state, params, box) if count is None else count
    rect = (box.re_min, box.re_max, -box.im_max, box.im_max)
    roots = np.array(_locate(state, params, rect, n, 0, 0.0371), dtype=complex)
    if roots.size != n:
        raise ContourError(f"found {roots.size} roots, the argument principle counts {n}")
    return _conjugate_sorted(roots)


def _conjugate_sorted(roots: np.ndarray) -> np.ndarray:
    """Make conjugate pairs exact (D is real on the real axis) and sort by decreasing
    real part, the root with Im > 0 of a pair first."""
    tiny = 1e-12 * np.maximum(1.0, np.abs(roots))
    real = roots[np.abs(roots.imag) < tiny].real + 0j
    upper = roots[roots.imag >= tiny]
    lower = roots[roots.imag <= -tiny]
    if lower.size != upper.size or not np.allclose(np.sort_complex(np.conj(lower)),
                                                   np.sort_complex(upper), rtol=1e-8,
                                                   atol=1e-10):
        raise ContourError("the roots found are not closed under conjugation")
    key = np.concatenate([real, upper])
    order = np.argsort(-key.real, kind="stable")
    out = []
    for z in key[order]:
        out += [z] if z.imag == 0 else [z, np.conj(z)]
    return np.array(out, dtype=complex)


def right_half_plane_radius(state: StationaryState, params: Parameters) -> float:
    """A radius R beyond which (26) has no root with Re s ≥ 0 (heuristic bound, see below).

    For |s| → ∞ with Re s ≥ 0, Δ2/Δ1 → ω̃/s, and D/Δ1 tends to the cubic
    s³ + (2h + p β2 (a_M + ε) − 2Biν ω̃) s² + (1 + 2h a_M p β2 + 2Biν β1 p ε ω̃) s + a_M p β2
    plus lower-order terms; R is twice the Cauchy bound of that cubic with every term
    taken in absolute value, and at least 8.
    """
    pr, st = params, state
    tbn = 2.0 * pr.Bi * abs(st.nu)
    a2 = 2 * pr.h + st.p * abs(st.slope) * (pr.a_M + pr.epsilon) + tbn * (1 + pr.omega_tilde)
    a1 = 1 + 2 * pr.h * pr.a_M * st.p * abs(st.slope) + tbn * abs(st.beta1) * st.p * (
        pr.epsilon * pr.omega_tilde + 1.0)
    a0 = pr.a_M * st.p * abs(st.slope) + tbn * abs(st.beta1) * st.p * pr.a_M
    return max(8.0, 2.0 * (1.0 + max(a2, a1, a0)))


def unstable_count(state: StationaryState, params: Parameters) -> int:
    """Number of roots of (26) with Re s > 0: the argument principle on [0, R] × [−R, R]."""
    R = right_half_plane_radius(state, params)
    return winding_number(lambda s: characteristic(s, state, params), _rect(0.0, R, -R, R),
                          params.omega_tilde)


# --- the linearised finite-volume DAE ----------------------------------------------------


def stationary_dae_state(params: Parameters, state: StationaryState,
                         n_cells: int | None = None) -> tuple[ShaftPadDAE, np.ndarray, np.ndarray]:
    """The DAE of ``params`` (k_z = 0) and the state y, ẏ of ``state`` at τ = T_STATIONARY.

    The state: φ1 = 0 (it enters no equation), φ2 = ε m0, ω2 = 0, w = ω_st, u_z = 0,
    θ_i = θ_s = θ_st, p = p_st, λ = m0, in the mode ``SLIP_FORWARD`` (the friction branch +1
    of (22), or the smooth law (23) for the stick state, which is then linearised with
    ``friction = "regularized"``). At τ = 10³ the forcing is saturated (h_M = 1, h_T = 2
    to the last bit), and this y is an exact equilibrium of the discrete equations: the
    uniform θ has zero interior fluxes, the surface flux γ λ w − Bi (θ_st − 2) vanishes,
    Σ V_i θ_st = θ_st / 2 = p_st exactly; only φ̇1 = ω_st is non-zero in ẏ.
    """
    changes = {"k_z": 0.0}
    if n_cells is not None:
        changes["n_cells"] = n_cells
    if state.kind == "stick":
        changes["friction"] = "regularized"
    pr = params.replace(**changes)
    dae = ShaftPadDAE(pr)
    lay = dae.layout
    y = np.zeros(lay.size)
    y[PHI2] = state.phi2
    y[W] = state.omega
    y[lay.theta] = state.theta
    y[lay.theta_s] = state.theta
    y[lay.p] = state.p
    y[lay.lam] = state.friction_force
    dae.mode = Mode.SLIP_FORWARD
    yp = np.zeros_like(y)
    yp[PHI1] = state.omega
    return dae, y, yp


def dae_eigenvalues(params: Parameters, state: StationaryState, n_cells: int | None = None,
                    vectors: bool = False):
    """Finite generalised eigenvalues s of the pencil: (∂F/∂y + s ∂F/∂ẏ) v = 0.

    ∂F/∂y = J(cj = 0) and ∂F/∂ẏ = J(cj = 1) − J(cj = 0) from
    :meth:`ShaftPadDAE.jacobian_matrix` (the solver's own Jacobian). The rows and columns
    of φ1 and u_z are removed: φ1 enters no other equation and, with k_z = 0, u̇_z = 0, so
    each contributes a 1 × 1 diagonal block s = 0 (rigid rotation, constant wear) that is
    not a root of (26). The three algebraic unknowns give infinite eigenvalues, dropped.
    Returns the eigenvalues sorted by decreasing real part (and the eigenvectors in the
    full layout, with zeros for φ1 and u_z, when ``vectors``).
    """
    dae, y, _ = stationary_dae_state(params, state, n_cells)
    J0 = dae.jacobian_matrix(T_STATIONARY, y, 0.0).toarray()
    M = dae.jacobian_matrix(T_STATIONARY, y, 1.0).toarray() - J0
    keep = np.array([k for k in range(y.size) if k not in (PHI1, UZ)])
    A, B = J0[np.ix_(keep, keep)], -M[np.ix_(keep, keep)]
    if vectors:
        (alpha, beta), V = sla.eig(A, B, homogeneous_eigvals=True)
    else:
        alpha, beta = sla.eigvals(A, B, homogeneous_eigvals=True)
    finite = np.abs(beta) > 1e-12 * np.abs(alpha)
    s = alpha[finite] / beta[finite]
    order = np.lexsort((-s.imag, -s.real))
    if not vectors:
        return s[order]
    full = np.zeros((y.size, order.size), dtype=complex)
    full[keep] = V[:, finite][:, order]
    return s[order], full


def nearest(values: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """For each target, the element of ``values`` closest to it."""
    values = np.asarray(values)
    return np.array([values[np.argmin(np.abs(values - t))] for t in np.atleast_1d(targets)])


# --- the whole analysis --------------------------------------------------------------------


@dataclass
class StateReport:
    """One stationary state with its roots in the box and its stability."""

    state: StationaryState
    roots: np.ndarray
    n_unstable: int
    series_error: float

    @property
    def stable(self) -> bool:
        return self.n_unstable == 0


@dataclass
class StabilityReport:
    """All stationary states of a parameter set, the case, and the roots of (26)."""

    case: int
    box: Box
    states: list[StateReport] = field(default_factory=list)

    def as_json(self) -> dict:
        """The ``--json`` object: roots with Im ≥ 0, by decreasing real part."""
        out = []
        for r in self.states:
            roots = [[float(z.real), float(z.imag)] for z in r.roots if z.imag >= 0.0]
            out.append({"omega": r.state.omega, "p": r.state.p, "theta": r.state.theta,
                        "phi2": r.state.phi2, "stable": r.stable, "roots": roots})
        return {"case": self.case, "stationary": out}


def series_check(state: StationaryState, params: Parameters, roots: np.ndarray,
                 order: int = SERIES_ORDER) -> float:
    """Largest |Δs| between the roots of (26) and those of the series (27) truncated at
    ``order``, each refined by Newton on the polynomial from the (26) root."""
    b = series_coefficients(state, params, order)
    poly, dpoly = b[::-1], np.polyder(b[::-1])
    worst = 0.0
    for z in roots:
        x = z / params.omega_tilde
        for _ in range(30):
            dx = np.polyval(poly, x) / np.polyval(dpoly, x)
            x -= dx
            if abs(dx) < 1e-15 * max(1.0, abs(x)):
                break
        worst = max(worst, abs(x * params.omega_tilde - z))
    return float(worst)


def analyse(params: Parameters, box: Box | None = None) -> StabilityReport:
    """Stationary states, case, roots of (26) in ``box`` and stability of every state."""
    box = Box(*DEFAULT_BOX) if box is None else box
    states = stationary_states(params)
    report = StabilityReport(case=classify(states), box=box)
    for st in states:
        roots = find_roots(st, params, box)
        report.states.append(StateReport(state=st, roots=roots,
                                         n_unstable=unstable_count(st, params),
                                         series_error=series_check(st, params, roots)))
    return report


def perturbed_run(params: Parameters, state: StationaryState, times: np.ndarray,
                  amplitude: float = 1e-5, mode: int = 0) -> np.ndarray:
    """Integrate the nonlinear FV DAE (k_z = 0, slip mode, no switching) from ``state``
    plus ``amplitude`` times the real part of the eigenvector of eigenvalue number ``mode``
    of :func:`dae_eigenvalues` (scaled so its largest differential component is 1).

    The algebraic unknowns are made consistent by :meth:`ShaftPadDAE.consistent`; IDA
    (scikit-sundae) runs with the solver's own residual and analytic Jacobian from
    τ = T_STATIONARY + times[0]. Returns y at ``times`` (shape (len(times), size)); raises
    RuntimeError if IDA fails or the slip velocity changes sign (the run left slip).
    """
    from sksundae.ida import IDA  # noqa: PLC0415  (only needed for this check)

    dae, y_st, _ = stationary_dae_state(params, state)
    pr = dae.params
    _, V = dae_eigenvalues(params, state, vectors=True)
    v = V[:, mode].real
    diff = np.ones(y_st.size, dtype=bool)
    diff[dae.layout.algebraic] = False
    v = v / np.max(np.abs(v[diff]))
    t0 = T_STATIONARY + float(times[0])
    y0, yp0 = dae.consistent(t0, y_st + amplitude * v, Mode.SLIP_FORWARD)
    solver = IDA(dae.residual, rtol=min(pr.rtol, 1e-9), atol=min(pr.atol, 1e-12),
                 algebraic_idx=dae.layout.algebraic, calc_initcond=None, linsolver="dense",
                 jacfn=dae.jacobian_dense, max_num_steps=100_000)
    res = solver.solve(T_STATIONARY + np.asarray(times, dtype=float), y0, yp0)
    if not res.success:
        raise RuntimeError(f"IDA failed from the stationary state: {res.message}")
    if np.any(res.y[:, W] <= 0.0):
        raise RuntimeError("the slip velocity reached zero: the run left the slip mode")
    return np.asarray(res.y)
