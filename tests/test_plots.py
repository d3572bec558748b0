"""Figures of shaftpad.plots (runs, paper, sweep) and ``shaftpad plot``, headless (Agg).

Inputs: short simulations (n_cells = 10, a few τ), one hand-made result built by the
schema's own builder (exact mode switches and a contact loss, independent of the solver)
and a three-run sweep. The assertions are on the Figure objects (axes, lines, their data,
labels, limits, colours and font sizes) and on the written files' format signatures.
"""

from __future__ import annotations

import sys
import types

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import xarray as xr  # noqa: E402
from matplotlib.colors import to_hex  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.text import Text  # noqa: E402

import shaftpad  # noqa: E402
from figure_checks import assert_same_drawing  # noqa: E402
from shaftpad.cli import main  # noqa: E402
from shaftpad.io.dataset import build_dataset  # noqa: E402
from shaftpad.model.modes import Mode  # noqa: E402
from shaftpad.model.parameters import ParameterError  # noqa: E402
from shaftpad.plots import runs as plots  # noqa: E402
from shaftpad.plots.paper import load_paper_results, paper_figures  # noqa: E402
from shaftpad.plots.sweep import plot_sweep  # noqa: E402

SIGNATURES = {"png": b"\x89PNG", "pdf": b"%PDF"}
FAST = {"n_cells": 10, "output_step": 0.05}


def _data_lines(ax):
    """Lines that carry data (legend proxies are empty; contact-loss verticals excluded)."""
    return [ln for ln in ax.get_lines()
            if len(ln.get_xdata()) > 1 and ln.get_gid() != "contact-loss"]


def _synthetic() -> xr.Dataset:
    """A hand-made result with all four modes and a contact loss, built by the schema's own
    builder: slip forward until 2.05, stick until 5.05, slip backward until 8.05, separated.
    """
    t = np.round(np.arange(0.0, 10.0001, 0.1), 10)
    events = [(2.05, 2, 1), (5.05, 1, 3), (8.05, 3, 0)]
    mode = np.select([t < 2.05, t < 5.05, t < 8.05], [2, 1, 3], 0)
    p = np.where(t < 8.05, 1.0 + 0.1 * t, 0.0)
    r = np.array([0.25, 0.75])
    fields = {name: np.sin(t) for name in ("phi1", "omega1", "phi2", "omega2", "wear",
                                             "slip_velocity", "friction_force",
                                             "theta_surface")}
    fields.update(pressure=p, mode=mode, theta=np.outer(np.cos(t), r))
    return build_dataset(t, r, fields, events, shaftpad.Parameters(), method="fv")


@pytest.fixture(scope="module")
def synthetic() -> xr.Dataset:
    return _synthetic()


@pytest.fixture(scope="module")
def braking_short() -> xr.Dataset:
    # braking start: stick begins near τ = 0.73 (paper: 0.75), so t_end = 3 holds slip + stick
    return shaftpad.simulate(shaftpad.Parameters(m0=0.0, omega1_0=4.0, t_end=3.0, **FAST))


@pytest.fixture(scope="module")
def braking_wear() -> xr.Dataset:
    return shaftpad.simulate(shaftpad.Parameters(m0=0.0, omega1_0=4.0, k_z=0.1, t_end=3.0,
                                                 **FAST))


@pytest.fixture(scope="module")
def accel_pair() -> list[xr.Dataset]:
    return [shaftpad.simulate(shaftpad.Parameters(m0=0.5, omega1_0=0.0, k_z=k, t_end=3.0,
                                                  **FAST)) for k in (0.01, 0.1)]


@pytest.fixture(scope="module")
def results_dir(tmp_path_factory, braking_short, braking_wear, accel_pair):
    folder = tmp_path_factory.mktemp("results")
    names = {"acceleration": accel_pair[0], "acceleration_wear": accel_pair[1],
             "braking": braking_short, "braking_wear": braking_wear}
    for name, ds in names.items():
        shaftpad.write_netcdf(ds, folder / f"{name}.nc")
    return folder


# --- helpers on Datasets --------------------------------------------------------------------


def test_mode_intervals_from_event_table(synthetic):
    assert plots.mode_intervals(synthetic) == [
        (0.0, 2.05, Mode.SLIP_FORWARD), (2.05, 5.05, Mode.STICK),
        (5.05, 8.05, Mode.SLIP_BACKWARD), (8.05, 10.0, Mode.SEPARATED)]
    assert plots.contact_loss_times(synthetic) == [8.05]


