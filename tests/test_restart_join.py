"""``run --restart-from`` refuses what it cannot continue, records what was changed on
purpose, and ``join`` / :func:`shaftpad.join_results` make the pieces one result."""

from __future__ import annotations

import os

import numpy as np
import pytest
import xarray as xr

import shaftpad
from shaftpad.cli import main

SHORT = ["--set", "n_cells=10", "--set", "t_end=2"]


def one_line(capsys, argv, *fragments) -> str:
    code = main([str(a) for a in argv])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "Traceback" not in err, err
    for fragment in fragments:
        assert fragment in err, (fragment, err)
    return err


@pytest.fixture(scope="module")
def pieces(tmp_path_factory, cases_dir):
    """A braking run to τ = 2 and its continuation to τ = 4."""
    folder = tmp_path_factory.mktemp("pieces")
    case = str(cases_dir / "braking.toml")
    a, b = folder / "a.nc", folder / "b.nc"
    assert main(["run", case, *SHORT, "-q", "-o", str(a)]) == 0
    assert main(["run", case, "--set", "n_cells=10", "--set", "t_end=4", "-q",
                 "--restart-from", str(a), "-o", str(b)]) == 0
    return a, b


def test_another_cases_result_is_refused_naming_the_difference(pieces, cases_dir, capsys,
                                                                tmp_path):
    out = tmp_path / "x.nc"
    err = one_line(capsys, ["run", cases_dir / "acceleration.toml", "--set", "n_cells=10",
                            "--set", "t_end=4", "--restart-from", pieces[0], "-o", out],
                   f"--restart-from '{pieces[0]}'", "is the result of", "--set")
    assert "omega1_0" in err or "m0" in err
    assert not out.exists()


def test_a_change_given_with_set_is_allowed_and_recorded(pieces, cases_dir, capsys, tmp_path):
    out = tmp_path / "x.nc"
    assert main(["run", str(cases_dir / "braking.toml"), "--set", "n_cells=10", "--set",
                 "t_end=4", "--set", "F0=0.35", "-q", "--restart-from", str(pieces[0]),
                 "-o", str(out)]) == 0
    attrs = xr.load_dataset(out).attrs
    assert attrs["restart_from"] == str(pieces[0]) and attrs["restart_time"] == 2.0
    assert "F0: 0.3 -> 0.35" in attrs["restart_changes"] and attrs["F0"] == 0.35


def _broken(pieces, tmp_path, how: str):
    ds = xr.load_dataset(pieces[0])
    if how == "nan mode":
        mode = ds["mode"].values.astype(float)
        mode[-1] = np.nan
        ds["mode"] = ("tau", mode, ds["mode"].attrs)
    else:  # a 2-D mode
        ds["mode"] = (("tau", "r"), np.zeros((ds.sizes["tau"], ds.sizes["r"]), np.int8))
    path = tmp_path / "broken.nc"
    ds.to_netcdf(path)
    return path


@pytest.mark.parametrize(("how", "fragment"), [("nan mode", "last 'mode' is nan"),
                                               ("2-D mode", "'mode' has dimensions")])
def test_a_broken_mode_is_refused(how, fragment, pieces, cases_dir, capsys, tmp_path):
    path = _broken(pieces, tmp_path, how)
    one_line(capsys, ["run", cases_dir / "braking.toml", "--set", "n_cells=10", "--set",
                      "t_end=4", "--restart-from", path, "-o", tmp_path / "x.nc"],
             f"--restart-from '{path}'", fragment)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="POSIX FIFOs")
def test_a_fifo_to_restart_from_is_refused(cases_dir, capsys, tmp_path):
    fifo = tmp_path / "r.nc"
    os.mkfifo(fifo)  # opening it would block until a writer came
    one_line(capsys, ["run", cases_dir / "braking.toml", "--restart-from", fifo,
                      "-o", tmp_path / "x.nc"], f"--restart-from '{fifo}'", "FIFO")


@pytest.mark.parametrize(("argv", "option"), [
    (["run", ""], "CASE.toml"),
    (["run", "CASE", "-o", ""], "-o/--output"),
    (["run", "CASE", "--restart-from", ""], "--restart-from"),
    (["fit", "CASE", "--data", "", "--free", "F0"], "--data"),
    (["plot", ""], "RESULT.nc"),
])
def test_an_empty_path_is_refused_not_taken_for_the_default(argv, option, cases_dir, capsys,
                                                            monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)  # a default output would appear here
    argv = [str(cases_dir / "braking.toml") if a == "CASE" else a for a in argv]
    one_line(capsys, argv, option, "is an empty path")
    assert not list(tmp_path.iterdir())


def test_join_makes_one_continuous_result(pieces, capsys, tmp_path):
    a, b = (xr.load_dataset(p) for p in pieces)
    joined = shaftpad.join_results(pieces)
    assert joined.sizes["tau"] == a.sizes["tau"] + b.sizes["tau"] - 1  # one joining row
    assert np.all(np.diff(joined.tau.values) > 0)
    n = a.sizes["tau"]
    for name in ("omega1", "wear", "theta", "mode"):
        np.testing.assert_array_equal(joined[name].values[:n], a[name].values)
        np.testing.assert_array_equal(joined[name].values[n:], b[name].values[1:])
    np.testing.assert_array_equal(joined.event_time.values,
                                  np.concatenate([a.event_time.values, b.event_time.values]))
    assert joined.attrs["t_end"] == 4.0 and joined.attrs["n_steps"] == (
        a.attrs["n_steps"] + b.attrs["n_steps"])
    # the command writes the same, and the file plots as a run
    out = tmp_path / "ab.nc"
    assert main(["join", str(pieces[0]), str(pieces[1]), "-q", "-o", str(out)]) == 0
    written = xr.load_dataset(out)
    np.testing.assert_array_equal(written.omega1.values, joined.omega1.values)
    assert "join" in written.attrs["history"].splitlines()[-1]
    assert main(["plot", str(out), "-o", str(tmp_path / "ab.png")]) == 0


def test_join_refuses_pieces_that_do_not_continue(pieces, cases_dir, capsys, tmp_path):
    out = tmp_path / "x.nc"
    one_line(capsys, ["join", pieces[1], pieces[0], "-o", out], "not contiguous")
    other = tmp_path / "other.nc"
    assert main(["run", str(cases_dir / "braking.toml"), *SHORT, "--set", "F0=0.35", "-q",
                 "-o", str(other)]) == 0
    one_line(capsys, ["join", other, pieces[1], "-o", out], "F0 = 0.35, then 0.3")
    one_line(capsys, ["join", pieces[0], "-o", out], "at least two results")
    assert not out.exists()
