"""The scalar formulas of the model, as plain functions of floats: one source for two routes.

The Python route calls them from :class:`~shaftpad.model.hybrid.HybridModel`, the friction
laws of :mod:`shaftpad.model.friction` and the forcing of :mod:`shaftpad.model.forcing`; the
compiled route (:mod:`shaftpad.fv.compiled.kernels`) compiles the same functions with
numba. So they use only float arithmetic and :mod:`math` (this module imports no numba),
take every parameter as an argument and return floats or tuples of floats. Where a
function also serves arrays of output rows it is plain arithmetic, which numpy broadcasts.

The mode codes are those of :class:`~shaftpad.model.modes.Mode` (flag values of the
output), as plain integers that numba freezes as constants.
"""

from __future__ import annotations

import math

from shaftpad.model.modes import Mode
from shaftpad.model.run import RUNAWAY_PRESSURE

__all__ = [
    "IDLE",
    "coefficient_regularized",
    "coefficient_set_valued",
    "is_archard",
    "moment_history",
    "pad_acceleration",
    "runaway_value",
    "sgn_regularized_scalar",
    "slip_acceleration",
    "slope_regularized",
    "slope_set_valued",
    "smooth_friction",
    "stick_force",
    "stick_moment",
    "switching_values",
    "wear_rate",
    "wear_speed",
]

SEPARATED, STICK, SLIP_FORWARD, SLIP_BACKWARD = (int(m) for m in Mode)

#: the value of a switching slot that the current mode does not use (never fires)
IDLE = 1.0


# --- forcing (Section 3) ---------------------------------------------------------------
def moment_history(tau, delta):
    """h_M(τ) = 1 − exp(−δ τ²) of a float τ (h_T = 2 h_M)."""
    return -math.expm1(-delta * tau * tau)


# --- rigid bodies (15)–(16) ------------------------------------------------------------
def pad_acceleration(phi2, omega2, lam, h, epsilon):
    """ω̇2 = ελ − 2hω2 − φ2: the pad, eq. (15)."""
    return epsilon * lam - 2.0 * h * omega2 - phi2


def slip_acceleration(hm, phi2, omega2, lam, a_M, m0, h, epsilon):
    """ẇ = a_M (m0 h_M − λ) − (ελ − 2hω2 − φ2): shaft (16) minus pad (15)."""
    return a_M * (m0 * hm - lam) - pad_acceleration(phi2, omega2, lam, h, epsilon)


def stick_moment(hm, phi2, omega2, a_M, m0, h):
    """a_M m0 h_M + 2hω2 + φ2: (a_M + ε) times the stick force."""
    return a_M * m0 * hm + 2.0 * h * omega2 + phi2


def stick_force(hm, phi2, omega2, a_M, m0, h, epsilon):
    """λ that keeps ẇ = 0 in stick, from (15)–(16): (a_M m0 h_M + 2hω2 + φ2) / (a_M + ε)."""
    return stick_moment(hm, phi2, omega2, a_M, m0, h) / (a_M + epsilon)


# --- friction law (22)–(23) ------------------------------------------------------------
def smooth_friction(w, alpha, beta):
    """−α w + β w³: the part of the law (22) smooth in w (floats or arrays)."""
    return -alpha * w + beta * w**3


def coefficient_set_valued(w, sign, F0, alpha, beta):
    """F(w) = F0 sign − α w + β w³ on the slip branch of direction ``sign``, eq. (22)."""
    return F0 * sign + smooth_friction(w, alpha, beta)


def slope_set_valued(w, alpha, beta):
    """dF/dw = −α + 3β w² of the law (22) on a slip branch."""
    return -alpha + 3.0 * beta * w**2


def sgn_regularized_scalar(w, eps0):
    """Sgn_ε0(w) of eq. (23): sign(w) for |w| > ε0, (2 − |w|/ε0) w/ε0 inside."""
    a = abs(w)
    return math.copysign(1.0, w) if a > eps0 else (2.0 - a / eps0) * w / eps0


def coefficient_regularized(w, F0, alpha, beta, eps0):
    """F(w) = F0 Sgn_ε0(w) − α w + β w³ of the regularised law (22)–(23)."""
    return F0 * sgn_regularized_scalar(w, eps0) + smooth_friction(w, alpha, beta)


def slope_regularized(w, F0, alpha, beta, eps0):
    """dF/dw of the regularised law: F0 dSgn_ε0/dw − α + 3β w² (w·w, as numpy squares)."""
    dsgn = 0.0 if abs(w) > eps0 else 2.0 / eps0 - 2.0 * abs(w) / eps0**2
    return F0 * dsgn - alpha + 3.0 * beta * (w * w)


# --- wear law (4), (18) ----------------------------------------------------------------
def is_archard(m, n, kappa):
    """Whether the wear law (4) is Archard's (18): m = n = 1 and κ = 0 (its cheap branch)."""
    return m == n == 1.0 and kappa == 0.0


def wear_speed(archard, w, p, theta_s, k_z, m, n, kappa):
    """(u̇_z, ∂u̇_z/∂w, ∂u̇_z/∂p, ∂u̇_z/∂θ_s) of u̇_z = k_z e^(κθ_s) |w|^m (p⁺)^n in slip
    (``archard``: m = n = 1, κ = 0, Archard's u̇_z = k_z |w| p of (18), with p itself)."""
    if archard:
        return k_z * abs(w) * p, k_z * math.copysign(1.0, w) * p, k_z * abs(w), 0.0
    c = k_z * math.exp(kappa * theta_s) if kappa else k_z
    aw, pp = abs(w), max(p, 0.0)
    speed = aw**m
    dspeed = math.copysign(m * aw ** (m - 1.0), w)
    if n == 1.0:
        load, dload = p, 1.0
    else:
        load, dload = pp**n, n * pp ** (n - 1.0)
    rate = c * speed * load
    return rate, c * dspeed * load, c * speed * dload, kappa * rate


def wear_rate(archard, w, p, theta_s, k_z, m, n, kappa):
    """u̇_z of :func:`wear_speed` alone, without derivatives: the residual's hot path."""
    if archard:
        return k_z * abs(w) * p
    return wear_speed(archard, w, p, theta_s, k_z, m, n, kappa)[0]


# --- switching functions ---------------------------------------------------------------
def switching_values(mode, set_valued, w, p, lam, gap, F0, eps0, slip_end_margin):
    """The six switching slots (slip_end, stick_forward, stick_backward, contact, band_up,
    band_down) in the mode of code ``mode``, positive while armed; idle slots hold
    :data:`IDLE`."""
    if mode == SEPARATED:
        return (IDLE, IDLE, IDLE, -gap, IDLE, IDLE)
    if not set_valued:
        return (IDLE, IDLE, IDLE, p, w - eps0, w + eps0)
    if mode == STICK:
        f0p = F0 * p
        return (IDLE, f0p - lam, f0p + lam, p, IDLE, IDLE)
    sign = 1 if mode == SLIP_FORWARD else -1
    return (sign * w + slip_end_margin, IDLE, IDLE, p, IDLE, IDLE)


def runaway_value(p):
    """RUNAWAY_PRESSURE − p: falls through 0 when the pressure runs away."""
    return RUNAWAY_PRESSURE - p
