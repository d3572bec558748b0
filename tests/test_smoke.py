"""Smoke test of the public API: a short run returns the documented schema."""

import numpy as np

import shaftpad
from shaftpad.io.dataset import VARIABLES


def test_short_run_has_schema():
    ds = shaftpad.simulate(shaftpad.Parameters(t_end=1.0, n_cells=10))
    for name in VARIABLES:
        assert name in ds
    assert ds.theta.dims == ("tau", "r")
    assert np.all(np.diff(ds.tau.values) > 0)
    assert ds.attrs["method"] == "fv"
