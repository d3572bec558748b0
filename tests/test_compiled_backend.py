"""The compiled backend against the Python route (the same IDA settings, so the same steps),
its availability checks and fallback, the choice of ``auto``, ``--backend`` and the
``backend`` attribute."""

from __future__ import annotations

import json
import logging
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import shaftpad
from shaftpad import _software
from shaftpad.cli import main as cli_main
from shaftpad.fv.compiled import backend as bk
from shaftpad.fv.compiled import image, sundials
from shaftpad.fv.driver import FVIntegrator
from shaftpad.model.parameters import ParameterError, Parameters

PAPER_CASES = ("acceleration", "acceleration_wear", "braking", "braking_wear")
#: the bound on the switch times of the two backends; measured: below 3e-9 on the paper
#: cases, as both take the same steps and differ only by round-off (the residual's
#: operation order, the linear solvers)
SWITCH_TOL = 1e-8


def run(params, backend, **kwargs):
    integ = FVIntegrator(params, backend=backend, **kwargs)
    result = integ.run(integ.model.rest_state(integ.mesh.n_cells))
    assert result.info["backend"] == backend
    return result


def switch_times(result):
    return np.array([e[0] for e in result.events])


def assert_same_run(python, compiled, state_tol, switch_tol=SWITCH_TOL):
    """The same switches (kind and order) with their times within ``switch_tol``, and the
    output rows within ``state_tol`` (relative to each field's largest value)."""
    assert [e[1:] for e in compiled.events] == [e[1:] for e in python.events]
    difference = np.abs(switch_times(python) - switch_times(compiled))
    assert difference.max(initial=0.0) < switch_tol
    assert compiled.status == python.status
    assert compiled.time.shape == python.time.shape  # the grid and one row per switch
    assert np.abs(compiled.time - python.time).max() < switch_tol
    for name in ("omega1", "slip_velocity", "pressure", "wear", "theta"):
        a, b = np.asarray(python.fields[name]), np.asarray(compiled.fields[name])
        assert np.abs(a - b).max() < state_tol * max(1.0, np.abs(a).max()), name


#: braking_wear's 13th switch (τ = 33.2, a slow stick-to-slip crossing) amplifies the
#: backends' 1e-10 state difference to 2e-8–3e-8 in its time (its 12 earlier switches:
#: below 1.5e-9); the case stops before it
T_END = {"braking_wear": 30.0}


@pytest.mark.parametrize("case", PAPER_CASES)
def test_paper_cases_switch_at_the_same_times(cases_dir, case):
    params = shaftpad.load_case(cases_dir / f"{case}.toml")
    params = params.replace(t_end=T_END.get(case, params.t_end))
    python, compiled = run(params, "python"), run(params, "compiled")
    # both take the same steps: what differs is the residual's round-off
    assert compiled.counters == python.counters
    # the states: measured 6e-10 relative at most, the method error (rtol 1e-6) far above
    assert_same_run(python, compiled, 1e-8)


def property_params(seed, friction):
    """A driven or braking run near the paper's cases, with random wear and mesh."""
    rng = np.random.default_rng(seed)
    braking = seed % 2 == 1
    return Parameters(
        m0=0.0 if braking else float(rng.uniform(0.45, 0.55)),
        omega1_0=float(rng.uniform(3.6, 4.4)) if braking else 0.0,
        k_z=float(rng.uniform(0.0, 0.1)), wear_m=float(rng.choice([1.0, 1.5])),
        n_cells=int(rng.integers(8, 48)), t_end=25.0, friction=friction)


@pytest.mark.parametrize("seed", range(4))
def test_property_runs_agree_hybrid(seed):
    """The hybrid law: every switch is a terminal root, both backends take the same steps."""
    params = property_params(seed, "hybrid")
    python, compiled = run(params, "python"), run(params, "compiled")
    assert len(python.events) >= 2
    assert compiled.counters["n_steps"] == python.counters["n_steps"]
    assert_same_run(python, compiled, 1e-8)


