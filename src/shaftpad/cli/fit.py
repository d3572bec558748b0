"""``shaftpad fit CASE.toml --data MEASURED.(nc|csv) --free k_z,F0,Bi [--bounds NAME=LO:HI]...
[--sigma VAR=VALUE]... [--multistart K] [--profile NAME] [-o fit.nc] [--figure FIG.png]
[-q] [--json]``.

Progress goes to stderr, one line per start of the fit and one for the uncertainties;
``-q`` silences it."""

from __future__ import annotations

import argparse

from shaftpad.cli.common import (
    add_case_arguments,
    add_executor_arguments,
    add_json_argument,
    add_max_output_argument,
    case_inputs,
    history,
    max_output,
    parameters_from_args,
    print_json,
)
from shaftpad.cli.orbit_options import Progress, add_quiet_argument


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "fit", help="fit model parameters to measured time series, with uncertainties",
        description="Weighted least-squares fit of some parameters of a case to measured "
                    "records (CSV or netCDF, variables named as in the output): prints the "
                    "estimates, standard errors, correlations and residual statistics and "
                    "writes them, with the fitted model at the data times, to netCDF.")
    add_case_arguments(p)
    p.add_argument("--data", required=True, metavar="MEASURED.(nc|csv)",
                   help="measured records: a 'tau' (τ) or 'time_s' (seconds, [physical] "
                        "cases) column and columns named as in the output: omega1, omega2, "
                        "theta_surface, pressure, wear, …")
    p.add_argument("--free", required=True, metavar="NAME,NAME,...",
                   help="physical parameters to fit (see 'shaftpad params'; numerical "
                        "settings are refused)")
    p.add_argument("--bounds", action="append", default=[], metavar="NAME=LO:HI",
                   help="bounds of a free parameter (repeatable; default its allowed range)")
    p.add_argument("--sigma", action="append", default=[], metavar="VAR=VALUE",
                   help="noise standard deviation of a measured variable, dimensionless "
                        "(repeatable; one for every variable in the data)")
    p.add_argument("--multistart", type=int, default=1, metavar="K",
                   help="start from the case's values and K-1 random points, K in "
                        "[1, 1000] (default 1)")
    p.add_argument("--profile", metavar="NAME",
                   help="also compute the likelihood profile of free parameter NAME (the "
                        "others refitted at 13 values within 3 standard errors) and its "
                        "95 %% interval")
    add_executor_arguments(
        p, "processes for the finite-difference runs (default 1: no pool; the pool is "
        "started once and kept for every Jacobian of the fit)",
        "run the finite-difference runs on the dask.distributed scheduler at ADDRESS, "
        "e.g. tcp://10.0.0.5:8786", default_workers=1)
    p.add_argument("-o", "--output", metavar="PATH",
                   help="netCDF file for the fit (none written if not given)")
    p.add_argument("--figure", metavar="FIGURE",
                   help="also draw the data with the fitted model and the residuals (.png, "
                        ".pdf, .svg)")
    add_quiet_argument(p)
    add_json_argument(p, "parameters, standard_errors, cost, n_evaluations, status, written")
    add_max_output_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from shaftpad.analysis.studies.fitting import fit, read_measurements
    from shaftpad.cli.fit_options import parse_bounds, parse_sigma
    from shaftpad.io.dataset import write_netcdf
    from shaftpad.io.files import check_outputs
    from shaftpad.io.fit_dataset import fit_dataset
    from shaftpad.model.casefile import load_physical

    params = parameters_from_args(args)
    physical = load_physical(args.case)
    inputs = [*case_inputs(args), args.data]
    outputs = [path for path in (args.output, args.figure) if path]
    if args.figure:  # matplotlib only for a figure: most of a second of a short fit
        from shaftpad.plots.runs import figure_format, save_figure

        figure_format(args.figure)  # refuse a bad suffix before any work
    check_outputs(outputs, inputs)  # fail before the fit, not after it
    data = read_measurements(args.data, physical)
    progress = Progress("fit", args.quiet)
    result = fit(params, data, free=args.free, bounds=parse_bounds(args.bounds),
                 sigma=parse_sigma(args.sigma), multistart=args.multistart,
                 workers=args.workers, profile=args.profile, scheduler=args.scheduler,
                 max_output=max_output(args),
                 progress=lambda text: progress(text, always=True))
    ds = fit_dataset(result)
    ds.attrs["history"] = history(args, ds)
    if args.output:
        write_netcdf(ds, args.output, inputs)
    if args.figure:
        from shaftpad.plots.fit import fit_figure

        save_figure(fit_figure(ds), args.figure)
    if args.json:
        print_json({**result.summary_json(), "written": outputs})
    else:
        print(result.report())
        for path in outputs:
            print(f"written {path}")
    return 0
