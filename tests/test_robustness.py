"""Robustness of both methods, the finite-volume DAE and the Green's-function (kernel)
stepper: one property harness over {fv, kernel}, bounded work, failures keep data.

Property tests (hypothesis) draw parameter sets over physically meaningful ranges and
require that every run of either method either completes with the invariants of
docs/model.md ("Balances that must hold") holding, or stops with one of the documented
bounded-work exceptions (:data:`DOCUMENTED_STOPS`) whose partial result satisfies the same
invariants. A bare :class:`SimulationError` (an IDA failure; the kernel's step size below
MIN_STEP) inside these ranges is a bug and fails the test.

Invariants of both methods, on the result Dataset (full or partial):

* no NaN; τ strictly increasing; p ≥ 0; wear non-decreasing; λ w ≥ 0 (friction dissipates);
* in stick w = 0 and |λ| ≤ F0 p (the regularised law: |w| ≤ ε0 and the band's bound);
* separated p = λ = 0 exactly; no wear in stick or separation;
* contact is one-sided: p = gap in contact, and the gap is not open to contact while
  separated (a missed re-contact shows here);
* the mechanical-energy balance of (15)–(16) over every state the solver returned.

Where a method checks them differently, and why:

* the contact conditions: FV on the output rows (θ there is the solver's state, so the gap
  is Σ V_i θ_i − u_z on the mesh); kernel on every accepted state (θ on the output mesh
  is evaluated from (19), not the state, so the rows' Σ V_i θ_i is not the kernel's gap);
* the heat balance of the mesh, d/dτ Σ V_i θ_i = ω̃ (γ λ w − Bi (θ_s − h_T)): FV only, the
  kernel has no mesh heat content (its θ is the modal sum (19));
* the kernel's horizon is τ_end ∈ [0.5, 8] mapped onto [0.5, 3] (its steps are ~3× the FV
  steps' cost), and the regularised law (23) runs on the kernel in the long profile only:
  it is stiff for the kernel's trapezoidal mechanics inside |w| < ε0 (40 derandomised
  examples took 57 s, against 13 s for 200 with (22)).

Profiles
--------
* ``quick`` (default): 20 derandomised examples per method plus the pinned regressions and
  :data:`SWITCH_EXAMPLES`. Measured by a branch-coverage run, they take every branch of
  :meth:`HybridModel.transition` and its contact entry that a run was found to reach:
  slip → stick, stick → slip both ways, separation, re-contact in slip (and, FV only, with
  the regularised law), a round-off contact root. No run was found to reach a tangential
  touch or a contact entered through the stick test; the unit tests of the table
  (tests/test_hybrid_model.py) take those. The 200 examples of ``ci`` took only
  slip → stick, stick → slip and separation.
* ``ci`` (slow, many examples): 200 derandomised examples per method, the former default;
  ``pytest -m slow tests/test_robustness.py -k ci``.
* ``long`` (slow, many examples): 2,000 random examples per method, and 100 regularised
  ones on the kernel.

``HYPOTHESIS_PROFILE=ci`` (or ``long``) runs the default test with that profile. Set
``SHAFTPAD_ROBUSTNESS_TALLY=path.jsonl`` to append the outcome counts (completed, or which
exception) of each property run to a JSON file; they are printed too (``pytest -s``).
"""

from __future__ import annotations

import json
import math
import os
from collections import Counter
from collections.abc import Callable

import numpy as np
import pytest
import xarray as xr
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import shaftpad
from shaftpad import (
    ChatteringError,
    Parameters,
    SimulationError,
    ThermalRunawayError,
    TooManyEventsError,
    TooManyStepsError,
)
from shaftpad.cli import main as cli_main
from shaftpad.fv.dae import OMEGA2, PHI2, Layout, ShaftPadDAE, W
from shaftpad.fv.driver import FVIntegrator, integrate_fv
from shaftpad.fv.mesh import RadialMesh
from shaftpad.io.dataset import result_dataset
from shaftpad.kernel.stepper import KernelState, KernelStepper
from shaftpad.model.forcing import h_M, h_T
from shaftpad.model.hybrid import HybridModel
from shaftpad.model.modes import Mode
from shaftpad.model.run import CHATTER_COUNT, RUNAWAY_PRESSURE, RunResult

METHODS = ("fv", "kernel")

# --- hypothesis profiles ----------------------------------------------------------------

