"""Thermal stresses of the solid shaft from θ(r, τ) and p(τ): uncoupled quasi-static
thermoelasticity with the assumptions behind eqs. (8), (10) and (14).

Stresses are in units of the pressure scale P* = 2 E1 α1 T0 / (1 − 2ν). With
I(r) = ∫₀^r θ r' dr' and a = (1 − 2ν) / (2 (1 − ν)), integrating (8) once and putting U into
Hooke's law (14) and its hoop and axial companions gives, for a surface traction σ_r(1) = −p,

    C     = a I(1) − p
    σ_r   = C − a I(r) / r²
    σ_φ   = C + a (I(r) / r² − θ)
    σ_z   = 2ν C − a θ            (``axial = "plane_strain"``, ε_z = 0, the paper's (14))
    σ_z   = a (2 I(1) − θ)        (``axial = "free_ends"``, ε_z uniform, ∫₀¹ σ_z r dr = 0)

In contact p = I(1) − u_z (the pressure of (14)), so C = u_z − I(1)/(2(1 − ν)); separated,
p = 0 and the surface is traction free. σ_r and σ_φ do not depend on the axial condition: a
uniform ε_z adds a uniform σ_r = σ_φ, which the surface traction fixes.

θ is a cell value on the finite-volume mesh; I is integrated exactly for θ constant in each
cell: at the faces I(r_{j+1/2}) = Σ_{i≤j} V_i θ_i with V_i = (r²_{i+1/2} − r²_{i−1/2}) / 2
(so I(1) is the Σ V_i θ_i of the pressure and σ_r(1) = −p to round-off), and at a cell centre
I(r_i) = I(r_{i−1/2}) + θ_i (r_i² − r²_{i−1/2}) / 2 = I(r_{i+1/2}) − θ_i (r²_{i+1/2} − r_i²) / 2.
Both are second order in the cell width.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from shaftpad.model.parameters import AXIAL_CONDITIONS

__all__ = ["AXIAL_CONDITIONS", "Stresses", "peak_von_mises", "shaft_stresses", "surface_stresses",
           "von_mises"]



@dataclass(frozen=True)
class Stresses:
    """σ_r, σ_φ, σ_z and the von Mises stress, in units of P*, each of shape (time, r)."""

    sigma_r: np.ndarray
    sigma_phi: np.ndarray
    sigma_z: np.ndarray
    von_mises: np.ndarray


#: a direct von Mises value outside [_TINY, _HUGE] (or not finite) may have under- or
#: overflowed in its squares: such entries are computed again scaled by their largest stress
_TINY, _HUGE = 1e-150, 1e150


def von_mises(s_r: ArrayLike, s_phi: ArrayLike, s_z: ArrayLike) -> np.ndarray:
    """√(((σ_r − σ_φ)² + (σ_φ − σ_z)² + (σ_z − σ_r)²) / 2): no shear in the axisymmetric state.

    Computed directly in place (a handful of passes over the arrays); the few entries whose
    squares could under- or overflow are computed again scaled by the largest component.
    """
    s_r, s_phi, s_z = np.broadcast_arrays(*(np.asarray(s, dtype=float)
                                            for s in (s_r, s_phi, s_z)))
    shape = s_r.shape
    s_r, s_phi, s_z = (np.atleast_1d(s) for s in (s_r, s_phi, s_z))  # in-place needs arrays
    vm = np.empty(s_r.shape)
    _von_mises_into(s_r, s_phi, s_z, vm, np.empty(s_r.shape))
    return vm.reshape(shape)


def _von_mises_into(s_r: np.ndarray, s_phi: np.ndarray, s_z: np.ndarray, vm: np.ndarray,
                    d: np.ndarray) -> None:
    """:func:`von_mises` written into ``vm``, with ``d`` (same shape) as the work array."""
    with np.errstate(over="ignore", invalid="ignore"):
        np.square(np.subtract(s_r, s_phi, out=d), out=vm)
        vm += np.square(np.subtract(s_phi, s_z, out=d), out=d)
        vm += np.square(np.subtract(s_z, s_r, out=d), out=d)
        vm *= 0.5
        np.sqrt(vm, out=vm)
    if vm.size and not (vm.min() >= _TINY and vm.max() < _HUGE):  # NaN fails too
        redo = ~(vm < _HUGE) | (vm < _TINY)
        vm[redo] = _scaled_von_mises(s_r[redo], s_phi[redo], s_z[redo])


def _scaled_von_mises(s_r: np.ndarray, s_phi: np.ndarray, s_z: np.ndarray) -> np.ndarray:
    """:func:`von_mises` scaled by the largest component: no overflow near the float range."""
    scale = np.maximum(np.maximum(np.abs(s_r), np.abs(s_phi)), np.abs(s_z))
    safe = np.where(scale > 0.0, scale, 1.0)
    a, b, c = s_r / safe, s_phi / safe, s_z / safe
    return scale * np.sqrt(0.5 * ((a - b) ** 2 + (b - c) ** 2 + (c - a) ** 2))


def _poisson_factor(nu: float) -> float:
    """a = (1 − 2ν) / (2 (1 − ν)): the thermal stress αE T/(1 − ν) in units of P* T0."""
    return (1.0 - 2.0 * nu) / (2.0 * (1.0 - nu))


def _axial(C: np.ndarray, a: float, theta: np.ndarray, I1: np.ndarray, nu: float,
           axial: str) -> np.ndarray:
    if axial == "plane_strain":
        return 2.0 * nu * C - a * theta
    if axial == "free_ends":
        return a * (2.0 * I1 - theta)
    raise ValueError(f"axial = {axial!r} is not allowed: must be one of {AXIAL_CONDITIONS}")


#: bytes of one block of θ rows: the block's work arrays stay in the cache, where the passes
#: of :func:`shaft_stresses` cost a fraction of what they cost over all rows at once
BLOCK_BYTES = 2**17


def shaft_stresses(theta: ArrayLike, p: ArrayLike, r_faces: ArrayLike, nu: float,
                   axial: str = "plane_strain", block_rows: int | None = None) -> Stresses:
    """The stresses at the cell centres of the mesh with faces ``r_faces`` (module docstring).

    ``theta`` has shape (time, n_cells) (or (n_cells,)), ``p`` shape (time,) (or scalar).
    Vectorised over blocks of ``block_rows`` times (default: :data:`BLOCK_BYTES` of θ), each
    with in-place operations on three work arrays; every entry is the same floating-point
    expression whatever the block size.
    """
    if axial not in AXIAL_CONDITIONS:
        raise ValueError(f"axial = {axial!r} is not allowed: must be one of {AXIAL_CONDITIONS}")
    faces = np.asarray(r_faces, dtype=float)
    theta = np.atleast_2d(np.asarray(theta, dtype=float))
    p = np.atleast_1d(np.asarray(p, dtype=float))[:, None]
    centres = 0.5 * (faces[1:] + faces[:-1])
    a = _poisson_factor(nu)
    # the factors of I(r_i) = I(r_{i+1/2}) − θ_i (r²_{i+1/2} − r_i²)/2 and of a I(r_i)/r_i²
    volumes = 0.5 * (faces[1:] ** 2 - faces[:-1] ** 2)
    inner = 0.5 * (faces[1:] ** 2 - centres**2)
    scale = a / centres**2
    out = Stresses(*(np.empty(theta.shape) for _ in range(4)))
    n_t, n_r = theta.shape
    step = block_rows or max(1, BLOCK_BYTES // (8 * max(n_r, 1)))
    work = [np.empty((min(step, n_t), n_r)) for _ in range(3)]
    for lo in range(0, n_t, step):
        hi = min(lo + step, n_t)
        th, m = theta[lo:hi], hi - lo
        w_i, w_t, w_d = (w[:m] for w in work)
        I_faces = np.cumsum(np.multiply(th, volumes, out=w_i), axis=1, out=w_i)
        I1 = I_faces[:, -1:].copy()
        C = a * I1 - p[lo:hi]
        mean = np.subtract(I_faces, np.multiply(th, inner, out=w_t), out=I_faces)
        mean *= scale
        s_r = np.subtract(C, mean, out=out.sigma_r[lo:hi])
        a_theta = np.multiply(a, th, out=w_t)
        s_phi = np.subtract(mean, a_theta, out=out.sigma_phi[lo:hi])
        s_phi += C
        s_z = out.sigma_z[lo:hi]
        if axial == "plane_strain":
            np.subtract(2.0 * nu * C, a_theta, out=s_z)
        else:
            np.multiply(a, np.subtract(2.0 * I1, th, out=s_z), out=s_z)
        _von_mises_into(s_r, s_phi, s_z, out.von_mises[lo:hi], w_d)
    return out


def surface_stresses(theta: ArrayLike, theta_s: ArrayLike, p: ArrayLike, r_faces: ArrayLike,
                     nu: float, axial: str = "plane_strain") -> Stresses:
    """The stresses at r = 1 (shape (time,)), from the surface temperature θ_s = θ(1, τ)."""
    faces = np.asarray(r_faces, dtype=float)
    theta = np.atleast_2d(np.asarray(theta, dtype=float))
    theta_s = np.atleast_1d(np.asarray(theta_s, dtype=float))
    p = np.atleast_1d(np.asarray(p, dtype=float))
    I1 = theta @ (0.5 * (faces[1:] ** 2 - faces[:-1] ** 2))
    a = _poisson_factor(nu)
    C = a * I1 - p
    s_r = C - a * I1
    s_phi = C + a * (I1 - theta_s)
    s_z = _axial(C, a, theta_s, I1, nu, axial)
    return Stresses(s_r, s_phi, s_z, von_mises(s_r, s_phi, s_z))


def peak_von_mises(theta: ArrayLike, theta_s: ArrayLike, p: ArrayLike, r_faces: ArrayLike,
                   nu: float, axial: str = "plane_strain",
                   inner: Stresses | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(max over r, its radius) of the von Mises stress at each time, over the cell centres
    and the surface r = 1, where the frictional heat makes the steepest gradient.

    The largest cell value is compared with the surface value (the surface wins only when
    strictly larger, as the last entry of one argmax): no array of n_cells + 1 columns.
    """
    faces = np.asarray(r_faces, dtype=float)
    inner = inner if inner is not None else shaft_stresses(theta, p, faces, nu, axial)
    surface = surface_stresses(theta, theta_s, p, faces, nu, axial).von_mises
    k = np.argmax(inner.von_mises, axis=1)
    peak = np.take_along_axis(inner.von_mises, k[:, None], axis=1)[:, 0]
    radius = 0.5 * (faces[1:] + faces[:-1])[k]
    at_surface = surface > peak
    return np.where(at_surface, surface, peak), np.where(at_surface, 1.0, radius)
