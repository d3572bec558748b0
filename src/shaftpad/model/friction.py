"""The friction law (22) of the paper and its regularisation (23).

F(y) = F0 Sgn(y) − α y + β y³ is the dimensionless kinetic friction coefficient as a
function of the slip velocity y = φ̇1 − φ̇2. In slip the branch of Sgn is fixed by the
direction of slip (``sign`` = ±1), which makes the law smooth inside a mode; at y = 0
(stick) Sgn is the interval [−1, 1] and the friction force is a reaction.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from shaftpad.model.parameters import Parameters

__all__ = [
    "friction_branch",
    "friction_branch_slope",
    "friction_regularized",
    "friction_regularized_slope",
    "sgn_regularized",
]


def friction_branch(y: ArrayLike, sign: float, params: Parameters) -> np.ndarray | float:
    """F0·sign − α y + β y³: the law (22) on the slip branch ``sign`` (+1 forward, −1 back)."""
    if not isinstance(y, float):  # (a Python float is the residual's hot path)
        y = np.asarray(y, dtype=float)
    return params.F0 * sign - params.alpha * y + params.beta * y**3


def friction_branch_slope(y: ArrayLike, params: Parameters) -> np.ndarray | float:
    """dF/dy = −α + 3β y² on a slip branch."""
    y = np.asarray(y, dtype=float)
    return -params.alpha + 3.0 * params.beta * y**2


def sgn_regularized(y: ArrayLike, eps0: float) -> np.ndarray | float:
    """Sgn_ε0 of eq. (23): sign(y) for |y| > ε0, (2 − |y|/ε0) y/ε0 inside (C¹ at ±ε0)."""
    y = np.asarray(y, dtype=float)
    inner = (2.0 - np.abs(y) / eps0) * y / eps0
    return np.where(np.abs(y) > eps0, np.sign(y), inner)


def friction_regularized(y: ArrayLike, params: Parameters) -> np.ndarray | float:
    """The paper's smooth law: F0 Sgn_ε0(y) − α y + β y³, eqs. (22)–(23)."""
    y = np.asarray(y, dtype=float)
    return params.F0 * sgn_regularized(y, params.eps0) - params.alpha * y + params.beta * y**3


def friction_regularized_slope(y: ArrayLike, params: Parameters) -> np.ndarray | float:
    """dF/dy of the regularised law; 2 F0/ε0 − α at y = 0."""
    y = np.asarray(y, dtype=float)
    eps0 = params.eps0
    dsgn = np.where(np.abs(y) > eps0, 0.0, 2.0 / eps0 - 2.0 * np.abs(y) / eps0**2)
    return params.F0 * dsgn + friction_branch_slope(y, params)
