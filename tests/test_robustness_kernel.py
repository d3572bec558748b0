"""Robustness of the Green's-function (kernel) path (17)–(21).

The property tests draw from the FV tests' strategy (:data:`test_robustness.parameter_sets`,
the same ranges), with the horizon mapped onto τ_end ∈ [0.5, 3], once with the hybrid
law (22) and, in the long profile only, with the regularised law (23). The latter is stiff
for the kernel's trapezoidal mechanics inside the band |w| < ε0: 40 derandomised examples
took 57 s (against 13 s for 200 with (22)), beyond the default budget.

Each run must complete with the invariants that apply to the kernel solver, or stop with
one of the documented bounded-work exceptions (:data:`test_robustness.DOCUMENTED_STOPS`)
whose partial Dataset satisfies them too. A bare :class:`SimulationError` (the step size
fell below MIN_STEP) fails the test. Invariants (docs/model.md, "Balances that must hold"):

* no NaN; time strictly increasing; p ≥ 0; wear non-decreasing; λ w ≥ 0;
* in stick w = 0 and |λ| ≤ F0 p; separated p = λ = 0 exactly, and the gap ∫θ r dr − u_z
  of (17) is not open to contact (a missed re-contact shows here); in contact p = gap;
* no wear in stick or separation;
* the mechanical-energy balance of (15)–(16) over every accepted step.

The FV heat balance on the mesh and p = Σ V_i θ_i − u_z do not apply: θ on the output mesh
is evaluated from (19), it is not the solver's state.

Profiles: ``ci`` (default) 200 hybrid examples + 2 pinned regressions, derandomised (the
same examples on every run), about 15 s; ``long`` (``pytest -m slow
tests/test_robustness_kernel.py``) 2,000 hybrid and 100 regularised random examples.
``HYPOTHESIS_PROFILE`` and ``SHAFTPAD_ROBUSTNESS_TALLY`` work as in :mod:`test_robustness`.
"""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
import xarray as xr
from hypothesis import example, given, settings

import shaftpad
from shaftpad import (
    Parameters,
    SimulationError,
    ThermalRunawayError,
    TooManyEventsError,
    TooManyStepsError,
)
from shaftpad.cli import main as cli_main
from shaftpad.fv.mesh import RadialMesh
from shaftpad.io.dataset import result_dataset
from shaftpad.kernel.stepper import KernelState, KernelStepper
from shaftpad.model.modes import Mode
from shaftpad.model.run import RUNAWAY_PRESSURE
from test_robustness import (
    BRAKING,
    DOCUMENTED_STOPS,
    PROFILE,
    PROFILES,
    RUNAWAY,
    assert_balance,
    check_common_invariants,
    energy_and_power,
    parameter_sets,
    record_tally,
)

T_END_MAX = 3.0


#: examples of the regularised law (23) in the long profile (it is slower, see the docstring)
REGULARIZED_EXAMPLES = 100


def kernel_sized(params: Parameters, friction: str) -> Parameters:
    """The FV example on the kernel's budget: τ_end ∈ [0.5, 8] mapped linearly onto
    [0.5, 3], the given friction law."""
    t_end = 0.5 + (params.t_end - 0.5) * (T_END_MAX - 0.5) / 7.5
    return params.replace(t_end=t_end, friction=friction)


def kernel_parameter_sets(friction: str = "hybrid"):
    return parameter_sets.map(lambda params: kernel_sized(params, friction))


# --- a run that keeps every accepted state -------------------------------------------------


class KernelRecorder:
    """An observer of the kernel stepper that keeps every accepted and switched state.

    The output rows are a subset of the steps; the energy balance is integrated over all
    of them (the steps follow the error control, the output grid does not)."""

    def __init__(self, params: Parameters) -> None:
        self.params = params
        self.points: list[tuple[KernelState, Mode]] = []

    def __call__(self, y: KernelState, mode: Mode) -> None:
        self.points.append((y, mode))


def check_state_invariants(run: KernelRecorder) -> None:
    """The contact conditions on the solver's own states: p = gap in contact (17); gap ≤ 0
    when separated, else a re-contact was missed. Tolerance as in :func:`tol`."""
    pr = run.params
    for y, mode in run.points:
        slack = 10 * (pr.atol + pr.rtol * abs(y.gap))
        if mode is Mode.SEPARATED:
            assert y.gap <= slack, f"separated with the gap closed at τ = {y.t:.6g}: {y.gap:.3g}"
        else:
            assert abs(y.p - y.gap) <= slack, f"p differs from the gap at τ = {y.t:.6g}"


