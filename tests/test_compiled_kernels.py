"""The numba kernels of the compiled FV backend against the Python route's DAE.

The kernels (:mod:`shaftpad.fv.compiled.kernels`) are called directly here, on random
states in every mode, friction law and wear law, in the dense layout (y, 3 and 20 cells)
and the band layout (z of :class:`BandedSystem`, 150 cells): residual, root functions and
Jacobian must be those of :class:`ShaftPadDAE` / :class:`BandedSystem`.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import shaftpad
from shaftpad.fv.banded import BandedSystem
from shaftpad.fv.compiled import kernels
from shaftpad.fv.compiled.pack import N_ROOTS, pack, positions, set_mode, set_section
from shaftpad.fv.dae import PHI2, UZ, ShaftPadDAE, W
from shaftpad.model import formulas
from shaftpad.model.hybrid import SLOTS
from shaftpad.model.modes import Mode
from shaftpad.model.run import RUNAWAY_PRESSURE

#: wear laws: Archard's (18); (4) with every term (κ > 0, m, n ≠ 1); m ≠ 1 with n = 1, κ = 0
WEAR_LAWS = {"archard": {}, "general": dict(wear_m=1.5, wear_n=2.0, wear_kappa=0.8, k_z=0.3),
             "speed_only": dict(wear_m=2.0, k_z=0.2)}
#: friction laws; the band ε0 = 0.5 puts about half of the random w inside |w| < ε0
FRICTION = {"hybrid": {}, "regularized": dict(friction="regularized", eps0=0.5)}
#: (cells, layout): the dense layout at 3 and 20 cells, the band layout at 150
GRIDS = [(3, "dense"), (20, "dense"), (150, "band")]
CASES = [(f, w, mode) for f in FRICTION for w in WEAR_LAWS
         for mode in (list(Mode) if f == "hybrid" else [Mode.SEPARATED, Mode.SLIP_FORWARD])]
#: the random states per case
DRAWS = 4
T, CJ = 0.37, 2.5
ULP = np.finfo(float).eps


def case_id(case) -> str:
    friction, wear, mode = case
    return f"{friction}-{wear}-{mode.label}"


def build(friction: str, wear: str, n_cells: int, layout: str, mode: Mode):
    """(dae, system acting on the kernels' unknowns or None, data) in ``mode``."""
    params = shaftpad.Parameters(n_cells=n_cells, m0=0.7, **FRICTION[friction],
                                 **WEAR_LAWS[wear])
    dae = ShaftPadDAE(params)
    dae.mode = mode
    system = BandedSystem(dae) if layout == "band" else None
    return dae, system, pack(system if system is not None else dae, mode)


def random_states(dae: ShaftPadDAE, mode: Mode, rng):
    """(y, ẏ) draws: O(1) values, p of either sign, w of the mode's sign and near 0."""
    for draw in range(DRAWS):
        y = rng.normal(size=dae.layout.size)
        yp = rng.normal(size=dae.layout.size)
        if mode is Mode.SLIP_FORWARD:
            y[W] = abs(y[W])
        elif mode is Mode.SLIP_BACKWARD:
            y[W] = -abs(y[W])
        if draw == 0:
            y[W] *= 1e-3  # deep inside the regularised band, w → 0 of the wear law
        yield y, yp


def residual_terms(dae: ShaftPadDAE, y: np.ndarray, yp: np.ndarray) -> np.ndarray:
    """The size of each residual row's terms: |∂F/∂y| |y| + |ẏ| + the forcing F(τ, 0, 0).

    Both routes add the same terms in other orders, so they agree to a few ulps of this;
    the thin outer cells' ω̃/V_i makes it far larger than the residual itself there."""
    forcing = np.empty(y.size)
    dae.residual(T, np.zeros(y.size), np.zeros(y.size), forcing)
    return abs(dae.jacobian_matrix(T, y, 0.0)) @ np.abs(y) + np.abs(yp) + np.abs(forcing)


def assert_same_rows(got: np.ndarray, expected: np.ndarray, terms: np.ndarray) -> None:
    """Rows equal to 8 ulps of their terms (the same sums, in another order)."""
    excess = np.abs(got - expected) - 8 * ULP * terms
    assert np.all(excess <= 0.0), f"rows {np.flatnonzero(excess > 0)} differ"


def band_to_full(B: np.ndarray, mu: int, ml: int) -> np.ndarray:
    """The full matrix of SUNBandMatrix storage B[j, i − j + smu], smu = mu + ml."""
    n = B.shape[0]
    full = np.zeros((n, n))
    for j in range(n):
        for i in range(max(0, j - mu), min(n, j + ml + 1)):
            full[i, j] = B[j, i - j + mu + ml]
    return full


@pytest.mark.parametrize("grid", GRIDS, ids=[f"{n}-{lay}" for n, lay in GRIDS])
@pytest.mark.parametrize("case", CASES, ids=case_id)
def test_residual_is_the_python_routes(case, grid):
    """The kernel's F(τ, y, ẏ) equals ShaftPadDAE.residual (BandedSystem.residual in the
    band layout) to 8 ulps of each row's terms: the same sums in another order."""
    friction, wear, mode = case
    dae, system, data = build(friction, wear, *grid, mode)
    rng = np.random.default_rng(len(case_id(case)) + grid[0])
    for y, yp in random_states(dae, mode, rng):
        terms = residual_terms(dae, y, yp)
        if system is None:
            u, up, expected = y, yp, np.empty(y.size)
            dae.residual(T, y, yp, expected)
        else:
            u, up = system.to_z(y, yp)
            u[system.pos_s] *= 1.0 + 1e-3 * rng.normal(size=system.pos_s.size)  # S_k ≠ Σ
            expected = np.empty(u.size)
            system.residual(T, u, up, expected)
        got = np.full(u.size, np.nan)
        kernels.residual(T, u, up, got, data)
        if system is None:
            assert_same_rows(got, expected, terms)
        else:
            assert_same_rows(got[system.pos_y], expected[system.pos_y], terms)
            # S_k − S_(k−1) − Σ_(block k) V_i θ_i: its terms are below 2 S_k(|θ|) + |S_k|
            sums = np.abs(u[system.pos_s])
            bound = 2.0 * system.to_z(np.abs(y), yp)[0][system.pos_s] + sums
            assert_same_rows(got[system.pos_s], expected[system.pos_s], bound)


@pytest.mark.parametrize("grid", GRIDS, ids=[f"{n}-{lay}" for n, lay in GRIDS])
@pytest.mark.parametrize("case", CASES, ids=case_id)
def test_jacobian_is_the_python_routes(case, grid):
    """The kernel's ∂F/∂y + cj ∂F/∂ẏ equals ShaftPadDAE's analytic Jacobian (dense, entry
    for entry in J[column, row]) or BandedSystem's (band storage), to 2 ulps: the same
    formulas, compiled."""
    friction, wear, mode = case
    dae, system, data = build(friction, wear, *grid, mode)
    rng = np.random.default_rng(7 + grid[0])
    for y, yp in random_states(dae, mode, rng):
        if system is None:
            expected = dae.jacobian_matrix(T, y, CJ).toarray()
            J = np.zeros((y.size, y.size))
            kernels.jac_dense(T, CJ, y, yp, J, data)
            got = J.T
        else:
            z, zp = system.to_z(y, yp)
            expected = np.zeros((z.size, z.size))
            expected[system._jac_rows, system._jac_cols] = system.jacobian_values(T, z, CJ)
            mu, ml = system.uband, system.lband
            B = np.zeros((z.size, 2 * ml + mu + 1))
            kernels.jac_band(T, CJ, z, zp, B, mu + ml, data)
            got = band_to_full(B, mu, ml)
        np.testing.assert_allclose(got, expected, rtol=4 * ULP, atol=0.0)


@pytest.mark.parametrize("case", CASES, ids=case_id)
def test_jacobian_is_the_derivative_of_the_kernel_residual(case):
    """J of jac_dense against central differences of the kernel's own residual (error
    O(h²) with h = 1e-6: 1e-6 of the largest entry covers it and the round-off)."""
    friction, wear, mode = case
    dae, _, data = build(friction, wear, 7, "dense", mode)
    y, yp = next(random_states(dae, mode, np.random.default_rng(3)))
    y[W] = 0.8 * (-1.0 if mode is Mode.SLIP_BACKWARD else 1.0)  # off w = 0, ±ε0
    y[dae.layout.p] = 0.9  # off p = 0, where (p⁺)^n has no second derivative
    n = y.size
    J = np.zeros((n, n))
    kernels.jac_dense(T, CJ, y, yp, J, data)
    fd = np.empty((n, n))
    r1, r2 = np.empty(n), np.empty(n)
    for j in range(n):
        e = np.zeros(n)
        e[j] = 1e-6
        kernels.residual(T, y + e, yp + CJ * e, r1, data)
        kernels.residual(T, y - e, yp - CJ * e, r2, data)
        fd[:, j] = (r1 - r2) / 2e-6
    np.testing.assert_allclose(J.T, fd, atol=1e-6 * max(1.0, np.abs(fd).max()))


def driver_section(dae: ShaftPadDAE, rng) -> np.ndarray:
    """A section row over y as the driver builds them (a few named unknowns)."""
    row = np.zeros(dae.layout.size)
    row[[W, PHI2, UZ, dae.layout.theta_s]] = rng.normal(size=4)
    return row


@pytest.mark.parametrize("grid", GRIDS, ids=[f"{n}-{lay}" for n, lay in GRIDS])
@pytest.mark.parametrize("case", CASES, ids=case_id)
def test_roots_are_the_models_switching_values(case, grid):
    """Slots 0–5 are HybridModel.switching_values of the mode (through ShaftPadDAE.events;
    the separated gap Σ V_i θ_i − u_z to 4 ulps of its terms, the rest exact), slot 6 is
    RUNAWAY_PRESSURE − p, slot 7 the section row · y − offset, or −1 without one."""
    friction, wear, mode = case
    dae, system, data = build(friction, wear, *grid, mode)
    rng = np.random.default_rng(11 + grid[0])
    for y, yp in random_states(dae, mode, rng):
        u, up = (y, yp) if system is None else system.to_z(y, yp)
        expected = np.empty(len(SLOTS))
        dae.events(T, y, yp, expected)
        gout = np.full(N_ROOTS, np.nan)
        kernels.roots(T, u, up, gout, data)
        gap_terms = np.abs(y[dae.layout.theta]) @ dae.mesh.volumes + abs(y[UZ])
        np.testing.assert_allclose(gout[:len(SLOTS)], expected, rtol=0.0,
                                   atol=4 * ULP * gap_terms)
        if mode is not Mode.SEPARATED:
            np.testing.assert_array_equal(gout[:len(SLOTS)], expected)
        assert gout[6] == RUNAWAY_PRESSURE - y[dae.layout.p]
        assert gout[7] == -1.0
        row, offset = driver_section(dae, rng), float(rng.normal())
        set_section(data, row, offset, True)
        kernels.roots(T, u, up, gout, data)
        assert math.isclose(gout[7], row @ y - offset, rel_tol=0.0,
                            abs_tol=4 * ULP * (np.abs(row) @ np.abs(y) + abs(offset)))
        set_section(data, None, 0.0, False)


def test_set_mode_switches_the_kernels_mode_in_place():
    """One buffer serves every segment: after set_mode the residual is that of the new
    mode (the stick constraint in stick, λ = F(w) p in slip)."""
    dae, _, data = build("hybrid", "archard", 5, "dense", Mode.SLIP_FORWARD)
    y, yp = next(random_states(dae, Mode.SLIP_FORWARD, np.random.default_rng(5)))
    for mode in (Mode.STICK, Mode.SEPARATED, Mode.SLIP_BACKWARD):
        set_mode(data, mode)
        dae.mode = mode
        got, expected = np.empty(y.size), np.empty(y.size)
        kernels.residual(T, y, yp, got, data)
        dae.residual(T, y, yp, expected)
        assert_same_rows(got, expected, residual_terms(dae, y, yp))


def test_positions_are_the_banded_systems():
    """The kernels' arithmetic places of y's unknowns in z are BandedSystem.pos_y, for
    blocks that divide the cells, leave one cell over, or cover them all."""
    for n, block in ((32, 16), (33, 16), (7, 16), (9, 1), (150, 16)):
        system = BandedSystem(ShaftPadDAE(shaftpad.Parameters(n_cells=n)), block)
        np.testing.assert_array_equal(positions(n, block), system.pos_y)


@pytest.mark.parametrize("block", [1, 5])
def test_band_layout_with_other_blocks(block):
    """The band kernels follow BandedSystem's block size (B = 1: an S after every cell;
    B = 5 with 11 cells: a last block of one cell, whose θ_(N−1) sits before S_2)."""
    dae, _, _ = build("hybrid", "general", 11, "dense", Mode.SLIP_FORWARD)
    system = BandedSystem(dae, block)
    data = pack(system, Mode.SLIP_FORWARD)
    y, yp = next(random_states(dae, Mode.SLIP_FORWARD, np.random.default_rng(9)))
    z, zp = system.to_z(y, yp)
    expected = np.zeros((z.size, z.size))
    expected[system._jac_rows, system._jac_cols] = system.jacobian_values(T, z, CJ)
    mu, ml = system.uband, system.lband
    B = np.zeros((z.size, 2 * ml + mu + 1))
    kernels.jac_band(T, CJ, z, zp, B, mu + ml, data)
    np.testing.assert_allclose(band_to_full(B, mu, ml), expected, rtol=4 * ULP, atol=0.0)
    got, want = np.empty(z.size), np.empty(z.size)
    kernels.residual(T, z, zp, got, data)
    system.residual(T, z, zp, want)
    assert_same_rows(got[system.pos_y], want[system.pos_y], residual_terms(dae, y, yp))


#: random arguments of each formula (floats, in the ranges the model uses)
FORMULA_ARGS = {
    "moment_history": lambda r: (r.uniform(0, 5), r.uniform(0.1, 20)),
    "pad_acceleration": lambda r: (*r.normal(size=3), r.uniform(0, 1), r.uniform(0.1, 2)),
    "slip_acceleration": lambda r: (r.uniform(0, 1), *r.normal(size=3), r.uniform(0.1, 2),
                                    r.normal(), r.uniform(0, 1), r.uniform(0.1, 2)),
    "stick_moment": lambda r: (r.uniform(0, 1), *r.normal(size=2), r.uniform(0.1, 2),
                               r.normal(), r.uniform(0, 1)),
    "stick_force": lambda r: (r.uniform(0, 1), *r.normal(size=2), r.uniform(0.1, 2),
                              r.normal(), r.uniform(0, 1), r.uniform(0.1, 2)),
    "smooth_friction": lambda r: (r.normal(), r.normal(), r.uniform(0, 1)),
    "coefficient_set_valued": lambda r: (r.normal(), float(r.choice([-1, 1])),
                                         r.uniform(0, 1), r.normal(), r.uniform(0, 1)),
    "slope_set_valued": lambda r: (r.normal(), r.normal(), r.uniform(0, 1)),
    "sgn_regularized_scalar": lambda r: (r.normal(), r.uniform(0.1, 2)),
    "coefficient_regularized": lambda r: (r.normal(), r.uniform(0, 1), r.normal(),
                                          r.uniform(0, 1), r.uniform(0.1, 2)),
    "slope_regularized": lambda r: (r.normal(), r.uniform(0, 1), r.normal(),
                                    r.uniform(0, 1), r.uniform(0.1, 2)),
    "is_archard": lambda r: (float(r.choice([1.0, 1.5])), float(r.choice([1.0, 2.0])),
                             float(r.choice([0.0, 0.3]))),
    "wear_speed": lambda r: (bool(r.choice([True, False])), r.normal(), r.normal(),
                             r.normal(), r.uniform(0, 1), float(r.choice([1.0, 1.5])),
                             float(r.choice([1.0, 2.5])), float(r.choice([0.0, 0.7]))),
    "wear_rate": lambda r: (bool(r.choice([True, False])), r.normal(), r.normal(),
                            r.normal(), r.uniform(0, 1), float(r.choice([1.0, 1.5])),
                            float(r.choice([1.0, 2.5])), float(r.choice([0.0, 0.7]))),
    "switching_values": lambda r: (int(r.integers(0, 4)), bool(r.choice([True, False])),
                                   *r.normal(size=4), r.uniform(0, 1), r.uniform(0.1, 1),
                                   r.uniform(0, 1e-6)),
    "runaway_value": lambda r: (r.normal() * 1e3,),
}


@pytest.mark.parametrize("name", [n for n in formulas.__all__
                                  if callable(getattr(formulas, n))])
def test_compiled_formulas_are_the_python_ones(name):
    """Each formula compiled by numba returns what the Python function returns, to 4 ulps
    of its terms (numba may expand an integer power into products where Python calls pow;
    the formulas are sums of products of degree ≤ 3 in their arguments, each term below
    3 (1 + max |argument|)³ — or products alone, covered by the relative part)."""
    if name not in FORMULA_ARGS:
        pytest.fail(f"formula {name} has no test arguments")
    python, compiled = getattr(formulas, name), getattr(kernels.formulas, name)
    rng = np.random.default_rng(sum(map(ord, name)))
    for _ in range(50):
        args = FORMULA_ARGS[name](rng)
        want, got = python(*args), compiled(*args)
        terms = 3.0 * (1.0 + max(abs(float(a)) for a in args)) ** 3
        np.testing.assert_allclose(np.array(got, dtype=float), np.array(want, dtype=float),
                                   rtol=4 * ULP, atol=4 * ULP * terms)
