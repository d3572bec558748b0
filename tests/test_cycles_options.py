"""``shaftpad cycles`` finds the attractor of the initial state: the settling run, its honest
"not settled", the report's return times, guesses from an orbit file, a branch point and a
run, ``--returns`` reduced to the true period, progress on stderr; and the branch-jump
guard of the continuation on constructed steps."""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

from analysis_helpers import CYCLE, write_case
from shaftpad.analysis.orbits.continuation import BranchPoint, arclength_weights, jumped
from shaftpad.analysis.orbits.orbits import (
    NEWTON_TOL,
    SETTLE_TOL,
    Section,
    find_orbit,
    return_map,
    settle,
)
from shaftpad.cli import main
from shaftpad.io.dataset import write_netcdf
from shaftpad.io.orbit_dataset import branch_dataset


@pytest.fixture(scope="module")
def orbit():
    return find_orbit(CYCLE)


@pytest.fixture
def case(tmp_path):
    return write_case(tmp_path)


def _cycles_json(capsys, *argv) -> dict:
    assert main(["cycles", *map(str, argv), "--json", "-q"]) == 0
    return json.loads(capsys.readouterr().out)


def test_settled_run_is_near_the_orbit(orbit):
    """Settled means successive return-map points agree within SETTLE_TOL; with the
    leading |μ| ≈ 0.5 the distance to the orbit is then at most SETTLE_TOL / (1 − |μ|)."""
    settling = settle(CYCLE)
    assert settling.settled and settling.returns == 1
    sec = Section(orbit.params, orbit.section)
    x = sec.coords(orbit.state)
    scale = max(1.0, float(np.max(np.abs(x))))
    bound = SETTLE_TOL / (1.0 - float(np.max(np.abs(orbit.multipliers))))
    assert np.max(np.abs(sec.coords(settling.state) - x)) <= 2.0 * bound * scale


def test_report_has_return_times_summing_to_the_period(orbit, case, tmp_path, capsys):
    report = _cycles_json(capsys, case, "-o", tmp_path / "o.nc")
    assert report["period"] == pytest.approx(orbit.period, rel=1e-8)
    assert report["returns"] == 1 and len(report["return_times"]) == 1
    assert sum(report["return_times"]) == pytest.approx(report["period"], rel=1e-12)
    assert report["stick_count"] == 1 and report["stable"] is True
    assert len(report["multipliers"]) == CYCLE.n_cells + 2


