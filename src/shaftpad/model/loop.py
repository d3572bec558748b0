"""The one hybrid loop: integrate a mode until a switching function fires, ask the
transition table, restart, count, label, record, and stop on the bounded-work rules.

Every integrator of the shaft–pad system (the finite-volume IDA driver
:mod:`shaftpad.fv.driver`, the Green's-function stepper :mod:`shaftpad.kernel.stepper`, the
compiled IDA backend) runs through :class:`HybridLoop`. An integrator supplies only the
small :class:`Integrator` interface: advance in the current mode until a root, a time or a
step limit (:meth:`Integrator.advance`, which also hands the loop the output rows on the
way), the state at the root (:meth:`Integrator.switch_state`), a consistent restart there
(:meth:`Integrator.restart`) and its counters. The switching rules themselves are the
:class:`~shaftpad.model.hybrid.HybridModel`'s; the loop is the only caller of its
:meth:`~shaftpad.model.hybrid.HybridModel.transition`.

Rules applied here, the same for every integrator:

* a root of ``runaway`` (p reaching :data:`~shaftpad.model.run.RUNAWAY_PRESSURE`) stops the
  run with :class:`ThermalRunawayError`, the row at the root kept;
* a root of the stopping section alone stops the run there (``stop = "section"``);
* a root of terminal slots: :meth:`HybridModel.transition`, w set to 0 if the slip ended,
  a consistent restart, one restart counted; a switch is labelled and recorded (its row and
  its line in the switch table, bounded by :class:`~shaftpad.model.run.SwitchBook`), a
  same-mode restart only counts towards the dense-switching rule; ``until="stick"`` stops
  at the first switch into stick;
* a root of non-terminal slots alone (a crossing of the regularised band |w| = ε0):
  :meth:`HybridModel.relabel`, recorded when the label changes;
* wherever an integrator returns without a root, the label must be the model's label of
  the state there; if it is not, the integrator stepped over a band crossing that its root
  test missed, and the relabel is recorded there;
* more than ``max_steps`` steps over the run stop it with :class:`TooManyStepsError`;
* an overflow (:class:`ArithmeticError`) becomes the documented
  :class:`~shaftpad.model.errors.NumericalOverflowError`; any :class:`SimulationError`
  keeps the latest state reached as the last row, and carries the result so far in
  ``partial``.
"""

from __future__ import annotations

import time as _time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from shaftpad.model.errors import (
    NumericalOverflowError,
    SimulationError,
    ThermalRunawayError,
    TooManyStepsError,
    overflow_error,
)
from shaftpad.model.hybrid import RUNAWAY, SLOT_NAMES, SLOTS, HybridModel, SwitchState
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

__all__ = ["Advance", "HybridLoop", "Integrator", "OutputGrid"]


@dataclass(frozen=True, slots=True)
class Advance:
    """How one :meth:`Integrator.advance` ended, at τ = ``t``.

    ``kind``: ``"root"`` (switching functions fired: ``fired`` holds their indices in
    :data:`~shaftpad.model.hybrid.SLOTS`, ``section`` whether the stopping section did),
    ``"end"`` (the end time reached), ``"step"`` (the integrator hands back control between
    steps: after an accepted step, or a memory-bound chunk of steps), ``"step_limit"`` (the
    step limit it was given is spent and another step is needed).
    """

    t: float
    kind: str
    fired: tuple[int, ...] = ()
    section: bool = False


ROOT, END, STEP, STEP_LIMIT = "root", "end", "step", "step_limit"


