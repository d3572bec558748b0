"""``shaftpad run``: the written file, the summary, and bad input (exit 2, no file)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import shaftpad
from shaftpad.cli import main
from shaftpad.io.dataset import VARIABLES


def test_run_writes_schema(tmp_path, cases_dir, capsys):
    out = tmp_path / "b.nc"
    assert main(["run", str(cases_dir / "braking.toml"), "--set", "t_end=2",
                 "--set", "n_cells=12", "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "max pressure" in printed and str(out) in printed
    with xr.open_dataset(out) as ds:
        assert set(VARIABLES) <= set(ds.data_vars)
        assert ds.theta.dims == ("tau", "r") and ds.sizes["r"] == 12
        assert ds.attrs["t_end"] == 2.0 and ds.attrs["omega1_0"] == 4.0
        assert ds.attrs["friction"] == "hybrid" and ds.attrs["method"] == "fv"
        assert ds["mode"].attrs["flag_meanings"].split() == [m.label for m in shaftpad.Mode]
        ref = shaftpad.simulate(shaftpad.load_case(cases_dir / "braking.toml", t_end=2.0,
                                                   n_cells=12))
        np.testing.assert_array_equal(ds.pressure.values, ref.pressure.values)


def _case(tmp_path, text: str):
    path = tmp_path / "case.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(("setting", "named"), [
    ("n_cells=2", "n_cells"), ("t_end=0", "t_end"), ("t_end=-1", "t_end"),
    ("gamma=-3", "gamma"), ("Bi=nan", "Bi"), ("h=inf", "h"), ("bogus=1", "bogus"),
    ("friction=sticky", "friction"),
])
def test_bad_values_one_line_error_no_file(tmp_path, cases_dir, capsys, setting, named):
    out = tmp_path / "x.nc"
    code = main(["run", str(cases_dir / "braking.toml"), "--set", setting, "-o", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and named in err and "Traceback" not in err
    assert "--set" in err  # the bad value is reported where it came from
    assert not out.exists()


def test_bad_output_folder_fails_before_the_run(tmp_path, cases_dir, capsys, monkeypatch):
    def no_run(*args, **kwargs):
        raise AssertionError("simulated although the output path is bad")

    monkeypatch.setattr("shaftpad.simulation.simulate", no_run)
    code = main(["run", str(cases_dir / "braking.toml"), "-o", str(tmp_path / "no" / "x.nc")])
    assert code == 2 and "does not exist" in capsys.readouterr().err


def test_malformed_case_file(tmp_path, capsys):
    case = _case(tmp_path, "m0 = = 0.5\n")
    out = tmp_path / "x.nc"
    assert main(["run", str(case), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "case.toml" in err and "TOML" in err and len(err.splitlines()) == 1
    assert not out.exists()


def test_unknown_key_in_case_file(tmp_path, capsys):
    case = _case(tmp_path, "m0 = 0.5\nkz = 0.1\n")
    assert main(["run", str(case), "-o", str(tmp_path / "x.nc")]) == 2
    err = capsys.readouterr().err
    assert "'kz'" in err and "case.toml" in err


def test_parameter_error_names_range():
    with pytest.raises(shaftpad.ParameterError, match=r"'n_cells' = 2 .*\[3, 100000\]"):
        shaftpad.Parameters(n_cells=2)
    with pytest.raises(shaftpad.ParameterError, match="'rtol'"):
        shaftpad.Parameters(rtol=0.5)


def test_default_output_folder_is_created_outside_the_repository(tmp_path, monkeypatch):
    """From a directory with no output/ the default result goes to ./output/, created."""
    import shutil

    from shaftpad.cli import main as cli

    case = tmp_path / "braking.toml"
    shutil.copy(Path(__file__).resolve().parents[1] / "cases" / "braking.toml", case)
    monkeypatch.chdir(tmp_path)
    assert cli(["run", "braking.toml", "--set", "t_end=0.5", "-q"]) == 0
    assert (tmp_path / "output" / "braking.nc").is_file()
    # a folder named with -o is not created: a typo there is refused
    assert cli(["run", "braking.toml", "--set", "t_end=0.5", "-o", "typo/b.nc"]) == 2
    assert not (tmp_path / "typo").exists()
