"""The brute-force bifurcation diagram: long runs of the autonomous system over a range of one
parameter, swept up and down, with the section points after the transient, as a Dataset.

The system is that of :mod:`shaftpad.analysis.orbits.orbits` (k_z = 0 in (18), forcing (16), (11)
saturated by starting every run at τ = :data:`~shaftpad.analysis.orbits.orbits.T_AUTONOMOUS`; a
time shift maps the autonomous runs onto each other). For each value of the parameter, in
order, a run continues from the last section crossing of the previous value's run (the
first from rest at τ = 0 with the forcing's ramp, over an extra ``t_transient``):
``t_transient`` is dropped, then the crossings of the section Σ (the stick onset, or a
:class:`~shaftpad.model.run.Hyperplane`) over ``t_record`` are recorded: φ2, ω2 and the
return time since the previous crossing. A stable stick–slip cycle with k crossings per
period gives k distinct points per value, a stable sliding state none. The two chains, up
and down, are independent and run on the sweep executors; where the two disagree there is
hysteresis (two coexisting attractors). The stability module's verdict on the stationary
states at each value is recorded alongside. With ``lyapunov``, the largest Lyapunov exponent
(:mod:`shaftpad.analysis.orbits.lyapunov`) follows each record.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from shaftpad.analysis.orbits.lyapunov import MAX_INTERVAL, lyapunov_exponent
from shaftpad.analysis.orbits.orbits import T_AUTONOMOUS, autonomous_parameters
from shaftpad.analysis.stability.rootfinding import ContourError
from shaftpad.analysis.stability.stability import analyse
from shaftpad.analysis.studies.sweep.executors import connect, run_dask, run_pool, run_serial
from shaftpad.model.errors import SimulationError
from shaftpad.model.hybrid import HybridModel
from shaftpad.model.parameters import ParameterError, Parameters
from shaftpad.model.run import STOP_AT_STICK, HybridState, Hyperplane
from shaftpad.schema import CONTINUATION_PARAMETERS
from shaftpad.simulation import integrate

__all__ = ["BIFURCATION_PARAMETERS", "DIRECTIONS", "MAX_WORK", "Diagram",
           "diagram_work", "run_chain", "section_points", "sweep_diagram"]

#: the parameters a diagram may sweep (those a branch may follow)
BIFURCATION_PARAMETERS = CONTINUATION_PARAMETERS
#: the two chains: values in increasing and in decreasing order
DIRECTIONS = ("up", "down")
#: default transient dropped (|μ| = 0.5 per period 6.4 decays below 1e-9 in 200) and record
T_TRANSIENT, T_RECORD = 200.0, 100.0
#: τ of the Lyapunov run after each record (its first LYAPUNOV_ALIGN not counted)
T_LYAPUNOV, LYAPUNOV_ALIGN = 160.0, 80.0
#: the most section points kept per value
MAX_POINTS = 64
#: the most integrated τ of one diagram (both chains, the Lyapunov runs twice): the README's
#: m0 diagram took 3 ms per τ at 8 cells on one core here, so about two hours
MAX_WORK = 2.5e6


@dataclasses.dataclass(frozen=True)
class Diagram:
    """The chains' records: arrays on (direction, value[, point]) in increasing value."""

    params: Parameters
    name: str
    values: np.ndarray
    phi2: np.ndarray
    omega2: np.ndarray
    return_time: np.ndarray
    omega2_end: np.ndarray
    lyapunov: np.ndarray
    lyapunov_error: np.ndarray
    stationary_stable: np.ndarray
    t_transient: float
    t_record: float

    @property
    def directions(self) -> tuple[str, ...]:
        """The names of the chains, in the order of the first axis."""
        return DIRECTIONS


def diagram_work(n_values: int, t_transient: float = T_TRANSIENT, t_record: float = T_RECORD,
                 lyapunov: bool = False) -> float:
    """The integrated τ of a diagram: two chains × (the run from rest, and per value the
    transient, the record and twice the Lyapunov run when asked for)."""
    per_value = t_transient + t_record + (2.0 * T_LYAPUNOV if lyapunov else 0.0)
    return 2.0 * (n_values * per_value + t_transient)


def check_work(work: float, limit: float = MAX_WORK) -> float:
    """``work`` if within ``limit``; else ParameterError with the estimate and how to lower it."""
    if not work <= limit:
        raise ParameterError(f"bifurcation diagram: estimated {work:.3g} integrated tau "
                             f"(2 sweeps x values x run length), over the limit {limit:.3g}; "
                             "use fewer values or shorter runs")
    return work


def section_points(params: Parameters, state: HybridState, t_record: float,
                   section: str | Hyperplane = STOP_AT_STICK, max_points: int = MAX_POINTS
                   ) -> tuple[list[HybridState], list[float], HybridState]:
    """The crossings of Σ in (state.t, state.t + t_record] after the first (up to
    ``max_points``), their return times, and the state to continue from: the last crossing,
    or the end of the record if there was none (the next value's run then starts at the
    same phase of a cycle whatever t_record, so its basin does not depend on it)."""
    t_stop = state.t + t_record
    crossings: list[HybridState] = []
    s = state
    while s.t < t_stop and len(crossings) <= max_points:
        run = integrate(params, s, t_stop, until=section)
        s = run.final
        if run.info.get("stop") not in ("stick", "section"):
            break
        crossings.append(s)
    times = [b.t - a.t for a, b in zip(crossings[:-1], crossings[1:], strict=True)]
    return crossings[1:], times, (crossings[-1] if crossings else s)


def _shifted(s: HybridState) -> HybridState:
    """``s`` at τ = T_AUTONOMOUS (the autonomous flow commutes with time shifts)."""
    return dataclasses.replace(s, t=T_AUTONOMOUS)


