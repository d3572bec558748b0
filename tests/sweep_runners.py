"""Runners for sweeps on a process pool: a module of its own, light to import, since every
new worker imports it to unpickle the runner (the test modules import matplotlib)."""

from __future__ import annotations

import os
import signal

import xarray as xr

import shaftpad


def killing_runner(params: shaftpad.Parameters) -> xr.Dataset:
    """Kills its own worker process at k_z = 0.1 (as the kernel's OOM killer would)."""
    if params.k_z == 0.1:
        os.kill(os.getpid(), signal.SIGKILL)
    return shaftpad.simulate(params)
