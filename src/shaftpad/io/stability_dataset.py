"""The Dataset of a stability map (:mod:`shaftpad.analysis.stability.stability_map`): the
paper's case (Section 3) and the stability of the stationary states (24)–(25) over (m0, γ),
and the simulations that check it.

Coordinates ``m0`` and ``gamma``; ``case`` with CF flags (:data:`CASE_MEANINGS`); the counts
of states and of unstable states; the fastest sliding state's speed and stability; and
``stick_slip_expected`` where no state is stable. :func:`with_checks` adds the check runs
on dimension ``check``. All dimensionless.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import xarray as xr

from shaftpad.io.provenance import file_attrs, python_history
from shaftpad.model.parameters import Parameters

__all__ = ["CASE_MEANINGS", "TITLE", "map_dataset", "with_checks"]

TITLE = "stability map of the stationary states (24)-(25)"

#: the flag meanings of ``case``: the paper's cases 0 (none) to 4
CASE_MEANINGS = ("no_stationary_state one_sliding_state_rising_friction three_states "
                 "stick_state_only one_sliding_state_falling_friction")

_ONE = {"units": "1"}


def map_dataset(params: Parameters, m0: np.ndarray, gamma: np.ndarray,
                values: Mapping[str, np.ndarray]) -> xr.Dataset:
    """The map of ``params`` over ``m0`` × ``gamma`` from the arrays ``values`` (shape
    (m0, gamma)): ``case``, ``n_states``, ``n_unstable_states``, ``omega_sliding``,
    ``sliding_stable`` (1 stable, 0 unstable, −1 no sliding state) and
    ``stick_slip_expected``. The global attributes are the parameters but the mapped m0, γ
    (and k_z = 0: the stationary states need it)."""
    attrs = file_attrs(TITLE, python_history("shaftpad.analysis.stability.stability_map."
                                             "compute_map(...)"),
                       params, method="roots of (26) with Re s > 0 counted by the argument "
                                      "principle", omit=("m0", "gamma"))
    attrs["k_z"] = 0.0
    dims = ("m0", "gamma")
    return xr.Dataset(
        {
            "case": (dims, values["case"], {
                "long_name": "case of the paper's classification (Section 3)",
                "flag_values": np.array([0, 1, 2, 3, 4], np.int8),
                "flag_meanings": CASE_MEANINGS}),
            "n_states": (dims, values["n_states"],
                         {"long_name": "number of stationary states of (25)", **_ONE}),
            "n_unstable_states": (dims, values["n_unstable_states"], {
                "long_name": "stationary states with a root of (26) in Re s > 0", **_ONE}),
            "omega_sliding": (dims, values["omega_sliding"], {
                "long_name": "slip speed of the fastest sliding state", **_ONE}),
            "sliding_stable": (dims, values["sliding_stable"], {
                "long_name": "fastest sliding state stable (1), unstable (0), none (-1)",
                **_ONE}),
            "stick_slip_expected": (dims, values["stick_slip_expected"], {
                "long_name": "no stationary state is stable: self-excited vibration expected",
                **_ONE}),
        },
        coords={
            "m0": ("m0", m0, {"long_name": "applied moment m0", **_ONE}),
            "gamma": ("gamma", gamma, {"long_name": "thermomechanical parameter gamma", **_ONE}),
        },
        attrs=attrs,
    )


def with_checks(ds: xr.Dataset, points: Sequence[tuple[float, float]],
                checks: Mapping[str, Sequence[int]], verdicts: Sequence[str],
                settings: Mapping[str, Any]) -> xr.Dataset:
    """``ds`` with the check runs at ``points`` (m0, γ) on dimension ``check``:
    ``checks`` holds per point the ``case``, whether the map ``expected`` stick–slip, the
    index of its ``verdict`` in the flag names ``verdicts``, and whether the run
    ``agrees``; ``settings`` of the runs become the attribute ``check_settings``."""
    pm = np.array([p[0] for p in points], dtype=float)
    pg = np.array([p[1] for p in points], dtype=float)
    return ds.assign(
        check_m0=("check", pm, {"long_name": "m0 of the check run", **_ONE}),
        check_gamma=("check", pg, {"long_name": "gamma of the check run", **_ONE}),
        check_case=("check", np.array(checks["case"], np.int8),
                    {"long_name": "case at the point"}),
        check_expected=("check", np.array(checks["expected"], np.int8),
                        {"long_name": "map: stick-slip (no stable state) expected", **_ONE}),
        check_verdict=("check", np.array(checks["verdict"], np.int8), {
            "long_name": "what the simulation shows in its second half",
            "flag_values": np.arange(len(verdicts), dtype=np.int8),
            "flag_meanings": " ".join(verdicts)}),
        check_agrees=("check", np.array(checks["agrees"], np.int8),
                      {"long_name": "simulation agrees with the map", **_ONE}),
    ).assign_attrs(check_settings=", ".join(f"{k}={v}" for k, v in settings.items()))
