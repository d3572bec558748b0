"""No data loss, no tracebacks, bounded work: one test per defect, on the command line.

Each test asserts the exit code, the one-line message (naming the key, path or option) and
the state of the files afterwards. Orphaned workers are in ``test_orphans.py``.
"""

from __future__ import annotations

import errno
import functools
import hashlib
import os
import signal
import stat
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from shaftpad.analysis.studies.sweep import run_sweep
from shaftpad.cli import main
from shaftpad.io.files import partial_path

#: a valid, very short case (a braking start): about 0.05 s to simulate
GOOD = "m0 = 0.0\nomega1_0 = 4.0\nt_end = 0.5\nn_cells = 8\n"
#: a pid above Linux's largest (pid_max is at most 2**22): no process has it
DEAD_PID = 2**22 + 12345

#: the work functions the commands import when they run (patched to prove none started)
SIMULATE, COMPARE = "shaftpad.simulation.simulate", "shaftpad.analysis.studies.compare.compare"
RUN_SWEEP = "shaftpad.analysis.studies.sweep.run_sweep"


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def one_line(code: int, err: str, expected_code: int, *fragments: str) -> str:
    """The exit code is ``expected_code`` and stderr is one line holding every fragment."""
    assert code == expected_code, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    return lines[0]


def cli(capsys, *argv) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.fixture
def case(tmp_path: Path) -> Path:
    path = tmp_path / "case.toml"
    path.write_text(GOOD, encoding="utf-8")
    return path


@pytest.fixture
def earlier(tmp_path: Path) -> Path:
    """An earlier result whose bytes must survive."""
    path = tmp_path / "result.nc"
    path.write_bytes(b"CDF\x01 an earlier result that must not be touched\n")
    return path


def no_work(*args, **kwargs):
    raise AssertionError("the work started although its output was refused")


def temporaries(folder: Path) -> list[Path]:
    return sorted(folder.glob(".*.tmp"))


# --- an output that is an input -------------------------------------------------------------


def test_run_refuses_to_write_over_its_case_file(case, capsys, monkeypatch):
    monkeypatch.setattr(SIMULATE, no_work)
    before = digest(case)
    code, _, err = cli(capsys, "run", case, "-o", case)
    one_line(code, err, 2, str(case), "it is the input")
    assert digest(case) == before


