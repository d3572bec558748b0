"""Sphinx configuration of the shaftpad documentation (``make docs``: warnings are errors).

The pages are Markdown (MyST); the API reference is generated from the docstrings
(autosummary, recursive, so a module that moves is found where it is); the gallery
(sphinx-gallery) runs every script of ``docs/gallery/`` and each script writes the figures
that the pages show into ``docs/figures/``.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import shaftpad

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS))  # gallery helpers

project = "shaftpad"
author = "the shaftpad developers"
copyright = "the shaftpad developers (MIT licence)"
release = version = shaftpad.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "_templates", "cli/index.md", "gallery/README.rst",
                    "auto_gallery/*.ipynb", "auto_gallery/*.py", "auto_gallery/*.zip"]
myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath"]
# links to repository files outside docs/; autodoc on type aliases (Rect = tuple[...]), which
# have no signature to show
suppress_warnings = ["myst.xref_missing", "autodoc"]
templates_path = ["_templates"]

autosummary_generate = True
autosummary_imported_members = False
autodoc_default_options = {"members": True, "show-inheritance": False}
autodoc_typehints = "none"  # numpydoc states the types; the signatures keep their hints
numpydoc_show_class_members = False
numpydoc_validation_checks: set[str] = set()
numpydoc_xref_param_type = False

sphinx_gallery_conf = {
    "examples_dirs": "gallery",
    "gallery_dirs": "auto_gallery",
    "filename_pattern": r"/plot_",
    "abort_on_example_error": True,
    "download_all_examples": False,
    "within_subsection_order": "FileNameSortKey",
    "matplotlib_animations": False,
    "remove_config_comments": True,
}

html_theme = "furo"
html_title = f"shaftpad {release}"
html_static_path: list[str] = []


def _escape_bars(app, what, name, obj, options, lines: list[str]) -> None:
    """|x| in a docstring is an absolute value, not a reStructuredText substitution, and the
    "[ARG]... " of a usage line is not the end of a sentence (autosummary would cut the
    summary there, inside its literal). Grid-table rows and line blocks ("| ...") stay."""
    for k, line in enumerate(lines):
        if "|" in line and not re.match(r"\s*(\+|\|\s)", line):
            line = line.replace("|", r"\|")
        if not line.lstrip().startswith((">>>", "...")):  # doctest prompts stay
            line = re.sub(r"\.\.\.(?=\s|\]|,|$)", "…", line)
        lines[k] = line


def setup(app) -> None:
    app.connect("autodoc-process-docstring", _escape_bars, priority=400)
