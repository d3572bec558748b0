"""Zeros of an analytic function in a rectangle: the argument principle counts them, bisection
separates them and Newton's method locates each one.

Nothing here knows the model: the function is passed in. It must be analytic inside and on
the rectangle, and may grow or oscillate like exp(±√(s / scale)) (the Bessel terms of (26)),
which sets the initial sampling of each edge. Functions real on the real axis have their
zeros in conjugate pairs; :func:`conjugate_sorted` makes the pairs exact.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

__all__ = ["ContourError", "conjugate_sorted", "locate_roots", "rectangle", "winding_number"]

#: largest |Δ log f| between neighbouring samples on a contour (argument principle)
_MAX_LOG_STEP = 0.25
_MAX_CONTOUR_POINTS = 400_000
_MAX_DEPTH = 40
_NEWTON_STEPS = 60

#: f(s) → values, vectorised over an array of s
Function = Callable[[np.ndarray], np.ndarray]
#: s → (f(s), f′(s)) for one complex s
FunctionAndDerivative = Callable[[complex], tuple[complex, complex]]
#: (x0, x1, y0, y1): the rectangle x0 ≤ Re s ≤ x1, y0 ≤ Im s ≤ y1
Rect = tuple[float, float, float, float]


class ContourError(ArithmeticError):
    """f vanishes on (or too close to) a counting contour; move the rectangle."""


def rectangle(x0: float, x1: float, y0: float, y1: float) -> list[complex]:
    """Counter-clockwise corners of the rectangle (lower-left first)."""
    return [complex(x0, y0), complex(x1, y0), complex(x1, y1), complex(x0, y1)]


def _edge_log_change(f: Function, a: complex, b: complex, scale: float) -> float:
    """Change of arg f along the segment a → b, sampled until |Δ log f| ≤ _MAX_LOG_STEP.

    The first samples are dense enough not to alias an oscillation like e^{±q}, q = √(s/scale):
    along a segment of length L, q moves by at most √(L/scale), so e^{±q} turns by at most
    that many radians; 8 samples per radian, plus 32.
    """
    n0 = 33 + int(8.0 * math.sqrt(abs(b - a) / scale))
    if n0 > _MAX_CONTOUR_POINTS:
        raise ContourError(f"the edge {a} → {b} is too long to sample ({n0} points)")
    t = np.linspace(0.0, 1.0, n0)
    v = f(a + (b - a) * t)
    while True:
        if not np.all(np.isfinite(v)) or np.any(v == 0):
            raise ContourError(f"f(s) is zero or not finite on the edge {a} → {b}")
        step = np.log(v[1:] / v[:-1])
        bad = np.abs(step) > _MAX_LOG_STEP
        if not bad.any():
            return float(step.imag.sum())
        if t.size > _MAX_CONTOUR_POINTS:
            raise ContourError(f"f(s) has a zero on or very near the edge {a} → {b}")
        tm = 0.5 * (t[:-1][bad] + t[1:][bad])
        vm = f(a + (b - a) * tm)
        t = np.concatenate([t, tm])
        v = np.concatenate([v, vm])
        order = np.argsort(t)
        t, v = t[order], v[order]


def winding_number(f: Function, corners: Sequence[complex], scale: float = 1.0,
                   real_on_real_axis: bool = False) -> int:
    """(1/2π) Δ arg f around the closed polygon ``corners`` (counter-clockwise): the number
    of zeros of an entire f inside (argument principle). ``scale`` sets the initial sampling
    (see :func:`_edge_log_change`).

    With ``real_on_real_axis`` (f(s̄) = conj f(s), and ``corners`` a rectangle symmetric
    about the real axis, as from :func:`rectangle` with y0 = −y1) only the upper half of the
    contour is sampled: its mirror image, run the other way, has f conjugated, so the lower
    half turns arg f by as much as the upper one, and the count is twice the upper half's."""
    if real_on_real_axis:
        (x0, y0), (x1, y1) = (corners[0].real, corners[0].imag), (corners[2].real,
                                                                  corners[2].imag)
        if len(corners) != 4 or y0 != -y1 or rectangle(x0, x1, y0, y1) != list(corners):
            raise ValueError("real_on_real_axis needs a rectangle symmetric about the real "
                             "axis")
        half = [complex(x1, 0.0), complex(x1, y1), complex(x0, y1), complex(x0, 0.0)]
        total = 2.0 * sum(_edge_log_change(f, half[k], half[k + 1], scale) for k in range(3))
    else:
        total = sum(_edge_log_change(f, corners[k], corners[(k + 1) % len(corners)], scale)
                    for k in range(len(corners)))
    n = total / (2.0 * math.pi)
    if abs(n - round(n)) > 1e-3:
        raise ContourError(f"winding number {n:.4f} is not an integer")
    return int(round(n))