def test_run_refuses_the_case_file_under_another_name(case, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(SIMULATE, no_work)
    link = tmp_path / "link.nc"
    os.link(case, link)  # a hard link: the same file, another name
    code, _, err = cli(capsys, "run", case, "-o", link)
    one_line(code, err, 2, str(link), "it is the input")
    assert case.read_text(encoding="utf-8") == GOOD


@pytest.mark.parametrize("output", ["case.toml", "result.png"])
def test_compare_refuses_an_input_or_its_own_figure(output, case, tmp_path, capsys,
                                                    monkeypatch):
    # -o result.png: the netCDF file and the figure (<output>.png) would be one file
    monkeypatch.setattr(COMPARE, no_work)
    target = tmp_path / output
    code, _, err = cli(capsys, "compare", case, "-o", target)
    line = one_line(code, err, 2, str(target))
    assert "it is the input" in line or "also the output" in line
    assert case.read_text(encoding="utf-8") == GOOD and not (tmp_path / "result.png").exists()


@pytest.mark.parametrize("output", ["case.toml", "folder"])
def test_sweep_refuses_its_case_file_or_a_folder_before_the_work(output, case, tmp_path,
                                                                 capsys, monkeypatch):
    monkeypatch.setattr(RUN_SWEEP, functools.partial(run_sweep, runner=no_work))
    (tmp_path / "folder").mkdir()
    target = tmp_path / output
    code, _, err = cli(capsys, "sweep", case, "--grid", "k_z=0,0.1", "--workers", "1",
                       "-o", target)
    line = one_line(code, err, 2, str(target))
    assert "it is the input" in line or "it is a folder" in line
    assert case.read_text(encoding="utf-8") == GOOD
    assert not list((tmp_path / "folder").iterdir())


def test_sweep_refuses_its_figure_as_its_output(case, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(RUN_SWEEP, no_work)
    target = tmp_path / "s.png"
    code, _, err = cli(capsys, "sweep", case, "--grid", "k_z=0,0.1", "-o", target,
                       "--figure", target)
    one_line(code, err, 2, str(target), "also the output")
    assert not target.exists()


COMPUTE_MAP = "shaftpad.analysis.stability.stability_map.compute_map"


@pytest.mark.parametrize("output", ["case.toml", "map.png"])
def test_stability_map_refuses_its_case_file_or_its_own_figure(output, case, tmp_path,
                                                               capsys, monkeypatch):
    # --map case.toml would replace the case by HDF5; --map map.png would be written twice
    monkeypatch.setattr(COMPUTE_MAP, no_work)
    target = tmp_path / output
    if not target.exists():
        target.write_bytes(b"keep me")
    before = digest(target)
    code, _, err = cli(capsys, "stability", case, "--map", target, "--map-size", "3,3",
                       "--workers", "1")
    line = one_line(code, err, 2, str(target))
    assert "it is the input" in line or "is the path of the map's figure" in line
    assert digest(target) == before


def test_plot_refuses_to_draw_over_its_result(case, tmp_path, capsys):
    result = tmp_path / "r.nc"
    assert cli(capsys, "run", case, "-q", "-o", result)[0] == 0
    before = digest(result)
    renamed = tmp_path / "r.png"
    os.link(result, renamed)  # the result under a figure's name
    code, _, err = cli(capsys, "plot", result, "-o", renamed)
    one_line(code, err, 2, str(renamed), "it is the input")
    assert digest(result) == before


def test_sweep_refuses_an_existing_file_that_is_not_a_sweep(case, earlier, capsys):
    before = digest(earlier)
    code, _, err = cli(capsys, "sweep", case, "--grid", "k_z=0,0.1", "--workers", "1",
                       "-o", earlier)
    one_line(code, err, 2, str(earlier), "not a readable netCDF sweep file")
    assert digest(earlier) == before


# --- read-only, symbolic links, leftovers ---------------------------------------------------


def test_read_only_output_is_refused(case, earlier, capsys, monkeypatch):
    monkeypatch.setattr(SIMULATE, no_work)
    earlier.chmod(0o444)
    before = digest(earlier)
    code, _, err = cli(capsys, "run", case, "-o", earlier)
    one_line(code, err, 2, str(earlier), "read-only")
    assert digest(earlier) == before and stat.S_IMODE(earlier.stat().st_mode) == 0o444


def test_symlink_output_is_written_through_to_its_target(case, tmp_path, capsys):
    target = tmp_path / "store" / "result.nc"
    target.parent.mkdir()
    target.write_bytes(b"old")
    link = tmp_path / "latest.nc"
    link.symlink_to(target)
    code, _, err = cli(capsys, "run", case, "-q", "-o", link)
    assert code == 0, err
    assert link.is_symlink() and link.resolve() == target  # the link stays a link
    with xr.open_dataset(target) as ds:
        assert ds.attrs["status"] == "completed"
    assert not temporaries(tmp_path) and not temporaries(target.parent)


def test_leftover_temporaries_of_dead_writers_are_removed(case, earlier, capsys):
    folder = earlier.parent
    dead = folder / f".{earlier.name}.{DEAD_PID}-abc123.tmp"  # a writer killed midway
    older = folder / f".{earlier.name}.x7qz1k.tmp"  # the naming without a process id
    live = folder / f".{earlier.name}.{os.getpid()}-zz9.tmp"  # a writer still running
    other = folder / f".other.nc.{DEAD_PID}-abc123.tmp"  # another target's: not ours
    for path in (dead, older, live, other):
        path.write_bytes(b"half a file")
    code, _, err = cli(capsys, "run", case, "-q", "-o", earlier)
    assert code == 0, err
    assert not dead.exists() and not older.exists()
    assert live.exists() and other.exists()
    assert sorted(temporaries(folder)) == sorted([live, other])


# --- a run that stops early -------------------------------------------------------------------


def test_a_run_that_stops_early_keeps_the_earlier_result(case, earlier, capsys):
    before = digest(earlier)
    code, out, err = cli(capsys, "run", case, "--set", "max_steps=5", "-o", earlier)
    one_line(code, err, 1, "max_steps")
    partial = partial_path(earlier)
    assert partial == earlier.with_name("result.partial.nc")
    assert f"partial result written to {partial}" in out and "--force" in out
    assert digest(earlier) == before
    with xr.open_dataset(partial) as ds:
        assert ds.attrs["status"].startswith("failed")
        assert float(ds.tau[-1]) < 0.5  # stopped before t_end
    # --force: the partial result replaces the earlier file, as the user asked
    code, out, err = cli(capsys, "run", case, "--set", "max_steps=5", "--force",
                         "-o", earlier)
    assert code == 1 and f"partial result written to {earlier}" in out
    with xr.open_dataset(earlier) as ds:
        assert ds.attrs["status"].startswith("failed")


def test_a_run_that_stops_early_writes_its_output_when_nothing_is_there(case, tmp_path,
                                                                        capsys):
    out = tmp_path / "new.nc"
    code, printed, err = cli(capsys, "run", case, "--set", "max_steps=5", "-o", out)
    assert code == 1 and f"partial result written to {out}" in printed
    assert out.exists() and not partial_path(out).exists()


# --- a full disk, signals during a write ------------------------------------------------------


@pytest.mark.parametrize("failure", [RuntimeError("NetCDF: HDF error"),
                                     OSError(errno.ENOSPC, "No space left on device")])
def test_disk_full_one_line_and_the_earlier_file_untouched(failure, case, earlier, capsys,
                                                            monkeypatch):
    def full_disk(self, path, *args, **kwargs):
        Path(path).write_bytes(b"half a file")
        raise failure

    monkeypatch.setattr(xr.Dataset, "to_netcdf", full_disk)
    before = digest(earlier)
    code, _, err = cli(capsys, "run", case, "-o", earlier)
    line = one_line(code, err, 2, str(earlier))
    assert "NetCDF: HDF error" in line or "No space left" in line
    assert ".tmp" not in line and digest(earlier) == before
    assert not temporaries(earlier.parent)


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP])
def test_signal_during_a_write_removes_the_temporary_file(signum, case, earlier, capsys,
                                                          monkeypatch):
    def killed_midway(self, path, *args, **kwargs):
        Path(path).write_bytes(b"half a file")
        os.kill(os.getpid(), signum)
        time.sleep(5)  # the handler interrupts this at once
        raise AssertionError("the signal was not handled")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", killed_midway)
    before = digest(earlier)
    code, _, err = cli(capsys, "run", case, "-o", earlier)
    one_line(code, err, 128 + signum, "interrupted", signal.Signals(signum).name)
    assert digest(earlier) == before and not temporaries(earlier.parent)
    assert signal.getsignal(signum) is signal.SIG_DFL or callable(signal.getsignal(signum))