@pytest.mark.parametrize("seed", range(2))
def test_property_runs_agree_regularized(seed):
    """The regularised law's slope 1/ε0 = 10⁴ at w = 0 lets round-off flip IDA's step-size
    choices, so the backends' steps differ (e.g. 720 and 781); their relabel times must then
    agree within the method error, measured against the Python route at rtol / 100."""
    params = property_params(seed, "regularized")
    python, compiled = run(params, "python"), run(params, "compiled")
    fine = run(params.replace(rtol=params.rtol / 100, atol=params.atol / 100), "python")
    assert [e[1:] for e in fine.events] == [e[1:] for e in python.events]
    method_error = np.abs(switch_times(python) - switch_times(fine)).max()
    assert_same_run(python, compiled, 1e-3, switch_tol=2 * method_error)


def test_band_layout_agrees():
    """The band LU on the cumulative-sum unknowns, forced at a size the dense LU would take."""
    params = Parameters(m0=0.0, omega1_0=4.0, k_z=0.01, t_end=12.0, n_cells=30)
    python = run(params, "python", linear_solver="band")
    compiled = run(params, "compiled", linear_solver="band")
    assert compiled.counters == python.counters
    assert_same_run(python, compiled, 1e-8)
    assert python.info["linear_solver"].startswith("band LU")


def test_section_stop_agrees():
    """The stopping hyperplane (root slot 7) and the stick stop, in compiled code."""
    from shaftpad.model.run import STOP_AT_STICK, Hyperplane

    params = Parameters(m0=0.5, omega1_0=0.0, k_z=0.0, t_end=40.0)
    plane = Hyperplane({"omega2": 1.0}, 0.05, direction=1)
    for until in (STOP_AT_STICK, plane):
        ends = []
        for backend in ("python", "compiled"):
            integ = FVIntegrator(params, backend=backend)
            result = integ.run(integ.model.rest_state(integ.mesh.n_cells), until=until)
            ends.append((result.info["stop"], result.final.t))
        assert ends[0][0] == ends[1][0] != "t_end"
        assert abs(ends[0][1] - ends[1][1]) < SWITCH_TOL


def test_gmres_problem_runs_on_the_python_route_with_a_reason(caplog):
    params = Parameters(m0=0.0, omega1_0=4.0, t_end=0.2, n_cells=12)
    bk._said.clear()
    with caplog.at_level(logging.WARNING, logger="shaftpad"):
        integ = FVIntegrator(params, linear_solver="gmres", backend="compiled")
        result = integ.run(integ.model.rest_state(integ.mesh.n_cells))
    assert result.info["backend"] == "python"
    lines = [r.getMessage() for r in caplog.records]
    assert lines == ["shaftpad: linear solver 'gmres': the compiled backend has the dense, "
                     "band and bordered LU only; using the Python route"]


# --- the checks, once per process, and the fallback ---------------------------------------

def test_canary_the_compiled_backend_runs_here():
    """CI must run the compiled backend: the checks pass on this platform."""
    assert bk.unavailable() is None


@pytest.fixture
def fresh_checks(monkeypatch):
    """The once-per-process checks, forgotten for one test and restored afterwards."""
    bk.unavailable.cache_clear()
    sundials.load.cache_clear()
    image.entries.cache_clear()
    bk._said.clear()
    monkeypatch.setattr(bk, "_loaded", [False])
    monkeypatch.setattr(bk, "_python_seconds", [0.0])
    monkeypatch.setattr(bk, "_planned", [0.0])
    yield
    bk.unavailable.cache_clear()
    sundials.load.cache_clear()
    image.entries.cache_clear()
    bk._said.clear()


def broken_numba(monkeypatch):
    monkeypatch.setitem(sys.modules, "numba", None)  # import numba raises ImportError


def no_libraries(monkeypatch, tmp_path):
    monkeypatch.setattr(sundials, "library_dirs", lambda: [tmp_path / "nowhere"])


def other_version(monkeypatch, tmp_path):
    monkeypatch.setattr(sundials, "SUNDIALS_VERSION", "7.1.1")


def other_index(monkeypatch, tmp_path):
    monkeypatch.setattr(sundials, "INDEX_TYPE", "int64_t")