_COMMON = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow], print_blob=True)
PROFILES = {
    "quick": settings(max_examples=20, derandomize=True, database=None, **_COMMON),
    "ci": settings(max_examples=200, derandomize=True, database=None, **_COMMON),
    "long": settings(max_examples=2000, derandomize=False, **_COMMON),
}
PROFILE = os.environ.get("HYPOTHESIS_PROFILE", "quick")
if PROFILE not in PROFILES:  # pragma: no cover - a typo in the environment
    raise ValueError(f"HYPOTHESIS_PROFILE = {PROFILE!r}: must be one of {sorted(PROFILES)}")

#: the exceptions a run may stop with inside the property ranges (bounded work, runaway)
DOCUMENTED_STOPS = (TooManyEventsError, TooManyStepsError, ChatteringError,
                    ThermalRunawayError)

#: examples of the regularised law (23) on the kernel, long profile only (see above)
REGULARIZED_EXAMPLES = 100
#: the kernel's longest horizon
KERNEL_T_END_MAX = 3.0


def log_uniform(lo: float, hi: float) -> st.SearchStrategy[float]:
    """Floats spread evenly in log10 over [lo, hi] (the groups span decades)."""
    return st.floats(math.log10(lo), math.log10(hi)).map(lambda x: float(10.0**x))


#: physically meaningful ranges; short horizons and few cells keep an example near 0.05 s
parameter_sets = st.builds(
    Parameters,
    epsilon=log_uniform(0.1, 10.0),
    a_M=log_uniform(0.1, 10.0),
    Bi=log_uniform(0.01, 100.0),
    gamma=st.floats(0.0, 50.0),
    h=st.floats(0.0, 0.9),
    omega_tilde=log_uniform(0.01, 1.0),
    m0=st.floats(0.0, 2.0),
    k_z=st.floats(0.0, 1.0),
    omega1_0=st.floats(-5.0, 5.0),
    friction=st.sampled_from(["hybrid", "regularized"]),
    t_end=st.floats(0.5, 8.0),
    n_cells=st.integers(8, 12),
    output_step=st.just(0.005),
    max_events=st.just(2000),
)


def kernel_sized(params: Parameters, friction: str = "hybrid") -> Parameters:
    """An example on the kernel's budget: τ_end ∈ [0.5, 8] mapped linearly onto
    [0.5, KERNEL_T_END_MAX], the given friction law."""
    t_end = 0.5 + (params.t_end - 0.5) * (KERNEL_T_END_MAX - 0.5) / 7.5
    return params.replace(t_end=t_end, friction=friction)


def strategy(method: str, friction: str | None = None) -> st.SearchStrategy[Parameters]:
    """The parameter sets of ``method``: FV as drawn, the kernel's :func:`kernel_sized`
    with the hybrid law (or ``friction``)."""
    if method == "fv":
        return parameter_sets
    return parameter_sets.map(lambda params: kernel_sized(params, friction or "hybrid"))


# --- invariants of a result, either method --------------------------------------------------


def tol(x: np.ndarray, pr: Parameters) -> np.ndarray:
    """What the solver leaves unresolved: its error test bounds each component by rtol·|y| +
    atol; a relation between components carries a few such errors, and interpolated
    output rows a few more, hence the factor 10."""
    return 10 * (pr.atol + pr.rtol * np.abs(x))


def check_common_invariants(ds: xr.Dataset, params: Parameters) -> None:
    """The invariants of docs/model.md ("Balances that must hold") on a result Dataset of
    either method."""
    pr = params
    t = ds.tau.values
    assert t.size >= 1
    for name in ds.data_vars:
        assert np.all(np.isfinite(ds[name].values)), f"non-finite values in {name}"
    assert np.all(np.diff(t) > 0), "time not strictly increasing"
    p, lam, w, uz = (ds[k].values for k in ("pressure", "friction_force", "slip_velocity",
                                             "wear"))
    mode = ds.mode.values
    assert np.all(p >= -tol(p, pr)), f"negative pressure {p.min():.3g}"
    assert np.all(np.diff(uz) >= -tol(uz[1:], pr)), "wear decreased"
    # friction only dissipates for the law (22) with F0 = α = β = 0.3: λ w ≥ 0
    # (the error of a product: |w| δλ + |λ| δw)
    assert np.all(lam * w >= -(tol(lam, pr) * np.abs(w) + tol(w, pr) * np.abs(lam))), \
        "friction does work"
    stick = mode == Mode.STICK
    if pr.friction == "hybrid":
        assert np.all(np.abs(w[stick]) <= tol(0 * w[stick], pr)), "w not 0 in stick"
        bound = pr.F0 * p[stick]
    else:  # inside the band |w| < ε0, |F| ≤ F0 + |α| ε0 + β ε0³ (eq. (23))
        bound = (pr.F0 + abs(pr.alpha) * pr.eps0 + pr.beta * pr.eps0**3) * p[stick]
        assert np.all(np.abs(w[stick]) <= pr.eps0 + tol(w[stick], pr)), "stick outside band"
    assert np.all(np.abs(lam[stick]) <= bound + tol(lam[stick], pr)), "|λ| > F0 p in stick"
    sep = mode == Mode.SEPARATED
    assert np.all(lam[sep] == 0.0) and np.all(p[sep] == 0.0), "contact force while separated"
    # no wear in stick or separation (the mode of a row holds until the next row)
    du = np.diff(uz)
    dt = np.diff(t)
    still = (mode[:-1] == Mode.STICK) | (mode[:-1] == Mode.SEPARATED)
    allowed = np.full(du.shape, pr.atol)
    if pr.friction == "regularized":  # u̇_z = k_z |w| p ≤ k_z ε0 p inside the band
        allowed += pr.k_z * pr.eps0 * np.maximum(p[:-1], p[1:]) * dt * 1.01
    assert np.all(du[still] <= allowed[still]), "wear in stick or separation"


