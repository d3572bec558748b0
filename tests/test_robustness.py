"""Robustness of the finite-volume path: property tests, bounded work, failures keep data.

Property tests (hypothesis) draw parameter sets over physically meaningful ranges
and require that every run either completes with the invariants of docs/model.md holding, or
stops with one of the documented bounded-work exceptions (:class:`TooManyEventsError`,
:class:`TooManyStepsError`, :class:`ChatteringError`, :class:`ThermalRunawayError`) whose
partial Dataset satisfies the same invariants. A bare :class:`SimulationError` (an IDA
failure) inside these ranges is a bug and fails the test.

Profiles
--------
* ``ci`` (default): 200 examples (+3 regressions), derandomised (the same examples on
  every run), 10–16 s on one core.
* ``long``: 2,000 random examples (about 160 s), run on purpose:
  ``pytest -m slow tests/test_robustness.py`` (the ``slow`` test always uses ``long``),
  or ``HYPOTHESIS_PROFILE=long pytest tests/test_robustness.py`` (the default test, long).

Set ``SHAFTPAD_ROBUSTNESS_TALLY=path.jsonl`` to append the outcome counts (completed, or
which exception) of each property run to a JSON file; they are printed too (``pytest -s``).
"""

from __future__ import annotations

import json
import math
import os
from collections import Counter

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
from shaftpad.fv.driver import integrate_fv
from shaftpad.fv.mesh import RadialMesh
from shaftpad.io.dataset import result_dataset
from shaftpad.model import run as switching
from shaftpad.model.forcing import h_M, h_T
from shaftpad.model.modes import Mode
from shaftpad.model.run import CHATTER_COUNT, RUNAWAY_PRESSURE

# --- hypothesis profiles ----------------------------------------------------------------

PROFILES = {
    "ci": settings(max_examples=200, deadline=None, derandomize=True, database=None,
                   suppress_health_check=[HealthCheck.too_slow], print_blob=True),
    "long": settings(max_examples=2000, deadline=None, derandomize=False,
                     suppress_health_check=[HealthCheck.too_slow], print_blob=True),
}
PROFILE = os.environ.get("HYPOTHESIS_PROFILE", "ci")
if PROFILE not in PROFILES:  # pragma: no cover - a typo in the environment
    raise ValueError(f"HYPOTHESIS_PROFILE = {PROFILE!r}: must be one of {sorted(PROFILES)}")

#: the exceptions a run may stop with inside the property ranges (bounded work, runaway)
DOCUMENTED_STOPS = (TooManyEventsError, TooManyStepsError, ChatteringError,
                    ThermalRunawayError)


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


# --- invariants -------------------------------------------------------------------------


class StateRecorder:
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


def check_balances(run: StateRecorder) -> None:
    """The heat and mechanical-energy balances of docs/model.md over the recorded solver
    states.

    Tolerance: IDA's error control, rtol relative to the size of what is integrated with a
    factor 100 for the accumulation over the steps, plus twice the quadrature estimate.
    """
    pr, mesh = run.params, run.mesh
    lay = Layout(mesh.n_cells)
    pts = sorted(run.points, key=lambda item: item[0])
    t = np.array([tp for tp, _ in pts])
    keep = np.append(np.diff(t) > 0, True)  # one state per time (a switch: the later)
    t, Y = t[keep], np.vstack([y for _, y in pts])[keep]
    if t.size < 3:
        return
    lam, w, ts = Y[:, lay.lam], Y[:, W], Y[:, lay.theta_s]
    om2, phi2 = Y[:, OMEGA2], Y[:, PHI2]
    # d/dτ Σ V_i θ_i = ω̃ (γ λ w − Bi (θ_s − h_T))
    assert_balance("heat", t, Y[:, lay.theta] @ mesh.volumes,
                   pr.omega_tilde * (pr.gamma * lam * w - pr.Bi * (ts - h_T(t, pr.delta))), pr)
    assert_balance("energy", t, *energy_and_power(t, w, om2, phi2, lam, pr), pr)


