"""Periodic orbits of the autonomous hybrid system by shooting on a Poincaré section, their
Floquet multipliers and their stability.

The system is autonomous when the wear is off (k_z = 0 in (18)) and the forcing is
saturated (h_M = 1 in (16), h_T = 2 in (11)). No model change is needed for the second: the
shooting runs start at τ = :data:`T_AUTONOMOUS` + s, where exp(−δ τ²) underflows to 0, so
h_M = 1 and h_T = 2 to the last bit and a time shift maps orbits onto orbits.

The section Σ is the stick onset (slip → stick) by default. There w = 0, so the section state
is x = (φ2, ω2, θ_1 … θ_N): φ1 is dropped (it enters none of (9)–(16)), u_z is dropped (it is
constant at k_z = 0). The return map P sends x to the state at the ``returns``-th next
crossing of Σ; a periodic orbit solves P(x) − x = 0, found here by Newton's method with the
finite-difference Jacobian DP. The Floquet multipliers μ are the eigenvalues of DP.

Trivial multipliers. Of the full state's monodromy matrix, μ = 1 along the flow (a time
shift), μ = 1 for φ1 and μ = 1 for u_z (both neutral at k_z = 0) are removed by the
construction of x. One trivial multiplier μ = 0 remains on the stick-onset section: its
vector is the stick flow at the section point, since a state moved along the stick flow
leaves the stick at the same point and so returns to the same P(x). On a hyperplane section
of a cycle that sticks, μ = 0 likewise belongs to w, which every stick sets to 0. The orbit
is stable when every |μ| < 1 (the trivial μ = 0 does not matter).

A :class:`~shaftpad.model.run.Hyperplane` Σ (for cycles that never stick) may weigh
``phi2``, ``omega2``, ``omega1`` and ``slip_velocity``; its state is (φ2, ω2, w, θ) with the
coordinate of largest weight solved from the plane's equation; for a cycle that never
sticks no μ is trivial there.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from shaftpad.analysis.linearised import T_STATIONARY
from shaftpad.model.errors import SimulationError
from shaftpad.model.friction import friction_law
from shaftpad.model.hybrid import HybridModel
from shaftpad.model.modes import Mode
from shaftpad.model.parameters import ParameterError, Parameters
from shaftpad.model.run import FIELDS, STOP_AT_STICK, HybridState, Hyperplane, RunResult
from shaftpad.simulation import integrate

__all__ = ["FD_STEP", "NEWTON_TOL", "SHOOT_ATOL", "SHOOT_RTOL", "T_AUTONOMOUS",
           "OrbitError", "PeriodicOrbit", "Section", "autonomous_parameters", "describe_section",
           "find_orbit",
           "jacobian", "make_orbit", "return_map", "settle"]

#: start time of every shooting run: the forcing is saturated to the last bit there
T_AUTONOMOUS = T_STATIONARY
#: IDA tolerances of the shooting runs: the return map must be far more accurate than FD_STEP
SHOOT_RTOL, SHOOT_ATOL = 1e-10, 1e-12
#: finite-difference step of DP, relative to max(1, |x|): far above the runs' error, far
#: below the orbit's O(1) scale; measured, the multipliers on two sections agree to 1e-4
#: with it, to 5e-3 with 1e-6 (IDA's noise) and 2e-3 with 1e-4 (truncation)
FD_STEP = 1e-5
#: Newton stops when max |P(x) − x| ≤ NEWTON_TOL · max(1, |x|): 100 × SHOOT_RTOL
NEWTON_TOL = 1e-8
#: the most Newton iterations
MAX_NEWTON = 15
#: τ of the run from rest whose end is the initial guess
SETTLE_TIME = 300.0
#: the most section crossings searched for the orbit's period
MAX_RETURNS = 8
#: the longest time between two crossings of Σ before the search gives up
MAX_RETURN_TIME = 200.0
#: the names a hyperplane section may weigh (linear in the mechanical state)
SECTION_NAMES = ("phi2", "omega2", "omega1", "slip_velocity")


class OrbitError(SimulationError):
    """No periodic orbit: Newton did not converge, or the section was not reached."""


def autonomous_parameters(params: Parameters) -> Parameters:
    """The parameters of the shooting runs: k_z must be 0 (wear makes the system drift, so
    it has no periodic orbit); rtol and atol tightened to :data:`SHOOT_RTOL`,
    :data:`SHOOT_ATOL`; τ_end past every shooting run."""
    if params.k_z != 0.0:
        raise ParameterError(
            f"parameter 'k_z' = {params.k_z!r} is out of range: periodic orbits need "
            "k_z = 0 (with wear the system is not autonomous)")
    if not friction_law(params).set_valued:
        raise ParameterError(
            f"parameter 'friction' = {params.friction!r} is not allowed: the stick-onset "
            "section needs friction = 'hybrid'")
    return params.replace(rtol=min(params.rtol, SHOOT_RTOL), atol=min(params.atol, SHOOT_ATOL),
                          t_end=max(params.t_end, T_AUTONOMOUS + 10 * MAX_RETURN_TIME))


class Section:
    """The section state x of a full state on Σ, and back (see the module docstring)."""

    def __init__(self, params: Parameters, until: str | Hyperplane) -> None:
        self.until = until
        n = params.n_cells
        # the constraint a · z = c on z = (φ2, ω2, w, θ)
        a = np.zeros(3 + n)
        if until == STOP_AT_STICK:
            a[2], c = 1.0, 0.0
        elif isinstance(until, Hyperplane):
            bad = sorted(set(until.weights) - set(SECTION_NAMES))
            if bad:
                raise ParameterError(
                    f"section weights {bad!r} are not allowed: a periodic-orbit section "
                    f"may weigh only {SECTION_NAMES}")
            col = {"phi2": [0], "omega2": [1], "omega1": [1, 2], "slip_velocity": [2]}
            for name, weight in until.weights.items():
                a[col[name]] += weight
            c = until.offset
        else:
            raise ParameterError(f"section = {until!r}: must be {STOP_AT_STICK!r} or a Hyperplane")
        self.a, self.c = a, c
        self.pivot = int(np.argmax(np.abs(a)))
        self.free = np.array([k for k in range(3 + n) if k != self.pivot])

    def coords(self, s: HybridState) -> np.ndarray:
        """x: the free coordinates of z = (φ2, ω2, w, θ)."""
        return np.concatenate(([s.phi2, s.omega2, s.w], s.theta))[self.free]

    def state(self, x: np.ndarray, template: HybridState) -> HybridState:
        """The full state on Σ at τ = T_AUTONOMOUS of x, in the template's mode and wear."""
        z = np.empty(self.a.size)
        z[self.free] = x
        z[self.pivot] = (self.c - self.a[self.free] @ x) / self.a[self.pivot]
        w = 0.0 if template.mode is Mode.STICK else float(z[2])
        return HybridState(T_AUTONOMOUS, template.mode, 0.0, float(z[0]), float(z[1]), w,
                           template.wear, np.array(z[3:]))


