"""What both solvers share about the hybrid system: the stick force, the initial mode, the
output grid, the switch table with its bounded-work rules, and the errors of a run.

Nothing here knows a discretisation: the finite-volume driver (:mod:`shaftpad.fv.driver`)
and the Green's-function solver (:mod:`shaftpad.kernel.stepper`) both build on it.

Bounded work (documented limits, each a :class:`SimulationError` subclass):

* at most ``max_events`` switches (:class:`TooManyEventsError`);
* dense (Zeno-like) switching: :data:`CHATTER_COUNT` consecutive switches (or same-mode
  restarts) each less than :data:`CHATTER_DWELL` · max(1, τ_end) after the previous one
  stop the run with :class:`ChatteringError`;
* thermal runaway — the frictional thermoelastic instability: the pressure exceeds
  :data:`RUNAWAY_PRESSURE` (p is scaled by the load; p → 1 for γ = k_z = 0) →
  :class:`ThermalRunawayError`, reported as such, not as a solver crash.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from shaftpad.model.forcing import h_M
from shaftpad.model.modes import Mode, slip_mode
from shaftpad.model.parameters import Parameters

__all__ = [
    "CHATTER_COUNT",
    "CHATTER_DWELL",
    "RUNAWAY_PRESSURE",
    "ChatteringError",
    "SimulationError",
    "SwitchBook",
    "ThermalRunawayError",
    "TooManyEventsError",
    "TooManyStepsError",
    "band_label",
    "contact_entry_mode",
    "initial_mode",
    "output_times",
    "stick_force",
    "stick_test",
]

#: number of consecutive short-dwell switches that count as dense (Zeno-like) switching
CHATTER_COUNT = 50
#: a dwell shorter than this fraction of max(1, τ_end) counts as short
CHATTER_DWELL = 1e-9
#: a pressure above this bound is reported as thermal runaway (p = 1 is the load scale P*)
RUNAWAY_PRESSURE = 1e6


class SimulationError(RuntimeError):
    """A run stopped before τ_end. ``partial`` holds what was computed (solver-specific)."""

    def __init__(self, message: str, partial: Any = None) -> None:
        super().__init__(message)
        self.partial = partial
        #: the partial result as a Dataset, set by :func:`shaftpad.simulate`
        self.dataset = None


class TooManyEventsError(SimulationError):
    """More than ``max_events`` mode switches."""


class TooManyStepsError(SimulationError):
    """More than ``max_steps`` solver steps over the run."""


class ChatteringError(SimulationError):
    """Dense stick–slip switching (Zeno-like chattering), see the module docstring."""


class ThermalRunawayError(SimulationError):
    """The pressure exceeded :data:`RUNAWAY_PRESSURE`: frictional thermoelastic instability.

    The last row of ``partial`` is the first state beyond the bound.
    """


def stick_force(params: Parameters, t: ArrayLike, phi2: ArrayLike,
                omega2: ArrayLike) -> float | np.ndarray:
    """λ that keeps ẇ = 0 in stick, from (15)–(16): (a_M m0 h_M + 2hω2 + φ2) / (a_M + ε)
    (floats, or arrays of output rows)."""
    pr = params
    hm = h_M(t, pr.delta)
    return (pr.a_M * pr.m0 * hm + 2.0 * pr.h * omega2 + phi2) / (pr.a_M + pr.epsilon)


def wear_speed(mode: Mode, w: float) -> tuple[float, float]:
    """(v, dv/dw) of the wear law (18), u̇_z = k_z v p: v = |w| in slip (either friction
    law; so wear never decreases, even where w is a little on the wrong side of its slip
    direction, inside the solver's error), 0 in stick and separation."""
    if mode is Mode.STICK or mode is Mode.SEPARATED:
        return 0.0, 0.0
    return abs(w), math.copysign(1.0, w)


def stick_test(params: Parameters, t: float, phi2: float, omega2: float, p: float) -> Mode:
    """At w = 0: stick if the stick force satisfies |λ_st| ≤ F0 p, else slip in its direction."""
    lam = stick_force(params, t, phi2, omega2)
    return Mode.STICK if abs(lam) <= params.F0 * p else slip_mode(lam)


def contact_entry_mode(params: Parameters, t: float, w: float, phi2: float, omega2: float,
                       gap: float) -> Mode:
    """The mode on (re-)entering contact: slip in the direction of w, or at w = 0 (to
    round-off) the stick test; with the regularised law its one contact mode."""
    if params.friction == "regularized":
        return Mode.SLIP_FORWARD
    if abs(w) > 1e3 * np.finfo(float).eps:
        return slip_mode(w)
    return stick_test(params, t, phi2, omega2, max(gap, 0.0))


def band_label(w: float, eps0: float) -> Mode:
    """The output label of the regularised law (23): ``stick`` inside |w| < ε0, else the
    slip direction."""
    return Mode.STICK if abs(w) < eps0 else slip_mode(w)


def initial_mode(params: Parameters) -> Mode:
    """The mode at τ = 0 (contact begins at once, MODEL.md).

    Slip in the direction of φ̇1(0) if it is non-zero; at rest, forward or backward slip by
    the sign of m0 (the stick force grows like τ², F0 p only like τ³); stick if m0 = 0 too.
    With the regularised law the contact mode is ``SLIP_FORWARD`` (no stick mode).
    """
    if params.friction == "regularized":
        return Mode.SLIP_FORWARD
    if params.omega1_0 != 0.0:
        return slip_mode(params.omega1_0)
    if params.m0 != 0.0:
        return slip_mode(params.m0)
    return Mode.STICK


def output_times(params: Parameters) -> np.ndarray:
    """The uniform output grid 0, Δ, 2Δ, … with τ_end itself as the last point."""
    n = int(np.floor(params.t_end / params.output_step + 1e-9))
    grid = np.arange(n + 1) * params.output_step
    if params.t_end - grid[-1] > 1e-9 * params.output_step:
        grid = np.append(grid, params.t_end)
    else:
        grid[-1] = params.t_end
    return grid


class SwitchBook:
    """The switch table ``events`` [(τ, mode before, mode after)] and its bounds."""

    def __init__(self, params: Parameters, events: list[tuple[float, int, int]]) -> None:
        self.params = params
        self.events = events
        self.short_dwells = 0
        self.last: float | None = None

    def record(self, t: float, before: Mode, after: Mode, partial: Any = None) -> None:
        """Add a switch; :class:`TooManyEventsError` beyond ``max_events``; the dwell rule."""
        self.events.append((float(t), int(before), int(after)))
        if len(self.events) > self.params.max_events:
            raise TooManyEventsError(
                f"more than max_events = {self.params.max_events} mode switches by "
                f"τ = {t:.6g}; raise 'max_events' or check the parameters", partial)
        self.count_dwell(t, partial)

    def count_dwell(self, t: float, partial: Any = None) -> None:
        """The dense-switching rule, over every switch, relabel and same-mode restart."""
        short = CHATTER_DWELL * max(1.0, self.params.t_end)
        if self.last is not None and t - self.last < short:
            self.short_dwells += 1
        else:
            self.short_dwells = 0
        self.last = t
        if self.short_dwells >= CHATTER_COUNT:
            raise ChatteringError(
                f"dense switching (Zeno-like) at τ = {t:.6g}: {CHATTER_COUNT} "
                f"consecutive switches or restarts less than {CHATTER_DWELL:g}·max(1, "
                "t_end) apart", partial)