def energy_and_power(t, w, om2, phi2, lam, pr: Parameters) -> tuple[np.ndarray, np.ndarray]:
    """E = φ̇1²/(2a_M) + (φ̇2² + φ2²)/(2ε) and dE/dτ = m0 h_M φ̇1 − λ w − 2h φ̇2²/ε."""
    energy = (w + om2) ** 2 / (2 * pr.a_M) + (om2**2 + phi2**2) / (2 * pr.epsilon)
    power = pr.m0 * h_M(t, pr.delta) * (w + om2) - lam * w - 2 * pr.h * om2**2 / pr.epsilon
    return energy, power


def assert_balance(name: str, t, content, rate, pr: Parameters) -> None:
    """content(τ) − content(0) = ∫ rate dτ within 100·(rtol·scale + atol) + 2·quadrature."""
    defect, quad = balance_defect(t, content, rate)
    scale = np.max(np.abs(content)) + np.trapezoid(np.abs(rate), t)
    assert defect <= 100 * (pr.rtol * scale + pr.atol) + 2 * quad, \
        f"{name} balance defect {defect:.3g} (scale {scale:.3g}, quadrature {quad:.3g})"


def check_invariants(ds: xr.Dataset, params: Parameters) -> None:
    """The invariants of docs/model.md on an FV result: the common ones and the FV gap."""
    check_common_invariants(ds, params)
    pr, p, uz = params, ds.pressure.values, ds.wear.values
    sep = ds.mode.values == Mode.SEPARATED
    # contact is one-sided (docs/model.md): p = Σ V_i θ_i − u_z in contact; separated, that gap
    # must not be open to contact (else a re-contact was missed)
    mesh = RadialMesh.graded(pr.n_cells)
    heat = ds.theta.values @ mesh.volumes
    gap = heat - uz
    tol = 10 * (pr.atol + pr.rtol * np.abs(gap))
    assert np.all(np.abs(p[~sep] - gap[~sep]) <= tol[~sep]), "p differs from the gap"
    assert np.all(gap[sep] <= 10 * (pr.atol + pr.rtol * np.abs(heat[sep]))), \
        f"separated with the gap closed: {gap[sep].max():.3g}"


def check_common_invariants(ds: xr.Dataset, params: Parameters) -> None:
    """Assert the invariants of docs/model.md ("Balances that must hold") on a result Dataset
    of either method."""
    pr = params
    t = ds.tau.values
    assert t.size >= 1
    for name in ds.data_vars:
        assert np.all(np.isfinite(ds[name].values)), f"non-finite values in {name}"
    assert np.all(np.diff(t) > 0), "time not strictly increasing"
    p, lam, w, uz = (ds[k].values for k in ("pressure", "friction_force", "slip_velocity",
                                             "wear"))
    mode = ds.mode.values

    def tol(x: np.ndarray) -> np.ndarray:
        """What IDA leaves unresolved: its error test bounds each component by rtol·|y| +
        atol; a relation between components carries a few such errors, and interpolated
        output rows a few more, hence the factor 10."""
        return 10 * (pr.atol + pr.rtol * np.abs(x))

    assert np.all(p >= -tol(p)), f"negative pressure {p.min():.3g}"
    assert np.all(np.diff(uz) >= -tol(uz[1:])), "wear decreased"
    # friction only dissipates for the law (22) with F0 = α = β = 0.3: λ w ≥ 0
    # (the error of a product: |w| δλ + |λ| δw)
    assert np.all(lam * w >= -(tol(lam) * np.abs(w) + tol(w) * np.abs(lam))), \
        "friction does work"
    stick = mode == Mode.STICK
    if pr.friction == "hybrid":
        assert np.all(np.abs(w[stick]) <= tol(0 * w[stick])), "w not 0 in stick"
        bound = pr.F0 * p[stick]
    else:  # inside the band |w| < ε0, |F| ≤ F0 + |α| ε0 + β ε0³ (eq. (23))
        bound = (pr.F0 + abs(pr.alpha) * pr.eps0 + pr.beta * pr.eps0**3) * p[stick]
        assert np.all(np.abs(w[stick]) <= pr.eps0 + tol(w[stick])), "stick outside band"
    assert np.all(np.abs(lam[stick]) <= bound + tol(lam[stick])), "|λ| > F0 p in stick"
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