def describe_section(until: str | Hyperplane) -> str:
    """The section in words, for files and reports: ``stick onset`` or e.g.
    ``1*omega2 = 0 rising``."""
    if not isinstance(until, Hyperplane):
        return "stick onset"
    plane = " + ".join(f"{w:g}*{name}" for name, w in until.weights.items())
    way = {1: " rising", -1: " falling", 0: ""}[until.direction]
    return f"{plane} = {until.offset:g}{way}"


def _cross(params: Parameters, state: HybridState, until: str | Hyperplane) -> RunResult:
    """Integrate from ``state`` to the next crossing of Σ; OrbitError if none comes within
    :data:`MAX_RETURN_TIME`."""
    run = integrate(params, state, state.t + MAX_RETURN_TIME, until=until)
    if run.info.get("stop") not in ("stick", "section"):
        raise OrbitError(f"no crossing of the section within τ = {MAX_RETURN_TIME:g} of "
                         f"τ = {state.t:.6g}: no stick-slip cycle here")
    return run


def return_map(params: Parameters, state: HybridState, until: str | Hyperplane = STOP_AT_STICK,
               returns: int = 1) -> list[RunResult]:
    """The runs from ``state`` (on Σ) through ``returns`` crossings of Σ; the last one's
    ``final`` is P(state)."""
    runs = []
    for _ in range(returns):
        runs.append(_cross(params, state, until))
        state = runs[-1].final
    return runs


def settle(params: Parameters, t_settle: float = SETTLE_TIME,
           until: str | Hyperplane = STOP_AT_STICK) -> HybridState:
    """The initial guess: the first crossing of Σ after a run from rest over [0, t_settle]
    (forcing from τ = 0, the tolerances of ``params``: only a guess, which Newton refines;
    the crossing itself at the shooting tolerances)."""
    pr = autonomous_parameters(params)
    start = HybridModel(params).rest_state()
    end = integrate(params.replace(t_end=max(params.t_end, t_settle)), start, t_settle).final
    return _cross(pr, end, until).final


