"""The hybrid driver: one IDA solver, restarted at every stick / slip / separation switch.

The finite-volume DAE of :mod:`shaftpad.fv.dae` is integrated by SUNDIALS IDA (through
scikit-sundae) one *segment* at a time: a segment is one solver call that runs from a
restart to the next terminal root (or to τ_end), with IDA's internal steps looped in
compiled code and every step's (τ, y, ẏ) returned; the output grid is then filled by cubic
Hermite interpolation inside those steps (:func:`hermite_rows`), vectorised over the
segment. IDA's root finding locates the switches (root functions of
:meth:`ShaftPadDAE.events`); at a root the driver decides the next mode by the rules
below, builds consistent y and ẏ in closed form, and re-initialises the *same* solver
object (a call with an unchanged size runs ``IDAReInit`` and keeps the linear solver), so
that a restart costs microseconds and no correction step.

Switching rules (MODEL.md, "Stick, slip, separation"):

* slip, w → 0: stick if the stick force λ_st satisfies |λ_st| ≤ F0 p, else slip in the
  direction of λ_st;
* stick, λ − F0 p → 0 (λ + F0 p → 0): forward (backward) slip;
* contact, p → 0: separation — unless the gap Σ V_i θ_i − u_z is still > 0 and rising
  with the bodies apart (rate −ω̃ Bi (θ_s − h_T) > 0): then the root is round-off in p
  (found at hot starts, p ~ 1e-27) and the run restarts in the same mode. (Either way the
  restart state is safe: contact only with p > 0 and rising, so the next p → 0 is found;
  separation with a gap ≤ 0, or > 0 and closing, so the re-contact is found.);
* separated, Σ V_i θ_i − u_z → 0: contact, slipping in the direction of w (or, at w = 0,
  by the stick test) — unless the gap is not rising there (a tangential touch, found at
  wear-limited contact): then the run restarts separated;
* a contact event has priority over a simultaneous friction event;
* a slip ends where s·w falls through −:data:`shaftpad.fv.dae.SLIP_END_ATOLS` · ``atol``
  (s the slip direction; see :meth:`ShaftPadDAE.events`), and w is set to 0 there.

With ``friction = "regularized"`` the law (23) is smooth and only contact switches restart
the solver; the crossings |w| = ε0 are non-terminal roots that only relabel the output
(``stick`` inside the band).

Bounded work and failures (every stop raises a :class:`SimulationError` subclass whose
``partial`` trajectory — and, through :func:`shaftpad.simulate`, ``dataset`` — holds every
row computed so far, with ``status = "failed: <message>"``):

* at most ``max_events`` switches (:class:`TooManyEventsError`);
* at most ``max_steps`` IDA steps over the whole run (:class:`TooManyStepsError`); the
  steps are counted exactly from the states a segment returns. Inside a segment a
  *work-budget* root function (+1 while the segment's step budget lasts, −1 after) ends
  the solver call: a segment takes at most ``min(max_steps left, chunk)`` steps, where
  the chunk (:func:`segment_step_limit`) bounds the memory of one call's states; a
  segment ended by the chunk limit restarts in the same mode; the same root function
  ends a call whose steps stop advancing τ (:data:`MAX_STALLED_STEPS`), an IDA failure;
* dense (Zeno-like) switching: :data:`CHATTER_COUNT` consecutive switches, relabels or
  same-mode restarts, each less than :data:`CHATTER_DWELL` · max(1, τ_end) after the
  previous one, stop the run with :class:`ChatteringError`. Before the tangential-touch
  rule above, grazing contact under strong wear (k_z |w| above the heating) produced
  exactly this: p → 0 roots some 1e-13 apart; no parameter set found since provokes it;
* thermal runaway, the frictional thermoelastic instability of the paper's introduction:
  a root function p − :data:`RUNAWAY_PRESSURE` stops the run where the pressure (scaled
  by the load, p → 1 for γ = k_z = 0) reaches that bound → :class:`ThermalRunawayError`,
  not an IDA failure;
* a non-finite state, or IDA's own failure → :class:`SimulationError`.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, field

import numpy as np
from sksundae.ida import IDA

from shaftpad.fv.dae import (
    EV_CONTACT,
    EV_LABEL_DOWN,
    EV_LABEL_UP,
    EV_SLIP_END,
    EV_STICK_BACKWARD,
    EV_STICK_FORWARD,
    EVENT_DIRECTIONS,
    N_EVENTS,
    OMEGA2,
    PHI2,
    UZ,
    ShaftPadDAE,
    W,
)
from shaftpad.fv.linsolve import linear_solver_options
from shaftpad.fv.mesh import RadialMesh
from shaftpad.model.modes import Mode
from shaftpad.model.parameters import Parameters
from shaftpad.model.switching import (
    RUNAWAY_PRESSURE,
    SimulationError,
    SwitchBook,
    ThermalRunawayError,
    TooManyStepsError,
    band_label,
    contact_entry_mode,
    initial_mode,
    output_times,
    stick_test,
)

__all__ = ["Trajectory", "hermite_rows", "integrate_fv", "segment_step_limit"]

#: the driver's own root functions, after the six of :mod:`shaftpad.fv.dae`:
#: 6 the pressure reaches :data:`RUNAWAY_PRESSURE`, 7 the segment's step budget is spent
EV_RUNAWAY, EV_BUDGET = N_EVENTS, N_EVENTS + 1
DRIVER_EVENT_DIRECTIONS = [*EVENT_DIRECTIONS, 1, -1]
#: the regularised-band crossings only relabel the output: the solver call goes on
TERMINAL = [True] * N_EVENTS + [True, True]
TERMINAL[EV_LABEL_UP] = TERMINAL[EV_LABEL_DOWN] = False
#: steps in a row that do not advance τ before the run counts as stalled (IDA accepts
#: them: a NaN residual passes its tests, and the step shrinks below round-off)
MAX_STALLED_STEPS = 10
#: the step states one solver call may hold (y and ẏ, 8 bytes each): the chunk limit
SEGMENT_BYTES = 32 * 2**20


def segment_step_limit(size: int) -> int:
    """The most IDA steps in one solver call for ``size`` unknowns (memory-bound chunk)."""
    return int(min(10_000, max(500, SEGMENT_BYTES // (16 * size))))


def hermite_rows(t: np.ndarray, y: np.ndarray, yp: np.ndarray,
                 times: np.ndarray) -> np.ndarray:
    """The cubic Hermite interpolant of the states (t, y, ẏ) at ``times`` (all in [t₀, t_end]).

    Each time is interpolated inside the step [t_{i−1}, t_i] that contains it from both
    ends' y and ẏ (error O(h⁴) in the step h, below IDA's local error). Linear
    constraints of the DAE (p = Σ V_i θ_i − u_z; p = λ = 0 when separated) hold exactly,
    as they hold at both ends.
    """
    i = np.clip(np.searchsorted(t, times, side="left"), 1, t.size - 1)
    ta, tb = t[i - 1], t[i]
    h = tb - ta
    x = np.divide(times - ta, h, out=np.zeros_like(h), where=h > 0.0)[:, None]
    h = h[:, None]
    ya, yb, pa, pb = y[i - 1], y[i], yp[i - 1], yp[i]
    x2, x1 = x * x, 1.0 - x
    return ((1.0 + 2.0 * x) * x1 * x1 * ya + x * x1 * x1 * h * pa
            + x2 * (3.0 - 2.0 * x) * yb + x2 * (x - 1.0) * h * pb)


@dataclass
class Trajectory:
    """The raw result of one run: output rows, their modes, the switch table and statistics."""

    times: list[float] = field(default_factory=list)
    states: list[np.ndarray] = field(default_factory=list)
    modes: list[int] = field(default_factory=list)
    events: list[tuple[float, int, int]] = field(default_factory=list)
    n_restarts: int = 0
    n_steps: int = 0
    nfev: int = 0
    njev: int = 0
    status: str = "completed"
    wall_time: float = 0.0

    def append(self, t: float, y: np.ndarray, mode: int) -> None:
        """Add an output row; a row at the last time replaces it, one before it is skipped."""
        if self.times and t <= self.times[-1]:
            if t == self.times[-1]:
                self.states[-1] = np.array(y, dtype=float)
                self.modes[-1] = int(mode)
            return
        self.times.append(float(t))
        self.states.append(np.array(y, dtype=float))
        self.modes.append(int(mode))

    def extend(self, times: np.ndarray, rows: np.ndarray, mode: int) -> None:
        """Add output rows at increasing ``times`` (``rows`` is not copied: pass a fresh array)."""
        if times.size and self.times and times[0] <= self.times[-1]:
            self.append(float(times[0]), rows[0], mode)
            times, rows = times[1:], rows[1:]
        self.times.extend(times.tolist())
        self.states.extend(rows)
        self.modes.extend([int(mode)] * times.size)


@dataclass
class Segment:
    """The states of one solver call: every IDA step (the last row: a root, if ``roots``)."""

    t: np.ndarray
    y: np.ndarray
    yp: np.ndarray
    status: int
    message: str
    #: the roots found, in order: (τ, y, ẏ, root info); the last is terminal if status = 2
    roots: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]]
    #: the last row taken into the trajectory (set by :meth:`_HybridRun.advance`)
    last: int = -1


class _HybridRun:
    """State of one run (the DAE, the solver, the bookkeeping); used by :func:`integrate_fv`."""

    def __init__(self, params: Parameters, mesh: RadialMesh | None) -> None:
        self.params = params
        self.dae = ShaftPadDAE(params, mesh)
        self.traj = Trajectory()
        lay = self.dae.layout
        self.size = lay.size
        self.chunk = segment_step_limit(self.size)
        # the step budget of the current segment, read by the budget root function
        self.front, self.calls, self.budget, self.stalled = -np.inf, 0, self.chunk, 0
        dae, i_p = self.dae, lay.p
        dae_events = dae.events

        def events(t, y, yp, ev):
            dae_events(t, y, yp, ev)
            if t > self.front:  # a new furthest time: one step (or the start) checked
                self.front = t
                self.calls += 1
                self.stalled = 0
            elif t == self.front:  # a step that did not advance τ (h below round-off)
                self.stalled += 1
            spent = self.calls > self.budget or self.stalled > MAX_STALLED_STEPS
            ev[N_EVENTS:] = (y[i_p] - RUNAWAY_PRESSURE, -1.0 if spent else 1.0)

        events.terminal = TERMINAL
        events.direction = DRIVER_EVENT_DIRECTIONS
        self.events_fn = events
        options = dict(
            rtol=params.rtol,
            atol=params.atol,
            algebraic_idx=lay.algebraic,
            eventsfn=events,
            num_events=len(TERMINAL),
            calc_initcond=None,
        )
        options.update(linear_solver_options(self.dae))
        self.solver = IDA(self.dae.residual, **options)
        self.label = Mode.SLIP_FORWARD  # regularised runs: the output label of the mode
        self.book = SwitchBook(params, self.traj.events)
        self.grid = output_times(params)
        self.k = 1  # the next output time to fill
        self.start = (0.0, None, None)  # (τ, y, ẏ) of the next segment

    # --- mode decisions ------------------------------------------------------------------
    def contact_mode(self, t: float, y: np.ndarray) -> Mode:
        """The mode on (re-)entering contact (:func:`contact_entry_mode`)."""
        return contact_entry_mode(self.params, t, y[W], y[PHI2], y[OMEGA2], self.dae.gap(y))

    def separated_gap_rate(self, t: float, y: np.ndarray) -> float:
        """d/dτ (Σ V_i θ_i − u_z) if the bodies separated at (t, y): −ω̃ Bi (θ_s − h_T).

        At p = 0 this is also ṗ in contact (the frictional heat γ λ w and the wear rate
        vanish with p), but it does not depend on p itself, whose value IDA resolves only to
        ``atol``: its sign decides whether a root p → 0 is a true separation.
        """
        mode = self.dae.mode
        _, yp = self.dae.consistent(t, y, Mode.SEPARATED)
        self.dae.mode = mode
        return float(yp[self.dae.layout.theta] @ self.dae.mesh.volumes - yp[UZ])

    def next_mode(self, t: float, y: np.ndarray, roots: np.ndarray) -> Mode:
        """The mode after the terminal roots ``roots`` (IDA's root info) at (t, y)."""
        mode = self.dae.mode
        if roots[EV_CONTACT] != 0:
            if mode is Mode.SEPARATED:
                if self.separated_gap_rate(t, y) <= 0.0:
                    return mode  # a tangential touch: the gap turns back, stay apart
                return self.contact_mode(t, y)
            if self.dae.gap(y) > 0.0 and self.separated_gap_rate(t, y) > 0.0:
                return mode  # p → 0 only in round-off: p > 0 and rising, stay in contact
            return Mode.SEPARATED
        if roots[EV_STICK_FORWARD] != 0 and mode is Mode.STICK:
            return Mode.SLIP_FORWARD
        if roots[EV_STICK_BACKWARD] != 0 and mode is Mode.STICK:
            return Mode.SLIP_BACKWARD
        if roots[EV_SLIP_END] != 0 and mode in (Mode.SLIP_FORWARD, Mode.SLIP_BACKWARD):
            # p of the restart state (Σ V_i θ_i − u_z), not IDA's interpolated p
            return stick_test(self.params, t, y[PHI2], y[OMEGA2], self.dae.gap(y))
        return mode

    def output_mode(self) -> Mode:
        if self.params.friction == "regularized" and self.dae.mode is not Mode.SEPARATED:
            return self.label
        return self.dae.mode

    # --- the run ---------------------------------------------------------------------
    def restart(self, t: float, y: np.ndarray, mode: Mode) -> np.ndarray:
        """Set the mode and the next segment's start: consistent (y, ẏ) at t; returns y."""
        y, yp = self.dae.consistent(t, y, mode)
        self.start = (t, y, yp)
        return y

    def record_switch(self, t: float, before: Mode, after: Mode) -> None:
        """Add a switch to the event table (bounds: :class:`SwitchBook`)."""
        self.book.record(t, before, after, self.traj)

    def run(self) -> Trajectory:
        """Integrate over the output grid segment by segment, handling every switch."""
        pr, dae, traj = self.params, self.dae, self.traj
        t0 = _time.perf_counter()
        y = self.restart(0.0, dae.initial_state(), initial_mode(pr))
        if pr.friction == "regularized":
            self.label = band_label(y[W], pr.eps0)
        traj.append(0.0, y, self.output_mode())
        try:
            while self.start[0] < pr.t_end:
                self.advance(self.solve_segment())
        except SimulationError as exc:
            traj.status = f"failed: {exc}"
            raise
        finally:
            traj.wall_time = _time.perf_counter() - t0
        return traj

    def solve_segment(self) -> Segment:
        """One solver call from :attr:`start` to the next terminal root, τ_end or failure."""
        t, y, yp = self.start
        self.front, self.calls, self.stalled = -np.inf, 0, 0
        self.budget = min(self.chunk, self.params.max_steps - self.traj.n_steps + 2)
        try:
            res = self.solver.solve(np.array([t, self.params.t_end]), y, yp)
        except KeyError as exc:  # scikit-sundae has no message for this IDA flag
            raise SimulationError(
                f"IDA failed at τ = {t:.6g} in mode {self.dae.mode.label}: flag {exc}",
                self.traj) from None
        fn = self.events_fn
        roots = []
        if fn._i:
            roots = list(zip(fn._t, fn._y, fn._yp, fn._i, strict=True))
            for name in ("_i", "_t", "_y", "_yp"):  # scikit-sundae's lists grow otherwise
                getattr(fn, name).clear()
            fn._i_cnt[:] = 0
        self.traj.nfev += res.nfev
        self.traj.njev += res.njev
        return Segment(np.asarray(res.t), np.asarray(res.y), np.asarray(res.yp),
                       int(res.status), str(res.message), roots)

    def advance(self, seg: Segment) -> None:
        """Take a segment into the trajectory: its outputs, relabels, and how it ended."""
        pr, traj = self.params, self.traj
        last = seg.t.size - 1  # the last usable row
        error: SimulationError | None = None
        terminal = seg.roots[-1] if seg.status == 2 else None
        finite = np.isfinite(seg.y).all(axis=1)
        if not finite.all():
            last = int(np.argmin(finite)) - 1
            terminal = None
            error = SimulationError(
                f"non-finite state at τ = {seg.t[last + 1]:.6g} in mode "
                f"{self.dae.mode.label}", traj)
        if traj.n_steps + last > pr.max_steps:
            last, terminal = pr.max_steps - traj.n_steps, None
            error = TooManyStepsError(
                f"more than max_steps = {pr.max_steps} IDA steps by τ = "
                f"{seg.t[last]:.6g}; raise 'max_steps' or check the parameters", traj)
        elif error is None and terminal is None and seg.status < 0:
            error = SimulationError(
                f"IDA failed at τ = {seg.t[last]:.6g} in mode {self.dae.mode.label}: "
                f"{seg.message}", traj)
        traj.n_steps += last
        seg.last = last
        t_end = float(seg.t[last])
        # outputs and relabels (non-terminal roots) up to the end of the usable rows
        for t_root, y_root, yp_root, info in seg.roots:
            if t_root > t_end or (terminal is not None and t_root >= t_end):
                break
            self.fill_outputs(seg, last, t_root, before_root=True)
            self.relabel(t_root, y_root, yp_root, info)
        self.fill_outputs(seg, last, t_end, before_root=terminal is not None)
        if error is not None:
            traj.append(t_end, seg.y[last], self.output_mode())
            raise error
        if terminal is None:
            self.start = (t_end, None, None)  # τ_end reached
            if t_end < pr.t_end:  # (cannot happen: IDA stops at τ_end or at a root)
                raise SimulationError(f"IDA stopped at τ = {t_end:.6g}", traj)
            return
        self.handle_root(*terminal)

    def fill_outputs(self, seg: Segment, last: int, t: float, before_root: bool) -> None:
        """Append the output rows up to t (before t if a root is there) from the segment."""
        grid, k = self.grid, self.k
        j = int(np.searchsorted(grid, t, side="left" if before_root else "right"))
        if j > k:
            times = grid[k:j]
            rows = hermite_rows(seg.t[:last + 1], seg.y[:last + 1], seg.yp[:last + 1], times)
            self.dae.close_friction(times, rows)
            self.traj.extend(times, rows, self.output_mode())
            self.k = j

    def relabel(self, t: float, y: np.ndarray, yp: np.ndarray, roots: np.ndarray) -> None:
        """A crossing of |w| = ε0 (regularised law): the output label (stick inside)."""
        if self.params.friction != "regularized" or self.dae.mode is Mode.SEPARATED:
            return
        before = self.label
        if roots[EV_LABEL_UP] != 0:
            self.label = Mode.SLIP_FORWARD if yp[W] > 0 else Mode.STICK
        elif roots[EV_LABEL_DOWN] != 0:
            self.label = Mode.SLIP_BACKWARD if yp[W] < 0 else Mode.STICK
        if self.label is not before:
            self.traj.append(t, y, self.label)
            self.record_switch(t, before, self.label)

    def handle_root(self, t: float, y: np.ndarray, yp: np.ndarray, roots: np.ndarray) -> None:
        """A terminal root at τ = t: runaway, chunk end, or a switch (restart)."""
        pr, dae, traj = self.params, self.dae, self.traj
        lay = dae.layout
        if roots[EV_RUNAWAY] != 0:
            traj.append(t, y, self.output_mode())
            raise ThermalRunawayError(
                f"thermal runaway at τ = {t:.6g}: pressure p = {y[lay.p]:.4g} reaches "
                f"{RUNAWAY_PRESSURE:g} (frictional thermoelastic instability; "
                "reduce 'gamma' or the sliding speed)", traj)
        physical = roots.copy()
        physical[[EV_LABEL_UP, EV_LABEL_DOWN, EV_BUDGET]] = 0
        if not physical.any():  # the step budget of the segment is spent: go on
            if self.stalled > MAX_STALLED_STEPS:
                traj.append(t, y, self.output_mode())
                raise SimulationError(
                    f"IDA failed at τ = {t:.6g} in mode {dae.mode.label}: no progress in "
                    f"{MAX_STALLED_STEPS} steps (step size below round-off)", traj)
            self.restart(t, y, dae.mode)
            return
        before = self.output_mode()
        new = self.next_mode(t, y, roots)
        if physical[EV_SLIP_END] != 0:  # w is set to 0 at a slip end
            y = y.copy()
            y[W] = 0.0
        same = new is dae.mode
        y = self.restart(t, y, new)
        traj.n_restarts += 1
        if same:  # a restart in the same mode (a round-off root): no switch, same label
            self.book.count_dwell(t, traj)
            return
        if pr.friction == "regularized" and new is not Mode.SEPARATED:
            self.label = band_label(y[W], pr.eps0)
        after = self.output_mode()
        traj.append(t, y, after)
        self.record_switch(t, before, after)


def integrate_fv(params: Parameters, mesh: RadialMesh | None = None) -> Trajectory:
    """Integrate the finite-volume DAE over [0, τ_end] with mode switching.

    Returns the :class:`Trajectory`; raises :class:`SimulationError` (with the partial
    trajectory) when IDA fails, and its subclasses for the bounded-work rules.
    """
    return _HybridRun(params, mesh).run()