def run_checked(params: Parameters) -> str:
    """Simulate; check the invariants on the full or partial result; return the outcome."""
    mesh = RadialMesh.graded(params.n_cells)
    run = StateRecorder(params, mesh)
    try:
        traj = integrate_fv(params, mesh, observer=run)
    except DOCUMENTED_STOPS as exc:
        assert exc.partial is not None, "a stopped run lost its data"
        assert exc.partial.status.startswith("failed:")
        check_invariants(result_dataset(exc.partial, params, mesh.centres), params)
        check_balances(run)
        return type(exc).__name__
    ds = result_dataset(traj, params, mesh.centres)
    assert ds.attrs["status"] == "completed"
    assert float(ds.tau[-1]) == pytest.approx(params.t_end, rel=1e-12)
    check_invariants(ds, params)
    check_balances(run)
    return "completed"


#: examples the long profile found (each was a bug, or a tolerance not propagated right)
REGRESSIONS = {
    # the last step held a switch after τ_end: the run ended at τ = 4.5007
    "root beyond t_end": dict(gamma=6.0, h=0.0, omega_tilde=1.0, m0=0.0, omega1_0=4.0,
                              k_z=0.0, t_end=4.5, n_cells=8, output_step=0.005),
    # a subnormal moment: forward slip from w = 0, w < 0 at once, root never found
    "slip from rest reverses unseen": dict(gamma=0.0, h=0.0, omega_tilde=1.0,
                                           m0=2.2250738585e-313, k_z=1.0, omega1_0=0.0,
                                           t_end=1.0, n_cells=8, output_step=0.005),
    # p ~ 1e-14 while w ~ 20: λ = F p is resolved to atol only, so λ w to atol·|w|
    "lambda error times large w": dict(a_M=3.7664983064419797, Bi=13.188880159285793,
                                       gamma=0.0, h=0.5563305862557062, omega_tilde=1.0,
                                       m0=1.0663332991267203, k_z=0.5759377764936618,
                                       omega1_0=0.0, t_end=7.559297702699922, n_cells=8,
                                       output_step=0.005),
}


def _property_run(profile: str) -> Counter:
    tally: Counter = Counter()

    @PROFILES[profile]
    @given(params=parameter_sets)
    @example(params=Parameters(**REGRESSIONS["root beyond t_end"]))
    @example(params=Parameters(**REGRESSIONS["slip from rest reverses unseen"]))
    @example(params=Parameters(**REGRESSIONS["lambda error times large w"]))
    def run(params: Parameters) -> None:
        outcome = run_checked(params)
        tally[outcome] += 1

    run()
    record_tally({"profile": profile, "examples": sum(tally.values()), **tally})
    return tally


def record_tally(report: dict) -> None:
    """Print the outcome counts; append them to $SHAFTPAD_ROBUSTNESS_TALLY if it is set."""
    print(f"\nrobustness tally: {report}")
    path = os.environ.get("SHAFTPAD_ROBUSTNESS_TALLY")
    if path:
        with open(path, "a", encoding="utf-8") as fh:
            fh.write(json.dumps(report) + "\n")


def test_properties_default_profile():
    tally = _property_run(PROFILE)
    assert sum(tally.values()) >= PROFILES[PROFILE].max_examples


@pytest.mark.slow
def test_properties_long_profile():
    tally = _property_run("long")
    assert sum(tally.values()) >= PROFILES["long"].max_examples


