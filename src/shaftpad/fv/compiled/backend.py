"""Which backend integrates the FV DAE, and the one factory of segment solvers.

Two backends solve the same DAE with the same IDA settings:

* ``"python"``: scikit-sundae with the numpy residual, roots and Jacobian of
  :mod:`shaftpad.fv.dae` (:class:`shaftpad.fv.sundae.SegmentSolver`); every linear solver;
* ``"compiled"``: IDA through ctypes with numba-compiled callbacks and step loop
  (:class:`shaftpad.fv.compiled.engine.CompiledSegmentSolver`); dense and band LU, and by
  default the bordered LU of :mod:`shaftpad.fv.compiled.bordered` (at every grid size).

``"auto"`` (the default) takes the compiled backend where it wins end to end. Its cost is
paid once per process: linking the machine code kept in the user cache
(:mod:`shaftpad.fv.compiled.image`, :data:`LOAD_SECONDS`), or once per machine, while it
has none yet, building it (:data:`BUILD_SECONDS`). It then saves most of every run's time,
so ``auto`` uses it

* when it is already loaded in this process;
* when a run's predicted Python-route time (:func:`predicted_seconds`) exceeds the load;
* when the caller has announced runs (:func:`plan`: a sweep's points) whose predicted
  Python-route time together exceeds the load;
* once the Python-route runs of this process have together taken as long as the load
  (a fit, a continuation of short runs, runs nobody announced: renting until the price
  of buying is spent costs at most twice the best choice in hindsight);

each time weighed against the build instead of the load while the machine has no image.

The compiled backend is checked once per process (:func:`unavailable`): the bundled
SUNDIALS libraries must be found with the version and index type it is built for, and its
machine code must load (numba installed to build it, llvmlite to link it). When it cannot
run, ``auto`` falls back to ``"python"`` with one logged line saying why;
an explicit ``"compiled"`` is refused with that reason. A forced GMRES runs on the Python
route, also with one line; a forced bordered LU on the compiled one. A segment that fails
on the compiled backend is solved again on the Python route, so that a failure (IDA's flag,
or the overflow that Python's arithmetic raises and compiled code does not) is reported
alike on both.
"""

from __future__ import annotations

import functools
import logging
import os
import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np

from shaftpad.fv.banded import BandedSystem
from shaftpad.fv.linsolve import linear_solver_kind, linear_solver_setup
from shaftpad.fv.sundae import Segment, SegmentSolver
from shaftpad.model.hybrid import SLOTS

if TYPE_CHECKING:
    from shaftpad.fv.compiled.engine import CompiledSegmentSolver
    from shaftpad.fv.dae import ShaftPadDAE

__all__ = ["BACKENDS", "BACKEND_ENV", "BUILD_SECONDS", "INTEGRATORS", "LOAD_SECONDS", "choose",
           "image_ready", "loaded", "plan", "predicted_seconds", "preload", "python_time",
           "requested", "segment_solver", "unavailable"]

BACKENDS = ("auto", "compiled", "python")
#: the environment variable holding this process's default backend: the command line's
#: ``--backend`` sets it, so that the worker processes of a sweep or a map inherit it
BACKEND_ENV = "SHAFTPAD_BACKEND"
#: the ``integrator`` attribute of a result, by backend
INTEGRATORS = {
    "python": "SUNDIALS IDA (scikit-sundae), analytic Jacobian",
    "compiled": "SUNDIALS IDA (ctypes, numba-compiled callbacks and step loop), "
                "analytic Jacobian",
}
#: the linear solvers the compiled backend has, and the one it uses unless told otherwise:
#: the bordered LU serves every grid size, and a run with it took a quarter to two fifths
#: less time than with IDA's dense or band LU (40 to 1280 cells; docs/speed.md)
COMPILED_SOLVERS = ("dense", "band", "bordered")
COMPILED_DEFAULT_SOLVER = "bordered"
#: the once-per-process cost of the compiled backend with a warm cache, in seconds (import
#: llvmlite, link the cached machine code, load the SUNDIALS libraries;
#: benchmarks/bench_solvers.py measures it)
LOAD_SECONDS = 0.1
#: the once-per-machine cost of building the machine code, in seconds (numba compiles it,
#: from an empty cache; benchmarks/bench_solvers.py measures it): ``auto`` weighs a run
#: against this instead while this machine has no image yet
BUILD_SECONDS = 20.0
#: Python-route seconds per IDA step and cell and per step (benchmarks/bench_solvers.py,
#: including the output work), and IDA steps per unit of τ (the paper's cases: 21–30)
PYTHON_STEP_SECONDS = (90e-6, 0.3e-6)
STEPS_PER_TAU = 25.0

