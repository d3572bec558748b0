"""Physical (SI) parameters, the scales t*, U*, P* and the dimensionless groups of Section 2.

The dimensional model is eqs. (5)–(14) of the paper: the pad (5), the shaft (6), Archard's
wear (7), quasi-static thermoelasticity (8)–(10), (14), heat conduction (9) with the Robin
condition (11), and the friction moment M_t = 2π R1² f(V_w) P with V_w = R1 (φ̇1 − φ̇2).
Derived here again (the paper's list after (14) has misprints, see below):

* (5) divided by k2 R2²: B2/(k2 R2²) φ̈2 + c/k2 φ̇2 + φ2 = 2π R1² f P/(k2 R2²). The time scale
  that makes the first coefficient 1 is **t* = √(B2/k2)/R2** (the paper prints k_z for k2);
  then **2h = c R2² t*/B2**, i.e. h = c R2² t*/(2 B2) = c R2/(2√(k2 B2)) (the paper puts t*
  in the denominator), and ε = 2π R1² P* t*²/B2.
* (6) with t = t* τ: a_M = 2π R1² P* t*²/B1, m0 = M0/(2π R1² P*).
* (8) integrated once with U(0) = 0, U(R1) = U_z, put into (14) at R = R1:
  P = −σ_R(R1) = 2E1α1/(1−2ν) · [R1⁻² ∫₀^R1 T1 R dR − U_z/(2α1(1+ν)R1)], so
  **P* = 2E1α1T0/(1−2ν)**, **U* = 2α1T0(1+ν)R1** and p = ∫₀¹ θ r dr − u_z.
* (9): ω̃ = a1 t*/R1².  (11) divided by λ1T0/R1: Bi = α_T R1/λ1 and
  γ = R1² P*/(λ1 T0 t*) = 2E1α1R1²/(λ1(1−2ν)t*).
* (7): k_z = K_z R1 P*/U*.  Initial speed φ̇1(0) = t* ω1⁰; angles are radians unscaled.
* Friction f(V) = f0 Sgn(V) − f_alpha V + f_beta V³ with V in m/s: F(y) = f(R1 y/t*) gives
  F0 = f0, α = f_alpha R1/t*, β = f_beta (R1/t*)³ (law (22)).
* Forcing h_M(t) = 1 − exp(−(t/t_f)²), h_T = 2 h_M: δ = (t*/t_f)².  τ_end = t_end/t*.

The regularisation width ε0 of (23) stays a numerical setting (dimensionless, in units of the
velocity scale R1/t*); its SI value ε0 R1/t* is recorded as ``si_v_reg``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from shaftpad.model.parameters import (
    ParameterError,
    Parameters,
    _finite,
    _nonnegative,
    _poisson,
    _positive,
)

__all__ = [
    "DIMENSIONAL_VARIABLES",
    "GROUP_FORMULAS",
    "PHYSICAL_GROUPS",
    "Derived",
    "PhysicalParameters",
    "Scales",
    "merge_physical",
    "overridden_groups",
    "split_overrides",
]

#: name of the case-file table holding the SI values
TABLE = "physical"

#: the dimensionless parameters that a [physical] table determines (they may not be given
#: top-level beside it), with the formula each is derived from
GROUP_FORMULAS: dict[str, str] = {
    "epsilon": "2π R1² P* t*² / B2",
    "a_M": "2π R1² P* t*² / B1",
    "Bi": "α_T R1 / λ1",
    "gamma": "2 E1 α1 R1² / (λ1 (1 − 2ν) t*)",
    "h": "c R2² t* / (2 B2)",
    "omega_tilde": "a1 t* / R1²",
    "delta": "(t* / t_forcing)²",
    "m0": "M0 / (2π R1² P*)",
    "k_z": "K_z t* (R1/t*)^m P*^n / U* (K_z R1 P* / U* for m = n = 1)",
    "F0": "f0",
    "alpha": "f_alpha R1 / t*",
    "beta": "f_beta (R1 / t*)³",
    "phi1_0": "φ1(0)",
    "omega1_0": "t* ω1(0)",
    "t_end": "t_end / t*",
    "nu": "ν",
}
PHYSICAL_GROUPS: tuple[str, ...] = tuple(GROUP_FORMULAS)

#: relative difference above which a given group counts as changed (``--set``)
_GROUP_RTOL = 1e-12


def _optional_positive(name: str, value: Any) -> float | None:
    return None if value is None else _positive(name, value)


def _si(check: Callable[[str, Any], Any], units: str, doc: str, default: Any = dataclasses.MISSING
        ) -> Any:
    return field(default=default, metadata={"check": check, "units": units, "doc": doc})


def _derived(name: str, formula: str, value: Callable[[], float]) -> float:
    """``value()``, a quantity derived from the SI inputs; a ParameterError naming it if
    it over- or underflows double precision (an infinite, NaN or vanishing scale)."""
    try:
        result = value()
    except (OverflowError, ZeroDivisionError):
        result = math.inf
    if not math.isfinite(result) or (name.endswith("*") and result == 0.0):
        raise ParameterError(f"the physical parameters give {name} = {formula} = {result}, "
                             "outside double precision: check the SI values and their units")
    return result


@dataclass(frozen=True, slots=True)
class PhysicalParameters:
    """The SI parameters of the dimensional model, eqs. (5)–(14); every value is validated.

    Quantities "per unit length" are per metre of shaft length (the model is plane). A bad
    value raises :class:`~shaftpad.model.parameters.ParameterError` naming the parameter, the value
    and the allowed range.
    """

    R1: float = _si(_positive, "m", "shaft radius (inner radius of the pad)")
    R2: float = _si(_positive, "m", "outer radius of the pad, where springs and damper act")
    E1: float = _si(_positive, "Pa", "Young's modulus of the shaft")
    nu: float = _si(_poisson, "1", "Poisson's ratio of the shaft")
    alpha1: float = _si(_positive, "K-1", "linear thermal expansion coefficient of the shaft")
    lambda1: float = _si(_positive, "W m-1 K-1", "thermal conductivity of the shaft")
    a1: float = _si(_positive, "m2 s-1", "thermal diffusivity of the shaft")
    alpha_T: float = _si(_positive, "W m-2 K-1", "heat transfer coefficient shaft–pad, eq. (11)")
    B1: float = _si(_positive, "kg m", "moment of inertia of the shaft per unit length")
    B2: float = _si(_positive, "kg m", "moment of inertia of the pad per unit length")
    k2: float = _si(_positive, "N m-2", "spring stiffness per unit length (M_s = k2 R2² φ2)")
    c: float = _si(_nonnegative, "N s m-2", "damper coefficient per unit length, eq. (5)")
    M0: float = _si(_finite, "N m m-1", "applied moment per unit length, eq. (6)")
    T0: float = _si(_positive, "K", "pad temperature scale: pad temperature T0 h_T(t)")
    K_z: float = _si(_nonnegative, "Pa-1",
                     "Archard wear constant, eq. (7) (law (4): units m^(1-m) s^(m-1) Pa^-n)")
    f0: float = _si(_nonnegative, "1", "friction coefficient at zero slip, f(0+), eq. (22)")
    f_alpha: float = _si(_finite, "s m-1", "linear coefficient of f(V) = f0 − f_alpha V + …")
    f_beta: float = _si(_nonnegative, "s3 m-3", "cubic coefficient of f(V) = … + f_beta V³")
    t_forcing: float = _si(_positive, "s", "forcing time constant: h_M = 1 − exp(−(t/t_f)²)")
    t_end: float = _si(_positive, "s", "end of the simulated interval")
    phi1_0: float = _si(_finite, "rad", "initial shaft angle", 0.0)
    omega1_0: float = _si(_finite, "rad s-1", "initial shaft angular speed", 0.0)
    T_initial: float | None = _si(_optional_positive, "K",
                                  "initial (reference) shaft temperature, optional", None)

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            try:
                cleaned = f.metadata["check"](f.name, getattr(self, f.name))
            except ParameterError as exc:  # "parameter 'R1' = …" → "physical parameter …"
                raise ParameterError(f"physical {exc}") from None
            object.__setattr__(self, f.name, cleaned)
        if self.R2 <= self.R1:
            raise ParameterError(
                f"physical parameter 'R2' = {self.R2!r} is out of range: must be > R1 = "
                f"{self.R1!r} (the pad surrounds the shaft)"
            )

    @classmethod
    def names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def units(cls) -> dict[str, str]:
        """Name → CF units string."""
        return {f.name: f.metadata["units"] for f in dataclasses.fields(cls)}

    @classmethod
    def describe(cls, name: str) -> str:
        return {f.name: f.metadata["doc"] for f in dataclasses.fields(cls)}[name]

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any], source: str = "arguments"
                     ) -> PhysicalParameters:
        """Build from a mapping, refusing unknown and naming missing keys."""
        unknown = sorted(set(values) - set(cls.names()))
        if unknown:
            raise ParameterError(
                f"unknown physical parameter {unknown[0]!r} in {source}; known: "
                + ", ".join(cls.names())
            )
        required = [f.name for f in dataclasses.fields(cls)
                    if f.default is dataclasses.MISSING and f.name not in values]
        if required:
            raise ParameterError(
                f"physical parameter {required[0]!r} ({cls.describe(required[0])}, "
                f"{cls.units()[required[0]]}) is missing in {source}"
            )
        return cls(**values)

    def as_dict(self) -> dict[str, Any]:
        return {name: getattr(self, name) for name in self.names()}

    def replace(self, **changes: Any) -> PhysicalParameters:
        return self.from_mapping({**self.as_dict(), **changes})

    # --- scales and groups -----------------------------------------------------------------
    def scales(self) -> Scales:
        """t*, U*, P* and the derived conversion factors (see the module docstring); a
        ParameterError naming the scale if the SI values put it outside double precision."""
        t_star = _derived("t*", "sqrt(B2 / k2) / R2",
                          lambda: math.sqrt(self.B2 / self.k2) / self.R2)
        P_star = _derived("P*", "2 E1 α1 T0 / (1 − 2ν)",
                          lambda: 2.0 * self.E1 * self.alpha1 * self.T0 / (1.0 - 2.0 * self.nu))
        U_star = _derived("U*", "2 α1 T0 (1 + ν) R1",
                          lambda: 2.0 * self.alpha1 * self.T0 * (1.0 + self.nu) * self.R1)
        return Scales(t_star=t_star, U_star=U_star, P_star=P_star, T0=self.T0, R1=self.R1)

    def groups(self, wear_m: float = 1.0, wear_n: float = 1.0) -> dict[str, float]:
        """The dimensionless physical parameters of :class:`Parameters` (keys:
        :data:`PHYSICAL_GROUPS`), derived from eqs. (5)–(14); k_z for the wear law (4) with
        exponents ``wear_m``, ``wear_n``: K_z t* (R1/t*)^m (P*)^n / U*. A group that the SI
        values put outside double precision is a ParameterError naming it and its formula."""
        s = self.scales()
        t, R1 = s.t_star, self.R1

        def contact() -> float:  # moment scale of M_t
            return 2.0 * math.pi * R1**2 * s.P_star

        def v() -> float:  # velocity scale of V_w
            return R1 / t

        formulas: dict[str, Callable[[], float]] = {
            "epsilon": lambda: contact() * t**2 / self.B2,
            "a_M": lambda: contact() * t**2 / self.B1,
            "Bi": lambda: self.alpha_T * R1 / self.lambda1,
            "gamma": lambda: 2.0 * self.E1 * self.alpha1 * R1**2
            / (self.lambda1 * (1.0 - 2.0 * self.nu) * t),
            "h": lambda: self.c * self.R2**2 * t / (2.0 * self.B2),
            "omega_tilde": lambda: self.a1 * t / R1**2,
            "delta": lambda: (t / self.t_forcing) ** 2,
            "m0": lambda: self.M0 / contact(),
            "k_z": lambda: self.K_z * R1 * s.P_star / s.U_star * v() ** (wear_m - 1.0)
            * s.P_star ** (wear_n - 1.0),
            "F0": lambda: self.f0,
            "alpha": lambda: self.f_alpha * v(),
            "beta": lambda: self.f_beta * v()**3,
            "phi1_0": lambda: self.phi1_0,
            "omega1_0": lambda: t * self.omega1_0,
            "t_end": lambda: self.t_end / t,
            "nu": lambda: self.nu,
        }
        return {name: _derived(name, GROUP_FORMULAS.get(name, name), formula)
                for name, formula in formulas.items()}

    def derive(self, **numerical: Any) -> Derived:
        """The dimensionless :class:`Parameters` (groups plus ``numerical`` settings such as
        n_cells, rtol, output_step, friction, eps0) and the scales."""
        clash = sorted(set(numerical) & set(PHYSICAL_GROUPS))
        if clash:
            raise ParameterError(
                f"parameter {clash[0]!r} is derived from the physical parameters "
                f"({clash[0]} = {GROUP_FORMULAS[clash[0]]}); give the SI value instead"
            )
        groups = self.groups(*_wear_exponents(numerical))
        try:
            params = Parameters.from_mapping({**groups, **numerical})
        except ParameterError as exc:
            raise ParameterError(f"derived from the physical parameters: {exc}") from None
        return Derived(physical=self, params=params, scales=self.scales())


@dataclass(frozen=True, slots=True)
class Scales:
    """Scales of Section 2: t = t* τ, U_z = U* u_z, P = P* p, T1 = T0 θ, R = R1 r."""

    t_star: float  #: s
    U_star: float  #: m
    P_star: float  #: Pa
    T0: float  #: K
    R1: float  #: m

    @property
    def omega(self) -> float:
        """Angular-speed scale 1/t* [rad s-1]."""
        return 1.0 / self.t_star

    @property
    def velocity(self) -> float:
        """Sliding-velocity scale R1/t* [m s-1] (V_w = R1 w / t*)."""
        return self.R1 / self.t_star

    @property
    def moment(self) -> float:
        """Friction-moment scale 2π R1² P* [N m m-1] (M_t = 2π R1² P* λ)."""
        return 2.0 * math.pi * self.R1**2 * self.P_star

    def as_dict(self) -> dict[str, float]:
        return {"t_star": self.t_star, "U_star": self.U_star, "P_star": self.P_star,
                "T0": self.T0, "R1": self.R1, "omega_scale": self.omega,
                "velocity_scale": self.velocity, "moment_scale": self.moment}


#: units of :meth:`Scales.as_dict`
SCALE_UNITS = {"t_star": "s", "U_star": "m", "P_star": "Pa", "T0": "K", "R1": "m",
               "omega_scale": "rad s-1", "velocity_scale": "m s-1",
               "moment_scale": "N m m-1"}


@dataclass(frozen=True, slots=True)
class Derived:
    """A physical parameter set with its dimensionless :class:`Parameters` and scales."""

    physical: PhysicalParameters
    params: Parameters
    scales: Scales


def _wear_exponents(values: Mapping[str, Any]) -> tuple[float, float]:
    """(m, n) of the wear law (4) given in ``values`` (default 1, 1), validated."""
    return tuple(float(Parameters.check_value(name, values.get(name, 1.0)))  # type: ignore
                 for name in ("wear_m", "wear_n"))


# --- case files ----------------------------------------------------------------------------


def merge_physical(values: Mapping[str, Any], physical: PhysicalParameters,
                   path: str | Path) -> dict[str, Any]:
    """The flat name → value mapping of a case file with a ``[physical]`` table.

    ``values`` are the case's top-level values (without the table); the groups derived from
    ``physical`` are merged with them. A derived (dimensionless physical) parameter given
    top-level as well is an error. Called by :func:`shaftpad.model.casefile.load_case`.
    """
    clash = sorted(set(values) & set(PHYSICAL_GROUPS))
    if clash:
        raise ParameterError(
            f"case file '{path}': '{clash[0]}' cannot be given beside a [{TABLE}] table: it "
            f"is derived ({clash[0]} = {GROUP_FORMULAS[clash[0]]}); set the SI value in "
            f"[{TABLE}] instead"
        )
    return {**physical.groups(*_wear_exponents(values)), **values}


def split_overrides(overrides: Mapping[str, Any], physical: PhysicalParameters | None,
                    source: str = "--set") -> tuple[PhysicalParameters | None, dict[str, Any]]:
    """Apply the SI inputs among ``overrides`` (``--set R1=0.025``) to ``physical``.

    Returns the changed physical parameters (the groups are then derived again from
    (5)–(14)) and the remaining, dimensionless overrides. For a case with a [physical]
    table every name of that table is an SI input, also ``t_end``, ``phi1_0`` and
    ``omega1_0`` (in s, rad, rad s-1, as in the table); for a case without one, a name
    that is only an SI input is refused with a :class:`ParameterError` naming ``source``.
    """
    si_names = set(PhysicalParameters.names())
    if physical is None:
        only_si = [n for n in overrides if n in si_names and n not in Parameters.names()]
        if only_si:
            name = only_si[0]
            raise ParameterError(
                f"{source} {name}={overrides[name]!r}: '{name}' "
                f"[{PhysicalParameters.units()[name]}] is an SI input of a [{TABLE}] table, "
                "and this case has none; set the dimensionless parameters instead "
                "(`shaftpad params`)")
        return None, dict(overrides)
    si = {n: v for n, v in overrides.items() if n in si_names}
    rest = {n: v for n, v in overrides.items() if n not in si_names}
    if si:
        try:
            physical = physical.replace(**si)
        except ParameterError as exc:
            raise ParameterError(f"{source}: {exc}") from None
    return physical, rest


# --- the dimensional companions of the output variables --------------------------------

#: companion → (dimensionless source, scale attribute of :class:`Scales`, units, long_name)
DIMENSIONAL_VARIABLES: dict[str, tuple[str, str, str, str]] = {
    "time_s": ("tau", "t_star", "s", "time since the start of the motion"),
    "radius_si": ("r", "R1", "m", "radius (cell centre)"),
    "omega1_si": ("omega1", "omega", "rad s-1", "shaft angular speed"),
    "omega2_si": ("omega2", "omega", "rad s-1", "pad angular speed"),
    "slip_velocity_si": ("slip_velocity", "velocity", "m s-1",
                         "sliding velocity at the contact surface, R1 (dφ1/dt − dφ2/dt)"),
    "pressure_si": ("pressure", "P_star", "Pa", "contact pressure"),
    "wear_si": ("wear", "U_star", "m", "pad wear (radial depth worn)"),
    "friction_moment": ("friction_force", "moment", "N m m-1",
                        "friction moment on the pad per unit length, M_t = 2π R1² f P"),
    "temperature_rise_surface": ("theta_surface", "T0", "K",
                                 "shaft surface temperature rise above its initial value"),
    "event_time_s": ("event_time", "t_star", "s", "time of a mode switch"),
    "von_mises_max_si": ("von_mises_max", "P_star", "Pa",
                         "maximum over r of the von Mises stress"),
}


def overridden_groups(values: Mapping[str, Any], physical: PhysicalParameters) -> list[str]:
    """The dimensionless groups whose value in ``values`` (a parameter mapping, e.g. a file's
    attributes) differs from the one ``physical`` derives, in the order of
    :meth:`PhysicalParameters.groups` (after a ``--set`` of a group, say: for it the SI inputs
    do not apply)."""
    changed = []
    for name, value in physical.groups(*_wear_exponents(values)).items():
        have = values.get(name)
        if have is None:
            continue
        if not np.isclose(float(have), value, rtol=_GROUP_RTOL, atol=0.0):
            changed.append(name)
    return changed