def _stopping_runner(signum, calls, params):
    """simulate; the third call sends ``signum`` to this process first."""
    calls.append(params)
    if len(calls) == 3:
        os.kill(os.getpid(), signum)
        time.sleep(5)  # the handler interrupts this at once
    import shaftpad

    return shaftpad.simulate(params)


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP])
def test_signal_during_a_sweep_writes_the_final_checkpoint(signum, case, tmp_path, capsys,
                                                           monkeypatch):
    calls: list = []
    runner = functools.partial(_stopping_runner, signum, calls)
    monkeypatch.setattr(RUN_SWEEP, functools.partial(run_sweep, runner=runner))
    out = tmp_path / "s.nc"
    code, _, err = cli(capsys, "sweep", case, "--grid", "k_z=0,0.05,0.1,0.2", "--workers",
                       "1", "-q", "-o", out)
    one_line(code, err, 128 + signum, "interrupted", signal.Signals(signum).name)
    ds = xr.load_dataset(out)  # complete: the two runs done before the signal, two pending
    assert list(ds.status.values) == ["completed", "completed", "pending", "pending"]
    assert not temporaries(tmp_path)


def test_sweep_checkpoint_on_a_full_disk_keeps_the_results(case, tmp_path, capsys,
                                                           monkeypatch):
    import shaftpad.analysis.studies.sweep.run as sweep_run

    out = tmp_path / "s.nc"
    grids = ["--grid", "k_z=0,0.1"]
    assert cli(capsys, "sweep", case, *grids, "--workers", "1", "-q", "-o", out)[0] == 0
    before = digest(out)
    real = sweep_run.write_netcdf
    failures = {"left": 1}

    def full_once(ds, path, *args, **kwargs):
        if failures["left"] and Path(path) == out:  # not the warm-up's probe file
            failures["left"] -= 1
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return real(ds, path, *args, **kwargs)

    # an extended sweep: the first checkpoint fails, the sweep goes on, the next one works
    monkeypatch.setattr(sweep_run, "write_netcdf", full_once)
    monkeypatch.setattr(RUN_SWEEP,
                        functools.partial(run_sweep, checkpoint_interval=0.0))
    code, _, err = cli(capsys, "sweep", case, "--grid", "k_z=0,0.1,0.2,0.3", "--workers", "1",
                       "-o", out)
    assert code == 0 and "checkpoint" in err and "No space left on device" in err
    assert list(xr.load_dataset(out).status.values) == ["completed"] * 4
    # a disk that stays full: one line, exit 2, and the file keeps every earlier result
    monkeypatch.setattr(sweep_run, "write_netcdf", lambda *a, **k: (_ for _ in ()).throw(
        OSError(errno.ENOSPC, "No space left on device", str(out))))
    before = digest(out)
    code, _, err = cli(capsys, "sweep", case, "--grid", "k_z=0,0.1,0.2,0.3,0.4", "--workers",
                       "1", "-q", "-o", out)
    assert code == 2 and err.strip().splitlines()[-1].endswith("No space left on device")
    assert "Traceback" not in err and digest(out) == before
    assert not temporaries(tmp_path)


