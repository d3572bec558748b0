"""The documentation in the repository: ``shaftpad params``, the help texts, the pages
generated from the code, and links that stay inside the repository."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import math
import re
from pathlib import Path

import pytest

from shaftpad.cli import build_parser, main
from shaftpad.model.parameters import ParameterError, Parameters

ROOT = Path(__file__).resolve().parents[1]
FIELDS = [f.name for f in dataclasses.fields(Parameters)]


def _generator():
    spec = importlib.util.spec_from_file_location("docs_generate", ROOT / "docs" / "generate.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _words(text: str) -> set[str]:
    return set(re.split(r"[\s,;()`]+", text))


# --- shaftpad params and --help -------------------------------------------------------------


def test_params_lists_every_field(capsys):
    assert main(["params"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [ln.split()[0] for ln in lines[1:]] == FIELDS
    for ln, f in zip(lines[1:], dataclasses.fields(Parameters), strict=True):
        assert f.metadata["range"] in ln


def test_params_json_matches_the_dataclass(capsys):
    assert main(["params", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["name"] for r in rows] == FIELDS
    defaults = Parameters().as_dict()
    for r in rows:
        assert r["default"] == defaults[r["name"]]
        assert r["meaning"] and r["range"] and r["units"]
        assert all(isinstance(n, int) and 1 <= n <= 27 for n in r["equations"])
    by_name = {r["name"]: r for r in rows}
    assert by_name["k_z"]["equations"] == [18] and by_name["phi1_0"]["equations"] == [16]
    assert by_name["n_cells"]["equations"] == []


@pytest.mark.parametrize("verb", ["run", "compare", "stability"])
def test_help_names_every_parameter(verb, capsys):
    assert main([verb, "--help"]) == 0
    out = capsys.readouterr().out
    assert set(FIELDS) <= _words(out) and "shaftpad params" in out


def _accepts(name: str, value) -> bool:
    # a t_end probe brings its own output_step, which must not exceed it
    extra = {"output_step": value} if name == "t_end" else {}
    try:
        Parameters(**{name: value}, **extra)
    except ParameterError:
        return False
    return True


def _probes(text: str) -> tuple[list, list]:
    """Values just inside and just outside the range ``text`` (the words of the metadata)."""
    if text == "> 0":
        return [1e-300, 1e300], [0.0, -1.0]
    if text == ">= 0":
        return [0.0, 1e300], [-1e-300]
    if text == "any finite number":
        return [-1e300, 0.0, 1e300], [math.inf, math.nan]
    if text == "(0, 1)":
        return [1e-300, 0.999], [0.0, 1.0]
    if text == "> 0 and <= t_end":
        t_end = Parameters().t_end
        return [1e-300, t_end], [0.0, t_end * (1 + 1e-12)]
    if m := re.fullmatch(r"integer in \[(\d+), (\d+)\]", text):
        lo, hi = int(m[1]), int(m[2])
        return [lo, hi], [lo - 1, hi + 1, lo + 0.5]
    if m := re.fullmatch(r"\((\S+), (\S+)\)", text):
        lo, hi = float(m[1]), float(m[2])
        return [lo + 1e-9, hi - 1e-9], [lo, hi]
    if m := re.fullmatch(r">= (\S+)", text):
        return [float(m[1]), 1e300], [float(m[1]) * (1 - 1e-9)]
    if m := re.fullmatch(r"\[(\S+), (\S+)\]", text):
        lo, hi = float(m[1]), float(m[2])
        return [lo, hi], [lo * (1 - 1e-9), hi * (1 + 1e-9)]
    if " or " in text:
        allowed = [w.strip("'") for w in text.split(" or ")]
        return allowed, ["".join(allowed)]
    raise AssertionError(f"no probe for the range text {text!r} of a parameter")


@pytest.mark.parametrize("field", dataclasses.fields(Parameters), ids=FIELDS)
def test_range_text_is_what_the_validators_accept(field):
    inside, outside = _probes(field.metadata["range"])
    assert all(_accepts(field.name, v) for v in inside), inside
    assert not any(_accepts(field.name, v) for v in outside), outside


# --- generated pages ------------------------------------------------------------------------


def test_generated_pages_are_up_to_date():
    generator = _generator()
    first = (ROOT / "docs" / "cli" / "index.md").read_text(encoding="utf-8").splitlines()[0]
    if f"({generator.PYTHON})" not in first:
        pytest.skip(f"pages generated with another Python than {generator.PYTHON}: "
                    "argparse's layout differs")
    stale = generator.stale()
    assert not stale, f"run `python docs/generate.py`: out of date {stale}"


def test_one_cli_page_per_verb():
    pages = _generator().pages()
    verbs = {p.stem for p in pages if p.parent.name == "cli"} - {"index"}
    (sub,) = [a for a in build_parser()._actions if a.dest == "command"]
    assert verbs == set(sub.choices)
    assert "params" in verbs


# --- links and references -------------------------------------------------------------------

_LINK = re.compile(r"\]\(([^)\s]+)\)")


@pytest.mark.parametrize("page", ["README.md", *sorted(
    str(p.relative_to(ROOT)) for p in (ROOT / "docs").rglob("*.md"))])
def test_links_stay_inside_the_repository(page):
    for target in _LINK.findall((ROOT / page).read_text(encoding="utf-8")):
        assert not re.match(r"[a-z]+:", target), f"{page} links outside: {target}"
        path = ((ROOT / page).parent / target.split("#")[0]).resolve()
        assert path.is_relative_to(ROOT) and path.exists(), f"{page}: broken link {target}"


def test_readme_links_into_docs():
    links = _LINK.findall((ROOT / "README.md").read_text(encoding="utf-8"))
    for page in ("docs/model.md", "docs/howto.md", "docs/parameters.md", "docs/cli/index.md"):
        assert page in links


# references a reader of the repository cannot follow: notes kept outside it, tracker numbers
_OUTSIDE = re.compile("|".join(["MODEL[.]md", "shared[/]", "issue [0-9]"]))


def test_no_references_outside_the_repository():
    files = [ROOT / "README.md", ROOT / "Makefile"]
    for folder in ("docs", "tests", "benchmarks", "cases"):
        files += [p for p in (ROOT / folder).rglob("*") if p.suffix in (".md", ".py", ".toml")]
    hits = [f"{p.relative_to(ROOT)}:{k + 1}" for p in files
            for k, line in enumerate(p.read_text(encoding="utf-8").splitlines())
            if _OUTSIDE.search(line)]
    assert not hits, hits


def test_every_figure_shown_is_made_by_a_gallery_script():
    spec = importlib.util.spec_from_file_location("check_figures",
                                                  ROOT / "docs" / "check_figures.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.problems() == []
    # and the check can fail: a figure outside docs/figures/ is reported
    assert "docs/figures/fig2.png" in {str(p.relative_to(ROOT)) for p in module.shown()}