def test_mode_intervals_without_events_use_mode_variable(synthetic):
    ds = synthetic.drop_vars(["event_time", "event_mode_before", "event_mode_after"])
    got = plots.mode_intervals(ds)
    assert [m for *_, m in got] == [Mode.SLIP_FORWARD, Mode.STICK, Mode.SLIP_BACKWARD,
                                    Mode.SEPARATED]
    # switches placed half-way between the two samples that differ: here exactly the truth
    np.testing.assert_allclose([b for _, b, _ in got[:-1]], [2.05, 5.05, 8.05], atol=1e-9)
    assert plots.contact_loss_times(ds) == []


def test_mode_intervals_agree_with_simulated_modes(braking_short):
    intervals = plots.mode_intervals(braking_short)
    t = braking_short.tau.values
    assert intervals[0][0] == t[0] and intervals[-1][1] == t[-1]
    assert all(x[1] == y[0] for x, y in zip(intervals[:-1], intervals[1:], strict=True))
    # interval modes come from the event table; the sampled `mode` variable is independent
    mode = braking_short["mode"].values
    for lo, hi, m in intervals:
        inside = (t > lo) & (t < hi)
        assert np.all(mode[inside] == int(m)), (lo, hi, m)
    assert Mode.STICK in [m for *_, m in intervals]  # stick starts near τ = 0.75 (paper)


def test_run_labels_name_the_differing_parameter(accel_pair):
    assert plots.run_labels(accel_pair) == ["$k_z$ = 0.01", "$k_z$ = 0.1"]


# --- figures --------------------------------------------------------------------------------


def test_velocities_figure(accel_pair, synthetic):
    runs = [*accel_pair, synthetic]
    fig = plots.velocities_figure(runs)
    assert isinstance(fig, Figure) and len(fig.axes) == 1
    ax = fig.axes[0]
    lines = _data_lines(ax)
    assert len(lines) == 2 * len(runs)
    solid = [ln for ln in lines if ln.get_linestyle() == "-"]
    dashed = [ln for ln in lines if ln.get_linestyle() == "--"]
    assert len(solid) == len(dashed) == len(runs)
    for ds, ln_2, ln_1 in zip(runs, solid, dashed, strict=True):
        np.testing.assert_array_equal(ln_2.get_ydata(), ds.omega2.values)
        np.testing.assert_array_equal(ln_1.get_ydata(), ds.omega1.values)
        assert ln_1.get_color() == ln_2.get_color()  # one colour per file
    assert len({ln.get_color() for ln in solid}) == len(runs)
    assert ax.get_xlabel() == plots.LABELS["tau"]
    assert r"\omega_1" in ax.get_ylabel() and r"\dot{\varphi}_1" in ax.get_ylabel()
    # one bar row per run with stick, in a strip above the panel; one bar per stick interval
    strip = plots.stick_strip(ax)
    assert strip is not None and strip.get_position().y0 >= ax.get_position().y1 - 1e-9
    bars = [p for p in strip.patches if p.get_gid() == "stick-bar"]
    for ds, line in zip(runs, solid, strict=True):
        stick = [(a, b) for a, b, m in plots.mode_intervals(ds) if m is Mode.STICK]
        mine = [p for p in bars if matplotlib.colors.same_color(p.get_facecolor()[:3],
                                                                line.get_color())]
        got = sorted((p.get_x(), p.get_x() + p.get_width()) for p in mine)
        np.testing.assert_allclose(np.reshape(got, (-1, 2)), np.reshape(stick, (-1, 2)))
    assert not [p for p in ax.patches if p.get_gid() == "stick-bar"]  # none on the data
    assert len(bars) == sum(1 for ds in runs for *_, m in plots.mode_intervals(ds)
                            if m is Mode.STICK)
    loss = [ln for ln in ax.get_lines() if ln.get_gid() == "contact-loss"]
    assert len(loss) == 1 and loss[0].get_xdata()[0] == 8.05
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend[0].startswith("1: ") and "$k_z$ = 0.01" in legend[0]
    assert r"contact lost, $\tau_c$ = 8.1" in legend and "stick (bars above)" in legend
    # the τc label lives in the legend, not over the curves
    assert not any("tau_c" in t.get_text() for t in ax.texts)


@pytest.mark.parametrize("kind, name, symbol", [("pressure", "pressure", "$p$"),
                                                ("wear", "wear", "$u_z$")])
