"""The Dataset of a parameter sweep (:func:`shaftpad.analysis.studies.sweep.run_sweep`): one
dimension per swept parameter, the metrics of each run as variables on them, optionally
every run's time series on a common grid, and the base parameters as global attributes with
``kind = "sweep"``."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import xarray as xr

from shaftpad.io.dataset import VARIABLES, coordinate_attrs
from shaftpad.io.provenance import file_attrs, python_history
from shaftpad.model.modes import FLAG_MEANINGS, FLAG_VALUES
from shaftpad.model.parameters import Parameters

__all__ = ["sweep_dataset"]

#: the title of every sweep file
TITLE = "shaftpad parameter sweep: thermoelastic frictional contact of a shaft and a braking pad"


def sweep_dataset(axes: Sequence[tuple[str, np.ndarray]], base: Parameters,
                  metrics: Mapping[str, tuple[str, str]], values: Mapping[str, np.ndarray],
                  counts: Mapping[str, int], missing_int: int,
                  time_grid: np.ndarray | None = None,
                  series: Mapping[str, np.ndarray] | None = None) -> xr.Dataset:
    """The sweep Dataset.

    ``axes``: (parameter, values) per swept dimension, in order; ``metrics``: name →
    (long_name, kind), kind ``"s"`` for text, ``"i"`` for integers (``missing_int`` where a
    run has no value), else a float; ``values``: each metric's array over the grid;
    ``counts``: the runs ``completed``, ``failed`` and ``pending``; ``time_grid`` and
    ``series``: the common τ grid and each variable's (grid…, τ) array, for a sweep with
    trajectories.
    """
    dims = tuple(name for name, _ in axes)
    coords: dict[str, Any] = {
        name: (name, np.asarray(vals), {"long_name": Parameters.describe(name), "units": "1"})
        for name, vals in axes}
    data_vars: dict[str, Any] = {}
    for name, (long_name, kind) in metrics.items():
        attrs = {"long_name": long_name}
        if kind != "s":
            attrs["units"] = "s" if name == "wall_time" else "1"
        if kind == "i":
            attrs["comment"] = f"{missing_int}: no value (run failed or pending)"
        data_vars[name] = (dims, values[name], attrs)
    if time_grid is not None:
        coords["tau"] = ("tau", time_grid, coordinate_attrs()["tau"])
        for name, arr in (series or {}).items():
            long_name, units, symbol = VARIABLES[name]
            attrs = {"long_name": long_name, "units": units, "symbol": symbol}
            if name == "mode":
                attrs.update(flag_values=np.array(FLAG_VALUES, dtype=np.int8),
                             flag_meanings=FLAG_MEANINGS,
                             comment=f"{missing_int}: no value (outside the run, failed or "
                                     "pending)")
            data_vars[name] = (dims + ("tau",), arr, attrs)
    attrs = file_attrs(TITLE, python_history("shaftpad.analysis.studies.sweep.run_sweep(...)"),
                       base, method="fv", omit=dims)
    attrs.update({
        "kind": "sweep",
        "swept_parameters": " ".join(dims),
        "trajectories": int(time_grid is not None),
        "n_runs": int(np.prod([len(vals) for _, vals in axes])),
        "n_completed": counts["completed"],
        "n_failed": counts["failed"],
        "n_pending": counts["pending"],
    })
    return xr.Dataset(data_vars=data_vars, coords=coords, attrs=attrs)
