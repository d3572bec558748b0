"""``python tests/slow_writes.py N SECONDS shaftpad-arguments...``: the shaftpad command line
with its N-th netCDF write (counted from 1) made slow, so that a test can send a signal
while that write is under way: every variable written then sleeps SECONDS while it holds
xarray's file lock, which a handler raising there leaves taken, as inside the C library. A module of
its own, light to import, run in a subprocess."""

from __future__ import annotations

import sys
import time

import xarray as xr
from xarray.backends.netCDF4_ import NetCDF4ArrayWrapper


def main() -> int:
    slow_call, seconds = int(sys.argv[1]), float(sys.argv[2])
    calls = {"n": 0}
    to_netcdf, setitem = xr.Dataset.to_netcdf, NetCDF4ArrayWrapper.__setitem__

    def counted(self, *args, **kwargs):
        calls["n"] += 1
        return to_netcdf(self, *args, **kwargs)

    def slow(self, key, value):
        if calls["n"] == slow_call:
            # taken and released as the C library does: an exception in between (a
            # handler raising) leaves the lock taken
            self.datastore.lock.acquire()
            time.sleep(seconds)
            self.datastore.lock.release()
        return setitem(self, key, value)

    xr.Dataset.to_netcdf = counted
    NetCDF4ArrayWrapper.__setitem__ = slow
    if "--checkpoint-every-run" in sys.argv:  # a sweep checkpoint after every run
        import functools

        import shaftpad.analysis.studies.sweep as sweep

        sys.argv.remove("--checkpoint-every-run")
        sweep.run_sweep = functools.partial(sweep.run_sweep, checkpoint_interval=0.0)
    from shaftpad.cli import main as shaftpad

    return shaftpad(sys.argv[3:])


if __name__ == "__main__":
    sys.exit(main())
