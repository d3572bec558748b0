"""Finite-volume operator of the shaft heat equation (9) with the Robin condition (11).

Dimensionless, eq. (9) reads θ_τ = ω̃ (1/r) ∂_r (r θ_r) on 0 < r < 1 with θ_r(0) = 0 (12)
and, at the contact surface, eq. (11):

    θ_r(1, τ) + Bi (θ(1, τ) − h_T(τ)) = q_f(τ),    q_f = γ F(w) w p = γ λ w,

the frictional heat flux into the shaft (Ling's rule). Integrating (9) over cell i with
the weight r gives the exact balance

    V_i dθ_i/dτ = ω̃ (r_{i+1/2} g_{i+1/2} − r_{i−1/2} g_{i−1/2}),

where g is θ_r on a face. Interior faces use the two-point gradient
g_{i+1/2} = (θ_{i+1} − θ_i) / (r_{i+1} − r_i); the axis has g = 0. At r = 1 the surface
temperature θ_s is an algebraic unknown: the gradient there is the derivative of the
quadratic through (r_{N−1}, θ_{N−1}), (r_N, θ_N), (1, θ_s),

    θ_r(1) ≈ c_s θ_s + c_N θ_N + c_{N−1} θ_{N−1},

and θ_s solves (11) with it (second order in space). The flux that enters cell N is the
physical one of (11), g(1) = q_f − Bi (θ_s − h_T), so Σ V_i dθ_i/dτ = ω̃ g(1) holds exactly:
the discrete heat balance of the model (docs/model.md).
"""

from __future__ import annotations

import numpy as np

from shaftpad.fv.mesh import RadialMesh

__all__ = ["HeatOperator"]


class HeatOperator:
    """The discrete operator of (9), (11), (12) on a :class:`RadialMesh`.

    All factors are precomputed; the methods are vectorised and allocate little.
    """

    def __init__(self, mesh: RadialMesh, omega_tilde: float, Bi: float) -> None:
        self.mesh = mesh
        self.omega_tilde = float(omega_tilde)
        self.Bi = float(Bi)
        r, f, v = mesh.centres, mesh.faces, mesh.volumes
        # face conductances r_{i+1/2} / (r_{i+1} - r_i) of the N - 1 interior faces
        self.conductance = f[1:-1] / np.diff(r)
        # rate factors ω̃ / V_i
        self.rate_factor = self.omega_tilde / v
        d1, d2 = 1.0 - r[-1], 1.0 - r[-2]
        self.c_s = 1.0 / d1 + 1.0 / d2
        self.c_N = -d2 / (d1 * (d2 - d1))
        self.c_Nm1 = d1 / (d2 * (d2 - d1))

    @property
    def n_cells(self) -> int:
        return self.mesh.n_cells

    def surface_temperature(self, theta: np.ndarray, q_f: float, hT: float) -> float:
        """θ_s from the discrete Robin condition (11) given the cell values."""
        rhs = self.Bi * hT + q_f - self.c_N * theta[-1] - self.c_Nm1 * theta[-2]
        return rhs / (self.c_s + self.Bi)

    def surface_flux(self, theta_s: float, q_f: float, hT: float) -> float:
        """θ_r(1) = q_f − Bi (θ_s − h_T): the heat flux into the shaft, eq. (11)."""
        return q_f - self.Bi * (theta_s - hT)

    def rate_jacobian_bands(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(lower, diagonal, upper) of ∂(dθ/dτ)/∂θ at fixed surface flux (tridiagonal)."""
        k = self.conductance
        lower = self.rate_factor[1:] * k
        upper = self.rate_factor[:-1] * k
        diag = np.zeros(self.n_cells)
        diag[:-1] -= k
        diag[1:] -= k
        diag *= self.rate_factor
        return lower, diag, upper
