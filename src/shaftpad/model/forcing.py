"""The prescribed forcing of Section 3: applied moment h_M(τ) and pad temperature h_T(τ).

h_M(τ) = 1 − exp(−δ τ²) (→ 1) multiplies m0 in eq. (16);
h_T(τ) = 2 (1 − exp(−δ τ²)) (→ 2) is the pad temperature in the Robin condition (11).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from shaftpad.model.formulas import moment_history

__all__ = ["h_M", "h_T", "h_T_rate"]


def h_M(tau: ArrayLike, delta: float) -> np.ndarray | float:
    """Moment history h_M(τ) = 1 − exp(−δ τ²)."""
    if isinstance(tau, float):  # the residual's hot path: no array round trip
        return moment_history(tau, delta)
    tau = np.asarray(tau, dtype=float)
    return -np.expm1(-delta * tau * tau)


def h_T(tau: ArrayLike, delta: float) -> np.ndarray | float:
    """Pad temperature history h_T(τ) = 2 (1 − exp(−δ τ²))."""
    return 2.0 * h_M(tau, delta)


def h_T_rate(tau: ArrayLike, delta: float) -> np.ndarray | float:
    """dh_T/dτ = 4 δ τ exp(−δ τ²)."""
    tau = np.asarray(tau, dtype=float)
    return 4.0 * delta * tau * np.exp(-delta * tau * tau)
