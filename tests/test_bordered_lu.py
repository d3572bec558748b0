"""The bordered LU of the compiled backend (shaftpad.fv.compiled.bordered): its storage holds
the DAE's Newton matrix entry for entry, its solves are backward stable, it reports a
singular matrix, and runs with it take IDA's steps and switch times of the dense LU."""

from __future__ import annotations

import numpy as np
import pytest

import shaftpad
from shaftpad.fv.compiled import bordered, kernels
from shaftpad.fv.compiled.backend import unavailable
from shaftpad.fv.compiled.layout import BORDER, THETA0, bordered_size
from shaftpad.fv.compiled.pack import pack
from shaftpad.fv.dae import ShaftPadDAE
from shaftpad.fv.driver import FVIntegrator
from shaftpad.fv.linsolve import LINEAR_SOLVERS
from shaftpad.model.modes import Mode
from test_compiled_kernels import CASES, CJ, T, build, case_id, random_states

ULP = np.finfo(float).eps

needs_compiled = pytest.mark.skipif(unavailable() is not None,
                                    reason=f"compiled backend unavailable: {unavailable()}")


def matrices(dae: ShaftPadDAE, data: np.ndarray, y: np.ndarray, yp: np.ndarray, cj: float
             ) -> tuple[np.ndarray, np.ndarray]:
    """(the dense Newton matrix A of jac_dense, the bordered storage of jac_bordered)."""
    size = dae.layout.size
    J = np.zeros((size, size))
    kernels.jac_dense(T, cj, y, yp, J, data)
    M = np.full((1, bordered_size(dae.mesh.n_cells)), np.nan)  # jac_bordered zeroes it
    kernels.jac_bordered(T, cj, y, yp, M, data)
    return J.T, M


@pytest.mark.parametrize("n_cells", [3, 20, 150])
@pytest.mark.parametrize("case", CASES, ids=case_id)
def test_storage_holds_the_dense_jacobian(case, n_cells):
    """Every entry of jac_dense's matrix sits at bordered.index in jac_bordered's storage,
    bit for bit (the same kernel writes both), and the storage holds nothing else."""
    dae, _, data = build(*case[:2], n_cells, "dense", case[2])
    for y, yp in random_states(dae, case[2], np.random.default_rng(n_cells)):
        A, M = matrices(dae, data, y, yp, CJ)
        rows, cols = np.nonzero(A)
        theta0 = int(data[THETA0])
        places = [bordered.index(r, c, n_cells, theta0)
                  for r, c in zip(rows, cols, strict=True)]
        assert np.array_equal(M[0, places], A[rows, cols])
        assert np.count_nonzero(M) == rows.size
        assert A.shape[0] == n_cells + BORDER


@pytest.mark.parametrize("cj", [1e-2, 2.5, 1e4])
@pytest.mark.parametrize("n_cells", [3, 40, 161])
@pytest.mark.parametrize("case", CASES, ids=case_id)
def test_solve_is_backward_stable(case, n_cells, cj):
    """x = A⁻¹ b from factor and solve: the residual ‖A x − b‖∞ is within 10 N ulps of
    ‖A‖∞ ‖x‖∞ (a backward-stable solve: no pivot grows, T being diagonally dominant and S
    pivoted), and x agrees with numpy's LU to cond(A) times that."""
    dae, _, data = build(*case[:2], n_cells, "dense", case[2])
    rng = np.random.default_rng(n_cells + int(cj))
    y, yp = next(random_states(dae, case[2], rng))
    A, M = matrices(dae, data, y, yp, cj)
    assert bordered.factor(M[0], n_cells) == 0
    b = rng.normal(size=A.shape[0])
    x = np.full(b.size, np.nan)
    bordered.solve(M[0], n_cells, int(data[THETA0]), b, x)
    scale = 10 * A.shape[0] * ULP * np.abs(A).sum(axis=1).max() * np.abs(x).max()
    assert np.abs(A @ x - b).max() <= scale
    expected = np.linalg.solve(A, b)
    assert np.abs(x - expected).max() <= np.linalg.cond(A, np.inf) * scale


def test_a_singular_matrix_is_reported():
    """A zero pivot of the cells' block, or a singular Schur complement, returns 1 (IDA
    then retries with a smaller step) instead of dividing by zero."""
    n = 5
    M = np.zeros(bordered_size(n))
    assert bordered.factor(M, n) == 1
    M[n:2 * n] = 1.0  # T = I, D = 0: S = D − C T⁻¹ B = 0
    assert bordered.factor(M, n) == 1
    d0 = 3 * n + 2 * BORDER * n
    M[n:2 * n] = 1.0
    M[d0:d0 + BORDER * BORDER] = np.eye(BORDER).ravel()
    assert bordered.factor(M, n) == 0


#: the runs' ends: braking_wear's 13th switch (τ = 33.2, a slow stick-to-slip crossing)
#: amplifies round-off to 3e-8 in its time, as between the two backends; it stops before
T_END = {"acceleration": 40.0, "braking_wear": 30.0}


@needs_compiled
@pytest.mark.parametrize("case", list(T_END))
@pytest.mark.parametrize("n_cells", [40, 200])
def test_runs_take_the_dense_lus_steps(cases_dir, case, n_cells):
    """The default compiled run (bordered LU) and the compiled run forced to IDA's dense LU
    integrate the same DAE with the same error test: the same steps, and switch times
    within 1e-8, the bound the two backends keep (the factorisations' round-off, amplified
    by slow crossings: measured 1.3e-9 at most)."""
    params = shaftpad.load_case(cases_dir / f"{case}.toml", n_cells=n_cells,
                                t_end=T_END[case])
    runs = {}
    for kind in ("bordered", "dense"):
        integ = FVIntegrator(params, linear_solver=kind, backend="compiled")
        runs[kind] = integ.run(integ.model.rest_state(n_cells))
        assert runs[kind].info["linear_solver"] == LINEAR_SOLVERS[kind]
    a, b = runs["bordered"], runs["dense"]
    assert a.counters["n_steps"] == b.counters["n_steps"]
    assert [e[1:] for e in a.events] == [e[1:] for e in b.events]
    assert len(a.events) >= 3
    np.testing.assert_allclose([e[0] for e in a.events], [e[0] for e in b.events],
                               rtol=0, atol=1e-8)


@needs_compiled
def test_the_compiled_route_uses_the_bordered_lu_unless_told():
    """A compiled run names the bordered LU; a Python run, and a forced one, name their
    own; the bordered LU asked of the Python route is refused in one line."""
    params = shaftpad.Parameters(n_cells=12, t_end=1.0)
    for backend, solver, expected in [("compiled", None, "bordered"),
                                      ("python", None, "dense"),
                                      ("compiled", "band", "band"),
                                      ("auto", "bordered", "bordered")]:
        integ = FVIntegrator(params, linear_solver=solver, backend=backend)
        result = integ.run(integ.model.rest_state(12))
        assert result.info["linear_solver"] == LINEAR_SOLVERS[expected], (backend, solver)
    with pytest.raises(ValueError, match="'bordered' runs on the compiled backend only"):
        FVIntegrator(params, linear_solver="bordered", backend="python")


def test_storage_size_is_linear_in_the_cells():
    """3N + 2·8·N + 8² + 4·8 numbers: 19 N + 96, no N² or N × bandwidth array."""
    for n in (1, 40, 2560):
        assert bordered_size(n) == 19 * n + 96
    dae = ShaftPadDAE(shaftpad.Parameters(n_cells=7))
    data = pack(dae, Mode.STICK)
    assert dae.layout.size == 7 + BORDER and int(data[THETA0]) == 5