logger = logging.getLogger("shaftpad")
_said: set[str] = set()
#: the Python-route seconds spent by this process's FV runs (the ``auto`` rule)
_python_seconds = [0.0]
#: the predicted Python-route seconds of the runs announced to this process (:func:`plan`)
_planned = [0.0]
_loaded = [False]


def _say(reason: str) -> None:
    """One line per reason and process."""
    if reason not in _said:
        _said.add(reason)
        logger.warning("shaftpad: %s", reason)


@functools.cache
def unavailable() -> str | None:
    """Why the compiled backend cannot run here (one line), None if it can; checked once.

    The check loads it: the SUNDIALS libraries, and the machine code (built first if this
    machine has none yet)."""
    from shaftpad.fv.compiled.image import ImageUnavailable, entries
    from shaftpad.fv.compiled.sundials import SundialsUnavailable, load

    try:
        load()
    except SundialsUnavailable as exc:
        return str(exc)
    except OSError as exc:
        return f"the SUNDIALS libraries cannot be loaded ({exc})"
    try:
        entries()
    except ImageUnavailable as exc:
        return str(exc)
    return None


def image_ready() -> bool:
    """Whether this machine has the compiled backend's machine code already (else the
    first compiled run builds it, :data:`BUILD_SECONDS`)."""
    from shaftpad.fv.compiled.image import ImageUnavailable, image_path, key

    try:
        path = image_path(key())
    except (ImportError, ImageUnavailable):
        return False  # the check that loads it says why
    return path is not None and path.is_file()


def requested(backend: str | None) -> str:
    """``backend``, or the process default (``$SHAFTPAD_BACKEND``, else ``"auto"``) for None;
    ValueError naming the value if it is none of :data:`BACKENDS`."""
    source = "backend"
    if backend is None:
        source, backend = BACKEND_ENV, os.environ.get(BACKEND_ENV) or "auto"
    if backend not in BACKENDS:
        raise ValueError(f"{source} = {backend!r} is not allowed: must be one of "
                         f"{', '.join(BACKENDS)}")
    return backend


def loaded() -> bool:
    """Whether this process has loaded the compiled backend already (its cost is paid)."""
    return _loaded[0]


def plan(seconds: float) -> None:
    """Announce FV runs this process is about to make, by their predicted Python-route
    seconds together (:func:`predicted_seconds` summed): ``auto`` then loads the compiled
    backend at once when they would outweigh its load, instead of after the first of them
    have paid as much on the Python route."""
    _planned[0] = max(_planned[0], float(seconds))


def python_time(seconds: float) -> None:
    """Count ``seconds`` of Python-route FV work of this process toward the ``auto`` rule."""
    _python_seconds[0] += seconds


def predicted_seconds(n_cells: int, span: float) -> float:
    """The Python route's predicted time of a run over ``span`` of τ with ``n_cells``."""
    per_step, per_cell = PYTHON_STEP_SECONDS
    return STEPS_PER_TAU * span * (per_step + per_cell * n_cells)


def choose(backend: str, linear_solver: str, predicted: float = 0.0) -> str:
    """The backend that runs: ``"compiled"`` or ``"python"``, for ``backend`` (one of
    :data:`BACKENDS`), the linear solver, and the predicted Python-route seconds of the run.

    Raises ValueError for an unknown backend, or ``"compiled"`` where it cannot run."""
    if backend not in BACKENDS:
        raise ValueError(f"backend = {backend!r}: must be one of {', '.join(BACKENDS)}")
    if backend == "python":
        return "python"
    if linear_solver not in COMPILED_SOLVERS:
        _say(f"linear solver {linear_solver!r}: the compiled backend has the "
             f"{', '.join(COMPILED_SOLVERS[:-1])} and {COMPILED_SOLVERS[-1]} LU only; using "
             "the Python route")
        return "python"
    if backend == "auto" and not loaded():
        work = max(predicted, _python_seconds[0], _planned[0])
        if work <= LOAD_SECONDS or (work <= BUILD_SECONDS and not image_ready()):
            return "python"  # not worth loading (or building), so not worth asking either
    reason = unavailable()
    if reason is not None:
        if backend == "compiled":
            raise ValueError(f"backend = 'compiled' cannot run here: {reason}")
        _say(f"the compiled backend is not available ({reason}); using the Python route")
        return "python"
    return "compiled"


class _TimedSegmentSolver(SegmentSolver):
    """The Python route's solver, counting its time toward the ``auto`` rule."""

    def solve(self, *args, **kwargs):
        started = time.perf_counter()
        try:
            return super().solve(*args, **kwargs)
        finally:
            python_time(time.perf_counter() - started)


