"""``shaftpad run CASE.toml [--set NAME=VALUE]... [--method fv|kernel] [-o PATH] [--force]``.

A complete result replaces the output file. A run that stops early writes what it computed
to the output path if nothing is there, else to ``NAME.partial.SUFFIX`` beside it, so that
an earlier result is never replaced by a partial one; ``--force`` writes it to the output
path anyway.
"""

from __future__ import annotations

import argparse

import numpy as np
import xarray as xr

from shaftpad.cli.common import (
    add_case_arguments,
    add_max_output_argument,
    case_inputs,
    default_output,
    max_output,
    parameters_from_args,
)
from shaftpad.io.dataset import write_netcdf
from shaftpad.io.files import check_output_path, partial_path
from shaftpad.model.casefile import load_physical
from shaftpad.model.errors import SimulationError
from shaftpad.model.modes import Mode
from shaftpad.model.units import add_dimensional
from shaftpad.model.work import check_output_size
from shaftpad.simulation import METHODS, simulate


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="simulate one case and write its netCDF result",
                       description="Simulate one case; write the result Dataset to netCDF "
                                   "(default output/<case>.nc) and print a summary.")
    add_case_arguments(p)
    p.add_argument("--method", choices=METHODS, default="fv",
                   help="fv: finite-volume DAE with IDA (default); kernel: Green's function")
    p.add_argument("-o", "--output", metavar="PATH", help="netCDF file to write")
    p.add_argument("-q", "--quiet", action="store_true", help="print only the output path")
    p.add_argument("--force", action="store_true",
                   help="a run that stops early replaces an existing output file (by "
                        "default its partial result goes to NAME.partial.SUFFIX)")
    add_max_output_argument(p)
    p.set_defaults(func=run)


def summary(ds: xr.Dataset) -> str:
    """A short human-readable report of a run: events, pressure peak, final state, cost."""
    lines = [f"method {ds.attrs['method']}, n_cells {ds.attrs['n_cells']}, "
             f"friction {ds.attrs['friction']}, status {ds.attrs.get('status', '?')}"]
    lines.append(f"{'event':>5}  {'time':>10}  {'from':>14} -> to")
    for k, (t, a, b) in enumerate(zip(ds.event_time.values, ds.event_mode_before.values,
                                      ds.event_mode_after.values, strict=True)):
        lines.append(f"{k + 1:5d}  {t:10.4f}  {Mode(int(a)).label:>14} -> {Mode(int(b)).label}")
    if ds.sizes["time"]:
        i = int(np.argmax(ds.pressure.values))
        lines.append(f"max pressure {float(ds.pressure[i]):.4f} at time {float(ds.time[i]):.3f}")
        lines.append(f"final time {float(ds.time[-1]):.3f}: wear {float(ds.wear[-1]):.5g}, "
                     f"omega1 {float(ds.omega1[-1]):.4f}, omega2 {float(ds.omega2[-1]):.4f}")
    lines.append(f"{ds.sizes['event']} events, {ds.attrs.get('n_restarts', 0)} restarts, "
                 f"wall time {float(ds.attrs.get('wall_time', 0.0)):.3f} s")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    params = parameters_from_args(args)
    physical = load_physical(args.case)  # None unless the case has a [physical] table
    # a [physical] table adds a dimensional copy of the variables, θ(r) included
    check_output_size(params, max_output(args), copies=1 if physical is None else 2)
    path = default_output(args, ".nc", "" if args.method == "fv" else f"_{args.method}")
    inputs = case_inputs(args)
    check_output_path(path, inputs)  # fail before the run, not after it
    keep = path.exists() and not args.force
    if keep:
        check_output_path(partial_path(path), [*inputs, path])
    try:
        ds = simulate(params, method=args.method)
    except SimulationError as exc:
        if exc.dataset is not None:
            target = partial_path(path) if keep else path
            write_netcdf(add_dimensional(exc.dataset, physical), target, inputs)
            print(f"partial result written to {target}"
                  + (f" ('{path}' kept: --force replaces it)" if keep else ""))
        raise
    ds = add_dimensional(ds, physical)
    write_netcdf(ds, path, inputs)
    if not args.quiet:
        print(summary(ds))
    print(f"written {path}")
    return 0
