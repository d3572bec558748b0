"""``--section NAME=VALUE[:up|down]`` of ``shaftpad cycles`` and ``shaftpad continue``: the
same orbit as on the stick-onset section, and bad input refused in one line."""

from __future__ import annotations

import json

import pytest
import xarray as xr

from analysis_helpers import CYCLE, write_case
from shaftpad.analysis.orbits import orbits
from shaftpad.analysis.orbits.orbits import find_orbit
from shaftpad.cli import main
from shaftpad.cli import orbit_options as cycles_cmd
from shaftpad.model.run import STOP_AT_STICK, Hyperplane


@pytest.fixture(scope="module")
def stick_orbit():
    return find_orbit(CYCLE)


@pytest.fixture
def case(tmp_path):
    return write_case(tmp_path)


def test_names_agree_with_the_orbits_module():
    assert cycles_cmd.SECTION_NAMES == orbits.SECTION_NAMES


@pytest.mark.parametrize("text, plane", [
    (None, STOP_AT_STICK),
    ("omega2=0:up", Hyperplane({"omega2": 1.0}, 0.0, 1)),
    ("phi2=0.5:down", Hyperplane({"phi2": 1.0}, 0.5, -1)),
    ("slip_velocity=-1e-3", Hyperplane({"slip_velocity": 1.0}, -1e-3, 0)),
])
def test_parse_section(text, plane):
    assert cycles_cmd.parse_section(text) == plane


def test_cycles_on_a_hyperplane_is_the_stick_onset_orbit(case, tmp_path, capsys, stick_orbit):
    """The one-stick cycle through ω2 = 0 rising: the same period (a property of the orbit,
    within the two Newton tolerances, 1e-8) and the same stability; the file says which
    section."""
    out = tmp_path / "o.nc"
    assert main(["cycles", str(case), "--section", "omega2=0:up", "--json", "-o",
                 str(out)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["period"] == pytest.approx(stick_orbit.period, rel=1e-8)
    assert report["n_stick"] == 1 and report["stable"] is stick_orbit.stable
    with xr.open_dataset(out) as ds:
        assert ds.attrs["section"] == "1*omega2 = 0 rising"


def test_continue_on_a_hyperplane(case, tmp_path, capsys, stick_orbit):
    """Two points of the branch on ω2 = 0 rising: the first is the stick-onset orbit (its
    period), the file names the section."""
    out = tmp_path / "b.nc"
    assert main(["continue", str(case), "--param", "m0=0.5:0.55", "--section", "omega2=0:up",
                 "--max-points", "2", "-o", str(out)]) == 0
    with xr.open_dataset(out) as ds:
        assert ds.sizes["point"] == 2 and ds.attrs["section"] == "1*omega2 = 0 rising"
        assert float(ds.period[0]) == pytest.approx(stick_orbit.period, rel=1e-8)
        assert float(ds.m0[1]) > 0.5


@pytest.mark.parametrize("verb", ["cycles", "continue"])
@pytest.mark.parametrize("text, word", [
    ("theta=1:up", "'theta'"),
    ("omega2", "NAME=VALUE"),
    ("omega2=x:up", "NAME=VALUE"),
    ("omega2=0:sideways", "NAME=VALUE"),
    ("omega2=inf", "finite"),
])
def test_bad_section_exits_2_in_one_line(case, tmp_path, capsys, verb, text, word):
    out = tmp_path / "x.nc"
    extra = ["--param", "m0=0.5:0.6"] if verb == "continue" else []
    assert main([verb, str(case), *extra, "--section", text, "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--section" in err[0] and word in err[0]
    assert not out.exists()
