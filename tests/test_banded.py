"""The cumulative-sum banded form of the finite-volume DAE (IDA's band LU)."""

from __future__ import annotations

import numpy as np
import pytest

import shaftpad
from shaftpad.fv.banded import BandedSystem
from shaftpad.fv.dae import ShaftPadDAE, W
from shaftpad.model.modes import Mode

MODES = [Mode.SLIP_FORWARD, Mode.SLIP_BACKWARD, Mode.STICK, Mode.SEPARATED]


def state(dae: ShaftPadDAE, mode: Mode, rng) -> tuple[np.ndarray, np.ndarray]:
    """A consistent (y, ẏ) of ``mode`` from a random state (p > 0, w of the mode's sign)."""
    y = rng.normal(size=dae.layout.size)
    y[dae.layout.theta] = np.abs(y[dae.layout.theta]) + 1.0
    y[W] = {Mode.SLIP_FORWARD: 0.4, Mode.SLIP_BACKWARD: -0.3}.get(mode, 0.0)
    return dae.consistent(0.9, y, mode)


@pytest.mark.parametrize("block", [1, 5, 16])
@pytest.mark.parametrize("mode", MODES)
def test_residual_is_the_dae_residual_in_other_unknowns(mode, block):
    """For z built from y (the cumulative sums of V_i θ_i per block), the banded residual
    holds the DAE's residual at y's positions and 0 in the sum rows, to round-off (1e-13
    of each row's terms); and
    to_y inverts to_z exactly."""
    dae = ShaftPadDAE(shaftpad.Parameters(n_cells=37, m0=0.7, k_z=0.05))
    band = BandedSystem(dae, block)
    rng = np.random.default_rng(block)
    y, yp = state(dae, mode, rng)
    yp = yp + rng.normal(size=yp.size)  # any ẏ: the residual is linear in it
    z, zp = band.to_z(y, yp)
    assert band.size == dae.layout.size + -(-37 // block)
    np.testing.assert_array_equal(band.to_y(z), y)
    ry, rz = np.empty(y.size), np.empty(z.size)
    dae.residual(0.9, y, yp, ry)
    band.residual(0.9, z, zp, rz)
    # round-off is relative to each row's terms (ω̃/V_i is large in the thin outer cells)
    terms = abs(dae.jacobian_matrix(0.9, y, 0.0)) @ np.abs(y) + np.abs(yp) + 1.0
    assert np.all(np.abs(band.to_y(rz) - ry) <= 1e-13 * terms)
    assert np.abs(rz[band.pos_s]).max() <= 1e-13 * np.abs(z[band.pos_s]).max()


@pytest.mark.parametrize("mode", MODES)
def test_jacobian_matches_finite_differences_and_is_banded(mode):
    """∂F/∂z + cj ∂F/∂ż against central differences of the banded residual (error O(h²)
    ≈ 1e-9 relative), and every non-zero within (lband, uband) of the diagonal."""
    dae = ShaftPadDAE(shaftpad.Parameters(n_cells=23, m0=0.7, k_z=0.05))
    band = BandedSystem(dae, 4)
    y, yp = state(dae, mode, np.random.default_rng(3))
    z, zp = band.to_z(y, yp)
    cj, n = 3.0, band.size
    JJ = np.zeros((n, n))
    band.jacobian(0.9, z, zp, None, cj, JJ)
    fd = np.empty((n, n))
    r1, r2 = np.empty(n), np.empty(n)
    for j in range(n):
        e = np.zeros(n)
        e[j] = 1e-6
        band.residual(0.9, z + e, zp + cj * e, r1)
        band.residual(0.9, z - e, zp - cj * e, r2)
        fd[:, j] = (r1 - r2) / 2e-6
    np.testing.assert_allclose(JJ, fd, atol=1e-6 * max(1.0, np.abs(fd).max()))
    rows, cols = np.nonzero(fd)
    assert np.all(rows - cols <= band.lband) and np.all(cols - rows <= band.uband)


def test_bandwidth_does_not_grow_with_the_grid():
    """The half-bandwidths depend on the block, not on the number of cells (O(N) LU)."""
    widths = {(BandedSystem(ShaftPadDAE(shaftpad.Parameters(n_cells=n)), 16).lband,
               BandedSystem(ShaftPadDAE(shaftpad.Parameters(n_cells=n)), 16).uband)
              for n in (40, 160, 1280)}
    assert len(widths) == 1
    lband, uband = widths.pop()
    assert (lband, uband) == (17, 6)  # S_k reaches S_(k−1) a block and a place back


def test_error_test_weights_give_the_plain_dae_norm():
    """IDA's weighted RMS norm of an error of z with the band tolerances equals the norm of
    its y part with the plain tolerances (the sums left out), to round-off."""
    dae = ShaftPadDAE(shaftpad.Parameters(n_cells=50))
    band = BandedSystem(dae)
    rng = np.random.default_rng(4)
    y, err = rng.normal(size=dae.layout.size), rng.normal(size=dae.layout.size)
    z, _ = band.to_z(y, y)
    ez = rng.normal(size=band.size) * 1e3  # errors of the sums: must not count
    ez[band.pos_y] = err
    rtol, atol = 1e-6, 1e-8
    rtol_z, atol_z = band.tolerances(rtol, atol)

    def wrms(e, x, rt, at):
        return np.sqrt(np.mean((e / (rt * np.abs(x) + at)) ** 2))

    assert wrms(ez, z, rtol_z, atol_z) == pytest.approx(wrms(err, y, rtol, atol), rel=1e-12)