# --- bounded work -----------------------------------------------------------------------------


#: the reproductions: each alone at the default t_end = 60 (6001 rows)
TOO_LARGE = [["t_end=1e7"], ["t_end=60", "output_step=1e-7"], ["t_end=60", "n_cells=100000"],
             ["t_end=1e308"]]


@pytest.mark.parametrize("settings", TOO_LARGE, ids=lambda s: s[-1])
@pytest.mark.parametrize("command", ["run", "compare"])
def test_an_output_too_large_is_refused_before_the_work(command, settings, case, tmp_path,
                                                        capsys, monkeypatch):
    monkeypatch.setattr(SIMULATE, no_work)
    monkeypatch.setattr(COMPARE, no_work)
    out = tmp_path / "x.nc"
    start = time.perf_counter()
    sets = [arg for s in settings for arg in ("--set", s)]
    code, _, err = cli(capsys, command, case, *sets, "-o", out)
    one_line(code, err, 2, "estimated", "--max-output 2 GB", settings[-1].split("=")[0])
    assert time.perf_counter() - start < 2.0 and not out.exists()


def test_max_output_is_settable_and_checked(case, tmp_path, capsys):
    out = tmp_path / "x.nc"
    # 51 rows x 55 columns x 8 bytes = 22.4 kB: over 1kB, under 4GB
    code, _, err = cli(capsys, "run", case, "--max-output", "1kB", "-o", out)
    one_line(code, err, 2, "estimated 22.4 kB", "--max-output 1 kB")
    assert not out.exists()
    assert cli(capsys, "run", case, "-q", "--max-output", "4GB", "-o", out)[0] == 0
    code, _, err = cli(capsys, "run", case, "--max-output", "lots", "-o", tmp_path / "y.nc")
    one_line(code, err, 2, "--max-output", "'lots'", "500MB")


@pytest.mark.parametrize(("extra", "fragments"), [
    (["--grid", "k_z=0:1:100000000"], ["COUNT = 100000000", "1000000 values per grid"]),
    (["--grid", "k_z=0.0:1.0:1000", "--grid", "m0=0.0:1.0:1000", "--max-output", "100MB"],
     ["sweep table of 1000000 runs", "--max-output 100 MB"]),
    (["--grid", "k_z=0,0.1", "--trajectories", "--set", "output_step=1e-9"],
     ["with trajectories", "raise output_step"]),
    (["--grid", "k_z=0,0.1", "--scheduler", "not a url"], ["--scheduler", "'not a url'"]),
])
def test_sweep_size_and_scheduler_checked_before_the_work(extra, fragments, case, tmp_path,
                                                          capsys, monkeypatch):
    monkeypatch.setattr(RUN_SWEEP, functools.partial(run_sweep, runner=no_work))
    out = tmp_path / "s.nc"
    start = time.perf_counter()
    code, _, err = cli(capsys, "sweep", case, *extra, "-o", out)
    one_line(code, err, 2, *fragments)
    assert time.perf_counter() - start < 5.0 and not out.exists()


