"""Parameter sweeps: every combination of some grids, on a local process pool or on dask.

A sweep runs the model once per point of the Cartesian product of one grid per swept
parameter (:func:`shaftpad.simulation.run_result`: the run without its Dataset) and reduces
each run to the summary metrics of :data:`METRICS`, in the worker, so that only those few
numbers travel back. The pieces, one module each:

- :mod:`~shaftpad.analysis.studies.sweep.grid`: the ``--grid`` syntax and the ``[sweep]`` table;
- :mod:`~shaftpad.analysis.studies.sweep.metrics`: the metrics of one run, one point's run;
- :mod:`~shaftpad.analysis.studies.sweep.table`: the result table, its Dataset, resume;
- :mod:`~shaftpad.analysis.studies.sweep.executors`: this process, a process pool, dask;
- :mod:`~shaftpad.analysis.studies.sweep.progress`: the progress bar;
- :mod:`~shaftpad.analysis.studies.sweep.run`: :func:`run_sweep`, size checks and checkpoints.

Any exception of a point's run is recorded with ``status = "failed"`` and its message; the
sweep goes on.
"""

from shaftpad.analysis.studies.sweep.grid import (
    MAX_GRID_COUNT,
    Axis,
    merge_axes,
    parse_grid,
    read_sweep_case,
)
from shaftpad.analysis.studies.sweep.metrics import (
    METRICS,
    TRAJECTORY_VARIABLES,
    evaluate_point,
    run_metrics,
    stick_intervals,
)
from shaftpad.analysis.studies.sweep.progress import Progress
from shaftpad.analysis.studies.sweep.run import CHECKPOINT_INTERVAL, check_sweep_size, run_sweep
from shaftpad.analysis.studies.sweep.table import point_parameters

__all__ = [
    "Axis",
    "CHECKPOINT_INTERVAL",
    "MAX_GRID_COUNT",
    "METRICS",
    "Progress",
    "TRAJECTORY_VARIABLES",
    "check_sweep_size",
    "evaluate_point",
    "merge_axes",
    "parse_grid",
    "point_parameters",
    "read_sweep_case",
    "run_metrics",
    "run_sweep",
    "stick_intervals",
]