@pytest.mark.parametrize("breakage, reason", [
    (lambda mp, tmp: broken_numba(mp), "numba cannot be imported"),
    (no_libraries, "no SUNDIALS library directory at"),
    (other_version, "scikit-sundae's SUNDIALS is 7.9.0, the compiled backend needs 7.1.1"),
    (other_index, "the compiled backend needs 'int64_t' (int32) and 'double'"),
], ids=["numba", "libraries", "version", "index"])
def test_each_check_falls_back_with_one_line(fresh_checks, monkeypatch, tmp_path, caplog,
                                             breakage, reason):
    breakage(monkeypatch, tmp_path)
    assert reason in bk.unavailable()
    with caplog.at_level(logging.WARNING, logger="shaftpad"):
        for _ in range(3):  # checked and said once
            assert bk.choose("auto", "dense", predicted=1e9) == "python"
    assert len(caplog.records) == 1
    line = caplog.records[0].getMessage()
    assert "\n" not in line and reason in line and line.endswith("using the Python route")
    with pytest.raises(ValueError, match="backend = 'compiled' cannot run here"):
        bk.choose("compiled", "dense")
    with pytest.raises(ParameterError, match="backend = 'compiled' cannot run here"):
        shaftpad.simulate(Parameters(t_end=0.1), backend="compiled")


def test_checks_run_once_per_process(fresh_checks, monkeypatch):
    calls = []
    check = sundials._check_build
    monkeypatch.setattr(sundials, "_check_build", lambda: calls.append(1) or check())
    for _ in range(3):
        assert bk.unavailable() is None
        FVIntegrator(Parameters(n_cells=4, t_end=0.1), backend="auto")
    assert calls == [1]


def test_announced_runs_count_toward_the_load(fresh_checks):
    """Runs announced by their predicted Python-route time together (a sweep's points)
    make ``auto`` take the compiled backend for the first of them once they outweigh its
    load, and not before."""
    short = bk.LOAD_SECONDS / 10
    bk.plan(0.5 * bk.LOAD_SECONDS)
    assert bk.choose("auto", "dense", predicted=short) == "python"
    bk.plan(0.25 * bk.LOAD_SECONDS)  # a smaller announcement does not lower the plan
    assert bk.choose("auto", "dense", predicted=short) == "python"
    bk.plan(2.0 * bk.LOAD_SECONDS)
    assert bk.choose("auto", "dense", predicted=short) == "compiled"
    assert bk.choose("python", "dense", predicted=short) == "python"


@pytest.mark.parametrize("points, compiled", [(2, False), (200, True)])
def test_a_sweep_announces_its_runs(fresh_checks, monkeypatch, points, compiled):
    """run_sweep tells the backend rule the predicted time of its runs: a sweep whose runs
    outweigh the load runs on the compiled backend from its first point, a small one on
    the Python route."""
    from shaftpad.analysis.studies.sweep import run_sweep
    from shaftpad.analysis.studies.sweep.grid import Axis
    from shaftpad.simulation import run_result

    monkeypatch.delenv(bk.BACKEND_ENV, raising=False)
    base = Parameters(n_cells=4, t_end=3.0)
    # the load against which the sweep's predicted work is weighed: 50 such runs
    monkeypatch.setattr(bk, "LOAD_SECONDS", 50 * bk.predicted_seconds(4, 3.0))
    seen = []

    def runner(params):  # the sweep's own runner, noting the backend of each run
        result = run_result(params)
        seen.append(result.info["backend"])
        return result

    values = tuple(np.linspace(0.0, 0.1, points).tolist())
    ds = run_sweep(base, [Axis("k_z", values)], workers=1, progress=None, runner=runner)
    assert int((ds["status"] == "completed").sum()) == points
    assert seen and all(b == ("compiled" if compiled else "python") for b in seen), seen


def test_auto_takes_compiled_where_it_wins(fresh_checks):
    short = 0.5 * bk.LOAD_SECONDS
    assert bk.choose("auto", "dense", predicted=short) == "python"  # cheaper than the load
    assert bk.choose("auto", "dense", predicted=2 * bk.LOAD_SECONDS) == "compiled"
    bk._loaded[0] = False
    bk.python_time(bk.LOAD_SECONDS * 1.01)  # the rent paid so far equals the price
    assert bk.choose("auto", "dense", predicted=short) == "compiled"
    bk._python_seconds[0] = 0.0
    bk._loaded[0] = True  # already paid in this process
    assert bk.choose("auto", "band", predicted=0.0) == "compiled"
    assert bk.choose("python", "dense", predicted=1e9) == "python"


