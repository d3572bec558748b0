"""The architecture as a test: imports run one way between the subpackages, the product cites
only its own docs, and the scikit-sundae private API the FV driver relies on is still there."""

import ast
import re
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "shaftpad"

#: subpackage → the shaftpad subpackages (and top-level modules) it must not import
FORBIDDEN = {
    "model": {"fv", "kernel", "analysis", "io", "plots", "cli", "simulation"},
    "fv": {"kernel", "analysis", "io", "plots", "cli", "simulation"},
    "kernel": {"fv", "analysis", "io", "plots", "cli", "simulation"},
    "io": {"fv", "kernel", "analysis", "plots", "cli", "simulation"},
    "analysis": {"plots", "cli"},
    "plots": {"fv", "kernel", "cli", "simulation"},
}


def shaftpad_imports(path: Path) -> set[str]:
    """The first component under ``shaftpad.`` of every import in a module (at any depth)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        names = []
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module]
        elif isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        for name in names:
            parts = name.split(".")
            if parts[0] == "shaftpad" and len(parts) > 1:
                found.add(parts[1])
    return found


def test_no_relative_imports():
    """Absolute imports only, so that the checks below see every dependency."""
    for path in SRC.rglob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        relative = [n.lineno for n in ast.walk(tree)
                    if isinstance(n, ast.ImportFrom) and n.level > 0]
        assert not relative, f"{path.relative_to(SRC)}: relative import at lines {relative}"


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_imports_run_one_way(package):
    bad = {}
    for path in (SRC / package).rglob("*.py"):
        wrong = shaftpad_imports(path) & FORBIDDEN[package]
        if wrong:
            bad[str(path.relative_to(SRC))] = sorted(wrong)
    assert not bad, f"forbidden imports from {package}/: {bad}"


def test_the_checker_sees_a_forbidden_import(tmp_path):
    """The control: an fv module importing the kernel is caught."""
    module = tmp_path / "x.py"
    module.write_text("from shaftpad.kernel.stepper import KernelStepper\nimport shaftpad.io\n")
    assert shaftpad_imports(module) == {"kernel", "io"}


def test_switching_rules_live_in_the_model_only():
    """The transition table's decisions are made in model/hybrid.py: no integrator compares
    the gap rate or runs the stick test itself."""
    rule = re.compile(r"gap_rate_apart\s*[<>]|\bstick_test\(|contact_entry_mode\(")
    for path in SRC.rglob("*.py"):
        if path == SRC / "model" / "hybrid.py":
            continue
        hits = [i + 1 for i, line in enumerate(path.read_text(encoding="utf-8").splitlines())
                if rule.search(line)]
        assert not hits, f"{path.relative_to(SRC)} decides a switch at lines {hits}"


def test_the_friction_law_is_chosen_once():
    for path in SRC.rglob("*.py"):
        if path.name in ("friction.py", "parameters.py"):
            continue
        text = path.read_text(encoding="utf-8")
        assert not re.search(r"friction\s*[!=]=", text), \
            f"{path.relative_to(SRC)} dispatches on the friction law"


def test_product_cites_only_its_own_docs():
    # (spelled in pieces so that this file does not match the check of tests/test_docs.py)
    pattern = re.compile("MODEL" + r"\.md|" + "sha" + "red/|" + r"(?i:\bissue" + r" \d)")
    for path in SRC.rglob("*.py"):
        for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            assert not pattern.search(line), f"{path.relative_to(SRC)}:{i}: {line.strip()}"


def test_scikit_sundae_private_api_is_as_expected():
    """The canary: fails with a clear message if a scikit-sundae release moves the event
    lists that the segment solver reads and clears."""
    from shaftpad.fv.sundae import check_private_api

    check_private_api()