def check_fv_gap(ds: xr.Dataset, params: Parameters) -> None:
    """FV: contact is one-sided on the output rows, whose θ is the solver's state: in
    contact p = Σ V_i θ_i − u_z (the gap); separated, the gap must not be open to contact
    (else a re-contact was missed)."""
    pr, p, uz = params, ds.pressure.values, ds.wear.values
    sep = ds.mode.values == Mode.SEPARATED
    heat = ds.theta.values @ RadialMesh.graded(pr.n_cells).volumes
    gap = heat - uz
    slack = tol(gap, pr)
    assert np.all(np.abs(p[~sep] - gap[~sep]) <= slack[~sep]), "p differs from the gap"
    assert np.all(gap[sep] <= tol(heat[sep], pr)), \
        f"separated with the gap closed: {gap[sep].max():.3g}"


def check_invariants(ds: xr.Dataset, params: Parameters, method: str) -> None:
    """Every invariant a result Dataset of ``method`` can show by itself."""
    check_common_invariants(ds, params)
    if method == "fv":
        check_fv_gap(ds, params)


# --- balances over the solver's own states ------------------------------------------------


def balance_defect(t: np.ndarray, content: np.ndarray, rate: np.ndarray) -> tuple[float, float]:
    """(|Δcontent − ∫rate dτ|, quadrature-error estimate) over the whole run.

    The integral is the composite trapezoid rule (the rates are continuous at the
    switches: w = 0 or p = 0 there); its error is estimated by Richardson's comparison
    with the rule on every other point, |T_h − T_2h| (three times the asymptotic error).
    """
    th = np.trapezoid(rate, t)
    coarse = np.arange(0, t.size, 2) if t.size % 2 else np.append(np.arange(0, t.size, 2),
                                                                   t.size - 1)
    t2h = np.trapezoid(rate[coarse], t[coarse])
    return abs(content[-1] - content[0] - th), abs(th - t2h)


def energy_and_power(t, w, om2, phi2, lam, pr: Parameters) -> tuple[np.ndarray, np.ndarray]:
    """E = φ̇1²/(2a_M) + (φ̇2² + φ2²)/(2ε) and dE/dτ = m0 h_M φ̇1 − λ w − 2h φ̇2²/ε."""
    energy = (w + om2) ** 2 / (2 * pr.a_M) + (om2**2 + phi2**2) / (2 * pr.epsilon)
    power = pr.m0 * h_M(t, pr.delta) * (w + om2) - lam * w - 2 * pr.h * om2**2 / pr.epsilon
    return energy, power


def assert_balance(name: str, t, content, rate, pr: Parameters) -> None:
    """content(τ) − content(0) = ∫ rate dτ within 100·(rtol·scale + atol) + 2·quadrature.

    Tolerance: the error control, rtol relative to the size of what is integrated, with a
    factor 100 for the accumulation over the steps, plus twice the quadrature estimate.
    """
    defect, quad = balance_defect(t, content, rate)
    scale = np.max(np.abs(content)) + np.trapezoid(np.abs(rate), t)
    assert defect <= 100 * (pr.rtol * scale + pr.atol) + 2 * quad, \
        f"{name} balance defect {defect:.3g} (scale {scale:.3g}, quadrature {quad:.3g})"


