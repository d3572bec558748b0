"""Shared fixtures: the paper's four cases, solved once per test session."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

import shaftpad  # noqa: E402

CASES_DIR = Path(__file__).resolve().parents[1] / "cases"
PAPER_CASES = ("acceleration", "acceleration_wear", "braking", "braking_wear")


@pytest.fixture(scope="session", autouse=True)
def compiled_backend_loaded():
    """Load the compiled backend before any test, so that ``backend="auto"`` takes it in
    every test alike (not only after some test has loaded it) and the suite exercises it;
    where it cannot run, every test runs on the Python route."""
    from shaftpad.fv.compiled.backend import preload, unavailable

    if unavailable() is None:
        preload()


@pytest.fixture(scope="session")
def cases_dir() -> Path:
    return CASES_DIR


@pytest.fixture(scope="session")
def paper_runs():
    """name → Dataset of the four paper cases with the default (hybrid) settings."""
    return {name: shaftpad.simulate(shaftpad.load_case(CASES_DIR / f"{name}.toml"))
            for name in PAPER_CASES}


@pytest.fixture(scope="session")
def paper_runs_regularized():
    """The same four cases with the regularised friction law (23)."""
    return {name: shaftpad.simulate(shaftpad.load_case(CASES_DIR / f"{name}.toml",
                                                       friction="regularized"))
            for name in PAPER_CASES}
