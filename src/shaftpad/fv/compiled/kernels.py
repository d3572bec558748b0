"""The finite-volume DAE of :mod:`shaftpad.fv.dae` as numba kernels on plain float64 arrays.

Five functions, compiled once per process (and cached on disk), that IDA calls through the
engine's C callbacks, with every problem datum in one float64 buffer ``data``
(:mod:`shaftpad.fv.compiled.pack` builds it):

    residual(t, y, yp, res, data)         F(τ, y, ẏ) of the DAE, every mode and law
    roots(t, y, yp, gout, data)           the :data:`N_ROOTS` root functions
    jac_dense(t, cj, y, yp, J, data)      ∂F/∂y + cj ∂F/∂ẏ, J[column, row] (column-major)
    jac_band(t, cj, y, yp, B, smu, data)  the same in band storage, B[j, i − j + smu] = (i, j)
    jac_bordered(t, cj, y, yp, M, data)   the same in the bordered LU's storage

``y`` is the DAE's y = [φ1, φ2, ω2, w, u_z, θ_1 … θ_N, θ_s, p, λ] in the dense layout and
the z of :class:`~shaftpad.fv.banded.BandedSystem` (θ in blocks of B cells, each followed
by its cumulative sum S_k, then θ_s, p, λ, u_z, w, ω2, φ2, φ1) in the band layout. Both are
one loop over the cells: cell i of block k sits at ``THETA0 + i + k·stride`` (stride 0
dense, 1 band, where S_k follows its block).

The rows are those of :class:`~shaftpad.fv.dae.ShaftPadDAE` (its module docstring):
φ̇1 − (w + ω2), φ̇2 − ω2, the pad (15), shaft minus pad (16), the wear law (4), the heat
equation (9) with the Robin condition (11), the pressure of (8), (10), (14) and the
friction law (22)–(23) or the stick constraint. The scalar formulas are those of
:mod:`shaftpad.model.formulas`, compiled here: the Python route's numpy residual (a
matrix product plus the same formulas) stays for scikit-sundae, and the tests pin the two
together. No kernel allocates: they read ``data`` and write their output array.
"""

from __future__ import annotations

import types

import numba
import numpy as np

from shaftpad.fv.compiled import bordered as _bordered
from shaftpad.fv.compiled.layout import (  # the data buffer's slots
    A_M,
    ALPHA,
    ARCHARD,
    BETA,
    BI,
    BLOCK,
    C_N,
    C_NM1,
    C_S,
    DELTA,
    EPS0,
    EPSILON,
    F0,
    GAMMA,
    HEADER,
    I_LAM,
    I_OMEGA2,
    I_P,
    I_PHI1,
    I_PHI2,
    I_TS,
    I_UZ,
    I_W,
    K_Z,
    KAPPA,
    M0,
    MARGIN,
    MODE,
    N_BLOCKS,
    N_CELLS,
    N_ROOTS,
    RF_N,
    SEC_ACTIVE,
    SEC_COUNT,
    SEC_OFFSET,
    SET_VALUED,
    SIZE,
    STRIDE,
    THETA0,
    WEAR_M,
    WEAR_N,
    H,
)
from shaftpad.model import formulas as _formulas

__all__ = ["N_ROOTS", "jac_band", "jac_bordered", "jac_dense", "residual", "roots"]



def _compile_formulas() -> types.ModuleType:
    """The public functions of :mod:`shaftpad.model.formulas`, numba-compiled.

    Each is a copy of the Python function whose globals see the compiled versions of the
    others (a formula that calls another then calls the compiled one): the source is the
    same, and the module imports no numba."""
    namespace = dict(vars(_formulas))
    compiled = {}
    for name in _formulas.__all__:
        func = namespace[name]
        if isinstance(func, types.FunctionType):
            copy = types.FunctionType(func.__code__, namespace, name, func.__defaults__,
                                      func.__closure__)
            copy.__qualname__ = func.__qualname__
            compiled[name] = numba.njit(cache=True)(copy)
    namespace.update(compiled)
    module = types.ModuleType(__name__ + ".formulas")  # (numba reads a module's attributes)
    vars(module).update(compiled)
    return module


formulas = _compile_formulas()
_f = formulas
_jit = numba.njit(cache=True)


@_jit
def _friction(data, w, sign):
    """(F(w), dF/dw) of the law in ``data`` on the slip branch ``sign``."""
    alpha, beta = data[ALPHA], data[BETA]
    if data[SET_VALUED] != 0.0:
        return (_f.coefficient_set_valued(w, sign, data[F0], alpha, beta),
                _f.slope_set_valued(w, alpha, beta))
    f0, eps0 = data[F0], data[EPS0]
    return (_f.coefficient_regularized(w, f0, alpha, beta, eps0),
            _f.slope_regularized(w, f0, alpha, beta, eps0))


