"""The finite-volume hybrid integrator: one IDA solver, restarted at every switch.

The finite-volume DAE of :mod:`shaftpad.fv.dae` is integrated by SUNDIALS IDA (through
:mod:`shaftpad.fv.sundae`) one *segment* at a time: a segment is one solver call from a
restart to the next terminal root (or the end time), with IDA's internal steps looped in
compiled code and every step's (τ, y, ẏ) returned; the output grid is then filled by cubic
Hermite interpolation inside those steps (:func:`hermite_rows`), vectorised over the
segment. At a root of the mode's switching functions the driver asks the
:class:`~shaftpad.model.hybrid.HybridModel` what comes next, builds consistent y and ẏ in
closed form and re-initialises the *same* solver object (a call with an unchanged size runs
``IDAReInit`` and keeps the linear solver), so that a restart costs microseconds and no
correction step. The rules themselves are the model's; this module only integrates.

Besides the model's switching functions the driver has two root functions of its own: the
pressure reaching :data:`~shaftpad.model.run.RUNAWAY_PRESSURE` (thermal runaway), and,
when asked, the crossing of a :class:`~shaftpad.model.run.Hyperplane` where the run stops.

Bounded work and failures (every stop raises a :class:`SimulationError` subclass whose
``partial`` result holds every row computed so far, with ``status = "failed: <message>"``):

* at most ``max_events`` switches and the dense-switching rule (:class:`SwitchBook`);
* at most ``max_steps`` IDA steps over the whole run (:class:`TooManyStepsError`); the
  steps are counted exactly from the states a segment returns, and a segment takes at most
  ``min(max_steps left, chunk)`` steps (:func:`segment_step_limit` bounds the memory of one
  call's states); a segment ended by the chunk restarts in the same mode;
* thermal runaway → :class:`ThermalRunawayError`, not an IDA failure;
* a non-finite state, a stalled solver, or IDA's own failure → :class:`SimulationError`.
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable

import numpy as np

from shaftpad.fv.compiled.backend import (
    INTEGRATORS,
    choose,
    predicted_seconds,
    requested,
    segment_solver,
)
from shaftpad.fv.dae import N_EVENTS, OMEGA2, PHI1, PHI2, UZ, ShaftPadDAE, W
from shaftpad.fv.linsolve import LINEAR_SOLVERS, linear_solver_kind
from shaftpad.fv.mesh import RadialMesh
from shaftpad.fv.sundae import Segment, SegmentSolver
from shaftpad.model.errors import (
    NumericalOverflowError,
    SimulationError,
    ThermalRunawayError,
    TooManyStepsError,
    overflow_error,
)
from shaftpad.model.hybrid import SLOTS, TERMINAL, HybridModel
from shaftpad.model.modes import Mode
from shaftpad.model.parameters import Parameters
from shaftpad.model.run import (
    RUNAWAY_PRESSURE,
    STOP_AT_STICK,
    HybridState,
    Hyperplane,
    RunRecord,
    RunResult,
    output_times,
)

__all__ = ["FVIntegrator", "hermite_rows", "integrate_fv", "segment_step_limit"]

#: the driver's root functions after the model's: the runaway bound, the stopping section
EV_RUNAWAY, EV_SECTION = N_EVENTS, N_EVENTS + 1
#: the step states one solver call may hold (y and ẏ, 8 bytes each): the chunk limit
SEGMENT_BYTES = 32 * 2**20


def segment_step_limit(size: int) -> int:
    """The most IDA steps in one solver call for ``size`` unknowns (memory-bound chunk)."""
    return int(min(10_000, max(500, SEGMENT_BYTES // (16 * size))))


#: bytes of one block of interpolated rows: its work array stays in the cache
HERMITE_BLOCK_BYTES = 2**17


def hermite_rows(t: np.ndarray, y: np.ndarray, yp: np.ndarray,
                 times: np.ndarray) -> np.ndarray:
    """The cubic Hermite interpolant of the states (t, y, ẏ) at ``times`` (all in [t₀, t_end]).

    Each time is interpolated inside the step [t_{i−1}, t_i] that contains it from both
    ends' y and ẏ (error O(h⁴) in the step h, below IDA's local error). Linear
    constraints of the DAE (p = Σ V_i θ_i − u_z; p = λ = 0 when separated) hold exactly,
    as they hold at both ends.

    The four basis weights are formed per time, then the rows are gathered and summed in
    place, a block of rows at a time: one output array and one work block, no temporaries
    of the output's size.
    """
    i = np.clip(np.searchsorted(t, times, side="left"), 1, t.size - 1)
    ta, tb = t[i - 1], t[i]
    h = tb - ta
    x = np.divide(times - ta, h, out=np.zeros_like(h), where=h > 0.0)[:, None]
    h = h[:, None]
    x2, x1 = x * x, 1.0 - x
    # the weights of y_a, ẏ_a, y_b, ẏ_b, multiplied in the order of the textbook formula
    weights = ((1.0 + 2.0 * x) * x1 * x1, x * x1 * x1 * h, x2 * (3.0 - 2.0 * x),
               x2 * (x - 1.0) * h)
    out = np.empty((times.size, y.shape[1]))
    step = max(1, HERMITE_BLOCK_BYTES // (8 * max(y.shape[1], 1)))
    work = np.empty((min(step, times.size), y.shape[1]))
    for lo in range(0, times.size, step):
        hi = min(lo + step, times.size)
        rows, tmp, ia = out[lo:hi], work[:hi - lo], i[lo:hi]
        np.take(y, ia - 1, axis=0, out=rows, mode="clip")  # (mode "raise" buffers ``out``)
        rows *= weights[0][lo:hi]
        for source, index, weight in ((yp, ia - 1, weights[1]), (y, ia, weights[2]),
                                      (yp, ia, weights[3])):
            np.take(source, index, axis=0, out=tmp, mode="clip")
            tmp *= weight[lo:hi]
            rows += tmp
    return out


class FVIntegrator:
    """The FV–IDA integration of one parameter set, from any full state, under the rules of
    one :class:`HybridModel`."""

    def __init__(self, params: Parameters, mesh: RadialMesh | None = None,
                 model: HybridModel | None = None,
                 observer: Callable[[np.ndarray, np.ndarray], None] | None = None,
                 linear_solver: str | None = None, backend: str | None = None) -> None:
        """``observer(t, y)``, if given, sees every state the solver returns: the steps of
        each segment (arrays of times and states) and each restart (one row);
        ``linear_solver`` forces one of :data:`~shaftpad.fv.linsolve.LINEAR_SOLVERS`
        (default: chosen by the number of cells); ``backend`` is one of
        :data:`~shaftpad.fv.compiled.backend.BACKENDS` (see that module; default: the
        process's, ``"auto"`` unless ``--backend`` or ``$SHAFTPAD_BACKEND`` says otherwise)."""
        self.params = params
        self.observer = observer
        self.model = model if model is not None else HybridModel(params)
        self.mesh = mesh if mesh is not None else RadialMesh.graded(params.n_cells)
        self.linear_solver = linear_solver or linear_solver_kind(self.mesh.n_cells)
        if self.linear_solver not in LINEAR_SOLVERS:
            raise ValueError(f"linear_solver = {linear_solver!r}: must be one of "
                             f"{', '.join(LINEAR_SOLVERS)}")
        self.backend = requested(backend)
        #: the backend of the current solver (``"compiled"`` or ``"python"``)
        self.backend_used = ""
        self.dae = ShaftPadDAE(params, self.mesh, self.model)
        self.chunk = segment_step_limit(self.dae.layout.size)
        self._section_row = np.zeros(self.dae.layout.size)
        self._section_offset = 0.0
        self._section_active = False
        self._section_slot_direction = 0
        dae_events, i_p, row = self.dae.events, self.dae.layout.p, self._section_row

        def events(t, y, yp, ev):
            dae_events(t, y, yp, ev)
            ev[EV_RUNAWAY] = y[i_p] - RUNAWAY_PRESSURE
            # no section asked for: a constant that never fires, and no product per step
            ev[EV_SECTION] = row @ y - self._section_offset if self._section_active else -1.0

        self._events = events
        self._solver: SegmentSolver | None = None

    def _section(self) -> tuple[np.ndarray, float, bool]:
        return self._section_row, self._section_offset, self._section_active

    def _solver_for(self, section: Hyperplane | None) -> SegmentSolver:
        """The solver, built once per section direction (IDA's directions are fixed)."""
        lay = self.dae.layout
        self._section_row[:] = 0.0
        self._section_offset = 0.0
        self._section_active = section is not None
        direction = 0
        if section is not None:
            columns = {"phi1": [PHI1], "omega1": [W, OMEGA2], "phi2": [PHI2],
                       "omega2": [OMEGA2], "slip_velocity": [W], "wear": [UZ],
                       "pressure": [lay.p], "theta_surface": [lay.theta_s]}
            for name, weight in section.weights.items():
                self._section_row[columns[name]] += weight
            self._section_offset = section.offset
            direction = section.direction
        backend = choose(self.backend, self.linear_solver,
                         predicted_seconds(self.mesh.n_cells, self.params.t_end))
        if (self._solver is None or direction != self._section_slot_direction
                or backend != self.backend_used):
            self._section_slot_direction = direction
            self.backend_used = backend
            self._solver = segment_solver(self.dae, self.linear_solver, direction, backend,
                                          events=self._events, section=self._section)
        return self._solver

    def run(self, start: HybridState, t_end: float | None = None,
            until: str | Hyperplane | None = None) -> RunResult:
        """Integrate from ``start`` to ``t_end`` (default τ_end) or until ``until``: the next
        stick onset (:data:`~shaftpad.model.run.STOP_AT_STICK`) or a hyperplane crossing.

        Returns the :class:`RunResult` with output rows on the grid from ``start.t`` plus one
        at every switch, and ``final`` the state where it stopped; ``info["stop"]`` says why
        (``"t_end"``, ``"stick"``, ``"section"``). Raises :class:`SimulationError` (its
        ``partial`` the result so far) when IDA fails, and its subclasses for the bounded-work
        rules.
        """
        t_end = self.params.t_end if t_end is None else float(t_end)
        run = _Run(self, start, t_end, until)
        return run.execute()


class _Run:
    """The bookkeeping of one call of :meth:`FVIntegrator.run`."""

    def __init__(self, integ: FVIntegrator, start: HybridState, t_end: float,
                 until: str | Hyperplane | None) -> None:
        self.integ, self.params, self.dae, self.model = (integ, integ.params, integ.dae,
                                                         integ.model)
        self.t_end = t_end
        self.stop_at_stick = until == STOP_AT_STICK
        if until is not None and not self.stop_at_stick and not isinstance(until, Hyperplane):
            raise ValueError(f"until = {until!r}: must be None, {STOP_AT_STICK!r} or a Hyperplane")
        self.solver = integ._solver_for(until if isinstance(until, Hyperplane) else None)
        self.grid = output_times(self.params, start.t, t_end)
        # the grid and a few switch rows: the record's array seldom grows
        self.record = RunRecord(self.params, self.dae.layout.size, self.grid.size + 32)
        self.k = 1  # the next output time to fill
        self.start_state = start
        self.label = start.mode
        self.stop = "t_end"
        self.n_steps = self.n_restarts = self.nfev = self.njev = 0
        self.start: tuple[float, np.ndarray | None, np.ndarray | None] = (start.t, None, None)

    # --- the run ---------------------------------------------------------------------
    def execute(self) -> RunResult:
        t0 = _time.perf_counter()
        start = self.start_state
        try:
            y = self.restart(start.t, self.dae.state_vector(start), start.mode)
            self.label = self.model.label(start.mode, float(y[W]))
            self.record.append(start.t, y, self.label)
            while self.start[0] < self.t_end and self.stop == "t_end":
                self.advance(self.solve_segment())
        except ArithmeticError as exc:
            raise overflow_error(self.params, self.start[0], exc) from None
        except NumericalOverflowError:  # bad input: no partial result
            raise
        except SimulationError as exc:
            self.record.status = f"failed: {exc}"
            self.record.wall_time = _time.perf_counter() - t0
            exc.partial = self.result()
            raise
        self.record.wall_time = _time.perf_counter() - t0
        return self.result()

    def result(self) -> RunResult:
        """The rows so far as a :class:`RunResult` (``final``: the last row's state)."""
        lay, rec = self.dae.layout, self.record
        Y = rec.row_array()
        fields = {
            "phi1": Y[:, PHI1],
            "omega1": Y[:, W] + Y[:, OMEGA2],
            "phi2": Y[:, PHI2],
            "omega2": Y[:, OMEGA2],
            "slip_velocity": Y[:, W],
            "pressure": Y[:, lay.p],
            "wear": Y[:, UZ],
            "friction_force": Y[:, lay.lam],
            "theta": Y[:, lay.theta],
            "theta_surface": Y[:, lay.theta_s],
        }
        counters = {"n_restarts": self.n_restarts, "n_steps": self.n_steps,
                    "n_residual_evals": self.nfev, "n_jacobian_evals": self.njev}
        info = {
            "mesh": "graded (sin-mapped faces, refined toward r = 1)",
            "integrator": INTEGRATORS[self.integ.backend_used],
            "linear_solver": LINEAR_SOLVERS[self.integ.linear_solver],
            "backend": self.integ.backend_used,
            "stop": self.stop,
        }
        final = (self.dae.hybrid_state(rec.times[-1], Y[-1], self.dae.mode)
                 if rec.times else None)
        return rec.finish("fv", fields, counters, info, self.model.set_valued, final)

    def restart(self, t: float, y: np.ndarray, mode: Mode) -> np.ndarray:
        """Set the mode and the next segment's start: consistent (y, ẏ) at t; returns y."""
        y, yp = self.dae.consistent(t, y, mode)
        self.start = (t, y, yp)
        if self.integ.observer is not None:
            self.integ.observer(np.array([t]), y[None, :])
        return y

    def solve_segment(self) -> Segment:
        """One solver call from :attr:`start` to the next terminal root, the end or failure."""
        t, y, yp = self.start
        budget = min(self.integ.chunk, self.params.max_steps - self.n_steps + 2)
        seg = self.solver.solve(t, self.t_end, y, yp, budget, f"mode {self.dae.mode.label}")
        self.nfev += seg.nfev
        self.njev += seg.njev
        return seg

    def advance(self, seg: Segment) -> None:
        """Take a segment into the record: its outputs, relabels, and how it ended."""
        pr = self.params
        last = seg.t.size - 1  # the last usable row
        error: SimulationError | None = None
        terminal = None
        if seg.status == 2 and seg.roots and seg.roots[-1][0] == seg.t[last] and any(
                i >= N_EVENTS or TERMINAL[i] for i in np.flatnonzero(seg.roots[-1][3])):
            terminal = seg.roots[-1]
        chunk_end = seg.status == 2 and terminal is None
        finite = np.isfinite(seg.z).all(axis=1)
        if not finite.all():
            last = int(np.argmin(finite)) - 1
            terminal, chunk_end = None, False
            error = SimulationError(
                f"non-finite state at τ = {seg.t[last + 1]:.6g} in mode "
                f"{self.dae.mode.label}")
        if self.n_steps + last > pr.max_steps:
            last, terminal, chunk_end = pr.max_steps - self.n_steps, None, False
            error = TooManyStepsError(
                f"more than max_steps = {pr.max_steps} IDA steps by τ = "
                f"{seg.t[last]:.6g}; raise 'max_steps' or check the parameters")
        elif error is None and chunk_end and seg.stalled:
            error = SimulationError(
                f"IDA failed at τ = {seg.t[last]:.6g} in mode {self.dae.mode.label}: no "
                "progress in a row of steps (step size below round-off)")
        elif error is None and terminal is None and not chunk_end and seg.status < 0:
            error = SimulationError(
                f"IDA failed at τ = {seg.t[last]:.6g} in mode {self.dae.mode.label}: "
                f"{seg.message}")
        self.n_steps += last
        if self.integ.observer is not None:
            self.integ.observer(seg.t[:last + 1], seg.to_y(seg.z[:last + 1]))
        t_end = float(seg.t[last])
        # outputs and relabels (non-terminal roots) up to the end of the usable rows
        for t_root, y_root, _, info in seg.roots:
            if t_root > t_end or (terminal is not None and t_root >= t_end):
                break
            self.fill_outputs(seg, last, t_root, before_root=True)
            self.relabel(t_root, y_root, info)
        self.fill_outputs(seg, last, t_end, before_root=terminal is not None)
        if error is not None:
            self.record.append(t_end, seg.to_y(seg.z[last]), self.label)
            raise error
        if chunk_end:  # the step budget of the segment is spent: go on in the same mode
            self.restart(t_end, seg.to_y(seg.z[last]), self.dae.mode)
            return
        if terminal is None:
            self.start = (t_end, None, None)  # the end time reached
            if t_end < self.t_end:  # (cannot happen: IDA stops at the end or at a root)
                raise SimulationError(f"IDA stopped at τ = {t_end:.6g}")
            return
        self.handle_root(terminal[0], terminal[1], terminal[3])

    def fill_outputs(self, seg: Segment, last: int, t: float, before_root: bool) -> None:
        """Append the output rows up to t (before t if a root is there) from the segment."""
        grid, k = self.grid, self.k
        j = int(np.searchsorted(grid, t, side="left" if before_root else "right"))
        if j > k:
            times = grid[k:j]
            steps, z, zp = seg.t[:last + 1], seg.z[:last + 1], seg.zp[:last + 1]
            if times.size > 2 * steps.size:  # fewer rows to convert before interpolating
                rows = hermite_rows(steps, seg.to_y(z), seg.to_y(zp), times)
            else:
                rows = seg.to_y(hermite_rows(steps, z, zp, times))
            self.dae.close_friction(times, rows)
            self.record.extend(times, rows, self.label)
            self.k = j

    def relabel(self, t: float, y: np.ndarray, info: np.ndarray) -> None:
        """A non-terminal root: a crossing of |w| = ε0 that changes the output label."""
        fired = [SLOTS[i] for i in np.flatnonzero(info[:N_EVENTS])]
        if self.model.set_valued or self.dae.mode is Mode.SEPARATED or not fired:
            return
        before = self.label
        self.label = self.model.relabel(fired, self.dae.switch_state(t, y))
        if self.label is not before:
            self.record.append(t, np.array(y), self.label)
            self.record.switch(t, before, self.label)

    def handle_root(self, t: float, y: np.ndarray, info: np.ndarray) -> None:
        """A terminal root at τ = t: runaway, the stopping section, or a switch (restart)."""
        dae, rec = self.dae, self.record
        if info[EV_RUNAWAY] != 0:
            rec.append(t, np.array(y), self.label)
            raise ThermalRunawayError(
                f"thermal runaway at τ = {t:.6g}: pressure p = {y[dae.layout.p]:.4g} reaches "
                f"{RUNAWAY_PRESSURE:g} (frictional thermoelastic instability; "
                "reduce 'gamma' or the sliding speed)")
        fired = [SLOTS[i] for i in np.flatnonzero(info[:N_EVENTS]) if TERMINAL[i]]
        if info[EV_SECTION] != 0 and not fired:
            rec.append(t, np.array(y), self.label)
            self.stop = "section"
            self.start = (t, None, None)
            return
        mode = dae.mode
        step = self.model.transition(mode, fired, dae.switch_state(t, y))
        if step.zero_slip:
            y = np.array(y)
            y[W] = 0.0
        before = self.label
        y = self.restart(t, y, step.mode)
        self.n_restarts += 1
        if not step.switched:  # a restart in the same mode (a round-off root): same label
            rec.book.count_dwell(t)
            return
        self.label = self.model.label(step.mode, float(y[W]))
        rec.append(t, y, self.label)
        rec.switch(t, before, self.label)
        if self.stop_at_stick and step.mode is Mode.STICK:
            self.stop = "stick"


def integrate_fv(params: Parameters, mesh: RadialMesh | None = None,
                 observer: Callable[[np.ndarray, np.ndarray], None] | None = None,
                 backend: str | None = None) -> RunResult:
    """Integrate the finite-volume DAE from rest over [0, τ_end] with mode switching
    (``observer``, ``backend``: see :class:`FVIntegrator`).

    Returns the :class:`RunResult`; raises :class:`SimulationError` (with the partial
    result) when IDA fails, and its subclasses for the bounded-work rules.
    """
    integ = FVIntegrator(params, mesh, observer=observer, backend=backend)
    return integ.run(integ.model.rest_state(integ.mesh.n_cells))
