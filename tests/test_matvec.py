"""The residuals' in-place CSR product: SciPy's compiled kernel and its public fallback."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

import shaftpad
from shaftpad.fv.dae import ShaftPadDAE
from shaftpad.fv.matvec import COMPILED_KERNEL, CSRProduct
from shaftpad.model.modes import Mode


def test_compiled_kernel_is_available():
    """The fast path is the one the residuals take on the supported SciPy releases."""
    assert COMPILED_KERNEL


@pytest.mark.parametrize("compiled", [True, False])
def test_product_equals_scipy_and_overwrites_out(compiled):
    """A x into an array full of garbage equals SciPy's A @ x to round-off (the kernel
    accumulates, so ``out`` must be cleared first); duplicate entries are summed."""
    rng = np.random.default_rng(3)
    A = sp.random(300, 300, density=0.03, random_state=rng, format="coo")
    A = sp.coo_matrix((np.r_[A.data, 1.5], (np.r_[A.row, 7], np.r_[A.col, 7])), A.shape)
    x = rng.normal(size=300)
    out = np.full(300, np.nan)
    product = CSRProduct(A, compiled=compiled)
    product(x, out)
    np.testing.assert_allclose(out, A.tocsr() @ x, rtol=1e-14, atol=1e-14)
    product(x, out)  # a second call on the result: no accumulation
    np.testing.assert_allclose(out, A.tocsr() @ x, rtol=1e-14, atol=1e-14)


def test_product_into_a_strided_array():
    """A strided ``out`` (which the compiled kernel would fill through a hidden copy) and
    an integer x still give A x."""
    rng = np.random.default_rng(4)
    A = sp.random(40, 40, density=0.1, random_state=rng, format="csr")
    x = rng.normal(size=80)[::2]
    out = np.zeros(80)[::2]
    CSRProduct(A)(x, out)
    np.testing.assert_allclose(out, A @ x, rtol=1e-14, atol=1e-14)
    ints = np.arange(40)
    out = np.empty(40)
    CSRProduct(A)(ints, out)
    np.testing.assert_allclose(out, A @ ints, rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize("mode", [Mode.SLIP_FORWARD, Mode.STICK, Mode.SEPARATED])
def test_sparse_residual_equals_dense_residual(mode):
    """Above the dense limit the DAE's residual takes the CSR product: it equals the dense
    matrix's residual on the same state to round-off."""
    params = shaftpad.Parameters(n_cells=150, m0=0.6, k_z=0.05)
    sparse = ShaftPadDAE(params)
    dense = ShaftPadDAE(params, dense_product=True)
    assert not sparse._A_dense and dense._A_dense
    rng = np.random.default_rng(int(mode))
    y = rng.normal(size=sparse.layout.size)
    yp = rng.normal(size=sparse.layout.size)
    r_sparse, r_dense = np.empty(y.size), np.empty(y.size)
    for dae, res in ((sparse, r_sparse), (dense, r_dense)):
        dae.mode = mode
        dae.residual(1.7, y, yp, res)
    scale = np.abs(r_dense).max()
    np.testing.assert_allclose(r_sparse, r_dense, rtol=0, atol=1e-13 * scale)
