"""Grid and tolerance convergence of a run: its event times and extremes on refined settings,
with the observed order of convergence.

A study runs the case on three values of one setting, each refined by the same ratio r
(``n_cells`` N, rN, r²N; or ``rtol`` ρ, ρ/r, ρ/r²) and compares a quantity q — the time of
each of the first switches, the largest contact pressure, the final wear — between them.
With errors e ∝ hᵖ the differences of successive values shrink by rᵖ, so the observed order
is p = log(|q₁ − q₂| / |q₂ − q₃|) / log r (Richardson); the finite-volume discretisation of
(9) with (11) is second order in the cell size, and IDA's error follows its tolerance
(order about 1 in rtol). The extrapolated value q₃ + (q₃ − q₂)/(rᵖ − 1) estimates the
converged one, and |q₃ − q₂| the error of the finest run.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import xarray as xr

from shaftpad.model.parameters import ParameterError, Parameters
from shaftpad.simulation import simulate

__all__ = ["RATIOS", "SETTINGS", "ConvergenceStudy", "convergence_study", "observed_order",
           "run_quantities"]

#: the settings a study refines, and how: more cells (× ratio), or a tighter rtol (÷ ratio)
SETTINGS = ("n_cells", "rtol")

#: switch times compared (the first ones: later ones inherit their errors)
MAX_EVENTS = 4


def run_quantities(ds: xr.Dataset, n_events: int = MAX_EVENTS) -> dict[str, float]:
    """The compared quantities of one run: the first ``n_events`` switch times
    (``event_1`` …), the largest pressure ``p_max`` and the final wear ``final_wear``."""
    out = {f"event_{k + 1}": float(t) for k, t in enumerate(ds["event_time"].values[:n_events])}
    out["p_max"] = float(ds["pressure"].max())
    out["final_wear"] = float(ds["wear"].values[-1])
    return out


def observed_order(values: Sequence[float], ratio: float) -> float:
    """p = log(|q₁ − q₂| / |q₂ − q₃|) / log ``ratio`` of three values on settings refined by
    ``ratio``; NaN when the differences do not shrink from one value to the next (the
    quantity is converged to round-off, or not in the asymptotic range)."""
    q1, q2, q3 = values
    d12, d23 = abs(q1 - q2), abs(q2 - q3)
    if not (d12 > 0 and d23 > 0) or d23 >= d12:
        return math.nan
    return math.log(d12 / d23) / math.log(ratio)


@dataclass(frozen=True)
class ConvergenceStudy:
    """Three runs on refined values of ``setting``: ``values`` [3], ``quantities``
    {name: [q₁, q₂, q₃]}, ``orders`` {name: p} and ``finest_error`` {name: |q₃ − q₂|}."""

    setting: str
    ratio: float
    values: tuple[float, float, float]
    quantities: dict[str, list[float]]
    orders: dict[str, float]
    finest_error: dict[str, float]

    def extrapolated(self, name: str) -> float:
        """Richardson's estimate q₃ + (q₃ − q₂)/(rᵖ − 1) (NaN without an order)."""
        q = self.quantities[name]
        p = self.orders[name]
        return q[2] + (q[2] - q[1]) / (self.ratio ** p - 1.0) if np.isfinite(p) else math.nan


#: the refinement ratio of each setting: halved cells (second order: differences shrink
#: fourfold), a tolerance ten times tighter (IDA's error follows rtol roughly linearly)
RATIOS = {"n_cells": 2.0, "rtol": 10.0}


def convergence_study(params: Parameters, setting: str, ratio: float | None = None,
                      n_events: int = MAX_EVENTS) -> ConvergenceStudy:
    """Run ``params`` on three values of ``setting`` (one of :data:`SETTINGS`), starting
    from its own and refining by ``ratio`` (default :data:`RATIOS`) each time, without the
    stresses (the compared quantities do not need them). Only the switches that every run
    has are compared; the atol is tightened with the rtol.

    ParameterError for another setting or a ratio ≤ 1; a run that stops early raises its
    :class:`shaftpad.SimulationError`.
    """
    if setting not in SETTINGS:
        raise ParameterError(f"setting = {setting!r} is not allowed: must be one of {SETTINGS}")
    ratio = RATIOS.get(setting, 2.0) if ratio is None else ratio
    if not (isinstance(ratio, int | float) and ratio > 1.0):
        raise ParameterError(f"ratio = {ratio!r} must be a number > 1")
    base = float(getattr(params, setting))
    if setting == "n_cells":
        values = tuple(float(round(base * ratio ** k)) for k in range(3))
        runs = [params.replace(n_cells=int(v)) for v in values]
    else:
        values = tuple(base / ratio ** k for k in range(3))
        runs = [params.replace(rtol=v, atol=params.atol * v / base) for v in values]
    found = [run_quantities(simulate(p, stresses=False), n_events) for p in runs]
    names = [n for n in found[0] if all(n in f for f in found)]
    quantities = {n: [f[n] for f in found] for n in names}
    orders = {n: observed_order(q, ratio) for n, q in quantities.items()}
    finest = {n: abs(q[2] - q[1]) for n, q in quantities.items()}
    return ConvergenceStudy(setting, float(ratio), values, quantities, orders,  # type: ignore[arg-type]
                            finest)
