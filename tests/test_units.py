"""Physical units: scales and groups against hand calculations, the dimensional
equations (5)–(14) integrated directly in SI against the dimensionless solution scaled back,
scale invariance, case files and the dimensional companions of the output."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr
from scipy.integrate import solve_ivp

import shaftpad
from shaftpad.cli import main as cli_main
from shaftpad.fv.mesh import RadialMesh
from shaftpad.io.dimensional import add_dimensional, temperature
from shaftpad.model.casefile import load_physical
from shaftpad.model.parameters import ParameterError
from shaftpad.model.units import PhysicalParameters

# --- set A: SI values chosen so that every group is the paper's (braking case) ----------------
# t* = √(B2/k2)/R2 = √(3200π / 20000π) / 0.2 = 0.4 / 0.2 = 2 s   (k2, not K_z)
# P* = 2 E1 α1 T0/(1−2ν) = 2·1e8·1e-4·1/0.5 = 4e4 Pa;  U* = 2 α1 T0 (1+ν) R1 = 2.5e-5 m
# ε = 2π R1² P* t*²/B2 = 2π·0.01·4e4·4/(3200π) = 1;  a_M the same with B1 = B2
# h = c R2² t*/(2 B2) = 4000π·0.04·2/(6400π) = 0.05 (the printed c R2²/(2 B2 t*) = 0.0125)
# γ = 2 E1 α1 R1²/(λ1 (1−2ν) t*) = 2·1e8·1e-4·0.01/(10·0.5·2) = 20;  Bi = 100·0.1/10 = 1
# ω̃ = a1 t*/R1² = 5e-4·2/0.01 = 0.1;  δ = (t*/t_f)² = 4/0.4 = 10
# k_z = K_z R1 P*/U* = 6.25e-11·0.1·4e4/2.5e-5 = 0.01;  R1/t* = 0.05 m/s:
# α = 6·0.05 = 0.3, β = 2400·0.05³ = 0.3;  φ̇1(0) = t* ω1(0) = 2·2 = 4;  τ_end = 80/2 = 40
SET_A = dict(R1=0.1, R2=0.2, E1=1e8, nu=0.25, alpha1=1e-4, lambda1=10.0, a1=5e-4,
             alpha_T=100.0, B1=3200 * math.pi, B2=3200 * math.pi, k2=20000 * math.pi,
             c=4000 * math.pi, M0=0.0, T0=1.0, K_z=6.25e-11, f0=0.3, f_alpha=6.0,
             f_beta=2400.0, t_forcing=math.sqrt(0.4), t_end=80.0, omega1_0=2.0)
GROUPS_A = dict(epsilon=1.0, a_M=1.0, Bi=1.0, gamma=20.0, h=0.05, omega_tilde=0.1, delta=10.0,
                m0=0.0, k_z=0.01, F0=0.3, alpha=0.3, beta=0.3, phi1_0=0.0, omega1_0=4.0,
                t_end=40.0)

# --- set B: round engineering numbers, t* ≠ 1 so every misplaced t* shows ---------------------
SET_B = dict(R1=0.05, R2=0.08, E1=2e11, nu=0.3, alpha1=1.2e-5, lambda1=50.0, a1=1.25e-5,
             alpha_T=2000.0, B1=0.1, B2=0.64, k2=1e6, c=500.0, M0=1000.0, T0=5.0, K_z=1e-14,
             f0=0.2, f_alpha=0.5, f_beta=2.0, t_forcing=0.05, t_end=1.0, omega1_0=10.0,
             phi1_0=0.5)
# t* = √(0.64/1e6)/0.08 = 8e-4/0.08 = 0.01 s
# P* = 2·2e11·1.2e-5·5/(1 − 0.6) = 2.4e7/0.4 = 6e7 Pa;  U* = 2·1.2e-5·5·1.3·0.05 = 7.8e-6 m
# 2π R1² P* = 2π·0.0025·6e7 = 3e5 π N m/m
SCALES_B = dict(t_star=0.01, P_star=6e7, U_star=7.8e-6, moment_scale=3e5 * math.pi,
                velocity_scale=5.0, omega_scale=100.0)
GROUPS_B = dict(
    epsilon=30 * math.pi / 0.64,       # 3e5π·(0.01)²/0.64
    a_M=300 * math.pi,                 # 3e5π·1e-4/0.1
    Bi=2.0,                            # 2000·0.05/50
    gamma=6e4,                         # 2·2e11·1.2e-5·0.0025/(50·0.4·0.01) = 1.2e4/0.2
    h=0.025,                           # 500·0.0064·0.01/(2·0.64); printed formula: 250
    omega_tilde=5e-5,                  # 1.25e-5·0.01/0.0025
    delta=0.04,                        # (0.01/0.05)²
    m0=1 / (300 * math.pi),            # 1000/(3e5π)
    k_z=3e-8 / 7.8e-6,                 # 1e-14·0.05·6e7/7.8e-6
    F0=0.2, alpha=2.5, beta=250.0,     # 0.5·5, 2·5³
    phi1_0=0.5, omega1_0=0.1,          # 0.01·10
    t_end=100.0,                       # 1/0.01
)


@pytest.mark.parametrize("si, groups", [(SET_A, GROUPS_A), (SET_B, GROUPS_B)], ids=["A", "B"])
def test_groups_against_hand_calculation(si, groups):
    derived = PhysicalParameters(**si).derive()
    for name, expected in groups.items():
        # 1e-12: the hand values are exact; only rounding of the arithmetic separates them
        assert getattr(derived.params, name) == pytest.approx(expected, rel=1e-12, abs=1e-15), name


def test_scales_against_hand_calculation():
    s = PhysicalParameters(**SET_B).scales().as_dict()
    for name, expected in SCALES_B.items():
        assert s[name] == pytest.approx(expected, rel=1e-12), name
    s = PhysicalParameters(**SET_A).scales()
    assert (s.t_star, s.P_star, s.U_star) == pytest.approx((2.0, 4e4, 2.5e-5), rel=1e-12)


@pytest.mark.parametrize("change, words", [
    (dict(R2=0.05), ["'R2'", "0.05", "> R1"]),
    (dict(nu=0.5), ["'nu'", "0.5", "(-1, 0.5)"]),
    (dict(E1=-1.0), ["'E1'", "-1.0", "> 0"]),
    (dict(c=-2.0), ["'c'", "-2.0", ">= 0"]),
    (dict(T_initial=0.0), ["'T_initial'", "0.0", "> 0"]),
])
def test_bad_physical_values_are_named(change, words):
    with pytest.raises(ParameterError) as info:
        PhysicalParameters(**{**SET_B, **change})
    for word in words:
        assert word in str(info.value)


def test_missing_and_unknown_keys():
    with pytest.raises(ParameterError, match="'k2'.*missing"):
        PhysicalParameters.from_mapping({k: v for k, v in SET_B.items() if k != "k2"})
    with pytest.raises(ParameterError, match="unknown physical parameter 'kz'"):
        PhysicalParameters.from_mapping({**SET_B, "kz": 1.0})


# --- the dimensional equations (5)–(14) in SI, written for this test -------------------------


def si_rhs_factory(si: dict, faces: np.ndarray, v_reg: float):
    """Method of lines for (5)–(7), (9), (11) with P from (8), (10), (14), all in SI.

    y = [φ1, φ2, Ω1, Ω2, U_z, T_1..T_N]; slip only, regularised Sgn (23) of width v_reg
    [m/s]. Cells are the package's graded radial mesh scaled by R1; the surface temperature
    comes from the Robin condition (11) with the quadratic gradient through the last two
    centres (the same second-order closure as the package, derived here in SI).
    """
    R1, R2 = si["R1"], si["R2"]
    Rf = R1 * faces
    Rc = 0.5 * (Rf[1:] + Rf[:-1])
    V = 0.5 * (Rf[1:] ** 2 - Rf[:-1] ** 2)  # ∫ R dR per cell
    cond = Rf[1:-1] / np.diff(Rc)
    d1, d2 = R1 - Rc[-1], R1 - Rc[-2]
    cs, cN, cN1 = 1 / d1 + 1 / d2, -d2 / (d1 * (d2 - d1)), d1 / (d2 * (d2 - d1))
    E, nu, al, lam, a1 = si["E1"], si["nu"], si["alpha1"], si["lambda1"], si["a1"]
    aT, T0 = si["alpha_T"], si["T0"]

    def friction(v):
        sgn = np.sign(v) if abs(v) > v_reg else (2 - abs(v) / v_reg) * v / v_reg
        return si["f0"] * sgn - si["f_alpha"] * v + si["f_beta"] * v**3

    def rhs(t, y):
        _, phi2, om1, om2, uz = y[:5]
        T = y[5:]
        hm = 1.0 - math.exp(-((t / si["t_forcing"]) ** 2))
        P = 2 * E * al / (1 - 2 * nu) * (T @ V / R1**2 - uz / (2 * al * (1 + nu) * R1))
        v = R1 * (om1 - om2)
        f = friction(v)
        q = f * v * P  # Ling's rule: frictional heat flux into the shaft
        Ts = (q + aT * T0 * 2 * hm - lam * (cN * T[-1] + cN1 * T[-2])) / (lam * cs + aT)
        grad_s = (q - aT * (Ts - T0 * 2 * hm)) / lam
        flux = np.concatenate([[0.0], cond * np.diff(T), [R1 * grad_s]])
        Mt = 2 * math.pi * R1**2 * f * P
        dy = np.empty_like(y)
        dy[0], dy[1] = om1, om2
        dy[2] = (si["M0"] * hm - Mt) / si["B1"]
        dy[3] = (Mt - si["c"] * R2**2 * om2 - si["k2"] * R2**2 * phi2) / si["B2"]
        dy[4] = si["K_z"] * abs(v) * P
        dy[5:] = a1 * np.diff(flux) / V
        return dy, P, Ts

    return rhs


N_CELLS = 20
HORIZON_S = 1.2  # s = 0.6 t*: the braking case slips until τ ≈ 0.75 (docs/model.md)


@pytest.fixture(scope="module")
def si_solution():
    """The SI method of lines for set A, solved by scipy's Radau at tight tolerances."""
    derived = PhysicalParameters(**{**SET_A, "t_end": HORIZON_S}).derive()
    v_reg = derived.params.eps0 * derived.scales.velocity
    rhs = si_rhs_factory(SET_A, RadialMesh.graded(N_CELLS).faces, v_reg)
    y0 = np.zeros(5 + N_CELLS)
    y0[0], y0[2] = SET_A.get("phi1_0", 0.0), SET_A["omega1_0"]
    t_eval = np.linspace(0.0, HORIZON_S, 61)
    # atol per unknown: angles/speeds ~1, wear ~1e-6 m, temperatures ~1 K
    atol = np.r_[1e-10, 1e-10, 1e-10, 1e-10, 1e-16, np.full(N_CELLS, 1e-10)]
    sol = solve_ivp(lambda t, y: rhs(t, y)[0], (0.0, HORIZON_S), y0, method="Radau",
                    t_eval=t_eval, rtol=1e-10, atol=atol)
    assert sol.success
    P = np.array([rhs(t, y)[1] for t, y in zip(sol.t, sol.y.T, strict=True)])
    Ts = np.array([rhs(t, y)[2] for t, y in zip(sol.t, sol.y.T, strict=True)])
    return {"t": sol.t, "omega1": sol.y[2], "omega2": sol.y[3], "phi2": sol.y[1],
            "wear": sol.y[4], "pressure": P, "T_surface": Ts}