def test_pressure_and_wear_figures(accel_pair, kind, name, symbol):
    fig = plots.figure_for_kind(kind, accel_pair)
    (ax,) = fig.axes
    lines = _data_lines(ax)
    assert len(lines) == 2
    for ds, ln in zip(accel_pair, lines, strict=True):
        np.testing.assert_array_equal(ln.get_ydata(), ds[name].values)
    assert ax.get_ylabel() == symbol and ax.get_xlabel() == r"$\tau$"
    assert ax.get_ylim()[0] >= 0.0  # p ≥ 0 and u_z ≥ 0: no axis below zero


def test_wear_axis_is_logarithmic_when_the_runs_differ_tenfold(accel_pair, synthetic):
    # k_z = 0.01 against 0.1: on one linear axis the smaller curve would be flat
    (ax,) = plots.wear_figure(accel_pair).axes
    finals = [float(ds.wear[-1]) for ds in accel_pair]
    assert max(finals) / min(finals) > 5
    assert ax.get_yscale() == "log"
    assert ax.get_ylim()[0] < 0.1 * min(finals)  # the small curve spans a decade or more
    (same,) = plots.wear_figure([accel_pair[0], accel_pair[0]]).axes
    assert same.get_yscale() == "linear" and same.get_ylim()[0] == 0.0


def test_temperature_figure(braking_short):
    fig = plots.temperature_figure(braking_short)
    assert len(fig.axes) == 3  # heat map, surface temperature, colour bar
    heat, surface, cbar = fig.axes
    (mesh,) = heat.collections
    # r up, τ across: rows are radii; the rows of τ = 0 (θ = 0) are left out of the log axis
    t = braking_short.tau.values
    (line,) = _data_lines(surface)
    shown = np.asarray(line.get_xdata())
    assert shown.min() > 0 and mesh.get_array().shape == (braking_short.sizes["r"], shown.size)
    np.testing.assert_array_equal(line.get_ydata(),
                                  braking_short.theta_surface.values[np.isin(t, shown)])
    assert heat.get_ylabel() == "$r$"
    assert surface.get_xlabel().startswith(r"$\tau$") and r"\theta" in cbar.get_ylabel()
    # the colour scale reaches the surface peak, which is in the map
    theta_max = float(braking_short.theta.max())
    assert mesh.norm.vmax >= theta_max and np.nanmax(mesh.get_array()) == theta_max
    # the flash heating (peak near τ = 0.12 of 3) takes a visible part of the width: on a
    # linear axis it would sit at 4 % of it
    t_peak = float(t[np.argmax(braking_short.theta_surface.values)])
    x0, x1 = np.log10(surface.get_xlim())
    assert surface.get_xscale() == "log" and (np.log10(t_peak) - x0) / (x1 - x0) > 0.15


def test_friction_figure(synthetic):
    fig = plots.friction_figure(synthetic)
    top, band = fig.axes
    lines = _data_lines(top)
    assert len(lines) == 3  # λ and ±F0 p
    F0 = synthetic.attrs["F0"]
    np.testing.assert_allclose(lines[1].get_ydata(), F0 * synthetic.pressure.values)
    np.testing.assert_allclose(lines[2].get_ydata(), -F0 * synthetic.pressure.values)
    spans = [p for p in band.patches if p.get_gid() == "mode-band"]
    assert len(spans) == 4
    legend = [t.get_text() for t in band.get_legend().get_texts()]
    assert legend == ["slip forward", "stick", "slip backward", "separated"]
    # the stick bound is not drawn in any mode's colour
    colours = {to_hex(p.get_facecolor()) for p in spans}
    assert len(colours) == 4 and to_hex(lines[1].get_color()) not in colours


def test_palette_is_colour_blind_safe():
    okabe_ito = {c.lower() for c in plots.OKABE_ITO.values()}
    modes = [to_hex(c) for m, c in plots.MODE_COLOURS.items() if m is not Mode.SEPARATED]
    assert len(set(modes)) == len(modes) and set(modes) <= okabe_ito
    grey = matplotlib.colors.to_rgb(plots.MODE_COLOURS[Mode.SEPARATED])
    assert max(grey) - min(grey) < 1e-9  # separation: a neutral grey, not a hue
    runs = [to_hex(c) for c in plots.RUN_COLOURS]
    assert len(set(runs)) == len(runs) and set(runs) <= okabe_ito
    assert to_hex(plots.BOUND_COLOUR) not in modes


