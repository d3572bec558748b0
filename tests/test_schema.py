"""The one schema of results: every layer reads its names from ``shaftpad.schema``."""

from __future__ import annotations

import pytest

import shaftpad
from shaftpad import schema
from shaftpad.model.run import FIELDS
from shaftpad.simulation import run_result


@pytest.mark.parametrize("method", schema.METHODS)
def test_a_run_fills_exactly_the_counters_of_its_method(method):
    """Both methods fill the one counter table: each counter it has a use for, and no
    other (an absent counter is never written as a stand-in value)."""
    run = run_result(shaftpad.Parameters(t_end=5.0, n_cells=8), method)
    assert set(run.counters) == set(schema.counters_of(method))
    assert all(isinstance(v, int) and v >= 0 for v in run.counters.values())
    assert run.counters["n_restarts"] >= len(run.events)  # a restart at every switch
    ds = shaftpad.simulate(shaftpad.Parameters(t_end=5.0, n_cells=8), method)
    written = {k for k in ds.attrs if k in schema.COUNTERS}
    assert written == set(schema.counters_of(method))


def test_the_fields_of_a_run_are_the_schema_variables():
    run = run_result(shaftpad.Parameters(t_end=1.0, n_cells=6))
    assert tuple(run.fields) == schema.FIELDS
    assert FIELDS == schema.FIELDS == tuple(schema.VARIABLES)
    ds = shaftpad.simulate(shaftpad.Parameters(t_end=1.0, n_cells=6))
    for name, (long_name, units, symbol) in schema.VARIABLES.items():
        assert ds[name].attrs["long_name"] == long_name and ds[name].attrs["units"] == units
        assert ds[name].attrs["symbol"] == symbol


def test_counters_of_refuses_an_unknown_method():
    with pytest.raises(ValueError, match="method = 'fd' is not allowed"):
        schema.counters_of("fd")


def test_the_version_has_one_home():
    """pyproject.toml reads the version from shaftpad/_version.py, which the package
    re-exports."""
    import tomllib
    from pathlib import Path

    from shaftpad._version import __version__

    pyproject = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    assert pyproject["tool"]["setuptools"]["dynamic"]["version"] == {
        "attr": "shaftpad._version.__version__"}
    assert shaftpad.__version__ is __version__
