"""``shaftpad plot`` draws every file kind shaftpad writes: stress fields, stability maps,
fits and comparison files, and sweep figures of the metrics that vary."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

import shaftpad
from shaftpad.analysis.stability.stability_map import compute_map
from shaftpad.analysis.studies.compare import compare
from shaftpad.analysis.studies.fitting import Measurements, fit
from shaftpad.analysis.studies.sweep import parse_grid, run_sweep
from shaftpad.cli import main
from shaftpad.io.fit_dataset import fit_dataset
from shaftpad.model.parameters import Parameters
from shaftpad.plots.files import compare_runs, file_kind
from shaftpad.plots.runs import OKABE_ITO, compare_figure
from shaftpad.plots.stability_map import _CASE_COLOURS
from shaftpad.plots.sweep import varying_metrics

#: a short braking start: a few switches in 3 τ
SHORT = Parameters(m0=0.0, omega1_0=4.0, k_z=0.01, t_end=3.0, n_cells=10)


def _plot(capsys, *argv) -> tuple[int, str]:
    code = main([str(a) for a in argv])
    return code, capsys.readouterr().err


def test_kind_stresses_draws_one_run(tmp_path, capsys):
    run = tmp_path / "b.nc"
    shaftpad.write_netcdf(shaftpad.simulate(SHORT), run)
    code, err = _plot(capsys, "plot", run, "--kind", "stresses", "-o", tmp_path / "s.png")
    assert code == 0, err
    assert (tmp_path / "s.png").stat().st_size > 0
    code, err = _plot(capsys, "plot", run, run, "--kind", "stresses", "-o", tmp_path / "x.png")
    assert code == 2 and "--kind stresses draws one run" in err
    assert not (tmp_path / "x.png").exists()


def test_a_comparison_file_is_drawn_as_its_two_runs(tmp_path, capsys):
    ds = compare(SHORT).to_dataset()
    path = tmp_path / "c.nc"
    shaftpad.write_netcdf(ds, path)
    on_disk = xr.load_dataset(path)
    assert file_kind(on_disk) == "compare"
    fv, kernel = compare_runs(on_disk)
    assert fv.attrs["method"] == "fv" and kernel.attrs["method"] == "kernel"
    np.testing.assert_array_equal(fv.pressure.values, on_disk.pressure_fv.values)
    np.testing.assert_array_equal(kernel.event_time.values, on_disk.event_time_kernel.values)
    # the figure draws the file's own values: left column, FV then kernel
    left = compare_figure(fv, kernel).axes[0]
    np.testing.assert_array_equal(left.lines[0].get_ydata(), on_disk.pressure_fv.values)
    np.testing.assert_array_equal(left.lines[1].get_ydata(), on_disk.pressure_kernel.values)
    code, err = _plot(capsys, "plot", path, "-o", tmp_path / "c.png")
    assert code == 0, err
    assert (tmp_path / "c.png").stat().st_size > 0


def test_a_stability_map_file_is_drawn(tmp_path, capsys):
    ds = compute_map(Parameters(), np.linspace(0.2, 0.8, 3), np.linspace(5.0, 30.0, 3))
    path = tmp_path / "map.nc"
    shaftpad.write_netcdf(ds, path)
    assert file_kind(xr.load_dataset(path)) == "stability_map"
    code, err = _plot(capsys, "plot", path, "-o", tmp_path / "map.png")
    assert code == 0, err
    assert (tmp_path / "map.png").stat().st_size > 0
    code, err = _plot(capsys, "plot", path, "--kind", "pressure", "-o", tmp_path / "p.png")
    assert code == 2 and "is a stability map file" in err
    # the cases are told apart by the colour-blind-safe palette (grey for "no state")
    assert set(_CASE_COLOURS[1:]) <= set(OKABE_ITO.values())


def test_a_fit_file_is_drawn(tmp_path, capsys):
    truth = SHORT.replace(output_step=0.1)
    ds = shaftpad.simulate(truth)
    t = np.round(np.arange(1, 30) * 0.1, 12)
    rows = ds.sel(tau=t, method="nearest")
    data = Measurements(t, {"omega1": rows.omega1.values})
    result = fit(truth.replace(F0=0.32), data, free="F0", sigma={"omega1": 0.02})
    path = tmp_path / "fit.nc"
    shaftpad.write_netcdf(fit_dataset(result), path)
    assert file_kind(xr.load_dataset(path)) == "fit"
    code, err = _plot(capsys, "plot", path, "-o", tmp_path / "fit.png")
    assert code == 0, err
    assert (tmp_path / "fit.png").stat().st_size > 0


@pytest.fixture(scope="module")
def convergence_sweep() -> xr.Dataset:
    """A grid-convergence sweep without wear: final wear 0 and no contact loss everywhere."""
    base = Parameters(m0=0.0, omega1_0=4.0, k_z=0.0, t_end=4.0)
    return run_sweep(base, [parse_grid("n_cells=10,20,40")], workers=1, progress=None)


def test_sweep_figure_draws_the_metrics_that_vary(convergence_sweep):
    ds = convergence_sweep
    assert (ds.final_wear == 0).all() and ds.contact_loss_time.isnull().all()
    chosen = varying_metrics(ds)
    assert "final_wear" not in chosen and "contact_loss_time" not in chosen
    assert "p_max" in chosen  # the peak pressure changes with the grid
    for name in chosen:
        assert np.unique(ds[name].values).size > 1, name


def test_every_figure_function_draws_in_the_one_style():
    """Each public function of shaftpad.plots that makes a figure is wrapped by
    shaftpad.plots.style.styled, and the style's colour cycle is the Okabe–Ito run palette."""
    import importlib
    import inspect

    import matplotlib as mpl

    from shaftpad.plots.style import RUN_COLOURS, STYLE, styled

    unstyled = []
    for module in ("runs", "sweep", "fit", "stresses", "stability_map", "paper"):
        mod = importlib.import_module(f"shaftpad.plots.{module}")
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            if inspect.isfunction(obj) and name != "save_figure" and (
                    name.endswith("_figure") or name == "plot_sweep"
                                            or name == "paper_figures"):
                if not getattr(obj, "shaftpad_styled", False):
                    unstyled.append(f"{module}.{name}")
    assert not unstyled, unstyled
    seen = styled(lambda: mpl.rcParams["axes.prop_cycle"].by_key()["color"])()
    assert seen == list(RUN_COLOURS) == STYLE["axes.prop_cycle"].by_key()["color"]
    assert mpl.rcParams["axes.prop_cycle"].by_key()["color"] != seen  # global rc untouched


