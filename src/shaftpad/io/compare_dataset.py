"""The Dataset of a comparison of the two methods (:mod:`shaftpad.analysis.studies.compare`):
both solutions on one grid, their differences and the verdict.

Variables ``<name>_fv``, ``<name>_kernel`` and ``<name>_diff`` (kernel − fv) for every
variable of :data:`shaftpad.schema.VARIABLES` (``mode`` without a difference); each run's
event table as ``event_time_fv`` on dimension ``event_fv`` (and ``_kernel``); the global
attributes of :func:`shaftpad.io.provenance.file_attrs` with the comparison's own.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import xarray as xr

from shaftpad.io.provenance import file_attrs, python_history
from shaftpad.model.parameters import Parameters
from shaftpad.schema import EVENT_VARIABLES, VARIABLES

__all__ = ["TITLE", "comparison_dataset"]

TITLE = "shaftpad compare: finite-volume DAE against the Green's-function solution"


def comparison_dataset(params: Parameters, fv: xr.Dataset, kernel: xr.Dataset,
                       grid: np.ndarray, fv_grid: Mapping[str, np.ndarray],
                       kernel_grid: Mapping[str, np.ndarray], verdict: Mapping[str, Any],
                       relative: Mapping[str, float]) -> xr.Dataset:
    """Both runs ``fv`` and ``kernel`` of ``params``, resampled on ``grid`` (``fv_grid``,
    ``kernel_grid``: every schema variable there), and their differences in one Dataset.

    ``verdict`` holds the comparison's global attributes (tolerance, passed, early-window
    pressure difference); ``relative`` the largest relative difference of each compared
    variable, stored as ``max_rel_diff_<name>``; both wall times and the kernel's modes are
    taken from the runs.
    """
    data: dict[str, tuple] = {}
    for name, (long_name, units, _) in VARIABLES.items():
        dims = ("tau", "r") if name == "theta" else ("tau",)
        for tag, src in (("fv", fv_grid), ("kernel", kernel_grid)):
            attrs = {"long_name": f"{long_name} ({tag})", "units": units}
            if name == "mode":
                attrs.update({k: fv["mode"].attrs[k] for k in ("flag_values", "flag_meanings")})
            data[f"{name}_{tag}"] = (dims, src[name], attrs)
        if name != "mode":
            data[f"{name}_diff"] = (dims, kernel_grid[name] - fv_grid[name],
                                    {"long_name": f"{long_name}: kernel − fv", "units": units})
    for tag, ds in (("fv", fv), ("kernel", kernel)):
        for name in EVENT_VARIABLES:
            data[f"{name}_{tag}"] = ((f"event_{tag}",), ds[name].values, dict(ds[name].attrs))
    attrs = file_attrs(TITLE, python_history("shaftpad.analysis.studies.compare.compare(...)"),
                       params)
    attrs.update(verdict)
    attrs.update({
        "wall_time_fv": float(fv.attrs["wall_time"]),
        "wall_time_kernel": float(kernel.attrs["wall_time"]),
        "kernel_modes": int(kernel.attrs["kernel_modes"]),
    })
    attrs.update({f"max_rel_diff_{k}": v for k, v in relative.items()})
    coords = {"tau": ("tau", grid, dict(fv.tau.attrs)),
              "r": ("r", fv.r.values, dict(fv.r.attrs)),
              **({"r_bounds": fv.r_bounds} if "r_bounds" in fv.coords else {})}
    return xr.Dataset(data, coords=coords, attrs=attrs)