def _returns_of(params: Parameters, section: Section, start: HybridState) -> int:
    """The number of crossings per period: the first k ≤ MAX_RETURNS whose crossing comes
    closest to ``start`` (a settled run repeats after its period)."""
    x0, s = section.coords(start), start
    dist = []
    for _ in range(MAX_RETURNS):
        s = _cross(params, s, section.until).final
        dist.append(np.max(np.abs(section.coords(s) - x0)))
    best = min(dist)
    # the smallest k within 10 × the closest: a multiple of the period comes as close
    return 1 + next(k for k, d in enumerate(dist) if d <= 10.0 * best + 1e-12)


@dataclass(frozen=True)
class PeriodicOrbit:
    """A periodic orbit: its section point, period, one period of rows and its multipliers.

    ``state`` is the section point at τ = T_AUTONOMOUS; ``run`` holds one period of output
    rows (the grid from T_AUTONOMOUS plus every switch) and its switch table.
    """

    params: Parameters
    section: str | Hyperplane
    state: HybridState
    returns: int
    period: float
    run: RunResult
    jacobian: np.ndarray
    multipliers: np.ndarray
    residuals: list[float] = field(default_factory=list)
    #: the times between consecutive crossings of Σ (``returns`` of them, summing to the
    #: period): they differ on an orbit born at a period doubling
    return_times: tuple[float, ...] = ()

    @property
    def stable(self) -> bool:
        """Every Floquet multiplier inside the unit circle."""
        return bool(np.max(np.abs(self.multipliers)) < 1.0)

    @property
    def sticks_per_period(self) -> int:
        """The slip → stick switches in one period."""
        return sum(1 for _, a, b in self.run.events
                   if b == Mode.STICK and a in (Mode.SLIP_FORWARD, Mode.SLIP_BACKWARD))

    @property
    def stick_margin(self) -> float:
        """1 − the largest interior maximum of |λ|/(F0 p) in stick (NaN when no stick has
        one): how far a stick phase is from splitting in two, where it touches the bound
        |λ| ≤ F0 p of its stick force from inside (a sliding bifurcation at 0)."""
        f = self.run.fields
        stuck = f["mode"] == Mode.STICK
        ratio = np.abs(f["friction_force"]) / np.maximum(self.params.F0 * f["pressure"],
                                                         np.finfo(float).tiny)
        peaks = _interior_peaks(ratio, stuck)
        return float(1.0 - peaks.max()) if peaks.size else float("nan")

    @property
    def slip_margin(self) -> float:
        """The smallest interior minimum of |w| in slip (NaN when no slip phase has one): how
        far a slip phase is from touching w = 0, where a new stick appears (grazing at 0)."""
        f = self.run.fields
        slipping = np.isin(f["mode"], (Mode.SLIP_FORWARD, Mode.SLIP_BACKWARD))
        dips = -_interior_peaks(-np.abs(f["slip_velocity"]), slipping)
        return float(dips.min()) if dips.size else float("nan")

    @property
    def stick_fraction(self) -> float:
        """The fraction of the period spent in stick (from the exact switch times)."""
        t0, t1 = self.state.t, self.state.t + self.period
        times = [t0] + [t for t, _, _ in self.run.events] + [t1]
        modes = [self.state.mode] + [Mode(b) for _, _, b in self.run.events]
        stuck = sum(b - a for a, b, m in zip(times[:-1], times[1:], modes, strict=True)
                    if m is Mode.STICK)
        return stuck / self.period

    def report(self) -> dict[str, object]:
        """The report: period, sticks, stick fraction, min/max of ω1, ω2, p and θ_s over the
        rows of one period, the mean frictional power (1/T) ∫ λ w dτ (trapezoidal over the
        rows), the multipliers as [re, im] and the stability."""
        f, t = self.run.fields, self.run.time
        out: dict[str, object] = {
            "period": self.period,
            "sticks_per_period": self.sticks_per_period,
            "n_stick": self.sticks_per_period,
            "stick_fraction": self.stick_fraction,
        }
        for key, name in (("omega1", "omega1"), ("omega2", "omega2"), ("p", "pressure"),
                          ("theta_s", "theta_surface")):
            out[f"{key}_min"] = float(np.min(f[name]))
            out[f"{key}_max"] = float(np.max(f[name]))
        power = f["friction_force"] * f["slip_velocity"]
        out["mean_frictional_power"] = float(np.trapezoid(power, t) / self.period)
        out["multipliers"] = [[float(m.real), float(m.imag)] for m in self.multipliers]
        out["stable"] = self.stable
        return out


