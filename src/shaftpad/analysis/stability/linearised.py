"""The linearised finite-volume DAE at a stationary state, its generalised eigenvalues, and an
IDA run of the nonlinear DAE from the perturbed state.

The linearised DAE (:func:`dae_eigenvalues`) is the pencil (∂F/∂y, ∂F/∂ẏ) of
:class:`~shaftpad.fv.dae.ShaftPadDAE` at the state (24)–(25) of
:mod:`shaftpad.analysis.stability.stationary`: an exact equilibrium of the discrete equations
for every mesh (uniform θ has zero discrete flux and Σ V_i = 1/2 exactly). Its eigenvalues
converge to the roots of (26) as the mesh is refined.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from shaftpad.analysis.stability.stationary import StationaryState
from shaftpad.fv.dae import ShaftPadDAE
from shaftpad.fv.sundae import solve_plain
from shaftpad.model.modes import Mode
from shaftpad.model.parameters import Parameters

__all__ = ["LINEARISED_MODE", "T_STATIONARY", "dae_eigenvalues", "perturbed_run",
           "stationary_dae_state"]

#: time at which the DAE is linearised: exp(−δ τ²) underflows to 0, so h_M = 1, h_T = 2
T_STATIONARY = 1.0e3
#: the mode the DAE is linearised in: the friction branch +1 of (22) (w > 0)
LINEARISED_MODE = Mode.SLIP_FORWARD


def stationary_dae_state(params: Parameters, state: StationaryState,
                         n_cells: int | None = None) -> tuple[ShaftPadDAE, np.ndarray, np.ndarray]:
    """The DAE of ``params`` (k_z = 0) and the state y, ẏ of ``state`` at τ = T_STATIONARY.

    The state: φ1 = 0 (it enters no equation), φ2 = ε m0, ω2 = 0, w = ω_st, u_z = 0, θ_i =
    θ_s = θ_st, p = p_st, λ = m0, for the mode :data:`LINEARISED_MODE` (the friction branch
    +1 of (22), or the smooth law (23) for the stick state, which is then linearised with
    ``friction = "regularized"``); the callers pass that mode to the DAE's queries. At τ =
    10³ the forcing is saturated (h_M = 1, h_T = 2 to the last bit), and this y is an exact
    equilibrium of the discrete equations: the uniform θ has zero interior fluxes, the
    surface flux γ λ w − Bi (θ_st − 2) vanishes, Σ V_i θ_st = θ_st / 2 = p_st exactly; only
    φ̇1 = ω_st is non-zero in ẏ."""
    changes: dict[str, object] = {"k_z": 0.0}
    if n_cells is not None:
        changes["n_cells"] = n_cells
    if state.kind == "stick":
        changes["friction"] = "regularized"
    pr = params.replace(**changes)
    dae = ShaftPadDAE(pr)
    lay = dae.layout
    y = np.zeros(lay.size)
    y[lay.phi2] = state.phi2
    y[lay.w] = state.omega
    y[lay.theta] = state.theta
    y[lay.theta_s] = state.theta
    y[lay.p] = state.p
    y[lay.lam] = state.friction_force
    yp = np.zeros_like(y)
    yp[lay.phi1] = state.omega
    return dae, y, yp


def dae_eigenvalues(params: Parameters, state: StationaryState, n_cells: int | None = None,
                    vectors: bool = False) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Finite generalised eigenvalues s of the pencil: (∂F/∂y + s ∂F/∂ẏ) v = 0.

    ∂F/∂y = J(cj = 0) and ∂F/∂ẏ = J(cj = 1) − J(cj = 0) from
    :meth:`ShaftPadDAE.jacobian_matrix` (the solver's own Jacobian). The rows and columns
    of φ1 and u_z are removed: φ1 enters no other equation and, with k_z = 0, u̇_z = 0, so
    each contributes a 1 × 1 diagonal block s = 0 (rigid rotation, constant wear) that is
    not a root of (26). The three algebraic unknowns give infinite eigenvalues, dropped.
    Returns the eigenvalues sorted by decreasing real part (and the eigenvectors in the
    full layout, with zeros for φ1 and u_z, when ``vectors``).
    """
    dae, y, _ = stationary_dae_state(params, state, n_cells)
    lay = dae.layout
    J0 = dae.jacobian_matrix(T_STATIONARY, y, 0.0, LINEARISED_MODE).toarray()
    M = dae.jacobian_matrix(T_STATIONARY, y, 1.0, LINEARISED_MODE).toarray() - J0
    keep = np.array([k for k in range(y.size) if k not in (lay.phi1, lay.u_z)])
    A, B = J0[np.ix_(keep, keep)], -M[np.ix_(keep, keep)]
    if vectors:
        (alpha, beta), V = sla.eig(A, B, homogeneous_eigvals=True)
    else:
        alpha, beta = sla.eigvals(A, B, homogeneous_eigvals=True)
    finite = np.abs(beta) > 1e-12 * np.abs(alpha)
    s = alpha[finite] / beta[finite]
    order = np.lexsort((-s.imag, -s.real))
    if not vectors:
        return s[order]
    full = np.zeros((y.size, order.size), dtype=complex)
    full[keep] = V[:, finite][:, order]
    return s[order], full


def perturbed_run(params: Parameters, state: StationaryState, times: np.ndarray,
                  amplitude: float = 1e-5, mode: int = 0) -> np.ndarray:
    """Integrate the nonlinear FV DAE (k_z = 0, slip mode, no switching) from ``state``
    plus ``amplitude`` times the real part of the eigenvector of eigenvalue number ``mode``
    of :func:`dae_eigenvalues` (scaled so its largest differential component is 1).

    The algebraic unknowns are made consistent by :meth:`ShaftPadDAE.consistent`; IDA runs
    with the solver's own residual and analytic Jacobian from τ = T_STATIONARY + times[0].
    Returns y at ``times`` (shape (len(times), size)); raises RuntimeError if IDA fails or
    the slip velocity changes sign (the run left slip).
    """
    dae, y_st, _ = stationary_dae_state(params, state)
    pr = dae.params
    _, V = dae_eigenvalues(params, state, vectors=True)
    v = V[:, mode].real
    diff = np.ones(y_st.size, dtype=bool)
    diff[dae.layout.algebraic] = False
    v = v / np.max(np.abs(v[diff]))
    t0 = T_STATIONARY + float(times[0])
    y0, yp0 = dae.consistent(t0, y_st + amplitude * v, LINEARISED_MODE)
    _, y = solve_plain(dae.residual, T_STATIONARY + np.asarray(times, dtype=float), y0, yp0,
                       rtol=min(pr.rtol, 1e-9), atol=min(pr.atol, 1e-12),
                       algebraic=dae.layout.algebraic, jacobian=dae.jacobian_dense)
    if np.any(y[:, dae.layout.w] <= 0.0):
        raise RuntimeError("the slip velocity reached zero: the run left the slip mode")
    return y