def check_energy_balance(run: KernelRecorder) -> None:
    """d/dτ [φ̇1²/(2a_M) + (φ̇2² + φ2²)/(2ε)] = m0 h_M φ̇1 − λ w − 2h φ̇2²/ε, from (15)–(16).

    Tolerance as for the FV path: the error control is rtol relative to the size of what is
    integrated, a factor 100 for the accumulation over the steps, plus twice the Richardson
    estimate of the trapezoid error (λ is continuous or multiplied by w = 0 at switches).
    """
    pr = run.params
    t = np.array([y.t for y, _ in run.points])
    keep = np.append(np.diff(t) > 0, True)  # one state per time (a switch: the later)
    states = [y for (y, _), k in zip(run.points, keep, strict=True) if k]
    if len(states) < 3:
        return
    t, w, om2, phi2, lam = (np.array([getattr(y, n) for y in states])
                            for n in ("t", "w", "omega2", "phi2", "lam"))
    assert_balance("energy", t, *energy_and_power(t, w, om2, phi2, lam, pr), pr)


def run_checked(params: Parameters) -> str:
    """Simulate on the kernel path; check the full or partial result; return the outcome."""
    run = KernelRecorder(params)
    r = RadialMesh.graded(params.n_cells).centres
    try:
        ds = result_dataset(KernelStepper(params, observer=run).run(r), params, r)
    except DOCUMENTED_STOPS as exc:
        ds = result_dataset(exc.partial, params, r)
        assert ds is not None, "a stopped run lost its data"
        assert ds.attrs["status"] == f"failed: {exc}"
        check_common_invariants(ds, params)
        check_state_invariants(run)
        check_energy_balance(run)
        return type(exc).__name__
    assert ds.attrs["status"] == "completed"
    assert float(ds.tau[-1]) == pytest.approx(params.t_end, rel=1e-12)
    check_common_invariants(ds, params)
    check_state_invariants(run)
    check_energy_balance(run)
    return "completed"


def _property_run(profile: str, friction: str = "hybrid") -> Counter:
    tally: Counter = Counter()
    chosen = PROFILES[profile]
    if friction == "regularized":
        chosen = settings(chosen, max_examples=REGULARIZED_EXAMPLES)

    @chosen
    @given(params=kernel_parameter_sets(friction))
    # the FV path's "slip from rest reverses unseen" regression: a subnormal moment; on
    # the kernel path the slip-end root was never armed and the wear ran backwards
    @example(params=Parameters(gamma=0.0, h=0.0, omega_tilde=1.0, m0=2.2250738585e-313,
                               k_z=1.0, omega1_0=0.0, t_end=1.0, n_cells=8,
                               output_step=0.005))
    # found by this test: slip from φ̇1(0) ~ −1e-302 ends at τ = 0 with p = λ_st = 0, so
    # stick was entered with its end roots unarmed, and held with |λ| ≫ F0 p
    @example(params=Parameters(m0=1.0, k_z=0.0, gamma=0.0, h=0.0,
                               omega1_0=-1.8499779854961666e-302, t_end=0.6666666666666666,
                               n_cells=8, output_step=0.005, max_events=2000))
    def run(params: Parameters) -> None:
        tally[run_checked(params)] += 1

    run()
    record_tally({"path": "kernel", "friction": friction, "profile": profile,
                  "examples": sum(tally.values()), **tally})
    return tally


def test_kernel_properties_default_profile():
    tally = _property_run(PROFILE)
    assert sum(tally.values()) >= PROFILES[PROFILE].max_examples


@pytest.mark.slow
def test_kernel_properties_long_profile():
    tally = _property_run("long")
    assert sum(tally.values()) >= PROFILES["long"].max_examples


@pytest.mark.slow
def test_kernel_properties_regularized_long_profile():
    tally = _property_run("long", "regularized")
    assert sum(tally.values()) >= REGULARIZED_EXAMPLES


# --- bounded work, failures, runaway (the FV tests' parameter sets) ------------------------


def stopped(params: Parameters, kind: type[SimulationError]) -> SimulationError:
    """Run ``params`` on the kernel path, which must stop with exactly ``kind``; check the
    data it kept."""
    with pytest.raises(SimulationError) as info:
        shaftpad.simulate(params, method="kernel")
    exc = info.value
    assert type(exc) is kind, f"{type(exc).__name__}: {exc}"
    ds = exc.dataset
    assert ds is not None and ds.sizes["tau"] >= 2
    assert ds.attrs["status"] == f"failed: {exc}" and ds.attrs["method"] == "kernel"
    check_common_invariants(ds, params)
    return exc


def test_kernel_max_steps_bounds_the_work():
    params = Parameters(**BRAKING, t_end=5.0, max_steps=40)
    exc = stopped(params, TooManyStepsError)
    assert exc.dataset.attrs["kernel_steps"] == 40
    assert "max_steps = 40" in str(exc)
    # the last state reached is kept, beyond the last output time
    t_last = float(exc.dataset.tau[-1]) / params.output_step
    assert abs(t_last - round(t_last)) > 1e-6, "the last row is an output time"
    # the same run with the default bound completes: the bound, not the run, stopped it
    done = shaftpad.simulate(params.replace(max_steps=Parameters().max_steps), method="kernel")
    assert done.attrs["status"] == "completed" and done.attrs["kernel_steps"] > 40