def scaled_back(si: dict, **dimensionless_changes) -> xr.Dataset:
    """The dimensionless FV solution of ``si`` (regularised law, slip only) scaled back."""
    physical = PhysicalParameters(**{**si, "t_end": HORIZON_S})
    derived = physical.derive(n_cells=N_CELLS, friction="regularized", rtol=1e-9, atol=1e-11,
                              output_step=0.01)
    params = derived.params.replace(**dimensionless_changes)
    return add_dimensional(shaftpad.simulate(params), physical)


def _mismatch(ds: xr.Dataset, ref: dict) -> dict[str, float]:
    """Largest difference of each variable at the SI solution's times, relative to its range."""
    t = ds.time_s.values
    pairs = {"omega1": ds.omega1_si, "omega2": ds.omega2_si, "phi2": ds.phi2,
             "wear": ds.wear_si, "pressure": ds.pressure_si,
             "T_surface": ds.temperature_rise_surface}
    out = {}
    for name, da in pairs.items():
        ours = np.interp(ref["t"], t, da.values)
        out[name] = float(np.max(np.abs(ours - ref[name])) / np.max(np.abs(ref[name])))
    return out


def test_si_equations_agree_with_scaled_dimensionless_solution(si_solution):
    ds = scaled_back(SET_A)
    assert np.all(ds.mode.values != shaftpad.Mode.SEPARATED)
    assert np.all(np.abs(ds.slip_velocity.values) > 0.1)  # slip only: no switches involved
    # 1e-5: both integrate the same semi-discretisation at rtol ≤ 1e-9; what remains is
    # time-integration error plus linear interpolation of the 0.02 s output (measured ≤ 1.5e-7
    # for all six); a wrong group (the printed h, 4× too small, below) gives 3e-2.
    for name, err in _mismatch(ds, si_solution).items():
        assert err < 1e-5, (name, err)


