"""Work and memory estimated before they are spent: refuse a run whose output cannot fit.

A result holds one row per output time (the uniform grid of step ``output_step`` up to
``t_end``, plus the switch times) and one column per cell of θ(r, τ) (the FV mesh of eq. (9))
plus about :data:`EXTRA_COLUMNS` scalar series (φ1, φ̇1, φ2, φ̇2, w, p, u_z, λ, θ(1, τ),
mode, …), 8 bytes each. :func:`check_output_size` compares that estimate with a limit
(default :data:`DEFAULT_MAX_OUTPUT`, the command-line option ``--max-output SIZE``) and
refuses with one line giving the estimate and how to reduce it. Sweeps estimate their table
with :func:`sweep_size`.
"""

from __future__ import annotations

import math
import re

from shaftpad.model.parameters import ParameterError, Parameters

__all__ = [
    "DEFAULT_MAX_OUTPUT",
    "EXTRA_COLUMNS",
    "check_output_size",
    "check_size",
    "format_size",
    "output_rows",
    "output_size",
    "parse_size",
    "sweep_size",
]

#: the default limit of an estimated output, in bytes (``--max-output 2GB``)
DEFAULT_MAX_OUTPUT = 2_000_000_000
#: scalar time series of a result besides θ(r): the variables and a margin for events
EXTRA_COLUMNS = 15
#: fields on (tau, r) of a result: θ and the stresses σ_r, σ_φ, σ_z, von Mises
FIELDS_ON_R = 5
#: of those, the stresses (left out by ``simulate(..., stresses=False)``)
STRESS_FIELDS = 4
#: bytes of one stored number
BYTES_PER_VALUE = 8
#: bytes per sweep point for its metrics: ten numbers and two text entries (status, message)
SWEEP_POINT_BYTES = 200
#: time series per point kept by a sweep with trajectories (every 1-D result variable)
TRAJECTORY_SERIES = 10

_UNITS = {"": 1, "b": 1, "kb": 10**3, "mb": 10**6, "gb": 10**9, "tb": 10**12,
          "kib": 2**10, "mib": 2**20, "gib": 2**30, "tib": 2**40}
_SIZE = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*([a-zA-Z]*)\s*$")


def parse_size(text: str, option: str = "--max-output") -> int:
    """Bytes from a size such as ``4GB``, ``500MB``, ``1.5GiB`` or ``2e9`` (decimal units
    kB, MB, GB, TB; binary KiB, MiB, GiB, TiB); :class:`ParameterError` naming ``option``.

    >>> parse_size("4GB")
    4000000000
    """
    match = _SIZE.match(str(text))
    unit = match[2].lower() if match else ""
    if not match or unit not in _UNITS:
        raise ParameterError(f"{option} = {text!r} is not a size: give a number of bytes with "
                             "a unit, e.g. 500MB, 4GB or 1.5GiB")
    size = float(match[1]) * _UNITS[unit]
    if not math.isfinite(size) or size < 1:
        raise ParameterError(f"{option} = {text!r} is out of range: must be at least 1 byte")
    return int(size)


def format_size(size: float) -> str:
    """A byte count for a message: ``2.4 GB``, ``310 MB``, ``inf``."""
    if not math.isfinite(size):
        return "unbounded"
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if size >= scale:
            return f"{size / scale:.3g} {unit}"
    return f"{size:.0f} B"


def output_rows(t_end: float, output_step: float) -> float:
    """Rows of the uniform output grid: ``t_end / output_step + 1`` (a float: it may be
    astronomically large, and must be compared before anything is allocated)."""
    with_overflow = t_end / output_step if output_step > 0 else math.inf
    return math.floor(with_overflow) + 1.0 if math.isfinite(with_overflow) else math.inf


def output_size(params: Parameters, stresses: bool = True) -> float:
    """Estimated bytes of one run's result: rows × columns × 8 with
    :func:`output_columns` columns."""
    rows = output_rows(params.t_end, params.output_step)
    return rows * output_columns(params, stresses) * BYTES_PER_VALUE


def output_columns(params: Parameters, stresses: bool = True) -> int:
    """Numbers per output row: :data:`FIELDS_ON_R` × ``n_cells`` + :data:`EXTRA_COLUMNS`
    (θ alone on r without the ``stresses``)."""
    fields = FIELDS_ON_R if stresses else FIELDS_ON_R - STRESS_FIELDS
    return fields * params.n_cells + EXTRA_COLUMNS


def sweep_size(n_points: float, n_times: float = 0.0) -> float:
    """Estimated bytes of a sweep table: the metrics of ``n_points`` runs and, with
    trajectories, :data:`TRAJECTORY_SERIES` series of ``n_times`` values per run."""
    return n_points * (SWEEP_POINT_BYTES + n_times * TRAJECTORY_SERIES * BYTES_PER_VALUE)


def check_size(estimate: float, what: str, reduce: str,
               limit: float = DEFAULT_MAX_OUTPUT, option: str = "--max-output") -> float:
    """Return ``estimate`` if it is within ``limit``; else raise :class:`ParameterError` with
    one line: what was estimated, the estimate, the limit, and ``reduce`` (how to lower it)."""
    if not estimate <= limit:  # also refuses NaN
        raise ParameterError(f"{what}: estimated {format_size(estimate)}, over the limit "
                             f"{option} {format_size(limit)}; {reduce}, or raise {option}")
    return estimate


def check_output_size(params: Parameters, limit: float = DEFAULT_MAX_OUTPUT, copies: int = 1,
                      option: str = "--max-output", stresses: bool = True) -> float:
    """The estimated output of a run with ``params`` (:func:`output_size` × ``copies``, for a
    command that holds several results at once); :class:`ParameterError` over ``limit``.

    Called before any work, so that a run that cannot fit is refused in milliseconds.
    """
    rows = output_rows(params.t_end, params.output_step)
    what = (f"output of t_end = {params.t_end!r}, output_step = {params.output_step!r}, "
            f"n_cells = {params.n_cells} ({rows:.3g} rows x "
            f"{output_columns(params, stresses)} "
            f"columns{f' x {copies} results' if copies > 1 else ''})")
    return check_size(output_size(params, stresses) * copies, what,
                      "raise output_step or lower t_end or n_cells", limit, option)
