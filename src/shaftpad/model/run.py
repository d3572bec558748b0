"""What a run produces, whichever integrator ran it: the output grid, the rows, the switch
table with its bounded-work rules, the counters and the status; and the full state a run can
start from or end in.

Bounded work (documented limits, each a :class:`~shaftpad.model.errors.SimulationError`
subclass):

* at most ``max_events`` switches (:class:`TooManyEventsError`);
* dense (Zeno-like) switching: :data:`CHATTER_COUNT` consecutive switches (or same-mode
  restarts) each less than :data:`CHATTER_DWELL` · max(1, τ_end) after the previous one
  stop the run with :class:`ChatteringError`;
* thermal runaway, the frictional thermoelastic instability: the pressure exceeds
  :data:`RUNAWAY_PRESSURE` (p is scaled by the load; p → 1 for γ = k_z = 0) →
  :class:`ThermalRunawayError`, reported as such, not as a solver crash.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from shaftpad.model.errors import ChatteringError, TooManyEventsError
from shaftpad.model.modes import Mode
from shaftpad.model.parameters import ParameterError, Parameters
from shaftpad.schema import COUNTERS, FIELDS, METHODS, counters_of

__all__ = [
    "CHATTER_COUNT",
    "COUNTERS",
    "CHATTER_DWELL",
    "FIELDS",
    "RUNAWAY_PRESSURE",
    "HybridState",
    "Hyperplane",
    "STOP_AT_STICK",
    "RunRecord",
    "RunResult",
    "SwitchBook",
    "output_times",
    "run_fields",
]

#: number of consecutive short-dwell switches that count as dense (Zeno-like) switching
CHATTER_COUNT = 50
#: a dwell shorter than this fraction of max(1, τ_end) counts as short
CHATTER_DWELL = 1e-9
#: a pressure above this bound is reported as thermal runaway (p = 1 is the load scale P*)
RUNAWAY_PRESSURE = 1e6


def run_fields(*, phi1: np.ndarray, phi2: np.ndarray, omega2: np.ndarray, w: np.ndarray,
               wear: np.ndarray, p: np.ndarray, lam: np.ndarray, theta: np.ndarray,
               theta_s: np.ndarray) -> dict[str, np.ndarray]:
    """The time series of :data:`FIELDS` (but ``mode``) from an integrator's columns:
    ω1 = w + ω2, the rest under their output names."""
    return {"phi1": phi1, "omega1": w + omega2, "phi2": phi2, "omega2": omega2,
            "slip_velocity": w, "pressure": p, "wear": wear, "friction_force": lam,
            "theta": theta, "theta_surface": theta_s}


#: ``until`` value of the integrators: stop at the next slip → stick switch (stick onset)
STOP_AT_STICK = "stick"


def output_times(params: Parameters, t0: float = 0.0, t1: float | None = None) -> np.ndarray:
    """The uniform output grid t0, t0 + Δ, … with the end t1 (default τ_end) as last point."""
    t1 = params.t_end if t1 is None else t1
    span = t1 - t0
    if not span > 0.0:
        raise ParameterError(
            f"end time = {t1!r} is out of range: must be > the start time {t0!r}")
    n = int(np.floor(span / params.output_step + 1e-9))
    grid = t0 + np.arange(n + 1) * params.output_step
    if t1 - grid[-1] > 1e-9 * params.output_step:
        grid = np.append(grid, t1)
    else:
        grid[-1] = t1
    return grid


@dataclass(frozen=True)
class Hyperplane:
    """A section Σ weights[name] · x_name = offset of the state, crossed in ``direction``
    (+1 rising, −1 falling, 0 either), where an integration may stop.

    The names are those of the output schema that are linear in the state: ``phi1``,
    ``omega1``, ``phi2``, ``omega2``, ``slip_velocity``, ``wear``, ``pressure``,
    ``theta_surface``.
    """

    weights: Mapping[str, float]
    offset: float = 0.0
    direction: int = 0

    NAMES = ("phi1", "omega1", "phi2", "omega2", "slip_velocity", "wear", "pressure",
             "theta_surface")

    def __post_init__(self) -> None:
        unknown = sorted(set(self.weights) - set(self.NAMES))
        if unknown or not self.weights:
            raise ParameterError(
                f"hyperplane weights {sorted(self.weights)!r}: must name some of {self.NAMES}")
        if self.direction not in (-1, 0, 1):
            raise ParameterError(
                f"hyperplane direction = {self.direction!r} is not allowed: must be -1, 0 or 1")


@dataclass(frozen=True)
class HybridState:
    """A full state of the hybrid system at time ``t``: mechanics, wear, the temperature in
    the cells of the graded mesh, and the mode. A run starts from one and ends in one.

    ``theta`` holds the cell values of the finite-volume mesh of ``len(theta)`` cells; the
    surface temperature, the pressure and the friction force follow from the mode.
    """

    t: float
    mode: Mode
    phi1: float
    phi2: float
    omega2: float
    w: float
    wear: float
    theta: np.ndarray

    @property
    def omega1(self) -> float:
        return self.w + self.omega2

    @classmethod
    def at_rest(cls, params: Parameters, mode: Mode, n_cells: int | None = None) -> HybridState:
        """The state at τ = 0 of every run from rest: φ1(0), ω1(0) given, pad at rest, θ = 0
        in ``n_cells`` cells (default the parameter)."""
        return cls(0.0, mode, params.phi1_0, 0.0, 0.0, params.omega1_0, 0.0,
                   np.zeros(params.n_cells if n_cells is None else n_cells))


class SwitchBook:
    """The switch table ``events`` [(τ, mode before, mode after)] and its bounds."""

    def __init__(self, params: Parameters, events: list[tuple[float, int, int]],
                 chatter_count: int = CHATTER_COUNT,
                 chatter_dwell: float = CHATTER_DWELL) -> None:
        self.params = params
        self.events = events
        self.chatter_count, self.chatter_dwell = chatter_count, chatter_dwell
        #: a dwell shorter than this is short (fixed for the run)
        self._short = chatter_dwell * max(1.0, params.t_end)
        self.short_dwells = 0
        self.last: float | None = None

    def record(self, t: float, before: Mode, after: Mode) -> None:
        """Add a switch; :class:`TooManyEventsError` beyond ``max_events``; the dwell rule."""
        self.events.append((float(t), int(before), int(after)))
        if len(self.events) > self.params.max_events:
            raise TooManyEventsError(
                f"more than max_events = {self.params.max_events} mode switches by "
                f"τ = {t:.6g}; raise 'max_events' or check the parameters")
        self.count_dwell(t)

    def count_dwell(self, t: float) -> None:
        """The dense-switching rule, over every switch, relabel and same-mode restart."""
        if self.last is not None and t - self.last < self._short:
            self.short_dwells += 1
        else:
            self.short_dwells = 0
        self.last = t
        if self.short_dwells >= self.chatter_count:
            raise ChatteringError(
                f"dense switching (Zeno-like) at τ = {t:.6g}: {self.chatter_count} "
                f"consecutive switches or restarts less than {self.chatter_dwell:g}·max(1, "
                "t_end) apart")


@dataclass(frozen=True)
class RunResult:
    """The result of one run of either method, before it becomes a Dataset.

    ``fields`` holds the time series of :data:`FIELDS` (``theta`` of shape (time, r));
    ``counters`` only the counters the method has; ``info`` the method's description
    (integrator, mesh, linear solver, settings); ``final`` the last state reached, where the
    method has a full state.
    """

    method: str
    time: np.ndarray
    fields: Mapping[str, np.ndarray]
    events: list[tuple[float, int, int]]
    status: str
    counters: Mapping[str, int]
    wall_time: float
    info: Mapping[str, Any] = field(default_factory=dict)
    final: HybridState | None = None


def monotone_wear(wear: np.ndarray, modes: np.ndarray, stick_is_mode: bool) -> np.ndarray:
    """The wear rows with round-off removed: constant where |w| p = 0 (rows of a stick mode
    or separated keep the value the mode began with) and never decreasing, as the law (18)
    says. ``stick_is_mode`` is False for the regularised law, whose ``stick`` label only
    marks the band |w| < ε0, where wear goes on."""
    wear = np.array(wear, dtype=float)
    if wear.size == 0:
        return wear
    modes = np.asarray(modes)
    idle = {int(Mode.SEPARATED), int(Mode.STICK)} if stick_is_mode else {int(Mode.SEPARATED)}
    # each idle run of equal modes takes the wear of its first row: one slice per run (a
    # run spans at least one integration segment, so this loop is never the long part)
    starts = (np.flatnonzero(modes[1:] != modes[:-1]) + 1).tolist()
    for a, b, mode in zip([0, *starts], [*starts, wear.size], modes[[0, *starts]].tolist(),
                          strict=True):
        if mode in idle:
            wear[a:b] = wear[a]
    return np.maximum.accumulate(wear)


class RunRecord:
    """The rows of a run as they are computed: time, a method-specific row, output mode.

    A row at the time of the last one replaces it; one before it is skipped, so the rows are
    strictly increasing in time whatever order the integrator reports them in.

    Times and modes are kept in growing arrays (:attr:`times`, :attr:`modes`: views of the
    rows so far), so that a block of rows costs one copy and the result no conversion of
    Python lists. With ``row_size``, rows are float arrays of that length, kept likewise in
    one growing 2-D array (:meth:`row_array`); ``expected_rows`` is the first capacity.
    Without it, :attr:`rows` is a list of whatever the integrator keeps.
    """

    def __init__(self, params: Parameters, row_size: int | None = None,
                 expected_rows: int = 64, *, chatter_count: int = CHATTER_COUNT,
                 chatter_dwell: float = CHATTER_DWELL) -> None:
        self.params = params
        self.rows: list[Any] = []
        self.events: list[tuple[float, int, int]] = []
        self.book = SwitchBook(params, self.events, chatter_count, chatter_dwell)
        self.status = "completed"
        self.wall_time = 0.0
        capacity = max(int(expected_rows), 1)
        #: rows recorded, and the time of the last one (a float: compared at every row)
        self.n_rows, self._last_time = 0, -math.inf
        self._times = np.empty(capacity)
        self._modes = np.empty(capacity, dtype=np.int8)
        self._buffer = None if row_size is None else np.empty((capacity, int(row_size)))

    @property
    def times(self) -> np.ndarray:
        """The times of the rows so far (a view)."""
        return self._times[:self.n_rows]

    @property
    def modes(self) -> np.ndarray:
        """The output modes of the rows so far (a view, int8 codes of :class:`Mode`)."""
        return self._modes[:self.n_rows]

    def row_array(self) -> np.ndarray:
        """The rows so far as one (rows, row_size) array (a view; needs ``row_size``)."""
        if self._buffer is None:
            raise TypeError("this record keeps row objects: it was made without row_size")
        return self._buffer[:self.n_rows]

    def _reserve(self, extra: int) -> None:
        """Grow (doubling) the arrays to hold ``extra`` more rows."""
        n, capacity = self.n_rows, self._times.size
        if n + extra <= capacity:
            return
        capacity = max(2 * capacity, n + extra)
        self._times, self._modes = (_grown(a, n, capacity) for a in (self._times, self._modes))
        if self._buffer is not None:
            self._buffer = _grown(self._buffer, n, capacity)

    def append(self, t: float, row: Any, mode: Mode | int) -> None:
        """Add one output row."""
        n = self.n_rows
        if n and t <= self._last_time:
            if t == self._last_time:
                if self._buffer is None:
                    self.rows[-1] = row
                else:
                    self._buffer[n - 1] = row
                self._modes[n - 1] = mode
            return
        self._reserve(1)
        if self._buffer is None:
            self.rows.append(row)
        else:
            self._buffer[n] = row
        self._times[n] = self._last_time = float(t)
        self._modes[n] = mode
        self.n_rows = n + 1

    def extend(self, times: np.ndarray, rows: Any, mode: Mode | int) -> None:
        """Add rows at increasing ``times`` (``rows``: a sequence of rows; with ``row_size``
        a 2-D array, copied)."""
        if times.size and self.n_rows and times[0] <= self._last_time:
            self.append(float(times[0]), rows[0], mode)
            times, rows = times[1:], rows[1:]
        size = times.size
        if not size:
            return
        self._reserve(size)
        n = self.n_rows
        if self._buffer is None:
            self.rows.extend(rows)
        else:
            self._buffer[n:n + size] = rows
        self._times[n:n + size] = times
        self._modes[n:n + size] = mode
        self.n_rows = n + size
        self._last_time = float(times[-1])

    def switch(self, t: float, before: Mode, after: Mode) -> None:
        """Record a switch in the table (bounds: :class:`SwitchBook`)."""
        self.book.record(t, before, after)

    def finish(self, method: str, fields: Mapping[str, np.ndarray], counters: Mapping[str, int],
               info: Mapping[str, Any], stick_is_mode: bool,
               final: HybridState | None = None) -> RunResult:
        """The :class:`RunResult` of these rows, with the method's ``fields`` (all of
        :data:`FIELDS` but ``mode``, which the record holds); ``stick_is_mode`` as for
        :func:`monotone_wear`."""
        allowed = counters_of(method) if method in METHODS else tuple(COUNTERS)
        unknown = sorted(set(counters) - set(allowed))
        if unknown:
            raise ValueError(f"counters {unknown} are not in the counter schema of method "
                             f"{method!r}")
        modes = self.modes.copy()
        fields = dict(fields)
        fields["mode"] = modes
        fields["wear"] = monotone_wear(fields["wear"], modes, stick_is_mode)
        return RunResult(method, self.times.copy(), fields, list(self.events),
                         self.status, dict(counters), self.wall_time, dict(info), final)


def _grown(a: np.ndarray, n: int, capacity: int) -> np.ndarray:
    """The first ``n`` rows of ``a`` in a new array of ``capacity`` rows."""
    grown = np.empty((capacity, *a.shape[1:]), dtype=a.dtype)
    grown[:n] = a[:n]
    return grown