def test_short_settle_is_not_settled_and_exits_1(case, tmp_path, capsys):
    """50 τ is 8 periods from rest: the forcing's ramp and |μ| ≈ 0.5 per period leave the
    return-map distances far above SETTLE_TOL, and nothing is written."""
    out = tmp_path / "o.nc"
    assert main(["cycles", str(case), "--settle", "50", "-q", "-o", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not settled" in err[0]
    assert not out.exists()


def test_returns_holding_a_shorter_period_is_reduced(orbit, case, tmp_path, capsys):
    """Asked for two crossings, the one-stick orbit's points repeat after one: reported as
    the one-crossing orbit, not counted twice."""
    report = _cycles_json(capsys, case, "--returns", "2", "-o", tmp_path / "o.nc")
    assert report["returns"] == 1
    assert report["period"] == pytest.approx(orbit.period, rel=1e-8)


@pytest.mark.parametrize("kind", ["orbit", "branch", "run"])
def test_guess_from_a_file_finds_the_same_orbit(orbit, case, tmp_path, capsys, kind):
    """Newton from a saved orbit, a saved branch point and the last row of a run reaches the
    settled orbit (within Newton's tolerance, a relative 1e-8 of the period)."""
    path = tmp_path / f"{kind}.nc"
    extra: list[str] = []
    if kind == "orbit":
        _cycles_json(capsys, case, "-o", path)
    elif kind == "branch":
        write_netcdf(branch_dataset([BranchPoint(0.5, orbit)], "m0"), path)
        extra = ["--point", "0"]
    else:
        assert main(["run", str(case), "--set", "t_end=60", "-o", str(path)]) == 0
        capsys.readouterr()
    report = _cycles_json(capsys, case, "--guess", path, *extra, "-o", tmp_path / "o.nc")
    assert report["period"] == pytest.approx(orbit.period, rel=1e-8)
    assert report["returns"] == 1


def test_guess_branch_needs_a_point(orbit, case, tmp_path, capsys):
    path = tmp_path / "b.nc"
    write_netcdf(branch_dataset([BranchPoint(0.5, orbit)], "m0"), path)
    for extra in ([], ["--point", "3"]):
        assert main(["cycles", str(case), "--guess", str(path), *extra, "-q"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--point" in err[0]


@pytest.mark.parametrize("argv, word", [
    (["--settle", "-5"], "--settle"),
    (["--returns", "0"], "--returns"),
    (["--point", "1"], "--guess"),
    (["--all", "--guess", "x.nc"], "--all"),
])
def test_bad_options_exit_2_in_one_line(case, capsys, argv, word):
    assert main(["cycles", str(case), *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and word in err[0]


def test_progress_on_stderr_unless_quiet(case, tmp_path, capsys):
    assert main(["cycles", str(case), "-o", str(tmp_path / "a.nc")]) == 0
    assert "settling: tau =" in capsys.readouterr().err
    assert main(["cycles", str(case), "-q", "-o", str(tmp_path / "b.nc")]) == 0
    assert capsys.readouterr().err == ""


def test_saved_orbit_file_has_the_return_times(case, tmp_path, capsys):
    out = tmp_path / "o.nc"
    report = _cycles_json(capsys, case, "-o", out)
    with xr.open_dataset(out) as ds:
        assert ds.attrs["kind"] == "orbit" and int(ds.attrs["returns"]) == 1
        np.testing.assert_allclose(np.atleast_1d(ds.attrs["return_times"]),
                                   report["return_times"], rtol=1e-12)


def test_newton_residual_of_the_settled_orbit(orbit):
    """The orbit that the settling run hands to Newton is periodic (the control of the
    tests above: they compare periods, this the section point)."""
    sec = Section(orbit.params, orbit.section)
    runs = return_map(orbit.params, orbit.state, orbit.section, orbit.returns)
    scale = max(1.0, float(np.max(np.abs(sec.coords(orbit.state)))))
    assert np.max(np.abs(sec.coords(runs[-1].final) - sec.coords(orbit.state))) <= (
        NEWTON_TOL * scale)


# --- the branch-jump guard ------------------------------------------------------------------


def _branch_step(ds: float, kink: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Two points of a straight branch in (x of 5 coordinates, λ) a step ds apart in the
    arclength metric, the second moved by ``kink`` across the branch."""
    w = arclength_weights(6)
    t = np.ones(6) / np.sqrt(np.sum(w))
    X = np.linspace(0.1, 0.6, 6)
    across = np.zeros(6)
    across[0], across[1] = 1.0, -1.0  # W-orthogonal to t
    return X, X + ds * t + kink * across


def test_guard_passes_a_smooth_step():
    X, Y = _branch_step(0.01)
    assert not jumped(X, Y, 0.01, 6.0, 6.01, rate=1.0)


def test_guard_fires_on_a_jump_across_the_branch():
    """The corrector's condition holds (the step along the tangent is ds) but the point
    lies 0.1 across, ten times ds: another branch."""
    X, Y = _branch_step(0.01, kink=0.1)
    assert jumped(X, Y, 0.01, 6.0, 6.01, rate=1.0)


def test_guard_fires_on_a_period_jump():
    """The state moves smoothly but the period doubles (the same cycle counted twice)."""
    X, Y = _branch_step(0.01)
    assert jumped(X, Y, 0.01, 6.0, 12.0, rate=1.0)
    assert jumped(X, Y, 0.01, 6.0, 12.0, rate=None)  # the first step too


def test_all_reports_distinct_orbits_including_the_attractor(orbit, case, tmp_path, capsys):
    """``--all`` settles from three initial states: the rest state's attractor is among the
    orbits, no two have the same period, and each has its own file."""
    out = tmp_path / "o.nc"
    assert main(["cycles", str(case), "--all", "--json", "-q", "-o", str(out)]) == 0
    reports = json.loads(capsys.readouterr().out)
    periods = [r["period"] for r in reports]
    assert any(abs(p - orbit.period) <= 1e-8 * orbit.period for p in periods)
    assert len(set(np.round(periods, 6))) == len(periods)
    files = [out] if len(reports) == 1 else [tmp_path / f"o{k + 1}.nc"
                                             for k in range(len(reports))]
    assert all(f.exists() for f in files)
