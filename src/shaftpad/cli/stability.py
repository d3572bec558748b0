"""``shaftpad stability [CASE.toml] [--set NAME=VALUE]... [--box RE_MIN,RE_MAX,IM_MAX] [--json]``.

Stationary states (24)–(25), the paper's case, the roots of (26) in the box and the
stability of each state. With ``--map OUT.nc`` it computes the stability map over (m0, γ)
instead (see :mod:`shaftpad.analysis.stability_map`) and writes OUT.nc and OUT.png.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from shaftpad.analysis.stability import DEFAULT_BOX, StabilityReport, analyse, parse_box
from shaftpad.cli.common import add_case_arguments, parameters_from_args

CASE_TEXT = {
    1: "one sliding state with F' > 0",
    2: "three stationary states",
    3: "the stick state only",
    4: "one sliding state with F' < 0",
}


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "stability", help="stationary states, the paper's case and the roots of (26)",
        description="Stationary sliding states (24)-(25) with k_z = 0 and saturated forcing, "
                    "the paper's case 1-4, the roots of the characteristic equation (26) in "
                    "a rectangle of the complex plane (argument principle + Newton), and "
                    "whether each state is stable (no root with Re s > 0).")
    add_case_arguments(p, case_required=False)
    default = ",".join(f"{v:g}" for v in DEFAULT_BOX)
    p.add_argument("--box", metavar="RE_MIN,RE_MAX,IM_MAX", default=default,
                   help=f"search rectangle RE_MIN <= Re s <= RE_MAX, |Im s| <= IM_MAX "
                        f"(default {default})")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--map", metavar="OUT.nc",
                   help="compute the stability map over (m0, gamma) instead; writes OUT.nc "
                        "and OUT.png (parameters from CASE/--set, Bi among them)")
    p.add_argument("--map-size", metavar="N_M0,N_GAMMA", default="41,41",
                   help="grid points of the map in m0 and gamma (default 41,41)")
    p.add_argument("--map-checks", action="store_true",
                   help="also simulate a handful of map points and store the verdicts")
    p.set_defaults(func=run)


def table(report: StabilityReport, k_z: float = 0.0) -> str:
    """The human-readable report: the case, one line per state, its roots in the box."""
    b = report.box
    lines = [f"case {report.case}: {CASE_TEXT[report.case]}"]
    if k_z:
        lines.append(f"(k_z = {k_z:g} of the case is not used: the stationary states need k_z = 0)")
    lines += [
             f"roots of (26) in {b.re_min:g} <= Re s <= {b.re_max:g}, |Im s| <= {b.im_max:g}",
             f"{'kind':>5} {'omega':>10} {'p':>8} {'theta':>8} {'phi2':>8} {'nu':>8} "
             f"{'dF/dw':>10} {'unstable':>8}  stable"]
    for r in report.states:
        st = r.state
        lines.append(f"{st.kind:>5} {st.omega:10.6g} {st.p:8.4f} {st.theta:8.4f} "
                     f"{st.phi2:8.4f} {st.nu:8.4f} {st.slope:10.4g} {r.n_unstable:8d}  "
                     f"{'yes' if r.stable else 'no'}")
        for z in r.roots:
            if z.imag >= 0.0:
                extra = f"   period 2pi/Im s = {6.283185307179586 / z.imag:.4g}" if z.imag else ""
                sign = "±" if z.imag else " "
                lines.append(f"{'':>7}s = {z.real:+.4f} {sign} {abs(z.imag):.4f}i{extra}")
        lines.append(f"{'':>7}series (27) check: max |s(27) - s(26)| = {r.series_error:.1e}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    params = parameters_from_args(args)
    if args.map:
        from shaftpad.analysis.stability_map import run_map  # noqa: PLC0415  (matplotlib only when asked)

        paths = run_map(params, Path(args.map), args.map_size, args.map_checks)
        for path in paths:
            print(f"written {path}")
        return 0
    report = analyse(params, parse_box(args.box))
    if args.json:
        print(json.dumps(report.as_json()))
    else:
        print(table(report, params.k_z))
    return 0
