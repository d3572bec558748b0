"""The finite-volume DAE of the shaft–pad model: unknown layout, residual, Jacobian, events.

Unknowns (in this order), all dimensionless::

    y = [φ1, φ2, ω2, w, u_z, θ_1 … θ_N, θ_s, p, λ]

with the slip velocity w = φ̇1 − φ̇2 as an unknown (ω1 = w + ω2; so in stick w ≡ 0
exactly). Residual F(τ, y, ẏ) = 0, one row per unknown:

* φ̇1 − (w + ω2),  φ̇2 − ω2;
* ω̇2 − (ελ − 2hω2 − φ2)                                   pad, eq. (15);
* ẇ − (a_M (m0 h_M − λ) − (ελ − 2hω2 − φ2))               shaft (16) minus pad (15);
* u̇_z − k_z e^(κθ_s) |w|^m p^n                              wear, law (4) (Archard (18):
  m = n = 1, κ = 0), from :meth:`HybridModel.wear_speed`;
* θ̇_i − ω̃/V_i (…)                                          heat (9) in finite volumes;
* c_s θ_s + c_N θ_N + c_{N−1}θ_{N−1} + Bi(θ_s − h_T) − γλw   Robin condition (11);
* p − (Σ V_i θ_i − u_z)  in contact, p  when separated      pressure, from (8), (10), (14);
* λ − F(w) p (slip), (a_M + ε) λ − (a_M m0 h_M + 2hω2 + φ2) (stick), λ (separated).

The frictional heat γ F(w) w p of (11) equals γ λ w in every mode. The algebraic unknowns
are θ_s, p and λ; the system has index 1 in every mode. The Jacobian is analytic with a
fixed sparsity pattern (the union over the modes), so IDA can keep its linear solver
across mode switches.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from shaftpad.fv.heat import HeatOperator
from shaftpad.fv.matvec import CSRProduct
from shaftpad.fv.mesh import RadialMesh
from shaftpad.model.forcing import h_M, h_T
from shaftpad.model.hybrid import SLOTS, HybridModel, SwitchState
from shaftpad.model.modes import Mode, slip_sign
from shaftpad.model.parameters import Parameters
from shaftpad.model.run import HybridState

if TYPE_CHECKING:  # (scipy.sparse is imported where used: a dense run needs none)
    import scipy.sparse as sp

__all__ = ["DENSE_PRODUCT_MAX_CELLS", "Layout", "ShaftPadDAE", "N_EVENTS"]

#: positions of the mechanical unknowns and of the first cell temperature in y, the same
#: for every mesh (:class:`Layout` names them; the FV modules index with these)
PHI1, PHI2, OMEGA2, W, UZ, THETA0 = 0, 1, 2, 3, 4, 5

#: up to this many cells (n_cells + 8 unknowns) the residual's linear part is a dense matrix
#: (one BLAS product; above, CSR: the dense product grows like the square of the size)
DENSE_PRODUCT_MAX_CELLS = 96

#: the root functions are the switching functions of :mod:`shaftpad.model.hybrid`, fixed in
#: number and direction so that one IDA object serves all modes
N_EVENTS = len(SLOTS)


@dataclass(frozen=True)
class Layout:
    """Where each unknown of the FV DAE sits in its state vector y, for ``n_cells`` cells::

        y = [φ1, φ2, ω2, w, u_z, θ_1 … θ_N, θ_s, p, λ]

    The public view of y for analyses of the discrete system (linearisation, eigenvectors,
    Floquet vectors): index a state or an eigenvector with ``y[layout.w]``,
    ``y[layout.theta]``, ``y[layout.mechanics]``. Integer attributes are positions, slices
    are ranges; the mechanical positions are the same for every mesh.
    """

    n_cells: int

    #: the shaft's rotation angle φ1 (enters no other equation)
    phi1: ClassVar[int] = PHI1
    #: the pad's rotation angle φ2, eq. (15)
    phi2: ClassVar[int] = PHI2
    #: the pad's angular speed ω2 = φ̇2
    omega2: ClassVar[int] = OMEGA2
    #: the slip velocity w = φ̇1 − φ̇2 (ω1 = w + ω2)
    w: ClassVar[int] = W
    #: the wear u_z, law (4)
    u_z: ClassVar[int] = UZ
    #: the mechanical unknowns and the wear: φ1, φ2, ω2, w, u_z
    mechanics: ClassVar[slice] = slice(PHI1, UZ + 1)

    @property
    def theta(self) -> slice:
        """The cell temperatures θ_1 … θ_N (heat equation (9))."""
        return slice(THETA0, THETA0 + self.n_cells)

    @property
    def theta_s(self) -> int:
        """The surface temperature θ_s = θ(1, τ), algebraic: the Robin condition (11)."""
        return THETA0 + self.n_cells

    @property
    def p(self) -> int:
        """The contact pressure p, algebraic: (8), (10), (14)."""
        return THETA0 + self.n_cells + 1

    @property
    def lam(self) -> int:
        """The friction force λ = F(w) p, algebraic: (22) in slip, the moment balance in
        stick."""
        return THETA0 + self.n_cells + 2

    @property
    def size(self) -> int:
        """The number of unknowns, n_cells + 8."""
        return THETA0 + self.n_cells + 3

    @property
    def differential(self) -> slice:
        """The differential unknowns: the mechanics, the wear and the cell temperatures."""
        return slice(0, self.theta_s)

    @property
    def algebraic(self) -> list[int]:
        """The algebraic unknowns θ_s, p, λ."""
        return [self.theta_s, self.p, self.lam]


class ShaftPadDAE:
    """Residual, Jacobian, root functions and consistent states for one parameter set.

    The mode being integrated is set by the driver (:attr:`mode`); what holds in each mode,
    the friction law and the switching functions come from the :class:`HybridModel`. A
    query about another mode (:meth:`separated_gap_rate`, :meth:`jacobian_matrix` with a
    ``mode``) leaves :attr:`mode` as it is. ``dense_product`` chooses the form of the
    residual's linear part (default: dense up to :data:`DENSE_PRODUCT_MAX_CELLS` cells).
    """

    def __init__(self, params: Parameters, mesh: RadialMesh | None = None,
                 model: HybridModel | None = None, *,
                 dense_product: bool | None = None) -> None:
        """``dense_product`` forces the dense (True) or CSR (False) product of the heat
        matrix in the residual (default: dense up to :data:`DENSE_PRODUCT_MAX_CELLS` cells)."""
        self.params = params
        self.model = model if model is not None else HybridModel(params)
        self.law = self.model.law
        self.mesh = mesh if mesh is not None else RadialMesh.graded(params.n_cells)
        self.heat = HeatOperator(self.mesh, params.omega_tilde, params.Bi)
        self.layout = Layout(self.mesh.n_cells)
        self._n = self.mesh.n_cells
        self._n_differential = self.layout.differential.stop  # θ_s, p, λ are the last three
        self._theta, self._volumes = self.layout.theta, self.mesh.volumes
        #: the rows of w, θ_N, θ_s, u_z and λ, where :meth:`add_sources` writes
        self._source_rows = (W, self.layout.theta_s - 1, self.layout.theta_s, UZ,
                             self.layout.lam)
        self._A_dense = (self._n <= DENSE_PRODUCT_MAX_CELLS if dense_product is None
                         else bool(dense_product))
        self._surface_rate_factor = float(self.heat.rate_factor[-1])
        # the residual's constants, computed once: a_M m0, 2 Bi (h_T = 2 h_M), γ, δ
        self._moment = params.a_M * params.m0
        self._two_Bi = 2.0 * params.Bi
        self._gamma, self._delta = params.gamma, params.delta
        self._rest = self.model.restart
        self._build_pattern()
        #: A_mode of :meth:`residual` for each mode used so far (built on first use)
        self._linear: dict[Mode, np.ndarray | CSRProduct] = {}
        self._switching = self.model.switching_values
        self._wear = self.model.wear_speed
        self._wear_rate = self.model.wear_rate
        self._coefficient = self.law.coefficient
        self._i_p, self._i_lam = self.layout.p, self.layout.lam
        self.mode = Mode.SLIP_FORWARD

    # --- mode-dependent pieces ---------------------------------------------------------
    def gap(self, y: np.ndarray) -> float:
        """Σ V_i θ_i − u_z: the pressure the bodies would have in contact."""
        return float(y[self._theta] @ self._volumes - y[UZ])

    # --- residual ------------------------------------------------------------------------
    @property
    def mode(self) -> Mode:
        """The current mode; setting it also caches the slip direction for the hot paths."""
        return self._mode

    @mode.setter
    def mode(self, mode: Mode) -> None:
        self._mode = Mode(mode)
        self._sign = slip_sign(self._mode)
        self._offset = self.law.offset(self._sign)
        self._A = self._linear_for(self._mode)

    def _linear_for(self, mode: Mode) -> np.ndarray | CSRProduct:
        """A_mode of :meth:`residual`, built on the first use of ``mode``."""
        A = self._linear.get(mode)
        if A is None:
            A = self._linear[mode] = self._linear_part(mode)
        return A

    def residual(self, t: float, y: np.ndarray, yp: np.ndarray, res: np.ndarray) -> None:
        """Fill ``res`` with F(τ, y, ẏ) for the current mode (IDA's ``resfn``: scikit-sundae
        counts its four arguments).

        F is split as M ẏ + A_mode y + (forcing) + (nonlinear terms): A_mode is the constant
        part of ∂F/∂y — the analytic Jacobian of :meth:`jacobian_values` at y = 0, cj = 0,
        one matrix per mode (:meth:`_linear_part`) — and M ẏ is ẏ on the differential
        unknowns. What is left is a handful of scalars: the forcing h_M(τ) (the shaft
        moment a_M m0 h_M, the pad temperature h_T = 2 h_M in the Robin condition), the
        frictional heat γ λ w of (11), the wear rate (4) and the friction law
        λ − F(w) p beyond its linear part. The hot path: one matrix product (dense up to
        :data:`DENSE_PRODUCT_MAX_CELLS` cells, CSR above) and eight scalar updates.
        """
        if self._A_dense:
            self._A.dot(y, out=res)  # (the method: np.dot's dispatch costs as much as the product)
        else:
            self._A(y, res)
        k = self._n_differential
        res[:k] += yp[:k]
        theta_s, p, lam = y[k:].tolist()
        self.add_sources(t, res, y.item(W), p, lam, theta_s, self._source_rows)

    def add_sources(self, t: float, res: np.ndarray, w: float, p: float, lam: float,
                    theta_s: float, rows: tuple[int, int, int, int, int],
                    mode: Mode | None = None) -> None:
        """Subtract from ``res`` the terms of F that A_mode y + M ẏ leaves out (see
        :meth:`residual`) in ``mode`` (default: the current one); ``rows`` are the positions
        in ``res`` of the rows of w, θ_N, θ_s, u_z and λ (the DAE's own, or those of another
        ordering of its unknowns)."""
        r_w, r_n, r_s, r_uz, r_lam = rows
        hm = h_M(t, self._delta)
        heat = self._gamma * lam * w + self._two_Bi * hm  # γ λ w + Bi h_T: the Robin sources
        moment = self._moment * hm
        res[r_w] -= moment
        res[r_n] -= self._surface_rate_factor * heat
        res[r_s] -= heat
        if mode is None:
            mode = self._mode
        if mode is Mode.SEPARATED:
            return
        if mode is Mode.STICK:
            res[r_lam] -= moment
            return
        res[r_uz] -= self._wear_rate(mode, w, p, theta_s)
        if mode is self._mode:
            sign, offset = self._sign, self._offset
        else:
            sign = slip_sign(mode)
            offset = self.law.offset(sign)
        res[r_lam] -= p * (self._coefficient(w, sign) - offset)

    def _linear_part(self, mode: Mode) -> np.ndarray | CSRProduct:
        """A_mode of :meth:`residual`: ∂F/∂y at y = 0 and cj = 0 in ``mode``.

        At y = 0 every state-dependent Jacobian entry vanishes (they carry a factor w, p
        or λ) except the friction law's −F(0) p, whose F0·sign p is indeed linear; the
        rest of the law, the wear and the frictional heat are the residual's scalars.
        """
        values = self.jacobian_values(0.0, np.zeros(self.layout.size), 0.0, mode)
        size = self.layout.size
        if not self._A_dense:  # CSR in the pattern's row order, known once per grid
            import scipy.sparse as sp

            indptr, indices, order = self._csr
            return CSRProduct(sp.csr_matrix((values[order], indices, indptr),
                                            shape=(size, size)))
        A = np.zeros((size, size))
        A[self.jac_rows, self.jac_cols] = values  # (the pattern has no duplicates)
        return A

    # --- Jacobian ----------------------------------------------------------------------
    def _build_pattern(self) -> None:
        # the pattern depends on the grid and the wear law's form only: one per process
        pattern = _jacobian_pattern(self.mesh.n_cells, self.params.wear_kappa != 0.0)
        self.__dict__.update(pattern)
        # constant parts of the heat block
        self._th_low, self._th_diag, self._th_up = self.heat.rate_jacobian_bands()
        self._jac_values = np.zeros(self.jac_rows.size)
        self._constants: dict[Mode, np.ndarray] = {}

    @property
    def sparsity(self) -> sp.csc_matrix:
        """The Jacobian's pattern (the union over the modes) as a sparse matrix of ones."""
        import scipy.sparse as sp

        size = self.layout.size
        return sp.csc_matrix((np.ones(self.jac_rows.size), (self.jac_rows, self.jac_cols)),
                             shape=(size, size))

    def entry(self, row: int, column: int) -> int:
        """The position of the Jacobian entry (``row``, ``column``) in the pattern
        (:attr:`jac_rows`, :attr:`jac_cols`); KeyError if it is not in the pattern."""
        return self._position[(row, column)]

    def _constant_values(self, mode: Mode) -> np.ndarray:
        """The entries of ∂F/∂y in ``mode`` that depend on neither y nor cj (the state-
        dependent ones, set by :meth:`jacobian_values`, are 0 here)."""
        pr, heat, lay = self.params, self.heat, self.layout
        n_last, ts, p, lam = THETA0 + self._n - 1, lay.theta_s, lay.p, lay.lam
        J = np.zeros(self.jac_rows.size)
        constant = {
            (PHI1, W): -1.0, (PHI1, OMEGA2): -1.0,  # φ̇1 − (w + ω2)
            (PHI2, OMEGA2): -1.0,  # φ̇2 − ω2
            (OMEGA2, OMEGA2): 2.0 * pr.h, (OMEGA2, lam): -pr.epsilon, (OMEGA2, PHI2): 1.0,
            (W, lam): pr.a_M + pr.epsilon, (W, OMEGA2): -2.0 * pr.h, (W, PHI2): -1.0,
            (n_last, ts): heat.rate_factor[-1] * pr.Bi,  # the surface flux into cell N
            (ts, n_last - 1): heat.c_Nm1, (ts, n_last): heat.c_N, (ts, ts): heat.c_s + pr.Bi,
            (p, p): 1.0,
        }
        if mode is Mode.SEPARATED:
            constant[(lam, lam)] = 1.0  # λ = 0
        else:
            constant[(p, UZ)] = 1.0  # p − (Σ V_i θ_i − u_z)
            J[self._s_p_volumes] = -self.mesh.volumes
            if mode is Mode.STICK:  # the moment balance of the stuck pair
                constant.update({(lam, lam): pr.a_M + pr.epsilon, (lam, OMEGA2): -2.0 * pr.h,
                                 (lam, PHI2): -1.0})
            else:  # λ − F(w) p: its linear part here, the rest in jacobian_values
                constant[(lam, lam)] = 1.0
        J[_positions(self._n, self._wear_theta, tuple(constant))] = list(constant.values())
        J[self._s_th_diag] = -self._th_diag
        J[self._s_th_low] = -self._th_low
        J[self._s_th_up] = -self._th_up
        return J

    def jacobian_values(self, t: float, y: np.ndarray, cj: float,
                        mode: Mode | None = None) -> np.ndarray:
        """∂F/∂y + cj ∂F/∂ẏ at the pattern entries (``jac_rows``, ``jac_cols``) in ``mode``
        (default: the current one).

        The constant entries of the mode (:meth:`_constant_values`, built once per mode)
        plus cj on the differential unknowns' diagonal, plus the few entries that depend
        on the state: the wear rate's (4), the frictional heat γ λ w's of (11) and, in
        slip, the friction law's (22). The values are written into one buffer, which the
        next call overwrites.
        """
        if mode is None:
            mode, sign = self._mode, self._sign
        else:
            mode = Mode(mode)
            sign = slip_sign(mode)
        base = self._constants.get(mode)
        if base is None:
            base = self._constants[mode] = self._constant_values(mode)
        J = self._jac_values
        np.add(base, cj * self._mass, out=J)
        w, ts, p, lam = y.item(W), *y[self.layout.theta_s:].tolist()
        _, dw, dp, dth = self._wear(mode, w, p, ts)
        gw, glam = self._gamma * w, self._gamma * lam
        rf = self._surface_rate_factor
        J[self._i_state] = (-dw, -dp, -rf * gw, -rf * glam, -gw, -glam)
        if self._wear_theta:
            J[self._s_wear_theta] = -dth
        if mode is Mode.SLIP_FORWARD or mode is Mode.SLIP_BACKWARD:
            J[self._i_friction] = (-self.law.coefficient(w, sign), -p * self.law.slope(w))
        return J

    def jacobian_dense(self, t, y, yp, res, cj, JJ) -> None:
        """IDA ``jacfn`` for the dense solver: JJ is the 2-D matrix (zeros off the pattern)."""
        JJ[self.jac_rows, self.jac_cols] = self.jacobian_values(t, y, cj)

    def jacobian_matrix(self, t: float, y: np.ndarray, cj: float,
                        mode: Mode | None = None) -> sp.csc_matrix:
        """∂F/∂y + cj ∂F/∂ẏ in ``mode`` (default: the current one) as a sparse matrix (for
        analysis and tests)."""
        import scipy.sparse as sp

        size = self.layout.size
        return sp.csc_matrix((self.jacobian_values(t, y, cj, mode).copy(),
                              (self.jac_rows, self.jac_cols)), shape=(size, size))

    # --- root functions ------------------------------------------------------------------
    def events(self, t: float, y: np.ndarray, yp: np.ndarray, ev: np.ndarray) -> None:
        """IDA ``eventsfn``: the switching functions of the mode (:mod:`shaftpad.model.hybrid`).

        They read the state y only (``yp`` is not used)."""
        mode = self._mode
        p, lam = y.item(self._i_p), y.item(self._i_lam)
        gap = p if mode is not Mode.SEPARATED else self.gap(y)  # p is the gap in contact
        ev[:N_EVENTS] = self._switching(mode, y.item(W), p, lam, gap)

    def switch_state(self, t: float, y: np.ndarray) -> SwitchState:
        """The state view the hybrid rules read, at (t, y)."""
        gap = self.gap(y)
        return SwitchState(t, y.item(W), y.item(self._i_p), y.item(self._i_lam), gap,
                           self._separated_gap_rate(t, y, gap), y.item(PHI2), y.item(OMEGA2))

    def separated_gap_rate(self, t: float, y: np.ndarray) -> float:
        """d/dτ (Σ V_i θ_i − u_z) if the bodies were apart at (t, y): −ω̃ Bi (θ_s − h_T)
        summed through the cells (no frictional heat, no wear). The rates are those of the
        separated mode's consistent state (:meth:`rates`); the current mode is kept."""
        return self._separated_gap_rate(t, y, self.gap(y))

    def _separated_gap_rate(self, t: float, y: np.ndarray, gap: float) -> float:
        _, yp = self._rates(t, y, Mode.SEPARATED, gap)
        return float(yp[self._theta] @ self._volumes - yp[UZ])

    # --- consistent states -----------------------------------------------------------------
    def consistent(self, t: float, y: np.ndarray, mode: Mode) -> tuple[np.ndarray, np.ndarray]:
        """Set the mode to ``mode`` (the next segment's) and return (y, ẏ) consistent with it
        at time t (:meth:`rates`)."""
        self.mode = mode
        return self._rates(t, y, self._mode, self.gap(y))

    def rates(self, t: float, y: np.ndarray, mode: Mode) -> tuple[np.ndarray, np.ndarray]:
        """(y, ẏ) consistent with ``mode`` at time t; the current mode is not changed.

        The differential unknowns are kept; w, p and λ are those of
        :meth:`HybridModel.restart` (w = 0 in stick), θ_s is solved from the Robin condition
        (11) in closed form; ẏ of the differential unknowns is F(τ, y, 0) in ``mode`` with
        the sign changed, and ṗ = Σ V_i θ̇_i − u̇_z in contact.
        """
        return self._rates(t, y, Mode(mode), self.gap(y))

    def _rates(self, t: float, y: np.ndarray, mode: Mode,
               gap: float) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`rates` with the gap of y (:meth:`gap`) given."""
        y = np.array(y, dtype=float)
        mech = self._rest(mode, t, y.item(W), gap, y.item(PHI2), y.item(OMEGA2))
        k = self._n_differential  # θ_s, p, λ follow: the algebraic unknowns
        y[W], y[self._i_p], y[self._i_lam] = mech.w, mech.p, mech.lam
        # γ λ w with the stored values (a float's round trip through y keeps it)
        y[k] = self.heat.surface_temperature(y[self._theta], self._gamma * mech.lam * mech.w,
                                             float(h_T(t, self._delta)))
        # −ẏ = F(τ, y, 0) in ``mode``: A_mode y and the scalar terms, as residual() forms them
        res = np.empty_like(y)
        A = self._linear_for(mode)
        if self._A_dense:
            A.dot(y, out=res)
        else:
            A(y, res)
        theta_s, p, lam = y[k:].tolist()
        self.add_sources(t, res, y.item(W), p, lam, theta_s, self._source_rows, mode)
        yp = np.negative(res, out=res)
        yp[k:] = 0.0
        if mode.in_contact:
            yp[self._i_p] = yp[self._theta] @ self._volumes - yp[UZ]
        return y, yp

    def close_friction(self, times: np.ndarray, rows: np.ndarray) -> None:
        """Set λ in interpolated output rows (``rows`` at ``times``) from its equation.

        Interpolation keeps the linear constraints (p = Σ V_i θ_i − u_z; p = λ = 0 when
        separated) but not the nonlinear friction law, whose slope is 2F0/ε0 inside the
        regularised band: λ of :meth:`HybridModel.friction_force` is imposed row by row, so
        that |λ| ≤ F0 p holds in every stick row to round-off.
        """
        rows[:, self._i_lam] = self.model.friction_force(self._mode, times, rows[:, W],
                                                         rows[:, self._i_p], rows[:, PHI2],
                                                         rows[:, OMEGA2])

    def state_vector(self, state: HybridState) -> np.ndarray:
        """y of a full state (its algebraic unknowns are set by :meth:`consistent`)."""
        if state.theta.shape != (self._n,):
            raise ValueError(f"the state has {state.theta.size} temperature cells, the mesh "
                             f"{self._n}")
        y = np.zeros(self.layout.size)
        y[[PHI1, PHI2, OMEGA2, W, UZ]] = (state.phi1, state.phi2, state.omega2, state.w,
                                          state.wear)
        y[self.layout.theta] = state.theta
        return y

    def hybrid_state(self, t: float, y: np.ndarray, mode: Mode) -> HybridState:
        """The full state of y at τ = t in ``mode``."""
        return HybridState(float(t), mode, float(y[PHI1]), float(y[PHI2]), float(y[OMEGA2]),
                           float(y[W]), float(y[UZ]), np.array(y[self.layout.theta]))


@functools.lru_cache(maxsize=64)
def _positions(n: int, wear_theta: bool, entries: tuple[tuple[int, int], ...]) -> np.ndarray:
    """The positions in the pattern of ``entries`` (row, column) (the same few lists for
    every DAE of ``n`` cells: one per mode)."""
    position = _jacobian_pattern(n, wear_theta)["_position"]
    positions = np.array([position[rc] for rc in entries])
    positions.flags.writeable = False
    return positions


@functools.lru_cache(maxsize=16)
def _jacobian_pattern(n: int, wear_theta: bool) -> dict[str, Any]:
    """The Jacobian pattern of :class:`ShaftPadDAE` for ``n`` cells (``wear_theta``: the
    wear rate depends on θ_s): the attributes that depend on neither the parameters nor the
    mode, shared read-only by every DAE of that size."""
    lay = Layout(n)
    t0, ts, p, lam = THETA0, lay.theta_s, lay.p, lay.lam
    rows: list[np.ndarray] = []
    cols: list[np.ndarray] = []

    def block(r, c) -> slice:
        r, c = np.broadcast_arrays(np.atleast_1d(r), np.atleast_1d(c))
        start = sum(a.size for a in rows)
        rows.append(r.ravel())
        cols.append(c.ravel())
        return slice(start, start + r.size)

    out: dict[str, Any] = {}
    block([PHI1, PHI1, PHI1, PHI2, PHI2, OMEGA2, OMEGA2, OMEGA2, W, W, W, W, UZ, UZ, UZ],
          [PHI1, W, OMEGA2, PHI2, OMEGA2, OMEGA2, lam, PHI2, W, lam, OMEGA2, PHI2, UZ, W, p])
    # the wear rate depends on θ_s only for κ ≠ 0: Archard's pattern stays as it was
    out["_wear_theta"] = wear_theta
    out["_s_wear_theta"] = block(UZ, ts) if wear_theta else slice(0, 0)
    i = np.arange(n)
    out["_s_th_diag"] = block(t0 + i, t0 + i)
    out["_s_th_low"] = block(t0 + i[1:], t0 + i[:-1])
    out["_s_th_up"] = block(t0 + i[:-1], t0 + i[1:])
    block(t0 + n - 1, [ts, lam, W])
    block(ts, [t0 + n - 2, t0 + n - 1, ts, lam, W])
    s_p = block(p, np.concatenate([[p, UZ], t0 + i]))
    block(lam, [lam, p, W, OMEGA2, PHI2])
    jac_rows, jac_cols = np.concatenate(rows), np.concatenate(cols)
    for a in (jac_rows, jac_cols):
        a.flags.writeable = False
    nnz, size = jac_rows.size, lay.size
    if np.unique(jac_rows * size + jac_cols).size != nnz:
        raise AssertionError("duplicate entries in the Jacobian pattern")
    #: position in the pattern of each (row, column) entry
    position = {(int(r), int(c)): k for k, (r, c) in enumerate(zip(jac_rows, jac_cols,
                                                                   strict=True))}
    entry = position.__getitem__
    #: the pressure row's −V_i, on the cell temperatures
    out["_s_p_volumes"] = slice(entry((p, t0)), s_p.stop)
    #: ∂F/∂ẏ at the pattern entries: 1 on the differential unknowns' diagonal
    mass = np.zeros(nnz)
    mass[[entry((k, k)) for k in (PHI1, PHI2, OMEGA2, W, UZ)]] = 1.0
    mass[out["_s_th_diag"]] = 1.0
    mass.flags.writeable = False
    #: the state-dependent entries: u_z row (w, p); θ_N and θ_s rows (λ, w); λ row (p, w)
    out["_i_state"] = [entry((UZ, W)), entry((UZ, p)), entry((t0 + n - 1, lam)),
                       entry((t0 + n - 1, W)), entry((ts, lam)), entry((ts, W))]
    out["_i_friction"] = [entry((lam, p)), entry((lam, W))]
    #: the pattern as CSR: row pointers, column indices, and the entries' order in it
    order = np.lexsort((jac_cols, jac_rows))
    indptr = np.concatenate([[0], np.cumsum(np.bincount(jac_rows, minlength=size))])
    out["_csr"] = (indptr, jac_cols[order], order)
    out.update(jac_rows=jac_rows, jac_cols=jac_cols, _position=position, _mass=mass)
    return out
