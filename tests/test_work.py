"""The work estimate of model/work.py: sizes, the formula, the one-line refusal."""

from __future__ import annotations

import math

import pytest

import shaftpad
from shaftpad.model.parameters import ParameterError, Parameters
from shaftpad.model.work import (
    DEFAULT_MAX_OUTPUT,
    check_output_size,
    format_size,
    output_rows,
    output_size,
    parse_size,
    sweep_size,
)


@pytest.mark.parametrize(("text", "size"), [
    ("4GB", 4 * 10**9), ("500MB", 5 * 10**8), ("1.5GiB", 3 * 2**29), ("2e9", 2 * 10**9),
    ("10 kB", 10**4), ("1TiB", 2**40), ("7", 7), ("3b", 3),
])
def test_parse_size(text, size):
    assert parse_size(text) == size


@pytest.mark.parametrize("text", ["", "lots", "4 GBs", "-1GB", "0", "1e400GB", "nan"])
def test_parse_size_refuses_naming_the_option(text):
    with pytest.raises(ParameterError, match="--max-output"):
        parse_size(text)


def test_output_size_is_rows_times_columns_times_8():
    p = Parameters(t_end=60.0, output_step=0.01, n_cells=40)
    assert output_rows(60.0, 0.01) == 6001
    assert output_size(p) == 6001 * (5 * 40 + 15) * 8  # θ and four stress fields on r
    assert output_size(p, stresses=False) == 6001 * (40 + 15) * 8  # θ alone on r
    assert output_rows(1e308, 1e-300) == math.inf  # no overflow, no allocation
    assert sweep_size(10) == 2000 and sweep_size(10, 100) == 10 * (200 + 100 * 10 * 8)


def test_check_output_size_one_line_with_the_estimate():
    p = Parameters(t_end=60.0, output_step=1e-7)
    with pytest.raises(ParameterError) as info:
        check_output_size(p)
    message = str(info.value)
    assert "\n" not in message
    # 6e8 rows x 215 columns x 8 bytes = 1.03 TB
    assert "estimated 1.03 TB" in message and "6e+08 rows x 215 columns" in message
    assert "--max-output 2 GB" in message and "raise output_step" in message
    assert check_output_size(Parameters()) == output_size(Parameters()) < DEFAULT_MAX_OUTPUT
    assert check_output_size(p, limit=1.1e12) == output_size(p)
    # 3e5 rows x 215 x 8 = 516 MB: within the limit once, over it five times
    fine = Parameters(t_end=60.0, output_step=2e-4)
    assert check_output_size(fine) == output_size(fine)
    with pytest.raises(ParameterError, match=r"x 5 results\).*estimated 2.58 GB"):
        check_output_size(fine, copies=5)
    # without the stresses 3e5 x 55 x 8 = 132 MB: five copies fit
    assert check_output_size(fine, copies=5, stresses=False) == 5 * output_size(fine, False)


def test_a_run_without_stresses_is_estimated_without_them(tmp_path, capsys):
    """1e5 rows x 1000 cells: 4.0 GB with the stresses, 0.8 GB with θ alone on r."""
    from shaftpad.cli import main

    case = tmp_path / "c.toml"
    case.write_text("t_end = 1.0\noutput_step = 1e-5\nn_cells = 1000\n", encoding="utf-8")
    args = ["run", str(case), "--max-output", "1GB", "-o", str(tmp_path / "r.nc")]
    assert main(args) == 2
    assert "estimated 4.0" in capsys.readouterr().err
    with pytest.raises(ParameterError, match="estimated 4.0"):
        shaftpad.simulate(shaftpad.load_case(case), max_output=1e9)
    # θ alone passes the check; the run is then cut short by t_end, not refused
    assert check_output_size(shaftpad.load_case(case), 1e9, stresses=False) < 1e9


def test_format_size():
    assert format_size(2e9) == "2 GB" and format_size(9384) == "9.38 kB"
    assert format_size(12) == "12 B" and format_size(math.inf) == "unbounded"
