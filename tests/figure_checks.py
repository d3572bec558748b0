"""Checks of what a figure draws: its lines and their data, not the bytes of its file."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.lines import Line2D


def data_lines(ax: Axes) -> list[Line2D]:
    """The lines of ``ax`` that carry data: more than one point, not a legend proxy."""
    return [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 1]


def assert_samples(line: Line2D, x: np.ndarray, y: np.ndarray, rtol: float = 1e-12) -> None:
    """The piecewise-linear ``line`` passes through (x, y) (x inside its range), to ``rtol``
    of the range of y: round-off of a rescaling, where the line is y rescaled."""
    xs, ys = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
    assert np.all(np.diff(xs) >= 0), "the line's x is not sorted"
    assert xs[0] <= np.min(x) and np.max(x) <= xs[-1], "samples outside the line"
    scale = max(float(np.ptp(y)), float(np.max(np.abs(y))), 1e-300)
    np.testing.assert_allclose(np.interp(x, xs, ys), y, rtol=0, atol=rtol * scale)


def assert_same_drawing(fig, expected) -> None:
    """``fig`` draws what ``expected`` draws: the same axes, with the same labels and
    titles, and the same lines through the same data (bit for bit)."""
    assert len(fig.axes) == len(expected.axes)
    for ax, ref in zip(fig.axes, expected.axes, strict=True):
        assert (ax.get_xlabel(), ax.get_ylabel(), ax.get_title()) == (
            ref.get_xlabel(), ref.get_ylabel(), ref.get_title())
        lines, ref_lines = ax.get_lines(), ref.get_lines()
        assert len(lines) == len(ref_lines)
        for line, ref_line in zip(lines, ref_lines, strict=True):
            assert line.get_label() == ref_line.get_label()
            np.testing.assert_array_equal(line.get_xdata(), ref_line.get_xdata())
            np.testing.assert_array_equal(line.get_ydata(), ref_line.get_ydata())
        assert len(ax.collections) == len(ref.collections)
        for mesh, ref_mesh in zip(ax.collections, ref.collections, strict=True):
            np.testing.assert_array_equal(np.asarray(mesh.get_array()),
                                          np.asarray(ref_mesh.get_array()))