class FVStates:
    """An observer of the FV driver that keeps every state the solver returned (steps,
    roots, restarts).

    The output grid alone cannot resolve the fastest transients (a pressure spike of a few
    thousandths of τ at a hot start); IDA's own steps do, because they are chosen by its
    error control. The balances are integrated over the union of both.
    """

    def __init__(self, params: Parameters, mesh: RadialMesh) -> None:
        self.params, self.mesh = params, mesh
        self.points: list[tuple[float, np.ndarray]] = []

    def __call__(self, t: np.ndarray, y: np.ndarray) -> None:
        self.points.extend(zip(t.tolist(), np.array(y), strict=True))

    def check(self) -> None:
        """The heat balance of the mesh and the mechanical-energy balance."""
        pr, lay = self.params, Layout(self.mesh.n_cells)
        pts = sorted(self.points, key=lambda item: item[0])
        t = np.array([tp for tp, _ in pts])
        keep = np.append(np.diff(t) > 0, True)  # one state per time (a switch: the later)
        if keep.sum() < 3:
            return
        t, Y = t[keep], np.vstack([y for _, y in pts])[keep]
        lam, w, ts = Y[:, lay.lam], Y[:, W], Y[:, lay.theta_s]
        # d/dτ Σ V_i θ_i = ω̃ (γ λ w − Bi (θ_s − h_T))
        assert_balance("heat", t, Y[:, lay.theta] @ self.mesh.volumes,
                       pr.omega_tilde * (pr.gamma * lam * w - pr.Bi * (ts - h_T(t, pr.delta))),
                       pr)
        assert_balance("energy", t, *energy_and_power(t, w, Y[:, OMEGA2], Y[:, PHI2], lam, pr),
                       pr)


class KernelStates:
    """An observer of the kernel stepper that keeps every accepted and switched state.

    The output rows are a subset of the steps; the balance is integrated over all of them
    (the steps follow the error control, the output grid does not)."""

    def __init__(self, params: Parameters) -> None:
        self.params = params
        self.points: list[tuple[KernelState, Mode]] = []

    def __call__(self, y: KernelState, mode: Mode) -> None:
        self.points.append((y, mode))

    def check(self) -> None:
        """The contact conditions of (17) on every state, and the energy balance."""
        pr = self.params
        for y, mode in self.points:
            slack = 10 * (pr.atol + pr.rtol * abs(y.gap))
            if mode is Mode.SEPARATED:
                assert y.gap <= slack, f"separated with the gap closed at τ = {y.t:.6g}"
            else:
                assert abs(y.p - y.gap) <= slack, f"p differs from the gap at τ = {y.t:.6g}"
        t = np.array([y.t for y, _ in self.points])
        keep = np.append(np.diff(t) > 0, True)  # one state per time (a switch: the later)
        states = [y for (y, _), k in zip(self.points, keep, strict=True) if k]
        if len(states) < 3:
            return
        t, w, om2, phi2, lam = (np.array([getattr(y, n) for y in states])
                                for n in ("t", "w", "omega2", "phi2", "lam"))
        assert_balance("energy", t, *energy_and_power(t, w, om2, phi2, lam, pr), pr)


def observed_run(params: Parameters, method: str, model: HybridModel | None = None
                 ) -> tuple[Callable[[], RunResult], FVStates | KernelStates, np.ndarray]:
    """(the run, its observer, the output radii) of ``method``, the run not started."""
    mesh = RadialMesh.graded(params.n_cells)
    if method == "fv":
        states = FVStates(params, mesh)
        integ = FVIntegrator(params, mesh, model=model, observer=states)
        return lambda: integ.run(integ.model.rest_state(mesh.n_cells)), states, mesh.centres
    kernel_states = KernelStates(params)
    stepper = KernelStepper(params, model=model, observer=kernel_states)
    return lambda: stepper.run(mesh.centres), kernel_states, mesh.centres


def run_checked(params: Parameters, method: str) -> str:
    """Run ``method``; check the invariants on the full or partial result and the balances
    over the solver's states; return the outcome (completed, or the exception's name)."""
    run, states, r = observed_run(params, method)
    try:
        result = run()
        outcome = "completed"
    except DOCUMENTED_STOPS as exc:
        result = exc.partial
        assert result is not None, "a stopped run lost its data"
        assert result.status == f"failed: {exc}"
        outcome = type(exc).__name__
    ds = result_dataset(result, params, r)
    if outcome == "completed":
        assert ds.attrs["status"] == "completed"
        assert float(ds.tau[-1]) == pytest.approx(params.t_end, rel=1e-12)
    check_invariants(ds, params, method)
    states.check()
    return outcome


