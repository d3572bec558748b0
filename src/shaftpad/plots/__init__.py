"""Figures drawn from result Datasets only (matplotlib); each function returns a Figure."""

from shaftpad.plots.runs import *  # noqa: F403
from shaftpad.plots.runs import __all__  # noqa: F401
