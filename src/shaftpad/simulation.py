"""The public entry points: :func:`simulate` (parameters in, the result Dataset out) and
:func:`integrate` (the hybrid system from any full state, to a time or an event)."""

from __future__ import annotations

from typing import Literal

import numpy as np
import xarray as xr

from shaftpad.fv.compiled.backend import requested, unavailable
from shaftpad.fv.driver import FVIntegrator, integrate_fv
from shaftpad.fv.mesh import RadialMesh
from shaftpad.io.dataset import result_dataset, upgrade_time_coordinate
from shaftpad.model.errors import SimulationError
from shaftpad.model.hybrid import HybridModel
from shaftpad.model.modes import Mode
from shaftpad.model.parameters import ParameterError, Parameters
from shaftpad.model.run import HybridState, Hyperplane, RunResult
from shaftpad.model.work import DEFAULT_MAX_OUTPUT, check_output_size
from shaftpad.schema import METHODS

__all__ = ["METHODS", "check_backend", "integrate", "run_result", "simulate",
           "state_from_dataset"]


def simulate(
    params: Parameters | None = None,
    method: Literal["fv", "kernel"] = "fv",
    *,
    start: HybridState | None = None,
    max_output: float = DEFAULT_MAX_OUTPUT,
    stresses: bool = True,
    backend: Literal["auto", "compiled", "python"] | None = None,
    **overrides,
) -> xr.Dataset:
    """Simulate the shaft–pad model from rest over [0, ``t_end``] (or from ``start`` to
    ``t_end``); the result Dataset.

    Parameters
    ----------
    params
        The parameter set (defaults: the paper's acceleration case).
    method
        ``"fv"``: the finite-volume DAE (9), (11), (14)–(16), (18) solved by IDA with
        stick / slip / separation events; ``"kernel"``: the Green's-function solution
        (17)–(21). Both follow the same hybrid rules (:mod:`shaftpad.model.hybrid`).
    start
        A full state to start from instead of rest (``method="fv"`` only), e.g. the last
        row of an earlier result (:func:`state_from_dataset`); the run then covers
        [``start.t``, ``t_end``].
    max_output
        The largest estimated output in bytes (rows × columns × 8); a larger run is refused
        with :class:`ParameterError` before any work.
    stresses
        Whether the Dataset holds the shaft's thermal stresses (``sigma_r``, ``sigma_phi``,
        ``sigma_z``, ``von_mises``, ``von_mises_max``, ``von_mises_max_r``; from θ and p by
        (8), (10), (14)). They are computed, all six together, when one of them is first
        read (its values, a figure, a netCDF write), so a caller that never reads them
        does not pay for them; ``False`` leaves the six variables out, the rest of the
        schema unchanged.
    backend
        How IDA is driven for ``method="fv"``: ``"compiled"`` (numba-compiled residual,
        roots, Jacobian and step loop, through ctypes), ``"python"`` (scikit-sundae with
        numpy callbacks) or ``"auto"``, the compiled one where it wins end to end
        (:mod:`shaftpad.fv.compiled.backend`); None: the process default, ``"auto"``
        unless ``$SHAFTPAD_BACKEND`` says otherwise. The Dataset's ``backend`` attribute
        names the one that ran.
    **overrides
        Parameter values replacing those of ``params``.

    Raises
    ------
    SimulationError
        The run stopped before ``t_end``; ``exc.dataset`` holds everything computed so far,
        with the ``status`` attribute saying when and why.
    """
    params = Parameters() if params is None else params
    if not isinstance(stresses, bool):
        raise ParameterError(f"stresses = {stresses!r} is not allowed: must be True or False")
    if overrides:
        params = params.replace(**overrides)
    check_output_size(params, max_output, option="max_output", stresses=stresses)
    mesh = RadialMesh.graded(params.n_cells)
    try:
        result = run_result(params, method, start=start, max_output=max_output,
                            backend=backend)
    except SimulationError as exc:
        if isinstance(exc.partial, RunResult):
            exc.dataset = result_dataset(exc.partial, params, mesh.centres, mesh.faces,
                                          stresses)
        raise
    return result_dataset(result, params, mesh.centres, mesh.faces, stresses)


def run_result(
    params: Parameters,
    method: Literal["fv", "kernel"] = "fv",
    *,
    start: HybridState | None = None,
    max_output: float = DEFAULT_MAX_OUTPUT,
    backend: Literal["auto", "compiled", "python"] | None = None,
) -> RunResult:
    """The run of :func:`simulate` as a :class:`~shaftpad.model.run.RunResult`: its rows,
    switch table and final state, without the Dataset (no stresses, no metadata), for
    callers that reduce a run to a few numbers (a sweep's metrics).

    Raises what :func:`simulate` raises; a :class:`SimulationError` carries the rows so far
    in ``exc.partial``.
    """
    if method not in METHODS:
        raise ParameterError(f"method = {method!r} is not allowed: must be one of {METHODS}")
    if start is not None and method != "fv":
        raise ParameterError(f"method = {method!r} cannot start from a given state: use 'fv'")
    check_output_size(params, max_output, option="max_output", stresses=False)  # θ alone
    backend = check_backend(backend)
    mesh = RadialMesh.graded(params.n_cells)
    if method == "kernel":
        # imported here: the kernel's scipy.optimize and scipy.special cost an FV run
        # a third of a second at start-up
        from shaftpad.kernel.stepper import DEFAULT_MODES, DEFAULT_STEP, integrate_kernel

        return integrate_kernel(params, mesh.centres, DEFAULT_MODES, DEFAULT_STEP)
    if start is None:
        return integrate_fv(params, mesh, backend=backend)
    _check_start(params, start)
    return FVIntegrator(params, mesh, backend=backend).run(start)


