"""Small analysis functions used by several test modules (not part of the package API)."""

from __future__ import annotations

import numpy as np
import xarray as xr
from scipy import integrate

from shaftpad.model.modes import Mode
from shaftpad.model.parameters import Parameters

#: the paper's acceleration load without wear on 8 cells (a stable one-stick cycle), as a
#: case file's text and as parameters
CYCLE_CASE_TEXT = "m0 = 0.5\nomega1_0 = 0.0\nk_z = 0.0\nn_cells = 8\noutput_step = 0.05\n"
CYCLE = Parameters(m0=0.5, omega1_0=0.0, k_z=0.0, n_cells=8, output_step=0.05)


def write_case(folder, text: str = CYCLE_CASE_TEXT, name: str = "cycle.toml"):
    """The case file ``folder/name`` holding ``text``."""
    path = folder / name
    path.write_text(text)
    return path


def intervals(ds: xr.Dataset, mode: Mode) -> list[tuple[float, float]]:
    """(start, end) of each phase in ``mode`` from the event table (end = τ_end if open)."""
    t = ds.event_time.values
    before, after = ds.event_mode_before.values, ds.event_mode_after.values
    out, start = [], None
    if int(ds["mode"].values[0]) == mode:
        start = float(ds.tau.values[0])
    for tk, b, a in zip(t, before, after, strict=True):
        if a == mode and b != mode:
            start = float(tk)
        elif b == mode and a != mode and start is not None:
            out.append((start, float(tk)))
            start = None
    if start is not None:
        out.append((start, float(ds.tau.values[-1])))
    return out


def zero_crossings(t: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Times where f changes sign, by linear interpolation between samples."""
    s = np.sign(f)
    k = np.nonzero(s[:-1] * s[1:] < 0)[0]
    return t[k] - f[k] * (t[k + 1] - t[k]) / (f[k + 1] - f[k])


def first_local_max(t: np.ndarray, f: np.ndarray) -> float:
    """Time of the first local maximum of f (a parabola through the three samples)."""
    k = int(np.argmax(np.diff(f) < 0))
    if k == 0:
        raise ValueError("no local maximum")
    f0, f1, f2 = f[k - 1], f[k], f[k + 1]
    dt = t[k + 1] - t[k]
    return float(t[k] + 0.5 * dt * (f0 - f2) / (f0 - 2 * f1 + f2))


def time_integral(t: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Cumulative integral of f(t) from t[0] (Simpson's rule, scipy)."""
    return integrate.cumulative_simpson(f, x=t, initial=0.0)