# --- bounded work, failures, runaway: each provoked on purpose -----------------------------

#: a short braking start (13 switches in the paper case; 0.05 s here)
BRAKING = dict(m0=0.0, omega1_0=4.0, k_z=0.01, n_cells=10)


def stopped(params: Parameters, kind: type[SimulationError]) -> SimulationError:
    """Run ``params``, which must stop with exactly ``kind``; check the data it kept."""
    with pytest.raises(SimulationError) as info:
        shaftpad.simulate(params)
    exc = info.value
    assert type(exc) is kind, f"{type(exc).__name__}: {exc}"
    ds = exc.dataset
    assert ds is not None and ds.sizes["tau"] >= 2
    assert ds.attrs["status"] == f"failed: {exc}"
    check_invariants(ds, params)
    return exc


def test_max_steps_bounds_the_work():
    params = Parameters(**BRAKING, t_end=5.0, max_steps=40)
    exc = stopped(params, TooManyStepsError)
    assert exc.partial.counters["n_steps"] == 40
    assert "max_steps = 40" in str(exc)
    # the same run with the default bound completes: the bound, not the run, stopped it
    done = integrate_fv(params.replace(max_steps=Parameters().max_steps))
    assert done.status == "completed" and done.counters["n_steps"] > 40


def test_max_events_bounds_the_switches():
    params = Parameters(**BRAKING, t_end=10.0, max_events=2)
    exc = stopped(params, TooManyEventsError)
    ds = exc.dataset
    assert ds.sizes["event"] == 3  # the switch that broke the bound is kept
    assert float(ds.tau[-1]) == pytest.approx(float(ds.event_time[-1]))


def poison_residual(monkeypatch) -> None:
    """Make the FV residual NaN for τ > 0.3, so that IDA fails there."""
    monkeypatch.setenv("SHAFTPAD_BACKEND", "python")  # the poisoned residual is the numpy one
    original = ShaftPadDAE.residual

    def poisoned(self, t, y, yp, res):
        original(self, t, y, yp, res)
        if t > 0.3:
            res[:] = np.nan

    monkeypatch.setattr(ShaftPadDAE, "residual", poisoned)


def test_forced_ida_failure_keeps_data(monkeypatch):
    """A residual that turns NaN at τ > 0.3 makes IDA fail; everything before is kept."""
    poison_residual(monkeypatch)
    params = Parameters(**BRAKING, t_end=2.0)
    exc = stopped(params, SimulationError)
    assert "IDA failed at τ = 0.3" in str(exc)
    ds = exc.dataset
    # every output row up to the failure is there: the grid 0, 0.01, … , 0.3
    assert float(ds.tau[-1]) == pytest.approx(0.3, abs=params.output_step)
    assert ds.sizes["tau"] >= int(0.3 / params.output_step)


def test_cli_writes_partial_result_and_exits_1(monkeypatch, tmp_path, capsys):
    poison_residual(monkeypatch)
    case = tmp_path / "braking.toml"
    case.write_text("m0 = 0.0\nomega1_0 = 4.0\nt_end = 2.0\nn_cells = 10\n", encoding="utf-8")
    out = tmp_path / "partial.nc"
    code = cli_main(["run", str(case), "-o", str(out)])
    captured = capsys.readouterr()
    assert code == 1
    assert f"partial result written to {out}" in captured.out
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and "failed: IDA failed at τ = 0.3" in lines[0]
    assert "Traceback" not in captured.err
    with xr.open_dataset(out) as ds:
        assert ds.attrs["status"].startswith("failed: IDA failed at τ = 0.3")
        assert float(ds.tau[-1]) == pytest.approx(0.3, abs=0.01)
        assert np.all(np.isfinite(ds.pressure.values))


