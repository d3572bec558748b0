"""The hybrid rules on their own, with no integrator: switching functions, every row of the
transition table, labels and consistent restarts (shaftpad.model.hybrid); and that both
integrators follow them, through the model's public methods."""

import pytest

import shaftpad
from shaftpad.model.hybrid import (
    SLIP_END_ATOLS,
    SLOT_NAMES,
    SLOTS,
    HybridModel,
    SwitchState,
)
from shaftpad.model.modes import Mode
from shaftpad.model.run import RUNAWAY_PRESSURE

#: the saturated forcing (h_M = 1): exp(−δ τ²) underflows to 0 at this time
T = 100.0
#: λ_st = (a_M m0 + 2h ω2 + φ2) / (a_M + ε) = (0.5 + φ2) / 2 here; F0 p = 0.3 at p = 1
PAPER = shaftpad.Parameters()


def state(phi2: float = 0.0, w: float = 0.0, gap: float = 1.0, rate: float = 1.0,
          p: float | None = None, lam: float = 0.0, omega2: float = 0.0) -> SwitchState:
    return SwitchState(T, w, gap if p is None else p, lam, gap, rate, phi2, omega2)


def model(**values) -> HybridModel:
    return HybridModel(PAPER.replace(**values))


# --- mechanics -----------------------------------------------------------------------------


def test_stick_force_keeps_the_slip_velocity_constant():
    """λ_st is the force for which ẇ = 0 in (15)–(16), whatever the state."""
    m = model()
    for phi2, omega2 in [(0.0, 0.0), (0.7, -1.2), (-2.0, 3.0)]:
        lam = float(m.stick_force(T, phi2, omega2))
        assert m.slip_acceleration(T, phi2, omega2, lam) == pytest.approx(0.0, abs=1e-15)
    assert float(m.stick_force(T, 0.0, 0.0)) == pytest.approx(0.25)


def test_wear_rate_is_zero_without_slip():
    m = model()
    assert m.wear_speed(Mode.STICK, 0.5, 2.0) == (0.0, 0.0, 0.0, 0.0)
    assert m.wear_speed(Mode.SEPARATED, 0.5, 2.0) == (0.0, 0.0, 0.0, 0.0)
    # Archard's law (18): k_z |w| p, |w| even on the wrong side of the slip direction
    rate, dw, dp, dtheta = m.wear_speed(Mode.SLIP_FORWARD, -0.5, 2.0)
    k_z = PAPER.k_z
    assert (rate, dw, dp, dtheta) == pytest.approx((k_z * 1.0, -k_z * 2.0, k_z * 0.5, 0.0))


# --- switching functions -------------------------------------------------------------------


def test_switching_function_slots():
    m = model()
    eps = SLIP_END_ATOLS * PAPER.atol
    assert SLOT_NAMES == ("slip_end", "stick_forward", "stick_backward", "contact", "band_up",
                          "band_down", "runaway")
    assert SLOTS[0].margin_atols == SLIP_END_ATOLS
    # slip: s·w plus the arming margin, and the pressure
    assert m.switching_values(Mode.SLIP_FORWARD, 0.2, 0.7, 0.1, 0.7)[:4] == pytest.approx(
        (0.2 + eps, 1.0, 1.0, 0.7))
    assert m.switching_values(Mode.SLIP_BACKWARD, -0.2, 0.7, 0.1, 0.7)[0] == pytest.approx(
        0.2 + eps)
    # stick: F0 p ∓ λ; separated: minus the gap; idle slots positive (never fire)
    v = m.switching_values(Mode.STICK, 0.0, 1.0, 0.1, 1.0)
    assert v == pytest.approx((1.0, 0.3 - 0.1, 0.3 + 0.1, 1.0, 1.0, 1.0,
                               RUNAWAY_PRESSURE - 1.0))
    v = m.switching_values(Mode.SEPARATED, 0.3, 0.0, 0.0, -0.2)
    assert v == pytest.approx((1.0, 1.0, 1.0, 0.2, 1.0, 1.0, RUNAWAY_PRESSURE))
    # regularised: the band crossings w ∓ ε0, both ways, relabel only
    r = model(friction="regularized")
    v = r.switching_values(Mode.SLIP_FORWARD, 0.3, 0.5, 0.1, 0.5)
    assert v[3:6] == pytest.approx((0.5, 0.3 - PAPER.eps0, 0.3 + PAPER.eps0))
    assert v[:3] == (1.0, 1.0, 1.0)
    slot = dict(zip(SLOT_NAMES, SLOTS, strict=True))
    assert [slot[n].direction for n in ("band_up", "band_down")] == [0, 0]
    assert not slot["band_up"].terminal and slot["contact"].terminal
    # the runaway bound: one slot in every mode, falling through 0 as p reaches the bound
    assert slot["runaway"].terminal and slot["runaway"].direction == -1
    for mode in Mode:
        assert m.switching_values(mode, 0.0, 2e6, 0.0, 2e6)[-1] == -1e6 or mode is \
            Mode.SEPARATED


