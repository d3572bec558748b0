"""The ways a run can stop before τ_end, one exception class each.

Every class carries what was computed: ``partial`` is the run's
:class:`~shaftpad.model.run.RunResult` (set by the integrator that stopped) and ``dataset``
the same as a Dataset (set by :func:`shaftpad.simulate`).
"""

from __future__ import annotations

import dataclasses
from typing import Any

from shaftpad.model.parameters import ParameterError, Parameters

__all__ = [
    "ChatteringError",
    "NumericalOverflowError",
    "SimulationError",
    "ThermalRunawayError",
    "TooManyEventsError",
    "TooManyStepsError",
    "large_parameters",
    "overflow_error",
]

#: a parameter of larger magnitude is named as a likely cause of an overflow
LARGE_PARAMETER = 1e6
#: settings that are not physical magnitudes (never named as a cause)
_SETTINGS = {"t_end", "output_step", "n_cells", "rtol", "atol", "max_events", "max_steps"}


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

    The last row of ``partial`` is the state where p reaches the bound (a located root).
    """


class NumericalOverflowError(SimulationError, ParameterError):
    """The parameters drive the state beyond double precision (an arithmetic overflow in
    the solver): bad input, reported as such, with no partial result."""


def large_parameters(params: Parameters) -> list[str]:
    """``name = value`` of the physical parameters of magnitude above :data:`LARGE_PARAMETER`
    (the model is scaled so that they are of order one)."""
    return [f"{f.name} = {getattr(params, f.name):.3g}" for f in dataclasses.fields(params)
            if f.name not in _SETTINGS and isinstance(getattr(params, f.name), int | float)
            and abs(getattr(params, f.name)) > LARGE_PARAMETER]


def overflow_error(params: Parameters, t: float,
                   exc: BaseException | str) -> NumericalOverflowError:
    """The error for an arithmetic overflow at τ = t, naming the :func:`large_parameters`."""
    large = large_parameters(params)
    cause = (f"parameters far from order one: {', '.join(large)}" if large
             else "check the parameters")
    return NumericalOverflowError(
        f"arithmetic overflow at τ = {t:.6g} ({exc}): the state leaves double precision; "
        f"{cause}")
