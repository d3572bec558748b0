"""Parameter fitting: recovery of known parameters from synthetic noisy records, the
covariance against the linearised theory, the data readers, the command and its refusals.

The synthetic records come from the paper's braking case cut to τ = 10 on a coarse mesh
(10 cells, one run ≈ 0.1–0.2 s), sampled every Δτ = 0.1 from the result rows that lie on
the output grid, with Gaussian noise of known σ from a fixed seed.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import shaftpad
from shaftpad.analysis.studies.fitting import (
    Measurements,
    evaluate_model,
    fit,
    read_measurements,
    sampling,
)
from shaftpad.cli import main
from shaftpad.io.fit_dataset import fit_dataset
from shaftpad.model.casefile import load_physical
from shaftpad.model.parameters import ParameterError

CASES = Path(__file__).resolve().parents[1] / "cases"
TRUE = {"F0": 0.3, "Bi": 1.0, "alpha": 0.3}
START = {"F0": 0.33, "Bi": 1.2, "alpha": 0.27}
SIGMA = {"omega1": 0.02, "theta_surface": 0.02, "pressure": 0.01}
STEP = 0.1
CASE_TEXT = "m0 = 0.0\nomega1_0 = 4.0\nk_z = 0.01\nt_end = 10.0\nn_cells = 10\n"


def truth() -> shaftpad.Parameters:
    return shaftpad.load_case(CASES / "braking.toml", t_end=10.0, n_cells=10,
                              output_step=STEP, **TRUE)


@pytest.fixture(scope="module")
def clean() -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The noise-free records at τ = 0.1, 0.2, …, 10, from the result's grid rows."""
    ds = shaftpad.simulate(truth())
    t = np.round(np.arange(1, 101) * STEP, 12)
    rows = ds.sel(tau=t, method="nearest")
    assert np.allclose(rows.tau.values, t, atol=1e-12)  # grid rows, not interpolated
    return t, {name: rows[name].values for name in SIGMA}


def noisy(clean, seed: int) -> Measurements:
    t, values = clean
    rng = np.random.default_rng(seed)
    return Measurements(t, {n: v + rng.normal(0.0, SIGMA[n], v.size)
                            for n, v in values.items()})


@pytest.fixture(scope="module")
def fitted(clean):
    return fit(truth().replace(**START), noisy(clean, seed=7), free="F0,Bi,alpha",
               sigma=SIGMA)


def test_recovery_within_three_standard_errors(fitted):
    assert fitted.success
    for name, value in TRUE.items():
        assert abs(fitted.parameters[name] - value) < 3 * fitted.standard_errors[name], name
        assert fitted.determined[name]
    # the stated σ are right, so χ²/(m − n) has mean 1 and sd √(2/297) ≈ 0.08
    assert abs(fitted.reduced_chi2 - 1.0) < 4 * np.sqrt(2 / 297)


def test_standard_errors_match_the_linearised_theory(fitted):
    """sqrt(diag((JᵀJ)⁻¹)) with J by central differences of the clean model at the truth,
    an independent computation with another step: the fit's errors agree within 10 %."""
    t = fitted.data.time
    base = truth()
    cols = []
    for name in fitted.free:
        h = 5e-3 * TRUE[name]
        rows = []
        for sign in (1, -1):
            ds = shaftpad.simulate(base.replace(**{name: TRUE[name] + sign * h}))
            rows.append(np.concatenate([np.interp(t, ds.tau.values, ds[n].values) / SIGMA[n]
                                        for n in SIGMA]))
        cols.append((rows[0] - rows[1]) / (2 * h))
    jac = np.column_stack(cols)
    se_theory = np.sqrt(np.diag(np.linalg.inv(jac.T @ jac)))
    se_fit = np.array([fitted.standard_errors[n] for n in fitted.free])
    np.testing.assert_allclose(se_fit, se_theory, rtol=0.1)