# --- the property harness ------------------------------------------------------------------

#: examples the long profile found (each was a bug, or a tolerance not propagated right)
REGRESSIONS = {
    # FV: the last step held a switch after τ_end: the run ended at τ = 4.5007
    "root beyond t_end": dict(gamma=6.0, h=0.0, omega_tilde=1.0, m0=0.0, omega1_0=4.0,
                              k_z=0.0, t_end=4.5, n_cells=8, output_step=0.005),
    # a subnormal moment: forward slip from w = 0, w < 0 at once; on FV the root was never
    # found, on the kernel the slip-end root was never armed and the wear ran backwards
    "slip from rest reverses unseen": dict(gamma=0.0, h=0.0, omega_tilde=1.0,
                                           m0=2.2250738585e-313, k_z=1.0, omega1_0=0.0,
                                           t_end=1.0, n_cells=8, output_step=0.005),
    # FV: p ~ 1e-14 while w ~ 20: λ = F p is resolved to atol only, so λ w to atol·|w|
    "lambda error times large w": dict(a_M=3.7664983064419797, Bi=13.188880159285793,
                                       gamma=0.0, h=0.5563305862557062, omega_tilde=1.0,
                                       m0=1.0663332991267203, k_z=0.5759377764936618,
                                       omega1_0=0.0, t_end=7.559297702699922, n_cells=8,
                                       output_step=0.005),
    # kernel: slip from φ̇1(0) ~ −1e-302 ends at τ = 0 with p = λ_st = 0, so stick was
    # entered with its end roots unarmed, and held with |λ| ≫ F0 p
    "slip ends at the start": dict(m0=1.0, k_z=0.0, gamma=0.0, h=0.0,
                                   omega1_0=-1.8499779854961666e-302,
                                   t_end=0.6666666666666666, n_cells=8, output_step=0.005,
                                   max_events=2000),
}
#: the regressions each method was found with (each runs on its method in every profile)
METHOD_REGRESSIONS = {
    "fv": ("root beyond t_end", "slip from rest reverses unseen",
           "lambda error times large w"),
    "kernel": ("slip from rest reverses unseen", "slip ends at the start"),
}

#: short runs that take the branches of the switching table (:meth:`HybridModel.transition`
#: and its contact entry) that no drawn example reached (coverage of 1,264 random FV
#: examples over τ_end ≤ 3 and of the 200 of the ``ci`` profile: slip → stick, stick →
#: forward slip and separation only); name → (methods, parameters)
SWITCH_EXAMPLES: dict[str, tuple[tuple[str, ...], dict]] = {
    # slip → stick at 0.73, stick → backward slip at 5.82
    "braking start": (METHODS, dict(m0=0.0, omega1_0=4.0, k_z=0.01, n_cells=8, t_end=6.0,
                                    output_step=0.005)),
    # slip → stick, then stick → forward slip under the moment m0
    "moment restarts the slip": (METHODS, dict(
        epsilon=0.207968, a_M=0.61749, Bi=8.24584, gamma=39.0399, h=0.549304,
        omega_tilde=0.627229, m0=1.12921, k_z=0.847605, omega1_0=4.04684, t_end=0.86441,
        n_cells=8, output_step=0.005)),
    # a hot start (γ beyond the drawn range): a round-off contact root that keeps the
    # contact, then separation and re-contact in slip, on both methods
    "hot start": (METHODS, dict(gamma=2000.0, omega_tilde=1.0, Bi=0.01, omega1_0=3.0, m0=0.0,
                                a_M=0.1, t_end=0.3, n_cells=10, output_step=0.005)),
    # re-contact with the regularised law: its one contact mode. FV only: on the kernel this
    # run takes about 600 s (the law is stiff for its trapezoidal mechanics, see above)
    "hot start, regularised law": (("fv",), dict(
        gamma=500.0, omega_tilde=1.0, Bi=0.01, omega1_0=5.0, m0=0.0, a_M=0.1, t_end=0.3,
        n_cells=8, output_step=0.005, friction="regularized")),
}