def test_friction_scale_keeps_the_stick_bound(braking_short):
    # the braking start (w = 4: F(w) = 0.3 - 1.2 + 19.2 = 18.3) spikes λ = F(w) p far
    # above the stick bound F0 p; the y scale keeps the bound and names the peak
    top, _ = plots.friction_figure(braking_short).axes
    lam = np.max(np.abs(braking_short.friction_force.values))
    bound = np.max(braking_short.attrs["F0"] * braking_short.pressure.values)
    assert lam > 3 * bound
    assert bound < top.get_ylim()[1] < lam
    assert any("off scale" in t.get_text() for t in top.texts)



def test_phase_figure(accel_pair):
    fig = plots.phase_figure(accel_pair)
    portrait, slip = fig.axes
    lines = _data_lines(portrait)
    assert len(lines) == 2
    np.testing.assert_array_equal(lines[0].get_xdata(), accel_pair[0].phi2.values)
    np.testing.assert_array_equal(lines[0].get_ydata(), accel_pair[0].omega2.values)
    assert portrait.get_xlabel() == r"$\varphi_2$"
    assert len(_data_lines(slip)) == 3  # two runs and the zero line
    assert "w" in slip.get_ylabel()


def test_overview_figure(braking_short):
    fig = plots.overview_figure(braking_short)
    panels = [ax for ax in fig.axes if ax.get_gid() != "stick-strip"]
    assert len(panels) == 8  # 6 panels, mode band, colour bar (+ stick strips)
    assert all(ax.get_ylabel() for ax in fig.axes)


def _texts(fig: Figure) -> list[Text]:
    return [t for t in fig.findobj(Text) if t.get_visible() and t.get_text().strip()]


@pytest.mark.parametrize("kind", ["velocities", "pressure", "wear", "temperature", "friction",
                                  "phase", "overview", "compare"])
def test_single_column_and_readable(kind, braking_short, braking_wear):
    runs = [braking_short, braking_wear] if kind == "compare" else (
        [braking_short] if kind in plots.SINGLE_RUN_KINDS else [braking_short, braking_wear])
    fig = plots.figure_for_kind(kind, runs)
    width = fig.get_size_inches()[0]
    assert width <= (7.0 if kind in ("overview", "compare") else 3.5)
    fig.canvas.draw()  # resolve the layout, so that every text has its final size
    small = [(t.get_text(), t.get_fontsize()) for t in _texts(fig) if t.get_fontsize() < 7]
    assert not small
    for ax in fig.axes:  # labels on every panel that shows data
        if ax.get_gid() != "stick-strip" and (ax.lines or ax.collections):
            assert ax.get_ylabel() or ax.get_label() == "<colorbar>"


def test_compare_figure_difference(braking_short):
    # the kernel run on a different (coarser, shifted) grid: quantities linear in τ make the
    # linear interpolation exact, so the difference must be the offset, to rounding
    fv = braking_short
    kernel = fv.isel(tau=slice(1, None, 3)).copy(deep=True)
    kernel.attrs["method"] = "kernel"
    t_fv, t_k = fv.tau.values, kernel.tau.values
    for name in plots.COMPARED:
        fv[name] = ("tau", 2.0 * t_fv + 1.0)
        kernel[name] = ("tau", 2.0 * t_k + 1.25)
    fig = plots.compare_figure(fv, kernel)
    assert len(fig.axes) == 2 * len(plots.COMPARED)
    for row in range(len(plots.COMPARED)):
        left, right = fig.axes[2 * row], fig.axes[2 * row + 1]
        assert [t.get_text() for t in left.get_legend().get_texts()] == ["fv", "kernel"]
        (diff, _zero) = _data_lines(right)
        t = np.asarray(diff.get_xdata())
        assert t[0] >= t_k[0] and t[-1] <= t_k[-1]  # only the overlap of both runs
        np.testing.assert_allclose(diff.get_ydata(), 0.25, atol=1e-12)


def test_unknown_kind_and_wrong_counts(braking_short, accel_pair):
    with pytest.raises(ParameterError, match="unknown plot kind 'bogus'"):
        plots.figure_for_kind("bogus", [braking_short])
    with pytest.raises(ParameterError, match="exactly two"):
        plots.figure_for_kind("compare", [braking_short])
    with pytest.raises(ParameterError, match="draws one run"):
        plots.figure_for_kind("temperature", accel_pair)
    with pytest.raises(ParameterError, match="not a shaftpad result"):
        plots.velocities_figure(braking_short.drop_vars("omega1"))


