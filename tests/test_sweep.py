"""Parameter sweeps: grid parsing, metrics, serial / process pool / dask agreement, failures,
resume, the command line and the sweep maps."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest
import xarray as xr

import shaftpad
from shaftpad.analysis.studies import sweep
from shaftpad.analysis.studies.sweep import (
    Axis,
    evaluate_point,
    merge_axes,
    parse_grid,
    point_parameters,
    read_sweep_case,
    run_metrics,
    run_sweep,
    stick_intervals,
)
from shaftpad.cli import main
from shaftpad.io.dataset import build_dataset
from shaftpad.model.casefile import load_physical
from shaftpad.model.modes import Mode
from shaftpad.model.parameters import ParameterError, Parameters
from shaftpad.plots.sweep import plot_sweep
from si_cases import short_si_case
from sweep_runners import killing_runner

#: a short braking run (stick phases from τ ≈ 0.73 on, three switches by τ = 12)
BASE = Parameters(m0=0.0, omega1_0=4.0, k_z=0.01, t_end=12.0, n_cells=10)
#: metrics that are a function of the parameters alone (wall_time is not)
DETERMINISTIC = [m for m in sweep.METRICS if m != "wall_time"]


def _assert_same_metrics(a: xr.Dataset, b: xr.Dataset) -> None:
    """Exactly equal: the same deterministic computation, whichever process ran it."""
    for name in DETERMINISTIC:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)


# --- grid syntax ---------------------------------------------------------------------------


def test_parse_grid_lists_and_ranges():
    assert parse_grid("k_z=0,0.01,0.1").values == (0, 0.01, 0.1)
    assert parse_grid("m0=0.2:0.4:3").values == (0.2, 0.3, 0.4)  # exactly: rounded linspace
    assert parse_grid("m0=0.2:0.8:7").values[1] == 0.3
    assert parse_grid("n_cells=10:30:3").values == (10, 20, 30)
    assert parse_grid("friction=hybrid,regularized").values == ("hybrid", "regularized")
    assert parse_grid(" k_z = 0.1 ").values == (0.1,)
    assert parse_grid("m0=0.5:0.5:1").values == (0.5,)


@pytest.mark.parametrize("text, match", [
    ("k_z", "NAME=V1,V2"),
    ("k_z=", "NAME=V1,V2"),
    ("kz=0,1", "unknown parameter 'kz'"),
    ("k_z=0:1", "START:STOP:COUNT"),
    ("k_z=0:1:0", "COUNT"),
    ("k_z=0:1:2.5", "COUNT"),
    ("k_z=a:1:3", "START"),
    ("k_z=0:1:1", "COUNT = 1 needs START = STOP"),
    ("n_cells=10:20:4", "non-integer"),
    ("k_z=0.1,0.1", "repeated"),
    ("k_z=0.1,,0.2", "empty value"),
])
def test_parse_grid_errors_name_the_problem(text, match):
    with pytest.raises(ParameterError, match=match):
        parse_grid(text)


def test_grid_values_are_validated_on_the_base():
    # out of range for the parameter itself: refused before any run, naming the parameter
    with pytest.raises(ParameterError, match="k_z.*must be >= 0"):
        run_sweep(BASE, [parse_grid("k_z=0.1,-0.1")], workers=1, progress=None)
    # ints of a float parameter become floats (the coordinate has the parameter's type)
    assert parse_grid("k_z=0,1").validated(BASE).values == (0.0, 1.0)


def test_read_sweep_case_and_merge(tmp_path):
    case = tmp_path / "s.toml"
    case.write_text('m0 = 0.0\nomega1_0 = 4.0\n[sweep]\nk_z = [0.0, 0.1]\n'
                    'm0 = "0:0.2:3"\n', encoding="utf-8")
    flat, axes = read_sweep_case(case)
    assert flat == {"m0": 0.0, "omega1_0": 4.0}
    assert [(a.name, a.values) for a in axes] == [("k_z", (0.0, 0.1)), ("m0", (0.0, 0.1, 0.2))]
    # --grid replaces by name, --set fixes (drops the axis), new grids come last
    merged = merge_axes(axes, [parse_grid("k_z=0.2"), parse_grid("h=0.1,0.2")], fixed=["m0"])
    assert [(a.name, a.values) for a in merged] == [("k_z", (0.2,)), ("h", (0.1, 0.2))]
    with pytest.raises(ParameterError, match="both by --grid and --set"):
        merge_axes(axes, [parse_grid("k_z=0.2")], fixed=["k_z"])
    bad = tmp_path / "bad.toml"
    bad.write_text("[other]\nk_z = 1\n", encoding="utf-8")
    with pytest.raises(shaftpad.CaseFileError, match=r"\[other\]"):
        read_sweep_case(bad)
    bad.write_text("[sweep]\nk_z = 0.1\n", encoding="utf-8")
    with pytest.raises(shaftpad.CaseFileError, match="list of values"):
        read_sweep_case(bad)


# --- metrics -------------------------------------------------------------------------------


def _synthetic(events, modes_at_start=Mode.SLIP_FORWARD, t_end=10.0):
    """A result Dataset with a known event table and pressure (schema of dataset.py)."""
    time = np.linspace(0.0, t_end, 101)
    pressure = np.sin(np.pi * time / t_end) ** 2 * 3.0  # maximum 3 at t_end / 2
    mode = np.full(time.size, int(modes_at_start), dtype=np.int8)
    for t, _, after in events:
        mode[time >= t] = int(after)
    n = time.size
    fields = {name: np.zeros(n) for name in ("phi1", "phi2", "omega2", "slip_velocity",
                                               "friction_force", "theta_surface")}
    fields.update(pressure=pressure, wear=np.linspace(0.0, 0.7, n),
                  omega1=np.linspace(2.0, 1.25, n), theta=np.zeros((n, 3)), mode=mode)
    return build_dataset(time, np.array([0.2, 0.5, 0.8]), fields, events, Parameters(),
                         method="fv")


def test_metrics_of_known_stick_intervals():
    F, B, S, X = Mode.SLIP_FORWARD, Mode.SLIP_BACKWARD, Mode.STICK, Mode.SEPARATED
    events = [(1.0, F, S), (3.0, S, B), (4.2, B, S), (6.0, S, F), (7.5, F, S), (7.5, S, F),
              (8.0, F, X)]
    ds = _synthetic(events)
    assert stick_intervals(ds) == [(1.0, 3.0), (4.2, 6.0), (7.5, 7.5)]
    m = run_metrics(ds)
    assert m["n_stick"] == 2  # the zero-length stick at 7.5 is not a phase
    assert m["stick_time"] == pytest.approx(2.0 + 1.8, abs=1e-12)
    assert m["first_stick_start"] == 1.0
    assert m["contact_loss_time"] == 8.0
    assert m["p_max"] == pytest.approx(3.0) and m["p_max_time"] == pytest.approx(5.0)
    assert m["final_wear"] == pytest.approx(0.7) and m["final_omega1"] == pytest.approx(1.25)
    assert m["n_events"] == len(events) and m["status"] == "completed"


def test_metrics_stick_at_start_and_end_contact_regained():
    S, F, X = Mode.STICK, Mode.SLIP_FORWARD, Mode.SEPARATED
    # stuck from τ = 0, slips, separates, touches again (no lasting contact loss), sticks
    ds = _synthetic([(2.0, S, F), (4.0, F, X), (5.0, X, F), (6.5, F, S)], modes_at_start=S)
    m = run_metrics(ds)
    assert stick_intervals(ds) == [(0.0, 2.0), (6.5, 10.0)]
    assert m["n_stick"] == 2 and m["stick_time"] == pytest.approx(5.5)
    assert m["first_stick_start"] == 0.0
    assert math.isnan(m["contact_loss_time"])
    none = run_metrics(_synthetic([]))
    assert none["n_stick"] == 0 and none["stick_time"] == 0.0
    assert math.isnan(none["first_stick_start"]) and math.isnan(none["contact_loss_time"])


def test_metrics_of_a_real_run_agree_with_its_mode_samples():
    ds = shaftpad.simulate(BASE)
    m = run_metrics(ds)
    assert m["n_stick"] >= 2  # the braking case sticks from τ ≈ 0.73 (docs/model.md)
    # independent estimate from the sampled mode variable: each phase boundary can be off
    # by at most one output step (the rows of the grid plus the switch rows themselves)
    t, mode = ds.tau.values, ds.mode.values
    sampled = float(np.sum(np.diff(t)[mode[:-1] == Mode.STICK]))
    assert m["stick_time"] == pytest.approx(sampled, abs=2 * m["n_stick"] * BASE.output_step)
    first = float(t[np.argmax(mode == Mode.STICK)])
    assert abs(m["first_stick_start"] - first) <= BASE.output_step
    assert m["first_stick_start"] == pytest.approx(0.73, abs=0.03)  # paper: 0.75
    assert m["p_max"] == float(ds.pressure.max())
    assert m["final_wear"] == float(ds.wear[-1]) and m["n_events"] == ds.sizes["event"]


# --- execution: serial, process pool, dask; equal to single simulate calls ----------------


GRID = [parse_grid("k_z=0,0.1"), parse_grid("m0=0,0.2"), parse_grid("max_events=2,10000")]


@pytest.fixture(scope="module")
def serial_sweep():
    return run_sweep(BASE, GRID, workers=1, progress=None)


def test_serial_sweep_equals_single_runs(serial_sweep):
    ds = serial_sweep
    assert ds.attrs["kind"] == "sweep" and ds.attrs["swept_parameters"] == "k_z m0 max_events"
    assert dict(ds.sizes) == {"k_z": 2, "m0": 2, "max_events": 2}
    assert ds.attrs["omega1_0"] == 4.0 and "k_z" not in ds.attrs  # base, not the swept ones
    # max_events = 2 is too few (three or more switches by τ = 12): a real failure
    assert (ds.status.sel(max_events=2) == "failed").all()
    assert all("TooManyEventsError" in str(m) for m in ds.message.sel(max_events=2).values)
    assert (ds.status.sel(max_events=10000) == "completed").all()
    for k_z in (0.0, 0.1):
        for m0 in (0.0, 0.2):
            point = ds.sel(k_z=k_z, m0=m0, max_events=10000)
            params = point_parameters(ds, k_z=k_z, m0=m0, max_events=10000)
            assert params == BASE.replace(k_z=k_z, m0=m0)
            single = run_metrics(shaftpad.simulate(params))
            for name in DETERMINISTIC:
                assert point[name].item() == single[name] or (
                    math.isnan(single[name]) and math.isnan(point[name].item())), name
    failed = ds.sel(max_events=2)
    assert (failed.n_stick == -1).all() and np.isnan(failed.final_wear).all()


def test_process_pool_gives_the_same_metrics(serial_sweep):
    _assert_same_metrics(run_sweep(BASE, GRID, workers=2, progress=None), serial_sweep)


def test_dask_local_cluster_gives_the_same_metrics(serial_sweep):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        # once by scheduler address (the --scheduler route), once with a Client
        by_address = run_sweep(BASE, GRID, scheduler=cluster.scheduler_address,
                               progress=None)
        with distributed.Client(cluster) as client:
            by_client = run_sweep(BASE, GRID, scheduler=client, progress=None)
    _assert_same_metrics(by_address, serial_sweep)
    _assert_same_metrics(by_client, serial_sweep)


def test_trajectories_on_a_common_grid():
    axes = [parse_grid("k_z=0,0.1"), parse_grid("t_end=4,12")]
    ds = run_sweep(BASE, axes, workers=1, progress=None, trajectories=True)
    assert ds.pressure.dims == ("k_z", "t_end", "tau")
    assert ds.tau.values[-1] == 12.0  # the largest t_end
    single = shaftpad.simulate(BASE.replace(k_z=0.1, t_end=4.0))
    got = ds.sel(k_z=0.1, t_end=4.0)
    on_grid = got.tau.values <= 4.0
    # the uniform output rows are rows of the run itself: equal to round-off
    ref = single.sel(tau=got.tau.values[on_grid], method="nearest", tolerance=1e-9)
    np.testing.assert_allclose(got.pressure.values[on_grid], ref.pressure.values, rtol=1e-12)
    np.testing.assert_array_equal(got.mode.values[on_grid], ref.mode.values)
    assert np.isnan(got.pressure.values[~on_grid]).all()  # beyond this run's t_end
    assert (got.mode.values[~on_grid] == -1).all()


# --- failures and resume -------------------------------------------------------------------

CALLS: list[Parameters] = []


def counting_runner(params: Parameters) -> xr.Dataset:
    """simulate, counting the calls (in this process: used with workers=1)."""
    CALLS.append(params)
    return shaftpad.simulate(params)


def failing_runner(params: Parameters) -> xr.Dataset:
    if params.k_z == 0.1:
        raise shaftpad.SimulationError(f"injected failure at k_z = {params.k_z}")
    return shaftpad.simulate(params)


def interrupted_runner(params: Parameters) -> xr.Dataset:
    if len(CALLS) >= 2:
        raise KeyboardInterrupt
    return counting_runner(params)


def test_injected_failure_is_recorded_and_the_sweep_goes_on():
    axes = [parse_grid("k_z=0,0.1,0.2")]
    ds = run_sweep(BASE, axes, workers=1, progress=None, runner=failing_runner)
    assert list(ds.status.values) == ["completed", "failed", "completed"]
    assert ds.message.sel(k_z=0.1).item() == "SimulationError: injected failure at k_z = 0.1"
    assert ds.attrs["n_failed"] == 1 and ds.attrs["n_completed"] == 2
    # a combination invalid only together (output_step > t_end) is a failed run too
    base = BASE.replace(output_step=0.001)
    ds = run_sweep(base, [parse_grid("t_end=0.005,1"), parse_grid("output_step=0.001,0.01")],
                   workers=1, progress=None)
    assert ds.status.sel(t_end=0.005, output_step=0.01).item() == "failed"
    assert "output_step" in ds.message.sel(t_end=0.005, output_step=0.01).item()
    assert (ds.status == "completed").sum() == 3


def test_resume_skips_stored_runs(tmp_path):
    out = tmp_path / "sweep.nc"
    axes = [parse_grid("k_z=0,0.1"), parse_grid("m0=0,0.2")]
    CALLS.clear()
    first = run_sweep(BASE, axes, out, workers=1, progress=None, runner=counting_runner)
    assert len(CALLS) == 4
    CALLS.clear()
    again = run_sweep(BASE, axes, out, workers=1, progress=None, runner=counting_runner)
    assert CALLS == []
    _assert_same_metrics(again, first)
    # an extended grid computes only its new points
    more = [parse_grid("k_z=0,0.1,0.2"), axes[1]]
    extended = run_sweep(BASE, more, out, workers=1, progress=None, runner=counting_runner)
    assert sorted((p.k_z, p.m0) for p in CALLS) == [(0.2, 0.0), (0.2, 0.2)]
    _assert_same_metrics(extended.sel(k_z=[0.0, 0.1]), first)
    # a different sweep in the same file is refused, naming the difference
    with pytest.raises(ParameterError, match="h = 0.05, not 0.1"):
        run_sweep(BASE.replace(h=0.1), axes, out, workers=1, progress=None)


def test_interrupted_sweep_leaves_a_valid_file_and_resumes(tmp_path):
    out = tmp_path / "sweep.nc"
    axes = [parse_grid("k_z=0,0.05,0.1,0.2")]
    CALLS.clear()
    with pytest.raises(KeyboardInterrupt):
        run_sweep(BASE, axes, out, workers=1, progress=None, runner=interrupted_runner)
    stored = xr.load_dataset(out)  # complete netCDF: two runs done, two pending
    assert list(stored.status.values) == ["completed", "completed", "pending", "pending"]
    assert stored.attrs["n_pending"] == 2
    CALLS.clear()
    done = run_sweep(BASE, axes, out, workers=1, progress=None, runner=counting_runner)
    assert [p.k_z for p in CALLS] == [0.1, 0.2]
    assert (done.status == "completed").all()


def test_retry_failed_recomputes_only_failed_runs(tmp_path):
    out = tmp_path / "sweep.nc"
    axes = [parse_grid("k_z=0,0.1")]
    run_sweep(BASE, axes, out, workers=1, progress=None, runner=failing_runner)
    CALLS.clear()
    run_sweep(BASE, axes, out, workers=1, progress=None, runner=counting_runner)
    assert CALLS == []  # failed runs are stored results too
    ds = run_sweep(BASE, axes, out, workers=1, progress=None, runner=counting_runner,
                   retry_failed=True)
    assert [p.k_z for p in CALLS] == [0.1] and (ds.status == "completed").all()


def memory_runner(params: Parameters) -> xr.Dataset:
    if params.k_z == 0.1:
        raise MemoryError("injected: no memory left")
    return shaftpad.simulate(params)


def test_any_exception_of_a_point_is_recorded_and_the_sweep_goes_on():
    ds = run_sweep(BASE, [parse_grid("k_z=0,0.1,0.2")], workers=1, progress=None,
                   runner=memory_runner)
    assert list(ds.status.values) == ["completed", "failed", "completed"]
    assert ds.message.sel(k_z=0.1).item() == "MemoryError: injected: no memory left"
    # a point over the output limit fails before it runs, the others run
    ds = run_sweep(BASE, [parse_grid("n_cells=10,2000")], workers=1, progress=None,
                   max_output=2_000_000)  # 1201 rows x 10015 columns x 8 B = 96 MB
    assert list(ds.status.values) == ["completed", "failed"]
    assert "estimated 96.2 MB" in ds.message.sel(n_cells=2000).item()


def test_a_killed_worker_fails_only_its_own_point(serial_sweep):
    axes = [parse_grid("k_z=0,0.1,0.2")]
    ds = run_sweep(BASE, axes, workers=2, progress=None, runner=killing_runner)
    assert list(ds.status.values) == ["completed", "failed", "completed"]
    assert ds.message.sel(k_z=0.1).item().startswith("BrokenProcessPool: the worker")
    for k_z in (0.0, 0.2):  # the others are the runs of an undisturbed simulate
        single = run_metrics(shaftpad.simulate(BASE.replace(k_z=k_z)))
        for name in ("n_stick", "p_max", "final_wear", "n_events"):
            assert ds[name].sel(k_z=k_z).item() == single[name], name


def test_evaluate_point_records_parameter_errors():
    record = evaluate_point({"k_z": -1.0})
    assert record["status"] == "failed" and "k_z" in record["message"]
    assert record["n_events"] == -1 and math.isnan(record["p_max"]) and record["wall_time"] >= 0


def test_progress_bar_counts_and_time_left():
    stream = io.StringIO()
    bar = sweep.Progress(total=10, done=4, failed=1, stream=stream)
    bar.update(failed=True)
    bar.close()
    text = stream.getvalue()
    assert "5/10" in text and "failed=2" in text  # tqdm's count and the failures so far
    assert "1 runs computed" in text and "4 taken from the output file" in text
    assert text.endswith("5/10 done, 2 failed\n")


# --- command line and figure -----------------------------------------------------------------


def test_cli_sweep_writes_and_resumes(tmp_path, capsys, saved_figures):
    case = tmp_path / "c.toml"
    case.write_text("m0 = 0.0\nomega1_0 = 4.0\nt_end = 3.0\nn_cells = 10\n[sweep]\n"
                    "k_z = [0.0, 0.1]\n", encoding="utf-8")
    out, fig = tmp_path / "s.nc", tmp_path / "s.png"
    args = ["sweep", str(case), "--grid", "m0=0:0.2:2", "-o", str(out), "--workers", "1",
            "-q"]
    assert main(args + ["--figure", str(fig)]) == 0
    assert "4 completed, 0 failed" in capsys.readouterr().out
    ds = xr.load_dataset(out)
    assert ds.attrs["kind"] == "sweep" and dict(ds.sizes) == {"k_z": 2, "m0": 2}
    _check_sweep_maps(saved_figures[fig.name], ds)
    assert main(["sweep", str(case), "--grid", "kz=1", "-o", str(out)]) == 2
    assert "unknown parameter 'kz'" in capsys.readouterr().err
    assert main(["sweep", str(case), "--set", "k_z=0.1", "-o", str(tmp_path / "x.nc")]) == 2
    assert "at least one grid" in capsys.readouterr().err


def _check_sweep_maps(fig, ds: xr.Dataset) -> None:
    """The default metrics, those that vary over the sweep, each a map over the first two
    swept parameters: one cell per run, holding its value (no value: masked)."""
    from shaftpad.plots.sweep import varying_metrics

    x, y = ds.attrs["swept_parameters"].split()[:2]
    maps = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    metrics = varying_metrics(ds)
    assert len(maps) == len(metrics) >= 2
    for ax, metric in zip(maps, metrics, strict=True):
        assert ax.get_title().startswith(metric)
        assert (ax.get_xlabel(), ax.get_ylabel()) == (x, y)
        cells = np.ma.filled(ax.collections[0].get_array().astype(float), np.nan)
        np.testing.assert_array_equal(cells.reshape(ds.sizes[y], ds.sizes[x]),
                                      ds[metric].transpose(y, x).values)


def test_plot_sweep_maps_and_curves(serial_sweep):
    fig = plot_sweep(serial_sweep, metrics=("final_wear", "contact_loss_time", "n_stick"),
                     select={"max_events": 10000})
    maps = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert len(maps) == 3
    assert maps[0].get_xlabel() == "k_z" and maps[0].get_ylabel() == "m0"
    one = plot_sweep(serial_sweep.sel(m0=0.0, max_events=10000, drop=True).assign_attrs(
        swept_parameters="k_z"), metrics=("p_max",))
    assert one.axes[0].get_xlabel() == "k_z"
    with pytest.raises(ParameterError, match="not a numeric metric"):
        plot_sweep(serial_sweep, metrics=("status",))
    with pytest.raises(ParameterError, match="kind = 'sweep'"):
        plot_sweep(shaftpad.simulate(BASE.replace(t_end=0.1)))


def test_axis_refuses_unknown_names():
    with pytest.raises(ParameterError, match="unknown parameter 'nope'"):
        Axis("nope", (1,))


def test_an_si_case_sweeps_with_si_inputs_set(tmp_path, cases_dir):
    """``--set R1=0.025`` in a [physical] case changes the SI input and derives the groups
    again, as ``run`` does; each swept run is then the single run of those groups."""
    case = short_si_case(tmp_path, cases_dir, 0.02, n_cells=8)
    out = tmp_path / "sweep.nc"
    assert main(["sweep", str(case), "--set", "R1=0.025", "--grid", "k_z=0,0.001",
                 "--workers", "1", "-q", "-o", str(out)]) == 0
    physical = load_physical(case).replace(R1=0.025)
    base = shaftpad.load_case(case, **physical.groups())
    assert base != shaftpad.load_case(case)  # the SI input moved the groups
    with xr.open_dataset(out) as ds:
        assert ds.attrs["si_R1"] == 0.025 and "k_z" in ds.attrs["si_groups_overridden"]
        for k_z in (0.0, 0.001):
            params = point_parameters(ds, k_z=k_z)
            assert params == base.replace(k_z=k_z)
            single = shaftpad.simulate(params)
            assert ds.n_events.sel(k_z=k_z).item() == single.sizes["event"]
            assert ds.final_wear.sel(k_z=k_z).item() == float(single.wear[-1])


@pytest.mark.parametrize("grid", ["t_end=0.01,0.02", "R1=0.02,0.025"])
def test_an_si_case_refuses_a_grid_of_an_si_input(tmp_path, cases_dir, grid, capsys):
    case = short_si_case(tmp_path, cases_dir, 0.02, n_cells=8)
    out = tmp_path / "sweep.nc"
    assert main(["sweep", str(case), "--grid", grid, "--workers", "1", "-q",
                 "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and grid.split("=")[0] in err[0] and not out.exists()
