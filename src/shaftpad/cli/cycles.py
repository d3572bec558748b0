"""``shaftpad cycles CASE.toml [--set NAME=VALUE]... [--section NAME=VALUE[:up|down]]
[--json] [-o PATH]`` and ``shaftpad continue CASE.toml --param NAME=START:STOP
[--section ... | --from-hopf] [--max-points N] [-o BRANCH.nc]``
and ``shaftpad bifurcation CASE.toml --param NAME=START:STOP:N [--workers N | --scheduler
ADDR] [--lyapunov] [-o DIAGRAM.nc]``.

``cycles``: the stick–slip periodic orbit of the autonomous system (k_z = 0, saturated
forcing) by shooting on the stick-onset section, or the hyperplane NAME = VALUE crossed up, down or
either way (``--section``, for cycles that never stick; :mod:`shaftpad.analysis.orbits.orbits`): the
report,
and one period of rows written as a result netCDF file (default ``output/<case>_orbit.nc``).
``continue``: the orbit at NAME = START continued to STOP
(:mod:`shaftpad.analysis.orbits.continuation`), the branch table written (default
``output/<case>_branch.nc``; ``shaftpad plot`` draws it); ``--from-hopf`` starts it at the
sliding state's Hopf point in [START, STOP] (:mod:`shaftpad.analysis.hopf`).
``bifurcation``: the brute-force diagram of :mod:`shaftpad.analysis.orbits.bifurcation` (default
``output/<case>_bifurcation.nc``), refused when its estimated work is too large.
"""

from __future__ import annotations

import argparse
import dataclasses
import json

from shaftpad.cli.common import (
    add_case_arguments,
    add_executor_arguments,
    case_inputs,
    default_output,
    parameters_from_args,
)
from shaftpad.model.parameters import ParameterError, Parameters

#: the parameters a branch may follow (those of ``analysis.continuation``, repeated here so
#: that ``--help`` imports no solver; a test checks they agree)
CONTINUATION_PARAMETERS = ("m0", "gamma", "Bi", "h", "F0", "alpha", "beta", "epsilon", "a_M",
                           "omega_tilde")
