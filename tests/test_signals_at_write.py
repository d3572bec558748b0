"""A signal that arrives while a file is being written: the command ends within seconds,
the old file is intact and no temporary is left.

The write is made slow by ``tests/slow_writes.py`` (each variable sleeps while it holds
xarray's file lock), and the signal is sent once the temporary file exists: the moment at
which a handler raising inside the netCDF library left its lock taken and the process hung.
Each case starts a Python process (about 3 s), so one is in the default suite.
"""

from __future__ import annotations

import hashlib
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import xarray as xr

from shaftpad.io.files import WRITE_GRACE

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")

HOOK = Path(__file__).with_name("slow_writes.py")
CASE = "m0 = 0.0\nomega1_0 = 4.0\nt_end = 0.5\nn_cells = 8\n"
#: seconds each variable of the slow write sleeps: the write takes far longer than the grace;
#: a sweep's checkpoint is completed before the sweep stops, so it is made less slow
SLOW, SLOW_CHECKPOINT = 2.0, 0.2
#: seconds to start Python and reach the write; to end after the signal (the grace period,
#: the removal of the temporary, the interpreter's exit)
START_TIMEOUT, END_TIMEOUT = 120.0, WRITE_GRACE + 4.0


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def temporaries(folder: Path) -> list[Path]:
    return sorted(folder.glob(".*.tmp"))


def wait_for(condition, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.05)
    return False


def signal_at_write(tmp_path: Path, signum: int, slow_call: int, slow: float, *argv: str
                    ) -> tuple[int, str, float]:
    """Run ``shaftpad ARGV`` with write number ``slow_call`` slow (``slow`` seconds per
    variable); send ``signum`` once its temporary file exists; return the exit code, stderr
    and the seconds from the signal to the end."""
    proc = subprocess.Popen([sys.executable, str(HOOK), str(slow_call), str(slow), *argv],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        started = wait_for(lambda: any(p.is_dir() and any(p.iterdir())
                                       for p in temporaries(tmp_path)), START_TIMEOUT)
        assert started, proc.communicate(timeout=5)
        time.sleep(0.3)  # well inside the first variable's locked, slow write
        sent = time.monotonic()
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=END_TIMEOUT)
        return proc.returncode, err, time.monotonic() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_sigterm_during_the_netcdf_write_of_a_run(tmp_path):
    (tmp_path / "case.toml").write_text(CASE, encoding="utf-8")
    old = tmp_path / "r.nc"
    old.write_bytes(b"CDF\x01 an earlier result that must survive\n")
    before = digest(old)
    code, err, seconds = signal_at_write(tmp_path, signal.SIGTERM, 1, SLOW, "run", "case.toml",
                                         "-q", "-o", "r.nc")
    assert code == 128 + signal.SIGTERM, err
    assert err.strip() == "shaftpad run: interrupted (SIGTERM)"
    assert seconds < END_TIMEOUT
    assert digest(old) == before and not temporaries(tmp_path)


@pytest.mark.slow(reason="two sweeps in Python processes, a checkpoint slowed: 15 s")
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGHUP])
def test_signal_during_a_sweep_checkpoint_keeps_the_computed_points(signum, tmp_path):
    # write 1 loads the writer's modules (the warm-up), write 2 is the first checkpoint,
    # after the first run: it is slow and completed, then the sweep stops
    (tmp_path / "case.toml").write_text(CASE, encoding="utf-8")
    code, err, seconds = signal_at_write(
        tmp_path, signum, 2, SLOW_CHECKPOINT, "--checkpoint-every-run", "sweep",
        "case.toml", "--grid", "k_z=0:0.1:40", "--workers", "1", "-q", "-o", "s.nc")
    assert code == 128 + signum, err
    assert err.strip() == f"shaftpad sweep: interrupted ({signal.Signals(signum).name})"
    ds = xr.load_dataset(tmp_path / "s.nc")
    assert seconds < len(ds.variables) * SLOW_CHECKPOINT + END_TIMEOUT
    status = ds.status.values
    assert (status == "completed").sum() >= 1 and set(status) <= {"completed", "pending"}
    assert not temporaries(tmp_path)


@pytest.mark.slow(reason="a run of 2e5 rows and its real, compressed write: about 8 s")
def test_sigterm_during_a_large_real_write(tmp_path):
    # no write is slowed (write 0 never comes): the signal lands in the netCDF library's
    # own compression and writing, whose thread is abandoned at the process's exit
    (tmp_path / "case.toml").write_text(
        "m0 = 0.0\nomega1_0 = 4.0\nt_end = 2.0\nn_cells = 40\noutput_step = 1e-5\n",
        encoding="utf-8")
    old = tmp_path / "r.nc"
    old.write_bytes(b"CDF\x01 an earlier result that must survive\n")
    before = digest(old)
    code, err, seconds = signal_at_write(tmp_path, signal.SIGTERM, 0, 0.0, "run",
                                         "case.toml", "-q", "-o", "r.nc")
    assert code == 128 + signal.SIGTERM, err
    assert err.strip() == "shaftpad run: interrupted (SIGTERM)"
    assert seconds < END_TIMEOUT
    assert digest(old) == before and not temporaries(tmp_path)