def test_compare_event_table_stays_aligned_past_ten_thousand():
    """The event rows of the comparison table keep their columns for switch times from
    below 1 to above 1e4 (a long run's late switches)."""
    import dataclasses as dc


    result = compare(SHORT)
    late = [dc.replace(ev, t_fv=ev.t_fv + 12345.0, t_kernel=ev.t_kernel + 12345.0)
            for ev in result.events]
    rows = [line for line in dc.replace(result, events=result.events + late).table()
            .splitlines() if " -> " in line and "DISAGREE" not in line]
    assert len(rows) == 2 * len(result.events) >= 2
    events = result.events + late
    # the relative-difference column starts at one place in every row
    starts = {row.index(f"{ev.relative:9.2e}") for row, ev in zip(rows, events, strict=True)}
    assert len(starts) == 1, rows
    for row, ev in zip(rows[len(result.events):], late, strict=True):
        assert f"{ev.t_fv:.8g}" in row


def test_saved_figures_resolve_cycle_colours_in_the_style(tmp_path):
    """A colour given as "C0" is resolved when the figure is drawn: save_figure draws under
    the style, so the file shows the Okabe–Ito blue, not Matplotlib's default."""
    import matplotlib.image
    from matplotlib.figure import Figure

    from shaftpad.plots import save_figure
    from shaftpad.plots.style import OKABE_ITO

    fig = Figure(figsize=(1, 1))
    ax = fig.add_axes((0, 0, 1, 1))
    ax.axis("off")
    ax.fill_between([0, 1], 0, 1, color="C0", lw=0)
    pixels = matplotlib.image.imread(save_figure(fig, tmp_path / "c.png", dpi=20))
    centre = pixels[10, 10, :3]
    blue = np.array([int(OKABE_ITO["blue"][k:k + 2], 16) for k in (1, 3, 5)]) / 255
    assert np.allclose(centre, blue, atol=2 / 255), centre