class OutputGrid:
    """The uniform output grid of a run and the rows an integrator hands over on it.

    Rows go into the run's :class:`~shaftpad.model.run.RunRecord` under the current output
    label, which only the loop changes."""

    def __init__(self, record: RunRecord, grid: np.ndarray, label: Mode) -> None:
        self.record = record
        self.grid = grid
        self.label = label
        #: the index of the next grid time to fill (the start is row 0)
        self.next = 1

    def due(self, t: float, before: bool = False) -> np.ndarray:
        """The grid times still to fill up to t (before t with ``before``), marked filled."""
        j = int(self.grid.searchsorted(t, "left" if before else "right"))
        times = self.grid[self.next:j]
        self.next = max(self.next, j)
        return times

    def next_time(self) -> float | None:
        """The next grid time to fill, or None when the grid is full."""
        return float(self.grid[self.next]) if self.next < self.grid.size else None

    def rows(self, times: np.ndarray, rows: Any) -> None:
        """Record output rows at ``times`` (from :meth:`due`) under the current label."""
        self.record.extend(times, rows, self.label)

    def row(self, t: float, row: Any) -> None:
        """Record one output row under the current label (one at the last row's time
        replaces it)."""
        self.record.append(t, row, self.label)


class Integrator(Protocol):
    """What an integrator supplies to :class:`HybridLoop`: one run's worth of state."""

    #: what its steps are called in messages ("IDA", "kernel")
    step_name: str
    #: the steps taken so far in the run (those ``max_steps`` bounds)
    n_steps: int

    @property
    def mode(self) -> Mode:
        """The mode being integrated."""

    def begin(self, start: HybridState, output: OutputGrid) -> None:
        """Start at ``start`` (made consistent with its mode); rows go to ``output``."""

    def advance(self, t_end: float, step_limit: int) -> Advance:
        """Integrate the current mode towards ``t_end`` and hand the output rows up to where
        it stops to the output grid (those at a root: only the ones before it)."""

    def current(self) -> tuple[float, Any, float]:
        """(τ, output row, w) of the state where the integrator stands: the start, the last
        root, or the end of the last advance."""

    def switch_state(self) -> SwitchState:
        """The view of the state at the last root that the model's rules read."""

    def restart(self, mode: Mode, zero_slip: bool) -> None:
        """Restart at the last root in ``mode``, consistently (w = 0 first if asked)."""

    def outputs(self, record: RunRecord) -> tuple[Mapping[str, np.ndarray],
                                                  Mapping[str, int], Mapping[str, Any],
                                                  HybridState | None]:
        """(fields of :data:`~shaftpad.model.run.FIELDS`, counters, description, final
        state or None) of the rows recorded."""


