"""SI cases on the command line: the summary in SI units, ``--set`` of the SI inputs."""

from __future__ import annotations

import contextlib
import io
import json
import re

import pytest
import xarray as xr

from shaftpad.cli import main

SI_CASE = "steel_shaft_bronze_bush.toml"
#: 0.2 s: past the first seizure (slip -> stick at 0.13 s) of the case
SHORT = ["--set", "t_end=0.2"]


@pytest.fixture(scope="module")
def si_run(tmp_path_factory, cases_dir):
    out = tmp_path_factory.mktemp("si") / "si.nc"
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        assert main(["run", str(cases_dir / SI_CASE), *SHORT, "-o", str(out)]) == 0
    return buffer.getvalue(), xr.load_dataset(out)


def test_si_summary_is_in_si_units(si_run):
    printed, ds = si_run
    peak = re.search(r"max pressure (\S+) MPa at time (\S+) s", printed)
    assert peak, printed
    assert float(peak[1]) == pytest.approx(float(ds.pressure_si.max()) / 1e6, rel=1e-3)
    final = re.search(r"final time (\S+) s: wear (\S+) µm, omega1 (\S+) rad/s, omega2 (\S+) "
                      r"rad/s, surface temperature (\S+) K", printed)
    assert final, printed
    assert float(final[1]) == pytest.approx(0.2, rel=1e-4)  # t_end = 0.2 s, as --set says
    assert float(final[2]) == pytest.approx(float(ds.wear_si[-1]) * 1e6, rel=1e-4)
    assert float(final[5]) == pytest.approx(float(ds.temperature_surface[-1]), rel=1e-4)
    assert "time [s]" in printed
    events = re.findall(r"^\s+1\s+(\S+)\s+slip_forward -> stick$", printed, re.M)
    assert events and float(events[0]) == pytest.approx(float(ds.event_time_s[0]), rel=1e-5)


def test_dimensionless_summary_has_no_si_units(tmp_path, cases_dir, capsys):
    assert main(["run", str(cases_dir / "braking.toml"), "--set", "t_end=2", "--set",
                 "n_cells=12", "-o", str(tmp_path / "b.nc")]) == 0
    printed = capsys.readouterr().out
    assert "max pressure" in printed and "MPa" not in printed and "µm" not in printed


def test_set_of_an_si_input_changes_the_groups_as_groups_says(tmp_path, cases_dir, capsys):
    text = (cases_dir / SI_CASE).read_text(encoding="utf-8")
    assert "R1 = 0.020 " in text
    edited = tmp_path / "wider.toml"
    edited.write_text(text.replace("R1 = 0.020 ", "R1 = 0.025 "), encoding="utf-8")
    assert main(["groups", str(edited), "--json"]) == 0
    expected = json.loads(capsys.readouterr().out)["groups"]
    assert main(["groups", str(cases_dir / SI_CASE), "--json"]) == 0
    before = json.loads(capsys.readouterr().out)["groups"]
    out = tmp_path / "r.nc"
    assert main(["run", str(cases_dir / SI_CASE), "--set", "R1=0.025", *SHORT, "-q",
                 "-o", str(out)]) == 0
    with xr.open_dataset(out) as ds:
        assert ds.attrs["si_R1"] == 0.025 and ds.attrs["si_groups_overridden"] == ""
        for name, value in expected.items():
            if name == "t_end":  # t_end = 0.2 s here, 10 s in the file
                continue
            assert ds.attrs[name] == pytest.approx(value, rel=1e-12), name
        changed = [n for n in expected if expected[n] != pytest.approx(before[n], rel=1e-9)]
        assert {"gamma", "Bi", "m0", "omega_tilde"} <= set(changed)


@pytest.mark.parametrize("setting", ["R1=0.025", "E1=2e11", "K_z=1e-14"])
def test_dimensionless_case_refuses_si_inputs(setting, tmp_path, cases_dir, capsys):
    out = tmp_path / "x.nc"
    code = main(["run", str(cases_dir / "braking.toml"), "--set", setting, "-o", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "Traceback" not in err
    assert f"--set {setting.split('=')[0]}=" in err and "[physical]" in err
    assert not out.exists()


def test_si_input_out_of_range_is_one_line(tmp_path, cases_dir, capsys):
    code = main(["run", str(cases_dir / SI_CASE), "--set", "nu=0.7", "-o",
                 str(tmp_path / "x.nc")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "'nu' = 0.7" in err and "0.5" in err


def _labels(fig) -> list[str]:
    return [text for ax in fig.axes for text in (ax.get_xlabel(), ax.get_ylabel()) if text]


def test_si_plot_is_drawn_in_si_units_by_default(si_run, tmp_path, capsys, monkeypatch):
    import shaftpad.plots.runs as runs

    _, ds = si_run
    path = tmp_path / "si.nc"
    ds.to_netcdf(path)
    drawn, real = [], runs.figure_for_kind

    def keep(kind, datasets, units="dimensionless"):  # the command's figures, kept
        drawn.append((units, real(kind, datasets, units)))
        return drawn[-1][1]

    monkeypatch.setattr(runs, "figure_for_kind", keep)
    for extra in ([], ["--units", "dimensionless"]):
        assert main(["plot", str(path), "--kind", "overview", "-o", str(tmp_path / "f.png"),
                     "--dpi", "20", *extra]) == 0
    capsys.readouterr()
    (si_units, si_fig), (plain_units, plain_fig) = drawn
    assert (si_units, plain_units) == ("si", "dimensionless")
    labels = " ".join(_labels(si_fig))
    for unit in ("[s]", "[rad/s]", "[MPa]", "[µm]", "[K]", "[mm]", "[N m/m]", "[rad]"):
        assert unit in labels, (unit, labels)
    assert r"$\tau$" not in labels
    assert not any("[" in label for label in _labels(plain_fig))
    # the pressure panel holds P in MPa and the time axis seconds, from the SI companions
    pressure_ax = next(ax for ax in si_fig.axes if ax.get_ylabel() == runs.SI_LABELS["pressure"])
    line = pressure_ax.get_lines()[0]
    assert max(line.get_ydata()) == pytest.approx(float(ds.pressure_si.max()) / 1e6, rel=1e-12)
    assert max(line.get_xdata()) == pytest.approx(float(ds.time_s[-1]), rel=1e-12)
    # the colour bar of θ(R, t) is in kelvin from T_initial = 293.15 K up
    bar = next(ax for ax in si_fig.axes if ax.get_ylabel() == runs.SI_LABELS["theta"])
    assert bar.get_ylim()[0] == pytest.approx(293.15, abs=1e-6)


def test_si_units_refused_for_a_dimensionless_result(tmp_path, cases_dir, capsys):
    out = tmp_path / "b.nc"
    assert main(["run", str(cases_dir / "braking.toml"), "--set", "t_end=1", "--set",
                 "n_cells=12", "-q", "-o", str(out)]) == 0
    code = main(["plot", str(out), "--units", "si", "-o", str(tmp_path / "f.png")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "[physical]" in err
    assert not (tmp_path / "f.png").exists()
