"""The characteristic function (26) of a stationary state, its series (27), and its roots.

Linearising about a stationary state (:mod:`shaftpad.analysis.stability.stationary`) with
perturbations ∝ e^{sτ} (Θ = A I0(√(s/ω̃) r) in the shaft, ∫Θ r dr = A Δ2, the Robin
condition gives A Δ1) leads to

    D(s) = s (Δ1 Ω2 − 2Bi ν Δ2 Ω1) + a_M p_st (s² + 2hs + 1)(β2 Δ1 + 2Bi ν β1 Δ2)      (26)

which we derived independently and found equal to the paper's (26). D is entire in s (Δ1, Δ2
are power series in s/ω̃), real on the real axis, so its roots come in conjugate pairs and
are counted by the argument principle (:mod:`shaftpad.analysis.stability.rootfinding`). Its Taylor
series is (27); the paper prints c_0 = Bi p_st (β2 + ν β1), but the expansion of (26) gives
c_0 = Bi (β2 + ν β1) (the p_st is already in b_0 = a_M p_st c_0): :func:`series_coefficients`
uses the general recursion with d_{−1} = d_{−2} = 0, which reproduces b_0, b_1, d_0, d_1 as
printed apart from that p_st.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.special as sc

from shaftpad.analysis.stability.rootfinding import (
    ContourError,
    conjugate_sorted,
    locate_roots,
    rectangle,
    winding_number,
)
from shaftpad.analysis.stability.stationary import StationaryState
from shaftpad.model.parameters import ParameterError, Parameters

__all__ = [
    "BOX_LIMIT",
    "Box",
    "characteristic",
    "characteristic_series",
    "count_roots",
    "find_roots",
    "right_half_plane_radius",
    "series_check",
    "series_coefficients",
    "unstable_count",
]

#: order of the truncated series (27) used for the cross-check
SERIES_ORDER = 60
#: largest |bound| of a search box: the roots of (26) near the negative real axis number
#: about √(|s|/ω̃)/π, and a box of 1e4 already holds a hundred of them
BOX_LIMIT = 1.0e4
#: largest radius R of the right-half-plane contour: beyond it the edge sampling of the
#: argument principle (8 points per radian of √(s/ω̃)) no longer resolves D reliably
RADIUS_LIMIT = 2.0e7


@dataclass(frozen=True)
class Box:
    """The rectangle re_min ≤ Re s ≤ re_max, |Im s| ≤ im_max (symmetric: real roots inside)."""

    re_min: float
    re_max: float
    im_max: float

    def __post_init__(self) -> None:
        vals = (self.re_min, self.re_max, self.im_max)
        if not all(math.isfinite(v) and abs(v) <= BOX_LIMIT for v in vals):
            raise ParameterError(
                f"--box {','.join(f'{v:g}' for v in vals)} is out of range: each bound must "
                f"be a number in [-{BOX_LIMIT:g}, {BOX_LIMIT:g}]")
        if not self.re_min < self.re_max:
            raise ParameterError(
                f"--box RE_MIN = {self.re_min!r} must be < RE_MAX = {self.re_max!r}")
        if not self.im_max > 0.0:
            raise ParameterError(f"--box IM_MAX = {self.im_max!r} is out of range: must be > 0")

    @property
    def corners(self) -> list[complex]:
        """Counter-clockwise corners (lower-left first)."""
        return rectangle(self.re_min, self.re_max, -self.im_max, self.im_max)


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
                   derivative: bool = False) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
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


# --- roots of (26) ------------------------------------------------------------------------


def count_roots(state: StationaryState, params: Parameters, box: Box) -> int:
    """Number of roots of (26) in ``box`` (with multiplicity), by the argument principle."""
    return winding_number(lambda s: characteristic(s, state, params), box.corners,
                          params.omega_tilde, real_on_real_axis=True)


def find_roots(state: StationaryState, params: Parameters, box: Box,
               count: int | None = None) -> np.ndarray:
    """All roots of (26) in ``box``, sorted by decreasing real part (then decreasing Im).

    The argument principle counts them (``count``, or :func:`count_roots`); bisection and
    Newton's method locate them (:func:`~shaftpad.analysis.stability.rootfinding.locate_roots`). The
    number of roots returned equals the count (ContourError otherwise).
    """
    n = count_roots(state, params, box) if count is None else count
    roots = locate_roots(lambda s: characteristic(s, state, params),
                         lambda s: characteristic(s, state, params, derivative=True),
                         (box.re_min, box.re_max, -box.im_max, box.im_max), n,
                         params.omega_tilde)
    return conjugate_sorted(roots)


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
    """Number of roots of (26) with Re s > 0: the argument principle on [0, R] × [−R, R].

    ContourError naming the state when R exceeds :data:`RADIUS_LIMIT` (the count would not
    be reliable) or the contour cannot be sampled.
    """
    R = right_half_plane_radius(state, params)
    what = (f"cannot count the roots of (26) with Re s > 0 of the {state.kind} state "
            f"ω = {state.omega:.4g} (p_st = {state.p:.4g}) on [0, R] × [−R, R], R = {R:.3g}")
    if R > RADIUS_LIMIT:
        raise ContourError(f"{what}: R is beyond the {RADIUS_LIMIT:g} the contour sampling "
                           "resolves")
    try:
        # D is real on the real axis (real coefficients, real Bessel terms there)
        return winding_number(lambda s: characteristic(s, state, params),
                              rectangle(0.0, R, -R, R), params.omega_tilde,
                              real_on_real_axis=True)
    except ContourError as exc:
        raise ContourError(f"{what}: {exc}") from None
