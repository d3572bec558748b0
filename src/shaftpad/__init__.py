"""shaftpad: thermoelastic frictional contact of a rotating shaft in a braking pad.

Stick–slip vibration, frictional heating, thermal expansion, contact pressure and wear,
after the model of ``docs/model.md`` (equation numbers in the docstrings are the paper's).

>>> import shaftpad
>>> ds = shaftpad.simulate(shaftpad.Parameters(t_end=1.0))   # doctest: +SKIP

The public names are imported on first use (a module ``__getattr__``), so that
``import shaftpad`` — and the command line's ``--help`` — does not load xarray, SciPy or
scikit-sundae.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from shaftpad._version import __version__

#: public name → the module that defines it
_EXPORTS: dict[str, str] = {
    "write_netcdf": "shaftpad.io.dataset",
    "join_results": "shaftpad.io.join",
    "open_result": "shaftpad.io.reading",
    "load_case": "shaftpad.model.casefile",
    "ChatteringError": "shaftpad.model.errors",
    "NumericalOverflowError": "shaftpad.model.errors",
    "SimulationError": "shaftpad.model.errors",
    "ThermalRunawayError": "shaftpad.model.errors",
    "TooManyEventsError": "shaftpad.model.errors",
    "TooManyStepsError": "shaftpad.model.errors",
    "Mode": "shaftpad.model.modes",
    "CaseFileError": "shaftpad.model.parameters",
    "ParameterError": "shaftpad.model.parameters",
    "Parameters": "shaftpad.model.parameters",
    "HybridState": "shaftpad.model.run",
    "Hyperplane": "shaftpad.model.run",
    "RunResult": "shaftpad.model.run",
    "integrate": "shaftpad.simulation",
    "simulate": "shaftpad.simulation",
    "state_from_dataset": "shaftpad.simulation",
}

__all__ = [
    "__version__",
    "CaseFileError",
    "HybridState",
    "Hyperplane",
    "RunResult",
    "ChatteringError",
    "Mode",
    "NumericalOverflowError",
    "ParameterError",
    "Parameters",
    "SimulationError",
    "ThermalRunawayError",
    "TooManyEventsError",
    "TooManyStepsError",
    "integrate",
    "join_results",
    "load_case",
    "open_result",
    "simulate",
    "state_from_dataset",
    "write_netcdf",
]

if TYPE_CHECKING:  # the eager imports, for type checkers and IDEs
    from shaftpad.io.dataset import write_netcdf
    from shaftpad.io.join import join_results
    from shaftpad.io.reading import open_result
    from shaftpad.model.casefile import load_case
    from shaftpad.model.errors import (
        ChatteringError,
        NumericalOverflowError,
        SimulationError,
        ThermalRunawayError,
        TooManyEventsError,
        TooManyStepsError,
    )
    from shaftpad.model.modes import Mode
    from shaftpad.model.parameters import CaseFileError, ParameterError, Parameters
    from shaftpad.model.run import HybridState, Hyperplane, RunResult
    from shaftpad.simulation import integrate, simulate, state_from_dataset


def __getattr__(name: str) -> Any:
    """Import a public name from its module on first access, then keep it here."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'shaftpad' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})
