"""The largest Lyapunov exponent of the hybrid flow along a run, by two nearby trajectories
with renormalisation at every return to the Poincaré section, and its error.

The flow is that of the autonomous system of :mod:`shaftpad.analysis.orbits.orbits` (k_z = 0 in
(18), forcing (16), (11) saturated). Its state is z = (φ2, ω2, w, θ_1 … θ_N) of (9)–(16); φ1
and u_z are left out, since neither enters the right-hand sides, so each only adds a neutral
direction. A reference trajectory runs to its next crossing of Σ (at most
:data:`MAX_INTERVAL` later); a second one, started at distance δ = :data:`DELTA` · max(1,
|z|), runs to the same time; the log of the distance ratio g_k = ln(d_k / δ) is summed and the
second trajectory is put back at distance δ along the same direction. The exponent is
Σ g_k / (t_N − t_K) over the returns after the first ``t_align`` of the run (the perturbation
needs them to turn into the leading direction).

Renormalising at the returns makes a periodic orbit give exactly 0 in the linear limit: the
perturbation then points along the flow, whose size at the same section point is the same at
every return. A stable stationary (sliding) state never returns and gives its leading
eigenvalue's real part.

The stated error is the larger of the spread (max − min) of the running estimate over the
last half of the returns, and the difference of the estimates from the first and the second
half of them: the first catches fluctuations, the second a bias that decays like 1/t.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from shaftpad.model.modes import Mode
from shaftpad.model.parameters import ParameterError, Parameters
from shaftpad.model.run import STOP_AT_STICK, HybridState, Hyperplane
from shaftpad.simulation import integrate

__all__ = ["DELTA", "MAX_INTERVAL", "LyapunovEstimate", "lyapunov_exponent", "state_vector"]

#: distance of the second trajectory, relative to max(1, |z|): 1e5 × the runs' rtol (IDA's
#: error and the located switch times then move each g_k by about 1e-4), small enough that
#: the nonlinear terms, O(δ), stay as small
DELTA = 1e-5
#: the longest time between two renormalisations (a run that does not return, e.g. sliding):
#: above the periods of the cycles, short enough that e^(0.5 MAX_INTERVAL) δ stays small
MAX_INTERVAL = 25.0
#: the seed of the initial direction (an estimate must be reproducible)
SEED = 20240614


@dataclass(frozen=True)
class LyapunovEstimate:
    """The exponent, its error, the running estimate at the renormalisation times after the
    alignment, and the reference trajectory's end state."""

    exponent: float
    error: float
    times: np.ndarray
    running: np.ndarray
    final: HybridState


def state_vector(s: HybridState) -> np.ndarray:
    """z = (φ2, ω2, w, θ) of a full state."""
    return np.concatenate(([s.phi2, s.omega2, s.w], s.theta))


def _with_vector(s: HybridState, z: np.ndarray) -> HybridState:
    """``s`` moved to z; a stuck state keeps w = 0 (its mode's constraint)."""
    w = 0.0 if s.mode is Mode.STICK else float(z[2])
    return dataclasses.replace(s, phi2=float(z[0]), omega2=float(z[1]), w=w,
                               theta=np.array(z[3:]))


def _estimate(g: np.ndarray, t: np.ndarray, t0: float) -> tuple[float, float, np.ndarray]:
    """The exponent, the error (module docstring) and the running estimate."""
    running = np.cumsum(g) / (t - t0)
    half = g.size // 2
    spread = float(np.ptp(running[half:])) if g.size - half > 1 else np.inf
    t_mid = t[half - 1] if half > 0 else t0
    first = float(np.sum(g[:half]) / (t_mid - t0)) if half > 0 else np.inf
    second = float(np.sum(g[half:]) / (t[-1] - t_mid))
    return float(running[-1]), max(spread, abs(first - second)), running


def lyapunov_exponent(params: Parameters, state: HybridState, duration: float,
                      t_align: float = 80.0, section: str | Hyperplane = STOP_AT_STICK
                      ) -> LyapunovEstimate:
    """The largest Lyapunov exponent along the run of ``params`` from ``state`` over
    ``duration``, renormalised at every crossing of ``section`` (see the module docstring):
    the first ``t_align`` is not counted, and the run ends at the first renormalisation
    after ``duration``. ``params`` are used as given: pass
    :func:`~shaftpad.analysis.orbits.orbits.autonomous_parameters` for the autonomous flow."""
    if not duration > t_align >= 0.0:
        raise ParameterError(f"Lyapunov duration = {duration!r} is out of range: must exceed "
                             f"the alignment time {t_align!r}")
    ref = state
    z = state_vector(ref)
    delta = DELTA * max(1.0, float(np.max(np.abs(z))))
    direction = np.random.default_rng(SEED).standard_normal(z.size)
    if ref.mode is Mode.STICK:
        direction[2] = 0.0
    other = _with_vector(ref, z + delta * direction / np.linalg.norm(direction))
    t_stop, t_kept = state.t + duration, state.t + t_align
    g, times, t0 = [], [], state.t
    while ref.t < t_stop:
        if ref.t <= t_kept:
            t0 = ref.t  # the counted time starts at the last renormalisation before t_kept
        # never cut at t_stop: a renormalisation off the section would bias the last g_k
        ref = integrate(params, ref, ref.t + MAX_INTERVAL, until=section).final
        other = integrate(params, other, ref.t).final
        diff = state_vector(other) - state_vector(ref)
        d = float(np.linalg.norm(diff))
        if ref.t > t_kept:
            g.append(np.log(d / delta))
            times.append(ref.t)
        other = _with_vector(other, state_vector(ref) + (delta / d) * diff)
    if len(g) < 2:
        raise ParameterError(f"Lyapunov duration = {duration!r} is too short: fewer than two "
                             f"renormalisations after t_align = {t_align!r}")
    t = np.array(times)
    exponent, error, running = _estimate(np.array(g), t, t0)
    return LyapunovEstimate(exponent, error, t, running, ref)