def test_printed_scales_disagree_with_si_equations(si_solution):
    """The paper's printed h = c R2²/(2 B2 t*) and t* = √(B2/K_z)/R2 (misprints)."""
    s = PhysicalParameters(**SET_A)
    t_star = s.scales().t_star
    h_printed = SET_A["c"] * SET_A["R2"] ** 2 / (2 * SET_A["B2"] * t_star)  # = 0.0125
    err = _mismatch(scaled_back(SET_A, h=h_printed), si_solution)
    assert max(err.values()) > 1e-3, err
    # with the printed t* every group built on it changes; redo the derivation with it
    t_printed = math.sqrt(SET_A["B2"] / SET_A["K_z"]) / SET_A["R2"]
    k2_equiv = SET_A["B2"] / (t_printed * SET_A["R2"]) ** 2  # k2 that would give t_printed
    wrong = PhysicalParameters(**{**SET_A, "k2": k2_equiv, "t_end": HORIZON_S})
    tau_end = HORIZON_S / t_printed
    params = wrong.derive(n_cells=N_CELLS, friction="regularized", output_step=tau_end / 60)
    ds = add_dimensional(shaftpad.simulate(params.params), wrong)
    err = _mismatch(ds, si_solution)
    assert max(err.values()) > 1e-2, err


