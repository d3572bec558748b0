"""The Hopf point of the sliding state and the small periodic orbits born there: the check
that the orbit branch ends on the stability module's Hopf point as its amplitude goes to 0.

The Hopf point is where the leading eigenvalue s1 of the linearised FV DAE at the sliding
state (24)–(25) (:func:`~shaftpad.analysis.stability.linearised.dae_eigenvalues`, whose eigenvalues
converge to the roots of (26) as the mesh is refined) crosses the imaginary axis: Re s1 = 0,
found by Brent's method in the parameter, on the mesh of ``params.n_cells`` cells, so that it
is the Hopf point of the same discrete system the orbits are computed on. A small orbit
there has the period 2π/|Im s1|.

Near the Hopf point the orbit never sticks (w stays near ω_st > 0), so its section is
:data:`HOPF_SECTION`, ω2 = 0 rising: the pad at rest, its sliding value (the sliding state
has φ2 = ε m0, ω2 = 0 for every parameter). On that section φ2 is at its minimum, and the
amplitude of an orbit is a = ε m0 − φ2 there. The orbits of amplitudes a₁, a₂, … are found
by Newton's method on P(x; λ) − x = 0 with the condition φ2 = ε m0 − a in the unknowns
(section state, parameter) (:func:`~shaftpad.analysis.orbits.continuation.solve_constrained`):
the branch is followed in its amplitude toward the Hopf point, where a fixed parameter
would meet the fold of the parabola λ − λ_H ∝ a². The first guess is the sliding state plus
a₁ times the real part of the critical eigenvector, phased onto the section, at λ_H; each
next one is the previous orbit scaled about the sliding state to the next amplitude.

The parameter and the period along the branch are smooth in a; a polynomial in a with no
linear term (a Hopf branch is λ_H + c₂a² + O(a³)) fitted through the points gives their
values at a = 0 (:func:`extrapolate`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from shaftpad.analysis.orbits.continuation import (
    Branch,
    BranchPoint,
    arclength_weights,
    follow,
    solve_constrained,
    tangent,
)
from shaftpad.analysis.orbits.orbits import T_AUTONOMOUS, OrbitError, Section, autonomous_parameters
from shaftpad.analysis.stability.linearised import dae_eigenvalues
from shaftpad.analysis.stability.stationary import StationaryState, stationary_states
from shaftpad.fv.dae import Layout
from shaftpad.model.modes import Mode
from shaftpad.model.parameters import ParameterError, Parameters
from shaftpad.model.run import HybridState, Hyperplane
from shaftpad.schema import CONTINUATION_PARAMETERS

__all__ = ["DEFAULT_AMPLITUDES", "HOPF_SECTION", "START_AMPLITUDES", "HopfPoint", "amplitude",
           "continue_from_hopf", "extrapolate", "hopf_branch", "hopf_guess",
           "leading_eigenvalue", "sliding_hopf"]

#: the section of the small orbits: ω2 through its sliding value 0, rising
HOPF_SECTION = Hyperplane({"omega2": 1.0}, 0.0, direction=1)
#: the amplitudes a = ε m0 − φ2 of the orbits on the way to the Hopf point (φ_st = 0.5 at
#: m0 = 0.5): measured at m0 = 0.5, 8 cells, the fit through them is within 1e-7 in γ and
#: 2e-5 in the period of the Hopf point in γ, 3e-7 and 1e-7 in Bi; through the last three
#: within 3e-5 and 2e-4 in γ
DEFAULT_AMPLITUDES = (0.002, 0.004, 0.008, 0.012)
#: the small orbits a continuation from the Hopf point starts with: enough for
#: :func:`extrapolate` to give the Hopf point's parameter and period back (three of
#: DEFAULT_AMPLITUDES, measured within 3e-5 and 2e-4 in γ)
START_AMPLITUDES = DEFAULT_AMPLITUDES[:3]
#: Brent's tolerance on the Hopf parameter (absolute): far below the 1e-3 of the check
HOPF_XTOL = 1e-12


@dataclass(frozen=True)
class HopfPoint:
    """Where Re s1 = 0: the parameter, s1, the sliding state and s1's eigenvector (in the
    layout of :class:`~shaftpad.fv.dae.ShaftPadDAE`)."""

    name: str
    value: float
    s1: complex
    state: StationaryState
    vector: np.ndarray

    @property
    def period(self) -> float:
        """2π/|Im s1|: the period of the orbits born at the Hopf point."""
        return float(2.0 * np.pi / abs(self.s1.imag))


def _sliding(params: Parameters) -> StationaryState:
    """The fastest sliding state (the one that sheds the orbits); ParameterError if none."""
    slides = [s for s in stationary_states(params) if s.kind == "slip"]
    if not slides:
        raise ParameterError("no sliding state of (25) at these parameters: no Hopf point")
    return slides[-1]


def leading_eigenvalue(params: Parameters) -> tuple[complex, np.ndarray, StationaryState]:
    """s1 (largest real part, Im s1 < 0 of a pair first), its eigenvector and the sliding
    state of ``params`` (k_z = 0), on the mesh of ``params.n_cells`` cells."""
    pr = params.replace(k_z=0.0)
    state = _sliding(pr)
    s, vectors = dae_eigenvalues(pr, state, vectors=True)
    return complex(s[0]), vectors[:, 0], state


def sliding_hopf(params: Parameters, name: str, lo: float, hi: float) -> HopfPoint:
    """The Hopf point of the sliding state in parameter ``name`` between ``lo`` and ``hi``
    (Re s1 of opposite signs at the two; ParameterError otherwise, or when s1 is real)."""
    if name not in CONTINUATION_PARAMETERS:
        raise ParameterError(f"parameter '{name}' is not allowed: must be one of "
                             f"{CONTINUATION_PARAMETERS}")

    def growth(value: float) -> float:
        return leading_eigenvalue(params.replace(**{name: float(value)}))[0].real

    a, b = growth(lo), growth(hi)
    if not a * b < 0.0:
        raise ParameterError(f"no Hopf point of the sliding state for {name} in [{lo:g}, "
                             f"{hi:g}]: Re s1 = {a:.3g} and {b:.3g} have the same sign")
    value = brentq(growth, lo, hi, xtol=HOPF_XTOL)
    s1, vector, state = leading_eigenvalue(params.replace(**{name: value}))
    if s1.imag == 0.0:
        raise ParameterError(f"s1 is real at {name} = {value:.6g}: a steady bifurcation, "
                             "not a Hopf point")
    return HopfPoint(name, float(value), s1, state, vector)


def hopf_guess(hopf: HopfPoint, n_cells: int, a: float) -> HybridState:
    """The sliding state plus the real critical mode of size ``a`` in φ2, phased so that the
    state is on :data:`HOPF_SECTION` at φ2 = ε m0 − a (ω2 = 0 and rising: with
    z(τ) = Re(e^(s1 τ) u), u_ω2 = i c with c Im s1 < 0 gives ω̇2 = −c Im s1 > 0)."""
    lay = Layout(n_cells)
    u = hopf.vector / hopf.vector[lay.omega2] * 1j  # Re u_ω2 = 0: on the section
    if (hopf.s1 * u[lay.omega2]).real < 0.0:
        u = -u
    u = u / -u[lay.phi2].real  # φ2 = φ_st − a at the section point
    st = hopf.state
    mode = u.real * a
    return HybridState(T_AUTONOMOUS, Mode.SLIP_FORWARD, 0.0, st.phi2 + mode[lay.phi2], 0.0,
                       st.omega + mode[lay.w], 0.0, st.theta + mode[lay.theta])


def _pad_angle_row(params: Parameters, name: str, size: int) -> tuple[np.ndarray, float]:
    """The condition φ2 − φ_st(λ) as row · (x, λ) − shift, φ_st = ε m0 of (24) being linear
    in λ (it depends on λ only for λ = m0 or ε)."""
    row = np.zeros(size)
    row[0] = 1.0  # x[0] is φ2 on HOPF_SECTION (ω2 is the solved coordinate)
    slope = {"m0": params.epsilon, "epsilon": params.m0}.get(name, 0.0)
    row[-1] = -slope
    value = float(getattr(params, name))
    return row, params.epsilon * params.m0 - slope * value


def amplitude(point: BranchPoint) -> float:
    """a = ε m0 − φ2 at the section point of a small orbit."""
    pr = point.orbit.params
    return float(pr.epsilon * pr.m0 - point.orbit.state.phi2)


def hopf_branch(params: Parameters, hopf: HopfPoint,
                amplitudes: Sequence[float] = DEFAULT_AMPLITUDES) -> list[BranchPoint]:
    """The small orbits of the given amplitudes (module docstring), in that order, on
    :data:`HOPF_SECTION` with one crossing per period; OrbitError when Newton fails."""
    pr = autonomous_parameters(params.replace(**{hopf.name: hopf.value}))
    section = Section(pr, HOPF_SECTION)
    branch = Branch(params, hopf.name, HOPF_SECTION, hopf_guess(hopf, pr.n_cells, 0.0), 1)
    sliding = section.coords(hopf_guess(hopf, pr.n_cells, 0.0))
    row, shift = _pad_angle_row(pr, hopf.name, sliding.size + 1)
    Y = np.append(section.coords(hopf_guess(hopf, pr.n_cells, amplitudes[0])), hopf.value)
    points: list[BranchPoint] = []
    previous = amplitudes[0]
    for a in amplitudes:
        # the previous orbit scaled toward the sliding state: the linear part of the branch
        Y = np.append(sliding + (Y[:-1] - sliding) * (a / previous), Y[-1])
        solved = solve_constrained(branch, Y, row, shift - a)
        if solved is None:
            raise OrbitError(f"no small periodic orbit of amplitude {a:g} near the Hopf "
                             f"point {hopf.name} = {hopf.value:.6g}")
        Y, J, _, runs, residuals = solved
        points.append(BranchPoint(float(Y[-1]), branch.orbit(Y, J, runs, residuals)))
        previous = a
    return points


def extrapolate(points: Sequence[BranchPoint]) -> tuple[float, float]:
    """The parameter and the period at amplitude 0: the polynomial 1, a², a³, … (as many
    terms as points) through the points, evaluated at a = 0."""
    a = np.array([amplitude(p) for p in points])
    powers = np.array([0] + list(range(2, len(points) + 1)))
    V = a[:, None] ** powers[None, :]
    value = np.linalg.solve(V, [p.value for p in points])[0]
    period = np.linalg.solve(V, [p.orbit.period for p in points])[0]
    return float(value), float(period)


def continue_from_hopf(params: Parameters, name: str, lo: float, hi: float,
                       ds: float | None = None, max_points: int = 50,
                       amplitudes: Sequence[float] = START_AMPLITUDES
                       ) -> tuple[HopfPoint, list[BranchPoint]]:
    """The Hopf point of the sliding state in ``name`` ∈ [``lo``, ``hi``]
    (:func:`sliding_hopf`) and the orbit branch born there: the small orbits of
    ``amplitudes`` (:func:`hopf_branch`, on :data:`HOPF_SECTION`), then pseudo-arclength
    continuation (:func:`~shaftpad.analysis.orbits.continuation.follow`) away from the Hopf point,
    the amplitude growing, while the parameter stays in [lo, hi], up to ``max_points``
    points in all. ParameterError when the bracket holds no Hopf point."""
    lo, hi = sorted((float(lo), float(hi)))
    for value in (lo, hi):
        Parameters.check_value(name, value, source="Hopf bracket")
    hopf = sliding_hopf(params, name, lo, hi)
    points = hopf_branch(params, hopf, amplitudes)
    branch = Branch(params, name, HOPF_SECTION, points[0].orbit.state, 1)
    last, before = (np.append(branch.section.coords(p.orbit.state), p.value)
                    for p in (points[-1], points[-2]))
    _, J, g_lam, _ = branch.evaluate(last)
    # oriented along the last secant of the small orbits: away from the Hopf point
    t = tangent(J, g_lam, (last - before) / arclength_weights(last.size))
    return hopf, follow(branch, points, last, t, (lo, hi), ds, max_points)
