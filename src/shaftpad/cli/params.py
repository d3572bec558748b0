"""``shaftpad params [--json] [--markdown]``: every parameter, its default, range and meaning.

The rows come from the metadata of the :class:`shaftpad.Parameters` fields (the same
validators that check a case file), so this list, ``docs/parameters.md`` and the code
cannot disagree.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import re
from typing import Any

from shaftpad.model.parameters import Parameters

__all__ = ["add_parser", "markdown_table", "parameter_rows", "text_table"]

_EQUATION = re.compile(r"(?<![\w)])\((\d+)\)")  # "(16)", not the "(0)" of "φ1(0)"
#: a trailing ", eq. (15)" or ", eqs. (15), (16)" of a field's doc: shown in its own column
_EQUATION_SUFFIX = re.compile(r",?\s*eqs?\.\s*\(\d+\)(?:\s*[,–-]\s*\(\d+\))*\s*$")


def parameter_rows() -> list[dict[str, Any]]:
    """One dict per parameter, in declaration order: name, type, default, range, units,
    meaning and the paper's equation numbers it enters (from the field metadata)."""
    rows = []
    for f in dataclasses.fields(Parameters):
        doc = f.metadata["doc"]
        rows.append({
            "name": f.name,
            "type": type(f.default).__name__,
            "default": f.default,
            "range": f.metadata["range"],
            "units": f.metadata["units"],
            "meaning": _EQUATION_SUFFIX.sub("", doc),
            "equations": [int(n) for n in _EQUATION.findall(doc)],
        })
    return rows


def _default(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def _equations(numbers: list[int]) -> str:
    return ", ".join(f"({n})" for n in numbers) or "-"


def text_table(rows: list[dict[str, Any]]) -> str:
    """The rows as an aligned plain-text table."""
    head = ("name", "default", "range", "eq.", "meaning")
    cells = [head] + [(r["name"], _default(r["default"]), r["range"], _equations(r["equations"]),
                       r["meaning"]) for r in rows]
    widths = [max(len(c[k]) for c in cells) for k in range(len(head) - 1)]
    return "\n".join("  ".join([*(c[k].ljust(widths[k]) for k in range(len(widths))), c[-1]])
                     .rstrip() for c in cells)


def markdown_table(rows: list[dict[str, Any]]) -> str:
    """The rows as a Markdown table (``docs/parameters.md``)."""
    lines = ["| parameter | default | allowed range | equation | meaning |",
             "|---|---|---|---|---|"]
    for r in rows:
        meaning = r["meaning"].replace("|", r"\|")
        lines.append(f"| `{r['name']}` | {_default(r['default'])} | {r['range']} | "
                     f"{_equations(r['equations'])} | {meaning} |")
    return "\n".join(lines)


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "params", help="list every parameter with its default, allowed range and meaning",
        description="List every parameter of a case file (and of --set NAME=VALUE): its "
                    "default (the paper's value), allowed range, the paper's equations it "
                    "enters and its meaning. All are dimensionless.")
    fmt = p.add_mutually_exclusive_group()
    fmt.add_argument("--json", action="store_true",
                     help="print a JSON list of {name, type, default, range, units, meaning, "
                          "equations}")
    fmt.add_argument("--markdown", action="store_true", help="print a Markdown table")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    rows = parameter_rows()
    if args.json:
        print(json.dumps(rows, indent=1, ensure_ascii=False))
    elif args.markdown:
        print(markdown_table(rows))
    else:
        print(text_table(rows))
    return 0