def test_correlation_symmetric_unit_diagonal(fitted):
    c = fitted.correlation
    np.testing.assert_allclose(c, c.T, atol=1e-12)
    np.testing.assert_allclose(np.diag(c), 1.0, atol=1e-12)
    assert np.all(np.abs(c) <= 1 + 1e-12)
    assert np.all(np.linalg.eigvalsh(fitted.covariance) > 0)


def test_fit_dataset_holds_the_estimates(fitted, tmp_path):
    path = shaftpad.write_netcdf(fit_dataset(fitted), tmp_path / "fit.nc")
    with xr.open_dataset(path) as ds:
        np.testing.assert_allclose(ds.estimate.values,
                                   [fitted.parameters[n] for n in fitted.free])
        np.testing.assert_allclose(ds.residual_omega1.values,
                                   ds.model_omega1.values - ds.data_omega1.values)
        assert ds.attrs["n_evaluations"] == fitted.n_evaluations


def test_fit_figure_draws_data_model_and_residuals(fitted):
    from shaftpad.plots.fit import fit_figure

    ds = fit_dataset(fitted)
    fig = fit_figure(ds)
    axes = fig.axes
    assert len(axes) == 2 * len(SIGMA)  # a record panel and a residual panel per variable
    data_line, model_line = axes[0].lines[:2]
    np.testing.assert_array_equal(data_line.get_ydata(), ds.data_omega1.values)
    np.testing.assert_array_equal(model_line.get_xdata(), ds.trajectory_time.values)
    np.testing.assert_array_equal(axes[1].lines[0].get_ydata(), ds.residual_omega1.values)
    with pytest.raises(ParameterError, match="not the result of a fit"):
        fit_figure(shaftpad.simulate(truth().replace(t_end=0.5)))


def test_short_run_does_not_determine_k_z(clean):
    """Over τ ≤ 1 the wear u_z = k_z ∫|w| p dτ is far below the noise of ω1: k_z is
    reported as not determined, F0 (which sets the braking rate) as determined."""
    ds = shaftpad.simulate(truth().replace(t_end=1.0))
    t = np.round(np.arange(1, 11) * STEP, 12)
    w = ds.sel(tau=t, method="nearest").omega1.values
    data = Measurements(t, {"omega1": w + np.random.default_rng(3).normal(0, 0.02, t.size)})
    result = fit(truth().replace(t_end=1.0), data, free="k_z,F0", sigma={"omega1": 0.02})
    assert not result.determined["k_z"]
    assert result.standard_errors["k_z"] > result.parameters["k_z"]
    assert result.determined["F0"]


def write_csv(path: Path, t, values, time_name="time", units=None) -> Path:
    units = units or {}
    names = list(values)
    head = [time_name] + [f"{n} [{units[n]}]" if n in units else n for n in names]
    lines = [",".join(head)]
    lines += [",".join(repr(float(x)) for x in row)
              for row in zip(t, *(values[n] for n in names), strict=True)]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_csv_and_netcdf_readers_agree(clean, tmp_path):
    data = noisy(clean, seed=1)
    csv = write_csv(tmp_path / "d.csv", data.time, data.values)
    # the netCDF record names its τ 'tau', the CSV the older alias 'time': both read alike
    ds = xr.Dataset({n: ("tau", v, {"units": "1"}) for n, v in data.values.items()},
                    coords={"tau": ("tau", data.time, {"units": "1"})})
    ds.to_netcdf(tmp_path / "d.nc")
    a, b = read_measurements(csv), read_measurements(tmp_path / "d.nc")
    assert a.names == b.names == tuple(SIGMA)
    np.testing.assert_array_equal(a.time, b.time)
    for n in SIGMA:
        np.testing.assert_array_equal(a.values[n], b.values[n])


def test_netcdf_units_must_match_the_case(tmp_path):
    ds = xr.Dataset({"omega1": ("time", [1.0, 2.0], {"units": "rad s-1"})},
                    coords={"time": ("time", [0.1, 0.2], {"units": "1"})})
    ds.to_netcdf(tmp_path / "si.nc")
    with pytest.raises(ParameterError, match="'omega1' has units 'rad s-1'"):
        read_measurements(tmp_path / "si.nc")


