"""Pool workers die with the main process of a sweep, however it ends.

A ``shaftpad sweep --workers 2`` runs in a session of its own; once its two workers run,
the main process gets a signal. Afterwards no process of the session may be left (zombies
waiting for a reaper are dead), and stdout reaches end-of-file (so ``… | tee log`` ends).
Every wait is bounded. Starting Python and forking two workers takes about 3 s, so only
``kill -9`` (the case no handler can soften) is in the default suite.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import xarray as xr

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="process groups are read from /proc")

#: seconds for the sweep to start its workers, and for its processes to end after a signal
START_TIMEOUT, END_TIMEOUT = 60.0, 10.0
#: short runs (about 0.05 s), so many are done when the signal comes, and so many that the
#: sweep is still running
CASE = "m0 = 0.0\nomega1_0 = 4.0\nt_end = 12.0\nn_cells = 10\n"
GRID = "k_z=0:0.2:2000"


def live_processes(session: int) -> list[int]:
    """The processes of session ``session`` that are not zombies, from /proc."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:  # ended meanwhile
            continue
        state, sid = fields[0], int(fields[3])
        if sid == session and state not in ("Z", "X"):
            found.append(int(entry.name))
    return found


def wait_until(condition, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.1)
    return condition()


def _sweep_then_signal(tmp_path: Path, signum: int) -> tuple[subprocess.Popen, Path]:
    case = tmp_path / "long.toml"
    case.write_text(CASE, encoding="utf-8")
    out = tmp_path / "s.nc"
    shaftpad = Path(sys.executable).with_name("shaftpad")
    command = [str(shaftpad), "sweep", str(case), "--grid", GRID, "--workers", "2",
               "-q", "-o", str(out)]
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True)
    try:
        # main and two workers forked from it
        started = wait_until(lambda: len(live_processes(proc.pid)) >= 3, START_TIMEOUT)
        assert started, f"the workers did not start: {live_processes(proc.pid)}"
        time.sleep(1.5)  # runs finish: the workers are inside their runs
        os.kill(proc.pid, signum)
        proc.communicate(timeout=END_TIMEOUT)  # end of file on stdout: nobody holds it
    except BaseException:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        raise
    return proc, out


def _assert_no_orphans(proc: subprocess.Popen) -> None:
    assert wait_until(lambda: not live_processes(proc.pid), END_TIMEOUT), \
        f"left alive: {live_processes(proc.pid)}"


def test_kill_9_leaves_no_worker(tmp_path):
    proc, _ = _sweep_then_signal(tmp_path, signal.SIGKILL)
    assert proc.returncode == -signal.SIGKILL
    _assert_no_orphans(proc)


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP])
def test_term_and_hup_checkpoint_and_leave_no_worker(tmp_path, signum):
    proc, out = _sweep_then_signal(tmp_path, signum)
    assert proc.returncode == 128 + signum
    _assert_no_orphans(proc)
    ds = xr.load_dataset(out)  # the final checkpoint: a complete file
    assert ds.attrs["n_pending"] > 0 and ds.attrs["n_completed"] > 0
    assert not list(tmp_path.glob(".*.tmp"))
