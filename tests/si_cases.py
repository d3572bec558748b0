"""The steel shaft SI case cut short, for tests that need a [physical] case that runs fast."""

from __future__ import annotations

from pathlib import Path


def short_si_case(folder: Path, cases_dir: Path, t_end: float,
                  n_cells: int | None = None) -> Path:
    """``cases/steel_shaft_bronze_bush.toml`` with ``t_end`` [s] (and ``n_cells``) replaced,
    written to ``folder/si.toml`` (the shaft first seizes at 0.1295 s)."""
    text = (cases_dir / "steel_shaft_bronze_bush.toml").read_text(encoding="utf-8")
    assert "\nt_end = 3.0 " in text and "\nn_cells = 320\n" in text
    text = text.replace("\nt_end = 3.0 ", f"\nt_end = {t_end!r} ")
    if n_cells is not None:
        text = text.replace("\nn_cells = 320\n", f"\nn_cells = {n_cells}\n")
    path = folder / "si.toml"
    path.write_text(text, encoding="utf-8")
    return path
