"""The output work of simulate(): Hermite rows, stresses and the Dataset, cut without changing
any stored value.

The references below are the straightforward whole-array formulas (one temporary per
operation), the way the output was computed before it was blocked and done in place; the
fast paths must reproduce them bit for bit, since every entry is the same floating-point
expression in the same order.
"""

from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import shaftpad
from shaftpad.fv import driver
from shaftpad.fv.mesh import RadialMesh
from shaftpad.io import dataset
from shaftpad.model import stresses
from shaftpad.model.stresses import Stresses

CASES = Path(__file__).resolve().parents[1] / "cases"
NU = 0.3


def plain_hermite_rows(t, y, yp, times):
    """The cubic Hermite interpolant as one whole-array expression."""
    i = np.clip(np.searchsorted(t, times, side="left"), 1, t.size - 1)
    ta, tb = t[i - 1], t[i]
    h = tb - ta
    x = np.divide(times - ta, h, out=np.zeros_like(h), where=h > 0.0)[:, None]
    h = h[:, None]
    ya, yb, pa, pb = y[i - 1], y[i], yp[i - 1], yp[i]
    x2, x1 = x * x, 1.0 - x
    return ((1.0 + 2.0 * x) * x1 * x1 * ya + x * x1 * x1 * h * pa
            + x2 * (3.0 - 2.0 * x) * yb + x2 * (x - 1.0) * h * pb)


def plain_shaft_stresses(theta, p, r_faces, nu, axial="plane_strain", block_rows=None):
    """σ_r, σ_φ, σ_z, σ_vM of the stress module's formulas over all rows at once."""
    faces = np.asarray(r_faces, dtype=float)
    theta = np.atleast_2d(np.asarray(theta, dtype=float))
    p = np.atleast_1d(np.asarray(p, dtype=float))[:, None]
    centres = 0.5 * (faces[1:] + faces[:-1])
    volumes = 0.5 * (faces[1:] ** 2 - faces[:-1] ** 2)
    a = (1.0 - 2.0 * nu) / (2.0 * (1.0 - nu))
    I_faces = np.cumsum(theta * volumes, axis=1)
    I1 = I_faces[:, -1:]
    C = a * I1 - p
    mean = (I_faces - theta * (0.5 * (faces[1:] ** 2 - centres**2))) * (a / centres**2)
    s_r = C - mean
    s_phi = (mean - a * theta) + C
    s_z = 2.0 * nu * C - a * theta if axial == "plane_strain" else a * (2.0 * I1 - theta)
    vm = np.sqrt(((s_r - s_phi) ** 2 + (s_phi - s_z) ** 2 + (s_z - s_r) ** 2) * 0.5)
    return Stresses(s_r, s_phi, s_z, vm)


def _states(rng, n_rows=200, size=53):
    t = np.cumsum(rng.uniform(0.01, 0.2, n_rows))
    t[5] = t[4]  # a zero-length step (a restart row) must give finite rows
    return t, rng.normal(size=(n_rows, size)), rng.normal(size=(n_rows, size))


def test_hermite_rows_in_blocks_equal_the_whole_array_formula():
    rng = np.random.default_rng(1)
    t, y, yp = _states(rng)
    times = np.sort(rng.uniform(t[0], t[-1], 700))
    expected = plain_hermite_rows(t, y, yp, times)
    for block_bytes in (1, 8 * 53 * 3, driver.HERMITE_BLOCK_BYTES):  # 1 row, 3 rows, default
        rows = driver.hermite_rows(t, y, yp, times, block_bytes)
        assert rows.shape == expected.shape
        assert np.array_equal(rows, expected), block_bytes
    assert driver.hermite_rows(t, y, yp, times[:0]).shape == (0, 53)


@pytest.mark.parametrize("axial", ["plane_strain", "free_ends"])
def test_shaft_stresses_in_blocks_equal_the_whole_array_formula(axial):
    """Any block size, on strided rows of a solver-like state array, gives the same bits."""
    rng = np.random.default_rng(2)
    faces = RadialMesh.graded(37).faces
    states = rng.normal(size=(301, 37 + 6))
    theta, p = states[:, 3:40], rng.uniform(0.0, 2.0, 301)  # strided, like a result's θ
    expected = plain_shaft_stresses(theta, p, faces, NU, axial)
    for block_rows in (1, 7, 300, None):
        got = stresses.shaft_stresses(theta, p, faces, NU, axial, block_rows=block_rows)
        for name in ("sigma_r", "sigma_phi", "sigma_z", "von_mises"):
            assert np.array_equal(getattr(got, name), getattr(expected, name)), (name,
                                                                                 block_rows)
    one = stresses.shaft_stresses(theta[0], p[0], faces, NU, axial)
    assert one.sigma_r.shape == (1, 37)


