"""The brute-force bifurcation diagram against shooting and the stability module, the
Lyapunov exponent on a stable cycle and a stable sliding state, the CLI and the figures."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import xarray as xr

from shaftpad.analysis.orbits.bifurcation import diagram_work, sweep_diagram
from shaftpad.analysis.orbits.lyapunov import lyapunov_exponent
from shaftpad.analysis.orbits.orbits import (
    NEWTON_TOL,
    SHOOT_RTOL,
    T_AUTONOMOUS,
    autonomous_parameters,
    find_orbit,
)
from shaftpad.analysis.stability.linearised import dae_eigenvalues
from shaftpad.analysis.stability.stability import analyse
from shaftpad.analysis.stability.stationary import stationary_states
from shaftpad.cli import main
from shaftpad.io.orbit_dataset import diagram_dataset
from shaftpad.model.modes import Mode
from shaftpad.model.parameters import ParameterError, Parameters
from shaftpad.model.run import HybridState

#: the paper's acceleration load without wear: a stable one-stick cycle (|μ|max ≈ 0.5)
CYCLE = Parameters(m0=0.5, omega1_0=0.0, k_z=0.0, n_cells=8, output_step=0.05)
CASE_TEXT = "m0 = 0.5\nomega1_0 = 0.0\nk_z = 0.0\nn_cells = 8\n"


@pytest.fixture(scope="module")
def orbit():
    return find_orbit(CYCLE)


@pytest.fixture(scope="module")
def diagram():
    """m0 = 0.5, 0.6 swept up (from rest at 0.5) and down (from rest at 0.6)."""
    return sweep_diagram(CYCLE, "m0", [0.5, 0.6], t_record=40.0)


def test_points_at_a_stable_cycle_are_the_shooting_orbit(diagram, orbit):
    """After 400 τ (|μ|^60 ≈ 1e-18 of transient left) the up sweep's points at m0 = 0.5 are
    the shooting orbit's: Newton stopped within NEWTON_TOL = 100 rtol of it, and the long
    run adds IDA's error, about rtol per period, over ~60 periods."""
    tol = NEWTON_TOL + 100 * SHOOT_RTOL
    n = int(np.sum(np.isfinite(diagram.omega2[0, 0])))
    assert int(40.0 / orbit.period) - 1 <= n <= int(40.0 / orbit.period)  # the first: t0
    assert np.nanmax(np.abs(diagram.omega2[0, 0] - orbit.state.omega2)) <= tol
    assert np.nanmax(np.abs(diagram.phi2[0, 0] - orbit.state.phi2)) <= tol
    assert np.nanmax(np.abs(diagram.return_time[0, 0] - orbit.period)) <= tol * orbit.period


def test_hysteresis_shows_because_runs_continue(diagram, orbit):
    """Each run continues from the previous value's end: the up sweep carries the 6.4 cycle
    to m0 = 0.6, where a run from rest (the down sweep's first) finds a cycle of about three
    times the period: two attractors coexist there, and a diagram that restarted each
    value from rest would show only the second."""
    assert (diagram.stationary_stable == 0).all()  # case 4: the sliding state is unstable
    up, down = np.nanmean(diagram.return_time, axis=2)
    # the return times' tolerance of the test above: Newton's, plus IDA's error per period
    assert abs(up[0] - orbit.period) <= (NEWTON_TOL + 100 * SHOOT_RTOL) * orbit.period
    assert abs(up[1] / up[0] - 1.0) < 0.05  # the same branch, moved a little
    assert down[1] > 2.5 * up[1]


def test_up_and_down_agree_where_sliding_is_the_only_attractor():
    """At γ = 8 and 10 the stability module finds one stable sliding state; both sweeps end
    on it: no stick onset after the transient, and ω2 = 0 (its value there) to 1e-9."""
    values = [8.0, 10.0]
    for g in values:
        (state,) = analyse(CYCLE.replace(gamma=g)).states
        assert state.stable
    ds = diagram_dataset(sweep_diagram(CYCLE, "gamma", values, t_record=30.0))
    assert ds.attrs["kind"] == "bifurcation" and list(ds.direction.values) == ["up", "down"]
    assert (ds.n_points.values == 0).all() and (ds.stationary_stable.values == 1).all()
    assert np.max(np.abs(ds.omega2_end.values)) < 1e-9


