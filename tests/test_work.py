"""The work estimate of model/work.py: sizes, the formula, the one-line refusal."""

from __future__ import annotations

import math

import pytest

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


def test_format_size():
    assert format_size(2e9) == "2 GB" and format_size(9384) == "9.38 kB"
    assert format_size(12) == "12 B" and format_size(math.inf) == "unbounded"
