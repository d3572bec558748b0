"""One float64 buffer ``data`` (laid out in :mod:`shaftpad.fv.compiled.layout`) holding
everything the kernels of :mod:`shaftpad.fv.compiled.kernels` read: parameters, mesh and
heat-operator coefficients, the positions of the unknowns, the mode and the stopping
section.

The engine hands ``data`` to IDA as its user data; the compiled code therefore depends on
neither the number of cells nor the parameters, and is compiled once per machine
(:mod:`shaftpad.fv.compiled.image`). Between segments the engine changes the mode and the
section in place (:func:`set_mode`, :func:`set_section`).
"""

from __future__ import annotations

import numpy as np

from shaftpad.fv.banded import BandedSystem
from shaftpad.fv.compiled import layout as k
from shaftpad.fv.dae import OMEGA2, PHI1, PHI2, THETA0, UZ, ShaftPadDAE, W
from shaftpad.model.modes import Mode

__all__ = ["N_ROOTS", "pack", "positions", "set_mode", "set_section"]

N_ROOTS = k.N_ROOTS


def positions(n_cells: int, block: int | None) -> np.ndarray:
    """The place of each unknown of y among the kernels' unknowns: y itself (``block``
    None, the dense layout) or the z of :class:`BandedSystem` with ``block`` cells per
    cumulative sum (θ_i at i + ⌊i/B⌋, then θ_s, p, λ, u_z, w, ω2, φ2, φ1 after S_K)."""
    m = THETA0 + n_cells + 3
    if block is None:
        return np.arange(m)
    cells = np.arange(n_cells)
    tail = n_cells + -(-n_cells // block)  # the first place after S_K
    pos = np.empty(m, dtype=int)
    pos[THETA0:THETA0 + n_cells] = cells + cells // block
    pos[THETA0 + n_cells:] = tail + np.arange(3)  # θ_s, p, λ
    pos[[UZ, W, OMEGA2, PHI2, PHI1]] = tail + 3 + np.arange(5)
    return pos


def pack(system: ShaftPadDAE | BandedSystem, mode: Mode | int,
         section_row: np.ndarray | None = None, section_offset: float = 0.0) -> np.ndarray:
    """``data`` of a :class:`ShaftPadDAE` (dense layout, the unknowns y) or a
    :class:`BandedSystem` (band layout, its z), in ``mode``, with the section
    ``section_row`` · y − ``section_offset`` as root function 7 if a row is given."""
    band = isinstance(system, BandedSystem)
    dae = system.dae if band else system
    pr, heat, n = dae.params, dae.heat, dae.mesh.n_cells
    if band:
        n_blocks = system.size - system.m
        block = int(system.pos_s[0]) if n_blocks > 1 else n  # S_1 follows the first block
        pos = positions(n, block)
        if not np.array_equal(pos, system.pos_y):
            raise ValueError("the BandedSystem orders its unknowns other than the kernels")
        size = system.size
    else:
        n_blocks, block, pos, size = 1, n, positions(n, None), dae.layout.size
    data = np.zeros(k.HEADER + 4 * n + 2 * size)
    lay = dae.layout
    data[[k.N_CELLS, k.BLOCK, k.N_BLOCKS, k.STRIDE, k.SIZE]] = (n, block, n_blocks,
                                                                 float(band), size)
    data[[k.THETA0, k.I_PHI1, k.I_PHI2, k.I_OMEGA2, k.I_W, k.I_UZ, k.I_TS, k.I_P, k.I_LAM]] = (
        pos[[THETA0, PHI1, PHI2, OMEGA2, W, UZ, lay.theta_s, lay.p, lay.lam]])
    data[k.SET_VALUED] = float(dae.model.set_valued)
    data[k.ARCHARD] = float(dae.model.archard)
    data[[k.EPSILON, k.A_M, k.BI, k.GAMMA, k.H, k.DELTA, k.M0, k.K_Z, k.WEAR_M, k.WEAR_N,
          k.KAPPA, k.F0, k.ALPHA, k.BETA, k.EPS0]] = (
        pr.epsilon, pr.a_M, pr.Bi, pr.gamma, pr.h, pr.delta, pr.m0, pr.k_z, pr.wear_m,
        pr.wear_n, pr.wear_kappa, pr.F0, pr.alpha, pr.beta, pr.eps0)
    data[k.MARGIN] = dae.model.slip_end_margin
    data[[k.C_S, k.C_N, k.C_NM1, k.RF_N]] = heat.c_s, heat.c_N, heat.c_Nm1, heat.rate_factor[-1]
    lower, diag, upper = heat.rate_jacobian_bands()
    at = k.HEADER
    data[at:at + n] = dae.mesh.volumes
    data[at + n + 1:at + 2 * n] = lower  # low[0] = 0: cell 1 has no inner neighbour
    data[at + 2 * n:at + 3 * n] = diag
    data[at + 3 * n:at + 4 * n - 1] = upper  # up[N − 1] = 0: θ_s enters through the flux
    set_mode(data, mode)
    set_section(data, section_row, section_offset, section_row is not None)
    return data


def set_mode(data: np.ndarray, mode: Mode | int) -> None:
    """The mode the kernels integrate (a :class:`Mode` code), in place."""
    data[k.MODE] = int(Mode(mode))


def set_section(data: np.ndarray, row: np.ndarray | None, offset: float,
                active: bool) -> None:
    """Root function 7: ``row`` · y − ``offset`` (``row`` over the unknowns of y, in either
    layout) when ``active``, else the constant −1; in place."""
    data[k.SEC_ACTIVE] = float(active)
    data[k.SEC_OFFSET] = offset if active else 0.0
    data[k.SEC_COUNT] = 0.0
    if not active or row is None:
        return
    n, size = int(data[k.N_CELLS]), int(data[k.SIZE])
    row = np.asarray(row, dtype=float)
    if row.shape != (THETA0 + n + 3,):
        raise ValueError(f"the section row has shape {row.shape}, y has {THETA0 + n + 3} "
                         f"unknowns")
    block = int(data[k.BLOCK]) if data[k.STRIDE] else None
    terms = np.flatnonzero(row)
    at = k.HEADER + 4 * n
    data[at:at + terms.size] = positions(n, block)[terms]
    data[at + size:at + size + terms.size] = row[terms]
    data[k.SEC_COUNT] = terms.size
