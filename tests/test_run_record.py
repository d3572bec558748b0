"""The run record's row array: the same rows as a list of row objects, whatever the growth."""

from __future__ import annotations

import numpy as np
import pytest

import shaftpad
from shaftpad.model.modes import Mode
from shaftpad.model.run import RunRecord, monotone_wear


def fill(record: RunRecord, rng) -> tuple[list[np.ndarray], list[float]]:
    """Blocks and single rows at increasing times, with a row at the last time (replaces)
    and one before it (skipped), as an integrator reports them; the rows that must stay."""
    kept: list[tuple[float, np.ndarray]] = []
    t = 0.0
    for k in range(12):
        n = int(rng.integers(0, 9))
        times = t + np.arange(1, n + 1) * 0.1
        rows = rng.normal(size=(n, 5))
        record.extend(times, rows, Mode.STICK)
        kept += list(zip(times.tolist(), rows, strict=True))
        t = times[-1] if n else t
        row = rng.normal(size=5)
        if k % 3 == 0 and kept:
            record.append(kept[-1][0], row, Mode.SLIP_FORWARD)  # same time: replaces
            kept[-1] = (kept[-1][0], row)
        elif k % 3 == 1 and kept:
            record.append(kept[-1][0] - 0.05, row, Mode.SLIP_FORWARD)  # earlier: skipped
        else:
            t += 0.05
            record.append(t, row, Mode.SLIP_BACKWARD)
            kept.append((t, row))
    return [row for _, row in kept], [time for time, _ in kept]


@pytest.mark.parametrize("expected_rows", [1, 7, 1000])
def test_row_array_equals_the_row_list(expected_rows):
    """With any starting size (growth many times, or none), the array holds exactly the
    rows a list record keeps, at the same times and modes."""
    params = shaftpad.Parameters()
    listed, packed = RunRecord(params), RunRecord(params, 5, expected_rows)
    rows, times = fill(listed, np.random.default_rng(5))
    fill(packed, np.random.default_rng(5))
    np.testing.assert_array_equal(packed.row_array(), np.array(listed.rows))
    np.testing.assert_array_equal(packed.row_array(), np.array(rows))
    np.testing.assert_array_equal(packed.times, times)
    np.testing.assert_array_equal(listed.times, times)
    np.testing.assert_array_equal(packed.modes, listed.modes)
    assert packed.row_array().shape == (len(times), 5)


def test_row_array_needs_a_row_size():
    with pytest.raises(TypeError, match="row_size"):
        RunRecord(shaftpad.Parameters()).row_array()


def _monotone_wear_by_rows(wear, modes, stick_is_mode):
    """The definition of monotone_wear row by row: an idle row (separated, or stick when it
    is a mode) keeps the wear of the first row of its run of equal modes; then the running
    maximum."""
    idle = {int(Mode.SEPARATED), int(Mode.STICK)} if stick_is_mode else {int(Mode.SEPARATED)}
    out, first = [], 0
    for i, (value, mode) in enumerate(zip(wear, modes, strict=True)):
        if i and mode != modes[i - 1]:
            first = i
        out.append(wear[first] if int(mode) in idle else value)
        if i:
            out[-1] = max(out[-1], out[-2])
    return np.array(out, dtype=float)


@pytest.mark.parametrize("stick_is_mode", [True, False])
def test_monotone_wear_follows_its_row_by_row_definition(stick_is_mode):
    """Random wear histories over runs of modes of every kind and length (none to about 60
    rows): the result equals the row-by-row definition exactly and never decreases."""
    rng = np.random.default_rng(11)
    for _ in range(300):
        kinds = rng.integers(0, 4, int(rng.integers(0, 12))).astype(np.int8)
        modes = np.repeat(kinds, rng.integers(1, 6, kinds.size))
        wear = rng.normal(size=modes.size).cumsum()
        got = monotone_wear(wear, modes, stick_is_mode)
        np.testing.assert_array_equal(got, _monotone_wear_by_rows(wear, modes, stick_is_mode))
        assert np.all(np.diff(got) >= 0.0)
