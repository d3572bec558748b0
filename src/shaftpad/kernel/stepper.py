"""The Green's-function (kernel) stepper: the implicit step of (17)–(19) with the kernels of
:mod:`shaftpad.kernel.kernels`, driven by the hybrid rules of :mod:`shaftpad.model.hybrid`.

**Modes and events** follow the FV path (:mod:`shaftpad.fv.driver`): slip ends at w = 0 (stick
if |λ_st| ≤ F0 p, else slip in the sign of λ_st); stick ends when |λ_st| reaches F0 p;
separation at p = 0; re-contact when ∫θ r dr − u_z rises through 0. Events are located by
Brent's method on the step size, to :data:`EVENT_XTOL`.

**Bounded work and failures** follow :mod:`shaftpad.model.switching` and the FV driver. Every stop
raises a :class:`SimulationError` subclass whose ``partial`` is the run and whose ``dataset``
holds every row computed so far plus the last state reached, with
``status = "failed: <message>"``:

* at most ``max_events`` switches (:class:`TooManyEventsError`) and the dense-switching rule
  (:class:`ChatteringError`), both counted by :class:`SwitchBook`;
* at most ``max_steps`` accepted steps over the whole run, a step ended at an event included
  (:class:`TooManyStepsError`); rejected trial steps are bounded too, by :data:`MIN_STEP`;
* thermal runaway, the frictional thermoelastic instability: the pressure of an accepted
  state exceeds :data:`RUNAWAY_PRESSURE` → :class:`ThermalRunawayError`; the last row kept
  is that first state beyond the bound;
* the step size falling below :data:`MIN_STEP` (the implicit step (17) fails to converge, or
  the error test cannot be met) → :class:`SimulationError`. A step with a non-finite state
  or error estimate is rejected, so no NaN reaches the output.
"""

from __future__ import annotations

import dataclasses
import math
import time as _time
from collections.abc import Callable, Collection
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from shaftpad.kernel.kernels import HeatKernel
from shaftpad.model.errors import (
    NumericalOverflowError,
    SimulationError,
    ThermalRunawayError,
    TooManyStepsError,
    large_parameters,
    overflow_error,
)
from shaftpad.model.forcing import h_M, h_T, h_T_rate
from shaftpad.model.hybrid import DIRECTIONS, SLOTS, TERMINAL, HybridModel, SwitchState
from shaftpad.model.modes import Mode, slip_sign
from shaftpad.model.parameters import ParameterError, Parameters
from shaftpad.model.run import RUNAWAY_PRESSURE, RunRecord, RunResult, output_times

__all__ = [
    "DEFAULT_MODES",
    "DEFAULT_STEP",
    "KernelState",
    "KernelStepper",
    "integrate_kernel",
]

#: number of kernel modes M (truncation error in p ~ 1e-12, at the surface ~ 1e-9)
DEFAULT_MODES = 100
#: the largest time step (the steps adapt to rtol, atol of the parameter set below it)
DEFAULT_STEP = 0.05
#: first trial step and the smallest step allowed
INITIAL_STEP = 1e-4
MIN_STEP = 1e-14
#: absolute accuracy of an event time (Brent's method on the step size)
EVENT_XTOL = 1e-12
#: Newton iteration limits of the implicit step
NEWTON_TOL = 1e-13
NEWTON_MAXITER = 30


# --- the state and one implicit step -------------------------------------------------------


@dataclass
class KernelState:
    """Everything at one instant: mechanics, pressure, force, boundary input, accumulators."""

    t: float
    phi1: float
    phi2: float
    omega2: float
    w: float
    uz: float
    p: float
    lam: float
    g: float
    gap: float
    a: np.ndarray
    g_slope: float = 0.0


class _NewtonFailure(ArithmeticError):
    """The implicit step did not converge (the step is rejected and retried smaller)."""