def test_si_records_are_scaled_by_the_case(tmp_path):
    case = CASES / "steel_shaft_bronze_bush.toml"
    scales = load_physical(case).scales()
    tau = np.array([1.0, 2.0, 3.0])
    w = np.array([0.5, 0.4, 0.3])
    path = write_csv(tmp_path / "si.csv", tau * scales.t_star, {"omega1": w / scales.t_star},
                     time_name="time_s", units={"omega1": "rad s-1"})
    data = read_measurements(path, load_physical(case))
    np.testing.assert_allclose(data.time, tau, rtol=1e-14)
    np.testing.assert_allclose(data.values["omega1"], w, rtol=1e-14)
    with pytest.raises(ParameterError, match="needs a case with a \\[physical\\] table"):
        read_measurements(path)


def run_cli(capsys, *argv) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture
def case_and_data(clean, tmp_path) -> tuple[Path, Path]:
    case = tmp_path / "braking10.toml"
    case.write_text(CASE_TEXT)
    data = noisy(clean, seed=2)
    return case, write_csv(tmp_path / "data.csv", data.time, {"omega1": data.values["omega1"]})


def test_cli_json_and_output(case_and_data, capsys, tmp_path, saved_figures):
    case, data = case_and_data
    out, figure = tmp_path / "fit.nc", tmp_path / "fit.png"
    code, stdout, err = run_cli(capsys, "fit", case, "--data", data, "--free", "F0",
                                "--sigma", "omega1=0.02", "--bounds", "F0=0.2:0.4",
                                "--multistart", "2", "-o", out, "--figure", figure,
                                "--json")
    assert code == 0, err
    obj = json.loads(stdout)
    assert set(obj) == {"parameters", "standard_errors", "cost", "n_evaluations", "status",
                        "written"}
    assert obj["written"] == [str(out), str(figure)]
    assert abs(obj["parameters"]["F0"] - 0.3) < 3 * obj["standard_errors"]["F0"]
    with xr.open_dataset(out) as ds:
        assert float(ds.estimate.sel(parameter="F0")) == pytest.approx(obj["parameters"]["F0"])
        assert ds.attrs["n_starts"] == 2
        _check_fit_figure(saved_figures[figure.name], ds)
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _check_fit_figure(fig, ds: xr.Dataset) -> None:
    """One measured variable, two panels: the data as dots with the fitted model's line,
    and the residuals model − data inside the ±σ band of the stated noise level."""
    top, bottom = fig.axes
    data, model = top.get_lines()
    np.testing.assert_array_equal(data.get_xdata(), ds.data_time.values)
    np.testing.assert_array_equal(data.get_ydata(), ds.data_omega1.values)
    stored = "trajectory_omega1" in ds.variables
    np.testing.assert_array_equal(model.get_xdata(), ds["trajectory_time" if stored
                                                        else "data_time"].values)
    np.testing.assert_array_equal(model.get_ydata(), ds["trajectory_omega1" if stored
                                                        else "model_omega1"].values)
    assert (data.get_label(), model.get_label()) == ("data", "fitted model")
    residual = bottom.get_lines()[0]
    np.testing.assert_array_equal(residual.get_ydata(), ds.residual_omega1.values)
    np.testing.assert_allclose(residual.get_ydata(),
                               ds.model_omega1.values - ds.data_omega1.values, rtol=1e-12)
    (band,) = bottom.patches  # ±σ, σ = 0.02 as given on the command line
    np.testing.assert_allclose(band.get_extents().transformed(
        bottom.transData.inverted()).intervaly, (-0.02, 0.02), rtol=1e-9)
    assert fig.get_suptitle() == f"fit: F0 = {float(ds.estimate.sel(parameter='F0')):.4g}"