def test_without_an_image_auto_weighs_runs_against_the_build(fresh_checks, monkeypatch,
                                                               tmp_path):
    """On a machine with no machine code yet, a run worth the load but not the build takes
    the Python route (the first run of a short case does not compile for most of a
    minute); one worth the build, or runs announced together, build it."""
    monkeypatch.setenv("SHAFTPAD_CACHE_DIR", str(tmp_path))  # an empty cache
    assert not bk.image_ready()
    assert bk.BUILD_SECONDS > 10 * bk.LOAD_SECONDS
    middle = 0.5 * bk.BUILD_SECONDS
    assert bk.choose("auto", "dense", predicted=middle) == "python"
    bk.plan(2 * bk.BUILD_SECONDS)  # announced runs worth the build: it is built
    assert bk.choose("auto", "dense", predicted=0.0) == "compiled"
    assert bk.image_ready() and len(list(tmp_path.glob("compiled-*.image"))) == 1


def test_backend_values_are_checked(monkeypatch):
    with pytest.raises(ParameterError, match=r"backend = 'fast' is not allowed: must be one "
                                             r"of auto, compiled, python"):
        shaftpad.simulate(Parameters(t_end=0.1), backend="fast")
    monkeypatch.setenv("SHAFTPAD_BACKEND", "numba")
    with pytest.raises(ParameterError, match=r"SHAFTPAD_BACKEND = 'numba' is not allowed"):
        shaftpad.simulate(Parameters(t_end=0.1))


# --- the command line and the file ----------------------------------------------------------

@pytest.mark.parametrize("backend", ["python", "compiled"])
def test_cli_backend_option_and_attribute(tmp_path, cases_dir, backend):
    out = tmp_path / "run.nc"
    case = tmp_path / "short.toml"
    case.write_text("m0 = 0.0\nomega1_0 = 4.0\nt_end = 2.0\nn_cells = 10\n", encoding="utf-8")
    assert cli_main(["run", str(case), "-o", str(out), "-q", "--backend", backend]) == 0
    with xr.open_dataset(out) as ds:
        assert ds.attrs["backend"] == backend
        assert ("ctypes" in ds.attrs["integrator"]) == (backend == "compiled")