@_jit
def _wear(data, w, p, theta_s):
    """(u̇_z, ∂/∂w, ∂/∂p, ∂/∂θ_s) of the wear law in ``data`` (in slip)."""
    return _f.wear_speed(data[ARCHARD] != 0.0, w, p, theta_s, data[K_Z], data[WEAR_M],
                         data[WEAR_N], data[KAPPA])


@_jit
def _wear_rate(data, w, p, theta_s):
    return _f.wear_rate(data[ARCHARD] != 0.0, w, p, theta_s, data[K_Z], data[WEAR_M],
                        data[WEAR_N], data[KAPPA])


@_jit
def _gap(y, data):
    """Σ V_i θ_i − u_z from the cells."""
    n, b, stride = int(data[N_CELLS]), int(data[BLOCK]), int(data[STRIDE])
    pos = int(data[THETA0])
    total = 0.0
    for lo in range(0, n, b):
        hi = min(lo + b, n)
        for i in range(lo, hi):
            total += data[HEADER + i] * y[pos + i - lo]
        pos += hi - lo + stride
    return total - y[int(data[I_UZ])]


@_jit
def residual(t: float, y: np.ndarray, yp: np.ndarray, res: np.ndarray,
             data: np.ndarray) -> None:
    """F(τ, y, ẏ) of the mode in ``data`` into ``res`` (IDA's residual function)."""
    mode = int(data[MODE])
    n, b, stride = int(data[N_CELLS]), int(data[BLOCK]), int(data[STRIDE])
    i_phi1, i_phi2, i_om, i_w = (int(data[I_PHI1]), int(data[I_PHI2]), int(data[I_OMEGA2]),
                                 int(data[I_W]))
    i_uz, i_ts, i_p, i_lam = int(data[I_UZ]), int(data[I_TS]), int(data[I_P]), int(data[I_LAM])
    phi2, om, w, uz = y[i_phi2], y[i_om], y[i_w], y[i_uz]
    ts, p, lam = y[i_ts], y[i_p], y[i_lam]
    eps, a_m, h, m0, bi = data[EPSILON], data[A_M], data[H], data[M0], data[BI]
    hm = _f.moment_history(t, data[DELTA])
    # the rigid bodies (15)–(16) and the wear law (4)
    res[i_phi1] = yp[i_phi1] - (w + om)
    res[i_phi2] = yp[i_phi2] - om
    res[i_om] = yp[i_om] - _f.pad_acceleration(phi2, om, lam, h, eps)
    res[i_w] = yp[i_w] - _f.slip_acceleration(hm, phi2, om, lam, a_m, m0, h, eps)
    slipping = mode == _formulas.SLIP_FORWARD or mode == _formulas.SLIP_BACKWARD
    res[i_uz] = yp[i_uz] - (_wear_rate(data, w, p, ts) if slipping else 0.0)
    # the heat equation (9) cell by cell, the flux of (11) into the last; the block sums
    flux = data[GAMMA] * lam * w - bi * (ts - 2.0 * hm)  # θ_r(1) = q_f − Bi (θ_s − h_T)
    # (views from the first cell on, indices counted from 0: numba then drops its
    # negative-index wraparound, the largest cost of the loop)
    vol, low = data[HEADER:HEADER + n], data[HEADER + n:HEADER + 2 * n]
    diag, up = data[HEADER + 2 * n:HEADER + 3 * n], data[HEADER + 3 * n:HEADER + 4 * n]
    th0 = int(data[THETA0])
    th, th_rate, th_res = y[th0:], yp[th0:], res[th0:]
    one = 1 if stride else 0
    th_prev, th_cur = 0.0, th[0]
    th_last = 0.0  # θ_(i−2) after the loop: θ_(N−1)
    total = block_sum = s_prev = 0.0
    left = b  # cells of the block not yet done
    q = 0  # the place of cell i in the views
    for i in range(n):
        left -= 1
        # the next cell is the next place, or the one after S_k at the block's end
        nxt = q + 1 if left > 0 and i < n - 1 else q + 1 + one
        th_next = th[nxt] if i < n - 1 else 0.0
        th_res[q] = th_rate[q] - (low[i] * th_prev + diag[i] * th_cur + up[i] * th_next)
        block_sum += vol[i] * th_cur
        th_last, th_prev, th_cur = th_prev, th_cur, th_next
        if left == 0 or i == n - 1:
            total += block_sum
            if one:  # S_k − S_(k−1) − Σ_(block k) V_i θ_i, at the place after the block
                th_res[nxt - 1] = th[nxt - 1] - s_prev - block_sum
                s_prev = th[nxt - 1]
            block_sum = 0.0
            left = b
        q = nxt
    # (q is now one place past θ_N and S_K; th_prev is θ_N, th_last θ_(N−1))
    th_res[q - 1 - one] -= data[RF_N] * flux
    res[i_ts] = data[C_NM1] * th_last + data[C_N] * th_prev + data[C_S] * ts - flux
    # the pressure (8), (10), (14) and the friction law (22)–(23) or the stick constraint
    if mode == _formulas.SEPARATED:
        res[i_p] = p
        res[i_lam] = lam
        return
    gap = (s_prev if stride else total) - uz
    res[i_p] = p - gap
    if mode == _formulas.STICK:
        res[i_lam] = (a_m + eps) * lam - _f.stick_moment(hm, phi2, om, a_m, m0, h)
    else:
        res[i_lam] = lam - p * _friction(data, w, _f.slip_direction(mode))[0]