def stationary_stability(params: Parameters, name: str, values: np.ndarray) -> np.ndarray:
    """Per value: 1 if the stability module finds a stable stationary state (sliding, or the
    stick state of case 3), 0 if every one is unstable or there is none, −1 if undetermined
    (a root of (26) on the contour)."""
    flags = np.empty(values.size, dtype=np.int8)
    for k, value in enumerate(values):
        try:
            report = analyse(params.replace(k_z=0.0, **{name: float(value)}))
        except (ContourError, ParameterError):
            flags[k] = -1
            continue
        flags[k] = int(any(s.stable for s in report.states))
    return flags


def run_chain(task: Mapping[str, Any]) -> dict[str, Any]:
    """One chain (picklable for the executors): ``task`` holds ``params``, ``name``, the
    ``values`` in the chain's order, ``section``, ``t_transient``, ``t_record``,
    ``max_points`` and ``lyapunov``; returns the arrays of :class:`Diagram` for this chain."""
    base, name, values = task["params"], task["name"], task["values"]
    n, m = len(values), task["max_points"]
    out = {key: np.full((n, m), np.nan) for key in ("phi2", "omega2", "return_time")}
    out.update({key: np.full(n, np.nan) for key in ("omega2_end", "lyapunov", "lyapunov_error")})
    state: HybridState | None = None
    for k, value in enumerate(values):
        pr = autonomous_parameters(base.replace(**{name: float(value)}))
        # every run starts at T_AUTONOMOUS; the last renormalisation may pass T_LYAPUNOV
        t_end = (T_AUTONOMOUS + task["t_transient"] + task["t_record"] + T_LYAPUNOV
                 + 2 * MAX_INTERVAL)
        pr = pr.replace(t_end=max(pr.t_end, t_end),
                        output_step=max(task["t_record"], T_LYAPUNOV))
        if state is None:  # from rest with the forcing's ramp, as every run from rest
            state = integrate(pr, HybridModel(pr).rest_state(), task["t_transient"]).final
        state = _shifted(state)
        state = integrate(pr, state, state.t + task["t_transient"]).final
        points, times, state = section_points(pr, state, task["t_record"], task["section"], m)
        out["phi2"][k, :len(points)] = [s.phi2 for s in points]
        out["omega2"][k, :len(points)] = [s.omega2 for s in points]
        out["return_time"][k, :len(times)] = times
        out["omega2_end"][k] = state.omega2  # at the last crossing, or sliding at the end
        if task["lyapunov"]:
            est = lyapunov_exponent(pr, _shifted(state), T_LYAPUNOV, LYAPUNOV_ALIGN,
                                    task["section"])
            out["lyapunov"][k], out["lyapunov_error"][k] = est.exponent, est.error
            state = est.final
    return out


def sweep_diagram(params: Parameters, name: str, values: Sequence[float],
                  section: str | Hyperplane = STOP_AT_STICK, t_transient: float = T_TRANSIENT,
                  t_record: float = T_RECORD, max_points: int = MAX_POINTS,
                  lyapunov: bool = False, workers: int = 1, scheduler: Any = None,
                  max_work: float = MAX_WORK) -> Diagram:
    """The brute-force diagram of ``name`` over ``values`` (see the module docstring): the
    up and down chains on a process pool of ``workers`` (serially for 1) or on the dask
    cluster ``scheduler``. ParameterError for a parameter not in
    :data:`BIFURCATION_PARAMETERS`, a value out of its range, k_z ≠ 0, or work over
    ``max_work`` (estimated by :func:`diagram_work` before any run)."""
    if name not in BIFURCATION_PARAMETERS:
        raise ParameterError(f"parameter {name!r} is not allowed: a bifurcation diagram sweeps "
                             f"one of {BIFURCATION_PARAMETERS}")
    grid = np.unique(np.asarray(values, dtype=float))
    if grid.size < 1:
        raise ParameterError("a bifurcation diagram needs at least one value")
    if not (t_transient > 0.0 and t_record > 0.0 and 1 <= max_points <= 10_000):
        raise ParameterError(f"--transient = {t_transient!r}, --record = {t_record!r}, "
                             f"max_points = {max_points!r}: need --transient > 0, "
                             "--record > 0 and max_points in [1, 10000]")
    for v in grid:
        Parameters.check_value(name, float(v), source="--param")
    autonomous_parameters(params)  # refuse wear before any run
    check_work(diagram_work(grid.size, t_transient, t_record, lyapunov), max_work)
    common = dict(params=params, name=name, section=section, t_transient=t_transient,
                  t_record=t_record, max_points=max_points, lyapunov=lyapunov)
    tasks = [((0,), {**common, "values": grid}), ((1,), {**common, "values": grid[::-1]})]
    if scheduler is not None:
        outcomes = run_dask(tasks, run_chain, connect(scheduler))
    elif workers > 1:
        outcomes = run_pool(tasks, run_chain, min(workers, len(tasks)))
    else:
        outcomes = run_serial(tasks, run_chain)
    chains: dict[int, dict[str, Any]] = {}
    for (index,), outcome in outcomes:
        if isinstance(outcome, BaseException):
            raise SimulationError(f"the {DIRECTIONS[index]} sweep of {name} failed: "
                                  f"{outcome}") from outcome
        chains[index] = outcome
    down = {key: value[::-1] for key, value in chains[1].items()}  # back to increasing order
    arrays = {key: np.stack([chains[0][key], down[key]]) for key in chains[0]}
    return Diagram(params, name, grid, t_transient=t_transient, t_record=t_record,
                   stationary_stable=stationary_stability(params, name, grid), **arrays)