def _property_run(method: str, profile: str, friction: str | None = None) -> Counter:
    tally: Counter = Counter()
    chosen = PROFILES[profile]
    if friction == "regularized":
        chosen = settings(chosen, max_examples=REGULARIZED_EXAMPLES)

    def run(params: Parameters) -> None:
        tally[run_checked(params, method)] += 1

    pinned = {**{name: REGRESSIONS[name] for name in METHOD_REGRESSIONS[method]},
              **{name: values for name, (methods, values) in SWITCH_EXAMPLES.items()
                 if method in methods}}
    for values in reversed(pinned.values()):  # as @example lines, in the order listed
        run = example(params=Parameters(**values))(run)
    chosen(given(params=strategy(method, friction))(run))()
    record_tally({"method": method, "friction": friction or "drawn", "profile": profile,
                  "examples": sum(tally.values()), **tally})
    return tally


def record_tally(report: dict) -> None:
    """Print the outcome counts; append them to $SHAFTPAD_ROBUSTNESS_TALLY if it is set."""
    print(f"\nrobustness tally: {report}")
    path = os.environ.get("SHAFTPAD_ROBUSTNESS_TALLY")
    if path:
        with open(path, "a", encoding="utf-8") as fh:
            fh.write(json.dumps(report) + "\n")


@pytest.mark.parametrize("method", METHODS)
def test_properties_default_profile(method):
    tally = _property_run(method, PROFILE)
    assert sum(tally.values()) >= PROFILES[PROFILE].max_examples


@pytest.mark.slow  # many examples: 200 per method (the kernel's took 116 s on a loaded machine)
@pytest.mark.parametrize("method", METHODS)
def test_properties_ci_profile(method):
    tally = _property_run(method, "ci")
    assert sum(tally.values()) >= PROFILES["ci"].max_examples


@pytest.mark.slow  # many examples: 2,000 per method, about 160 s for FV
@pytest.mark.parametrize("method", METHODS)
def test_properties_long_profile(method):
    tally = _property_run(method, "long")
    assert sum(tally.values()) >= PROFILES["long"].max_examples


@pytest.mark.slow  # many examples of a stiff law for the kernel (see the module docstring)
def test_kernel_properties_regularized_long_profile():
    tally = _property_run("kernel", "long", "regularized")
    assert sum(tally.values()) >= REGULARIZED_EXAMPLES


# --- bounded work, failures, runaway: each provoked on purpose -----------------------------

#: a short braking start (switches at τ = 0.73, 5.82, 8.65, 14.77 in both methods)
BRAKING = dict(m0=0.0, omega1_0=4.0, k_z=0.01, n_cells=10)
#: the step counter of each method's result
STEP_COUNTER = {"fv": "n_steps", "kernel": "kernel_steps"}


def stopped(params: Parameters, kind: type[SimulationError], method: str) -> SimulationError:
    """Run ``params`` with ``method``, which must stop with exactly ``kind``; check the data
    it kept."""
    with pytest.raises(SimulationError) as info:
        shaftpad.simulate(params, method=method)
    exc = info.value
    assert type(exc) is kind, f"{type(exc).__name__}: {exc}"
    ds = exc.dataset
    assert ds is not None and ds.sizes["tau"] >= 2
    assert ds.attrs["status"] == f"failed: {exc}" and ds.attrs["method"] == method
    check_invariants(ds, params, method)
    return exc


@pytest.mark.parametrize("method", METHODS)
def test_max_steps_bounds_the_work(method):
    params = Parameters(**BRAKING, t_end=5.0, max_steps=40)
    exc = stopped(params, TooManyStepsError, method)
    assert exc.dataset.attrs[STEP_COUNTER[method]] == 40
    assert "max_steps = 40" in str(exc)
    # the last state reached is kept, beyond the last output time
    t_last = float(exc.dataset.tau[-1]) / params.output_step
    assert abs(t_last - round(t_last)) > 1e-6, "the last row is an output time"
    # the same run with the default bound completes: the bound, not the run, stopped it
    done = shaftpad.simulate(params.replace(max_steps=Parameters().max_steps), method=method)
    assert done.attrs["status"] == "completed" and done.attrs[STEP_COUNTER[method]] > 40


@pytest.mark.parametrize("method", METHODS)
def test_max_events_keeps_the_breaking_switch(method):
    params = Parameters(**BRAKING, t_end=10.0, max_events=2)
    exc = stopped(params, TooManyEventsError, method)
    ds = exc.dataset
    assert ds.sizes["event"] == 3  # the switch that broke the bound is kept
    assert float(ds.tau[-1]) == pytest.approx(float(ds.event_time[-1]))


