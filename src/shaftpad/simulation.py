"""The public entry point :func:`simulate`: parameters in, the result Dataset out."""

from __future__ import annotations

from typing import Literal

import numpy as np
import xarray as xr

from shaftpad.fv.dae import OMEGA2, PHI1, PHI2, UZ, Layout, W
from shaftpad.fv.driver import SimulationError, Trajectory, integrate_fv
from shaftpad.fv.linsolve import linear_solver_name
from shaftpad.fv.mesh import RadialMesh
from shaftpad.io.dataset import build_dataset
from shaftpad.model.parameters import ParameterError, Parameters

__all__ = ["simulate", "METHODS", "trajectory_dataset"]

METHODS = ("fv", "kernel")


def trajectory_dataset(traj: Trajectory, params: Parameters, mesh: RadialMesh) -> xr.Dataset:
    """The result Dataset of a finite-volume run (the schema of :mod:`shaftpad.io.dataset`)."""
    lay = Layout(mesh.n_cells)
    if traj.states:
        Y = np.vstack(traj.states)
    else:
        Y = np.zeros((0, lay.size))
    fields = {
        "phi1": Y[:, PHI1],
        "omega1": Y[:, W] + Y[:, OMEGA2],
        "phi2": Y[:, PHI2],
        "omega2": Y[:, OMEGA2],
        "slip_velocity": Y[:, W],
        "pressure": Y[:, lay.p],
        "wear": Y[:, UZ],
        "friction_force": Y[:, lay.lam],
        "theta": Y[:, lay.theta],
        "theta_surface": Y[:, lay.theta_s],
        "mode": np.asarray(traj.modes, dtype=np.int8),
    }
    extra = {
        "status": traj.status,
        "n_events": len(traj.events),
        "n_restarts": traj.n_restarts,
        "n_steps": traj.n_steps,
        "n_residual_evals": traj.nfev,
        "n_jacobian_evals": traj.njev,
        "wall_time": traj.wall_time,
        "mesh": "graded (sin-mapped faces, refined toward r = 1)",
        "integrator": "SUNDIALS IDA (scikit-sundae), analytic Jacobian",
        "linear_solver": linear_solver_name(mesh.n_cells),
    }
    return build_dataset(np.asarray(traj.times), mesh.centres, fields, traj.events, params,
                         method="fv", extra_attrs=extra, r_faces=mesh.faces)


def simulate(
    params: Parameters | None = None,
    method: Literal["fv", "kernel"] = "fv",
    **overrides,
) -> xr.Dataset:
    """Simulate the shaft–pad model over [0, ``t_end``] and return the result Dataset.

    Parameters
    ----------
    params
        The parameter set (defaults: the paper's acceleration case).
    method
        ``"fv"``: the finite-volume DAE (9), (11), (14)–(16), (18) solved by IDA with
        stick / slip / separation events; ``"kernel"``: the Green's-function solution
        (17)–(21).
    **overrides
        Parameter values replacing those of ``params``.

    Raises
    ------
    SimulationError
        The run stopped before ``t_end``; ``exc.dataset`` holds everything computed so far,
        with the ``status`` attribute saying when and why.
    """
    params = Parameters() if params is None else params
    if overrides:
        params = params.replace(**overrides)
    if method == "fv":
        mesh = RadialMesh.graded(params.n_cells)
        try:
            traj = integrate_fv(params, mesh)
        except SimulationError as exc:
            if exc.partial is not None:
                exc.dataset = trajectory_dataset(exc.partial, params, mesh)
            raise
        return trajectory_dataset(traj, params, mesh)
    if method == "kernel":
        from shaftpad.kernel.stepper import simulate_kernel  # noqa: PLC0415  (optional module)

        return simulate_kernel(params)
    raise ParameterError(f"method = {method!r} is not allowed: must be one of {METHODS}")