#: the names a ``--section`` may use (those of ``analysis.orbits.SECTION_NAMES``, repeated
#: for the same reason; a test checks they agree) and its directions
SECTION_NAMES = ("phi2", "omega2", "omega1", "slip_velocity")
DIRECTIONS = {"up": 1, "down": -1, "": 0}
SECTION_HELP = ("Poincare section: the hyperplane NAME = VALUE (NAME one of "
                + ", ".join(SECTION_NAMES) + "), crossed up, down or, without the suffix, "
                "either way; e.g. omega2=0:up for a cycle that never sticks (default: the "
                "stick onset)")


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "cycles", help="the stick-slip periodic orbit (k_z = 0): period, multipliers, stability",
        description="Find the periodic orbit of the autonomous system (k_z = 0, forcing "
                    "saturated) by Newton shooting on the stick-onset section (or --section), "
                    "starting from "
                    "the end of a long run from rest; print the period, sticks per period, "
                    "stick fraction, min/max of omega1, omega2, p and theta_s, the mean "
                    "frictional power, the Floquet multipliers and the stability; write one "
                    "period of rows to netCDF.")
    add_case_arguments(p)
    p.add_argument("--section", metavar="NAME=VALUE[:up|down]", help=SECTION_HELP)
    p.add_argument("--json", action="store_true", help="print the report as one JSON object")
    p.add_argument("-o", "--output", metavar="PATH",
                   help="netCDF file of one period (default output/<case>_orbit.nc)")
    p.set_defaults(func=run)
    c = sub.add_parser(
        "continue", help="follow the stick-slip orbit through a parameter (branch table)",
        description="Continue the periodic orbit of 'shaftpad cycles' in one parameter by "
                    "pseudo-arclength with step control; tag folds, period doublings, "
                    "Neimark-Sacker points, changes of the number of sticks and grazing points "
                    "(a stick about to split or vanish, a slip about to stick); write the "
                    "branch table to netCDF ('shaftpad plot BRANCH.nc' draws it).")
    add_case_arguments(c)
    c.add_argument("--param", required=True, metavar="NAME=START:STOP",
                   help="continue the orbit in NAME (one of "
                        + ", ".join(CONTINUATION_PARAMETERS)
                        + ") from START to STOP")
    c.add_argument("--section", metavar="NAME=VALUE[:up|down]", help=SECTION_HELP)
    c.add_argument("--from-hopf", action="store_true",
                   help="start at the Hopf point of the sliding state in [START, STOP] "
                        "(refused when there is none) on the section omega2 = 0 rising, "
                        "and follow the small slip cycles born there away from it")
    c.add_argument("--max-points", type=int, default=40, metavar="N",
                   help="the most points of a branch (default 40)")
    c.add_argument("-o", "--output", metavar="PATH",
                   help="netCDF branch file (default output/<case>_branch.nc)")
    c.set_defaults(func=run_continue)
    b = sub.add_parser(
        "bifurcation", help="brute-force bifurcation diagram: long runs swept up and down",
        description="For each value of one parameter, a long run of the autonomous system "
                    "(k_z = 0, forcing saturated), continued from the previous value's end "
                    "state (the first from rest), its transient dropped and its stick-onset "
                    "section points recorded; swept up and down (two independent chains, on "
                    "a process pool or dask) so that hysteresis shows. Writes the diagram to "
                    "netCDF ('shaftpad plot DIAGRAM.nc' draws it).")
    add_case_arguments(b)
    b.add_argument("--param", required=True, metavar="NAME=START:STOP:N",
                   help="N values of NAME (one of " + ", ".join(CONTINUATION_PARAMETERS)
                        + ") from START to STOP")
    add_executor_arguments(
        b, "local processes for the two sweeps (default 1: one after the other in this "
        "process)", "run the two sweeps on the dask.distributed scheduler at ADDRESS, "
        "e.g. tcp://10.0.0.5:8786", default_workers=1)
    b.add_argument("--transient", type=float, default=200.0, metavar="TAU",
                   help="time dropped at each value before the record (default 200)")
    b.add_argument("--record", type=float, default=100.0, metavar="TAU",
                   help="time over which the section points are recorded (default 100)")
    b.add_argument("--lyapunov", action="store_true",
                   help="also estimate the largest Lyapunov exponent at each value, with "
                        "its error")
    b.add_argument("-o", "--output", metavar="PATH",
                   help="netCDF diagram file (default output/<case>_bifurcation.nc)")
    b.set_defaults(func=run_bifurcation)


def parse_param(text: str) -> tuple[str, float, float]:
    """NAME=START:STOP of ``--param``; ParameterError naming the option otherwise."""
    name, sep, span = text.partition("=")
    parts = span.split(":")
    try:
        if not sep or len(parts) != 2:
            raise ValueError
        start, stop = float(parts[0]), float(parts[1])
    except ValueError:
        raise ParameterError(f"--param {text!r}: must be NAME=START:STOP, e.g. "
                             "m0=0.5:0.9") from None
    if name not in CONTINUATION_PARAMETERS:
        raise ParameterError(f"--param {name!r} is not allowed: must be one of "
                             f"{CONTINUATION_PARAMETERS}")
    return name, start, stop


def parse_section(text: str | None):
    """The section of ``--section NAME=VALUE[:up|down]``: a Hyperplane, or the stick onset
    when not given; ParameterError naming the option otherwise."""
    from shaftpad.model.run import STOP_AT_STICK, Hyperplane

    if text is None:
        return STOP_AT_STICK
    name, sep, rest = text.partition("=")
    value, _, direction = rest.partition(":")
    if name not in SECTION_NAMES:
        raise ParameterError(f"--section {text!r}: NAME {name!r} is not allowed: must be one "
                             f"of {SECTION_NAMES}")
    try:
        if not sep or direction not in DIRECTIONS:
            raise ValueError
        offset = float(value)
    except ValueError:
        raise ParameterError(f"--section {text!r}: must be NAME=VALUE, NAME=VALUE:up or "
                             "NAME=VALUE:down, e.g. omega2=0:up") from None
    if not abs(offset) < float("inf"):
        raise ParameterError(f"--section {text!r}: VALUE = {offset!r} must be finite")
    return Hyperplane({name: 1.0}, offset, DIRECTIONS[direction])


