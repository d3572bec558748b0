"""shaftpad: thermoelastic frictional contact of a rotating shaft in a braking pad.

Stick–slip vibration, frictional heating, thermal expansion, contact pressure and wear,
after the paper in ``shared/paper`` (equation numbers in the docstrings are the paper's).

>>> import shaftpad
>>> ds = shaftpad.simulate(shaftpad.Parameters(t_end=1.0))   # doctest: +SKIP
"""

__version__ = "0.1.0"

from shaftpad.io.dataset import write_netcdf
from shaftpad.model.casefile import load_case
from shaftpad.model.modes import Mode
from shaftpad.model.parameters import CaseFileError, ParameterError, Parameters
from shaftpad.model.switching import (
    ChatteringError,
    SimulationError,
    ThermalRunawayError,
    TooManyEventsError,
    TooManyStepsError,
)
from shaftpad.simulation import simulate

__all__ = [
    "__version__",
    "CaseFileError",
    "ChatteringError",
    "Mode",
    "ParameterError",
    "Parameters",
    "SimulationError",
    "ThermalRunawayError",
    "TooManyEventsError",
    "TooManyStepsError",
    "load_case",
    "simulate",
    "write_netcdf",
]
