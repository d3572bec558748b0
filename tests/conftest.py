"""Shared fixtures: the paper's four cases, solved once per test session."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

import shaftpad  # noqa: E402

CASES_DIR = Path(__file__).resolve().parents[1] / "cases"
PAPER_CASES = ("acceleration", "acceleration_wear", "braking", "braking_wear")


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
