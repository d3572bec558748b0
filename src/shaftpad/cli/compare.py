"""``shaftpad compare CASE.toml [--set NAME=VALUE]... [-o PATH] [--tolerance X]``."""

from __future__ import annotations

import argparse

from shaftpad.cli.common import (
    CommandFailed,
    add_case_arguments,
    add_float32_argument,
    add_max_output_argument,
    case_from_args,
    case_inputs,
    default_output,
    history,
    max_output,
)
from shaftpad.io.files import check_outputs
from shaftpad.model.work import check_output_size

#: :data:`shaftpad.analysis.studies.compare.DEFAULT_TOLERANCE` and ``STRICT_FACTOR`` (not imported
#: here: that module loads both solvers, and ``--help`` should not)
DEFAULT_TOLERANCE = 1e-2
STRICT_FACTOR = 0.1

#: results held at once: both runs, and both again on the common grid with their difference
COMPARE_COPIES = 5


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "compare", help="run the FV and the kernel solver and compare them",
        description="Run the finite-volume DAE and the Green's-function (kernel) solution "
                    "of one case, print the comparison table, write both solutions and "
                    "their differences to netCDF (default output/<case>_compare.nc) and a "
                    "figure next to it (.png). Exit code 1 when they disagree.")
    add_case_arguments(p)
    p.add_argument("-o", "--output", metavar="PATH", help="netCDF file to write")
    p.add_argument("--tolerance", type=float, default=DEFAULT_TOLERANCE, metavar="X",
                   help="largest difference relative to a variable's range (default "
                        f"{DEFAULT_TOLERANCE:g}); the pressure on the early window and the "
                        f"event times are held to {STRICT_FACTOR:g} X")
    p.add_argument("--no-figure", action="store_true", help="do not write the figure")
    add_float32_argument(p)
    add_max_output_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from shaftpad.analysis.studies.compare import compare
    from shaftpad.io.dataset import write_netcdf
    from shaftpad.io.dimensional import add_dimensional

    params, physical = case_from_args(args)
    check_output_size(params, max_output(args), copies=COMPARE_COPIES)
    path = default_output(args, ".nc", "_compare")
    figure_path = path.with_suffix(".png")
    inputs = case_inputs(args)
    check_outputs([path] if args.no_figure else [path, figure_path], inputs)
    result = compare(params, tolerance=args.tolerance)
    time_scale = None if physical is None else physical.scales().t_star
    print(result.table(time_scale))
    ds = add_dimensional(result.to_dataset(), physical)
    ds.attrs["history"] = history(args, ds)
    write_netcdf(ds, path, inputs, float32=args.float32)
    print(f"written {path}")
    if not args.no_figure:
        from shaftpad.plots.runs import compare_figure, save_figure, si_view

        runs = [result.fv, result.kernel]
        if physical is not None:  # drawn in SI, as `plot` draws an SI case
            runs = [si_view(add_dimensional(ds_run, physical)) for ds_run in runs]
        figure = save_figure(compare_figure(*runs), figure_path)
        print(f"written {figure}")
    if not result.passed:
        raise CommandFailed("fv and kernel disagree: " + "; ".join(result.failures()))
    return 0