BAD = {
    "unknown variable": ("time,spin\n0.1,1\n0.2,2\n", ["--free", "F0"], ["'spin'", "omega1"]),
    "not increasing": ("time,omega1\n0.2,1\n0.1,2\n", ["--free", "F0"],
                       ["not increasing", "0.1"]),
    "NaN": ("time,omega1\n0.1,nan\n0.2,2\n", ["--free", "F0"], ["'omega1'", "NaN"]),
    "units": ("time,omega1 [rad s-1]\n0.1,1\n0.2,2\n", ["--free", "F0"],
              ["'omega1'", "'rad s-1'", "[physical]"]),
    "free not a parameter": ("time,omega1\n0.1,1\n0.2,2\n", ["--free", "mu"],
                             ["'mu'", "not a parameter"]),
    "free a setting": ("time,omega1\n0.1,1\n0.2,2\n", ["--free", "rtol"],
                       ["'rtol'", "numerical setting"]),
    "bounds exclude start": ("time,omega1\n0.1,1\n0.2,2\n",
                             ["--free", "F0", "--bounds", "F0=0.4:0.5"],
                             ["F0", "exclude the start value", "0.3"]),
    "bounds outside range": ("time,omega1\n0.1,1\n0.2,2\n",
                             ["--free", "F0", "--bounds", "F0=-1:0.5"],
                             ["'F0'", "-1.0", ">= 0"]),
    "times outside the run": ("time,omega1\n0.1,1\n20,2\n", ["--free", "F0"],
                              ["outside the run", "t_end = 10.0"]),
    "profile not free": ("time,omega1\n0.1,1\n0.2,2\n",
                         ["--free", "F0", "--profile", "Bi"], ["'Bi'", "not a free parameter"]),
    "sigma not measured": ("time,omega1\n0.1,1\n0.2,2\n", ["--free", "F0", "--sigma", "wear=1"],
                      ["'wear'", "not a measured variable"]),
}


@pytest.mark.parametrize("label", BAD)
def test_cli_refuses_bad_input(label, capsys, tmp_path):
    text, options, fragments = BAD[label]
    case = tmp_path / "c.toml"
    case.write_text(CASE_TEXT)
    data = tmp_path / "d.csv"
    data.write_text(text)
    sigma = [] if "--sigma" in options else ["--sigma", "omega1=0.02"]
    code, _, err = run_cli(capsys, "fit", case, "--data", data, *options, *sigma)
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])


@pytest.mark.slow(reason="10 fits of ~1 s each")
def test_recovery_table_over_seeds(clean):
    """In at least 9 of 10 seeds every parameter lies within 3 standard errors, and the
    scatter of the estimates matches the stated errors within a factor 2."""
    results = [fit(truth().replace(**START), noisy(clean, seed), free="F0,Bi,alpha",
                   sigma=SIGMA) for seed in range(10)]
    hits = sum(all(abs(r.parameters[n] - v) < 3 * r.standard_errors[n]
                   for n, v in TRUE.items()) for r in results)
    assert hits >= 9
    for name in TRUE:
        scatter = np.std([r.parameters[name] for r in results], ddof=1)
        stated = np.mean([r.standard_errors[name] for r in results])
        assert 0.5 < scatter / stated < 2.0, (name, scatter, stated)


def test_profile_matches_the_linearised_parabola(clean):
    """With σ this small the model is close to linear in (F0, Bi) over ±3 se, so the
    profile (Bi refitted at each fixed F0) follows Δχ² = ((F0 − F̂0)/se)² and its 95 %
    interval is F̂0 ± 1.96 se; 10 % allows the curvature seen at these values. The first
    half of the records (τ ≤ 5) keeps the 13 refits short."""
    start = truth().replace(F0=START["F0"], Bi=START["Bi"])
    full = noisy(clean, seed=5)
    half = Measurements(full.time[:50], {n: v[:50] for n, v in full.values.items()})
    result = fit(start, half, free="F0,Bi", sigma=SIGMA, profile="F0")  # runs to τ = 5
    pr, x, se = result.profile, result.parameters["F0"], result.standard_errors["F0"]
    assert pr.name == "F0" and pr.values.size == 13
    assert np.all(pr.delta_chi2 > -1e-2)  # the optimum is the profile's minimum
    np.testing.assert_allclose(pr.delta_chi2, ((pr.values - x) / se) ** 2, rtol=0.1,
                               atol=0.05)
    np.testing.assert_allclose(pr.interval, [x - 1.96 * se, x + 1.96 * se], atol=0.1 * se)


