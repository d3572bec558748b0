"""The stress-field figure draws the Dataset's own stresses."""

from pathlib import Path

import numpy as np
import pytest

import shaftpad
from shaftpad.model.casefile import load_case
from shaftpad.model.parameters import ParameterError
from shaftpad.plots.runs import save_figure
from shaftpad.plots.stresses import STRESS_LABELS, peak_row, stress_figure

CASES = Path(__file__).resolve().parents[1] / "cases"


@pytest.fixture(scope="module")
def braking():
    return shaftpad.simulate(load_case(CASES / "braking.toml", t_end=3.0, n_cells=12), "fv")


def test_profiles_are_the_rows_at_the_von_mises_peak(braking, tmp_path):
    fig = stress_figure(braking)
    i = peak_row(braking)
    assert braking.von_mises_max.values[i] == np.max(braking.von_mises_max.values)
    profile = fig.axes[1]
    lines = profile.get_lines()[: len(STRESS_LABELS)]
    for line, name in zip(lines, STRESS_LABELS, strict=True):
        np.testing.assert_array_equal(line.get_xdata(), braking.r.values)
        np.testing.assert_array_equal(line.get_ydata(), braking[name].values[i])
    assert save_figure(fig, tmp_path / "s.png").stat().st_size > 0


def test_a_dataset_without_stresses_is_refused(braking):
    with pytest.raises(ParameterError, match="sigma_r"):
        stress_figure(braking.drop_vars("sigma_r"))