@pytest.mark.parametrize("method", METHODS)
def test_dense_switching_rule_is_the_shared_one(method):
    """The dense-switching rule is the one of :class:`shaftpad.model.run.SwitchBook`, given
    by the model: made strict enough (3 short dwells: every switch within τ_end of the
    last), the braking start stops with ChatteringError at its fourth switch, data kept,
    on either method; with the default rule the same run completes."""
    params = Parameters(**BRAKING, t_end=16.0)
    assert shaftpad.simulate(params, method=method).attrs["status"] == "completed"
    run, states, r = observed_run(params, method,
                                  HybridModel(params, chatter_count=3, chatter_dwell=1.0))
    with pytest.raises(ChatteringError) as info:
        run()
    exc = info.value
    assert "dense switching" in str(exc) and exc.partial.status == f"failed: {exc}"
    ds = result_dataset(exc.partial, params, r)
    check_invariants(ds, params, method)
    states.check()
    assert ds.sizes["event"] == 4  # the first switch starts the count


def test_fv_round_off_chattering_stops_the_run():
    """FV only: the dense-switching rule stops a run that chatters on round-off roots.

    No parameter set in (or well beyond) the tested ranges was found to switch 50 times
    within 1e-9·τ_end (a 150 s search): the switching rules do not chatter, and the grazing
    contact that did is now handled by the tangential-touch rule. So the rule is provoked
    here by widening its dwell: the γ = 5000 hot start makes ~270 contact/separation
    switches within τ ≈ 0.01 (round-off roots of p, 2e-5 apart). The kernel completes this
    run even with the widened dwell: its steps do not stop on those round-off roots.
    """
    params = Parameters(gamma=5000.0, omega_tilde=1.0, Bi=0.01, omega1_0=5.0, m0=0.0,
                        a_M=0.1, t_end=2.0, n_cells=10)
    assert integrate_fv(params).status == "completed"  # the control: default rule
    run, states, r = observed_run(params, "fv", HybridModel(params, chatter_dwell=1e-3))
    with pytest.raises(ChatteringError) as info:
        run()
    exc = info.value
    assert exc.partial.status == f"failed: {exc}" and "dense switching" in str(exc)
    check_invariants(result_dataset(exc.partial, params, r), params, "fv")
    assert exc.partial.counters["n_restarts"] >= CHATTER_COUNT  # switches and same-mode restarts


def test_hot_start_keeps_contact():
    """FV regression: γ = 500 at φ̇1(0) = 5 gave p → 0 roots in round-off (p ~ 1e-27) right
    after τ = 0, a spurious separation, and a re-contact never found (the gap was already
    > 0 at the restart): the run ended separated with the gap open by 0.14. The rule of
    :meth:`ShaftPadDAE.separated_gap_rate` keeps the contact."""
    for friction in ("hybrid", "regularized"):
        params = Parameters(gamma=500.0, omega_tilde=1.0, Bi=0.01, omega1_0=5.0, m0=0.0,
                            a_M=0.1, t_end=2.0, n_cells=10, friction=friction)
        assert run_checked(params, "fv") == "completed"
        ds = shaftpad.simulate(params)
        assert float(ds.pressure.max()) > 100.0


#: a heavy shaft and pad (tiny a_M, ε) keep the sliding speed at φ̇1(0) = 5 while the
#: frictional heat γ F(5)·5·p feeds the pressure: exponential growth, the FTI
RUNAWAY = dict(m0=0.0, omega1_0=5.0, a_M=1e-6, epsilon=1e-6, gamma=50.0, omega_tilde=1.0,
               t_end=1.0, n_cells=10)


@pytest.mark.parametrize("method", METHODS)
def test_thermal_runaway_is_reported_as_such(method):
    """Both stop with ThermalRunawayError while sliding at full speed, the pressure growing
    monotonically up to the stop, at a root of the model's runaway slot RUNAWAY_PRESSURE − p:
    FV to IDA's root tolerance, the kernel to EVENT_XTOL = 1e-12 in τ, where p grows by ~3e9
    per unit τ (relative error ~3e-9)."""
    # the kernel's finer output resolves the growth (FV crosses the bound at τ = 0.0041)
    params = Parameters(**RUNAWAY, **({} if method == "fv" else {"output_step": 5e-4}))
    exc = stopped(params, ThermalRunawayError, method)
    ds = exc.dataset
    p = ds.pressure.values
    assert p[-1] == pytest.approx(RUNAWAY_PRESSURE, rel=1e-9 if method == "fv" else 1e-8)
    assert method == "fv" or p.size >= 8
    assert np.all(np.diff(p[1:]) > 0), "the pressure grows monotonically up to the stop"
    assert "thermal runaway" in str(exc)
    assert float(ds.slip_velocity[-1]) > 4.9  # still sliding at full speed


