"""``shaftpad.open_result``: a result read back, indexed by τ or by seconds."""

from __future__ import annotations

import numpy as np
import pytest

import shaftpad
from shaftpad.io.dimensional import add_dimensional
from shaftpad.model.casefile import load_case_and_physical
from shaftpad.model.parameters import ParameterError, Parameters
from si_cases import short_si_case


def test_si_result_selects_by_seconds(tmp_path, cases_dir):
    params, physical = load_case_and_physical(short_si_case(tmp_path, cases_dir, 0.2, 20))
    path = tmp_path / "si.nc"
    shaftpad.write_netcdf(add_dimensional(shaftpad.simulate(params), physical), path)
    ds = shaftpad.open_result(path, index="time_s")
    assert ds.pressure.dims == ("time_s",) and "tau" in ds.coords
    t_star = physical.scales().t_star
    # a row picked by seconds is the row at τ = t / t*
    row = ds.sel(time_s=0.1, method="nearest")
    assert abs(float(row.tau) * t_star - float(row.time_s)) < 1e-12
    by_tau = shaftpad.open_result(path).sel(tau=float(row.tau))
    assert float(by_tau.pressure) == float(row.pressure)
    assert np.all(np.diff(ds.time_s.values) > 0)


def test_index_is_checked(tmp_path):
    path = tmp_path / "b.nc"
    shaftpad.write_netcdf(shaftpad.simulate(Parameters(t_end=0.5, n_cells=10)), path)
    with pytest.raises(ParameterError, match="has no time_s"):
        shaftpad.open_result(path, index="time_s")
    with pytest.raises(ParameterError, match="index = 'seconds' is not allowed"):
        shaftpad.open_result(path, index="seconds")
    assert shaftpad.open_result(path).pressure.dims == ("tau",)
