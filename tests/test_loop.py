"""The one hybrid loop (shaftpad.model.loop) on its own: a scripted integrator hands it each
kind of advance, and every rule of the loop is checked where it applies — runaway, the
stopping section, band relabels, switches and same-mode restarts, the stick stop, the step
limit, a missed band crossing, overflow — whatever integrator runs it."""

from dataclasses import dataclass, field

import numpy as np
import pytest

from shaftpad import Parameters
from shaftpad.model.errors import (
    NumericalOverflowError,
    SimulationError,
    ThermalRunawayError,
    TooManyStepsError,
)
from shaftpad.model.hybrid import SLOT_NAMES, HybridModel, SwitchState
from shaftpad.model.loop import END, ROOT, STEP, STEP_LIMIT, Advance, HybridLoop
from shaftpad.model.modes import Mode
from shaftpad.model.run import RUNAWAY_PRESSURE, HybridState, Hyperplane

SLOT = {name: i for i, name in enumerate(SLOT_NAMES)}


@dataclass
class Scripted:
    """An integrator whose advances follow a script of (Advance, w, p, gap, phi2) states."""

    script: list
    model: HybridModel
    step_name: str = "scripted"
    n_steps: int = 0
    mode: Mode = Mode.SLIP_FORWARD
    restarts: list = field(default_factory=list)

    def begin(self, start, output):
        self.output, self.mode = output, start.mode
        self.t, self.w, self.p, self.gap, self.phi2 = start.t, start.w, 1.0, 1.0, 0.0

    def advance(self, t_end, step_limit):
        adv, self.w, self.p, self.gap, self.phi2 = self.script.pop(0)
        if isinstance(adv, Exception):
            raise adv
        self.n_steps += 1
        self.t = adv.t
        self.output.rows(self.output.due(adv.t, before=adv.kind == ROOT),
                         [self.row()] * 1000)
        return adv

    def row(self):
        return (self.t, self.w, self.p)

    def current(self):
        return self.t, self.row(), self.w

    def switch_state(self):
        return SwitchState(self.t, self.w, self.p, 0.0, self.gap, 1.0, self.phi2, 0.0)

    def restart(self, mode, zero_slip):
        self.restarts.append((self.t, mode, zero_slip))
        self.mode = mode
        if zero_slip:
            self.w = 0.0

    def outputs(self, record):
        n = len(record.times)
        zeros = np.zeros(n)
        fields = {name: zeros for name in ("phi1", "omega1", "phi2", "omega2", "slip_velocity",
                                           "pressure", "wear", "friction_force",
                                           "theta_surface")}
        fields["theta"] = np.zeros((n, 1))
        return fields, {"n_steps": self.n_steps}, {}, None


def run(script, until=None, mode=Mode.SLIP_FORWARD, w0=0.5, **values):
    params = Parameters(t_end=10.0, output_step=1.0, **values)
    model = HybridModel(params)
    integ = Scripted(list(script), model)
    loop = HybridLoop(integ, model, "scripted", until=until)
    start = HybridState(0.0, mode, 0.0, 0.0, 0.0, w0, 0.0, np.zeros(1))
    return loop.run(start), integ


def root(t, *names, section=False):
    return Advance(t, ROOT, tuple(SLOT[n] for n in names), section)


def test_a_slip_end_switches_into_stick_with_w_set_to_zero():
    # slip ends at t = 2 with λ_st = (a_M m0 h_M + φ2)/(a_M + ε) = 0 ≤ F0 p: stick
    result, integ = run([(root(2.0, "slip_end"), 0.0, 1.0, 1.0, 0.0),
                         (Advance(10.0, END), 0.0, 1.0, 1.0, 0.0)], m0=0.0)
    assert integ.restarts == [(2.0, Mode.STICK, True)]
    assert result.events == [(2.0, int(Mode.SLIP_FORWARD), int(Mode.STICK))]
    assert result.counters["n_restarts"] == 1 and result.info["stop"] == "t_end"
    modes = dict(zip(result.time.tolist(), result.fields["mode"].tolist(), strict=True))
    assert modes[1.0] == Mode.SLIP_FORWARD and modes[2.0] == modes[3.0] == Mode.STICK


def test_a_round_off_contact_root_restarts_without_a_switch():
    # p → 0 while the gap stays > 0 and rises apart: the same mode, no switch recorded
    result, integ = run([(root(2.0, "contact"), 0.4, 0.0, 1e-3, 0.0),
                         (Advance(10.0, END), 0.4, 1.0, 1.0, 0.0)])
    assert integ.restarts == [(2.0, Mode.SLIP_FORWARD, False)]
    assert result.events == [] and result.counters["n_restarts"] == 1