class HybridLoop:
    """One run of an :class:`Integrator` under the rules of the module docstring.

    ``until``: None (to ``t_end``), :data:`~shaftpad.model.run.STOP_AT_STICK` (the next
    switch into stick) or a :class:`~shaftpad.model.run.Hyperplane`, whose crossing the
    integrator itself reports as ``section``.
    """

    def __init__(self, integrator: Integrator, model: HybridModel, method: str,
                 t_end: float | None = None, until: str | Hyperplane | None = None,
                 row_size: int | None = None) -> None:
        if until is not None and until != STOP_AT_STICK and not isinstance(until, Hyperplane):
            raise ValueError(f"until = {until!r}: must be None, {STOP_AT_STICK!r} or a Hyperplane")
        self.integ = integrator
        self.model = model
        self.params: Parameters = model.params
        self.method = method
        self.t_end = self.params.t_end if t_end is None else float(t_end)
        self.stop_at_stick = until == STOP_AT_STICK
        self.row_size = row_size
        self.n_restarts = 0
        self.stop: str | None = None

    # --- the run ---------------------------------------------------------------------
    def run(self, start: HybridState) -> RunResult:
        """Integrate from ``start`` to the end time or the stop asked for; the result, with
        ``info["stop"]`` saying why it stopped (``"t_end"``, ``"stick"``, ``"section"``).
        Raises :class:`SimulationError` (its ``partial`` the result so far)."""
        grid = output_times(self.params, start.t, self.t_end)
        # the grid and a few switch rows: a record's row array seldom grows
        self.record = RunRecord(self.params, self.row_size, grid.size + 32,
                                chatter_count=self.model.chatter_count,
                                chatter_dwell=self.model.chatter_dwell)
        self.output = OutputGrid(self.record, grid, start.mode)
        t0 = _time.perf_counter()
        integ = self.integ
        started = False
        try:
            integ.begin(start, self.output)
            started = True
            t, row, w = integ.current()
            self.output.label = self.model.label(integ.mode, w)
            self.output.row(t, row)
            while self.stop is None:
                self.take(integ.advance(self.t_end, self.params.max_steps - integ.n_steps))
        except ArithmeticError as exc:
            raise overflow_error(self.params, integ.current()[0] if started else start.t,
                                 exc) from None
        except NumericalOverflowError:  # bad input: no partial result
            raise
        except SimulationError as exc:
            if started:  # the latest state reached is the last row
                t, row, _ = integ.current()
                self.output.row(t, row)
            self.record.status = f"failed: {exc}"
            self.record.wall_time = _time.perf_counter() - t0
            exc.partial = self.result()
            raise
        self.record.wall_time = _time.perf_counter() - t0
        return self.result()

    def result(self) -> RunResult:
        """The rows so far as a :class:`RunResult`."""
        fields, counters, info, final = self.integ.outputs(self.record)
        counters = {**counters, "n_restarts": self.n_restarts}
        info = {**info, "stop": self.stop or "t_end"}
        return self.record.finish(self.method, fields, counters, info, self.model.set_valued,
                                  final)

    # --- one advance -------------------------------------------------------------------
    def take(self, adv: Advance) -> None:
        """Apply the rules of the module docstring to how one advance ended."""
        if adv.kind == ROOT:
            self.at_root(adv)
            if self.stop is None and adv.t >= self.t_end:
                self.stop = "t_end"
            return
        if adv.kind == STEP_LIMIT:
            raise TooManyStepsError(
                f"more than max_steps = {self.params.max_steps} {self.integ.step_name} steps "
                f"by τ = {adv.t:.6g}; raise 'max_steps' or check the parameters")
        self.settle_label()
        if adv.kind == END or adv.t >= self.t_end:
            self.stop = "t_end"

    def settle_label(self) -> None:
        """Relabel where the label is not the model's for the state (a missed crossing)."""
        t, row, w = self.integ.current()
        label = self.model.label(self.integ.mode, w)
        if label is not self.output.label:
            self.switch_label(t, row, label)

    def switch_label(self, t: float, row: Any, label: Mode) -> None:
        before, self.output.label = self.output.label, label
        self.output.row(t, row)
        self.record.switch(t, before, label)

    def at_root(self, adv: Advance) -> None:
        integ, model = self.integ, self.model
        if RUNAWAY in adv.fired:
            t, row, _ = integ.current()
            self.output.row(t, row)
            raise ThermalRunawayError(
                f"thermal runaway at τ = {t:.6g}: pressure p = {integ.switch_state().p:.4g} "
                f"reaches {RUNAWAY_PRESSURE:g} (frictional thermoelastic instability; "
                "reduce 'gamma' or the sliding speed)")
        terminal = [SLOT_NAMES[i] for i in adv.fired if SLOTS[i].terminal]
        if adv.section and not terminal:
            t, row, _ = integ.current()
            self.output.row(t, row)
            self.stop = "section"
            return
        mode = integ.mode
        if not terminal:  # a band crossing: the output label may change, not the mode
            if model.set_valued or mode is Mode.SEPARATED or not adv.fired:
                return
            label = model.relabel([SLOT_NAMES[i] for i in adv.fired], integ.switch_state())
            if label is not self.output.label:
                t, row, _ = integ.current()
                self.switch_label(t, row, label)
            return
        step = model.transition(mode, terminal, integ.switch_state())
        integ.restart(step.mode, step.zero_slip)
        self.n_restarts += 1
        t, row, w = integ.current()
        if not step.switched:  # a restart in the same mode (a round-off root): same label
            self.record.book.count_dwell(t)
            return
        self.switch_label(t, row, model.label(step.mode, w))
        if self.stop_at_stick and step.mode is Mode.STICK:
            self.stop = "stick"
