"""``shaftpad continue``: step control, a restart from a saved branch point, progress lines,
refusals in one line, and ``--switch period-doubling`` (slow)."""

from __future__ import annotations

import pytest
import xarray as xr

from shaftpad.cli import main

CASE_TEXT = "m0 = 0.5\nomega1_0 = 0.0\nk_z = 0.0\nn_cells = 8\noutput_step = 0.05\n"


@pytest.fixture
def case(tmp_path):
    path = tmp_path / "cycle.toml"
    path.write_text(CASE_TEXT)
    return path


@pytest.mark.parametrize("argv, word", [
    (["--ds", "0.01", "--ds-min", "0.1"], "ds_min"),
    (["--ds-max", "-1"], "--ds-max"),
    (["--point", "2"], "--from"),
    (["--from-hopf", "--switch", "period-doubling"], "--switch"),
])
def test_bad_step_options_exit_2_in_one_line(case, tmp_path, capsys, argv, word):
    out = tmp_path / "b.nc"
    assert main(["continue", str(case), "--param", "m0=0.5:0.6", *argv, "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and word in err[0]
    assert not out.exists()


def test_restart_from_a_saved_point(case, tmp_path, capsys):
    """The branch restarted at its last saved point begins at that point: the parameter
    exactly (it is read from the file), the period within Newton's tolerance."""
    first = tmp_path / "first.nc"
    assert main(["continue", str(case), "--param", "m0=0.5:0.55", "--ds", "0.01",
                 "--max-points", "2", "-o", str(first)]) == 0
    err = capsys.readouterr().err
    assert "shaftpad continue: m0 = " in err  # one progress line per point
    again = tmp_path / "again.nc"
    assert main(["continue", str(case), "--param", "m0=0.5:0.55", "--from", str(first),
                 "--point", "-1", "--max-points", "2", "-q", "-o", str(again)]) == 0
    assert capsys.readouterr().err == ""
    with xr.open_dataset(first) as a, xr.open_dataset(again) as b:
        assert float(b.m0[0]) == float(a.m0[-1])
        assert float(b.period[0]) == pytest.approx(float(a.period[-1]), rel=1e-8)
        assert float(b.m0[1]) > float(b.m0[0])


@pytest.mark.slow  # a continuation that locates the period doubling, and the switch: ~2 min
def test_switch_period_doubling_on_the_command_line(tmp_path, capsys):
    """From the one-stick orbit near m0 = 0.826 (8 cells; shot from the end of a 300 τ run,
    since from rest the run settles on the long cycle, and saved): the branch file holds
    the located period doubling and, after it, orbits of two crossings per period."""
    case = tmp_path / "near.toml"
    case.write_text(CASE_TEXT.replace("m0 = 0.5", "m0 = 0.826"))
    run = tmp_path / "run.nc"
    assert main(["run", str(case), "--set", "t_end=300", "--set", "output_step=1",
                 "-o", str(run)]) == 0
    orbit = tmp_path / "one_stick.nc"  # near μ = −1 two crossings repeat best: ask for one
    assert main(["cycles", str(case), "--guess", str(run), "--returns", "1", "-q",
                 "-o", str(orbit)]) == 0
    out = tmp_path / "b.nc"
    assert main(["continue", str(case), "--param", "m0=0.826:0.832", "--ds", "0.004",
                 "--max-points", "6", "--from", str(orbit), "--switch", "period-doubling",
                 "-q", "-o", str(out)]) == 0
    with xr.open_dataset(out) as ds:
        meanings = ds.special.attrs["flag_meanings"].split()
        tags = [meanings[int(v)] for v in ds.special.values]
        k = tags.index("period_doubling")
        assert int(ds.located[k]) == 1 and int(ds.returns[k]) == 1
        assert (ds.returns.values[k + 1:] == 2).all() and ds.sizes["point"] > k + 1