def test_a_slip_from_rest_is_armed():
    """A slip that starts at w = 0 exactly starts its slip-end function above 0 (armed)."""
    assert model().switching_values(Mode.SLIP_FORWARD, 0.0, 0.0, 0.0, 0.0)[0] > 0.0


# --- the transition table ------------------------------------------------------------------


@pytest.mark.parametrize("slip", [Mode.SLIP_FORWARD, Mode.SLIP_BACKWARD])
@pytest.mark.parametrize("phi2, after", [(0.0, Mode.STICK), (0.5, Mode.SLIP_FORWARD),
                                         (-1.5, Mode.SLIP_BACKWARD)])
def test_slip_end_runs_the_stick_test(slip, phi2, after):
    """Slip end: stick if |λ_st| ≤ F0 p (0.25 ≤ 0.3), else slip in λ_st's direction (0.5,
    −0.5); w is set to 0 either way; the same slip again is a restart, not a switch."""
    step = model().transition(slip, ["slip_end"], state(phi2=phi2, w=1e-12))
    assert step.mode is after and step.zero_slip
    assert step.switched == (after is not slip)


def test_stick_test_uses_the_nonnegative_gap():
    """A gap a little below 0 (round-off) is p = 0: any stick force then slips."""
    step = model().transition(Mode.SLIP_FORWARD, ["slip_end"], state(gap=-1e-15, phi2=0.0))
    assert step.mode is Mode.SLIP_FORWARD


@pytest.mark.parametrize("name, after", [("stick_forward", Mode.SLIP_FORWARD),
                                         ("stick_backward", Mode.SLIP_BACKWARD)])
def test_stick_ends_in_the_direction_of_the_force(name, after):
    step = model().transition(Mode.STICK, [name], state())
    assert step.mode is after and step.switched and not step.zero_slip


@pytest.mark.parametrize("mode", [Mode.STICK, Mode.SLIP_FORWARD, Mode.SLIP_BACKWARD])
def test_contact_loss_and_round_off_contact(mode):
    m = model()
    # a true separation: the gap is closed
    assert m.transition(mode, ["contact"], state(gap=0.0, rate=-1.0)).mode is Mode.SEPARATED
    assert m.transition(mode, ["contact"], state(gap=-1e-9, rate=1.0)).mode is Mode.SEPARATED
    # p → 0 with the gap open but closing: separation too
    assert m.transition(mode, ["contact"], state(gap=1e-12, rate=-1.0)).mode is Mode.SEPARATED
    # round-off contact: p reached 0 only in round-off, the gap is open and opening
    step = m.transition(mode, ["contact"], state(gap=1e-12, rate=1.0))
    assert step.mode is mode and not step.switched


def test_contact_has_priority_over_a_simultaneous_friction_root():
    m = model()
    assert m.transition(Mode.SLIP_FORWARD, ["slip_end", "contact"],
                        state(gap=0.0, rate=-1.0)).mode is Mode.SEPARATED
    assert m.transition(Mode.STICK, ["stick_forward", "contact"],
                        state(gap=0.0, rate=-1.0)).mode is Mode.SEPARATED


@pytest.mark.parametrize("w, phi2, after", [(0.4, 0.0, Mode.SLIP_FORWARD),
                                            (-0.4, 0.0, Mode.SLIP_BACKWARD),
                                            (0.0, 0.0, Mode.SLIP_FORWARD),
                                            (1e-14, 0.5, Mode.SLIP_FORWARD),
                                            (0.0, -1.5, Mode.SLIP_BACKWARD)])
def test_contact_entry(w, phi2, after):
    """Re-contact: slip in the direction of w; at w = 0 (to round-off) the stick test, with
    p = max(gap, 0) = 0 at the root, so any non-zero stick force slips."""
    m = model()
    step = m.transition(Mode.SEPARATED, ["contact"], state(w=w, phi2=phi2, gap=0.0, rate=1.0))
    assert step.mode is after and step.switched
    # with the stick force zero (φ2 = −0.5 gives λ_st = 0) the stick test sticks
    step = m.transition(Mode.SEPARATED, ["contact"], state(w=0.0, phi2=-0.5, gap=0.0))
    assert step.mode is Mode.STICK


def test_tangential_touch_stays_apart():
    """The gap reaches 0 but would not rise with the bodies apart: no contact."""
    m = model()
    for rate in (0.0, -1e-3):
        step = m.transition(Mode.SEPARATED, ["contact"], state(w=0.4, gap=0.0, rate=rate))
        assert step.mode is Mode.SEPARATED and not step.switched


