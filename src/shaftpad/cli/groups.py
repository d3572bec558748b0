"""``shaftpad groups CASE.toml [--json]``: the scales and dimensionless groups of a case."""

from __future__ import annotations

import argparse
import json
import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from shaftpad.model.units import PhysicalParameters


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("groups", help="print the scales t*, U*, P* and the dimensionless groups",
                       description="Derive t*, U*, P* and every dimensionless group of a case "
                                   "with a [physical] table (SI values), eqs. (5)-(14).")
    p.add_argument("case", metavar="CASE.toml", help="case file")
    p.add_argument("--json", action="store_true", help="print one JSON object instead")
    p.set_defaults(func=run)


def report(physical: PhysicalParameters | None, groups: dict[str, float]) -> list[str]:
    """The text lines of the report (scales only when the case gives SI values)."""
    from shaftpad.model.units import GROUP_FORMULAS, SCALE_UNITS

    lines = []
    if physical is None:
        lines.append("no [physical] table: the case gives the dimensionless groups directly")
    else:
        s = physical.scales()
        lines.append("scales")
        for name, value in s.as_dict().items():
            lines.append(f"  {name:<15} {value:14.6g}  {SCALE_UNITS[name]}")
        lines.append("time scales [s]")
        lines.append(f"  {'pad period':<26} {2 * math.pi * s.t_star:12.6g}  2π t*")
        lines.append(_stick_period(groups, s.t_star))
        lines.append(f"  {'heat diffusion R1²/a1':<26} {physical.R1**2 / physical.a1:12.6g}")
        lines.append(f"  {'forcing t_forcing':<26} {physical.t_forcing:12.6g}")
    lines.append("groups")
    for name, formula in GROUP_FORMULAS.items():
        lines.append(f"  {name:<12} {groups[name]:14.6g}  = {formula}")
    lines.append(f"  {'gamma*omega_tilde':<12} {groups['gamma'] * groups['omega_tilde']:14.6g}"
                 "  = 2 E1 α1 a1/(λ1(1−2ν)), heating rate of ∫θ r dr per unit slip power")
    return lines


def _stick_period(groups: dict[str, float], t_star: float) -> str:
    """The report line of the stuck pair's period: shaft and pad move as one, (15) + (16)
    give k φ̈ + 2h φ̇ + φ = ε m0 with k = 1 + ε/a_M, which oscillates only while h² < k."""
    k = 1.0 + groups["epsilon"] / groups["a_M"]
    h = groups["h"]
    if h * h >= k:
        return (f"  {'stick period':<26} {'none':>12}  overdamped: h² = {h * h:.4g} >= "
                f"1+ε/a_M = {k:.4g}")
    period = 2 * math.pi * k / math.sqrt(k - h * h)
    return f"  {'stick period':<26} {period * t_star:12.6g}  2π(1+ε/a_M)/√(1+ε/a_M−h²) t*"


def run(args: argparse.Namespace) -> int:
    from shaftpad.model.casefile import load_case_and_physical
    from shaftpad.model.units import GROUP_FORMULAS

    params, physical = load_case_and_physical(args.case)  # validated as `shaftpad run` does
    groups = {name: getattr(params, name) for name in GROUP_FORMULAS}
    if args.json:
        out = {"groups": groups}
        if physical is not None:
            out["scales"] = physical.scales().as_dict()
            out["physical"] = physical.as_dict()
        print(json.dumps(out, indent=1))
    else:
        print("\n".join(report(physical, groups)))
    return 0