# --- a sweep goes on past any failure ---------------------------------------------------------


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # the overflow is the point
def test_sweep_records_an_overflow_and_resumes_past_it(case, tmp_path, capsys):
    out = tmp_path / "s.nc"
    args = ["sweep", case, "--grid", "omega1_0=4,1e103,5", "--workers", "1", "-q", "-o", out]
    code, printed, err = cli(capsys, *args)
    assert code == 0, err
    ds = xr.load_dataset(out)
    assert list(ds.status.values) == ["completed", "failed", "completed"]
    assert ds.message.values[1] and "first failure" in printed
    code, printed, _ = cli(capsys, *args)  # the re-run does not crash there again
    assert code == 0 and "3 runs, 2 completed, 1 failed" in printed


def test_sweep_whose_every_run_failed_exits_1(case, tmp_path, capsys):
    out = tmp_path / "s.nc"
    code, _, err = cli(capsys, "sweep", case, "--grid", "max_events=1,2", "--set", "t_end=12",
                       "--workers", "1", "-q", "-o", out)
    one_line(code, err, 1, "every one of the 2 runs failed")
    assert (xr.load_dataset(out).status == "failed").all()


# --- a resume never drops completed work ------------------------------------------------------


def test_resume_with_a_smaller_grid_is_refused_and_the_file_kept(case, tmp_path, capsys):
    out = tmp_path / "s.nc"
    grids = ["--grid", "k_z=0,0.1,0.2", "--grid", "m0=0,0.5"]
    assert cli(capsys, "sweep", case, *grids, "--workers", "1", "-q", "-o", out)[0] == 0
    before = digest(out)
    code, _, err = cli(capsys, "sweep", case, "--grid", "k_z=0.1", "--grid", "m0=0.5",
                       "--workers", "1", "-q", "-o", out)
    one_line(code, err, 2, str(out), "5 finished runs outside the new grid",
             "first: k_z=0.0, m0=0.0")
    assert digest(out) == before
    # a larger grid resumes: the six stored runs are kept, two more computed
    assert cli(capsys, "sweep", case, "--grid", "k_z=0,0.1,0.2,0.3", "--grid", "m0=0,0.5",
               "--workers", "1", "-q", "-o", out)[0] == 0
    assert (xr.load_dataset(out).status.values == "completed").sum() == 8


def test_resume_asking_for_trajectories_is_refused_and_the_file_kept(case, tmp_path, capsys):
    out = tmp_path / "s.nc"
    assert cli(capsys, "sweep", case, "--grid", "k_z=0,0.1", "--workers", "1", "-q",
               "-o", out)[0] == 0
    before = digest(out)
    code, _, err = cli(capsys, "sweep", case, "--grid", "k_z=0,0.1", "--trajectories",
                       "--workers", "1", "-q", "-o", out)
    one_line(code, err, 2, str(out), "2 finished runs without trajectories")
    assert digest(out) == before


# --- overflow: nothing silently infinite, one line for the [physical] inputs ------------------


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # the huge speed is the point
def test_float32_keeps_double_precision_for_values_beyond_its_range(case, tmp_path, capsys):
    out = tmp_path / "r.nc"
    code, _, err = cli(capsys, "run", case, "--float32", "--set", "omega1_0=1e100", "-q",
                       "-o", out)
    assert code == 0, err
    ds = xr.open_dataset(out)
    try:
        for name in ("omega1", "phi1"):  # beyond 3.4e38: stored as double, finite
            assert ds[name].encoding["dtype"] == "float64"
            assert np.isfinite(ds[name].values).all() and abs(ds[name].values).max() > 1e38
        assert ds["pressure"].encoding["dtype"] == "float32"  # the rest is single
    finally:
        ds.close()