def integrate(
    params: Parameters,
    state: HybridState,
    t_end: float | None = None,
    until: str | Hyperplane | None = None,
    backend: Literal["auto", "compiled", "python"] | None = None,
) -> RunResult:
    """Integrate the hybrid system (finite volumes and IDA) from a full ``state`` at
    ``state.t`` to ``t_end`` (default ``params.t_end``), or until ``until``: ``"stick"``
    (the next stick onset, slip → stick) or a :class:`~shaftpad.model.run.Hyperplane`
    crossing, whichever comes first.

    Returns the :class:`~shaftpad.model.run.RunResult`: the rows on the output grid from
    ``state.t`` and at every switch, the switch table, ``final`` (the state where it
    stopped) and ``info["stop"]`` (``"t_end"``, ``"stick"`` or ``"section"``). The forcing
    h_M, h_T is evaluated at the true time, so a start at τ0 > 0 continues a run.
    ``backend``: as for :func:`simulate`.
    """
    _check_start(params, state, params.t_end if t_end is None else t_end)
    return FVIntegrator(params, backend=check_backend(backend)).run(state, t_end, until)


def check_backend(backend: str | None) -> str:
    """The backend asked for (None: the process default), or ParameterError in one line if
    it is unknown, or ``"compiled"`` where that cannot run."""
    try:
        backend = requested(backend)
    except ValueError as exc:
        raise ParameterError(str(exc)) from None
    if backend == "compiled" and unavailable() is not None:
        raise ParameterError(f"backend = 'compiled' cannot run here: {unavailable()}")
    return backend


def _check_start(params: Parameters, state: HybridState, t_end: float | None = None) -> None:
    """ParameterError unless ``state`` fits the parameters' mesh and lies before the end."""
    t_end = params.t_end if t_end is None else t_end
    if state.theta.ndim != 1 or state.theta.size != params.n_cells:
        raise ParameterError(
            f"the start state has {state.theta.size} temperature cells: must match "
            f"parameter 'n_cells' = {params.n_cells}")
    if not state.t < t_end:
        raise ParameterError(
            f"the start time {state.t!r} is out of range: must be < t_end = {t_end!r}")
    if state.mode not in HybridModel(params).modes:
        raise ParameterError(
            f"the start mode {state.mode.label!r} is not a mode of friction = "
            f"{params.friction!r}")



def state_from_dataset(ds: xr.Dataset, params: Parameters, index: int = -1) -> HybridState:
    """The full state of row ``index`` of a result Dataset (for ``run --restart-from``).

    The mode is the stored one; for the regularised law, whose label ``stick`` marks the
    band |w| < ε0 of its one contact mode, any label but ``separated`` is contact.
    """
    ds = upgrade_time_coordinate(ds)
    scalars = ("phi1", "phi2", "omega2", "slip_velocity", "wear", "mode")
    for name in (*scalars, "theta"):
        if name not in ds.variables:
            raise ParameterError(f"the result has no variable '{name}': not a shaftpad result")
    for name, dims in (*((n, ("tau",)) for n in scalars), ("theta", ("tau", "r"))):
        if ds[name].dims != dims:
            raise ParameterError(f"the result's '{name}' has dimensions {ds[name].dims}: "
                                 f"must be {dims}")
    if ds.sizes.get("tau", 0) == 0:
        raise ParameterError("the result has no rows to restart from")
    row = ds.isel(tau=index)
    theta = np.asarray(row["theta"].values, dtype=float)
    if theta.size != params.n_cells:
        raise ParameterError(
            f"parameter 'n_cells' = {params.n_cells} does not match the {theta.size} cells "
            "of the result to restart from")
    for name in (*scalars, "tau"):
        if not np.isfinite(float(row[name].values)):
            raise ParameterError(f"the result's last '{name}' is {float(row[name].values)}: "
                                 "a run cannot restart from a non-finite state")
    if not np.isfinite(theta).all():
        raise ParameterError("the result's last 'theta' has non-finite values: a run cannot "
                             "restart from a non-finite state")
    value = float(row["mode"].values)
    if value not in {int(m) for m in Mode}:
        raise ParameterError(f"the result's 'mode' = {value:g} is not a contact mode (0-3)")
    label = int(value)
    mode = HybridModel(params).mode_of_label(Mode(label))
    return HybridState(float(row["tau"].values), mode, float(row["phi1"].values),
                       float(row["phi2"].values), float(row["omega2"].values),
                       float(row["slip_velocity"].values), float(row["wear"].values), theta)
