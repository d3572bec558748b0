"""shaftpad: thermoelastic frictional contact of a rotating shaft in a braking pad.

Stick–slip vibration, frictional heating, thermal expansion, contact pressure and wear,
after the model of ``docs/model.md`` (equation numbers in the docstrings are the paper's).

>>> import shaftpad
>>> ds = shaftpad.simulate(shaftpad.Parameters(t_end=1.0))   # doctest: +SKIP
"""

__version__ = "0.1.0"

from shaftpad.io.dataset import write_netcdf
from shaftpad.model.casefile import load_case
from shaftpad.model.errors import (
    ChatteringError,
    SimulationError,
    ThermalRunawayError,
    TooManyEventsError,
    TooManyStepsError,
)
from shaftpad.model.modes import Mode
from shaftpad.model.parameters import CaseFileError, ParameterError, Parameters
from shaftpad.model.run import HybridState, Hyperplane, RunResult
from shaftpad.simulation import integrate, simulate, state_from_dataset

__all__ = [
    "__version__",
    "CaseFileError",
    "HybridState",
    "Hyperplane",
    "RunResult",
    "ChatteringError",
    "Mode",
    "ParameterError",
    "Parameters",
    "SimulationError",
    "ThermalRunawayError",
    "TooManyEventsError",
    "TooManyStepsError",
    "integrate",
    "load_case",
    "simulate",
    "state_from_dataset",
    "write_netcdf",
]
