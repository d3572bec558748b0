"""Stationary states (24)–(25), the four cases, roots of (26)/(27) and the linearised DAE."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
import xarray as xr

from shaftpad.analysis.stability.characteristic import (
    BOX_LIMIT,
    RADIUS_LIMIT,
    Box,
    _unscale,
    characteristic,
    characteristic_series,
    count_roots,
    find_roots,
    right_half_plane_radius,
    series_check,
    series_coefficients,
    unstable_count,
)
from shaftpad.analysis.stability.linearised import (
    LINEARISED_MODE,
    T_STATIONARY,
    dae_eigenvalues,
    perturbed_run,
    stationary_dae_state,
)
from shaftpad.analysis.stability.rootfinding import ContourError, rectangle, winding_number
from shaftpad.analysis.stability.stationary import C_MAX, NO_STATE, classify, stationary_states
from shaftpad.cli import main
from shaftpad.fv.dae import Layout
from shaftpad.model.parameters import ParameterError, Parameters

PAPER = Parameters(k_z=0.0)  # ε = a_M = Bi = 1, γ = 20, h = 0.05, ω̃ = 0.1, m0 = 0.5
#: one parameter set per case of the paper's classification (Section 3, after (25))
CASES = {
    1: dict(m0=0.5, gamma=0.5),    # m0 > F0, small γ: one state on the rising branch
    2: dict(m0=0.25, gamma=0.1),   # F_min < m0 < F0, small γ: stick + two sliding states
    3: dict(m0=0.1, gamma=1.0),    # m0 < F_min: the stick state only
    4: dict(m0=0.5, gamma=20.0),   # the paper's case: one state on the falling branch
}
BOX = Box(-0.5, 1.0, 2.0)


@pytest.fixture(scope="module")
def paper_state():
    (st,) = stationary_states(PAPER)
    return st


@pytest.fixture(scope="module")
def paper_roots(paper_state):
    return find_roots(paper_state, PAPER, BOX)


# --- stationary states ---------------------------------------------------------------------


def test_paper_stationary_state(paper_state):
    # reference values to 4 significant digits (docs/model.md): half a unit of the last digit
    assert paper_state.omega == pytest.approx(0.2229, abs=5e-5)
    assert paper_state.p == pytest.approx(2.115, abs=5e-4)
    assert paper_state.theta == pytest.approx(4.229, abs=5e-4)
    assert paper_state.phi2 == pytest.approx(PAPER.epsilon * PAPER.m0)
    assert paper_state.kind == "slip" and paper_state.slope < 0.0


@pytest.mark.parametrize("kw", list(CASES.values()) + [dict(m0=0.3, gamma=3.0),
                                                       dict(m0=0.9, gamma=40.0, Bi=0.2)])
def test_states_solve_25_and_none_missed(kw):
    """Each state solves (25); a sign scan of (25) on a fine grid finds no other root."""
    pr = PAPER.replace(**kw)
    states = stationary_states(pr)
    c = pr.gamma * pr.m0 / (2 * pr.Bi)

    def g(x):  # (25) times (1 + c ω), with the regularised law (23)
        from shaftpad.model.friction import RegularizedFriction
        return RegularizedFriction(pr).coefficient(x) * (1 + c * x) - pr.m0

    for st in states:
        assert abs(g(st.omega)) < 1e-10
        # (24): p = 1/(1 − ν), θ = 2p, and λ = F p = m0
        assert st.p * (1 - st.nu) == pytest.approx(1.0)
        assert st.theta == pytest.approx(2 * st.p)
    # independent scan: sign changes of (25) on a log grid in the stick layer and a fine
    # linear grid on the slip branch (the states are simple roots there)
    grid = np.concatenate([np.geomspace(1e-9, pr.eps0, 4000), np.linspace(pr.eps0, 5.0, 200001)])
    vals = g(grid)
    n_changes = int(np.count_nonzero(np.sign(vals[1:]) != np.sign(vals[:-1])))
    assert len(states) == n_changes


def test_stick_state_matches_paper_estimate():
    """Third case: ω1 ≈ ε0 m0 / (2F0), F′(ω1) ≈ 2F0/ε0 (paper, after (25))."""
    pr = PAPER.replace(m0=0.05, gamma=1.0)
    (st,) = stationary_states(pr)
    estimate = pr.eps0 * pr.m0 / (2 * pr.F0)
    # the estimate drops the |ω|/ε0 term of (23): relative error of order ω/ε0
    assert st.kind == "stick"
    assert abs(st.omega / estimate - 1) < 1.5 * st.omega / pr.eps0
    assert abs(st.slope / (2 * pr.F0 / pr.eps0) - 1) < 2.5 * st.omega / pr.eps0


@pytest.mark.parametrize("case", sorted(CASES))
def test_four_cases(case):
    states = stationary_states(PAPER.replace(**CASES[case]))
    assert classify(states) == case
    kinds = [(s.kind, s.slope > 0) for s in states]
    expected = {1: [("slip", True)], 2: [("stick", True), ("slip", False), ("slip", True)],
                3: [("stick", True)], 4: [("slip", False)]}[case]
    assert kinds == expected


def test_negative_m0_refused():
    with pytest.raises(ParameterError, match="'m0'"):
        stationary_states(PAPER.replace(m0=-0.1))


# --- roots of (26) and the series (27) ------------------------------------------------------


def test_paper_roots_and_period(paper_roots):
    upper = [z for z in paper_roots if z.imag > 0]
    assert len(paper_roots) == 4 and len(upper) == 2
    # printed to 4 digits in docs/model.md: within half a unit of the last one
    assert upper[0] == pytest.approx(0.2336 + 0.2595j, abs=7e-5)
    assert upper[1] == pytest.approx(0.2112 + 0.8942j, abs=7e-5)
    assert 2 * math.pi / upper[0].imag == pytest.approx(24.2, abs=0.05)


def test_characteristic_derivative_and_series(paper_state):
    """D′ against a central difference; the series (27) against (26) itself."""
    for s0 in (0.3 + 0.4j, -0.2 + 1.5j, 2.0 - 0.3j):
        D, Dp = characteristic(s0, paper_state, PAPER, derivative=True)
        h = 1e-6
        fd = (characteristic(s0 + h, paper_state, PAPER) * _unscale(s0 + h, 0.1)
              - characteristic(s0 - h, paper_state, PAPER) * _unscale(s0 - h, 0.1)) / (2 * h)
        # central difference error ~ h² |D‴| plus round-off ~ 1e-16 |D| / h
        assert Dp * _unscale(s0, 0.1) == pytest.approx(fd, rel=1e-7)
        unscaled = D * _unscale(s0, 0.1)
        assert characteristic_series(s0, paper_state, PAPER) == pytest.approx(unscaled,
                                                                                rel=1e-12)


def test_series_coefficients_as_printed(paper_state):
    """b_1 and b_2 from the formulas printed under (27); b_0 with c_0 = Bi(β2 + νβ1)."""
    pr, st = PAPER, paper_state
    Bi, nu, b1, b2, p, w, h, eps, aM = (pr.Bi, st.nu, st.beta1, st.slope, st.p,
                                        pr.omega_tilde, pr.h, pr.epsilon, pr.a_M)
    b = series_coefficients(st, pr, order=4)
    c0 = Bi * (b2 + nu * b1)
    c1 = (2 * (2 + Bi) * b2 + Bi * nu * b1) / 8 + 2 * h * w * Bi * (b2 + nu * b1)
    d0 = Bi * (1 - nu)
    d1 = 0.5 + Bi * (0.25 - 0.125 * nu + w * p * eps * (b2 + nu * b1) + 2 * h * w * (1 - nu))
    dm = [(Bi + 2 * m) / (4**m * math.factorial(m) ** 2) for m in range(3)]
    dm2 = [1 / (2 ** (2 * m + 1) * math.factorial(m) * math.factorial(m + 1)) for m in range(3)]
    c2 = ((dm[2] + 2 * h * w * dm[1] + w * w * dm[0]) * b2
          + 2 * Bi * nu * (dm2[2] + 2 * h * w * dm2[1] + w * w * dm2[0]) * b1)
    assert b[0] == pytest.approx(aM * p * c0, rel=1e-13)
    assert b[1] == pytest.approx(w * d0 + aM * p * c1, rel=1e-13)
    assert b[2] == pytest.approx(w * d1 + aM * p * c2, rel=1e-13)


@pytest.mark.parametrize("case,box", [(4, (-0.5, 1.0, 2.0)), (4, (-3.0, 0.5, 5.0)),
                                      (1, (-1.0, 1.0, 3.0)), (2, (-1.0, 1.0, 3.0)),
                                      (3, (-2.0, 0.5, 1.0))])
def test_count_equals_roots_found(case, box):
    """Argument principle count = roots found = eigenvalues of the fine linearised DAE."""
    pr = PAPER.replace(**CASES[case])
    b = Box(*box)
    for st in stationary_states(pr):
        n = count_roots(st, pr, b)
        roots = find_roots(st, pr, b)
        assert roots.size == n
        for z in roots:
            D, Dp = characteristic(z, st, pr, derivative=True)
            assert abs(D / Dp) < 1e-10 * max(1.0, abs(z))  # a Newton step from z is tiny
        assert np.min(np.abs(np.subtract.outer(roots, roots)) + np.eye(n) * 1e9,
                      initial=1e9) > 1e-8
        assert series_check(st, pr, roots) < 1e-9
        # the linearised DAE at 80 cells: its eigenvalues in the box (none on the edge)
        ev = dae_eigenvalues(pr, st, 80)
        inside = (ev.real > b.re_min) & (ev.real < b.re_max) & (np.abs(ev.imag) < b.im_max)
        assert int(inside.sum()) == n


@pytest.mark.parametrize("case", sorted(CASES))
def test_right_half_plane_count_matches_dae(case):
    """Unstable roots of (26) (argument principle on [0, R] × [−R, R]) = eigenvalues of the
    linearised DAE with Re s > 0 (all of them: the DAE pencil is finite)."""
    pr = PAPER.replace(**CASES[case])
    for st in stationary_states(pr):
        ev = dae_eigenvalues(pr, st, 40)
        assert unstable_count(st, pr) == int(np.count_nonzero(ev.real > 0))


@pytest.mark.parametrize("case", sorted(CASES))
def test_the_half_contour_counts_as_the_whole(case):
    """D is real on the real axis, so sampling the upper half of a symmetric rectangle
    counts what the whole contour counts, on rectangles that hold roots and on ones that
    do not."""
    pr = PAPER.replace(**CASES[case])
    for st in stationary_states(pr):
        def f(s, st=st):
            return characteristic(s, st, pr)

        for box in ((0.0, 3.0, 3.0), (-0.5, 1.0, 2.0), (-3.0, 0.5, 5.0), (0.1, 0.2, 0.3)):
            corners = rectangle(box[0], box[1], -box[2], box[2])
            whole = winding_number(f, corners, pr.omega_tilde)
            assert winding_number(f, corners, pr.omega_tilde, real_on_real_axis=True) == whole


def test_the_half_contour_on_a_polynomial():
    """(s − 1 ∓ 2i)(s + 0.5)(s − 4): three roots in [−1, 2] × [−3, 3], one more with x1 = 5;
    a rectangle not symmetric about the real axis is refused."""
    def f(s):
        return (s * s - 2.0 * s + 5.0) * (s + 0.5) * (s - 4.0)

    for x1, n in ((2.0, 3), (5.0, 4)):
        corners = rectangle(-1.0, x1, -3.0, 3.0)
        assert winding_number(f, corners) == n
        assert winding_number(f, corners, real_on_real_axis=True) == n
    with pytest.raises(ValueError, match="symmetric about the real axis"):
        winding_number(f, rectangle(-1.0, 2.0, -3.0, 2.0), real_on_real_axis=True)


def test_stick_state_root_is_the_stick_oscillator():
    """β2 = F′ ≈ 2F0/ε0 → ∞ leaves the oscillator of inertia 1 + ε/a_M (docs/model.md: 8.89)."""
    pr = PAPER.replace(**CASES[3])
    (st,) = stationary_states(pr)
    roots = find_roots(st, pr, Box(-0.5, 0.5, 1.0))
    z = roots[np.argmax(roots.imag)]
    k = 1 + pr.epsilon / pr.a_M
    exact = complex(-pr.h / k, math.sqrt(1 / k - (pr.h / k) ** 2))
    assert abs(z - exact) < 1e-3  # the O(1/β2) = O(1e-4) correction
    assert unstable_count(st, pr) == 0


# --- the linearised finite-volume DAE ------------------------------------------------------


def test_stationary_state_is_exact_equilibrium_of_the_dae(paper_state):
    dae, y, yp = stationary_dae_state(PAPER, paper_state, 20)
    res = np.empty_like(y)
    assert dae.mode is LINEARISED_MODE
    dae.residual(T_STATIONARY, y, yp, res)
    heat = dae.heat
    # only round-off: the boundary row sums c_s θ_s + c_N θ_N + c_{N−1} θ_{N−1} (large c's)
    scale = (abs(heat.c_s) + abs(heat.c_N) + abs(heat.c_Nm1) + PAPER.Bi) * paper_state.theta
    assert np.max(np.abs(res)) < 16 * np.finfo(float).eps * scale


def test_dae_eigenvalues_converge_second_order(paper_state, paper_roots):
    targets = paper_roots[paper_roots.imag > 0]
    errors = []
    for n in (10, 20, 40, 80):
        ev = dae_eigenvalues(PAPER, paper_state, n)
        errors.append(np.abs(nearest(ev, targets) - targets))
    errors = np.array(errors)
    order = np.log2(errors[:-1] / errors[1:])
    # the FV scheme (heat.py) is second order in space: rates near 2 on every doubling
    assert np.all(order > 1.9) and np.all(order < 2.2)
    assert np.all(errors[-1] < 2e-5)


def nearest(values: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """For each target, the element of ``values`` closest to it."""
    return np.array([values[np.argmin(np.abs(values - t))] for t in np.atleast_1d(targets)])


def prony_exponents(x: np.ndarray, dt: float) -> np.ndarray:
    """Exponents of x[k] = Σ c_j exp(s_j k dt), j = 1, 2, by linear prediction (Prony)."""
    A = np.column_stack([x[:-2], x[1:-1]])
    c, *_ = np.linalg.lstsq(A, x[2:], rcond=None)
    z = np.roots([1.0, -c[1], -c[0]]).astype(complex)
    return np.log(z) / dt


def test_perturbed_run_grows_at_re_s1(paper_state, paper_roots):
    """The nonlinear FV DAE from the state plus 1e-6 × the s1 eigenvector: slip throughout,
    the perturbation of w grows at Re s1 and turns at Im s1 (within 5 %)."""
    dt = 0.1
    times = np.arange(0.0, 40.0 + dt / 2, dt)
    Y = perturbed_run(PAPER, paper_state, times, amplitude=1e-6)
    w = Y[:, Layout.w]  # (the slip velocity's position is the same on every mesh)
    assert np.all(w > 0)
    s = prony_exponents(w - paper_state.omega, dt)
    s = s[np.argmax(s.imag)]
    s1 = paper_roots[0]
    assert abs(s.real / s1.real - 1) < 0.05
    assert abs(s.imag / s1.imag - 1) < 0.05


# --- the command line ----------------------------------------------------------------------


def test_cli_json_schema(capsys):
    assert main(["stability", "--set", "k_z=0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"case", "stationary"} and out["case"] == 4
    (st,) = out["stationary"]
    assert set(st) == {"omega", "p", "theta", "phi2", "stable", "roots"}
    assert st["stable"] is False
    roots = st["roots"]
    assert all(im >= 0 for _, im in roots)
    assert [r for r, _ in roots] == sorted((r for r, _ in roots), reverse=True)
    assert roots[0] == pytest.approx([0.2336, 0.2595], abs=7e-5)


def test_cli_table_and_bad_box(capsys, cases_dir):
    assert main(["stability", str(cases_dir / "acceleration.toml"), "--set", "m0=0.25",
                 "--set", "gamma=0.1", "--box=-1,1,3"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("case 2") and "stick" in text and "8.891" in text
    assert main(["stability", "--box", "1,0,1"]) == 2
    assert "RE_MAX" in capsys.readouterr().err
    assert main(["stability", "--box", "a,b"]) == 2


# --- the map ---------------------------------------------------------------------------------


def test_map_small_grid(tmp_path):
    from shaftpad.analysis.stability.stability_map import compute_map
    from shaftpad.io.dataset import write_netcdf
    from shaftpad.plots.stability_map import map_figure, stability_map_figure

    m0 = [CASES[c]["m0"] for c in (3, 2, 1)]
    ds = compute_map(PAPER, m0, [0.1, 20.0])
    for i, m in enumerate(m0):
        for j, g in enumerate([0.1, 20.0]):
            states = stationary_states(PAPER.replace(m0=m, gamma=g))
            assert ds.case.values[i, j] == classify(states)
            assert ds.n_states.values[i, j] == len(states)
    assert ds.case.sel(m0=0.5, gamma=20.0) == 4
    assert ds.stick_slip_expected.sel(m0=0.5, gamma=20.0) == 1
    assert ds.stick_slip_expected.sel(m0=0.1, gamma=0.1) == 0
    path = write_netcdf(ds, tmp_path / "map.nc")
    back = xr.load_dataset(path)
    assert back.case.attrs["flag_meanings"].split()[4] == "one_sliding_state_falling_friction"
    assert back.attrs["Bi"] == PAPER.Bi
    _check_map_figure(stability_map_figure(ds), ds)
    png = map_figure(ds, tmp_path / "map.png")
    assert png.read_bytes()[:4] == b"\x89PNG"


def _check_map_figure(fig, ds) -> None:
    """One colour cell per (m0, γ) holding the case of (24)–(25), the five cases named on
    the colour bar, the hatched region the stick–slip flag, the axes named."""
    ax, bar = fig.axes
    (cells,) = ax.collections[:1]
    np.testing.assert_array_equal(np.asarray(cells.get_array()).reshape(ds.case.shape),
                                  ds.case.values)
    assert [t.get_text().split(":")[0] for t in bar.get_yticklabels()] == list("01234")
    # the hatched band [0.5, 1.5] of the flag, and its outline at 0.5
    filled, outline = ax.collections[1:]
    assert list(filled.hatches) == ["//"] and list(filled.levels) == [0.5, 1.5]
    assert list(outline.levels) == [0.5]
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("thermomechanical parameter γ",
                                                  "applied moment m0")
    assert f"Bi = {ds.attrs['Bi']:g}" in ax.get_title()
    assert not ax.get_lines()  # no check runs in this map, so no markers


@pytest.mark.slow
def test_map_agrees_with_simulations():
    """Stick–slip appears in the simulations where the map says no state is stable, and
    steady motion where it says the only state is stable — except at (m0, γ) = (0.6, 12):
    there the sliding state is linearly stable (Re s1 = −0.085) but the run from rest is
    caught by a coexisting stick–slip cycle, which a local analysis cannot see."""
    from shaftpad.analysis.stability.stability_map import (
        DEFAULT_CHECKS,
        VERDICTS,
        add_checks,
        compute_map,
    )

    ds = add_checks(compute_map(PAPER, [0.5], [20.0]), PAPER, DEFAULT_CHECKS)
    for m, g, ok, verdict in zip(ds.check_m0.values, ds.check_gamma.values,
                                 ds.check_agrees.values, ds.check_verdict.values, strict=True):
        if (m, g) == (0.6, 12.0):
            assert not ok and VERDICTS[verdict] == "stick_slip"
        else:
            assert ok, (m, g, VERDICTS[verdict])


# --- answers at the edges of the analysis --------------------------------------------------


def test_no_stationary_state_is_a_result(capsys):
    """F ≡ 0 cannot balance m0 = 0.5 at any speed: case 0, no state, exit 0."""
    no_friction = dict(F0=0.0, alpha=0.0, beta=0.0)
    assert stationary_states(PAPER.replace(**no_friction)) == []
    assert classify([]) == NO_STATE == 0
    argv = ["stability"] + [a for k in no_friction for a in ("--set", f"{k}=0")]
    assert main(argv + ["--json"]) == 0
    assert json.loads(capsys.readouterr().out) == {"case": 0, "stationary": []}
    assert main(argv) == 0
    assert capsys.readouterr().out.startswith("case 0: no stationary state")
    # F ≡ 0 and m0 = 0: every speed is stationary, which the analysis refuses by name
    with pytest.raises(ParameterError, match="'F0' = 'alpha' = 'beta' = 0 with 'm0' = 0"):
        stationary_states(PAPER.replace(m0=0.0, **no_friction))


def test_gamma_beyond_the_polynomial_range_is_refused(capsys):
    assert main(["stability", "--set", "gamma=1e300"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "'gamma' = 1e+300" in line and f"<= {C_MAX:g}" in line and "gamma <= 4e+15" in line


def test_stick_state_at_the_gamma_limit():
    """At c = γ m0 / (2Bi) = C_MAX the stick state still solves (25): ω from the leading
    balance (2F0/ε0 − α) ω · c ω = m0, to within its relative corrections ω/ε0 and 1/(cω)."""
    pr = PAPER.replace(gamma=2 * PAPER.Bi * C_MAX / PAPER.m0)
    (st,) = stationary_states(pr)
    w = math.sqrt(pr.m0 / (C_MAX * (2 * pr.F0 / pr.eps0 - pr.alpha)))
    assert st.kind == "stick"
    assert abs(st.omega / w - 1) < 2 * (w / pr.eps0 + 1 / (C_MAX * w))
    assert st.p * (1 - st.nu) == pytest.approx(1.0)


def test_absurd_box_is_refused(capsys):
    assert main(["stability", "--box=-1e300,1e300,1e300"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "--box" in line and f"[-{BOX_LIMIT:g}, {BOX_LIMIT:g}]" in line
    Box(-BOX_LIMIT, BOX_LIMIT, BOX_LIMIT)  # the limit itself is allowed
    with pytest.raises(ParameterError, match="--box"):
        Box(-0.5, 1.0, BOX_LIMIT * 1.0001)


def test_contour_beyond_the_radius_limit_fails_in_one_line(capsys):
    """γ = 1e11: the stick state's bound R of (26) exceeds RADIUS_LIMIT, so its unstable roots
    are not counted (at R = 5.2e7 the count came out 2 where the stick oscillator is stable)."""
    pr = PAPER.replace(gamma=1e11)
    (st,) = stationary_states(pr)
    assert right_half_plane_radius(st, pr) > RADIUS_LIMIT
    with pytest.raises(ContourError, match=re.escape(f"beyond the {RADIUS_LIMIT:g}")):
        unstable_count(st, pr)
    assert main(["stability", "--set", "gamma=1e11", "--set", "k_z=0"]) == 1
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("shaftpad stability: failed:") and "stick state" in line


def test_map_point_without_state():
    from shaftpad.analysis.stability.stability_map import compute_map

    ds = compute_map(PAPER.replace(F0=0.0, alpha=0.0, beta=0.0), [0.5], [1.0])
    assert ds.case.item() == 0 and ds.n_states.item() == 0
    assert ds.stick_slip_expected.item() == 0  # no state is not a self-excited vibration
    assert ds.case.attrs["flag_meanings"].split()[0] == "no_stationary_state"
