"""The names of what shaftpad computes and writes, in one light module: the output variables
with their metadata, the counters of a run, the methods, and the names a Poincaré section or
a continuation may use.

Every layer reads its names here (the model's field list, the Dataset builder of
:mod:`shaftpad.io.dataset`, the comparison and the sweeps, the command line), so they cannot
disagree. It imports neither numpy nor any other module of shaftpad, so that
``shaftpad --help`` can read it without loading a solver. The names are an interface: keep
them.
"""

from __future__ import annotations

__all__ = [
    "CONTINUATION_PARAMETERS",
    "COUNTERS",
    "EVENT_VARIABLES",
    "FIELDS",
    "METHODS",
    "SECTION_NAMES",
    "STRESS_VARIABLES",
    "VARIABLES",
    "counters_of",
]

#: the integrators of the model: the finite-volume DAE with IDA, and the Green's-function
#: (kernel) solution of (17)–(21)
METHODS: tuple[str, ...] = ("fv", "kernel")

#: output variable → (long_name, units, standard symbol), all dimensionless ("1"): the time
#: series every method returns, in this order, on the coordinates ``tau`` (and ``r``)
VARIABLES: dict[str, tuple[str, str, str]] = {
    "phi1": ("shaft rotation angle", "1", "φ1"),
    "omega1": ("shaft angular speed", "1", "ω1 = φ̇1"),
    "phi2": ("pad rotation angle", "1", "φ2"),
    "omega2": ("pad angular speed", "1", "ω2 = φ̇2"),
    "slip_velocity": ("slip velocity between shaft and pad", "1", "w = φ̇1 − φ̇2"),
    "pressure": ("contact pressure", "1", "p"),
    "wear": ("pad wear", "1", "u_z"),
    "friction_force": ("friction force on the pad", "1", "λ = F(w) p"),
    "theta": ("shaft temperature", "1", "θ"),
    "theta_surface": ("shaft surface temperature", "1", "θ(1, τ)"),
    "mode": ("contact mode", "1", "mode"),
}

#: the names of :data:`VARIABLES`: the fields of every run's result
FIELDS: tuple[str, ...] = tuple(VARIABLES)

#: the shaft's stresses, in units of P*, derived from θ, θ_s and p by
#: :mod:`shaftpad.model.stresses` (a table apart from :data:`VARIABLES`, which lists what every
#: method returns and what the comparison and the sweeps resample)
STRESS_VARIABLES: dict[str, tuple[str, str, str]] = {
    "sigma_r": ("radial stress in the shaft, in units of P*", "1", "σ_r"),
    "sigma_phi": ("hoop stress in the shaft, in units of P*", "1", "σ_φ"),
    "sigma_z": ("axial stress in the shaft, in units of P*", "1", "σ_z"),
    "von_mises": ("von Mises equivalent stress in the shaft, in units of P*", "1", "σ_vM"),
    "von_mises_max": ("maximum over r of the von Mises stress (cell centres and r = 1)", "1",
                      "max_r σ_vM"),
    "von_mises_max_r": ("radius of the maximum von Mises stress", "1", "r at max_r σ_vM"),
}

#: the switch table of a run, on dimension ``event``: name → (long_name, units)
EVENT_VARIABLES: dict[str, tuple[str, str]] = {
    "event_time": ("time of a mode switch", "1"),
    "event_mode_before": ("contact mode before the switch", "1"),
    "event_mode_after": ("contact mode after the switch", "1"),
}

#: the counters of a run (global attributes of its result): name → (meaning, the methods
#: that count it). A method without a use for a counter leaves it out; none writes a
#: stand-in value.
COUNTERS: dict[str, tuple[str, tuple[str, ...]]] = {
    "n_restarts": ("integrator restarts (at switches and same-mode restarts)", METHODS),
    "n_steps": ("IDA time steps", ("fv",)),
    "n_residual_evals": ("IDA residual evaluations", ("fv",)),
    "n_jacobian_evals": ("IDA Jacobian evaluations", ("fv",)),
    "kernel_steps": ("accepted steps of the kernel stepper", ("kernel",)),
    "kernel_rejected_steps": ("rejected steps of the kernel stepper", ("kernel",)),
    "kernel_step_evals": ("step evaluations of the kernel stepper (accepted, rejected and "
                          "root refinements)", ("kernel",)),
    "kernel_newton_iterations": ("Newton iterations of the kernel stepper's mechanics",
                                 ("kernel",)),
}

#: the names a hyperplane Poincaré section may weigh (linear in the mechanical state)
SECTION_NAMES: tuple[str, ...] = ("phi2", "omega2", "omega1", "slip_velocity")

#: the parameters a branch of periodic orbits (or a bifurcation diagram) may follow
CONTINUATION_PARAMETERS: tuple[str, ...] = ("m0", "gamma", "Bi", "h", "F0", "alpha", "beta",
                                            "epsilon", "a_M", "omega_tilde")


def counters_of(method: str) -> tuple[str, ...]:
    """The counters of :data:`COUNTERS` that ``method`` fills, in the table's order."""
    if method not in METHODS:
        raise ValueError(f"method = {method!r} is not allowed: must be one of {METHODS}")
    return tuple(name for name, (_, methods) in COUNTERS.items() if method in methods)
