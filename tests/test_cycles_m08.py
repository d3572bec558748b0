"""At m0 = 0.8 (k_z = 0, 40 cells) three orbits coexist; the run from rest settles on the
stable period-2 orbit (by τ ≈ 1600, in this package and in an independent FV–IDA solver),
after passing near the unstable period-2 orbit born at the period doubling. ``cycles``
must report the first, and with ``--guess`` the end of a 300 τ run reaches the second.

Independent values (the separate solver, 40 cells): stable period-2 T = 13.04803, return
times 6.0595 / 6.9885, |μ| = 0.82; unstable period-2 T = 12.42598, return times
6.080 / 6.346, μ = +1.0205.
"""

from __future__ import annotations

import contextlib
import io
import json

import numpy as np
import pytest
import xarray as xr

from shaftpad.analysis.orbits.continuation import jumped
from shaftpad.cli import main
from shaftpad.model.modes import Mode

CASE_TEXT = "m0 = 0.8\nomega1_0 = 0.0\nk_z = 0.0\nn_cells = 40\noutput_step = 0.05\n"

pytestmark = pytest.mark.slow  # 40 cells as the check demands: settling to τ ≈ 1700, two
# Newton solves of 42 unknowns and a 2400 τ reference run, about 3 minutes


@pytest.fixture(scope="module")
def case(tmp_path_factory):
    path = tmp_path_factory.mktemp("m08") / "m08.toml"
    path.write_text(CASE_TEXT)
    return path


def _cycles(case, *argv) -> dict:
    out = case.with_name(f"orbit{len(argv)}.nc")
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        assert main(["cycles", str(case), *map(str, argv), "--json", "-q", "-o", str(out)]) == 0
    report = json.loads(buffer.getvalue())
    report["file"] = out
    return report


@pytest.fixture(scope="module")
def attractor(case):
    return _cycles(case)


@pytest.fixture(scope="module")
def saddle(case):
    run = case.with_name("run300.nc")
    assert main(["run", str(case), "--set", "t_end=300", "--set", "output_step=1",
                 "-o", str(run)]) == 0
    return _cycles(case, "--guess", run)


def test_cycles_reports_the_stable_period_2_orbit(attractor):
    assert attractor["returns"] == 2 and attractor["stick_count"] == 2
    assert attractor["stable"] is True
    mu = max(abs(complex(*m)) for m in attractor["multipliers"])
    assert mu == pytest.approx(0.82, abs=5e-3)  # the independent solver's 0.82
    assert attractor["period"] == pytest.approx(13.04803, abs=2e-5)
    assert sorted(attractor["return_times"]) == pytest.approx([6.0595, 6.9885], abs=2e-4)


def test_a_long_run_from_rest_ends_on_it(case, attractor):
    """``shaftpad run`` (the FV driver over the whole time, not the shooting code) to
    τ = 2400 at rtol 1e-9: its last stick-onset intervals alternate between the two return
    times. From τ ≈ 1600 the transient decays like 0.82 per period of 13, below 1e-5 by
    2400; the run's own error is far smaller, so 1e-4 is the check's margin."""
    path = case.with_name("run2400.nc")
    assert main(["run", str(case), "--set", "t_end=2400", "--set", "output_step=10",
                 "--set", "rtol=1e-9", "--set", "atol=1e-11", "-o", str(path)]) == 0
    with xr.open_dataset(path) as ds:
        onsets = ds.event_time.values[ds.event_mode_after.values == int(Mode.STICK)]
    intervals = np.diff(onsets[onsets > 2200.0])
    assert intervals.size >= 10
    odd, even = intervals[0::2], intervals[1::2]
    assert sorted([odd.mean(), even.mean()]) == pytest.approx(
        sorted(attractor["return_times"]), abs=1e-4)
    assert np.ptp(odd) <= 1e-4 and np.ptp(even) <= 1e-4


def test_guess_reaches_the_unstable_period_2_orbit(saddle):
    assert saddle["returns"] == 2 and saddle["stable"] is False
    real = [re for re, im in saddle["multipliers"] if im == 0.0]
    assert max(real) == pytest.approx(1.0205, abs=2e-3)  # the independent solver's μ
    assert saddle["period"] == pytest.approx(12.42598, abs=1e-4)
    assert sorted(saddle["return_times"]) == pytest.approx([6.080, 6.346], abs=1e-3)


def test_jump_between_the_two_is_caught(attractor, saddle):
    """The two period-2 orbits at the same m0: a continuation step of 1e-2 from one that
    lands on the other is a branch jump."""
    with xr.open_dataset(attractor["file"]) as a, xr.open_dataset(saddle["file"]) as b:
        za = np.concatenate([[a.phi2[0], a.omega2[0]], a.theta[0].values])
        zb = np.concatenate([[b.phi2[0], b.omega2[0]], b.theta[0].values])
    X, Y = np.append(za, 0.8), np.append(zb, 0.8)
    assert jumped(X, Y, 1e-2, attractor["period"], saddle["period"], rate=1.0)
