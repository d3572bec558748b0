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
correction step. The rules themselves are the model's, and what happens at a root is the
one hybrid loop's (:mod:`shaftpad.model.loop`): this module only integrates, as that loop's
:class:`~shaftpad.model.loop.Integrator`.

Besides the model's switching functions the driver has one root function of its own: when
asked, the crossing of a :class:`~shaftpad.model.run.Hyperplane` where the run stops.

Failures of its own (every stop raises a :class:`SimulationError` subclass whose
``partial`` result holds every row computed so far, with ``status = "failed: <message>"``;
the bounded-work rules are the loop's):

* the IDA steps are counted exactly from the states a segment returns, and a segment takes
  at most ``min(max_steps left, chunk)`` steps (:func:`segment_step_limit` bounds the memory
  of one call's states); a segment ended by the chunk restarts in the same mode;
* a non-finite state, a stalled solver, or IDA's own failure → :class:`SimulationError`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from shaftpad.fv.compiled.backend import (
    COMPILED_DEFAULT_SOLVER,
    INTEGRATORS,
    choose,
    predicted_seconds,
    requested,
    segment_solver,
)
from shaftpad.fv.dae import OMEGA2, PHI1, PHI2, UZ, ShaftPadDAE, W
from shaftpad.fv.linsolve import LINEAR_SOLVERS, linear_solver_kind
from shaftpad.fv.mesh import RadialMesh
from shaftpad.fv.sundae import IDA_ROOT_RETURN, Segment, SegmentSolver
from shaftpad.model.errors import SimulationError
from shaftpad.model.hybrid import SLOTS, HybridModel, SwitchState
from shaftpad.model.loop import END, ROOT, STEP, STEP_LIMIT, Advance, HybridLoop, OutputGrid
from shaftpad.model.modes import Mode
from shaftpad.model.parameters import Parameters
from shaftpad.model.run import HybridState, Hyperplane, RunRecord, RunResult, run_fields

__all__ = ["FVIntegrator", "hermite_rows", "integrate_fv", "segment_step_limit"]

#: the driver's root function after the model's: the stopping section
SECTION = len(SLOTS)
#: whether a root of each function ends a segment: the model's terminal slots, the section
ENDS_SEGMENT = (*(slot.terminal for slot in SLOTS), True)
#: where a segment runs, for the solver's messages, by mode
_WHERE = {mode: f"mode {mode.label}" for mode in Mode}
#: the step states one solver call may hold (y and ẏ, 8 bytes each): the chunk limit
SEGMENT_BYTES = 32 * 2**20


def segment_step_limit(size: int) -> int:
    """The most IDA steps in one solver call for ``size`` unknowns (memory-bound chunk)."""
    return int(min(10_000, max(500, SEGMENT_BYTES // (16 * size))))


#: bytes of one block of interpolated rows: its work array stays in the cache
HERMITE_BLOCK_BYTES = 2**17


def hermite_rows(t: np.ndarray, y: np.ndarray, yp: np.ndarray,
                 times: np.ndarray, block_bytes: int = HERMITE_BLOCK_BYTES) -> np.ndarray:
    """The cubic Hermite interpolant of the states (t, y, ẏ) at ``times`` (all in [t₀, t_end]).

    Each time is interpolated inside the step [t_{i−1}, t_i] that contains it from both
    ends' y and ẏ (error O(h⁴) in the step h, below IDA's local error). Linear
    constraints of the DAE (p = Σ V_i θ_i − u_z; p = λ = 0 when separated) hold exactly,
    as they hold at both ends.

    The four basis weights are formed per time, then the rows are gathered and summed in
    place, a block of ``block_bytes`` at a time: one output array and one work block, no
    temporaries of the output's size.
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
    step = max(1, block_bytes // (8 * max(y.shape[1], 1)))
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
                 linear_solver: str | None = None, chunk: int | None = None,
                 backend: str | None = None) -> None:
        """``observer(t, y)``, if given, sees every state the solver returns: the steps of
        each segment (arrays of times and states) and each restart (one row);
        ``linear_solver`` forces one of :data:`~shaftpad.fv.linsolve.LINEAR_SOLVERS`
        (default: chosen by the number of cells); ``chunk`` is the most steps of one solver
        call (default :func:`segment_step_limit`); ``backend`` is one of
        :data:`~shaftpad.fv.compiled.backend.BACKENDS` (see that module; default: the
        process's, ``"auto"`` unless ``--backend`` or ``$SHAFTPAD_BACKEND`` says otherwise)."""
        self.params = params
        self.observer = observer
        self.model = model if model is not None else HybridModel(params)
        self.mesh = mesh if mesh is not None else RadialMesh.graded(params.n_cells)
        #: the linear solver asked for (None: the backend's own choice)
        self.linear_solver_asked = linear_solver
        #: the Python route's linear solver (the compiled one's is :data:`COMPILED_DEFAULT_SOLVER`)
        self.linear_solver = linear_solver or linear_solver_kind(self.mesh.n_cells)
        if self.linear_solver not in LINEAR_SOLVERS:
            raise ValueError(f"linear_solver = {linear_solver!r}: must be one of "
                             f"{', '.join(LINEAR_SOLVERS)}")
        self.backend = requested(backend)
        if linear_solver == "bordered" and self.backend == "python":
            raise ValueError("linear_solver = 'bordered' runs on the compiled backend only: "
                             "use backend = 'compiled' or 'auto'")
        #: the linear solver of the current solver
        self.linear_solver_used = ""
        #: the backend of the current solver (``"compiled"`` or ``"python"``)
        self.backend_used = ""
        self.dae = ShaftPadDAE(params, self.mesh, self.model)
        self.chunk = chunk if chunk is not None else segment_step_limit(self.dae.layout.size)
        self._section_row = np.zeros(self.dae.layout.size)
        self._section_offset = 0.0
        self._section_active = False
        self._section_slot_direction = 0
        dae_events, row = self.dae.events, self._section_row

        def events(t, y, yp, ev):
            dae_events(t, y, yp, ev)
            # no section asked for: a constant that never fires, and no product per step
            ev[SECTION] = row @ y - self._section_offset if self._section_active else -1.0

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
        compiled_solver = self.linear_solver_asked or COMPILED_DEFAULT_SOLVER
        # the Python route has no bordered LU: asked for, it is the compiled route's
        backend = choose("compiled" if self.linear_solver_asked == "bordered" else self.backend,
                         compiled_solver,
                         predicted_seconds(self.mesh.n_cells, self.params.t_end))
        if (self._solver is None or direction != self._section_slot_direction
                or backend != self.backend_used):
            self._section_slot_direction = direction
            self.backend_used = backend
            self.linear_solver_used = (compiled_solver if backend == "compiled"
                                       else self.linear_solver)
            self._solver = segment_solver(self.dae, self.linear_solver_used, direction,
                                          backend, events=self._events,
                                          section=self._section)
        return self._solver

    def run(self, start: HybridState, t_end: float | None = None,
            until: str | Hyperplane | None = None) -> RunResult:
        """Integrate from ``start`` to ``t_end`` (default τ_end) or until ``until``: the next
        stick onset (:data:`~shaftpad.model.run.STOP_AT_STICK`) or a hyperplane crossing.

        Returns the :class:`RunResult` with output rows on the grid from ``start.t`` plus one
        at every switch, and ``final`` the state where it stopped; ``info["stop"]`` says why
        (``"t_end"``, ``"stick"``, ``"section"``). Raises :class:`SimulationError` (its
        ``partial`` the result so far) when IDA fails, and its subclasses for the bounded-work
        rules (:mod:`shaftpad.model.loop`).
        """
        loop = HybridLoop(_Segments(self, until), self.model, "fv", t_end, until,
                          row_size=self.dae.layout.size)
        return loop.run(start)


class _Segments:
    """The :class:`~shaftpad.model.loop.Integrator` of one FV run: IDA segments, each
    handed to the loop one root at a time."""

    step_name = "IDA"

    def __init__(self, integ: FVIntegrator, until: str | Hyperplane | None) -> None:
        self.integ, self.params, self.dae = integ, integ.params, integ.dae
        self.solver = integ._solver_for(until if isinstance(until, Hyperplane) else None)
        #: the solver's own interpolant if it has one (the compiled route's), else numpy's
        self.hermite_rows = getattr(self.solver, "hermite_rows", hermite_rows)
        self.n_steps = self.nfev = self.njev = 0
        #: where the integrator stands: (τ, y) and, if a segment starts there, ẏ
        self.t, self.y = 0.0, np.zeros(0)
        self.yp: np.ndarray | None = None
        #: what is left of the segment being handed over: its roots to come, its end
        self._seg: Segment | None = None
        self._pending: list[tuple[float, np.ndarray, np.ndarray]] = []
        self._end: Callable[[], Advance] | None = None
        self._last = 0

    @property
    def mode(self) -> Mode:
        return self.dae.mode

    def begin(self, start: HybridState, output: OutputGrid) -> None:
        self.output = output
        self._restart_at(start.t, self.dae.state_vector(start), start.mode)

    def current(self) -> tuple[float, np.ndarray, float]:
        return self.t, self.y, float(self.y[W])

    def switch_state(self) -> SwitchState:
        return self.dae.switch_state(self.t, self.y)

    def restart(self, mode: Mode, zero_slip: bool) -> None:
        y = self.y  # (consistent() copies it)
        if zero_slip:
            y = y.copy()
            y[W] = 0.0
        self._restart_at(self.t, y, mode)

    def _restart_at(self, t: float, y: np.ndarray, mode: Mode) -> None:
        """Set the mode and the next segment's start: consistent (y, ẏ) at t."""
        self.y, self.yp = self.dae.consistent(t, y, mode)
        self.t = t
        if self.integ.observer is not None:
            self.integ.observer(np.array([t]), self.y[None, :])

    # --- one advance -------------------------------------------------------------------
    def advance(self, t_end: float, step_limit: int) -> Advance:
        if self._end is None:
            self._solve(t_end, step_limit)
        seg = self._seg
        if self._pending:  # a band crossing inside the segment: rows up to it, then it
            t_root, y_root, info = self._pending.pop(0)
            self._fill(seg, t_root, before_root=True)
            self.t, self.y = t_root, np.array(y_root)
            return Advance(t_root, ROOT, _fired(info))
        end, self._end, self._seg = self._end, None, None
        return end()

    def _solve(self, t_end: float, step_limit: int) -> None:
        """One solver call from the current state to the next terminal root, ``t_end`` or
        the step limit, read into the roots to hand over and how the segment ends."""
        t, y, yp = self.t, self.y, self.yp
        budget = min(self.integ.chunk, step_limit + 2)
        seg = self.solver.solve(t, t_end, y, yp, budget, _WHERE[self.dae.mode])
        self.nfev += seg.nfev
        self.njev += seg.njev
        last = seg.t.size - 1  # the last usable row
        error: SimulationError | None = None
        terminal = None
        if seg.status == IDA_ROOT_RETURN and seg.roots and seg.roots[-1][0] == seg.t[last] \
                and any(f and e for f, e in zip(seg.roots[-1][3].tolist(), ENDS_SEGMENT,
                                                strict=True)):
            terminal = seg.roots[-1]
        chunk_end = seg.status == IDA_ROOT_RETURN and terminal is None
        over = False
        if not np.isfinite(seg.z).all():  # (one pass over the states; rows only then)
            last = int(np.argmin(np.isfinite(seg.z).all(axis=1))) - 1
            terminal, chunk_end = None, False
            error = SimulationError(
                f"non-finite state at τ = {seg.t[last + 1]:.6g} in mode "
                f"{self.dae.mode.label}")
        if last > step_limit:
            last, terminal, chunk_end, error, over = step_limit, None, False, None, True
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
        t_stop = float(seg.t[last])
        self._seg, self._last = seg, last
        # the roots that only relabel, up to the end of the usable rows
        self._pending = []
        for t_root, y_root, _, info in seg.roots:
            if t_root > t_stop or (terminal is not None and t_root >= t_stop):
                break
            self._pending.append((t_root, y_root, info))

        def end() -> Advance:
            self._fill(seg, t_stop, before_root=terminal is not None)
            if error is not None or over:
                self.t, self.y = t_stop, seg.to_y(seg.z[last])
                if error is not None:
                    raise error
                return Advance(t_stop, STEP_LIMIT)
            if chunk_end:  # the step budget of the segment is spent: go on in the same mode
                self._restart_at(t_stop, seg.to_y(seg.z[last]), self.dae.mode)
                return Advance(t_stop, STEP)
            if terminal is None:
                if t_stop < t_end:  # (cannot happen: IDA stops at the end or at a root)
                    raise SimulationError(f"IDA stopped at τ = {t_stop:.6g}")
                self.t, self.y, self.yp = t_stop, seg.to_y(seg.z[last]), None
                return Advance(t_stop, END)
            t_root, y_root, _, info = terminal
            self.t, self.y, self.yp = t_root, np.array(y_root), None
            return Advance(t_root, ROOT, _fired(info), section=bool(info[SECTION]))

        self._end = end

    def _fill(self, seg: Segment, t: float, before_root: bool) -> None:
        """Hand the output rows up to t (before t if a root is there) to the output grid."""
        times = self.output.due(t, before_root)
        if times.size:
            last = self._last
            steps, z, zp = seg.t[:last + 1], seg.z[:last + 1], seg.zp[:last + 1]
            interpolate = self.hermite_rows
            if times.size > 2 * steps.size:  # fewer rows to convert before interpolating
                rows = interpolate(steps, seg.to_y(z), seg.to_y(zp), times)
            else:
                rows = seg.to_y(interpolate(steps, z, zp, times))
            self.dae.close_friction(times, rows)
            self.output.rows(times, rows)

    def outputs(self, record: RunRecord) -> tuple[dict, dict, dict, HybridState | None]:
        lay = self.dae.layout
        Y = record.row_array()
        fields = run_fields(phi1=Y[:, PHI1], phi2=Y[:, PHI2], omega2=Y[:, OMEGA2],
                            w=Y[:, W], wear=Y[:, UZ], p=Y[:, lay.p], lam=Y[:, lay.lam],
                            theta=Y[:, lay.theta], theta_s=Y[:, lay.theta_s])
        counters = {"n_steps": self.n_steps, "n_residual_evals": self.nfev,
                    "n_jacobian_evals": self.njev}
        info = {
            "mesh": "graded (sin-mapped faces, refined toward r = 1)",
            "integrator": INTEGRATORS[self.integ.backend_used],
            "linear_solver": LINEAR_SOLVERS[self.integ.linear_solver_used],
            "backend": self.integ.backend_used,
        }
        final = (self.dae.hybrid_state(record.times[-1], Y[-1], self.dae.mode)
                 if record.n_rows else None)
        return fields, counters, info, final


def _fired(info: np.ndarray) -> tuple[int, ...]:
    """The model's slots that fired, by the solver's root flags ``info``."""
    return tuple(i for i, flag in enumerate(info[:SECTION].tolist()) if flag)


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