def test_finite_difference_step_keeps_the_switch_sequence():
    """Starting the acceleration case at ω1(0) = −5e-7 (backward slip), a first step of
    +1e-6 would start it in forward slip; the step actually used keeps the base run's
    switch table, and the Jacobian column is the difference over that step."""
    from shaftpad.analysis.studies.fitting import _Objective

    params = shaftpad.load_case(CASES / "acceleration.toml", t_end=2.0, n_cells=10,
                                omega1_0=-5e-7)
    t = np.round(np.arange(1, 21) * STEP, 12)
    data = Measurements(t, {"omega1": np.zeros(t.size)})
    obj = _Objective(params, ("omega1_0",), data, {"omega1": 1.0}, np.array([-1.0]),
                     np.array([1.0]), workers=1)
    x = np.array([params.omega1_0])
    column = obj.jacobian(x)[:, 0]
    h = float(obj.steps[0])
    base, first, moved = (shaftpad.simulate(sampling(params, data).replace(omega1_0=v))
                          for v in (x[0], x[0] + 1e-6, x[0] + h))
    assert first.sizes["event"] != base.sizes["event"]  # the first step would straddle
    assert x[0] + h < 0  # the step used stays in backward slip
    for name in ("event_mode_before", "event_mode_after"):
        np.testing.assert_array_equal(base[name].values, moved[name].values)
    expect = (np.interp(t, moved.tau, moved.omega1) - np.interp(t, base.tau, base.omega1)) / h
    np.testing.assert_allclose(column, expect, rtol=1e-9, atol=1e-9)
    assert not obj.straddled


def test_parallel_jacobians_equal_the_serial_one(clean, monkeypatch):
    """The finite-difference runs on a process pool and on a dask cluster give the serial
    Jacobian exactly: the same runs, only elsewhere. Two Jacobians share one pool."""
    from shaftpad.analysis.studies.fitting import _Objective
    from shaftpad.analysis.studies.sweep import executors

    distributed = pytest.importorskip("distributed")
    t, values = clean
    data = Measurements(t[:20], {"omega1": values["omega1"][:20]})  # τ ≤ 2: short runs
    x = np.array([START["F0"], START["Bi"]])
    bounds = np.array([0.0, 1e-6]), np.array([np.inf, np.inf])

    def jacobian(**where):
        obj = _Objective(truth(), ("F0", "Bi"), data, {"omega1": 0.02}, *bounds, **where)
        return obj.jacobian(x)

    serial = jacobian(workers=1)
    executors.close_shared_pool()
    started = []
    new_pool = executors._new_pool
    monkeypatch.setattr(executors, "_new_pool", lambda n: started.append(n) or new_pool(n))
    np.testing.assert_array_equal(jacobian(workers=2), serial)
    np.testing.assert_array_equal(jacobian(workers=2), serial)
    assert started == [2]  # one pool for both Jacobians
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        np.testing.assert_array_equal(jacobian(workers=1, client=client), serial)


