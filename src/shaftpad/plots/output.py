"""Figure files: the format from the suffix, the resolution, and the atomic write."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib as mpl
import numpy as np
from matplotlib.figure import Figure

from shaftpad.io.files import atomic_write
from shaftpad.model.parameters import ParameterError
from shaftpad.plots.style import STYLE

__all__ = ["DPI_RANGE", "FIGURE_FORMATS", "check_dpi", "figure_format", "save_figure"]

#: figure file formats, chosen by the output file's suffix
FIGURE_FORMATS = ("png", "pdf", "svg")


#: the resolutions ``save_figure`` accepts (dots per inch)
DPI_RANGE = (20, 1200)


def figure_format(path: str | os.PathLike[str]) -> str:
    """The format of a figure file from its suffix; ParameterError if not PNG, PDF or SVG."""
    suffix = Path(path).suffix.lower().lstrip(".")
    if suffix not in FIGURE_FORMATS:
        raise ParameterError(
            f"figure file '{path}' has suffix '.{suffix}': must be one of "
            + ", ".join("." + s for s in FIGURE_FORMATS)
        )
    return suffix


def check_dpi(dpi: object) -> int:
    """``dpi`` if it is an integer in :data:`DPI_RANGE`; ParameterError naming it if not."""
    lo, hi = DPI_RANGE
    if isinstance(dpi, bool) or not isinstance(dpi, int | np.integer) or not lo <= dpi <= hi:
        raise ParameterError(f"dpi = {dpi!r} is out of range: must be an integer in "
                             f"[{lo}, {hi}] (dots per inch of PNG output)")
    return int(dpi)


def save_figure(fig: Figure, path: str | os.PathLike[str], dpi: int = 150) -> Path:
    """Write ``fig`` to ``path`` atomically (temporary file in the same folder, renamed).

    The format is the suffix's (.png, .pdf, .svg); ``dpi`` must lie in :data:`DPI_RANGE`.
    Drawn under :data:`shaftpad.plots.style.STYLE`: a colour given as "C3" is resolved at
    drawing time, so it takes the style's palette here too.
    """
    fmt = figure_format(path)
    dpi = check_dpi(dpi)

    def write(tmp: str) -> None:
        with mpl.rc_context(STYLE):
            fig.savefig(tmp, format=fmt, dpi=dpi)

    return atomic_write(path, write)