def _interior_peaks(values: np.ndarray, inside: np.ndarray) -> np.ndarray:
    """The local maxima of ``values`` at rows where ``inside`` holds for the row and both
    its neighbours (so that a phase's end, where the bound is met by the switch, is not
    one)."""
    k = np.arange(1, values.size - 1)
    ok = (inside[k - 1] & inside[k] & inside[k + 1] & (values[k] > values[k - 1])
          & (values[k] >= values[k + 1]))
    return values[k[ok]]


def _join(runs: Sequence[RunResult]) -> RunResult:
    """One RunResult of consecutive runs (each starts where the previous one ended)."""
    first = runs[0]
    fields = {}
    for name in FIELDS:
        parts = [runs[0].fields[name]] + [r.fields[name][1:] for r in runs[1:]]
        fields[name] = np.concatenate(parts, axis=0)
    time = np.concatenate([runs[0].time] + [r.time[1:] for r in runs[1:]])
    counters = {k: sum(int(r.counters.get(k, 0)) for r in runs) for k in first.counters}
    return RunResult(first.method, time, fields, [e for r in runs for e in r.events], "completed",
                     counters, sum(r.wall_time for r in runs), dict(first.info), runs[-1].final)


def jacobian(params: Parameters, section: Section, x: np.ndarray, px: np.ndarray,
              template: HybridState, returns: int) -> np.ndarray:
    """DP at x by forward differences of step FD_STEP · max(1, |x|∞)."""
    h = FD_STEP * max(1.0, float(np.max(np.abs(x))))
    J = np.empty((x.size, x.size))
    for j in range(x.size):
        xj = x.copy()
        xj[j] += h
        end = return_map(params, section.state(xj, template), section.until, returns)[-1].final
        J[:, j] = (section.coords(end) - px) / h
    return J


def find_orbit(params: Parameters, section: str | Hyperplane = STOP_AT_STICK,
               guess: HybridState | None = None, returns: int | None = None,
               t_settle: float = SETTLE_TIME) -> PeriodicOrbit:
    """The periodic orbit of the autonomous system (k_z = 0, forcing saturated) through
    Σ = ``section`` near ``guess`` (default: :func:`settle` from rest over ``t_settle``),
    by Newton on P^k(x) − x = 0 with k = ``returns`` crossings per period (default: found
    from the runs after the guess).

    Raises ParameterError for k_z ≠ 0 or a bad section, OrbitError when Newton does not
    converge in :data:`MAX_NEWTON` iterations or Σ is not reached.
    """
    pr = autonomous_parameters(params)
    sec = Section(pr, section)
    if guess is None:
        guess = settle(params, t_settle, section)
    template = sec.state(sec.coords(guess), guess)
    if returns is None:
        returns = _returns_of(pr, sec, template)
    x = sec.coords(template)
    residuals: list[float] = []
    for _ in range(MAX_NEWTON):
        runs = return_map(pr, sec.state(x, template), section, returns)
        px = sec.coords(runs[-1].final)
        r = px - x
        residuals.append(float(np.max(np.abs(r))))
        J = jacobian(pr, sec, x, px, template, returns)
        if residuals[-1] <= NEWTON_TOL * max(1.0, float(np.max(np.abs(x)))):
            break
        x = x - np.linalg.solve(J - np.eye(x.size), r)
    else:
        raise OrbitError(f"Newton did not converge in {MAX_NEWTON} iterations (last "
                         f"|P(x) - x| = {residuals[-1]:.3g}): no isolated periodic orbit "
                         f"with {returns} crossing(s) of the section near the guess")
    return make_orbit(pr, sec, x, template, returns, runs, J, residuals)


def make_orbit(pr: Parameters, section: Section, x: np.ndarray, template: HybridState,
               returns: int, runs: Sequence[RunResult], J: np.ndarray,
               residuals: list[float]) -> PeriodicOrbit:
    """The :class:`PeriodicOrbit` of a converged section point x, its period's ``runs`` and
    DP = ``J`` (multipliers sorted by decreasing |μ|)."""
    mu = np.linalg.eigvals(J)
    mu = mu[np.argsort(-np.abs(mu), kind="stable")]
    crossings = np.array([T_AUTONOMOUS] + [r.final.t for r in runs])
    return PeriodicOrbit(pr, section.until, section.state(x, template), returns,
                         float(runs[-1].final.t - T_AUTONOMOUS), _join(runs), J, mu, residuals,
                         tuple(float(d) for d in np.diff(crossings)))
