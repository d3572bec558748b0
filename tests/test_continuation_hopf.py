"""``shaftpad continue --from-hopf``: the branch of small slip cycles started at the sliding
state's Hopf point, whose first points' parameter and period go to the Hopf point's value
and 2π/|Im s1| of the linearised DAE as their amplitude goes to 0."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from shaftpad.analysis.orbits.hopf import START_AMPLITUDES
from shaftpad.cli import main

#: m0 = 0.5 without wear, 8 cells, γ = 20: the sliding state's Hopf point in Bi is near 1.59
CASE = "m0 = 0.5\nomega1_0 = 0.0\nk_z = 0.0\nn_cells = 8\noutput_step = 0.05\n"


@pytest.fixture(scope="module")
def hopf_file(tmp_path_factory):
    folder = tmp_path_factory.mktemp("hopf")
    case = folder / "cycle.toml"
    case.write_text(CASE)
    out = folder / "hopf.nc"
    assert main(["continue", str(case), "--param", "Bi=1.4:2.0", "--from-hopf",
                 "--max-points", str(len(START_AMPLITUDES) + 1), "-o", str(out)]) == 0
    return xr.load_dataset(out)


def test_first_points_tend_to_the_hopf_point(hopf_file):
    """The small orbits never stick, their amplitudes ε m0 − φ2 are the start amplitudes,
    and the polynomial 1, a², a³ through them gives at a = 0 the Hopf point's Bi and period
    within 1e-3 (absolute, as the Hopf test of the analysis module)."""
    ds = hopf_file
    n = len(START_AMPLITUDES)
    assert ds.attrs["section"] == "1*omega2 = 0 rising"
    assert (ds.n_stick.values[:n] == 0).all() and (ds.returns.values == 1).all()
    a = 0.5 - ds.section_state.values[:n, 0]  # ε m0 − φ2 (ε = 1), φ2 the first coordinate
    np.testing.assert_allclose(a, START_AMPLITUDES, rtol=1e-6)
    V = a[:, None] ** np.array([0, 2, 3])[None, :]
    value = np.linalg.solve(V, ds.Bi.values[:n])[0]
    period = np.linalg.solve(V, ds.period.values[:n])[0]
    assert abs(value - ds.attrs["hopf_value"]) <= 1e-3
    assert abs(period - ds.attrs["hopf_period"]) <= 1e-3
    assert 1.4 < ds.attrs["hopf_value"] < 2.0


def test_branch_goes_on_away_from_the_hopf_point(hopf_file):
    """The continued point past the start orbits has a larger amplitude, its Bi on the
    same side of the Hopf point as theirs (the subcritical side, Bi > Bi_H)."""
    ds = hopf_file
    a = 0.5 - ds.section_state.values[:, 0]
    assert ds.sizes["point"] == len(START_AMPLITUDES) + 1
    assert a[-1] > a[-2]
    assert (ds.Bi.values > ds.attrs["hopf_value"]).all()


def test_bracket_without_hopf_point_is_refused(tmp_path, capsys):
    case = tmp_path / "cycle.toml"
    case.write_text(CASE)
    out = tmp_path / "none.nc"
    assert main(["continue", str(case), "--param", "gamma=8:10", "--from-hopf",
                 "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "gamma" in err[0] and "[8, 10]" in err[0]
    assert "no Hopf point" in err[0]
    assert not out.exists()


def test_from_hopf_refuses_a_section(tmp_path, capsys):
    case = tmp_path / "cycle.toml"
    case.write_text(CASE)
    assert main(["continue", str(case), "--param", "Bi=1.4:2.0", "--from-hopf",
                 "--section", "phi2=0.2:up"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--section" in err[0] and "--from-hopf" in err[0]
