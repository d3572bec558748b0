"""Check that every figure the documentation shows is made by a script of the gallery.

Each image of ``README.md`` and of the pages ``docs/**/*.md`` must lie in ``docs/figures/``
and be named by a script of ``docs/gallery/`` (a literal file name, or an f-string pattern
such as ``f"bifurcation_{name}.png"``); a figure that no script makes is an error.
``--made-after FILE`` also checks that every figure shown was written after ``FILE`` was
(``make docs`` touches it before the gallery runs): the build itself made them.

    python docs/check_figures.py [--made-after docs/_build/.gallery-start]
"""

from __future__ import annotations

import argparse
import fnmatch
import re
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
FIGURES = DOCS / "figures"
GALLERY = DOCS / "gallery"
GENERATED = ("_build", "auto_gallery", "api")  # folders of pages Sphinx writes

_IMAGE = re.compile(r"!\[[^\]]*\]\(([^)\s]+)\)")
_NAMED = re.compile(r"""["']([\w{}.-]+\.(?:png|svg|pdf))["']""")


def pages() -> list[Path]:
    found = [ROOT / "README.md"]
    for page in sorted(DOCS.rglob("*.md")):
        if not set(page.relative_to(DOCS).parts) & set(GENERATED):
            found.append(page)
    return found


def shown() -> dict[Path, list[str]]:
    """Figure path → the pages that show it."""
    out: dict[Path, list[str]] = {}
    for page in pages():
        for target in _IMAGE.findall(page.read_text(encoding="utf-8")):
            path = (page.parent / target).resolve()
            out.setdefault(path, []).append(str(page.relative_to(ROOT)))
    return out


def made() -> dict[str, str]:
    """Figure name pattern (fnmatch) → the gallery script that names it."""
    out = {}
    for script in sorted(GALLERY.glob("plot_*.py")):
        for name in _NAMED.findall(script.read_text(encoding="utf-8")):
            out[re.sub(r"\{[^}]*\}", "*", name)] = script.name
    return out


def problems(made_after: Path | None = None) -> list[str]:
    errors = []
    patterns = made()
    for path, where in sorted(shown().items()):
        label = f"{path.relative_to(ROOT) if path.is_relative_to(ROOT) else path} " \
                f"(shown by {', '.join(where)})"
        if path.parent != FIGURES:
            errors.append(f"{label}: not in docs/figures/, so no gallery script makes it")
            continue
        if not any(fnmatch.fnmatch(path.name, p) for p in patterns):
            errors.append(f"{label}: no script of docs/gallery/ makes it")
        elif made_after is not None and (
                not path.exists() or path.stat().st_mtime < made_after.stat().st_mtime):
            errors.append(f"{label}: not written by this build of the gallery")
    return errors


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--made-after", type=Path, metavar="FILE",
                        help="also check that every figure shown is newer than FILE")
    args = parser.parse_args(argv)
    errors = problems(args.made_after)
    for line in errors:
        print(line, file=sys.stderr)
    if not errors:
        print(f"{len(shown())} figures shown, each made by a gallery script")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
