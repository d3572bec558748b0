"""The stability map over (m0, γ) at a fixed Bi: the paper's four cases (Section 3) and where
no stationary state (24)–(25) is stable, so that self-excited stick–slip is expected; and a
check of the map against simulations at a handful of points.

Every grid point is analysed by :mod:`shaftpad.analysis.stability`: the states of (25), the
case, and for each state the number of roots of (26) with Re s > 0 (argument principle).
The result is a Dataset (coords ``m0``, ``gamma``; CF flags for ``case``) written with
:func:`shaftpad.io.dataset.write_netcdf`, and a figure drawn with matplotlib's Agg canvas.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import xarray as xr

from shaftpad.analysis.stability import ContourError, classify, stationary_states, unstable_count
from shaftpad.io.dataset import write_netcdf
from shaftpad.io.files import atomic_write
from shaftpad.io.provenance import parameters_doc, provenance_attrs, python_history
from shaftpad.model.modes import Mode
from shaftpad.model.parameters import ParameterError, Parameters
from shaftpad.model.switching import SimulationError
from shaftpad.simulation import simulate

__all__ = ["DEFAULT_CHECKS", "check_point", "compute_map", "map_figure", "run_map"]

#: default ranges of the map
M0_RANGE = (0.0, 1.0)
GAMMA_RANGE = (0.0, 40.0)
#: (m0, γ) points simulated by :func:`check_point`: every case and both sides of the boundary
DEFAULT_CHECKS = ((0.5, 20.0), (0.7, 30.0), (0.5, 0.5), (0.1, 1.0), (0.8, 10.0), (0.25, 30.0),
                  (0.35, 5.0), (0.4, 9.5), (0.6, 12.0))
#: settings of the check runs: the paper's smooth law (23), no wear, start from rest
CHECK_SETTINGS = dict(k_z=0.0, friction="regularized", t_end=120.0, n_cells=16,
                      output_step=0.05, phi1_0=0.0, omega1_0=0.0)
#: a slip phase whose w varies by less than this (relative) over the second half is steady
STEADY_SPREAD = 0.02

CASE_MEANINGS = ("one_sliding_state_rising_friction three_states stick_state_only "
                 "one_sliding_state_falling_friction")
VERDICTS = ("steady_slip", "steady_stick", "stick_slip", "slip_oscillation", "separation",
            "failed")


def _point(params: Parameters) -> tuple[int, int, int, float, int]:
    """(case, n_states, n_unstable_states, ω of the fastest sliding state, its stability)."""
    states = stationary_states(params)
    unstable = 0
    fastest_stable = -1
    omega = np.nan
    for st in states:
        try:
            n = unstable_count(st, params)
        except ContourError:  # a fold of (25): a root at s = 0 sits on the contour
            n = -1
        unstable += n != 0
        if st.kind == "slip":
            omega, fastest_stable = st.omega, int(n == 0)
    return classify(states), len(states), unstable, omega, fastest_stable


def compute_map(params: Parameters, m0: Sequence[float], gamma: Sequence[float]) -> xr.Dataset:
    """The stability map of ``params`` (its Bi, ε, a_M, h, ω̃, friction law) over m0 × γ."""
    m0 = np.asarray(m0, dtype=float)
    gamma = np.asarray(gamma, dtype=float)
    if m0.ndim != 1 or gamma.ndim != 1 or m0.size < 1 or gamma.size < 1:
        raise ParameterError("the map needs at least one value of 'm0' and of 'gamma'")
    shape = (m0.size, gamma.size)
    case = np.zeros(shape, np.int8)
    n_states = np.zeros(shape, np.int8)
    n_unstable = np.zeros(shape, np.int8)
    omega = np.full(shape, np.nan)
    sliding_stable = np.full(shape, -1, np.int8)
    for i, m in enumerate(m0):
        for j, g in enumerate(gamma):
            pr = params.replace(m0=float(m), gamma=float(g), k_z=0.0)
            case[i, j], n_states[i, j], n_unstable[i, j], omega[i, j], sliding_stable[i, j] = (
                _point(pr))
    expected = (n_unstable == n_states).astype(np.int8)
    attrs = {k: v for k, v in params.as_dict().items() if k not in ("m0", "gamma", "k_z")}
    attrs.update(k_z=0.0, title="stability map of the stationary states (24)-(25)",
                 method="roots of (26) with Re s > 0 counted by the argument principle",
                 Conventions="CF-1.10", parameters_doc=parameters_doc(Parameters),
                 **provenance_attrs(python_history("shaftpad.analysis.stability_map."
                                                   "compute_map(...)")))
    one = {"units": "1"}
    ds = xr.Dataset(
        {
            "case": (("m0", "gamma"), case, {
                "long_name": "case of the paper's classification (Section 3)",
                "flag_values": np.array([1, 2, 3, 4], np.int8), "flag_meanings": CASE_MEANINGS}),
            "n_states": (("m0", "gamma"), n_states,
                         {"long_name": "number of stationary states of (25)", **one}),
            "n_unstable_states": (("m0", "gamma"), n_unstable, {
                "long_name": "stationary states with a root of (26) in Re s > 0", **one}),
            "omega_sliding": (("m0", "gamma"), omega, {
                "long_name": "slip speed of the fastest sliding state", **one}),
            "sliding_stable": (("m0", "gamma"), sliding_stable, {
                "long_name": "fastest sliding state stable (1), unstable (0), none (-1)",
                **one}),
            "stick_slip_expected": (("m0", "gamma"), expected, {
                "long_name": "no stationary state is stable: self-excited vibration expected",
                **one}),
        },
        coords={
            "m0": ("m0", m0, {"long_name": "applied moment m0", **one}),
            "gamma": ("gamma", gamma, {"long_name": "thermomechanical parameter gamma", **one}),
        },
        attrs=attrs,
    )
    return ds


def check_point(params: Parameters, m0: float, gamma: float) -> str:
    """Simulate from rest (CHECK_SETTINGS) and name what the second half of the run shows.

    ``steady_stick``: stick only; ``steady_slip``: slip only, and the spread of w in the
    last quarter is below STEADY_SPREAD (relative) or less than half that of the quarter
    before (a decaying oscillation); ``stick_slip``: stick and slip both occur;
    ``slip_oscillation``: slip only, w neither steady nor settling;
    ``separation``: contact lost; ``failed``: the run stopped early.
    """
    pr = params.replace(m0=float(m0), gamma=float(gamma), **CHECK_SETTINGS)
    try:
        ds = simulate(pr)
    except SimulationError:
        return "failed"
    late = ds.time.values >= 0.5 * pr.t_end
    modes = set(int(m) for m in ds.mode.values[late])
    w = ds.slip_velocity.values[late]
    if Mode.SEPARATED in modes:
        return "separation"
    if modes == {Mode.STICK}:
        return "steady_stick"
    if Mode.STICK in modes:
        return "stick_slip"
    t = ds.time.values[late]
    last, before = w[t >= 0.75 * pr.t_end], w[t < 0.75 * pr.t_end]
    scale = max(abs(w).mean(), pr.eps0)
    spread_last, spread_before = np.ptp(last) / scale, np.ptp(before) / scale
    settling = spread_last < STEADY_SPREAD or spread_last < 0.5 * spread_before
    return "steady_slip" if settling else "slip_oscillation"


def add_checks(ds: xr.Dataset, params: Parameters,
               points: Sequence[tuple[float, float]] = DEFAULT_CHECKS) -> xr.Dataset:
    """Simulate ``points`` and add ``check_*`` variables on dim ``check``.

    ``check_agrees`` is 1 when the map's verdict (no stable state ⇒ not steady) matches the
    run; in case 2 (several states) either outcome can be reached, so it is 1 there too
    unless the run failed.
    """
    pm = np.array([p[0] for p in points], dtype=float)
    pg = np.array([p[1] for p in points], dtype=float)
    cases, expected, verdicts, agrees = [], [], [], []
    for m, g in points:
        pr = params.replace(m0=float(m), gamma=float(g), k_z=0.0)
        case, n_states, n_unstable, _, _ = _point(pr)
        exp = int(n_unstable == n_states)
        verdict = check_point(params, m, g)
        steady = verdict in ("steady_slip", "steady_stick")
        ok = verdict != "failed" and (case == 2 or steady != bool(exp))
        cases.append(case)
        expected.append(exp)
        verdicts.append(VERDICTS.index(verdict))
        agrees.append(int(ok))
    one = {"units": "1"}
    return ds.assign(
        check_m0=("check", pm, {"long_name": "m0 of the check run", **one}),
        check_gamma=("check", pg, {"long_name": "gamma of the check run", **one}),
        check_case=("check", np.array(cases, np.int8), {"long_name": "case at the point"}),
        check_expected=("check", np.array(expected, np.int8),
                        {"long_name": "map: stick-slip (no stable state) expected", **one}),
        check_verdict=("check", np.array(verdicts, np.int8), {
            "long_name": "what the simulation shows in its second half",
            "flag_values": np.arange(len(VERDICTS), dtype=np.int8),
            "flag_meanings": " ".join(VERDICTS)}),
        check_agrees=("check", np.array(agrees, np.int8),
                      {"long_name": "simulation agrees with the map", **one}),
    ).assign_attrs(check_settings=", ".join(f"{k}={v}" for k, v in CHECK_SETTINGS.items()))


def map_figure(ds: xr.Dataset, path: str | Path) -> Path:
    """Draw the map (cases as colours, hatched where stick–slip is expected, check runs as
    markers: ○ agrees, × disagrees) and save it atomically as PNG."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: PLC0415
    from matplotlib.colors import BoundaryNorm, ListedColormap  # noqa: PLC0415
    from matplotlib.figure import Figure  # noqa: PLC0415

    path = Path(path)
    fig = Figure(figsize=(8.5, 5.0), dpi=120, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    cmap = ListedColormap(["#a6cee3", "#fdbf6f", "#b2df8a", "#fb9a99"])
    norm = BoundaryNorm([0.5, 1.5, 2.5, 3.5, 4.5], cmap.N)
    g, m = ds.gamma.values, ds.m0.values
    mesh = ax.pcolormesh(g, m, ds.case.values, cmap=cmap, norm=norm, shading="nearest")
    cbar = fig.colorbar(mesh, ax=ax, ticks=[1, 2, 3, 4])
    cbar.ax.set_yticklabels(["1: one sliding, F'>0", "2: three states", "3: stick only",
                             "4: one sliding, F'<0"])
    if ds.stick_slip_expected.values.any() and min(g.size, m.size) > 1:
        ax.contourf(g, m, ds.stick_slip_expected.values, levels=[0.5, 1.5], colors="none",
                    hatches=["//"])
        ax.contour(g, m, ds.stick_slip_expected.values, levels=[0.5], colors="k",
                   linewidths=1.0)
    if "check" in ds.dims:
        for gm, mm, ok in zip(ds.check_gamma.values, ds.check_m0.values,
                              ds.check_agrees.values, strict=True):
            ax.plot(gm, mm, "o" if ok else "x", color="k", mfc="none", ms=8)
    ax.set_xlabel("thermomechanical parameter γ")
    ax.set_ylabel("applied moment m0")
    ax.set_title(f"stationary states and stability, Bi = {ds.attrs['Bi']:g} "
                 "(hatched: no stable state)")
    path.parent.mkdir(parents=True, exist_ok=True)
    return atomic_write(path, lambda tmp: fig.savefig(tmp, format="png"))


def parse_size(text: str) -> tuple[int, int]:
    """``"N_M0,N_GAMMA"`` → two integers ≥ 2 (ParameterError naming ``--map-size``)."""
    try:
        a, b = (int(x) for x in text.split(","))
    except ValueError:
        raise ParameterError(f"--map-size expects N_M0,N_GAMMA (two integers), got {text!r}"
                             ) from None
    if not (2 <= a <= 1000 and 2 <= b <= 1000):
        raise ParameterError(f"--map-size {text!r} is out of range: each must be in [2, 1000]")
    return a, b


def run_map(params: Parameters, out: Path, size: str = "41,41",
            checks: bool = False) -> list[Path]:
    """Compute the map over M0_RANGE × GAMMA_RANGE, write ``out`` (netCDF) and its PNG."""
    n_m, n_g = parse_size(size)
    ds = compute_map(params, np.linspace(*M0_RANGE, n_m), np.linspace(*GAMMA_RANGE, n_g))
    if checks:
        ds = add_checks(ds, params)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    nc = write_netcdf(ds, out)
    png = map_figure(ds, out.with_suffix(".png"))
    return [nc, png]