@_jit
def roots(t: float, y: np.ndarray, yp: np.ndarray, gout: np.ndarray, data: np.ndarray) -> None:
    """The :data:`N_ROOTS` root functions into ``gout``: the switching slots of the mode
    (:func:`~shaftpad.model.formulas.switching_values`), the runaway bound and the section
    (row · y − offset when active, else −1)."""
    mode = int(data[MODE])
    w, p, lam = y[int(data[I_W])], y[int(data[I_P])], y[int(data[I_LAM])]
    gap = _gap(y, data) if mode == _formulas.SEPARATED else p  # p is the gap in contact
    values = _f.switching_values(mode, data[SET_VALUED] != 0.0, w, p, lam, gap, data[F0],
                                 data[EPS0], data[MARGIN])
    for k in range(len(values)):
        gout[k] = values[k]
    if data[SEC_ACTIVE] != 0.0:
        size = int(data[SIZE])
        at = HEADER + 4 * int(data[N_CELLS])
        value = 0.0
        for k in range(int(data[SEC_COUNT])):
            value += data[at + size + k] * y[int(data[at + k])]
        gout[7] = value - data[SEC_OFFSET]
    else:
        gout[7] = -1.0


@_jit
def _put(J, band, smu, data, row, col, value):
    """Element (row, col) of the Jacobian into J: J[col, row] dense (``band`` 0),
    J[col, row − col + smu] in band storage (1), J[0, :] the bordered storage of
    :mod:`~shaftpad.fv.compiled.bordered` (2)."""
    if band == 2:
        J[0, _bordered.index(row, col, int(data[N_CELLS]), int(data[THETA0]))] = value
    else:
        J[col, row + band * (smu - col)] = value


