"""The ways a run can stop before τ_end, one exception class each.

Every class carries what was computed: ``partial`` is the run's
:class:`~shaftpad.model.run.RunResult` (set by the integrator that stopped) and ``dataset``
the same as a Dataset (set by :func:`shaftpad.simulate`).
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "ChatteringError",
    "SimulationError",
    "ThermalRunawayError",
    "TooManyEventsError",
    "TooManyStepsError",
]


class SimulationError(RuntimeError):
    """A run stopped before τ_end. ``partial`` holds what was computed."""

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
    """Dense (Zeno-like) stick–slip switching, see :class:`shaftpad.model.run.SwitchBook`."""


class ThermalRunawayError(SimulationError):
    """The pressure exceeded the runaway bound: frictional thermoelastic instability.

    The last row of ``partial`` is the first state beyond the bound.
    """
