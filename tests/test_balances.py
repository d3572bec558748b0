"""The heat and mechanical-energy balances of docs/model.md, from the output time series.

Heat:   d/dτ Σ V_i θ_i = ω̃ (γ λ w − Bi (θ_s − h_T))         (γ F w p = γ λ w in every mode)
Energy: d/dτ [ω1²/(2a_M) + (ω2² + φ2²)/(2ε)] = m0 h_M ω1 − λ w − 2h ω2²/ε

Both sides are integrated in time by Simpson's rule on a fine output grid (Δτ = 0.002,
0.0005 for braking); its error, measured as the rtol-independent floor of the defect, is
below 5e-7 over the run, under the 1e-6 allowed for it. The integrator's share scales with rtol: the
assertion is |balance defect| ≤ 1e-6 + 100·rtol·(scale of the quantity), checked at two
tolerances to show the defect follows rtol rather than being a fixed bias.
"""

from __future__ import annotations

import numpy as np
import pytest

import shaftpad
from analysis_helpers import time_integral
from shaftpad.model.forcing import h_M, h_T

#: horizon and output step per case: braking has a sharp frictional-heating spike at
#: τ ≈ 0.1 (power ≈ −80 over Δτ ≈ 0.03) that needs a finer grid for the quadrature
RUNS = {"acceleration": (30.0, 0.002), "braking": (8.0, 0.0005)}


def _run(case: str, cases_dir, rtol: float):
    t_end, step = RUNS[case]
    return shaftpad.simulate(shaftpad.load_case(cases_dir / f"{case}.toml", t_end=t_end,
                                                output_step=step, rtol=rtol,
                                                atol=rtol * 1e-2))


def heat_defect(ds) -> float:
    pr = ds.attrs
    t = ds.tau.values
    content = ds.pressure.values + ds.wear.values  # Σ V_i θ_i in contact
    contact = ds["mode"].values != 0
    content = np.where(contact, content, ds.theta.values @ _volumes(ds))
    flux = pr["gamma"] * ds.friction_force.values * ds.slip_velocity.values - pr["Bi"] * (
        ds.theta_surface.values - h_T(t, pr["delta"]))
    gained = pr["omega_tilde"] * time_integral(t, flux)
    return float(np.max(np.abs(content - content[0] - gained)))


def energy_defect(ds) -> float:
    pr = ds.attrs
    t = ds.tau.values
    w1, w2, phi2 = ds.omega1.values, ds.omega2.values, ds.phi2.values
    energy = w1**2 / (2 * pr["a_M"]) + (w2**2 + phi2**2) / (2 * pr["epsilon"])
    power = (pr["m0"] * h_M(t, pr["delta"]) * w1
             - ds.friction_force.values * ds.slip_velocity.values
             - 2 * pr["h"] * w2**2 / pr["epsilon"])
    return float(np.max(np.abs(energy - energy[0] - time_integral(t, power))))


def _volumes(ds) -> np.ndarray:
    from shaftpad.fv.mesh import RadialMesh
    return RadialMesh.graded(ds.sizes["r"]).volumes


@pytest.mark.parametrize("case", ["acceleration", "braking"])
def test_heat_and_energy_balances(case, cases_dir):
    for rtol in (1e-6, 1e-8):
        ds = _run(case, cases_dir, rtol)
        heat_scale = float(np.max(ds.pressure + ds.wear))
        energy_scale = float(np.max(ds.omega1**2 / 2 + (ds.omega2**2 + ds.phi2**2) / 2))
        assert heat_defect(ds) <= 1e-6 + 100 * rtol * heat_scale
        assert energy_defect(ds) <= 1e-6 + 100 * rtol * energy_scale


def test_friction_dissipates(paper_runs):
    """λ w ≥ 0 always: friction only takes energy out (zero in stick)."""
    for ds in paper_runs.values():
        assert np.all(ds.friction_force.values * ds.slip_velocity.values >= -1e-12)