@pytest.mark.parametrize(("command", "settings", "group"), [
    ("run", {"R1": "1e200", "R2": "2e200"}, "epsilon = 2π R1² P* t*² / B2"),
    ("groups", {"R1": "1e200", "R2": "2e200"}, "epsilon = 2π R1² P* t*² / B2"),
    ("run", {"t_forcing": "1e-300"}, "delta = (t* / t_forcing)²"),
    ("run", {"B2": "1e-300", "k2": "1e300"}, "t* = sqrt(B2 / k2) / R2"),
])
def test_physical_inputs_beyond_double_precision_give_one_line(command, settings, group,
                                                               cases_dir, tmp_path, capsys):
    text = (cases_dir / "steel_shaft_bronze_bush.toml").read_text(encoding="utf-8")
    lines = [f"{line.split('=')[0].strip()} = {settings[line.split('=')[0].strip()]}"
             if line.split("=")[0].strip() in settings else line
             for line in text.splitlines()]
    si = tmp_path / "si.toml"
    si.write_text("\n".join(lines) + "\n", encoding="utf-8")
    extra = ["-o", tmp_path / "x.nc"] if command == "run" else []
    code, _, err = cli(capsys, command, si, *extra)
    one_line(code, err, 2, group, "outside double precision")
    assert not (tmp_path / "x.nc").exists()


# --- SUNDIALS stays off stdout; a continuation that stops early says so ----------------------


def _bi_1e30(tmp_path, capfd, max_steps: int) -> tuple[int, str, str]:
    # Bi = 1e30: SUNDIALS' logger warns at the first step (at the file-descriptor level) and,
    # after some 1e4 steps, IDA's corrector fails and scikit-sundae prints its error line
    case = tmp_path / "c.toml"
    case.write_text(f"t_end = 0.5\nn_cells = 8\nBi = 1e30\nmax_steps = {max_steps}\n",
                    encoding="utf-8")
    code = main(["run", str(case), "-q", "-o", str(tmp_path / "r.nc")])
    out, err = capfd.readouterr()
    assert out == f"partial result written to {tmp_path / 'r.nc'}\n"  # nothing of SUNDIALS
    return code, out, err


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_sundials_warnings_never_reach_stdout(tmp_path, capfd):
    code, _, err = _bi_1e30(tmp_path, capfd, 200)
    one_line(code, err, 1, "more than max_steps = 200 IDA steps")


@pytest.mark.slow(reason="IDA takes 8-50 s to fail on this case")
@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_sundials_error_lines_never_reach_stdout(tmp_path, capfd, monkeypatch):
    from sksundae._cy_ida import IDAMESSAGES

    # scikit-sundae's error line is the subject: the Python route all along
    monkeypatch.setenv("SHAFTPAD_BACKEND", "python")
    code, _, err = _bi_1e30(tmp_path, capfd, 1_000_000)
    line = one_line(code, err, 1, "IDA failed")
    # in IDA's own words; which test fails first (the corrector's convergence, the error
    # test) depends on the machine's round-off in a matrix of condition ~1e48
    assert any(text in line for text in IDAMESSAGES.values()), line


def test_a_continuation_that_stops_early_says_why_and_exits_1(tmp_path, capsys, monkeypatch):
    import shaftpad.analysis.orbits.continuation as continuation

    # no corrector step converges (as for --param m0=0.5:1e308): one point, then stuck
    monkeypatch.setattr(continuation, "_correct", lambda *args: None)
    case = tmp_path / "cycle.toml"
    case.write_text("m0 = 0.5\nomega1_0 = 0.0\nk_z = 0.0\nn_cells = 8\noutput_step = 0.05\n",
                    encoding="utf-8")
    out = tmp_path / "b.nc"
    code, printed, err = cli(capsys, "continue", case, "--param", "m0=0.5:0.55", "-o", out)
    one_line(code, err, 1, "the branch stopped at m0 = 0.5", "before the end m0 = 0.55",
             f"1 points written to {out}")
    assert xr.load_dataset(out).sizes["point"] == 1 and f"written {out}" in printed