def test_step_that_always_straddles_is_reported(monkeypatch):
    """A stub model, linear in F0, whose switch sequence differs from the base one at
    every other F0: the rule tries h, h/2, h/4, h/8 and then −h … −h/8 (eight runs beside
    the base), reports the straddle, and still returns the slope of the last step."""
    import shaftpad.analysis.studies.fitting as fitting

    x0, slope = 0.3, 7.0

    def stub(values, times, names):
        f0 = values["F0"]
        return {"samples": {"omega1": slope * f0 * np.ones(times.size)},
                "switches": () if f0 == x0 else ((2, 1),)}

    monkeypatch.setattr(fitting, "evaluate_model", stub)
    t = np.array([0.5, 1.0])
    data = Measurements(t, {"omega1": np.zeros(2)})
    obj = fitting._Objective(truth(), ("F0",), data, {"omega1": 1.0}, np.array([0.0]),
                             np.array([1.0]), workers=1)
    column = obj.jacobian(np.array([x0]))[:, 0]
    assert obj.n_runs == 9
    h = fitting.FD_RELATIVE_STEP * x0
    assert obj.steps[0] == pytest.approx(-h / 2 ** fitting.FD_HALVINGS)
    np.testing.assert_allclose(column, slope, rtol=1e-9)
    assert list(obj.straddled) == ["F0"] and "changes the switch sequence" in obj.straddled["F0"]


def test_off_grid_times_are_sampled_within_the_interpolation_bound():
    """Irregular data times: the samples are linear between the run's rows, so each one
    is within Δ²/8 · max|y''| of the model (Δ its row interval; y'' from second
    differences of a run 16 times finer; ×1.5 for that estimate of y'')."""
    params = truth().replace(t_end=3.0)
    t = np.sort(np.random.default_rng(0).uniform(0.05, 3.0, 30))
    run = sampling(params, Measurements(t, {"pressure": np.zeros(t.size)}))
    assert run.output_step < np.median(np.diff(t)) and run.t_end == t[-1]
    samples = evaluate_model(run.as_dict(), t, ["pressure"])["samples"]["pressure"]
    rows = shaftpad.simulate(run).tau.values
    fine = shaftpad.simulate(run.replace(output_step=run.output_step / 16))
    tt, y = fine.tau.values, fine.pressure.values
    h = np.diff(tt)
    d2 = np.abs(2 * ((y[2:] - y[1:-1]) / h[1:] - (y[1:-1] - y[:-2]) / h[:-1]) / (h[1:] + h[:-1]))
    j = np.searchsorted(rows, t)
    bound = np.array([(b - a) ** 2 / 8 * d2[(tt[1:-1] > a) & (tt[1:-1] < b)].max()
                      for a, b in zip(rows[j - 1], rows[j], strict=True)])
    error = np.abs(samples - np.interp(t, tt, y))
    assert np.all(error <= 1.5 * bound + 1e-9)


def test_model_record_equals_the_one_read_from_the_dataset():
    """The record of a fit run, read from the RunResult, is the one the result Dataset
    gives: the same samples (exactly) and the same switch sequence."""
    params = truth().replace(t_end=3.0)
    t = np.linspace(0.05, 3.0, 40)
    names = ["omega1", "pressure", "theta_surface"]
    record = evaluate_model(params.as_dict(), t, names)
    ds = shaftpad.simulate(params)
    for name in names:
        np.testing.assert_array_equal(record["samples"][name],
                                      np.interp(t, ds.tau.values, ds[name].values))
    switches = tuple(zip(ds.event_mode_before.values.tolist(),
                         ds.event_mode_after.values.tolist(), strict=True))
    assert record["switches"] == switches and len(switches) > 0


def test_a_fit_without_a_figure_does_not_import_matplotlib(case_and_data, tmp_path):
    """matplotlib is most of a second of a short fit's start-up: a fit imports it only
    for --figure."""
    case, data = case_and_data
    argv = ["fit", str(case), "--data", str(data), "--free", "F0", "--sigma", "omega1=0.02",
            "-o", str(tmp_path / "fit.nc"), "--json"]
    code = ("import sys\nfrom shaftpad.cli import main\n"
            f"code = main({argv!r})\nprint(code, 'matplotlib' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=600, check=True)
    assert done.stdout.split()[-2:] == ["0", "False"], done.stderr
