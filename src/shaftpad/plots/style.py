"""The one look of every shaftpad figure: the colour-blind-safe palette, the sizes, and
the Matplotlib settings that each figure function draws under (:func:`styled`).

The palette is Okabe and Ito's ("Color Universal Design", 2008): told apart with every
common colour-vision deficiency. Figures are sized for one journal column (3.5 in, text of
7 pt or more) or two; :data:`STYLE` gives every figure the same fonts, colour cycle, grid
and legend frame, whoever wrote it, and leaves pyplot's global settings alone.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, TypeVar

import matplotlib as mpl
from cycler import cycler

from shaftpad.model.modes import Mode

__all__ = ["BOUND_COLOUR", "COLUMN_WIDTH", "DOUBLE_WIDTH", "FONT_SIZE", "MODE_COLOURS",
           "OKABE_ITO", "RUN_COLOURS", "STYLE", "styled"]

#: the colour-blind-safe palette of Okabe and Ito ("Color Universal Design", 2008)
OKABE_ITO: dict[str, str] = {
    "black": "#000000", "orange": "#E69F00", "sky_blue": "#56B4E9",
    "bluish_green": "#009E73", "yellow": "#F0E442", "blue": "#0072B2",
    "vermillion": "#D55E00", "reddish_purple": "#CC79A7",
}

#: one colour per contact mode (bands and bars); separation is a neutral grey
MODE_COLOURS: dict[Mode, str] = {
    Mode.SEPARATED: "#BBBBBB",
    Mode.STICK: OKABE_ITO["orange"],
    Mode.SLIP_FORWARD: OKABE_ITO["blue"],
    Mode.SLIP_BACKWARD: OKABE_ITO["reddish_purple"],
}

#: the stick bound ±F0 p, in a colour no mode uses
BOUND_COLOUR = OKABE_ITO["bluish_green"]

#: one colour per file (curve 1, 2, ... of the paper)
RUN_COLOURS = tuple(OKABE_ITO[c] for c in ("blue", "vermillion", "bluish_green",
                                             "reddish_purple", "orange", "sky_blue"))

FONT_SIZE = 8  # points: labels; ticks and legends one point less, never below 7
COLUMN_WIDTH = 3.5  # inches: one journal column
DOUBLE_WIDTH = 7.0  # inches: two columns, for the many-panel figures

#: the Matplotlib settings every figure is drawn under
STYLE: dict[str, Any] = {
    "font.size": FONT_SIZE,
    "axes.titlesize": FONT_SIZE,
    "axes.labelsize": FONT_SIZE,
    "xtick.labelsize": FONT_SIZE - 1,
    "ytick.labelsize": FONT_SIZE - 1,
    "legend.fontsize": FONT_SIZE - 1,
    "legend.framealpha": 0.85,
    "figure.titlesize": FONT_SIZE,
    "axes.prop_cycle": cycler(color=list(RUN_COLOURS)),
    "axes.grid": True,
    "grid.linewidth": 0.4,
    "grid.alpha": 0.5,
    "lines.linewidth": 1.2,
    "image.cmap": "inferno",
    "savefig.dpi": 150,
}

F = TypeVar("F", bound=Callable[..., Any])


def styled(function: F) -> F:
    """``function`` drawing under :data:`STYLE` (a Matplotlib ``rc_context``: only the
    figures it makes are affected); marked with ``shaftpad_styled = True``."""

    @functools.wraps(function)
    def draw(*args: Any, **kwargs: Any) -> Any:
        with mpl.rc_context(STYLE):
            return function(*args, **kwargs)

    draw.shaftpad_styled = True  # type: ignore[attr-defined]
    return draw  # type: ignore[return-value]