def test_paper_figures(results_dir):
    results = load_paper_results(results_dir)
    assert [ds.attrs["k_z"] for ds in results["acceleration"]] == [0.01, 0.1]
    figures = paper_figures(results["acceleration"], results["braking"])
    assert sorted(figures) == ["fig2", "fig3", "fig4"]
    for name, n_lines in (("fig2", 4), ("fig3", 2), ("fig4", 2)):
        fig = figures[name]
        a, b = [ax for ax in fig.axes if ax.get_gid() != "stick-strip"]
        assert a.get_title(loc="left").startswith("(a) acceleration")
        assert b.get_title(loc="left").startswith("(b) braking")
        assert len(_data_lines(a)) == len(_data_lines(b)) == n_lines
        assert fig.get_size_inches()[0] <= 3.5
        fig.canvas.draw()
        assert min(t.get_fontsize() for t in _texts(fig)) >= 7
    # p starts at 0; the braking start sticks from τ ≈ 0.73, so its bars sit above the panel
    a, b = [ax for ax in figures["fig3"].axes if ax.get_gid() != "stick-strip"]
    assert a.get_ylim()[0] >= 0.0 and b.get_ylim()[0] >= 0.0
    assert plots.stick_strip(b) is not None


def test_missing_paper_input_names_the_file_and_the_fix(tmp_path):
    with pytest.raises(FileNotFoundError, match="make run") as info:
        load_paper_results(tmp_path)
    assert info.value.filename == str(tmp_path / "acceleration.nc")


# --- command line ---------------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["velocities", "pressure", "wear", "temperature", "friction",
                                  "phase", "overview"])
def test_cli_every_kind(results_dir, tmp_path, kind, saved_figures):
    """The command draws the kind's figure of the file's run, and writes it as PNG."""
    out = tmp_path / f"{kind}.png"
    path = results_dir / "braking_wear.nc"
    assert main(["plot", str(path), "--kind", kind, "-o", str(out), "--dpi", "40"]) == 0
    assert out.read_bytes()[:4] == SIGNATURES["png"]
    assert_same_drawing(saved_figures[out.name],
                        plots.figure_for_kind(kind, [xr.load_dataset(path)]))


@pytest.mark.parametrize("fmt", ["pdf", "svg"])
def test_cli_vector_formats(results_dir, tmp_path, fmt):
    out = tmp_path / f"p.{fmt}"
    assert main(["plot", str(results_dir / "braking.nc"), "--kind", "pressure",
                 "-o", str(out)]) == 0
    head = out.read_bytes()[:400]
    assert head.startswith(SIGNATURES["pdf"]) if fmt == "pdf" else b"<svg" in head


def test_cli_compare(results_dir, tmp_path, saved_figures):
    """A file against itself: both curves are its own, every difference exactly 0."""
    out = tmp_path / "cmp.png"
    nc = str(results_dir / "braking.nc")
    assert main(["plot", nc, nc, "--kind", "compare", "-o", str(out), "--dpi", "40"]) == 0
    assert out.read_bytes()[:4] == SIGNATURES["png"]
    fig, ds = saved_figures[out.name], xr.load_dataset(nc)
    assert_same_drawing(fig, plots.compare_figure(ds, ds))
    for row, name in enumerate(plots.COMPARED):
        left, right = fig.axes[2 * row], fig.axes[2 * row + 1]
        for line in _data_lines(left):
            np.testing.assert_array_equal(line.get_ydata(), ds[name].values)
        assert not np.any(_data_lines(right)[0].get_ydata())
        assert right.get_title() == "max |difference| = 0"


def test_cli_default_output_and_paper(results_dir, tmp_path, saved_figures):
    """Two files: their velocities, next to the first; a folder: the paper's figures."""
    files = [results_dir / "braking.nc", results_dir / "braking_wear.nc"]
    assert main(["plot", *map(str, files), "--dpi", "40"]) == 0
    assert (results_dir / "braking_velocities.png").read_bytes()[:4] == SIGNATURES["png"]
    assert_same_drawing(saved_figures["braking_velocities.png"],
                        plots.velocities_figure([xr.load_dataset(f) for f in files]))
    assert main(["plot", str(results_dir), "--kind", "paper", "-o", str(tmp_path),
                 "--dpi", "40"]) == 0
    paths = sorted(tmp_path.iterdir())
    assert [p.name for p in paths] == ["fig2.png", "fig3.png", "fig4.png"]
    assert all(p.read_bytes()[:4] == SIGNATURES["png"] for p in paths)
    results = load_paper_results(results_dir)
    for name, fig in paper_figures(results["acceleration"], results["braking"]).items():
        assert_same_drawing(saved_figures[f"{name}.png"], fig)


