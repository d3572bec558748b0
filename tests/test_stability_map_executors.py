"""The stability map on the sweep executors: the same values wherever its rows run."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from shaftpad.analysis.stability.stability_map import compute_map
from shaftpad.cli import main
from shaftpad.model.parameters import Parameters

PAPER = Parameters(k_z=0.0)
#: a coarse map that crosses the paper's cases (Section 3)
M0 = np.linspace(0.0, 1.0, 6)
GAMMA = np.linspace(0.0, 40.0, 5)


@pytest.fixture(scope="module")
def serial_map() -> xr.Dataset:
    return compute_map(PAPER, M0, GAMMA)


def test_serial_map_is_not_trivial(serial_map):
    assert len(np.unique(serial_map.case.values)) >= 3
    assert 0 < int(serial_map.stick_slip_expected.sum()) < serial_map.case.size


def test_process_pool_gives_the_serial_map(serial_map):
    xr.testing.assert_equal(compute_map(PAPER, M0, GAMMA, workers=2), serial_map)


def test_dask_cluster_gives_the_serial_map(serial_map):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        on_dask = compute_map(PAPER, M0, GAMMA, scheduler=cluster.scheduler_address)
    xr.testing.assert_equal(on_dask, serial_map)


@pytest.mark.parametrize("option, value", [("--workers", "0"),
                                           ("--scheduler", "tcp://no host:1")])
def test_bad_executor_is_one_line_and_exit_2(tmp_path, capsys, option, value):
    out = tmp_path / "map.nc"
    code = main(["stability", "--map", str(out), "--map-size", "3,3", option, value])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and option in err
    assert not out.exists()


def test_cli_map_on_two_workers(tmp_path, capsys):
    out = tmp_path / "map.nc"
    assert main(["stability", "--map", str(out), "--map-size", "3,2", "--workers", "2"]) == 0
    got = xr.load_dataset(out)
    ref = compute_map(Parameters(), got.m0.values, got.gamma.values)  # the CLI default
    np.testing.assert_array_equal(got.case.values, ref.case.values)
    np.testing.assert_array_equal(got.n_unstable_states.values, ref.n_unstable_states.values)


def test_checks_on_two_workers_equal_the_serial_ones():
    from shaftpad.analysis.stability.stability_map import VERDICTS, add_checks

    points = ((0.5, 0.5), (0.1, 1.0), (0.5, 20.0))  # steady slip, steady stick, stick-slip
    ds = compute_map(PAPER, [0.5], [20.0])
    serial = add_checks(ds, PAPER, points)
    xr.testing.assert_equal(add_checks(ds, PAPER, points, workers=2), serial)
    verdicts = [VERDICTS[k] for k in serial.check_verdict.values]
    assert verdicts == ["steady_slip", "steady_stick", "stick_slip"]
    assert serial.check_agrees.values.tolist() == [1, 1, 1]