def test_a_continuation_to_1e308_stops_in_one_line_without_numpy_warnings(tmp_path):
    """The issue's own case, in a process of its own so that its stderr is what a user
    sees: the overflows on the way stay silent, the one line says where it stopped."""
    import subprocess
    import sys

    case = tmp_path / "cycle.toml"
    case.write_text("m0 = 0.5\nomega1_0 = 0.0\nk_z = 0.0\nn_cells = 8\noutput_step = 0.05\n",
                    encoding="utf-8")
    out = tmp_path / "b.nc"
    proc = subprocess.run([sys.executable, "-m", "shaftpad.cli", "continue", str(case),
                           "--param", "m0=0.5:1e308", "-q", "-o", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 1, proc.stderr
    assert proc.stderr.strip().splitlines() == [
        f"shaftpad continue: failed: the branch stopped at m0 = 0.5, before the end "
        f"m0 = 1e+308: no orbit converged at the smallest step (1 points written to {out})"]
    assert "IDASolve" not in proc.stdout and xr.load_dataset(out).sizes["point"] == 1


# --- the small things: closed pipes, missing files, near names, empty results, --units ------


@pytest.mark.parametrize("argv", [["params", "--markdown"], ["params"]])
def test_a_closed_pipe_on_stdout_ends_quietly(argv):
    import os
    import subprocess
    import sys

    # the reader is gone before the first write, as `| head -c 0` leaves it: a closed pipe
    # whatever the timing (with a live reader, a short output fits the pipe's buffer)
    read_end, write_end = os.pipe()
    os.close(read_end)
    proc = subprocess.Popen([sys.executable, "-m", "shaftpad.cli", *argv],
                            stdout=write_end, stderr=subprocess.PIPE)
    os.close(write_end)
    assert proc.stderr is not None
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == 128 + signal.SIGPIPE and err == ""


def test_plot_of_a_missing_file_says_it_does_not_exist(tmp_path, capsys):
    code, _, err = cli(capsys, "plot", tmp_path / "nope.nc")
    one_line(code, err, 2, f"result file '{tmp_path / 'nope.nc'}' does not exist")


@pytest.mark.parametrize(("argv", "fragments"), [
    (["run", "CASE", "--set", "kz=0.1"], ["'kz' in --set", "did you mean 'k_z'?"]),
    (["sweep", "CASE", "--grid", "Omega1_0=0,1"], ["'Omega1_0' in --grid",
                                                   "did you mean 'omega1_0'?"]),
    (["run", "CASE", "--set", "xyz=1"], ["unknown parameter 'xyz' in --set; known"]),
])
def test_a_near_parameter_name_is_suggested(argv, fragments, case, tmp_path, capsys,
                                            monkeypatch):
    monkeypatch.setattr(SIMULATE, no_work)
    monkeypatch.setattr(RUN_SWEEP, no_work)
    argv = [case if a == "CASE" else a for a in argv]
    code, _, err = cli(capsys, *argv, "-o", tmp_path / "x.nc")
    one_line(code, err, 2, *fragments)


def test_plot_of_a_result_without_rows_is_refused(case, tmp_path, capsys):
    result = tmp_path / "r.nc"
    assert cli(capsys, "run", case, "-q", "-o", result)[0] == 0
    empty = tmp_path / "empty.nc"
    xr.load_dataset(result).isel(tau=slice(0, 0)).to_netcdf(empty)
    code, _, err = cli(capsys, "plot", empty, "-o", tmp_path / "e.png")
    one_line(code, err, 2, f"'{empty}' has no rows", "nothing to draw")
    assert not (tmp_path / "e.png").exists()


def test_units_si_where_it_cannot_apply_is_said(case, tmp_path, capsys):
    result, sweep = tmp_path / "r.nc", tmp_path / "s.nc"
    assert cli(capsys, "run", case, "-q", "-o", result)[0] == 0
    assert cli(capsys, "sweep", case, "--grid", "k_z=0,0.1", "--workers", "1", "-q",
               "-o", sweep)[0] == 0
    for path, what in ((sweep, "it is a sweep file"),
                       (result, "it is not the result of a [physical] case")):
        code, _, err = cli(capsys, "plot", path, "--units", "si", "-o", tmp_path / "f.png")
        one_line(code, err, 2, f"--units si cannot apply to '{path}'", what)
    assert not (tmp_path / "f.png").exists()