def test_cli_refuses_bad_input(results_dir, tmp_path, capsys):
    nc = str(results_dir / "braking.nc")
    assert main(["plot", nc, "--kind", "bogus"]) == 2
    err = capsys.readouterr().err
    assert "invalid choice: 'bogus'" in err and "velocities" in err
    assert main(["plot", nc, "-o", str(tmp_path / "x.jpg")]) == 2
    assert "'.jpg'" in capsys.readouterr().err
    assert main(["plot", str(tmp_path / "missing.nc")]) == 2
    assert "missing.nc" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("dpi", ["0", "-5", "100000"])
def test_cli_refuses_bad_dpi(results_dir, tmp_path, capsys, dpi):
    out = tmp_path / "x.png"
    assert main(["plot", str(results_dir / "braking.nc"), "-o", str(out), "--dpi", dpi]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"dpi = {dpi}" in err[0] and "[20, 1200]" in err[0]
    assert not out.exists()


def test_cli_refuses_foreign_modes(results_dir, tmp_path, capsys):
    ds = xr.load_dataset(results_dir / "braking.nc")
    ds["mode"].values[5] = 7
    path = tmp_path / "foreign.nc"
    ds.to_netcdf(path)
    assert main(["plot", str(path), "--kind", "pressure", "-o", str(tmp_path / "f.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'mode' holds 7" in err[0] and str(path) in err[0]
    assert "Traceback" not in err[0] and not (tmp_path / "f.png").exists()


# --- sweeps ---------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def sweep_1d() -> xr.Dataset:
    from shaftpad.analysis.studies.sweep import Axis, run_sweep

    base = shaftpad.Parameters(m0=0.0, omega1_0=4.0, t_end=2.0, **FAST)
    return run_sweep(base, [Axis("k_z", (0.0, 0.05, 0.1)), Axis("m0", (0.0, 0.1))],
                     workers=1, progress=None)


def test_sweep_map_colourbars_are_labelled(sweep_1d):
    fig = plot_sweep(sweep_1d, metrics=("final_wear", "p_max"))
    bars = [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]
    assert [b.get_ylabel() for b in bars] == ["final_wear", "p_max"]


def test_one_dimensional_sweep_draws_lines(sweep_1d):
    # one row of m0: a line per metric, its x axis spanning the grid even with no value
    one = sweep_1d.sel(m0=[0.0])
    fig = plot_sweep(one, metrics=("final_wear", "contact_loss_time"))
    wear, loss = [ax for ax in fig.axes if ax.get_visible()]
    assert not [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]
    (line,) = wear.get_lines()
    np.testing.assert_array_equal(line.get_xdata(), [0.0, 0.05, 0.1])
    np.testing.assert_array_equal(line.get_ydata(), one.final_wear.values.ravel())
    assert np.isnan(one.contact_loss_time.values).all()  # t_end = 2: contact never lost
    lo, hi = loss.get_xlim()
    assert lo < 0.0 and hi > 0.1 and "no point has a value" in loss.texts[0].get_text()
    assert "m0 = 0" in fig.get_suptitle()


def test_cli_dispatches_sweeps(tmp_path, monkeypatch, saved_figures):
    calls, drawn = [], []

    def plot_sweep(ds):
        calls.append(ds.attrs["kind"])
        fig = Figure()
        fig.add_subplot().plot([0, 1], [0, 1])
        drawn.append(fig)
        return fig

    monkeypatch.setitem(sys.modules, "shaftpad.plots.sweep",
                        types.SimpleNamespace(plot_sweep=plot_sweep))
    sweep = xr.Dataset({"x": ("k", np.arange(3.0))}, attrs={"kind": "sweep"})
    path = tmp_path / "sweep.nc"
    shaftpad.write_netcdf(sweep, path)
    out = tmp_path / "sweep.png"
    assert main(["plot", str(path), "-o", str(out)]) == 0
    assert calls == ["sweep"] and out.read_bytes()[:4] == SIGNATURES["png"]
    assert saved_figures[out.name] is drawn[0]  # the sweep module's figure, as it drew it
    assert main(["plot", str(path), "--kind", "velocities"]) == 2