# --- scale invariance -----------------------------------------------------------------------


def _scaled(si: dict, s_time: float, s_temp: float, s_press: float) -> dict:
    """Physical inputs transformed by three group-preserving families (see the test)."""
    out = dict(si)
    # time t → s t: inertias ×s², damping, expansion-free diffusivity etc. (ε, h, ω̃, γ, Bi,
    # δ, α, β, φ̇1(0), τ_end unchanged)
    out.update(B1=si["B1"] * s_time**2, B2=si["B2"] * s_time**2, c=si["c"] * s_time,
               a1=si["a1"] / s_time, lambda1=si["lambda1"] / s_time,
               alpha_T=si["alpha_T"] / s_time, t_forcing=si["t_forcing"] * s_time,
               t_end=si["t_end"] * s_time, omega1_0=si["omega1_0"] / s_time,
               f_alpha=si["f_alpha"] * s_time, f_beta=si["f_beta"] * s_time**3)
    # temperature T0 → s T0 with α1 → α1/s: P*, U* unchanged; γ ∝ α1/λ1 and Bi ∝ α_T/λ1
    out.update(T0=si["T0"] * s_temp, alpha1=si["alpha1"] / s_temp,
               lambda1=out["lambda1"] / s_temp, alpha_T=out["alpha_T"] / s_temp)
    # pressure E1 → s E1: P* ×s, so every moment, inertia and stiffness ×s and K_z /s
    out.update(E1=si["E1"] * s_press, B1=out["B1"] * s_press, B2=out["B2"] * s_press,
               k2=si["k2"] * s_press, c=out["c"] * s_press, M0=si["M0"] * s_press,
               lambda1=out["lambda1"] * s_press, alpha_T=out["alpha_T"] * s_press,
               K_z=si["K_z"] / s_press)
    return out