def test_lyapunov_exponent_is_zero_on_a_stable_cycle(orbit):
    """On the one-stick cycle the exponent is 0 within three times its error, and the error
    is far below the section's contraction rate ln|μ|max / T (which a wrong, section-only
    estimate would give)."""
    # the error is the running estimate's spread, a scale and not a bound: realisations of
    # the round-off (the backends, the linear solvers) have given 0.33 to 1.3 of it
    pr = autonomous_parameters(CYCLE).replace(output_step=10.0)
    est = lyapunov_exponent(pr, orbit.state, 160.0, t_align=80.0)
    contraction = np.log(np.max(np.abs(orbit.multipliers))) / orbit.period
    assert abs(est.exponent) <= 3.0 * est.error
    assert est.error < 0.01 * abs(contraction)


def test_lyapunov_exponent_of_a_stable_sliding_state():
    """At (m0, γ) = (0.6, 12) the sliding state is stable (case 1); from it, the exponent is
    negative beyond its error and equals the real part of the linearised FV DAE's leading
    eigenvalue on the same mesh within its error."""
    params = CYCLE.replace(m0=0.6, gamma=12.0)
    (st,) = stationary_states(params)
    s1 = dae_eigenvalues(params, st)[0]
    start = HybridState(T_AUTONOMOUS, Mode.SLIP_FORWARD, 0.0, st.phi2, 0.0, st.omega, 0.0,
                        np.full(params.n_cells, st.theta))
    pr = autonomous_parameters(params).replace(output_step=10.0)
    est = lyapunov_exponent(pr, start, 160.0, t_align=40.0)
    assert est.exponent + est.error < 0.0
    assert abs(est.exponent - s1.real) <= est.error


def test_refusals_before_any_run():
    with pytest.raises(ParameterError, match="k_z"):
        sweep_diagram(CYCLE.replace(k_z=0.01), "m0", [0.5])
    with pytest.raises(ParameterError, match="delta"):
        sweep_diagram(CYCLE, "delta", [0.5])
    with pytest.raises(ParameterError, match="estimated"):
        sweep_diagram(CYCLE, "m0", np.linspace(0.3, 1.0, 10_000))
    with pytest.raises(ParameterError, match="--transient"):
        sweep_diagram(CYCLE, "m0", [0.5], t_transient=0.0)
    assert diagram_work(141) == 2 * (141 * 300.0 + 200.0)