def _newton(fdf: FunctionAndDerivative, s0: complex) -> complex | None:
    s = complex(s0)
    for _ in range(_NEWTON_STEPS):
        D, Dp = fdf(s)
        if Dp == 0 or not np.isfinite(Dp):
            return None
        ds = complex(D / Dp)
        s -= ds
        if abs(ds) <= 1e-14 * max(1.0, abs(s)):
            return s
    return None


def _locate(f: Function, fdf: FunctionAndDerivative, rect: Rect, n: int, depth: int,
            shift: float, scale: float) -> list[complex]:
    """Roots in rect = (x0, x1, y0, y1) known to hold n of them: Newton or bisection."""
    x0, x1, y0, y1 = rect
    if n == 0:
        return []
    centre = complex(0.5 * (x0 + x1), 0.5 * (y0 + y1))
    if n == 1:
        s = _newton(fdf, centre)
        tol = 1e-9 * max(1.0, abs(x1 - x0), abs(y1 - y0))
        if s is not None and x0 - tol <= s.real <= x1 + tol and y0 - tol <= s.imag <= y1 + tol:
            return [s]
    size = max(x1 - x0, y1 - y0)
    if depth >= _MAX_DEPTH or size < 1e-10 * max(1.0, abs(x0), abs(y0)):
        s = _newton(fdf, centre)
        return [s if s is not None else centre] * n  # a multiple root
    for attempt in range(6):
        frac = 0.5 + shift * (attempt + 1) * (-1) ** attempt
        if x1 - x0 >= y1 - y0:
            cut = x0 + frac * (x1 - x0)
            halves = [(x0, cut, y0, y1), (cut, x1, y0, y1)]
        else:
            cut = y0 + frac * (y1 - y0)
            halves = [(x0, x1, y0, cut), (x0, x1, cut, y1)]
        try:
            counts = [winding_number(f, rectangle(*r), scale) for r in halves]
        except ContourError:
            continue
        if sum(counts) == n:
            break
    else:
        raise ContourError(f"cannot split the rectangle {rect} without a root on the cut")
    roots = []
    for r, k in zip(halves, counts, strict=True):
        roots += _locate(f, fdf, r, k, depth + 1, shift, scale)
    return roots


def locate_roots(f: Function, fdf: FunctionAndDerivative, rect: Rect, count: int,
                 scale: float = 1.0) -> np.ndarray:
    """The ``count`` zeros of f in ``rect`` (as counted by :func:`winding_number`).

    The rectangle is bisected (cuts moved off-centre when a root lies on them) until each
    part holds one root, which Newton's method on ``fdf`` refines from the part's centre.
    ContourError if the number of roots found differs from ``count``.
    """
    roots = np.array(_locate(f, fdf, rect, count, 0, 0.0371, scale), dtype=complex)
    if roots.size != count:
        raise ContourError(f"found {roots.size} roots, the argument principle counts {count}")
    return roots


def conjugate_sorted(roots: np.ndarray) -> np.ndarray:
    """Make conjugate pairs exact (f real on the real axis) and sort by decreasing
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
