"""The hybrid shaft–pad system, independent of any integrator: modes, switching functions,
the transition table and the consistent mechanical state at a restart.

An integrator (the finite-volume IDA driver :mod:`shaftpad.fv.driver`, the Green's-function
stepper :mod:`shaftpad.kernel.stepper`) integrates one mode until a switching function of
that mode fires, fills a :class:`SwitchState` there and asks :meth:`HybridModel.transition`
what comes next; it then restarts from the state that :meth:`HybridModel.restart` makes
consistent with the new mode. Every rule of the hybrid system lives in this module.

Modes (:class:`~shaftpad.model.modes.Mode`): ``separated`` (p = 0, no friction), ``stick``
(w = 0, the friction force λ a reaction), ``slip_forward`` / ``slip_backward`` (w ≷ 0,
λ = F(w) p). With the regularised law (23) there is one contact mode, stored as
``slip_forward``, whose output *label* is ``stick`` inside the band |w| < ε0.

Switching functions, one slot each, every one positive while armed and firing when it falls
through 0 (the band crossings fire both ways); a slot not used by the current mode holds a
positive constant:

=================  ==========================  ===========================================
slot               mode                        value
=================  ==========================  ===========================================
``slip_end``       slip of direction s = ±1    s·w + :data:`SLIP_END_ATOLS` · atol
``stick_forward``  stick                       F0 p − λ
``stick_backward`` stick                       F0 p + λ
``contact``        in contact / separated      p / −(Σ V_i θ_i − u_z) (the *gap*)
``band_up``        regularised contact         w − ε0 (either direction)
``band_down``      regularised contact         w + ε0 (either direction)
=================  ==========================  ===========================================

The slip end is armed a margin past w = 0, below what the integrator resolves of w: a slip
that starts from w = 0 exactly would otherwise start its function at 0 (a root no
integrator reports), and an implicit step across the unstable slip branch can flip the sign
of a w far below ``atol``, which would end the slip at once, over and over.

Transition table (:meth:`HybridModel.transition`); a contact root has priority over a
simultaneous friction root:

* slip, ``slip_end``: w is set to 0 and the **stick test** decides: stick if the stick force
  λ_st (:meth:`HybridModel.stick_force`) satisfies |λ_st| ≤ F0 p, else slip in the direction
  of λ_st;
* stick, ``stick_forward`` (``stick_backward``): forward (backward) slip;
* in contact, ``contact`` (p → 0): separation, unless the gap is still > 0 and would rise
  with the bodies apart (**round-off contact**: p reached 0 only in the integrator's
  round-off), then the run goes on in the same mode;
* separated, ``contact`` (gap → 0): **contact entry**, slip in the direction of w or, at
  w = 0 to round-off, the stick test; unless the gap would not rise with the bodies apart
  (**tangential touch**), then the bodies stay apart;
* regularised contact, ``band_up`` / ``band_down``: no restart, only the output label
  changes (``stick`` inside the band; outside, the direction of slip).
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from shaftpad.model import formulas
from shaftpad.model.forcing import h_M
from shaftpad.model.friction import FrictionLaw, friction_law
from shaftpad.model.modes import Mode, slip_mode, slip_sign
from shaftpad.model.parameters import Parameters
from shaftpad.model.run import HybridState

__all__ = [
    "CONTACT_W_ROUNDOFF",
    "DIRECTIONS",
    "SLIP_END_ATOLS",
    "SLOTS",
    "HybridModel",
    "MechanicalState",
    "SwitchState",
    "Transition",
]

#: the switching-function slots, in the order of :meth:`HybridModel.switching_values`
SLOTS = ("slip_end", "stick_forward", "stick_backward", "contact", "band_up", "band_down")
SLIP_END, STICK_FORWARD, STICK_BACKWARD, CONTACT, BAND_UP, BAND_DOWN = range(len(SLOTS))
#: the direction in which each slot fires (−1: falling through 0; 0: either way)
DIRECTIONS = (-1, -1, -1, -1, 0, 0)
#: slots that end an integration segment (the band crossings only relabel the output)
TERMINAL = (True, True, True, True, False, False)
#: the slip end is armed this many ``atol`` past w = 0 (see the module docstring)
SLIP_END_ATOLS = 10.0
#: at contact entry, |w| below this counts as w = 0 (the stick test decides)
CONTACT_W_ROUNDOFF = 1e3 * np.finfo(float).eps


@dataclass(frozen=True, slots=True)
class SwitchState:
    """What the rules need of the state at a root: the integrator fills it.

    ``gap`` is Σ V_i θ_i − u_z (∫₀¹ θ r dr − u_z, the pressure the bodies would have in
    contact) and ``gap_rate_apart`` its rate if the bodies were apart there (no frictional
    heat, no wear): its sign tells a true separation or contact from a touch.
    """

    t: float
    w: float
    p: float
    lam: float
    gap: float
    gap_rate_apart: float
    phi2: float
    omega2: float


@dataclass(frozen=True, slots=True)
class MechanicalState:
    """The algebraic mechanics consistent with a mode: slip velocity, pressure, friction."""

    w: float
    p: float
    lam: float


@dataclass(frozen=True, slots=True)
class Transition:
    """What follows a root: the next mode, whether it is a switch, whether w is set to 0."""

    mode: Mode
    #: the mode changes (else the integrator restarts in the same mode: a round-off root)
    switched: bool
    #: the slip ended: w is set to exactly 0 before the restart
    zero_slip: bool = False


class HybridModel:
    """The hybrid rules for one parameter set and its friction law (chosen once)."""

    def __init__(self, params: Parameters) -> None:
        self.params = params
        self.law: FrictionLaw = friction_law(params)
        #: the set-valued law has stick and slip modes; the regularised one a single contact mode
        self.set_valued = self.law.set_valued
        self.slip_end_margin = SLIP_END_ATOLS * params.atol
        #: Archard's law (18), m = n = 1 and κ = 0: the cheap branch of :meth:`wear_speed`
        self._archard = formulas.is_archard(params.wear_m, params.wear_n, params.wear_kappa)

    @property
    def modes(self) -> tuple[Mode, ...]:
        """The modes of the friction law: all four, or separated and the one contact mode."""
        if self.set_valued:
            return tuple(Mode)
        return (Mode.SEPARATED, Mode.SLIP_FORWARD)

    # --- mechanics shared by every rule ----------------------------------------------------
    def stick_force(self, t: ArrayLike, phi2: ArrayLike, omega2: ArrayLike) -> float | np.ndarray:
        """λ that keeps ẇ = 0 in stick, from (15)–(16): (a_M m0 h_M + 2hω2 + φ2) / (a_M + ε)
        (floats, or arrays of output rows)."""
        pr = self.params
        return formulas.stick_force(h_M(t, pr.delta), phi2, omega2, pr.a_M, pr.m0, pr.h,
                                    pr.epsilon)

    def slip_acceleration(self, t: float, phi2: float, omega2: float, lam: float) -> float:
        """ẇ = a_M (m0 h_M − λ) − (ελ − 2hω2 − φ2): shaft (16) minus pad (15)."""
        pr = self.params
        return formulas.slip_acceleration(h_M(t, pr.delta), phi2, omega2, lam, pr.a_M, pr.m0,
                                          pr.h, pr.epsilon)

    def wear_speed(self, mode: Mode, w: float, p: float,
                   theta_s: float = 0.0) -> tuple[float, float, float, float]:
        """(u̇_z, ∂u̇_z/∂w, ∂u̇_z/∂p, ∂u̇_z/∂θ_s) of the wear law (4) in dimensionless form,

          u̇_z = k_z e^(κ θ_s) |w|^m (p⁺)^n,   p⁺ = max(p, 0)   (``wear_kappa``, ``wear_m``,
          ``wear_n``; m = n = 1, κ = 0 is Archard's law (18), u̇_z = k_z |w| p),

        in contact with slip, and 0 in stick and separation. |w| makes wear never decrease
        even where w is a little on the wrong side of its slip direction, inside the solver's
        error; so does p⁺ for n ≠ 1 (Archard's law keeps p itself, as the paper's (18)).
        m, n ≥ 1 keep the derivatives finite at w = 0 and p = 0.
        """
        if mode is Mode.STICK or mode is Mode.SEPARATED:
            return 0.0, 0.0, 0.0, 0.0
        pr = self.params
        return formulas.wear_speed(self._archard, w, p, theta_s, pr.k_z, pr.wear_m, pr.wear_n,
                                   pr.wear_kappa)

    def wear_rate(self, mode: Mode, w: float, p: float, theta_s: float = 0.0) -> float:
        """u̇_z of :meth:`wear_speed` alone, without derivatives: the residual's hot path."""
        if mode is Mode.STICK or mode is Mode.SEPARATED:
            return 0.0
        pr = self.params
        return formulas.wear_rate(self._archard, w, p, theta_s, pr.k_z, pr.wear_m, pr.wear_n,
                                  pr.wear_kappa)

    def friction_force(self, mode: Mode, t: ArrayLike, w: ArrayLike, p: ArrayLike,
                       phi2: ArrayLike, omega2: ArrayLike) -> float | np.ndarray:
        """λ of ``mode``: F(w) p in slip, the stick force in stick, 0 separated (floats or
        arrays of output rows)."""
        if mode is Mode.SEPARATED:
            return np.zeros_like(np.asarray(p, dtype=float))
        if mode is Mode.STICK:
            return self.stick_force(t, phi2, omega2)
        return p * self.law.coefficient(w, slip_sign(mode))

    # --- modes -------------------------------------------------------------------------
    def rest_state(self, n_cells: int | None = None) -> HybridState:
        """The full state of every run from rest at τ = 0, in its :meth:`initial_mode`."""
        pr = self.params
        return HybridState.at_rest(pr, self.initial_mode(pr.omega1_0), n_cells)

    def initial_mode(self, w0: float, t0: float = 0.0) -> Mode:
        """The mode at the start of a run from rest (contact begins at once).

        Slip in the direction of w(0) if it is non-zero; at rest, forward or backward slip
        by the sign of m0 (the stick force grows like τ², F0 p only like τ³); stick if m0 = 0
        too. The regularised law has its one contact mode.
        """
        if not self.set_valued:
            return Mode.SLIP_FORWARD
        if w0 != 0.0:
            return slip_mode(w0)
        if self.params.m0 != 0.0:
            return slip_mode(self.params.m0)
        return Mode.STICK

    def stick_test(self, t: float, phi2: float, omega2: float, gap: float) -> Mode:
        """At w = 0: stick if |λ_st| ≤ F0 p (p = max(gap, 0)), else slip in λ_st's direction."""
        lam = self.stick_force(t, phi2, omega2)
        p = max(gap, 0.0)
        return Mode.STICK if abs(lam) <= self.params.F0 * p else slip_mode(lam)

    def contact_entry_mode(self, s: SwitchState) -> Mode:
        """The mode on (re-)entering contact: slip in the direction of w, or at w = 0 (to
        round-off) the stick test; with the regularised law its one contact mode."""
        if not self.set_valued:
            return Mode.SLIP_FORWARD
        if abs(s.w) > CONTACT_W_ROUNDOFF:
            return slip_mode(s.w)
        return self.stick_test(s.t, s.phi2, s.omega2, s.gap)

    def label(self, mode: Mode, w: float) -> Mode:
        """The output label of ``mode``: itself, or for the regularised contact mode
        ``stick`` inside |w| < ε0 and the slip direction outside."""
        if self.set_valued or mode is Mode.SEPARATED:
            return mode
        return Mode.STICK if abs(w) < self.params.eps0 else slip_mode(w)

    def mode_of_label(self, label: Mode) -> Mode:
        """The mode an output label stands for (the regularised law labels its one contact
        mode ``stick`` or by the slip direction)."""
        if self.set_valued or label is Mode.SEPARATED:
            return label
        return Mode.SLIP_FORWARD

    def relabel(self, fired: Collection[str], s: SwitchState) -> Mode:
        """The label after a crossing of |w| = ε0 (regularised law): ``stick`` when w moves
        into the band, the slip direction when it leaves it (the sign of ẇ decides, since
        at the crossing |w| = ε0 exactly)."""
        dw = self.slip_acceleration(s.t, s.phi2, s.omega2, s.lam)
        if "band_up" in fired:
            return Mode.SLIP_FORWARD if dw > 0 else Mode.STICK
        return Mode.SLIP_BACKWARD if dw < 0 else Mode.STICK

    # --- switching functions -------------------------------------------------------------
    def switching_values(self, mode: Mode, w: float, p: float, lam: float,
                         gap: float) -> tuple[float, ...]:
        """The values of the six :data:`SLOTS` in ``mode`` (positive while armed)."""
        pr = self.params
        return formulas.switching_values(mode, self.set_valued, w, p, lam, gap, pr.F0, pr.eps0,
                                         self.slip_end_margin)

    # --- the transition table ----------------------------------------------------------
    def transition(self, mode: Mode, fired: Collection[str], s: SwitchState) -> Transition:
        """What follows the roots ``fired`` (slot names of :data:`SLOTS`) of ``mode`` at s."""
        if "contact" in fired:
            if mode is Mode.SEPARATED:
                if s.gap_rate_apart <= 0.0:  # tangential touch: the gap turns back
                    return Transition(mode, switched=False)
                new = self.contact_entry_mode(s)
                return Transition(new, switched=True)
            if s.gap > 0.0 and s.gap_rate_apart > 0.0:  # round-off contact
                return Transition(mode, switched=False)
            return Transition(Mode.SEPARATED, switched=True)
        if mode is Mode.STICK:
            if "stick_forward" in fired:
                return Transition(Mode.SLIP_FORWARD, switched=True)
            if "stick_backward" in fired:
                return Transition(Mode.SLIP_BACKWARD, switched=True)
        elif mode.in_contact and self.set_valued and "slip_end" in fired:
            new = self.stick_test(s.t, s.phi2, s.omega2, s.gap)
            return Transition(new, switched=new is not mode, zero_slip=True)
        return Transition(mode, switched=False)

    # --- consistent restart ------------------------------------------------------------
    def restart(self, mode: Mode, t: float, w: float, gap: float, phi2: float,
                omega2: float) -> MechanicalState:
        """The algebraic mechanics consistent with ``mode`` at τ = t: in contact p equals the
        gap (from (14)), λ is the stick force in stick and F(w) p in slip, w = 0 in stick;
        separated p = λ = 0. The differential unknowns are the integrator's."""
        if mode is Mode.SEPARATED:
            return MechanicalState(w, 0.0, 0.0)
        if mode is Mode.STICK:
            return MechanicalState(0.0, gap, float(self.stick_force(t, phi2, omega2)))
        return MechanicalState(w, gap, gap * float(self.law.coefficient(w, slip_sign(mode))))
