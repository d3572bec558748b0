"""The SI view of a result file: dimensional companions of its main variables and the SI
global attributes of a case with a ``[physical]`` table (the scales of Section 2, from
:mod:`shaftpad.model.units`).

A companion is the dimensionless variable times its scale
(:data:`~shaftpad.model.units.DIMENSIONAL_VARIABLES`: ``time_s`` = t* τ, ``pressure_si`` =
P* p, …). The fields on (tau, r), θ and the stresses, are not stored again: their comment
names the scale attribute (T1 = T0 θ; σ in units of P*) and :func:`temperature` derives θ
in K.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import xarray as xr

from shaftpad.io.provenance import parameters_doc
from shaftpad.model.units import (
    DIMENSIONAL_VARIABLES,
    PHYSICAL_GROUPS,
    SCALE_UNITS,
    PhysicalParameters,
    overridden_groups,
)

__all__ = ["STRESS_FIELDS_ON_R", "add_dimensional", "dimensional_attrs", "temperature"]

#: the stress fields on (tau, r), whose Pa values are si_P_star times them (not stored again)
STRESS_FIELDS_ON_R = ("sigma_r", "sigma_phi", "sigma_z", "von_mises")


def _companion(ds: xr.Dataset, source: str, factor: float, units: str, long_name: str
               ) -> xr.DataArray:
    da = ds[source] * factor
    da.attrs = {"long_name": long_name, "units": units,
                "description": f"{source} times {factor:.10g} {units}"}
    return da


def add_dimensional(ds: xr.Dataset, physical: PhysicalParameters | None) -> xr.Dataset:
    """``ds`` with dimensional companions of its main variables and both parameter sets.

    Adds :data:`DIMENSIONAL_VARIABLES` (``time_s`` and ``radius_si`` as coordinates), and
    ``temperature_surface`` [K] if ``T_initial`` is given (the stress fields on (tau, r),
    like θ, get a comment naming their scale ``si_P_star`` instead of a copy); the attributes
    gain every physical parameter as ``si_<name>``, the scales as ``si_<scale>``,
    ``si_units`` (name=units pairs), ``si_parameters_doc`` (one ``name [units]: meaning``
    line each) and
    ``si_groups_overridden`` (groups in ``ds`` that differ from those derived, e.g. after
    ``--set``: for them the ``si_`` values do not apply). The field θ(r, τ) is not stored
    again in K: its scale is ``si_T0`` (T1 = T0 θ, Section 2) and :func:`temperature`
    derives it. ``physical=None`` returns ``ds`` unchanged.
    """
    if physical is None:
        return ds
    scales = physical.scales()
    out = ds.copy()
    coords = {}
    for name, (source, scale, units, long_name) in DIMENSIONAL_VARIABLES.items():
        if source not in out.variables:
            continue
        da = _companion(out, source, getattr(scales, scale), units, long_name)
        if source in ("tau", "r"):
            coords[name] = (source, da.values, da.attrs)
        else:
            out[name] = da
    out = out.assign_coords(coords)
    if physical.T_initial is not None and "theta_surface" in out.variables:
        out["temperature_surface"] = physical.T_initial + scales.T0 * out["theta_surface"]
        out["temperature_surface"].attrs = {"long_name": "shaft surface temperature",
                                            "units": "K",
                                            "description": "T_initial + T0 theta_surface"}
    if "theta" in out.variables:
        out["theta"].attrs["comment"] = (
            "in kelvin: temperature rise si_T0 * theta, temperature si_T_initial + si_T0 * "
            "theta (global attributes; T1 = T0 θ)")
    for name in STRESS_FIELDS_ON_R:  # like θ, stored once: the scale is si_P_star
        if name in out.variables:
            out[name].attrs["comment"] = f"in Pa: si_P_star * {name} (global attribute)"
    out.attrs.update(dimensional_attrs(ds.attrs, physical))
    return out


def dimensional_attrs(attrs: Mapping[str, Any], physical: PhysicalParameters,
                      varied: Sequence[str] = ()) -> dict[str, Any]:
    """The SI global attributes of a file whose parameters are ``attrs``: every physical
    input as ``si_<name>``, the scales as ``si_<scale>``, ``si_units``, ``si_parameters_doc``
    and ``si_groups_overridden`` (the groups that differ from those derived, and those in
    ``varied``, e.g. swept: for them the ``si_`` values do not apply)."""
    scales = physical.scales()
    units = PhysicalParameters.units()
    out = {f"si_{k}": ("" if v is None else v) for k, v in physical.as_dict().items()}
    out.update({f"si_{k}": v for k, v in scales.as_dict().items() if f"si_{k}" not in out})
    out["si_v_reg"] = attrs.get("eps0", float("nan")) * scales.velocity
    all_units = {**units, **SCALE_UNITS, "v_reg": "m s-1"}
    out["si_units"] = "; ".join(f"{k}={u}" for k, u in all_units.items())
    out["si_parameters_doc"] = parameters_doc(PhysicalParameters)
    overridden = overridden_groups(attrs, physical)
    overridden += [n for n in varied if n in PHYSICAL_GROUPS and n not in overridden]
    out["si_groups_overridden"] = " ".join(overridden)
    return out


def temperature(ds: xr.Dataset, rise: bool = False) -> xr.DataArray:
    """The shaft temperature θ(r, τ) of an SI result in K, derived from ``theta``.

    T1 = T0 θ is the rise above the initial temperature (Section 2); the temperature is
    T_initial + T0 θ (``rise=True``, or no ``T_initial`` in the case, gives the rise). Read
    from the attributes ``si_T0`` and ``si_T_initial`` that :func:`add_dimensional` writes.
    """
    if "si_T0" not in ds.attrs:
        raise ValueError("the Dataset has no attribute 'si_T0': not the result of an SI case")
    t_initial = ds.attrs.get("si_T_initial", "")
    absolute = not rise and t_initial != ""
    da = float(ds.attrs["si_T0"]) * ds["theta"] + (float(t_initial) if absolute else 0.0)
    da.attrs = {"long_name": "shaft temperature" if absolute
                else "shaft temperature rise above its initial value", "units": "K"}
    return da.rename("temperature" if absolute else "temperature_rise")
