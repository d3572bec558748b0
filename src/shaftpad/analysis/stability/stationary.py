"""Stationary sliding states (24)–(25) and the paper's four cases (Section 3).

With no wear (k_z = 0) and the forcing saturated (h_M = 1, h_T = 2), the shaft turns at a
constant slip speed ω_st, the pad is at rest, and all time derivatives vanish:

* pad (15) at rest: φ2 = ε λ; shaft (16): λ = m0; so φ_st = ε m0;
* heat (9), (11): θ uniform, Bi (θ_st − 2) = γ λ ω_st, so θ_st = 2 + γ m0 ω_st / Bi;
* pressure p = ∫₀¹ θ r dr = θ_st / 2, and λ = F(ω_st) p, which gives (25)
  F(ω) = m0 / (1 + γ m0 ω / (2Bi)) and (24) p_st = 1 / (1 − ν), ν = γ ω_st F(ω_st) / (2Bi).

The stick state of the paper's third case, ω_st ≈ ε0 m0 / (2F0), is a root of (25) with the
regularised law (23) inside |ω| < ε0.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from shaftpad.model.friction import RegularizedFriction
from shaftpad.model.parameters import ParameterError, Parameters

__all__ = ["C_MAX", "NO_STATE", "StationaryState", "classify", "stationary_states"]

#: largest c = γ m0 / (2Bi) of (25): the states are roots of polynomials whose coefficients
#: scale with c, and beyond 1e15 the stick root (of order √(ε0 m0 / (F0 c))) is lost in
#: their round-off
C_MAX = 1.0e15
#: the "case" of a parameter set without any stationary state (friction cannot balance m0)
NO_STATE = 0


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


def _check_range(pr: Parameters) -> float:
    """c = γ m0 / (2Bi) of (25), after the checks that make the states isolated and findable."""
    if pr.m0 < 0.0:
        raise ParameterError(
            f"parameter 'm0' = {pr.m0!r} is out of range for the stationary analysis: must be "
            ">= 0 (for m0 < 0 the states are the mirror images ω → −ω of those for −m0)")
    c = pr.gamma * pr.m0 / (2.0 * pr.Bi)
    if c > C_MAX:
        raise ParameterError(
            f"parameter 'gamma' = {pr.gamma!r} is out of range for the stationary analysis: "
            f"gamma m0 / (2 Bi) = {c:.3g} must be <= {C_MAX:g}, i.e. gamma <= "
            f"{2.0 * pr.Bi * C_MAX / pr.m0:.3g} at m0 = {pr.m0:g}, Bi = {pr.Bi:g}")
    if pr.m0 == 0.0 and pr.F0 == 0.0 and pr.alpha == 0.0 and pr.beta == 0.0:
        raise ParameterError(
            "parameters 'F0' = 'alpha' = 'beta' = 0 with 'm0' = 0 are out of range for the "
            "stationary analysis: every slip speed is then stationary (give F0, alpha, beta "
            "or m0 a non-zero value)")
    return c


def stationary_states(params: Parameters) -> list[StationaryState]:
    """All solutions ω_st ≥ 0 of (25), with p_st, θ_st, φ_st, ν of (24), sorted by ω.

    (25) times 1 + cω (c = γ m0 / 2Bi > 0) is a polynomial equation on each piece of the
    law: the quartic (F0 − αω + βω³)(1 + cω) = m0 on ω > ε0 and, with (23), the quartic
    (F0(2 − ω/ε0)ω/ε0 − αω + βω³)(1 + cω) = m0 on [0, ε0]. Their real roots in range are
    all the states: none can be missed (no grid search is needed). An empty list is a
    result: the friction cannot balance m0 at any speed (e.g. F0 = α = β = 0).

    Raises ParameterError for m0 < 0 (by the symmetry F(−y) = −F(y) the states are then
    the mirror images ω → −ω of those for −m0), for c > :data:`C_MAX`, and when F ≡ m0 = 0
    (every speed is stationary).
    """
    pr = params
    c = _check_range(pr)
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
    :data:`NO_STATE` (0) when there is none: the shaft then accelerates without bound.
    """
    if not states:
        return NO_STATE
    if len(states) >= 2:
        return 2
    (s,) = states
    if s.kind == "stick":
        return 3
    return 1 if s.slope > 0.0 else 4