@_jit
def _jacobian(t, cj, y, J, band, smu, data):
    """∂F/∂y + cj ∂F/∂ẏ of :func:`residual` at every entry of the pattern of
    :class:`~shaftpad.fv.dae.ShaftPadDAE` (the union over the modes: zeros written too)."""
    mode = int(data[MODE])
    n, b, nblocks, stride = (int(data[N_CELLS]), int(data[BLOCK]), int(data[N_BLOCKS]),
                             int(data[STRIDE]))
    i_phi1, i_phi2, i_om, i_w = (int(data[I_PHI1]), int(data[I_PHI2]), int(data[I_OMEGA2]),
                                 int(data[I_W]))
    i_uz, i_ts, i_p, i_lam = int(data[I_UZ]), int(data[I_TS]), int(data[I_P]), int(data[I_LAM])
    w, ts, p, lam = y[i_w], y[i_ts], y[i_p], y[i_lam]
    eps, a_m, h = data[EPSILON], data[A_M], data[H]
    gamma, rf = data[GAMMA], data[RF_N]
    contact = mode != _formulas.SEPARATED
    stick = mode == _formulas.STICK
    slipping = contact and not stick
    _put(J, band, smu, data, i_phi1, i_phi1, cj)
    _put(J, band, smu, data, i_phi1, i_w, -1.0)
    _put(J, band, smu, data, i_phi1, i_om, -1.0)
    _put(J, band, smu, data, i_phi2, i_phi2, cj)
    _put(J, band, smu, data, i_phi2, i_om, -1.0)
    _put(J, band, smu, data, i_om, i_om, 2.0 * h + cj)
    _put(J, band, smu, data, i_om, i_lam, -eps)
    _put(J, band, smu, data, i_om, i_phi2, 1.0)
    _put(J, band, smu, data, i_w, i_w, cj)
    _put(J, band, smu, data, i_w, i_lam, a_m + eps)
    _put(J, band, smu, data, i_w, i_om, -2.0 * h)
    _put(J, band, smu, data, i_w, i_phi2, -1.0)
    dw, dp, dth = 0.0, 0.0, 0.0
    if slipping:
        _, dw, dp, dth = _wear(data, w, p, ts)
    _put(J, band, smu, data, i_uz, i_uz, cj)
    _put(J, band, smu, data, i_uz, i_w, -dw)
    _put(J, band, smu, data, i_uz, i_p, -dp)
    if data[KAPPA] != 0.0:  # (the pattern holds ∂u̇_z/∂θ_s only for κ ≠ 0)
        _put(J, band, smu, data, i_uz, i_ts, -dth)
    # the heat equation: tridiagonal, the block sums' rows and the pressure's columns
    vol, low, diag, up = HEADER, HEADER + n, HEADER + 2 * n, HEADER + 3 * n
    pos = int(data[THETA0])
    prev, prev2 = -1, -1
    s_prev = -1
    for k in range(nblocks):
        lo = k * b
        hi = min(lo + b, n)
        s_pos = pos + (hi - lo)  # S_k's place in the band layout
        for i in range(lo, hi):
            nxt = pos + 1 if i < hi - 1 else pos + 1 + stride
            _put(J, band, smu, data, pos, pos, cj - data[diag + i])
            if i > 0:
                _put(J, band, smu, data, pos, prev, -data[low + i])
            if i < n - 1:
                _put(J, band, smu, data, pos, nxt, -data[up + i])
            if stride:
                _put(J, band, smu, data, s_pos, pos, -data[vol + i])
            else:
                _put(J, band, smu, data, i_p, pos, -data[vol + i] if contact else 0.0)
            prev2, prev, pos = prev, pos, nxt
        if stride:
            _put(J, band, smu, data, s_pos, s_pos, 1.0)
            if s_prev >= 0:
                _put(J, band, smu, data, s_pos, s_prev, -1.0)
            s_prev = s_pos
    th_n, th_nm1 = prev, prev2
    gw, glam = gamma * w, gamma * lam
    _put(J, band, smu, data, th_n, i_ts, rf * data[BI])
    _put(J, band, smu, data, th_n, i_lam, -rf * gw)
    _put(J, band, smu, data, th_n, i_w, -rf * glam)
    _put(J, band, smu, data, i_ts, th_nm1, data[C_NM1])
    _put(J, band, smu, data, i_ts, th_n, data[C_N])
    _put(J, band, smu, data, i_ts, i_ts, data[C_S] + data[BI])
    _put(J, band, smu, data, i_ts, i_lam, -gw)
    _put(J, band, smu, data, i_ts, i_w, -glam)
    # the pressure and the friction rows
    _put(J, band, smu, data, i_p, i_p, 1.0)
    _put(J, band, smu, data, i_p, i_uz, 1.0 if contact else 0.0)
    if stride:
        _put(J, band, smu, data, i_p, s_prev, -1.0 if contact else 0.0)
    f, df = 0.0, 0.0
    if slipping:
        f, df = _friction(data, w, _f.slip_direction(mode))
    _put(J, band, smu, data, i_lam, i_lam, a_m + eps if stick else 1.0)
    _put(J, band, smu, data, i_lam, i_p, -f)
    _put(J, band, smu, data, i_lam, i_w, -p * df)
    _put(J, band, smu, data, i_lam, i_om, -2.0 * h if stick else 0.0)
    _put(J, band, smu, data, i_lam, i_phi2, -1.0 if stick else 0.0)


@_jit
def jac_dense(t: float, cj: float, y: np.ndarray, yp: np.ndarray, J: np.ndarray,
              data: np.ndarray) -> None:
    """IDA's dense Jacobian: J[column, row] = ∂F_row/∂y_column + cj ∂F_row/∂ẏ_column.

    Writes the pattern's entries only: the rest of J must be 0 (IDA zeroes the matrix
    before it calls the Jacobian function)."""
    _jacobian(t, cj, y, J, 0, 0, data)


@_jit
def jac_band(t: float, cj: float, y: np.ndarray, yp: np.ndarray, B: np.ndarray, smu: int,
             data: np.ndarray) -> None:
    """IDA's band Jacobian in SUNBandMatrix storage: B[j, i − j + smu] is element (i, j),
    ``smu`` the storage upper bandwidth (mu + ml); writes the pattern's entries only."""
    _jacobian(t, cj, y, B, 1, smu, data)


@_jit
def jac_bordered(t: float, cj: float, y: np.ndarray, yp: np.ndarray, M: np.ndarray,
                 data: np.ndarray) -> None:
    """The same in the storage of :mod:`~shaftpad.fv.compiled.bordered` (``M`` of shape
    (1, its size), the dense layout's y), zeroed first: the factorisation fills it."""
    M[0, :] = 0.0
    _jacobian(t, cj, y, M, 2, 0, data)