def parse_values(text: str) -> tuple[str, list[float]]:
    """NAME=START:STOP:N of ``bifurcation --param``: N ≥ 1 equally spaced values."""
    name, sep, span = text.partition("=")
    parts = span.split(":")
    try:
        if not sep or len(parts) != 3:
            raise ValueError
        start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise ParameterError(f"--param {text!r}: must be NAME=START:STOP:N, e.g. "
                             "m0=0.3:1.0:141") from None
    if name not in CONTINUATION_PARAMETERS:
        raise ParameterError(f"--param {name!r} is not allowed: must be one of "
                             f"{CONTINUATION_PARAMETERS}")
    if not 1 <= count <= 100_000 or (count > 1 and start == stop):
        raise ParameterError(f"--param {text!r}: N = {count} must be in [1, 100000], with "
                             "START != STOP when N > 1")
    for value in (start, stop):
        Parameters.check_value(name, value, source="--param")
    step = (stop - start) / (count - 1) if count > 1 else 0.0
    return name, [start + k * step for k in range(count)]


def diagram_table(ds) -> str:
    """One line per value: points and mean return time of each sweep (and λ if computed)."""
    import numpy as np

    name = ds.attrs["parameter"]
    head = f"{name:>10}  {'up: pts':>7} {'T_ret':>9}  {'down: pts':>9} {'T_ret':>9}"
    has_lyap = bool(np.isfinite(ds.lyapunov.values).any())
    lines = [head + ("  lyapunov (up, down)" if has_lyap else "")]
    for k in range(ds.sizes["value"]):
        row = f"{float(ds[name][k]):10.6g}"
        for d, width in ((0, 7), (1, 9)):
            rt = ds.return_time.values[d, k]
            mean = f"{np.nanmean(rt):9.5g}" if np.isfinite(rt).any() else f"{'-':>9}"
            row += f"  {int(ds.n_points[d, k]):{width}d} {mean}"
        if has_lyap:
            row += "".join(f"  {float(ds.lyapunov[d, k]):+.2e}±{float(ds.lyapunov_error[d, k]):.1e}"
                           for d in (0, 1))
        lines.append(row)
    return "\n".join(lines)


def run_bifurcation(args: argparse.Namespace) -> int:
    from shaftpad.analysis.orbits.bifurcation import diagram_dataset, sweep_diagram
    from shaftpad.analysis.sweep.executors import check_scheduler, check_workers
    from shaftpad.io.dataset import write_netcdf
    from shaftpad.io.files import check_output_path

    name, values = parse_values(args.param)
    params = parameters_from_args(args)
    workers = check_workers(args.workers)
    scheduler = check_scheduler(args.scheduler) if args.scheduler else None
    path = default_output(args, ".nc", "_bifurcation")
    inputs = case_inputs(args)
    check_output_path(path, inputs)  # fail before the runs, not after them
    diagram = sweep_diagram(params, name, values, t_transient=args.transient,
                            t_record=args.record, lyapunov=args.lyapunov, workers=workers,
                            scheduler=scheduler)
    ds = diagram_dataset(diagram)
    write_netcdf(ds, path, inputs)
    print(diagram_table(ds))
    print(f"written {path}")
    return 0


def branch_table(ds) -> str:
    """One line per branch point: parameter, period, sticks, max |μ|, stability, tag."""
    import numpy as np

    name = ds.attrs["parameter"]
    mu = np.hypot(ds.multiplier_real.values, ds.multiplier_imag.values).max(axis=1)
    meanings = ds.special.attrs["flag_meanings"].split()
    lines = [f"{name:>10} {'period':>12} {'sticks':>6} {'max|mu|':>10}  stability  special"]
    for k in range(ds.sizes["point"]):
        special = meanings[int(ds.special[k])]
        lines.append(f"{float(ds[name][k]):10.6g} {float(ds.period[k]):12.8g} "
                     f"{int(ds.n_stick[k]):6d} {mu[k]:10.6f}  "
                     f"{'stable' if ds.stable[k] else 'unstable':9}  "
                     f"{'' if special == 'none' else special}")
    return "\n".join(lines)


