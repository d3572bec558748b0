"""The dimensionless parameter set of the shaft–pad model and the case files that give it.

The names are an interface: they are the keys of a case file (read by
:mod:`shaftpad.model.casefile`), the ``NAME`` of ``--set NAME=VALUE``, the global attributes
of every netCDF output and the keyword arguments of :class:`Parameters`. Defaults are the
paper's (Section 3, "The following parameters are fixed"): ε = 1, a_M = 1, Bi = 1, γ = 20,
h = 0.05, ω̃ = 0.1, δ = 10, F0 = α = β = 0.3, ε0 = 1e-4, and the acceleration case m0 = 0.5,
φ̇1(0) = 0.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import math
import numbers
import sys
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

__all__ = [
    "CaseFileError",
    "ParameterError",
    "Parameters",
    "abbreviate",
    "parse_assignment",
    "parse_toml",
    "parse_value",
]

FRICTION_MODELS = ("hybrid", "regularized")
#: the axial conditions of the shaft's stresses (:mod:`shaftpad.model.stresses`)
AXIAL_CONDITIONS = ("plane_strain", "free_ends")


class ParameterError(ValueError):
    """A parameter is unknown, of the wrong type or outside its allowed range."""


class CaseFileError(ParameterError):
    """A case file cannot be read or parsed; the message names the file."""


# --- validators: each returns the cleaned value or raises ParameterError ------------------


def _is_real(value: Any) -> bool:
    """A Python or numpy real number, but not a bool (numpy's bool is no ``numbers.Real``)."""
    if type(value) is float or type(value) is int:  # (the common case, without the ABC)
        return True
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _number(name: str, value: Any) -> float:
    if not _is_real(value):
        raise ParameterError(
            f"parameter '{name}' = {value!r} has type {type(value).__name__}: must be a number"
        )
    value = float(value)
    if not math.isfinite(value):
        raise ParameterError(
            f"parameter '{name}' = {value!r} is not finite: must be a finite number"
        )
    return value


def _positive(name: str, value: Any) -> float:
    value = _number(name, value)
    if value <= 0.0:
        raise ParameterError(f"parameter '{name}' = {value!r} is out of range: must be > 0")
    return value


def _nonnegative(name: str, value: Any) -> float:
    value = _number(name, value)
    if value < 0.0:
        raise ParameterError(f"parameter '{name}' = {value!r} is out of range: must be >= 0")
    return value


def _finite(name: str, value: Any) -> float:
    return _number(name, value)


def _rtol(name: str, value: Any) -> float:
    value = _number(name, value)
    if not 1e-13 <= value <= 1e-2:
        raise ParameterError(
            f"parameter '{name}' = {value!r} is out of range: must be in [1e-13, 1e-2]"
        )
    return value


#: the allowed range of each validator in words, as `shaftpad params` prints it
RANGES: dict[Callable[[str, Any], Any], str] = {
    _positive: "> 0",
    _nonnegative: ">= 0",
    _finite: "any finite number",
    _rtol: "[1e-13, 1e-2]",
}


def _integer(lo: int, hi: int) -> Callable[[str, Any], int]:
    def check(name: str, value: Any) -> int:
        if type(value) is int or (isinstance(value, numbers.Integral)
                                  and not isinstance(value, bool)):
            value = int(value)
        elif _is_real(value) and math.isfinite(value) and float(value).is_integer():
            value = int(value)
        else:
            raise ParameterError(
                f"parameter '{name}' = {value!r} must be an integer in [{lo}, {hi}]"
            )
        if not lo <= value <= hi:
            raise ParameterError(
                f"parameter '{name}' = {value!r} is out of range: "
                f"must be an integer in [{lo}, {hi}]"
            )
        return value

    RANGES[check] = f"integer in [{lo}, {hi}]"
    return check


def _choice(options: tuple[str, ...]) -> Callable[[str, Any], str]:
    """A validator for a value that must be one of ``options`` (strings)."""

    def check(name: str, value: Any) -> str:
        if not isinstance(value, str) or value not in options:
            allowed = ", ".join(repr(m) for m in options)
            raise ParameterError(
                f"parameter '{name}' = {value!r} is not allowed: must be one of {allowed}"
            )
        return str(value)

    RANGES[check] = " or ".join(repr(m) for m in options)
    return check


_friction = _choice(FRICTION_MODELS)
_axial = _choice(AXIAL_CONDITIONS)


def _poisson(name: str, value: Any) -> float:
    value = _finite(name, value)
    if not -1.0 < value < 0.5:
        raise ParameterError(f"parameter '{name}' = {value!r} is out of range: must be in "
                             "(-1, 0.5) (1 − 2ν > 0 in P*)")
    return value


RANGES[_poisson] = "(-1, 0.5)"


def _wear_exponent(name: str, value: Any) -> float:
    value = _number(name, value)
    if value < 1.0:
        raise ParameterError(
            f"parameter '{name}' = {value!r} is out of range: must be >= 1 (below 1 the wear "
            "rate's derivative is infinite at zero slip or pressure)"
        )
    return value


RANGES[_wear_exponent] = ">= 1"


def _param(default: Any, check: Callable[[str, Any], Any], doc: str, units: str = "1",
           allowed: str | None = None) -> Any:
    """A field whose metadata holds its validator, meaning, units and allowed range."""
    return field(default=default, metadata={"check": check, "doc": doc, "units": units,
                                            "range": allowed or RANGES[check]})


@dataclass(frozen=True, slots=True)
class Parameters:
    """An immutable, validated parameter set (all quantities dimensionless).

    Physical parameters of eqs. (15)–(23) and the numerical settings of the solvers.
    Every value is checked on construction; a bad one raises :class:`ParameterError`
    naming the parameter, the value and the allowed range.

    Examples
    --------
    >>> p = Parameters(m0=0.0, omega1_0=4.0, t_end=40.0)
    >>> p.replace(k_z=0.1).k_z
    0.1
    """

    epsilon: float = _param(1.0, _positive, "pad coupling ε = P* t*² 2π R1² / B2, eq. (15)")
    a_M: float = _param(1.0, _positive, "shaft coupling a_M = P* t*² 2π R1² / B1, eq. (16)")
    Bi: float = _param(1.0, _positive, "Biot number Bi = α_T R1 / λ1, eq. (11)")
    gamma: float = _param(20.0, _nonnegative, "thermomechanical parameter γ, eq. (11)")
    h: float = _param(0.05, _nonnegative, "pad damping ratio h, eq. (15)")
    omega_tilde: float = _param(0.1, _positive, "time-scale ratio ω̃ = t* a1 / R1², eq. (9)")
    delta: float = _param(10.0, _positive, "forcing rate δ: h_M = 1 - exp(-δ τ²), h_T = 2 h_M")
    m0: float = _param(0.5, _finite, "applied moment m0, eq. (16)")
    k_z: float = _param(0.01, _nonnegative, "wear constant k_z, eq. (18)")
    wear_m: float = _param(
        1.0, _wear_exponent,
        "slip exponent m of the wear law (4), u̇_z = k_z e^(κθ_s) |w|^m p^n (>= 1: below, "
        "the rate's derivative is infinite at w = 0, which the Jacobian cannot hold)")
    wear_n: float = _param(
        1.0, _wear_exponent,
        "pressure exponent n of the wear law (4) (>= 1: below, the rate's derivative is "
        "infinite at p = 0, where contact begins and ends)")
    wear_kappa: float = _param(
        0.0, _finite, "temperature coefficient κ of the wear law (4): k_z e^(κ θ_s)")
    F0: float = _param(0.3, _nonnegative, "static friction level F0, eq. (22)")
    alpha: float = _param(0.3, _finite, "linear friction coefficient α, eq. (22)")
    beta: float = _param(0.3, _nonnegative, "cubic friction coefficient β, eq. (22)")
    eps0: float = _param(1e-4, _positive, "regularisation width ε0 of Sgn, eq. (23)",
                         allowed="(0, 1)")
    phi1_0: float = _param(0.0, _finite, "initial shaft angle φ1(0), eq. (16)")
    omega1_0: float = _param(0.0, _finite, "initial shaft speed φ̇1(0), eq. (16)")
    t_end: float = _param(60.0, _positive, "end of the simulated interval τ_end")
    n_cells: int = _param(40, _integer(3, 100_000), "finite-volume cells in r")
    rtol: float = _param(1e-6, _rtol, "relative tolerance of the time integrator")
    atol: float = _param(1e-8, _positive, "absolute tolerance of the time integrator")
    output_step: float = _param(0.01, _positive, "spacing of the uniform output grid in τ",
                                allowed="> 0 and <= t_end")
    friction: Literal["hybrid", "regularized"] = _param(
        "hybrid", _friction, "friction model: 'hybrid' (stick/slip modes) or 'regularized' (23)"
    )
    nu: float = _param(0.3, _poisson, "Poisson's ratio ν of the shaft, for its stresses "
                       "(eq. (14) and its hoop and axial companions)")
    axial: Literal["plane_strain", "free_ends"] = _param(
        "plane_strain", _axial,
        "axial condition of the stresses: 'plane_strain' (ε_z = 0, eq. (14)) or 'free_ends' "
        "(uniform ε_z, zero axial force)")
    max_events: int = _param(10_000, _integer(1, 10_000_000), "maximum number of mode switches")
    max_steps: int = _param(
        1_000_000, _integer(1, 1_000_000_000),
        "maximum number of solver steps (IDA or kernel) over the whole run"
    )

    def __post_init__(self) -> None:
        for name, check in _checks(type(self)):
            object.__setattr__(self, name, check(name, getattr(self, name)))
        if self.output_step > self.t_end:
            raise ParameterError(
                f"parameter 'output_step' = {self.output_step!r} is out of range: "
                f"must be <= t_end = {self.t_end!r}"
            )
        if self.eps0 >= 1.0:
            raise ParameterError(
                f"parameter 'eps0' = {self.eps0!r} is out of range: must be in (0, 1)"
            )

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """All parameter names, in declaration order."""
        return tuple(name for name, _ in _checks(cls))

    @classmethod
    def describe(cls, name: str) -> str:
        """One-line description of parameter ``name``."""
        return {f.name: f.metadata["doc"] for f in dataclasses.fields(cls)}[name]

    @classmethod
    def unknown(cls, name: str, source: str) -> ParameterError:
        """The error for ``name``, which is no parameter: the nearest name as a suggestion
        (the same letters without case or underscores, else the closest spelling), then
        every known name."""
        names = cls.names()
        plain = {n.lower().replace("_", ""): n for n in names}
        near = plain.get(name.lower().replace("_", "")) or next(
            iter(difflib.get_close_matches(name, names, n=1, cutoff=0.6)), None)
        hint = f" (did you mean {near!r}?)" if near else ""
        return ParameterError(f"unknown parameter {name!r} in {source}{hint}; known "
                              "parameters: " + ", ".join(names))

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any], source: str = "arguments") -> Parameters:
        """Build from a mapping, refusing unknown keys by name."""
        names = _name_set(cls)
        if not names.issuperset(values):
            raise cls.unknown(sorted(set(values) - names)[0], source)
        return cls(**values)

    @classmethod
    def check_value(cls, name: str, value: Any, source: str = "arguments") -> Any:
        """The cleaned ``value`` of parameter ``name`` alone (no cross-field checks)."""
        checks = {f.name: f.metadata["check"] for f in dataclasses.fields(cls)}
        if name not in checks:
            raise cls.unknown(name, source)
        try:
            return checks[name](name, value)
        except ParameterError as exc:
            raise ParameterError(f"{source}: {exc}") from None

    def replace(self, **changes: Any) -> Parameters:
        """A copy with some values changed (validated again)."""
        return self.from_mapping({**self.as_dict(), **changes})

    def as_dict(self) -> dict[str, Any]:
        """Name → value for every parameter and numerical setting."""
        return {name: getattr(self, name) for name in self.names()}


