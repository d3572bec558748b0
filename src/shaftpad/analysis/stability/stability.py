"""The stability analysis of a parameter set: its stationary states (24)–(25), the paper's
case, the roots of (26) in a box and the stability of every state.

A thin façade over :mod:`~shaftpad.analysis.stability.stationary` (the states and the case),
:mod:`~shaftpad.analysis.stability.characteristic` ((26), (27) and their roots) and, for the check
against the discretisation, :mod:`~shaftpad.analysis.stability.linearised`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from shaftpad.analysis.stability.characteristic import (
    Box,
    find_roots,
    series_check,
    unstable_count,
)
from shaftpad.analysis.stability.rootfinding import ContourError
from shaftpad.analysis.stability.stationary import StationaryState, classify, stationary_states
from shaftpad.model.parameters import ParameterError, Parameters

__all__ = ["DEFAULT_BOX", "StabilityReport", "StateReport", "analyse"]

#: the default search rectangle (re_min, re_max, im_max) of ``shaftpad stability``
DEFAULT_BOX = (-0.5, 1.0, 2.0)


@dataclass
class StateReport:
    """One stationary state with its roots in the box and its stability."""

    state: StationaryState
    roots: np.ndarray
    n_unstable: int
    series_error: float

    @property
    def stable(self) -> bool:
        return self.n_unstable == 0


@dataclass
class StabilityReport:
    """All stationary states of a parameter set, the case, and the roots of (26)."""

    case: int
    box: Box
    states: list[StateReport] = field(default_factory=list)

    def as_json(self) -> dict:
        """The ``--json`` object: roots with Im ≥ 0, by decreasing real part."""
        out = []
        for r in self.states:
            roots = [[float(z.real), float(z.imag)] for z in r.roots if z.imag >= 0.0]
            out.append({"omega": r.state.omega, "p": r.state.p, "theta": r.state.theta,
                        "phi2": r.state.phi2, "stable": r.stable, "roots": roots})
        return {"case": self.case, "stationary": out}


def analyse(params: Parameters, box: Box | None = None) -> StabilityReport:
    """Stationary states (25), case, roots of (26) in ``box`` and stability of every state.

    No stationary state is a result (case 0, no states). A root of (26) on the box's edge
    raises ParameterError naming ``--box``; a state whose stability cannot be counted
    raises :class:`~shaftpad.analysis.stability.rootfinding.ContourError`.
    """
    box = Box(*DEFAULT_BOX) if box is None else box
    states = stationary_states(params)
    report = StabilityReport(case=classify(states), box=box)
    for st in states:
        try:
            roots = find_roots(st, params, box)
        except ContourError as exc:
            raise ParameterError(
                f"--box {box.re_min:g},{box.re_max:g},{box.im_max:g} cannot be searched for "
                f"the {st.kind} state ω = {st.omega:.4g}: {exc}; move its edges") from None
        report.states.append(StateReport(state=st, roots=roots,
                                         n_unstable=unstable_count(st, params),
                                         series_error=series_check(st, params, roots)))
    return report