def test_cli_compiled_where_it_cannot_run_exits_2(fresh_checks, monkeypatch, tmp_path, capsys):
    broken_numba(monkeypatch)
    code = cli_main(["run", "cases/braking.toml", "-o", str(tmp_path / "x.nc"),
                     "--backend", "compiled"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert err[0].startswith("shaftpad run: error: --backend compiled cannot run here: "
                             "numba cannot be imported")
    assert not (tmp_path / "x.nc").exists()


def test_every_simulating_command_takes_backend():
    from shaftpad.cli import build_parser

    parser = build_parser()
    for argv in (["run", "c.toml"], ["compare", "c.toml"], ["sweep", "c.toml"],
                 ["cycles", "c.toml"], ["continue", "c.toml", "--param", "m0"],
                 ["bifurcation", "c.toml", "--param", "m0"],
                 ["fit", "c.toml", "--data", "m.nc", "--free", "m0"],
                 ["stability", "c.toml", "--map", "m.nc"]):
        args, _ = parser.parse_known_args([*argv, "--backend", "python"])
        assert args.backend == "python", argv[0]


def test_cli_mirrors_the_backend_names():
    from shaftpad.cli import common

    assert common.BACKENDS == bk.BACKENDS and common.BACKEND_ENV == bk.BACKEND_ENV


# --- the cache directory ---------------------------------------------------------------------

CACHE_PROBE = """
import os, shaftpad.fv.compiled, numba.core.config as c
print(os.environ["NUMBA_CACHE_DIR"]); print(c.CACHE_DIR)
"""


def test_numba_cache_in_the_user_cache_directory(tmp_path):
    env = {k: v for k, v in __import__("os").environ.items()
           if k not in ("NUMBA_CACHE_DIR", "SHAFTPAD_CACHE_DIR")}
    env["XDG_CACHE_HOME"] = str(tmp_path / "xdg")
    done = subprocess.run([sys.executable, "-c", CACHE_PROBE], env=env, capture_output=True,
                          text=True, timeout=120, check=True)
    expected = str(tmp_path / "xdg" / "shaftpad" / "numba")
    assert done.stdout.split() == [expected, expected]


def test_unwritable_cache_directory_falls_back_to_the_temporary_one(tmp_path, monkeypatch):
    from shaftpad import _software as cache

    locked = tmp_path / "locked"  # a read-only home or install (os.access says so, as it
    monkeypatch.delenv("SHAFTPAD_CACHE_DIR", raising=False)  # would for a user, not root)
    monkeypatch.setenv("XDG_CACHE_HOME", str(locked))
    monkeypatch.setattr(cache.os, "access", lambda path, mode: locked not in Path(path).parents)
    monkeypatch.setattr(cache.tempfile, "gettempdir", lambda: str(tmp_path / "tmp"))
    chosen = cache.cache_dir()
    assert chosen is not None and chosen.is_relative_to(tmp_path / "tmp")
    assert chosen.is_dir()


def test_the_build_report_is_kept_in_the_cache_while_its_file_is_unchanged(monkeypatch,
                                                                           tmp_path):
    """scikit-sundae's build is asked once and then read from the user cache; a changed
    extension file (another install) asks again, and a cached build that differs from the
    one the backend needs is refused like a reported one."""
    monkeypatch.setenv("SHAFTPAD_CACHE_DIR", str(tmp_path))
    first = _software.reported_build()
    assert first == ("7.9.0", "int", "double")
    saved = json.loads(_software._build_cache_file().read_text())
    assert saved["key"] == _software._build_key() and tuple(saved["build"]) == first
    saved["build"][0] = "7.1.1"  # as if the file now came from another build
    _software._build_cache_file().write_text(json.dumps(saved))
    with pytest.raises(sundials.SundialsUnavailable, match="SUNDIALS is 7.1.1"):
        sundials._check_build()
    key = _software._build_key()
    monkeypatch.setattr(_software, "_build_key", lambda: [key[0], key[1], key[2] + 1])
    assert _software.reported_build() == first  # asked again, and cached again
    assert json.loads(_software._build_cache_file().read_text())["key"][2] == key[2] + 1


#: a compiled run in a fresh process, noting which modules import scipy.sparse first
FRESH_RUN = """
import builtins, sys
importers = set()
real_import = builtins.__import__

def watch(name, globals=None, locals=None, fromlist=(), level=0):
    if "scipy.sparse" not in sys.modules and (name.startswith("scipy.sparse") or (
            name == "scipy" and "sparse" in (fromlist or ()))):
        importers.add((globals or {}).get("__name__", "?"))
    return real_import(name, globals, locals, fromlist, level)

builtins.__import__ = watch
import shaftpad
ds = shaftpad.simulate(shaftpad.Parameters(n_cells=8, t_end=2.0), backend="compiled").load()
print(ds.attrs["backend"], *(m in sys.modules for m in ("numba", "sksundae", "scipy.optimize")),
      sorted(m for m in importers if m.startswith("shaftpad")))
print(ds.attrs["source"])
"""


def test_a_compiled_run_imports_neither_numba_nor_scikit_sundae_nor_scipy():
    """The compiled route on a dense grid needs none of them in a process (together over a
    second of start-up): a fresh process that runs it and reads its result, with its
    machine code already built, has imported neither numba nor scikit-sundae nor
    scipy.optimize, and no module of shaftpad has imported scipy.sparse (dask.array,
    which xarray imports where dask is installed, does); the file's provenance still
    names scikit-sundae's and SUNDIALS's versions."""
    image.entries()  # built (if this machine had no image yet) before the fresh process
    out = subprocess.run([sys.executable, "-c", FRESH_RUN], capture_output=True, text=True,
                         check=True, timeout=600).stdout.splitlines()
    assert out[0] == "compiled False False False []"
    assert "scikit-sundae " in out[1] and "SUNDIALS 7.9.0" in out[1]


def test_each_installation_keeps_its_own_build_report(monkeypatch, tmp_path):
    """Two environments used in turn (another scikit-sundae file) keep one cache file each,
    so neither asks scikit-sundae again after the other ran."""
    monkeypatch.setenv("SHAFTPAD_CACHE_DIR", str(tmp_path))
    key = _software._build_key()
    here = _software.reported_build()
    elsewhere = [key[0] + ".elsewhere", key[1], key[2]]
    monkeypatch.setattr(_software, "_build_key", lambda: elsewhere)
    assert _software.reported_build() == here
    files = sorted(tmp_path.glob(f"{_software.BUILD_CACHE}-*.json"))
    assert len(files) == 2
    assert sorted(json.loads(f.read_text())["key"][0] for f in files) == sorted(
        [key[0], elsewhere[0]])
