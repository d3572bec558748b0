"""Shared fixtures: the paper's four cases, solved once per test session."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

import shaftpad  # noqa: E402

CASES_DIR = Path(__file__).resolve().parents[1] / "cases"
PAPER_CASES = ("acceleration", "acceleration_wear", "braking", "braking_wear")


def pytest_report_header(config):
    """The backend the suite runs on, in pytest's header (CI's log shows it)."""
    from shaftpad.fv.compiled.backend import BACKEND_ENV, unavailable

    reason = unavailable()
    chosen = os.environ.get(BACKEND_ENV) or ("compiled" if reason is None else "python")
    return f"shaftpad backend: {chosen}" + ("" if reason is None else f" ({reason})")


@pytest.fixture(scope="session", autouse=True)
def compiled_backend_loaded():
    """Every run of the suite, and of its worker processes, on one backend: the compiled one
    (loaded first), unless it cannot run here or ``SHAFTPAD_BACKEND`` names another; the
    tests of the Python route ask for it by name."""
    from shaftpad.fv.compiled.backend import BACKEND_ENV, preload, unavailable

    default = "compiled" if unavailable() is None else "python"
    if os.environ.setdefault(BACKEND_ENV, default) == "compiled":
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


@pytest.fixture
def saved_figures(monkeypatch) -> dict[str, object]:
    """File name → Figure of every figure a command saves with
    :func:`shaftpad.plots.runs.save_figure` (which still writes the file), as the commands
    and :mod:`shaftpad.plots.paper` call it: the figure drawn is inspected, not the bytes."""
    import shaftpad.plots.paper as paper
    import shaftpad.plots.runs as runs

    saved: dict[str, object] = {}
    real = runs.save_figure

    def keep(fig, path, dpi=150):
        saved[Path(path).name] = fig
        return real(fig, path, dpi)

    for module in (runs, paper):
        monkeypatch.setattr(module, "save_figure", keep)
    return saved