def test_scale_invariance():
    base = {**SET_A, "M0": 400 * math.pi, "omega1_0": 0.0, "t_end": 30.0}  # m0 = 0.5
    other = _scaled(base, s_time=3.0, s_temp=2.5, s_press=7.0)
    p_base, p_other = (PhysicalParameters(**x) for x in (base, other))
    g0, g1 = p_base.groups(), p_other.groups()
    for name in g0:
        assert g1[name] == pytest.approx(g0[name], rel=1e-12, abs=1e-15), name
    runs = [add_dimensional(shaftpad.simulate(p.derive(n_cells=20).params), p)
            for p in (p_base, p_other)]
    a, b = runs
    assert a.sizes["event"] >= 1  # the run includes a stick–slip switch
    # the groups agree to round-off, so the solutions agree to solver noise (1e-7)
    for name in shaftpad.io.dataset.VARIABLES:
        np.testing.assert_allclose(a[name].values, b[name].values, atol=1e-7, err_msg=name)
    np.testing.assert_allclose(b.time_s.values, 3.0 * a.time_s.values, rtol=1e-12)
    np.testing.assert_allclose(b.omega1_si.values, a.omega1_si.values / 3.0, rtol=1e-9,
                               atol=1e-12)
    np.testing.assert_allclose(b.pressure_si.values, 7.0 * a.pressure_si.values, rtol=1e-7,
                               atol=1e-9 * float(b.pressure_si.max()))
    np.testing.assert_allclose(temperature(b, rise=True).values,
                               2.5 * temperature(a, rise=True).values,
                               rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(b.wear_si.values, a.wear_si.values, rtol=1e-7, atol=1e-15)
    # a change that is not group-preserving (B1 alone → a_M) does change the solution
    changed = shaftpad.simulate(PhysicalParameters(**{**base, "B1": 2 * base["B1"]})
                                .derive(n_cells=20).params)
    assert np.max(np.abs(changed.omega1.values - a.omega1.values)) > 1e-2


# --- case files, CLI, output ----------------------------------------------------------------


def _write_case(tmp_path, si: dict, top: str = "n_cells = 12\noutput_step = 0.05\n"):
    body = "\n".join(f"{k} = {v!r}" for k, v in si.items())
    path = tmp_path / "phys.toml"
    path.write_text(f"{top}\n[physical]\n{body}\n", encoding="utf-8")
    return path


def test_case_file_with_physical_table(tmp_path):
    path = _write_case(tmp_path, {**SET_A, "t_end": 4.0})
    params = shaftpad.load_case(path)
    assert params.n_cells == 12 and params.output_step == 0.05
    assert params.gamma == pytest.approx(20.0) and params.t_end == pytest.approx(2.0)
    assert load_physical(path) == PhysicalParameters(**{**SET_A, "t_end": 4.0})
    bad = _write_case(tmp_path, SET_A, top="k_z = 0.1\n")
    with pytest.raises(ParameterError, match="'k_z' cannot be given beside a \\[physical\\]"):
        shaftpad.load_case(bad)
    plain = tmp_path / "plain.toml"
    plain.write_text("k_z = 0.1\n", encoding="utf-8")
    assert load_physical(plain) is None


def test_example_case_loads(cases_dir):
    path = cases_dir / "steel_shaft_bronze_bush.toml"
    physical = load_physical(path)
    assert physical is not None
    assert shaftpad.load_case(path) == physical.derive(n_cells=320, output_step=0.5).params


def test_run_writes_dimensional_companions(tmp_path, capsys):
    path = _write_case(tmp_path, {**SET_A, "t_end": 4.0, "T_initial": 300.0})
    out = tmp_path / "phys.nc"
    assert cli_main(["run", str(path), "-o", str(out), "-q"]) == 0
    with xr.open_dataset(out) as ds:
        assert ds.time_s.attrs["units"] == "s"
        assert ds.omega1_si.attrs["units"] == "rad s-1"
        assert ds.pressure_si.attrs["units"] == "Pa"
        assert ds.friction_moment.attrs["units"] == "N m m-1"
        assert temperature(ds).attrs["units"] == "K"
        assert "temperature" not in ds.variables  # θ is stored once, its scale as si_T0
        np.testing.assert_allclose(ds.time_s, 2.0 * ds.tau)  # t* = 2 s
        np.testing.assert_allclose(ds.pressure_si, 4e4 * ds.pressure)  # P* = 4e4 Pa
        np.testing.assert_allclose(temperature(ds), 300.0 + ds.theta)  # T0 = 1 K
        np.testing.assert_allclose(ds.temperature_surface, 300.0 + ds.theta_surface)
        np.testing.assert_allclose(ds.friction_moment,
                                   2 * math.pi * 0.01 * 4e4 * ds.friction_force)
        assert ds.attrs["si_k2"] == pytest.approx(20000 * math.pi)
        assert ds.attrs["si_t_star"] == pytest.approx(2.0)
        assert ds.attrs["gamma"] == pytest.approx(20.0)
        assert ds.attrs["si_groups_overridden"] == ""
    assert cli_main(["run", str(path), "-o", str(out), "-q", "--set", "k_z=0.2"]) == 0
    with xr.open_dataset(out) as ds:
        assert ds.attrs["si_groups_overridden"] == "k_z"
    assert cli_main(["groups", str(path)]) == 0
    text = capsys.readouterr().out
    assert "t_star" in text and "gamma" in text
