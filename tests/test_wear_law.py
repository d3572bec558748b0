"""The general wear law (4): u̇_z = k_z e^(κ θ_s) |w|^m p^n, in both solvers."""

from pathlib import Path

import numpy as np
import pytest

from shaftpad.analysis.studies.compare import compare
from shaftpad.fv.driver import FVIntegrator, integrate_fv
from shaftpad.model.casefile import load_case, load_case_and_physical
from shaftpad.model.hybrid import HybridModel
from shaftpad.model.modes import Mode
from shaftpad.model.parameters import ParameterError, Parameters

CASES = Path(__file__).resolve().parents[1] / "cases"
#: a law with every new term switched on
LAW = dict(wear_m=1.5, wear_n=2.0, wear_kappa=0.3)


def test_rate_and_derivatives_match_the_law():
    """At fixed w, p, θ_s the rate is k_z e^(κθ_s) |w|^m p^n, the derivatives match central
    differences (relative error O(h²) ≈ 1e-10), and stick and separation do not wear."""
    model = HybridModel(Parameters(k_z=0.04, **LAW))
    w, p, th = -0.7, 1.3, 0.9
    rate, d_w, d_p, d_th = model.wear_speed(Mode.SLIP_BACKWARD, w, p, th)
    assert rate == pytest.approx(0.04 * np.exp(0.3 * th) * 0.7**1.5 * 1.3**2, rel=1e-15)
    h = 1e-6
    for k, d in ((0, d_w), (1, d_p), (2, d_th)):
        x = np.array([w, p, th])
        e = np.zeros(3)
        e[k] = h
        fd = (model.wear_speed(Mode.SLIP_BACKWARD, *(x + e))[0]
              - model.wear_speed(Mode.SLIP_BACKWARD, *(x - e))[0]) / (2 * h)
        assert d == pytest.approx(fd, rel=1e-8)
    for mode in (Mode.STICK, Mode.SEPARATED):
        assert model.wear_speed(mode, w, p, th) == (0.0, 0.0, 0.0, 0.0)
    # the residual's rate-only path is the same law, for the general and Archard's branch
    archard = HybridModel(Parameters(k_z=0.04))
    for law in (model, archard):
        for mode in Mode:
            assert law.wear_rate(mode, w, p, th) == law.wear_speed(mode, w, p, th)[0]
    assert archard.wear_rate(Mode.SLIP_BACKWARD, w, p) == 0.04 * abs(w) * p
    # n > 1 uses p⁺ = max(p, 0): no negative wear where p dips below 0 in the solver's error
    assert model.wear_speed(Mode.SLIP_FORWARD, 0.5, -1e-9, 0.0)[0] == 0.0


@pytest.mark.parametrize("name", ["wear_m", "wear_n"])
def test_exponents_below_one_are_refused(name):
    with pytest.raises(ParameterError, match=rf"'{name}' = 0\.5 is out of range: must be >= 1"):
        Parameters(**{name: 0.5})


def test_general_branch_reproduces_archard_bit_for_bit():
    """The general branch of wear_speed with m = n = 1, κ = 0 gives the very same FV run as
    the Archard branch (the default law's results are those of the law (18))."""
    params = load_case(CASES / "braking_wear.toml", t_end=15.0)
    assert HybridModel(params)._archard and not HybridModel(params, general_wear=True)._archard
    archard = integrate_fv(params)
    integ = FVIntegrator(params, model=HybridModel(params, general_wear=True))
    other = integ.run(integ.model.rest_state(integ.mesh.n_cells))
    assert other.events == archard.events and len(archard.events) >= 1
    np.testing.assert_array_equal(other.time, archard.time)
    for name in ("pressure", "wear", "slip_velocity", "theta"):
        np.testing.assert_array_equal(other.fields[name], archard.fields[name])


@pytest.fixture(scope="module")
def general_law():
    """FV against kernel with κ > 0 and m, n ≠ 1 on the acceleration case, up to contact loss."""
    return compare(load_case(CASES / "acceleration_wear.toml", t_end=30.0, n_cells=80, **LAW))


def test_fv_and_kernel_agree_with_the_general_law(general_law):
    assert general_law.passed, general_law.table()
    assert general_law.relative["wear"] <= 1e-3
    fv, kernel = general_law.fv, general_law.kernel
    assert fv.sizes["event"] == kernel.sizes["event"] >= 1
    np.testing.assert_array_equal(kernel.event_mode_after.values, fv.event_mode_after.values)


def test_wear_never_decreases_and_is_the_quadrature_of_the_law(general_law):
    """u_z(τ) − u_z(0) against the trapezoidal quadrature of k_z e^(κθ_s) |w|^m p^n over the
    output rows, within three times the quadrature's own error estimate (the difference of
    the quadratures on every row and on every other row) plus the integrator's tolerance."""
    for ds in (general_law.fv, general_law.kernel):
        pr = Parameters(k_z=ds.attrs["k_z"], **LAW)
        wear = ds.wear.values
        assert np.all(np.diff(wear) >= 0.0)
        slipping = (ds["mode"].values == Mode.SLIP_FORWARD.value) | (
            ds["mode"].values == Mode.SLIP_BACKWARD.value)
        rate = np.where(slipping, pr.k_z * np.exp(pr.wear_kappa * ds.theta_surface.values)
                        * np.abs(ds.slip_velocity.values) ** pr.wear_m
                        * np.maximum(ds.pressure.values, 0.0) ** pr.wear_n, 0.0)
        n = rate.size - (1 - rate.size % 2)  # an odd number of rows: every other row too
        t, rate = ds.tau.values[:n], rate[:n]
        fine = np.trapezoid(rate, t)
        coarse = np.trapezoid(rate[::2], t[::2])
        error = abs(fine - coarse) / 3.0  # Richardson: the coarse error is about 4× the fine
        assert abs((wear[n - 1] - wear[0]) - fine) <= 3.0 * error + 1e-5 * wear[n - 1]


def test_si_wear_group_follows_the_exponents(tmp_path):
    """k_z of a [physical] case with m, n ≠ 1 makes U*/t* · k_z |w|^m p^n equal the SI rate
    K_z |V_w|^m P^n of (4) with V_w = (R1/t*) w and P = P* p (to round-off)."""
    text = (CASES / "steel_shaft_bronze_bush.toml").read_text()
    case = tmp_path / "law.toml"
    case.write_text("wear_m = 2.0\nwear_n = 1.5\n" + text)
    params, physical = load_case_and_physical(case)
    s = physical.scales()
    w, p = 0.8, 1.7
    si_rate = physical.K_z * (physical.R1 / s.t_star * w) ** 2.0 * (s.P_star * p) ** 1.5
    assert s.U_star / s.t_star * params.k_z * w**2.0 * p**1.5 == pytest.approx(si_rate,
                                                                             rel=1e-13)
