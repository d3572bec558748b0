"""The friction law (22) of the paper and its regularisation (23), chosen once per run.

F(y) = F0 Sgn(y) − α y + β y³ is the dimensionless kinetic friction coefficient as a
function of the slip velocity y = φ̇1 − φ̇2. Two laws are available:

* :class:`SetValuedFriction` (``friction = "hybrid"``): in slip the branch of Sgn is fixed by
  the direction of slip (``sign`` = ±1), which makes the law smooth inside a mode; at y = 0
  (stick) Sgn is the interval [−1, 1] and the friction force is a reaction;
* :class:`RegularizedFriction` (``friction = "regularized"``): Sgn replaced by the C¹ function
  Sgn_ε0 of (23); one contact mode, no stick.

:func:`friction_law` makes the choice from the parameters; everything else asks the law.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from shaftpad.model.formulas import (
    coefficient_regularized,
    coefficient_set_valued,
    slope_regularized,
    slope_set_valued,
    smooth_friction,
)
from shaftpad.model.parameters import Parameters

__all__ = [
    "FrictionLaw",
    "RegularizedFriction",
    "SetValuedFriction",
    "friction_law",
    "sgn_regularized",
]


def sgn_regularized(y: ArrayLike, eps0: float) -> np.ndarray | float:
    """Sgn_ε0 of eq. (23): sign(y) for |y| > ε0, (2 − |y|/ε0) y/ε0 inside (C¹ at ±ε0)."""
    y = np.asarray(y, dtype=float)
    inner = (2.0 - np.abs(y) / eps0) * y / eps0
    return np.where(np.abs(y) > eps0, np.sign(y), inner)


class FrictionLaw:
    """F(w) on a slip branch and its slope; ``set_valued`` tells whether stick exists."""

    set_valued: bool

    def __init__(self, params: Parameters) -> None:
        self.F0, self.alpha, self.beta = params.F0, params.alpha, params.beta
        self.eps0 = params.eps0

    def coefficient(self, w: ArrayLike, sign: int) -> np.ndarray | float:
        """F(w) in slip of direction ``sign`` (±1; ignored by the regularised law)."""
        raise NotImplementedError

    def slope(self, w: ArrayLike) -> np.ndarray | float:
        """dF/dw."""
        raise NotImplementedError

    def offset(self, sign: int) -> float:
        """The part of F that does not depend on w (F0·sign on a branch, 0 regularised)."""
        raise NotImplementedError

    def _smooth(self, w):
        return smooth_friction(w, self.alpha, self.beta)


class SetValuedFriction(FrictionLaw):
    """The law (22) with a set-valued Sgn at w = 0: stick is a mode of its own."""

    set_valued = True

    def coefficient(self, w, sign):
        if not isinstance(w, float):  # (a Python float is the residual's hot path)
            w = np.asarray(w, dtype=float)
        return coefficient_set_valued(w, sign, self.F0, self.alpha, self.beta)

    def slope(self, w):
        w = w if isinstance(w, float) else np.asarray(w, dtype=float)
        return slope_set_valued(w, self.alpha, self.beta)

    def offset(self, sign):
        return self.F0 * sign


class RegularizedFriction(FrictionLaw):
    """The smooth law (22)–(23): F0 Sgn_ε0(w) − α w + β w³, one contact mode."""

    set_valued = False

    def coefficient(self, w, sign=0):
        if isinstance(w, float):
            return coefficient_regularized(w, self.F0, self.alpha, self.beta, self.eps0)
        w = np.asarray(w, dtype=float)
        return self.F0 * sgn_regularized(w, self.eps0) + self._smooth(w)

    def slope(self, w):
        if isinstance(w, float):
            return slope_regularized(w, self.F0, self.alpha, self.beta, self.eps0)
        w = np.asarray(w, dtype=float)
        eps0 = self.eps0
        dsgn = np.where(np.abs(w) > eps0, 0.0, 2.0 / eps0 - 2.0 * np.abs(w) / eps0**2)
        out = self.F0 * dsgn - self.alpha + 3.0 * self.beta * w**2
        return float(out) if out.ndim == 0 else out

    def offset(self, sign):
        return 0.0


def friction_law(params: Parameters) -> FrictionLaw:
    """The law the parameters ask for (``friction = "hybrid"`` or ``"regularized"``)."""
    if params.friction == "regularized":
        return RegularizedFriction(params)
    return SetValuedFriction(params)
