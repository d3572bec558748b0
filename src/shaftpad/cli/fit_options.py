"""The syntax of ``shaftpad fit``'s options: ``--sigma VAR=VALUE`` and ``--bounds
NAME=LO:HI`` into numbers. Their ranges are checked by
:func:`shaftpad.analysis.studies.fitting.fit`, which the Python API calls alike."""

from __future__ import annotations

import math
from collections.abc import Sequence

from shaftpad.model.parameters import ParameterError, parse_value

__all__ = ["parse_bounds", "parse_sigma"]


def _assignment(text: str, option: str) -> tuple[str, str]:
    name, sep, value = text.partition("=")
    if not sep or not name.strip() or not value.strip():
        raise ParameterError(f"{option} expects NAME=VALUE, got {text!r}")
    return name.strip(), value.strip()


def _number(text: str, option: str) -> float:
    value = parse_value(text)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ParameterError(f"{option}: {text!r} is not a finite number")
    return float(value)


def parse_sigma(items: Sequence[str]) -> dict[str, float]:
    """``--sigma VAR=VALUE`` items → {variable: σ} (dimensionless, as the model)."""
    out = {}
    for text in items:
        name, raw = _assignment(text, "--sigma")
        out[name] = _number(raw, f"--sigma {name}")
    return out


def parse_bounds(items: Sequence[str]) -> dict[str, tuple[float, float]]:
    """``--bounds NAME=LO:HI`` items → {name: (lo, hi)}."""
    out = {}
    for text in items:
        name, raw = _assignment(text, "--bounds")
        lo, sep, hi = raw.partition(":")
        if not sep:
            raise ParameterError(f"--bounds {name}={raw!r}: expects LO:HI, e.g. {name}=0.1:0.5")
        out[name] = (_number(lo, f"--bounds {name}"), _number(hi, f"--bounds {name}"))
    return out