def test_kernel_dense_switching_rule():
    """The dense-switching rule is the shared one (:class:`shaftpad.model.run.SwitchBook`):
    made strict enough (3 short dwells: every switch within τ_end of the last), the braking
    start (switches at 0.73, 5.82, 8.65, 14.77) stops on the kernel path with
    ChatteringError at its fourth switch, data kept; with the default rule the same run
    completes."""
    from shaftpad import ChatteringError
    from shaftpad.model.hybrid import HybridModel

    params = Parameters(**BRAKING, t_end=16.0)
    assert shaftpad.simulate(params, method="kernel").attrs["status"] == "completed"
    strict = HybridModel(params, chatter_count=3, chatter_dwell=1.0)
    r = RadialMesh.graded(params.n_cells).centres
    with pytest.raises(ChatteringError) as info:
        KernelStepper(params, model=strict).run(r)
    exc = info.value
    assert "dense switching" in str(exc) and exc.partial.status == f"failed: {exc}"
    ds = result_dataset(exc.partial, params, r)
    check_common_invariants(ds, params)
    assert ds.sizes["event"] == 4  # the first switch starts the count


def test_kernel_max_events_keeps_the_breaking_switch():
    params = Parameters(**BRAKING, t_end=10.0, max_events=2)
    exc = stopped(params, TooManyEventsError)
    ds = exc.dataset
    assert ds.sizes["event"] == 3  # the switch that broke the bound is kept
    assert float(ds.tau[-1]) == pytest.approx(float(ds.event_time[-1]))


def test_kernel_thermal_runaway_is_reported_as_such():
    exc = stopped(Parameters(**RUNAWAY), ThermalRunawayError)
    ds = exc.dataset
    assert float(ds.pressure[-1]) > RUNAWAY_PRESSURE  # the first state past the bound
    assert "thermal runaway" in str(exc)
    assert float(ds.slip_velocity[-1]) > 4.9  # still sliding at full speed
    # finer output (the FV path crosses the bound at τ = 0.0041): monotone growth up to it
    fine = stopped(Parameters(**{**RUNAWAY, "output_step": 5e-4}), ThermalRunawayError)
    p = fine.dataset.pressure.values
    assert p.size >= 8 and np.all(np.diff(p[1:]) > 0)


def test_kernel_no_runaway_without_thermal_expansion():
    """The control: γ = 0, so θ ≤ max h_T = 2 (maximum principle) and p ≤ ∫₀¹ 2 r dr = 1."""
    ds = shaftpad.simulate(Parameters(**{**RUNAWAY, "gamma": 0.0}), method="kernel")
    assert ds.attrs["status"] == "completed"
    assert float(ds.pressure.max()) < 1.0 + 1e-6


def _poison_after(monkeypatch, t_fail: float) -> None:
    """Every trial step ending after ``t_fail`` returns a NaN pressure (a forced failure)."""
    original = KernelStepper.take_step

    def poisoned(self, y, s):
        y1 = original(self, y, s)
        if y1.t > t_fail:
            y1.p = float("nan")
        return y1

    monkeypatch.setattr(KernelStepper, "take_step", poisoned)


def test_kernel_forced_failure_keeps_data(monkeypatch):
    """NaN states after τ = 0.3 are rejected (none reaches the output) until the step size
    falls below MIN_STEP: a SimulationError at τ ≈ 0.3, with every row before it kept."""
    _poison_after(monkeypatch, 0.3)
    params = Parameters(**BRAKING, t_end=2.0)
    exc = stopped(params, SimulationError)
    assert "step size" in str(exc) and "τ = 0.3" in str(exc)
    ds = exc.dataset
    assert float(ds.tau[-1]) == pytest.approx(0.3, abs=1e-9)
    assert ds.sizes["tau"] >= int(0.3 / params.output_step) + 1  # the grid 0, …, 0.3


def test_kernel_cli_writes_partial_result_and_exits_1(monkeypatch, tmp_path, capsys):
    _poison_after(monkeypatch, 0.3)
    case = tmp_path / "braking.toml"
    case.write_text("m0 = 0.0\nomega1_0 = 4.0\nt_end = 2.0\nn_cells = 10\n", encoding="utf-8")
    out = tmp_path / "partial.nc"
    code = cli_main(["run", str(case), "--method", "kernel", "-o", str(out)])
    captured = capsys.readouterr()
    assert code == 1
    assert f"partial result written to {out}" in captured.out
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and "failed: kernel solver: step size" in lines[0]
    assert "Traceback" not in captured.err
    with xr.open_dataset(out) as ds:
        assert ds.attrs["status"].startswith("failed: kernel solver: step size")
        assert float(ds.tau[-1]) == pytest.approx(0.3, abs=1e-9)
        assert np.all(np.isfinite(ds.pressure.values))