@pytest.mark.parametrize("param, word", [
    ("m0=0.3:1.0", "START:STOP:N"),
    ("m0=0.3:1.0:x", "START:STOP:N"),
    ("m0=0.3:1.0:0", "N = 0"),
    ("delta=0.3:1.0:5", "'delta'"),
    ("m0=0.3:1.0:90000", "estimated"),
    ("Bi=-1:1:3", "Bi"),
])
def test_cli_bad_param_exits_2_in_one_line(tmp_path, capsys, param, word):
    case = tmp_path / "cycle.toml"
    case.write_text(CASE_TEXT)
    out = tmp_path / "d.nc"
    assert main(["bifurcation", str(case), "--param", param, "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and word in err[0]
    assert not out.exists()


def _check_diagram_figure(fig, ds: xr.Dataset, branch: xr.Dataset) -> None:
    """The diagram's panels: ω2 at the section points and their return times, one marker
    series per sweep direction at the parameter of its run; the branch overlaid as lines
    through its own section ω2 and period."""
    ax_w, ax_t = fig.axes
    assert ax_w.get_ylabel() == "ω2 at the stick onsets"
    assert ax_t.get_xlabel() == "parameter m0"
    x = np.broadcast_to(ds.m0.values[:, None], ds.omega2.shape[1:]).ravel()
    for ax, name in ((ax_w, "omega2"), (ax_t, "return_time")):
        markers = [ln for ln in ax.get_lines() if ln.get_marker() in ("^", "v")]
        assert len(markers) == ds.sizes["direction"]
        for d, line in enumerate(markers):
            np.testing.assert_array_equal(line.get_xdata(), x)
            np.testing.assert_array_equal(line.get_ydata(), ds[name].values[d].ravel())
    assert [ln.get_label() for ln in ax_w.get_lines()[:2]] == ["swept up", "swept down"]
    # the two branch points sit at m0 = 0.5: one segment from the first to the second
    for ax, values in ((ax_w, branch.section_state.values[:, 1]), (ax_t, branch.period.values)):
        (segment,) = [ln for ln in ax.get_lines() if ln.get_linestyle() in ("-", "--")
                      and ln.get_color() == "k"]
        np.testing.assert_array_equal(segment.get_xdata(), branch.m0.values)
        np.testing.assert_array_equal(segment.get_ydata(), values)
        (fold,) = [ln for ln in ax.get_lines() if ln.get_marker() == "s"]  # the fold's mark
        np.testing.assert_array_equal(fold.get_ydata(), values[1:])


def test_cli_pool_file_and_figures(tmp_path, capsys, orbit, saved_figures):
    """Two workers, the file written with kind "bifurcation", drawn with a branch (the
    section points of each sweep as markers, the branch's section ω2 and period as lines);
    an orbit file (kind "orbit") drawn as its phase portrait."""
    case = tmp_path / "cycle.toml"
    case.write_text(CASE_TEXT)
    out = tmp_path / "d.nc"
    assert main(["bifurcation", str(case), "--param", "m0=0.5:0.5:1", "--workers", "2",
                 "--transient", "60", "--record", "20", "-o", str(out)]) == 0
    assert "written" in capsys.readouterr().out
    with xr.open_dataset(out) as ds:
        assert ds.attrs["kind"] == "bifurcation" and ds.sizes["direction"] == 2
        # from rest at the same value, the two chains are the same run
        np.testing.assert_array_equal(ds.omega2[0].values, ds.omega2[1].values)
    from shaftpad.analysis.orbits.continuation import BranchPoint
    from shaftpad.io.dataset import write_netcdf
    from shaftpad.io.orbit_dataset import branch_dataset

    branch = tmp_path / "b.nc"
    write_netcdf(branch_dataset([BranchPoint(0.5, orbit, "none"),
                                 BranchPoint(0.5, orbit, "fold")], "m0"), branch)
    assert main(["plot", str(out), str(branch), "-o", str(tmp_path / "d.png")]) == 0
    _check_diagram_figure(saved_figures["d.png"], xr.load_dataset(out),
                          xr.load_dataset(branch))
    other = tmp_path / "g.nc"  # a branch in another parameter cannot share the axis
    write_netcdf(branch_dataset([BranchPoint(20.0, orbit, "none")], "gamma"), other)
    assert main(["plot", str(out), str(other), "-o", str(tmp_path / "g.png")]) == 2
    assert "'gamma'" in capsys.readouterr().err
    orbit_file = tmp_path / "o.nc"
    _write_orbit(orbit, orbit_file)
    assert main(["plot", str(orbit_file), "-o", str(tmp_path / "o.png")]) == 0
    with xr.open_dataset(orbit_file) as ds:  # the phase portrait is the orbit's (φ2, ω2)
        phase, over_period = saved_figures["o.png"].axes[:2]
        slip = phase.get_lines()[0]
        np.testing.assert_array_equal(slip.get_xdata(), ds.phi2.values)
        np.testing.assert_array_equal(slip.get_ydata(), ds.omega2.values)
        assert phase.get_title() == f"phase portrait, period {orbit.period:.6g}"
        pressure = over_period.get_lines()[0]
        np.testing.assert_array_equal(pressure.get_xdata(), ds.tau.values - ds.tau.values[0])
        np.testing.assert_array_equal(pressure.get_ydata(), ds.pressure.values)
    assert main(["plot", str(orbit_file), str(out), "-o", str(tmp_path / "x.png")]) == 2


def _write_orbit(orbit, path) -> None:
    """The file ``shaftpad cycles -o`` writes, without shooting again."""
    from shaftpad.fv.mesh import RadialMesh
    from shaftpad.io.dataset import result_dataset, write_netcdf

    info = {**orbit.run.info, "period": orbit.period, "kind": "orbit"}
    mesh = RadialMesh.graded(orbit.params.n_cells)
    write_netcdf(result_dataset(dataclasses.replace(orbit.run, info=info), orbit.params,
                                mesh.centres, mesh.faces), path)


def test_cli_json_prints_the_diagram_points(tmp_path, capsys):
    """``--json``: one object per sweep and value, holding the file's section points
    without the NaN padding, and null for the Lyapunov exponent not asked for."""
    import json

    case = tmp_path / "cycle.toml"
    case.write_text(CASE_TEXT)
    out = tmp_path / "d.nc"
    assert main(["bifurcation", str(case), "--param", "m0=0.5:0.55:2", "--transient", "60",
                 "--record", "20", "--json", "-q", "-o", str(out)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["parameter"] == "m0"
    with xr.open_dataset(out) as ds:
        assert len(report["points"]) == 2 * ds.sizes["value"]
        assert int(ds.n_points.sum()) > 0  # the control: some points to compare
        for point in report["points"]:
            d = list(ds.direction.values).index(point["direction"])
            k = int(np.argmin(np.abs(ds.m0.values - point["m0"])))
            n = int(ds.n_points[d, k])
            assert point["omega2"] == ds.omega2.values[d, k, :n].tolist()
            assert point["phi2"] == ds.phi2.values[d, k, :n].tolist()
            times = ds.return_time.values[d, k]
            assert point["return_time"] == times[np.isfinite(times)].tolist()
            assert point["lyapunov"] is None and point["lyapunov_error"] is None
            assert point["stationary_stable"] in ("stable", "unstable", "undetermined")


def test_coexisting_figure_draws_branch_return_times_and_orbits(orbit):
    """The gallery's figure of coexisting orbits: each crossing of a branch is a line of
    its return times over the parameter, a special point is marked, and each orbit is a
    marker at its parameter value and a phase portrait of its rows."""
    from shaftpad.analysis.orbits.continuation import BranchPoint
    from shaftpad.fv.mesh import RadialMesh
    from shaftpad.io.orbit_dataset import branch_dataset, orbit_dataset
    from shaftpad.plots.branch import coexisting_figure

    branch = branch_dataset([BranchPoint(0.5, orbit, "none"), BranchPoint(0.5, orbit, "fold")],
                            "m0")
    mesh = RadialMesh.graded(CYCLE.n_cells)
    shown = orbit_dataset(orbit, mesh.centres, mesh.faces)
    fig = coexisting_figure([branch], [shown])
    ax_t, ax_ph = fig.axes
    segment = next(ln for ln in ax_t.get_lines() if ln.get_color() == "k")
    np.testing.assert_array_equal(segment.get_ydata(), branch.return_time.values[:, 0])
    (fold,) = [ln for ln in ax_t.get_lines() if ln.get_marker() == "s"]
    np.testing.assert_array_equal(fold.get_xdata(), [0.5])
    marker = next(ln for ln in ax_t.get_lines() if ln.get_marker() == "o")
    np.testing.assert_allclose(marker.get_ydata(), orbit.return_times)
    (portrait,) = ax_ph.get_lines()
    np.testing.assert_array_equal(portrait.get_xdata(), shown.phi2.values)
    with pytest.raises(ValueError, match="'gamma'"):
        coexisting_figure([branch, branch_dataset([BranchPoint(20.0, orbit)], "gamma")])