class KernelStepper:
    """One run of the kernel solver from rest: the implicit step, root location, output
    rows; what happens at a root is the :class:`HybridModel`'s."""

    def __init__(self, params: Parameters, n_modes: int = DEFAULT_MODES,
                 step: float = DEFAULT_STEP, model: HybridModel | None = None,
                 observer: Callable[[KernelState, Mode], None] | None = None) -> None:
        """``observer(state, mode)``, if given, sees a copy of every accepted state and of
        every state after a switch, with the mode it belongs to."""
        _check_settings(n_modes, step)
        self.observer = observer
        self.params = params
        self.model = model if model is not None else HybridModel(params)
        self.law = self.model.law
        self.kernel = HeatKernel(params.Bi, params.omega_tilde, n_modes)
        self.step_max = step
        self.mode = Mode.SLIP_FORWARD
        self.label = Mode.SLIP_FORWARD
        self._cache: dict[float, tuple[np.ndarray, np.ndarray, np.ndarray, float, float]] = {}
        self.record = RunRecord(params, chatter_count=self.model.chatter_count,
                                chatter_dwell=self.model.chatter_dwell)
        #: the two-way switching functions whose root the next step starts on
        self.resting: set[str] = set()
        self.n_restarts = 0
        self.n_steps = 0
        #: accepted steps (the ones that ``max_steps`` bounds), a step ended at an event too
        self.n_accepted = 0
        #: the latest accepted (or switched) state: kept as the last row if a run stops
        self.front: KernelState | None = None
        self.n_rejected = 0
        self.n_newton = 0
        #: the wear law (4) depends on θ_s only for κ ≠ 0; then θ(1) = ω̃ a·c + T1 g − T2 ġ
        self._wear_theta = params.wear_kappa != 0.0
        surface = np.array([1.0])
        self._surface_c = self.kernel.surface_weights
        self._surface_tails = tuple(float(t[0]) for t in self.kernel.radial_tails(surface))

    # friction in the current mode ------------------------------------------------------
    def friction(self, w: float) -> tuple[float, float]:
        """(F(w), F'(w)) of the law on the current slip branch."""
        return (float(self.law.coefficient(w, slip_sign(self.mode))), float(self.law.slope(w)))

    def surface_temperature(self, y: KernelState) -> float:
        """θ(1, τ) of (19) at y, as :meth:`result` computes it (0 at τ = 0)."""
        if y.t == 0.0:
            return 0.0
        t1, t2 = self._surface_tails
        return (self.params.omega_tilde * float(self._surface_c @ y.a) + t1 * y.g
                - t2 * y.g_slope)

    def wear_pressure(self, w: float, n_free: float, theta_s: float, p: float, hs: float
                      ) -> tuple[float, float, float, float, float]:
        """(p, u̇_z, ∂u̇_z/∂w, ∂u̇_z/∂p, ∂u̇_z/∂θ_s) with p + hs u̇_z(w, p, θ_s) = ``n_free``:
        the trapezoidal wear (18) inside (17), solved by Newton from ``p`` (one step for the
        laws linear in p, n = 1), the rate from :meth:`HybridModel.wear_speed`."""
        wear, mode = self.model.wear_speed, self.mode
        for _ in range(NEWTON_MAXITER):
            rate, _, dp, _ = wear(mode, w, p, theta_s)
            step = (p + hs * rate - n_free) / (1.0 + hs * dp)
            p -= step
            if abs(step) <= NEWTON_TOL * (1.0 + abs(p)):
                return (p, *wear(mode, w, p, theta_s))
        raise _NewtonFailure("the wear pressure did not converge")

    def weights(self, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float]:
        cached = self._cache.get(s)
        if cached is None:
            E, A, B = self.kernel.weights(s)
            beta = (self.params.omega_tilde * float(self.kernel.pressure_weights @ B)
                    + self.kernel.tail_p)
            cached = (E, A, B, beta, 0.0)
            if len(self._cache) > 16:
                self._cache.clear()
            self._cache[s] = cached
        return cached

    def take_step(self, y: KernelState, s: float) -> KernelState:
        """Advance ``y`` by ``s`` in the current mode (trapezoidal mechanics + exact modes)."""
        pr, mode = self.params, self.mode
        t1 = y.t + s
        E, A, B, beta, _ = self.weights(s)
        a_pred = E * y.a + A * y.g
        wt = pr.omega_tilde
        gap0 = wt * float(self.kernel.pressure_weights @ a_pred)  # without the new input
        hm1, ht1 = float(h_M(t1, pr.delta)), float(h_T(t1, pr.delta))
        hm0 = float(h_M(y.t, pr.delta))
        # pad (15) by the trapezoidal rule: (φ2, ω2)_{n+1} = X0 + λ_{n+1} Xλ
        hs = 0.5 * s
        det = 1.0 + pr.h * s + hs * hs
        r_phi = y.phi2 + hs * y.omega2
        r_om = y.omega2 + hs * (-y.phi2 - 2.0 * pr.h * y.omega2 + pr.epsilon * y.lam)
        x0_phi = ((1.0 + pr.h * s) * r_phi + hs * r_om) / det
        x0_om = (-hs * r_phi + r_om) / det
        xl_phi = hs * pr.epsilon * hs / det
        xl_om = hs * pr.epsilon / det
        pad0 = pr.epsilon * y.lam - 2.0 * pr.h * y.omega2 - y.phi2
        f0 = pr.a_M * (pr.m0 * hm0 - y.lam) - pad0
        if mode is Mode.STICK or (mode is Mode.SEPARATED):
            if mode is Mode.STICK:
                rhs = pr.a_M * pr.m0 * hm1 + 2.0 * pr.h * x0_om + x0_phi
                lam = rhs / (pr.a_M + pr.epsilon - 2.0 * pr.h * xl_om - xl_phi)
            else:
                lam = 0.0
            phi2, omega2 = x0_phi + lam * xl_phi, x0_om + lam * xl_om
            if mode is Mode.STICK:
                w = 0.0
            else:
                pad1 = -2.0 * pr.h * omega2 - phi2
                w = y.w + hs * (f0 + pr.a_M * pr.m0 * hm1 - pad1)
            g1 = pr.Bi * ht1
            uz = y.uz
            gap = gap0 + beta * g1 - uz
            p = gap if mode is Mode.STICK else 0.0
        else:
            # slip: w_{n+1} = W0 + W1 λ, p_{n+1} = N(λ)/D(λ); solve λ − F(w) p = 0 (Newton)
            q0 = -2.0 * pr.h * x0_om - x0_phi
            q1 = pr.epsilon - 2.0 * pr.h * xl_om - xl_phi
            W0 = y.w + hs * (f0 + pr.a_M * pr.m0 * hm1 - q0)
            W1 = -hs * (pr.a_M + q1)
            # θ_s at t1 is affine in the new input, θ_s = S0 + S1 g1 (for κ ≠ 0 only)
            S0 = S1 = theta0 = 0.0
            if self._wear_theta:
                t1_tail, t2_tail = self._surface_tails
                c = self._surface_c
                S0 = pr.omega_tilde * float(c @ a_pred)
                S1 = pr.omega_tilde * float(c @ B) + t1_tail
                if s > 0:  # ġ = (g1 − g)/s, as in the output rows; a zero step keeps ġ
                    S0, S1 = S0 + t2_tail * y.g / s, S1 - t2_tail / s
                else:
                    S0 -= t2_tail * y.g_slope
                theta0 = self.surface_temperature(y)
            rate0 = self.model.wear_speed(mode, y.w, y.p, theta0)[0]
            C0 = gap0 + beta * pr.Bi * ht1 - y.uz - hs * rate0
            lam, p = y.lam, y.p
            for _ in range(NEWTON_MAXITER):
                self.n_newton += 1
                w = W0 + W1 * lam
                dg = pr.gamma * (w + lam * W1)  # d g1 / dλ
                theta1 = S0 + S1 * (pr.Bi * ht1 + pr.gamma * lam * w)
                p, _, r_w, r_p, r_th = self.wear_pressure(
                    w, C0 + beta * pr.gamma * lam * w, theta1, p, hs)
                dp = (beta * dg - hs * (r_w * W1 + r_th * S1 * dg)) / (1.0 + hs * r_p)
                F, dF = self.friction(w)
                res = lam - F * p
                jac = 1.0 - dF * W1 * p - F * dp
                delta = res / jac
                lam -= delta
                if abs(delta) <= NEWTON_TOL * (1.0 + abs(lam)):
                    break
            else:
                raise _NewtonFailure(t1)
            w = W0 + W1 * lam
            g1 = pr.Bi * ht1 + pr.gamma * lam * w
            p, rate1, *_ = self.wear_pressure(w, C0 + beta * pr.gamma * lam * w,
                                              S0 + S1 * g1, p, hs)
            phi2, omega2 = x0_phi + lam * xl_phi, x0_om + lam * xl_om
            uz = y.uz + hs * (rate0 + rate1)
            gap = p
        phi1 = y.phi1 + hs * (y.w + y.omega2 + w + omega2)
        a = a_pred + B * g1
        self.n_steps += 1
        return KernelState(t1, phi1, phi2, omega2, w, uz, p, lam, g1, gap, a,
                      (g1 - y.g) / s if s > 0 else y.g_slope)

    def advance(self, y: KernelState, s: float) -> tuple[KernelState, float]:
        """One step by step doubling: (the extrapolated state, its scaled error estimate).

        Two trapezoidal half steps y_h and one full step y_f; the local error of y_h is
        (y_h − y_f)/3 (second-order scheme), measured against rtol |y| + atol on φ2, ω2, w,
        p and u_z. The returned state is the local Richardson extrapolation
        y_h + (y_h − y_f)/3 (accumulators included), made consistent again (p = gap, λ, g).
        """
        try:
            y_f = self.take_step(y, s)
            y_m = self.take_step(y, 0.5 * s)
            y_h = self.take_step(y_m, s - 0.5 * s)
        except _NewtonFailure:
            return y, math.inf
        rtol, atol = self.params.rtol, self.params.atol
        err = 0.0
        for name in ("phi2", "omega2", "w", "p", "uz"):
            vh, vf = getattr(y_h, name), getattr(y_f, name)
            err = max(err, abs(vh - vf) / (3.0 * (atol + rtol * max(abs(vh), abs(vf)))))
        ext = KernelState(y_h.t, *(
            (4.0 * getattr(y_h, n) - getattr(y_f, n)) / 3.0
            for n in ("phi1", "phi2", "omega2", "w", "uz", "p", "lam", "g", "gap")),
            (4.0 * y_h.a - y_f.a) / 3.0, y_h.g_slope)
        return self.close(ext), err

    def close(self, y: KernelState) -> KernelState:
        """Make w, p, λ consistent with the current mode (:meth:`HybridModel.restart`) and
        the boundary input g of (11) with them."""
        pr = self.params
        mech = self.model.restart(self.mode, y.t, y.w, y.gap, y.phi2, y.omega2)
        y.w, y.p, y.lam = mech.w, mech.p, mech.lam
        y.g = pr.Bi * float(h_T(y.t, pr.delta)) + pr.gamma * y.lam * y.w
        return y

    # events ----------------------------------------------------------------------------
    def event_values(self, y: KernelState) -> tuple[float, ...]:
        """The switching functions of the current mode (:meth:`HybridModel.switching_values`)."""
        return self.model.switching_values(self.mode, y.w, y.p, y.lam, y.gap)

    def separated_gap_rate(self, y: KernelState) -> float:
        """d/dτ (∫θ r dr − u_z) if the bodies were apart at y (boundary input Bi h_T only):
        ω̃ Σ b_m (g_apart − κ_m a_m) + (tail) Bi ḣ_T, from (17) with da_m/dτ = g − κ_m a_m."""
        pr, k = self.params, self.kernel
        g_apart = pr.Bi * float(h_T(y.t, pr.delta))
        return float(pr.omega_tilde * (k.pressure_weights @ (g_apart - k.rates * y.a))
                     + k.tail_p * pr.Bi * float(h_T_rate(y.t, pr.delta)))

    def switch_state(self, y: KernelState) -> SwitchState:
        """The state view the hybrid rules read, at y."""
        return SwitchState(y.t, y.w, y.p, y.lam, y.gap, self.separated_gap_rate(y), y.phi2,
                           y.omega2)

    def locate(self, y0: KernelState, s: float, e0: tuple[float, ...],
               e1: tuple[float, ...]) -> tuple[list[str], KernelState] | None:
        """The earliest root in (0, s] of the switching functions, by their directions, with
        every slot whose root lies within :data:`EVENT_XTOL` of it.

        A two-way function (a band crossing) whose root the step starts on is not looked at
        again in that step, as IDA does after a root.

        A function that starts at 0 exactly is not armed (a stick entered with p = λ_st = 0
        whose |λ_st| then outgrows F0 p): one beyond ``atol`` on its firing side after a step
        that began unarmed is taken as a root at the start of the step, since the mode held
        there was wrong.
        """
        found: list[tuple[float, str]] = []
        for i, name in enumerate(SLOTS):
            v0, v1 = e0[i], e1[i]
            if DIRECTIONS[i] == 0:
                if name in self.resting:  # the step starts on this root, just handled
                    continue
                crossed = (v0 < 0.0 < v1) or (v0 > 0.0 > v1) or (v0 != 0.0 and v1 == 0.0)
                if not crossed:
                    continue
            elif v0 <= 0.0 and v1 < -self.params.atol:
                found.append((0.0, name))
                continue
            elif not (v0 > 0.0 and v1 <= 0.0):
                continue

            def fun(x: float, i: int = i) -> float:
                return self.event_values(self.advance(y0, x)[0])[i]

            root = s if v1 == 0.0 else brentq(fun, 0.0, s, xtol=EVENT_XTOL,
                                               rtol=4 * np.finfo(float).eps)
            found.append((root, name))
        if not found:
            return None
        first = min(root for root, _ in found)
        fired = [name for root, name in found if root <= first + EVENT_XTOL]
        return fired, self.advance(y0, first)[0]

    # mode decisions --------------------------------------------------------------------
    def consistent(self, y: KernelState, mode: Mode) -> KernelState:
        """Set the mode and make the state consistent with it at y.t."""
        self.mode = mode
        return self.close(y)

    def switch(self, fired: Collection[str], y: KernelState) -> KernelState:
        """Apply the roots ``fired`` found at y: the model's transition, or a relabel."""
        before = self.label
        self.resting = set(fired)
        terminal = [name for name in fired if TERMINAL[SLOTS.index(name)]]
        if not terminal:
            if self.model.set_valued or self.mode is Mode.SEPARATED:
                return y
            self.label = self.model.relabel(fired, self.switch_state(y))
        else:
            step = self.model.transition(self.mode, terminal, self.switch_state(y))
            if step.zero_slip:
                y.w = 0.0
            y = self.consistent(y, step.mode)
            self.n_restarts += 1
            if not step.switched:
                self.record.book.count_dwell(y.t)
            self.label = self.model.label(self.mode, y.w)
        self.front = y
        self.observe(y)
        if self.label is not before:
            self.record.switch(y.t, before, self.label)
        self.keep(y)
        return y

    def observe(self, y: KernelState) -> None:
        if self.observer is not None:
            self.observer(dataclasses.replace(y), self.mode)

    def keep(self, y: KernelState) -> None:
        """Add an output row (a row at the time of the last one replaces it)."""
        self.record.append(y.t, y, self.label)

    def accept(self, y: KernelState) -> KernelState:
        """Count an accepted step ending at ``y``; the runaway rule of the module docstring."""
        self.n_accepted += 1
        self.front = y
        self.observe(y)
        if y.p > RUNAWAY_PRESSURE:
            raise ThermalRunawayError(
                f"thermal runaway at τ = {y.t:.6g}: pressure p = {y.p:.4g} exceeds "
                f"{RUNAWAY_PRESSURE:g} (frictional thermoelastic instability; "
                "reduce 'gamma' or the sliding speed)")
        return y

    # the run ---------------------------------------------------------------------------
    def run(self, r: np.ndarray) -> RunResult:
        """Integrate from rest over the output grid; rows at every output time and switch,
        θ evaluated at the radii ``r``.

        Adaptive steps (:meth:`advance`), never longer than ``step_max`` and landing on every
        output time; the step size follows the usual rule s · 0.9 err^(−1/3), bounded. A
        stop (:class:`SimulationError`) keeps the last state reached as the final row, and
        its ``partial`` is the result so far.
        """
        start = _time.perf_counter()
        try:
            self._integrate()
        except ArithmeticError as exc:
            t = self.front.t if self.front is not None else 0.0
            raise overflow_error(self.params, t, exc) from None
        except NumericalOverflowError:  # bad input: no partial result
            raise
        except SimulationError as exc:
            if self.front is not None:
                self.keep(self.front)
            self.record.status = f"failed: {exc}"
            self.record.wall_time = _time.perf_counter() - start
            exc.partial = self.result(r)
            raise
        self.record.wall_time = _time.perf_counter() - start
        return self.result(r)

    def _integrate(self) -> None:
        pr = self.params
        y = KernelState(0.0, pr.phi1_0, 0.0, 0.0, pr.omega1_0, 0.0, 0.0, 0.0, 0.0, 0.0,
                   np.zeros(self.kernel.n_accumulators))
        y = self.consistent(y, self.model.initial_mode(pr.omega1_0))
        self.label = self.model.label(self.mode, y.w)
        self.keep(y)
        self.front = y
        s_try = min(self.step_max, INITIAL_STEP)
        for t_out in output_times(pr)[1:]:
            while y.t < t_out:
                if self.n_accepted >= pr.max_steps:
                    raise TooManyStepsError(
                        f"more than max_steps = {pr.max_steps} kernel steps by τ = "
                        f"{y.t:.6g}; raise 'max_steps' or check the parameters")
                remaining = t_out - y.t
                s = min(s_try, self.step_max)
                if s >= remaining * (1.0 - 1e-12):
                    s = remaining
                elif s > 0.5 * remaining:
                    s = 0.5 * remaining
                y1, err = self.advance(y, s)
                if not (math.isfinite(err) and math.isfinite(y1.p) and math.isfinite(y1.lam)):
                    err = math.inf  # a non-finite state: reject, retry smaller
                if err > 1.0:
                    self.n_rejected += 1
                    s_try = s * (0.25 if math.isinf(err) else max(0.2, 0.9 * err ** (-1 / 3)))
                    if s_try < MIN_STEP and large_parameters(pr):
                        raise overflow_error(pr, y.t, "no step size gives a finite state")
                    if s_try < MIN_STEP:
                        raise SimulationError(
                            f"kernel solver: step size {s_try:.3g} below {MIN_STEP:g} at "
                            f"τ = {y.t:.6g} in mode {self.mode.label}")
                    continue
                if s == remaining:
                    y1.t = t_out  # exactly on the output grid
                s_try = s * min(4.0, max(0.2, 0.9 * (err + 1e-12) ** (-1.0 / 3.0)))
                hit = self.locate(y, y1.t - y.t, self.event_values(y), self.event_values(y1))
                if hit is not None:
                    fired, y_root = hit
                    self.accept(y_root)
                    y = self.switch(fired, y_root)
                    continue
                y = self.accept(y1)
                self.resting = set()
                label = self.model.label(self.mode, y.w)
                if label is not self.label:
                    # a crossing of the band missed by the root test: relabel here
                    self.record.switch(y.t, self.label, label)
                    self.label = label
            self.keep(y)

    def result(self, r: np.ndarray) -> RunResult:
        """The rows so far as a :class:`RunResult`, θ from (19) at the radii ``r``."""
        pr, kernel, rows = self.params, self.kernel, self.record.rows
        n = len(rows)
        col = {name: np.array([getattr(y, name) for y in rows], dtype=float) for name in
               ("phi1", "phi2", "omega2", "w", "uz", "p", "lam", "g", "g_slope")}
        a = np.vstack([y.a for y in rows]) if n else np.zeros((0, kernel.n_accumulators))
        r_all = np.append(np.asarray(r, dtype=float), 1.0)
        t1, t2 = kernel.radial_tails(r_all)
        theta_all = (pr.omega_tilde * a @ kernel.accumulator_coefficients(r_all)
                     + np.outer(col["g"], t1) - np.outer(col["g_slope"], t2))
        if n:
            theta_all[0] = 0.0  # θ(r, 0) = 0 (the tail formula assumes g has acted a while)
        fields = {
            "phi1": col["phi1"],
            "omega1": col["w"] + col["omega2"],
            "phi2": col["phi2"],
            "omega2": col["omega2"],
            "slip_velocity": col["w"],
            "pressure": col["p"],
            "wear": col["uz"],
            "friction_force": col["lam"],
            "theta": theta_all[:, :-1],
            "theta_surface": theta_all[:, -1],
        }
        counters = {
            "n_restarts": self.n_restarts,
            "kernel_steps": self.n_accepted,
            "kernel_rejected_steps": self.n_rejected,
            "kernel_step_evals": self.n_steps,
            "kernel_newton_iterations": self.n_newton,
        }
        info = {
            "kernel_modes": kernel.n_modes,
            "kernel_max_step": self.step_max,
            "integrator": "Green's function (17)-(21): exponential product quadrature, "
                          "trapezoidal mechanics, grouped and quasi-static modal tail",
            "mesh": "output r = cell centres of the graded FV mesh (no FV discretisation used)",
        }
        return self.record.finish("kernel", fields, counters, info, self.model.set_valued)


# --- the public entry point ------------------------------------------------------------------


def _check_settings(n_modes: int, step: float) -> None:
    if isinstance(n_modes, bool) or not isinstance(n_modes, int) or not 1 <= n_modes <= 100_000:
        raise ParameterError(
            f"kernel setting 'n_modes' = {n_modes!r} is out of range: "
            "must be an integer in [1, 100000]")
    if not (isinstance(step, int | float) and math.isfinite(step) and 0 < step):
        raise ParameterError(f"kernel setting 'step' = {step!r} is out of range: must be > 0")


def integrate_kernel(params: Parameters, r: np.ndarray, n_modes: int = DEFAULT_MODES,
                     step: float = DEFAULT_STEP) -> RunResult:
    """Solve (15)–(19) with the kernels (20)–(21) from rest over [0, ``t_end``], θ at the
    radii ``r``; the :class:`RunResult`.

    Raises
    ------
    SimulationError
        The run stopped early; ``exc.partial`` holds the rows computed so far.
    ParameterError
        ``n_modes`` or ``step`` is out of range.
    """
    return KernelStepper(params, n_modes, float(step)).run(r)