def segment_solver(dae: ShaftPadDAE, linear_solver: str, section_direction: int,
                   backend: str, *, events: Callable,
                   section: Callable[[], tuple[np.ndarray, float, bool]]
                   ) -> SegmentSolver | CompiledSegmentSolver:
    """The segment solver of ``dae`` on ``backend`` (``"compiled"`` or ``"python"``).

    Root functions: the model's switching slots, the runaway bound, the stopping section
    (direction ``section_direction``). ``events(t, y, yp, ev)`` computes them for the
    Python route; the compiled route computes them in compiled code and reads the section
    from ``section()`` = (row over y, offset, active) before every segment."""
    pr = dae.params
    if backend == "python":
        options, system = linear_solver_setup(dae, linear_solver)
        return _TimedSegmentSolver(
            dae.residual, dae.layout.size, events,
            [*(slot.direction for slot in SLOTS), section_direction],
            [*(slot.terminal for slot in SLOTS), True], rtol=pr.rtol, atol=pr.atol,
            algebraic=dae.layout.algebraic, linear_solver=options, system=system)
    return _compiled_solver(dae, linear_solver, section_direction, events, section)


def _compiled_solver(dae: ShaftPadDAE, linear_solver: str, section_direction: int,
                     events: Callable | None,
                     section: Callable[[], tuple[np.ndarray, float, bool]]
                     ) -> CompiledSegmentSolver:
    started = time.perf_counter()
    from shaftpad.fv.compiled.engine import CompiledSegmentSolver, problem
    from shaftpad.fv.compiled.pack import pack, set_mode, set_section

    pr = dae.params
    system = BandedSystem(dae) if linear_solver == "band" else None
    data = pack(dae if system is None else system, dae.mode)
    # a segment that fails is solved again on the Python route, with its own LU
    python_solver = (linear_solver_kind(dae.mesh.n_cells) if linear_solver == "bordered"
                     else linear_solver)

    def before_solve() -> None:
        set_mode(data, dae.mode)
        row, offset, active = section()
        set_section(data, row, offset, active)

    python: list[SegmentSolver] = []

    def on_failure(*args) -> Segment:
        """A failed segment again on the Python route, built on first use: its failure
        (an overflow it raises, IDA's flag) is the one reported, whatever the backend."""
        if not python:
            python.append(segment_solver(dae, python_solver, section_direction, "python",
                                         events=events, section=section))
        return python[0].solve(*args)

    # the kernels' roots: the model's switching slots (the runaway bound among them), then
    # the stopping section
    directions: Sequence[int] = [*(slot.direction for slot in SLOTS), section_direction]
    terminal = [*(slot.terminal for slot in SLOTS), True]
    common = {"directions": directions, "terminal": terminal, "before_solve": before_solve,
              "on_failure": on_failure}
    compiled = problem(data, linear_solver)
    if system is None:
        solver = CompiledSegmentSolver(compiled, dae.layout.size, rtol=pr.rtol, atol=pr.atol,
                                       algebraic=dae.layout.algebraic,
                                       bordered=linear_solver == "bordered", **common)
    else:
        rtol, atol = system.tolerances(pr.rtol, pr.atol)
        solver = CompiledSegmentSolver(compiled, system.size, rtol=rtol, atol=atol,
                                       algebraic=system.algebraic,
                                       band=(system.uband, system.lband), to_z=system.to_z,
                                       to_y=system.to_y, **common)
    if not _loaded[0]:
        _loaded[0] = True
        logger.debug("shaftpad: compiled backend loaded in %.2f s",
                     time.perf_counter() - started)
    return solver


def preload() -> float:
    """Load (or compile) the compiled backend now: a small DAE, one step in each layout;
    returns the seconds it took. Raises ValueError where it cannot run."""
    from shaftpad.fv.dae import ShaftPadDAE
    from shaftpad.fv.mesh import RadialMesh
    from shaftpad.model.parameters import Parameters

    started = time.perf_counter()
    reason = unavailable()
    if reason is not None:
        raise ValueError(f"backend = 'compiled' cannot run here: {reason}")
    params = Parameters(n_cells=4)
    dae = ShaftPadDAE(params, RadialMesh.graded(params.n_cells))
    start = dae.model.rest_state(params.n_cells)
    y, yp = dae.consistent(0.0, dae.state_vector(start), start.mode)
    for kind in COMPILED_SOLVERS:
        solver = _compiled_solver(dae, kind, 0, None, lambda: (np.zeros(y.size), 0.0, False))
        solver.solve(0.0, 1.0, y, yp, 1, "the preload")
    return time.perf_counter() - started