@functools.cache
def _checks(cls: type[Parameters]) -> tuple[tuple[str, Callable[[str, Any], Any]], ...]:
    """(name, validator) of every field of ``cls``, in declaration order (read once)."""
    return tuple((f.name, f.metadata["check"]) for f in dataclasses.fields(cls))


@functools.cache
def _name_set(cls: type[Parameters]) -> frozenset[str]:
    """The parameter names of ``cls`` as a set, for the unknown-key check."""
    return frozenset(cls.names())


def abbreviate(text: str, keep: int = 24) -> str:
    """``text`` quoted, or its two ends and its length when it is longer than 2 ``keep``."""
    if len(text) <= 2 * keep:
        return repr(text)
    return f"'{text[:keep]}…{text[-keep:]}' ({len(text)} characters)"


def parse_toml(text: str, source: str) -> dict[str, Any]:
    """``tomllib.loads(text)``, with every way it can fail as one ParameterError naming
    ``source``; TOMLDecodeError is re-raised for the caller to word."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        raise
    except RecursionError:
        raise ParameterError(
            f"{source} nests arrays or tables too deeply to parse: parameters are numbers or "
            "strings, flat 'name = value' pairs") from None
    except ValueError:  # an integer beyond Python's int-string conversion limit
        limit = sys.get_int_max_str_digits()
        raise ParameterError(
            f"{source} has an integer of more than {limit} digits: integers must have at "
            f"most {limit} digits") from None


def parse_assignment(text: str) -> tuple[str, Any]:
    """Parse ``NAME=VALUE`` from the command line (``--set``).

    VALUE is read as a TOML value (``0.1``, ``40``, ``"hybrid"``); a bare word that is not
    valid TOML is taken as a string. Nothing is evaluated as Python.
    """
    name, sep, raw = text.partition("=")
    name, raw = name.strip(), raw.strip()
    if not sep or not name or not raw:
        raise ParameterError(f"--set expects NAME=VALUE, got {abbreviate(text)}")
    return name, parse_value(raw, source=f"--set {name}={abbreviate(raw)}")


def parse_value(text: str, source: str | None = None) -> Any:
    """A command-line value: TOML (``0.1``, ``40``, ``"hybrid"``, ``[1, 2]``), or a bare word
    that is not valid TOML taken as a string. Nothing is evaluated as Python.

    ParameterError naming ``source`` (default: the value) if it nests too deeply or holds an
    integer too long to convert.
    """
    try:
        return parse_toml(f"v = {text}", source or f"value {abbreviate(text)}")["v"]
    except tomllib.TOMLDecodeError:
        return text
