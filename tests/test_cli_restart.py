"""``shaftpad run --restart-from``: a run continued from a result's last row."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from figure_checks import assert_same_drawing
from shaftpad.cli import main
from shaftpad.plots.runs import figure_for_kind

#: tolerances of the runs compared: at rtol = atol = 1e-7 the event times of a whole run are
#: within 1.0e-4 of a reference at 1e-10 (measured, braking, 20 cells)
TIGHT = ["--set", "rtol=1e-7", "--set", "atol=1e-7", "--set", "n_cells=20"]
#: a restart resets IDA's order and step history, so the continued run takes other steps;
#: its event times may differ from the uninterrupted run's by the solver's own event error
#: at these tolerances (above), not more
EVENT_TOLERANCE = 1e-4


@pytest.mark.parametrize("case", ["braking", "acceleration"])
def test_restart_continues_the_run(case, tmp_path, cases_dir, capsys):
    path = str(cases_dir / f"{case}.toml")
    first, whole, rest = (tmp_path / f"{n}.nc" for n in ("first", "whole", "rest"))
    assert main(["run", path, *TIGHT, "--set", "t_end=30", "-q", "-o", str(first)]) == 0
    assert main(["run", path, *TIGHT, "--set", "t_end=60", "-q", "-o", str(whole)]) == 0
    assert main(["run", path, *TIGHT, "--set", "t_end=60", "--restart-from", str(first),
                 "-o", str(rest)]) == 0
    assert "restarted from" in capsys.readouterr().out
    a, b, c = (xr.load_dataset(p) for p in (first, whole, rest))
    assert float(c.tau[0]) == float(a.tau[-1]) == 30.0 and float(c.tau[-1]) == 60.0
    later = b.event_time.values > 30.0
    assert later.sum() >= 2  # the comparison below has switches to compare
    for name in ("event_mode_before", "event_mode_after"):
        assert list(c[name].values) == list(b[name].values[later])
    diff = np.abs(c.event_time.values - b.event_time.values[later])
    assert diff.max() < EVENT_TOLERANCE
    # the first row is the restart state itself
    for name in ("phi1", "omega2", "wear", "pressure"):
        assert float(c[name][0]) == pytest.approx(float(a[name][-1]), rel=1e-12, abs=1e-12)
    assert "--restart-from" in c.attrs["history"]


def _one_line_exit_2(capsys, argv, *fragments):
    code = main(argv)
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "Traceback" not in err, err
    for fragment in fragments:
        assert fragment in err, err
    return err


@pytest.fixture(scope="module")
def short_result(tmp_path_factory, cases_dir):
    out = tmp_path_factory.mktemp("restart") / "short.nc"
    assert main(["run", str(cases_dir / "braking.toml"), "--set", "t_end=2",
                 "--set", "n_cells=12", "-q", "-o", str(out)]) == 0
    return out


def test_restart_file_is_never_the_output(short_result, cases_dir, capsys):
    before = short_result.read_bytes()
    _one_line_exit_2(capsys, ["run", str(cases_dir / "braking.toml"), "--set", "t_end=4",
                              "--set", "n_cells=12", "--restart-from", str(short_result),
                              "-o", str(short_result)], "it is the input")
    assert short_result.read_bytes() == before


def test_restart_refuses_another_n_cells(short_result, cases_dir, capsys, tmp_path):
    out = tmp_path / "x.nc"
    _one_line_exit_2(capsys, ["run", str(cases_dir / "braking.toml"), "--set", "t_end=4",
                              "--restart-from", str(short_result), "-o", str(out)],
                     "n_cells = 12", "'n_cells' = 40", "--restart-from")
    assert not out.exists()


def test_restart_refuses_a_result_that_reaches_t_end(short_result, cases_dir, capsys,
                                                     tmp_path):
    out = tmp_path / "x.nc"
    _one_line_exit_2(capsys, ["run", str(cases_dir / "braking.toml"), "--set", "t_end=2",
                              "--set", "n_cells=12", "--restart-from", str(short_result),
                              "-o", str(out)], "ends at time 2", "t_end = 2")
    assert not out.exists()


def test_restart_refuses_what_is_not_a_shaftpad_result(tmp_path, cases_dir, capsys):
    other = tmp_path / "other.nc"
    xr.Dataset({"x": ("time", np.zeros(3))}).to_netcdf(other)
    text = tmp_path / "text.nc"
    text.write_text("not netCDF\n")
    out = tmp_path / "x.nc"
    for path, fragment in ((other, "not the result of a shaftpad run"),
                           (text, "cannot read")):
        _one_line_exit_2(capsys, ["run", str(cases_dir / "braking.toml"), "--restart-from",
                                  str(path), "-o", str(out)], str(path), fragment)
    _one_line_exit_2(capsys, ["run", str(cases_dir / "braking.toml"), "--method", "kernel",
                              "--restart-from", str(other), "-o", str(out)], "--method fv")
    assert not out.exists()


def test_a_file_with_the_older_time_name_restarts_and_plots(tmp_path, cases_dir,
                                                            saved_figures):
    """Files written before the coordinate was named ``tau`` hold it as ``time``: a restart
    from one gives the same run as from the file as written now, and it plots as that
    file does."""
    path = str(cases_dir / "braking.toml")
    new, old = tmp_path / "new.nc", tmp_path / "old.nc"
    assert main(["run", path, "--set", "t_end=3", "--set", "n_cells=10", "-q",
                 "-o", str(new)]) == 0
    xr.load_dataset(new).rename({"tau": "time"}).to_netcdf(old)
    runs = {}
    for name, source in (("from_new", new), ("from_old", old)):
        runs[name] = tmp_path / f"{name}.nc"
        assert main(["run", path, "--set", "t_end=6", "--set", "n_cells=10", "-q",
                     "--restart-from", str(source), "-o", str(runs[name])]) == 0
    a, b = (xr.load_dataset(p) for p in runs.values())
    np.testing.assert_array_equal(a.tau.values, b.tau.values)
    np.testing.assert_array_equal(a.event_time.values, b.event_time.values)
    assert main(["plot", str(old), "-o", str(tmp_path / "old.png")]) == 0
    assert_same_drawing(saved_figures["old.png"],
                        figure_for_kind("overview", [xr.load_dataset(new)]))
