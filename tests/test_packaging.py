"""The habits of a released package: ``python -m shaftpad``, its metadata, the optional
dask extra, and process pools that start where ``forkserver`` does not exist."""

from __future__ import annotations

import math
import multiprocessing
import subprocess
import sys
import tomllib
from pathlib import Path
from types import SimpleNamespace

import pytest

import shaftpad
from shaftpad.analysis.studies.sweep import executors, parse_grid, run_sweep
from shaftpad.cli import main
from shaftpad.model.parameters import Parameters

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))


def test_python_dash_m_shaftpad_is_the_command():
    done = subprocess.run([sys.executable, "-m", "shaftpad", "--version"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == f"shaftpad {shaftpad.__version__}"


def test_metadata_declares_types_and_extras():
    project = PYPROJECT["project"]
    assert "Typing :: Typed" in project["classifiers"]
    assert (Path(shaftpad.__file__).parent / "py.typed").is_file()
    assert "py.typed" in PYPROJECT["tool"]["setuptools"]["package-data"]["shaftpad"]
    # distributed serves only --scheduler: an extra, not a dependency of every install
    assert not any(d.startswith("distributed") for d in project["dependencies"])
    assert any(d.startswith("distributed") for d in project["optional-dependencies"]["dask"])
    # every "Programming Language :: Python :: 3.X" is allowed by requires-python
    low = tuple(int(x) for x in project["requires-python"].removeprefix(">=").split("."))
    for c in project["classifiers"]:
        version = c.removeprefix("Programming Language :: Python :: ")
        if version.startswith("3.") and version != c:
            assert tuple(int(x) for x in version.split(".")) >= low, c


def test_scheduler_without_distributed_names_the_extra(tmp_path, capsys, monkeypatch):
    for name in [m for m in sys.modules if m == "distributed" or m.startswith("distributed.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if it were not installed
    case = tmp_path / "case.toml"
    case.write_text("m0 = 0.0\nomega1_0 = 4.0\nt_end = 1.0\nn_cells = 10\n", encoding="utf-8")
    out = tmp_path / "s.nc"
    code = main(["sweep", str(case), "--grid", "k_z=0,0.1", "--scheduler", "tcp://h:8786",
                 "-o", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert "--scheduler" in err[0] and "shaftpad[dask]" in err[0]
    assert not out.exists()


def test_pool_starts_with_spawn_where_there_is_no_forkserver(monkeypatch):
    base = Parameters(m0=0.0, omega1_0=4.0, k_z=0.01, t_end=6.0, n_cells=10)
    grid = [parse_grid("k_z=0,0.1")]
    serial = run_sweep(base, grid, workers=1, progress=None)
    # as on Windows: no fork, no forkserver (the module's own view of the platform only)
    monkeypatch.setattr(executors, "sys", SimpleNamespace(platform="win32"))
    monkeypatch.setattr(multiprocessing, "get_all_start_methods", lambda: ["spawn"])
    assert executors._context().get_start_method() == "spawn"
    executors.close_shared_pool()
    try:
        spawned = run_sweep(base, grid, workers=2, progress=None)
    finally:
        executors.close_shared_pool()  # the next test gets a pool of its own platform
    for name in ("n_stick", "stick_time", "p_max", "final_wear", "final_omega1"):
        for a, b in zip(serial[name].values, spawned[name].values, strict=True):
            assert a == b or (math.isnan(a) and math.isnan(b)), name


@pytest.mark.parametrize("target", ["run", "test", "docs"])
def test_make_targets_install_only_their_extras(target):
    """``make run`` installs the package alone, ``make test`` the test extra, ``make docs``
    the docs extra (read from the Makefile: what each stamp's recipe installs)."""
    text = (ROOT / "Makefile").read_text(encoding="utf-8")
    stamp = {"run": "$(RUN_STAMP)", "test": "$(STAMP)", "docs": "$(DOCS_STAMP)"}[target]
    recipe = text.split(f"\n{stamp}:", 1)[1].split("\n\n", 1)[0]
    wanted = {"run": "-e .\n", "test": "-e '.[test]'", "docs": "-e '.[docs]'"}[target]
    assert wanted in recipe + "\n", recipe
    assert f"\n{target}: {stamp}" in text
