"""What the figures write on a result: axis labels with the paper's symbols, legend labels
that tell runs apart, and the SI view of a result (:func:`si_view`), from Datasets only.

Symbols (paper, Section 2): τ time, ω1 = φ̇1 and ω2 = φ̇2 the speeds (15)–(16), w the slip
velocity, p the contact pressure (13), u_z the wear (14), θ(r, τ) the temperature (9),
λ = F(w) p the friction force (22); in SI: t, ω, V_w, P, U_z, M_t, R and T in K.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
import xarray as xr

from shaftpad.io.dimensional import temperature
from shaftpad.model.modes import FLAG_VALUES, Mode
from shaftpad.model.parameters import ParameterError, Parameters

__all__ = ["LABELS", "PARAMETER_SYMBOLS", "SI_LABELS", "SI_PARAMETERS", "UNITS",
           "check_result", "contact_loss_times", "is_si", "run_labels", "si_view"]

#: axis labels with the paper's symbols (mathtext)
LABELS: dict[str, str] = {
    "tau": r"$\tau$",
    "omega": r"$\omega_1 = \dot{\varphi}_1$,  $\omega_2 = \dot{\varphi}_2$",
    "omega1": r"$\omega_1 = \dot{\varphi}_1$",
    "omega2": r"$\omega_2 = \dot{\varphi}_2$",
    "phi2": r"$\varphi_2$",
    "slip_velocity": r"$w = \dot{\varphi}_1 - \dot{\varphi}_2$",
    "pressure": r"$p$",
    "wear": r"$u_z$",
    "theta": r"$\theta(r, \tau)$",
    "theta_surface": r"$\theta(1, \tau)$",
    "friction_force": r"$\lambda = F(w)\,p$",
    "r": r"$r$",
    "stick_bound": r"$\pm F_0\,p$",
    "t": r"$\tau$",  # the time symbol in texts such as "τ_c = 5.1"
    "t_unit": "",
}

#: the labels of a result drawn in SI units (:func:`si_view`), Section 2's dimensional names
SI_LABELS: dict[str, str] = {
    "tau": r"$t$ [s]",
    "omega": r"$\omega_1 = \dot{\varphi}_1$,  $\omega_2 = \dot{\varphi}_2$ [rad/s]",
    "omega1": r"$\omega_1 = \dot{\varphi}_1$ [rad/s]",
    "omega2": r"$\omega_2 = \dot{\varphi}_2$ [rad/s]",
    "phi2": r"$\varphi_2$ [rad]",
    "slip_velocity": r"$V_w = R_1(\dot{\varphi}_1 - \dot{\varphi}_2)$ [m/s]",
    "pressure": r"$P$ [MPa]",
    "wear": r"$U_z$ [µm]",
    "theta": r"$T(R, t)$ [K]",
    "theta_surface": r"$T(R_1, t)$ [K]",
    "friction_force": r"$M_t = 2\pi R_1^2 f P$ [N m/m]",
    "r": r"$R$ [mm]",
    "stick_bound": r"$\pm 2\pi R_1^2 f_0 P$",
    "t": r"$t$",
    "t_unit": " s",
}

#: the ``units`` of :func:`figure_for_kind`: "si" draws :func:`si_view` of each result
UNITS = ("dimensionless", "si")

#: variable drawn → (SI companion of :func:`shaftpad.io.dimensional.add_dimensional`, factor
#: from its SI unit to the unit drawn)
_SI_DRAWN: dict[str, tuple[str, float]] = {
    "omega1": ("omega1_si", 1.0), "omega2": ("omega2_si", 1.0),
    "slip_velocity": ("slip_velocity_si", 1.0), "pressure": ("pressure_si", 1e-6),
    "wear": ("wear_si", 1e6), "friction_force": ("friction_moment", 1.0),
}

def _require(ds: xr.Dataset, names: Sequence[str]) -> None:
    missing = [n for n in names if n not in ds.variables]
    if missing:
        raise ParameterError(
            f"the Dataset has no variable(s) {missing}: not a shaftpad result "
            "(see shaftpad.io.dataset.VARIABLES)"
        )


def is_si(ds: xr.Dataset) -> bool:
    """Whether ``ds`` is the result of a case with a [physical] table (has SI companions)."""
    return "time_s" in ds.variables and "si_T0" in ds.attrs


def si_view(ds: xr.Dataset) -> xr.Dataset:
    """``ds`` with the drawn variables in SI units, for the figures of this module.

    Time in s, ω in rad/s, the sliding velocity in m/s, p in MPa, u_z in µm, the friction
    moment in N m/m, r in mm, and θ as the temperature in K
    (:func:`shaftpad.io.dimensional.temperature`: T_initial + T0 θ, or the rise T0 θ when the
    case gives no T_initial), from the SI companions of an SI result (Section 2's scales).
    ParameterError if ``ds`` has none.
    """
    if not is_si(ds):
        raise ParameterError("the result has no SI companions (time_s, si_T0): it is not "
                             "from a case with a [physical] table; draw it with units "
                             "'dimensionless'")
    out = ds.copy()
    for name, (companion, factor) in _SI_DRAWN.items():
        if companion in ds.variables:
            out[name] = ds[companion] * factor
    if "friction_force" in ds.variables and "pressure" in ds.variables:
        out["stick_bound"] = (float(ds.attrs.get("F0", np.nan)) * ds["pressure"]
                              * float(ds.attrs["si_moment_scale"]))
    if "theta" in ds.variables:
        out["theta"] = temperature(ds)
    surface = ("temperature_surface" if "temperature_surface" in ds.variables
               else "temperature_rise_surface")
    if surface in ds.variables:
        out["theta_surface"] = ds[surface]
    out = out.assign_coords(tau=("tau", ds["time_s"].values),
                            r=("r", ds["r"].values * float(ds.attrs["si_R1"]) * 1e3))
    if "event_time_s" in ds.variables:
        out["event_time"] = ds["event_time_s"]
    out.attrs["plot_units"] = "si"
    return out


def _labels(ds: xr.Dataset) -> dict[str, str]:
    """The axis labels of ``ds``: :data:`SI_LABELS` for an :func:`si_view`, else
    :data:`LABELS`."""
    if ds.attrs.get("plot_units") != "si":
        return LABELS
    if ds.attrs.get("si_T_initial", "") == "":  # θ is drawn as the rise T0 θ
        return {**SI_LABELS, "theta": r"$T - T_\mathrm{initial}$ [K]",
                "theta_surface": r"$T(R_1, t) - T_\mathrm{initial}$ [K]"}
    return SI_LABELS


def _baseline(ds: xr.Dataset) -> float:
    """The temperature θ starts from: 0, or T_initial [K] in an :func:`si_view`."""
    if ds.attrs.get("plot_units") == "si" and ds.attrs.get("si_T_initial", "") != "":
        return float(ds.attrs["si_T_initial"])
    return 0.0


def check_result(ds: xr.Dataset, source: str = "the Dataset") -> xr.Dataset:
    """``ds`` if its mode codes are shaftpad's flag values; ParameterError naming them if not.

    A file from elsewhere can hold any integers in ``mode``; without this check a figure
    would fail deep inside with a bare ValueError.
    """
    allowed = ", ".join(f"{v} {Mode(v).label}" for v in FLAG_VALUES)
    for name in ("mode", "event_mode_before", "event_mode_after"):
        if name not in ds.variables:
            continue
        values = np.asarray(ds[name].values, dtype=float)
        bad = values[~np.isin(values, FLAG_VALUES)]
        if bad.size:
            raise ParameterError(f"{source}: variable '{name}' holds {bad[0]:g}: the modes of "
                                 f"a shaftpad result are {allowed}")
    return ds


def contact_loss_times(ds: xr.Dataset) -> list[float]:
    """Times of the switches into the separated mode (p → 0, contact lost)."""
    if "event_time" not in ds.variables or ds.sizes.get("event", 0) == 0:
        return []
    after = ds["event_mode_after"].values.astype(int)
    before = ds["event_mode_before"].values.astype(int)
    mask = (after == Mode.SEPARATED) & (before != Mode.SEPARATED)
    return ds["event_time"].values[mask].astype(float).tolist()


def run_labels(datasets: Sequence[xr.Dataset]) -> list[str]:
    """Legend labels that tell the runs apart: the parameters whose values differ.

    Two runs differing only in k_z give ``"$k_z$ = 0.01"`` and ``"$k_z$ = 0.1"`` (symbols
    as mathtext, :data:`PARAMETER_SYMBOLS`); runs that
    differ in nothing are told apart by their ``method`` or their position.
    """
    if len(datasets) == 1:
        return [_describe(datasets[0], ["k_z"])]
    names = [f.name for f in dataclasses.fields(Parameters)
             if all(f.name in ds.attrs for ds in datasets)]
    differ = [n for n in names
              if len({str(ds.attrs[n]) for ds in datasets}) > 1 and n not in ("t_end",)]
    if not differ:
        methods = [str(ds.attrs.get("method", "")) for ds in datasets]
        if len(set(methods)) == len(methods):
            return methods
        return [f"run {k + 1}" for k in range(len(datasets))]
    return [_describe(ds, differ[:3]) for ds in datasets]


#: display symbols (mathtext) of the parameters most often told apart in a legend
PARAMETER_SYMBOLS: dict[str, str] = {
    "k_z": r"$k_z$", "m0": r"$m_0$", "omega1_0": r"$\dot{\varphi}_1(0)$",
    "phi1_0": r"$\varphi_1(0)$", "epsilon": r"$\varepsilon$", "a_M": r"$a_M$", "Bi": "Bi",
    "gamma": r"$\gamma$", "h": r"$h$", "omega_tilde": r"$\tilde{\omega}$",
    "delta": r"$\delta$", "F0": r"$F_0$", "alpha": r"$\alpha$", "beta": r"$\beta$",
    "eps0": r"$\varepsilon_0$",
}


#: parameter → (its SI attribute, symbol, unit): what an SI figure shows instead of the
#: dimensionless value
SI_PARAMETERS: dict[str, tuple[str, str, str]] = {
    "k_z": ("si_K_z", r"$K_z$", r"Pa$^{-1}$"), "m0": ("si_M0", r"$M_0$", "N m/m"),
    "omega1_0": ("si_omega1_0", r"$\dot{\varphi}_1(0)$", "rad/s"),
}


def _parameter_text(ds: xr.Dataset, name: str) -> str:
    """``symbol = value``: in SI (:data:`SI_PARAMETERS`) on an :func:`si_view`, else the
    dimensionless parameter."""
    si = SI_PARAMETERS.get(name)
    if ds.attrs.get("plot_units") == "si" and si is not None and si[0] in ds.attrs:
        return f"{si[1]} = {_fmt(ds.attrs[si[0]])} {si[2]}"
    return f"{PARAMETER_SYMBOLS.get(name, name)} = {_fmt(ds.attrs[name])}"


def _describe(ds: xr.Dataset, names: Sequence[str]) -> str:
    parts = [_parameter_text(ds, n) for n in names if n in ds.attrs]
    return ", ".join(parts) if parts else str(ds.attrs.get("method", "run"))


def _fmt(value: object) -> str:
    if isinstance(value, float | np.floating):
        return f"{float(value):g}"
    return str(value)