def test_until_stick_stops_at_the_first_stick_onset():
    result, _ = run([(root(3.0, "slip_end"), 0.0, 1.0, 1.0, 0.0)], until="stick", m0=0.0)
    assert result.info["stop"] == "stick" and result.time[-1] == 3.0


def test_runaway_stops_with_the_row_at_the_root():
    with pytest.raises(ThermalRunawayError, match="thermal runaway at τ = 4") as exc:
        run([(root(4.0, "runaway"), 0.5, RUNAWAY_PRESSURE, RUNAWAY_PRESSURE, 0.0)])
    partial = exc.value.partial
    assert partial.time[-1] == 4.0 and partial.status.startswith("failed: thermal runaway")


def test_a_section_alone_stops_the_run_but_not_a_switch_at_the_same_time():
    result, integ = run([(Advance(2.5, ROOT, (), True), 0.5, 1.0, 1.0, 0.0)],
                        until=Hyperplane({"omega2": 1.0}, 0.0))
    assert result.info["stop"] == "section" and result.time[-1] == 2.5 and not integ.restarts
    result, integ = run([(root(2.5, "slip_end", section=True), 0.0, 1.0, 1.0, 0.0),
                         (Advance(10.0, END), 0.0, 1.0, 1.0, 0.0)],
                        until=Hyperplane({"omega2": 1.0}, 0.0), m0=0.0)
    assert result.info["stop"] == "t_end" and integ.restarts == [(2.5, Mode.STICK, True)]


def test_band_crossings_relabel_the_regularised_law_only():
    # w rises through ε0 with ẇ = a_M m0 > 0: the label leaves stick for forward slip
    script = [(root(2.0, "band_up"), 0.05, 1.0, 1.0, 0.0),
              (Advance(10.0, END), 0.5, 1.0, 1.0, 0.0)]
    result, integ = run(script, friction="regularized", m0=0.5, eps0=0.05, w0=0.0)
    assert result.events == [(2.0, int(Mode.STICK), int(Mode.SLIP_FORWARD))]
    assert not integ.restarts
    result, _ = run(script, m0=0.5, eps0=0.05, w0=0.0)  # set-valued: band slots are idle
    assert result.events == []


def test_a_missed_band_crossing_is_relabelled_where_control_returns():
    # the run starts in the band (label stick), and after one step w is far outside it
    result, _ = run([(Advance(3.0, STEP), 0.5, 1.0, 1.0, 0.0),
                     (Advance(10.0, END), 0.5, 1.0, 1.0, 0.0)],
                    friction="regularized", eps0=0.6)
    assert result.events == []  # w = 0.5 < ε0 = 0.6: still stick, nothing to relabel
    result, _ = run([(Advance(3.0, STEP), 0.7, 1.0, 1.0, 0.0),
                     (Advance(10.0, END), 0.7, 1.0, 1.0, 0.0)],
                    friction="regularized", eps0=0.6)
    assert result.events == [(3.0, int(Mode.STICK), int(Mode.SLIP_FORWARD))]
    assert result.fields["mode"][list(result.time).index(3.0)] == Mode.SLIP_FORWARD


def test_the_step_limit_names_the_integrators_steps():
    with pytest.raises(TooManyStepsError, match="max_steps = 7 scripted steps by τ = 1.5"):
        run([(Advance(1.5, STEP_LIMIT), 0.5, 1.0, 1.0, 0.0)], max_steps=7)


def test_an_overflow_is_bad_input_and_a_failure_keeps_the_latest_state():
    with pytest.raises(NumericalOverflowError):
        run([(OverflowError("x"), 0.5, 1.0, 1.0, 0.0)])
    with pytest.raises(SimulationError) as exc:
        run([(Advance(2.0, STEP), 0.5, 1.0, 1.0, 0.0),
             (SimulationError("boom"), 0.5, 1.0, 1.0, 0.0)])
    assert exc.value.partial.time[-1] == 2.0 and exc.value.partial.status == "failed: boom"


def test_unknown_counters_are_refused():
    class Extra(Scripted):
        def outputs(self, record):
            fields, _, info, final = super().outputs(record)
            return fields, {"n_widgets": 1}, info, final

    params = Parameters(t_end=2.0, output_step=1.0)
    model = HybridModel(params)
    loop = HybridLoop(Extra([(Advance(2.0, END), 0.5, 1.0, 1.0, 0.0)], model), model, "x")
    with pytest.raises(ValueError, match="n_widgets"):
        loop.run(HybridState.at_rest(params, Mode.SLIP_FORWARD, 1))
