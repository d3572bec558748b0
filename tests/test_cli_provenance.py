"""The files the commands write: ``history`` is the command line, ``--float32`` halves them."""

from __future__ import annotations

import shlex

import numpy as np
import pytest
import xarray as xr

from shaftpad.cli import main

SHORT = ["--set", "t_end=2", "--set", "n_cells=12"]


def _commands(case: str, out: str) -> dict[str, list[str]]:
    return {
        "run": ["run", case, *SHORT, "--set", "k_z=0.05", "-q", "-o", out],
        "compare": ["compare", case, *SHORT, "--no-figure", "-o", out],
        "sweep": ["sweep", case, *SHORT, "--grid", "k_z=0,0.1", "--workers", "1", "-q",
                  "-o", out],
    }


#: on 12 cells FV and kernel differ by 3 % of θ_s's range (3× the default tolerance) and by
#: 4× the strict one in the early pressure: compare exits 1, and writes its file all the same
EXIT = {"run": 0, "compare": 1, "sweep": 0}


@pytest.mark.parametrize("command", ["run", "compare", "sweep"])
def test_history_is_the_command_line_and_float32_halves_the_data(command, tmp_path,
                                                                 cases_dir, capsys):
    case = str(cases_dir / "braking.toml")
    double, single = str(tmp_path / "double.nc"), str(tmp_path / "single.nc")
    argv = _commands(case, double)[command]
    assert main(argv) == EXIT[command]
    assert main([*_commands(case, single)[command], "--float32"]) == EXIT[command]
    capsys.readouterr()
    with xr.open_dataset(double) as d, xr.open_dataset(single) as s:
        history = d.attrs["history"]
        # "<UTC time> shaftpad <argv>": the command can be pasted back into a shell
        stamp, _, line = history.partition(" ")
        assert stamp.endswith("Z") and shlex.split(line) == ["shaftpad", *argv]
        assert s.attrs["history"].split(" ", 1)[1].endswith("--float32")
        floats = [n for n, v in d.data_vars.items()
                  if v.dtype == np.float64 and v.ndim and n not in d.coords]
        assert floats
        single_floats = [n for n in floats if s[n].encoding.get("dtype") == np.float32]
        assert single_floats  # the data themselves, not only the coordinates
        assert all(d[n].encoding["dtype"] == np.float64 for n in floats)
        # float32 keeps 7 significant digits (a run's wall time is not reproducible)
        for n in (n for n in single_floats if n != "wall_time"):
            np.testing.assert_allclose(s[n].values, d[n].values, rtol=1e-6,
                                       atol=1e-6 * float(np.nanmax(np.abs(d[n].values),
                                                                   initial=1.0)))


def test_stability_map_history(tmp_path, capsys):
    out = tmp_path / "map.nc"
    argv = ["stability", "--set", "Bi=1", "--map", str(out), "--map-size", "2,2"]
    assert main(argv) == 0
    capsys.readouterr()
    with xr.open_dataset(out) as ds:
        assert shlex.split(ds.attrs["history"].split(" ", 1)[1]) == ["shaftpad", *argv]