def test_regularised_law_has_one_contact_mode_and_band_labels():
    r = model(friction="regularized")
    assert r.modes == (Mode.SEPARATED, Mode.SLIP_FORWARD)
    assert r.initial_mode(0.0) is Mode.SLIP_FORWARD
    assert r.transition(Mode.SEPARATED, ["contact"], state(w=-0.3, gap=0.0)).mode is \
        Mode.SLIP_FORWARD
    # the slip end does not exist in the regularised law
    step = r.transition(Mode.SLIP_FORWARD, ["slip_end"], state(w=-1.0))
    assert step.mode is Mode.SLIP_FORWARD and not step.switched and not step.zero_slip
    eps0 = PAPER.eps0
    assert r.label(Mode.SLIP_FORWARD, 0.5 * eps0) is Mode.STICK
    assert r.label(Mode.SLIP_FORWARD, -2 * eps0) is Mode.SLIP_BACKWARD
    assert r.label(Mode.SEPARATED, 0.0) is Mode.SEPARATED
    assert r.mode_of_label(Mode.STICK) is Mode.SLIP_FORWARD
    # relabel at |w| = ε0 by the sign of ẇ: λ = 0.25 (ẇ = 0 at λ_st) ± 0.1
    m = HybridModel(PAPER)
    lam_st = float(m.stick_force(T, 0.0, 0.0))
    accelerating = state(w=eps0, lam=lam_st - 0.1)
    braking = state(w=eps0, lam=lam_st + 0.1)
    assert r.relabel(["band_up"], accelerating) is Mode.SLIP_FORWARD
    assert r.relabel(["band_up"], braking) is Mode.STICK
    assert r.relabel(["band_down"], braking) is Mode.SLIP_BACKWARD
    assert r.relabel(["band_down"], accelerating) is Mode.STICK


def test_set_valued_labels_are_the_modes():
    m = model()
    assert m.modes == tuple(Mode)
    for mode in Mode:
        assert m.label(mode, 1e-9) is mode and m.mode_of_label(mode) is mode


# --- consistent restarts -------------------------------------------------------------------


def test_restart_mechanics():
    m = model()
    stick = m.restart(Mode.STICK, T, 0.3, 0.8, 0.1, 0.2)
    assert stick.w == 0.0 and stick.p == 0.8
    assert stick.lam == pytest.approx(float(m.stick_force(T, 0.1, 0.2)))
    slip = m.restart(Mode.SLIP_BACKWARD, T, -0.3, 0.8, 0.1, 0.2)
    F = -PAPER.F0 + PAPER.alpha * 0.3 - PAPER.beta * 0.3**3  # (22) on the backward branch
    assert slip.w == -0.3 and slip.lam == pytest.approx(0.8 * F)
    apart = m.restart(Mode.SEPARATED, T, 0.3, 0.8, 0.1, 0.2)
    assert (apart.p, apart.lam, apart.w) == (0.0, 0.0, 0.3)


# --- both integrators follow the one model --------------------------------------------------


class CountingModel(HybridModel):
    """The model of ``params``, keeping every call of :meth:`transition` (mode before, roots
    fired, mode after): given to an integrator through its ``model`` parameter."""

    def __init__(self, params: shaftpad.Parameters) -> None:
        super().__init__(params)
        self.calls: list[tuple] = []

    def transition(self, mode, fired, s):
        step = super().transition(mode, fired, s)
        self.calls.append((mode, tuple(sorted(fired)), step.mode))
        return step


def test_both_integrators_ask_the_model():
    """Every switch of either method is a call of HybridModel.transition: on the braking start
    both methods make the same calls (mode before, roots, mode after) in the same order."""
    from shaftpad.fv.driver import FVIntegrator
    from shaftpad.fv.mesh import RadialMesh
    from shaftpad.kernel.stepper import KernelStepper

    params = shaftpad.Parameters(m0=0.0, omega1_0=4.0, k_z=0.01, t_end=16.0)
    fv, kernel = CountingModel(params), CountingModel(params)
    integ = FVIntegrator(params, model=fv)
    runs = {"fv": integ.run(fv.rest_state(integ.mesh.n_cells)),
            "kernel": KernelStepper(params, model=kernel).run(
                RadialMesh.graded(params.n_cells).centres)}
    for run in runs.values():
        assert run.status == "completed" and len(run.events) >= 4
    assert fv.calls == kernel.calls
    for run in runs.values():
        assert [c[2] for c in fv.calls if c[2] is not c[0]] == [
            Mode(after) for _, _, after in run.events]
