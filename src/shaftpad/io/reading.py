"""Reading a result back: :func:`open_result`, indexed by τ or, for an SI case, by seconds."""

from __future__ import annotations

import os

import xarray as xr

from shaftpad.io.dataset import upgrade_time_coordinate
from shaftpad.model.parameters import ParameterError

__all__ = ["INDEXES", "open_result"]

#: what a result can be indexed by: the dimensionless time, or seconds (a [physical] case)
INDEXES = ("tau", "time_s")


def open_result(path: str | os.PathLike[str], index: str = "tau") -> xr.Dataset:
    """The result file ``path`` loaded into memory, its rows indexed by ``index``.

    ``index="tau"`` (default) keeps the dimensionless time τ as the dimension;
    ``index="time_s"`` makes the time in seconds of a case with a ``[physical]`` table the
    dimension (``ds.sel(time_s=0.1295, method="nearest")`` selects by seconds), with τ kept
    as a coordinate beside it. Files written before τ was named ``tau`` are read too.
    ParameterError for another ``index``, or ``"time_s"`` on a file without SI times.
    """
    if index not in INDEXES:
        raise ParameterError(f"index = {index!r} is not allowed: must be one of {INDEXES}")
    ds = upgrade_time_coordinate(xr.load_dataset(path))
    if index == "time_s":
        if "time_s" not in ds.variables:
            raise ParameterError(f"index = 'time_s': '{os.fspath(path)}' has no time_s (it is "
                                 "not from a case with a [physical] table); use index='tau'")
        ds = ds.swap_dims({"tau": "time_s"})
    return ds