@pytest.mark.parametrize("method", METHODS)
def test_no_runaway_without_thermal_expansion(method):
    """The control: the same heavy bodies with γ = 0 stay bounded: without frictional heat
    θ ≤ max h_T = 2 (maximum principle), so p ≤ ∫₀¹ 2 r dr = 1."""
    ds = shaftpad.simulate(Parameters(**{**RUNAWAY, "gamma": 0.0}), method=method)
    assert ds.attrs["status"] == "completed"
    assert float(ds.pressure.max()) < 1.0 + 1e-6


@pytest.mark.parametrize("method", METHODS)
def test_cli_reports_runaway_exit_1(method, tmp_path, capsys):
    case = tmp_path / "runaway.toml"
    case.write_text("\n".join(f"{k} = {v!r}" for k, v in RUNAWAY.items()) + "\n",
                    encoding="utf-8")
    out = tmp_path / "runaway.nc"
    code = cli_main(["run", str(case), "--method", method, "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 1 and "thermal runaway" in err and len(err.strip().splitlines()) == 1
    with xr.open_dataset(out) as ds:
        assert ds.attrs["status"].startswith("failed: thermal runaway")


# --- a solver failure keeps the data: a failure no valid input gives, injected ---------------

#: the failure injected after τ = 0.3 and the message each method then gives
FAILURE_MESSAGE = {"fv": "IDA failed at τ = 0.3", "kernel": "kernel solver: step size"}


def poison_after(monkeypatch, method: str, t_fail: float = 0.3) -> None:
    """Make the method's work NaN after ``t_fail``: FV's residual (IDA fails), the
    kernel's trial steps (each is rejected until the step size falls below MIN_STEP)."""
    if method == "fv":
        monkeypatch.setenv("SHAFTPAD_BACKEND", "python")  # the poisoned residual is the numpy one
        residual = ShaftPadDAE.residual

        def poisoned_residual(self, t, y, yp, res):
            residual(self, t, y, yp, res)
            if t > t_fail:
                res[:] = np.nan

        monkeypatch.setattr(ShaftPadDAE, "residual", poisoned_residual)
        return
    take_step = KernelStepper.take_step

    def poisoned_step(self, y, s):
        y1 = take_step(self, y, s)
        if y1.t > t_fail:
            y1.p = float("nan")
        return y1

    monkeypatch.setattr(KernelStepper, "take_step", poisoned_step)


@pytest.mark.parametrize("method", METHODS)
def test_forced_failure_keeps_data(method, monkeypatch):
    """A failure after τ = 0.3: a bare SimulationError at τ ≈ 0.3, with every output row
    before it kept (the grid 0, 0.01, …, 0.3)."""
    poison_after(monkeypatch, method)
    params = Parameters(**BRAKING, t_end=2.0)
    exc = stopped(params, SimulationError, method)
    assert FAILURE_MESSAGE[method] in str(exc) and "τ = 0.3" in str(exc)
    ds = exc.dataset
    # FV: the last row is IDA's last good step, within an output step of 0.3; the kernel
    # keeps its last accepted state, 0.3 itself
    assert float(ds.tau[-1]) == pytest.approx(
        0.3, abs=params.output_step if method == "fv" else 1e-9)
    assert ds.sizes["tau"] >= int(0.3 / params.output_step) + (method == "kernel")


@pytest.mark.parametrize("method", METHODS)
def test_cli_writes_partial_result_and_exits_1(method, monkeypatch, tmp_path, capsys):
    poison_after(monkeypatch, method)
    case = tmp_path / "braking.toml"
    case.write_text("m0 = 0.0\nomega1_0 = 4.0\nt_end = 2.0\nn_cells = 10\n", encoding="utf-8")
    out = tmp_path / "partial.nc"
    code = cli_main(["run", str(case), "--method", method, "-o", str(out)])
    captured = capsys.readouterr()
    assert code == 1
    assert f"partial result written to {out}" in captured.out
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and f"failed: {FAILURE_MESSAGE[method]}" in lines[0]
    assert "Traceback" not in captured.err
    with xr.open_dataset(out) as ds:
        assert ds.attrs["status"].startswith(f"failed: {FAILURE_MESSAGE[method]}")
        assert float(ds.tau[-1]) == pytest.approx(0.3, abs=0.01)
        assert np.all(np.isfinite(ds.pressure.values))