def run_continue(args: argparse.Namespace) -> int:
    return run_branch(args, parameters_from_args(args))


def run_branch(args: argparse.Namespace, params: Parameters) -> int:
    from shaftpad.analysis.orbits.continuation import branch_dataset, continue_orbit
    from shaftpad.io.dataset import write_netcdf
    from shaftpad.io.files import check_output_path

    name, start, stop = parse_param(args.param)
    if not 2 <= args.max_points <= 10_000:
        raise ParameterError(f"--max-points = {args.max_points}: must be in [2, 10000]")
    params = params.replace(**{name: start})
    Parameters.check_value(name, stop, source="--param")
    path = default_output(args, ".nc", "_branch")
    inputs = case_inputs(args)
    check_output_path(path, inputs)
    section = parse_section(args.section)
    attrs: dict[str, object] = {}
    if getattr(args, "from_hopf", False):
        from shaftpad.analysis.hopf import continue_from_hopf

        if args.section is not None:
            raise ParameterError(f"--section {args.section!r} is not allowed with --from-hopf: "
                                 "the small cycles are shot on omega2 = 0 rising")
        hopf, points = continue_from_hopf(params, name, start, stop,
                                          max_points=args.max_points)
        attrs = {"hopf_value": hopf.value, "hopf_period": hopf.period}
    else:
        points = continue_orbit(params, name, stop, max_points=args.max_points,
                                section=section)
    ds = branch_dataset(points, name, attrs)
    write_netcdf(ds, path, inputs)
    print(branch_table(ds))
    print(f"written {path}")
    return 0


def text(report: dict[str, object]) -> str:
    """The report as aligned lines, the multipliers largest first."""
    lines = [f"period                 {report['period']:.10g}",
             f"sticks per period      {report['sticks_per_period']}",
             f"stick fraction         {report['stick_fraction']:.6g}",
             f"mean frictional power  {report['mean_frictional_power']:.6g}"]
    for key in ("omega1", "omega2", "p", "theta_s"):
        lines.append(f"{key:<8} min {report[f'{key}_min']:.6g}  max {report[f'{key}_max']:.6g}")
    mus = report["multipliers"]
    assert isinstance(mus, list)
    lines.append("Floquet multipliers (largest |mu| first):")
    for re, im in mus[:6]:
        lines.append(f"  {re:+.6e} {im:+.6e}i   |mu| = {abs(complex(re, im)):.6e}")
    if len(mus) > 6:
        lines.append(f"  ... {len(mus) - 6} more, all smaller")
    lines.append("stable" if report["stable"] else "unstable")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from shaftpad.analysis.orbits.orbits import describe_section, find_orbit
    from shaftpad.fv.mesh import RadialMesh
    from shaftpad.io.dataset import result_dataset, write_netcdf
    from shaftpad.io.files import check_output_path

    params = parameters_from_args(args)
    section = parse_section(args.section)
    path = default_output(args, ".nc", "_orbit")
    inputs = case_inputs(args)
    check_output_path(path, inputs)  # fail before the shooting, not after it
    orbit = find_orbit(params, section)
    report = orbit.report()
    mus = np.asarray(report["multipliers"], dtype=float)
    scalars = {k: v for k, v in report.items() if k not in ("multipliers", "n_stick")}
    scalars.update(multipliers_real=mus[:, 0], multipliers_imag=mus[:, 1],
                   section=describe_section(section), kind="orbit")
    result = dataclasses.replace(orbit.run, info={**orbit.run.info, **scalars})
    mesh = RadialMesh.graded(orbit.params.n_cells)
    write_netcdf(result_dataset(result, orbit.params, mesh.centres, mesh.faces), path, inputs)
    print(json.dumps(report) if args.json else text(report))
    if not args.json:
        print(f"written {path}")
    return 0