def test_simulate_stores_the_values_of_the_whole_array_formulas(monkeypatch):
    """A paper case (braking, shortened) through simulate(): every stored variable equals,
    bit for bit, the one built with the whole-array Hermite rows and stresses."""
    params = shaftpad.load_case(CASES / "braking.toml", t_end=8.0)
    fast = shaftpad.simulate(params)
    monkeypatch.setattr(driver, "hermite_rows", plain_hermite_rows)
    monkeypatch.setattr(dataset, "shaft_stresses", plain_shaft_stresses)
    plain = shaftpad.simulate(params)
    assert fast.sizes["event"] >= 1
    for ds in (fast, plain):
        for key in ("wall_time", "date_created", "history"):
            ds.attrs.pop(key)
    xr.testing.assert_identical(fast, plain)


def test_without_stresses_the_result_lacks_only_the_stress_variables(cases_dir):
    params = shaftpad.load_case(cases_dir / "braking.toml", t_end=4.0, n_cells=24)
    full = shaftpad.simulate(params)
    bare = shaftpad.simulate(params, stresses=False)
    assert set(full.variables) - set(bare.variables) == set(dataset.STRESS_VARIABLES)
    assert set(bare.variables) <= set(full.variables)
    for name in bare.variables:
        xr.testing.assert_identical(bare[name], full[name])
    assert set(bare.attrs) == set(full.attrs)


def test_stress_figure_says_in_one_line_that_stresses_were_left_out(cases_dir):
    from shaftpad.model.parameters import ParameterError
    from shaftpad.plots.stresses import peak_row, stress_figure

    params = shaftpad.load_case(cases_dir / "braking.toml", t_end=1.0, n_cells=12)
    bare = shaftpad.simulate(params, stresses=False)
    for draw in (stress_figure, peak_row):
        with pytest.raises(ParameterError, match="run without stresses") as info:
            draw(bare)
        assert "\n" not in str(info.value)


def test_stresses_option_must_be_a_bool():
    from shaftpad.model.parameters import ParameterError

    with pytest.raises(ParameterError, match="stresses = 'no'.*True or False"):
        shaftpad.simulate(stresses="no")


def test_run_no_stresses_writes_the_schema_without_stresses(tmp_path, cases_dir, capsys):
    from shaftpad.cli import main

    out = tmp_path / "b.nc"
    assert main(["run", str(cases_dir / "braking.toml"), "--set", "t_end=2", "--set",
                 "n_cells=12", "--no-stresses", "-o", str(out)]) == 0
    assert "max pressure" in capsys.readouterr().out
    with xr.open_dataset(out) as ds:
        assert set(dataset.VARIABLES) <= set(ds.data_vars)
        assert not set(dataset.STRESS_VARIABLES) & set(ds.variables)
        assert "--no-stresses" in ds.attrs["history"]


def test_rows_converted_before_or_after_interpolation_are_equal():
    """The driver interpolates the band solver's unknowns z and then selects y's entries,
    or selects first when there are more output rows than steps: bit for bit the same."""
    from shaftpad.fv.banded import BandedSystem
    from shaftpad.fv.dae import ShaftPadDAE

    dae = ShaftPadDAE(shaftpad.Parameters(n_cells=150))
    band = BandedSystem(dae)
    rng = np.random.default_rng(8)
    t = np.cumsum(rng.uniform(0.01, 0.2, size=30))
    z, zp = rng.normal(size=(30, band.size)), rng.normal(size=(30, band.size))
    times = np.sort(rng.uniform(t[0], t[-1], size=200))
    after = band.to_y(driver.hermite_rows(t, z, zp, times))
    before = driver.hermite_rows(t, band.to_y(z), band.to_y(zp), times)
    np.testing.assert_array_equal(after, before)
