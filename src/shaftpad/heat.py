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
the discrete heat balance of MODEL.md.
"""

from __future__ import annotations

import numpy as np

from .mesh import RadialMesh

__all__ = ["DENSE_RATES_LIMIT", "HeatOperator"]

#: up to this many cells :meth:`HeatOperator.rates` multiplies by a dense matrix (measured:
#: 1.6 µs against 5.2 µs for the band form at 40 cells; equal near 120)
DENSE_RATES_LIMIT = 96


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
        self._flux = np.zeros(mesh.n_cells + 1)  # face fluxes; the axis entry stays 0
        #: small grids: the tridiagonal rate operator as one dense matrix (one BLAS call
        #: costs less than the five vector operations of the band form below this size)
        #: rows 0 … N−1: the operator, row N: the volumes (so one product also gives Σ V_i θ_i)
        self._dense = None
        if mesh.n_cells <= DENSE_RATES_LIMIT:
            lower, diag, upper = self.rate_jacobian_bands()
            self._dense = np.vstack([np.diag(diag) + np.diag(lower, -1) + np.diag(upper, 1),
                                     v])
        self._surface_factor = float(self.rate_factor[-1])
        self._product = np.empty(mesh.n_cells + 1)
        self._rates = self._product[:-1]  # a view: the rates part of the product

    @property
    def n_cells(self) -> int:
        return self.mesh.n_cells

    def surface_temperature(self, theta: np.ndarray, q_f: float, hT: float) -> float:
        """θ_s from the discrete Robin condition (11) given the cell values."""
        rhs = self.Bi * hT + q_f - self.c_N * theta[-1] - self.c_Nm1 * theta[-2]
        return rhs / (self.c_s + self.Bi)

    def boundary_residual(self, theta_nm1: float, theta_n: float, theta_s: float, q_f: float,
                          hT: float) -> float:
        """c_s θ_s + c_N θ_N + c_{N−1} θ_{N−1} + Bi (θ_s − h_T) − q_f  (zero when (11) holds)."""
        gradient = self.c_s * theta_s + self.c_N * theta_n + self.c_Nm1 * theta_nm1
        return gradient + self.Bi * (theta_s - hT) - q_f

    def surface_flux(self, theta_s: float, q_f: float, hT: float) -> float:
        """θ_r(1) = q_f − Bi (θ_s − h_T): the heat flux into the shaft, eq. (11)."""
        return q_f - self.Bi * (theta_s - hT)

    def rates(
        self, theta: np.ndarray, surface_flux: float, out: np.ndarray | None = None
    ) -> np.ndarray:
        """dθ_i/dτ of every cell for a given flux θ_r(1) entering through r = 1.

        One dense product up to :data:`DENSE_RATES_LIMIT` cells, else the band form with
        one preallocated face-flux buffer; no temporaries.
        """
        if out is None:
            out = np.empty_like(theta)
        if self._dense is not None:
            np.dot(self._dense[:-1], theta, out=out)
            out[-1] += self._surface_factor * surface_flux
            return out
        return self._band_rates(theta, surface_flux, out)

    def rates_and_content(self, theta: np.ndarray, surface_flux: float) -> tuple[np.ndarray, float]:
        """(:meth:`rates`, :meth:`heat_content`) in one pass: the residual's hot path.

        Up to :data:`DENSE_RATES_LIMIT` cells one dense product gives both (the volumes are
        the matrix's last row). The rates array is an internal buffer, overwritten by the
        next call.
        """
        if self._dense is None:
            rates = self._band_rates(theta, surface_flux, self._rates)
            return rates, float(theta @ self.mesh.volumes)
        product = self._product
        np.dot(self._dense, theta, out=product)
        content = product[-1]
        rates = self._rates
        rates[-1] += self._surface_factor * surface_flux
        return rates, float(content)

    def _band_rates(self, theta: np.ndarray, surface_flux: float, out: np.ndarray) -> np.ndarray:
        """The band form of :meth:`rates` (one preallocated face-flux buffer)."""
        flux = self._flux
        np.subtract(theta[1:], theta[:-1], out=flux[1:-1])
        flux[1:-1] *= self.conductance
        flux[-1] = surface_flux  # r = 1 at the surface face
        np.subtract(flux[1:], flux[:-1], out=out)
        out *= self.rate_factor
        return out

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

    def heat_content(self, theta: np.ndarray) -> np.ndarray | float:
        """Σ V_i θ_i = ∫₀¹ θ r dr, the quantity that enters the pressure (14)."""
        return theta @ self.mesh.volumes