#: a heavy shaft and pad (tiny a_M, ε) keep the sliding speed at φ̇1(0) = 5 while the
#: frictional heat γ F(5)·5·p feeds the pressure: exponential growth, the FTI
RUNAWAY = dict(m0=0.0, omega1_0=5.0, a_M=1e-6, epsilon=1e-6, gamma=50.0, omega_tilde=1.0,
               t_end=1.0, n_cells=10)


def test_thermal_runaway_is_reported_as_such():
    exc = stopped(Parameters(**RUNAWAY), ThermalRunawayError)
    ds = exc.dataset
    p = ds.pressure.values
    # the stop is a root of p − RUNAWAY_PRESSURE, located to IDA's root tolerance
    assert p[-1] == pytest.approx(RUNAWAY_PRESSURE, rel=1e-9)
    assert np.all(np.diff(p[1:]) > 0), "the pressure grows monotonically up to the stop"
    assert "thermal runaway" in str(exc)
    assert float(ds.slip_velocity[-1]) > 4.9  # still sliding at full speed


def test_no_runaway_without_thermal_expansion():
    """The control: the same heavy bodies with γ = 0 stay bounded (p → 1 at most)."""
    ds = shaftpad.simulate(Parameters(**{**RUNAWAY, "gamma": 0.0}))
    assert ds.attrs["status"] == "completed"
    # without frictional heat θ ≤ max h_T = 2 (maximum principle), so p ≤ ∫₀¹ 2 r dr = 1
    assert float(ds.pressure.max()) < 1.0 + 1e-6


def test_cli_reports_runaway_exit_1(tmp_path, capsys):
    case = tmp_path / "runaway.toml"
    case.write_text("\n".join(f"{k} = {v!r}" for k, v in RUNAWAY.items()) + "\n",
                    encoding="utf-8")
    out = tmp_path / "runaway.nc"
    code = cli_main(["run", str(case), "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 1 and "thermal runaway" in err and len(err.strip().splitlines()) == 1
    with xr.open_dataset(out) as ds:
        assert ds.attrs["status"].startswith("failed: thermal runaway")


def test_hot_start_keeps_contact():
    """Regression: γ = 500 at φ̇1(0) = 5 gave p → 0 roots in round-off (p ~ 1e-27) right
    after τ = 0, a spurious separation, and a re-contact never found (the gap was already
    > 0 at the restart): the run ended separated with the gap open by 0.14. The rule of
    :meth:`ShaftPadDAE.separated_gap_rate` keeps the contact."""
    for friction in ("hybrid", "regularized"):
        params = Parameters(gamma=500.0, omega_tilde=1.0, Bi=0.01, omega1_0=5.0, m0=0.0,
                            a_M=0.1, t_end=2.0, n_cells=10, friction=friction)
        assert run_checked(params) == "completed"
        ds = shaftpad.simulate(params)
        assert float(ds.pressure.max()) > 100.0


def test_dense_switching_rule(monkeypatch):
    """The dense-switching rule stops a run with ChatteringError and keeps its data.

    No parameter set in (or well beyond) the tested ranges was found to switch 50 times
    within 1e-9·τ_end (a 150 s search): the switching rules do not
    chatter, and the grazing contact that did is now handled by the tangential-touch rule.
    So the rule is provoked here by widening its dwell: the γ = 5000 hot start makes ~270
    contact/separation switches within τ ≈ 0.01 (round-off roots of p, 2e-5 apart).
    """
    params = Parameters(gamma=5000.0, omega_tilde=1.0, Bi=0.01, omega1_0=5.0, m0=0.0,
                        a_M=0.1, t_end=2.0, n_cells=10)
    assert integrate_fv(params).status == "completed"  # the control: default rule
    monkeypatch.setattr(switching, "CHATTER_DWELL", 1e-3)
    exc = stopped(params, ChatteringError)
    assert exc.partial.counters["n_restarts"] >= CHATTER_COUNT  # switches and same-mode restarts
    assert "dense switching" in str(exc)
