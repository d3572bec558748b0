"""The bordered LU: IDA's Newton matrix of the finite-volume DAE, factored by its structure.

The matrix ∂F/∂y + cj ∂F/∂ẏ of :class:`~shaftpad.fv.dae.ShaftPadDAE` in its own (dense)
layout is tridiagonal in the N cells, T, bordered by the k = 8 other unknowns (φ1, φ2, ω2,
w, u_z, θ_s, p, λ)::

    [ T  B ] [x_T]   [b_T]        B: the cells' columns of θ_s, λ, w (the Robin condition
    [ C  D ] [x_B] = [b_B]        (11) in the last cell), C: the pressure row of (14) and
                                  the surface rows, D: the mechanical block.

It is solved by block elimination: T = LU without pivoting (T's rows are cj plus the
conduction operator of (9), strictly diagonally dominant for every cj > 0, so no pivot can
vanish or grow), W = T⁻¹ B for the non-zero columns of B, the Schur complement
S = D − C W (k × k) by LU with partial pivoting, and then per solve::

    y = T⁻¹ b_T,   x_B = S⁻¹ (b_B − C y),   x_T = y − W x_B.

A solve is two O(N) sweeps whose chain of dependent operations is one multiply-add per cell,
where the dense LU's solve is O(N²) and the band LU's (on the cumulative sums of
:mod:`shaftpad.fv.banded`) is O(N·bandwidth) with a division in the chain of every row; and
the matrix is 3N + 2kN + k² numbers whatever N, so no dense or band array is needed.

The storage ``M`` (:func:`~shaftpad.fv.compiled.layout.bordered_size` float64) holds, in
order: T's three diagonals (sub, diag, super; N each), B by columns (k × N), C by rows
(k × N), D by rows (k × k), then the factorisation's bookkeeping (S's pivots, B's non-zero
columns, C's non-zero rows) and a solve's scratch (k each): nothing is allocated while IDA
runs. :func:`index` maps an element (row, column) of the DAE's matrix to its place.
"""

from __future__ import annotations

import numba

from shaftpad.fv.compiled.layout import BORDER, bordered_size

__all__ = ["BORDER", "bordered_size", "factor", "index", "solve"]

_jit = numba.njit(cache=True, nogil=True)


@_jit
def index(row, col, n, theta0):
    """The place in the storage of element (row, col) of the DAE's matrix (y indices; the
    cells are y[theta0 : theta0 + n], the border the rest, in order)."""
    k = BORDER
    r_cell, c_cell = theta0 <= row < theta0 + n, theta0 <= col < theta0 + n
    r, c = row - theta0, col - theta0
    if r_cell and c_cell:  # tridiagonal: c − r ∈ {−1, 0, 1}
        return (c - r + 1) * n + r
    rb = row if row < theta0 else row - n  # the border slot
    cb = col if col < theta0 else col - n
    if r_cell:
        return 3 * n + cb * n + r
    if c_cell:
        return 3 * n + k * n + rb * n + c
    return 3 * n + 2 * k * n + rb * k + cb


@_jit
def _tridiagonal_solve(M, n, v):
    """v ← T⁻¹ v with T factored in M (sub: L's multipliers, diag: 1/u, super: c/u)."""
    for i in range(1, n):
        v[i] -= M[i] * v[i - 1]
    v[n - 1] *= M[2 * n - 1]
    for i in range(n - 2, -1, -1):
        v[i] = v[i] * M[n + i] - M[2 * n + i] * v[i + 1]


@_jit
def factor(M, n):
    """Factor the matrix in ``M`` in place (see the module docstring); 0, or 1 if it is
    singular (IDA then retries with a smaller step)."""
    k = BORDER
    b0, c0, d0 = 3 * n, 3 * n + k * n, 3 * n + 2 * k * n
    piv, cols, rows = d0 + k * k, d0 + k * k + k, d0 + k * k + 2 * k
    # T = LU: M[i] = l_i = a_i / u_(i−1), M[n + i] = 1 / u_i, M[2n + i] = c_i / u_i
    u = M[n]
    if u == 0.0:
        return 1
    M[n] = 1.0 / u
    M[2 * n] *= M[n]
    for i in range(1, n):
        a = M[i]
        M[i] = a * M[n + i - 1]
        u = M[n + i] - a * M[2 * n + i - 1]
        if u == 0.0:
            return 1
        M[n + i] = 1.0 / u
        M[2 * n + i] *= M[n + i]
    # W = T⁻¹ B over B's non-zero columns, and C's non-zero rows
    for j in range(k):
        col = M[b0 + j * n:b0 + (j + 1) * n]
        M[cols + j] = 0.0
        for i in range(n):
            if col[i] != 0.0:
                M[cols + j] = 1.0
                break
        if M[cols + j] != 0.0:
            _tridiagonal_solve(M, n, col)
        M[rows + j] = 0.0
        for i in range(n):
            if M[c0 + j * n + i] != 0.0:
                M[rows + j] = 1.0
                break
    # S = D − C W, then S = LU with partial pivoting (by rows, in place)
    for i in range(k):
        if M[rows + i] == 0.0:
            continue
        for j in range(k):
            if M[cols + j] == 0.0:
                continue
            s = 0.0
            for c in range(n):
                s += M[c0 + i * n + c] * M[b0 + j * n + c]
            M[d0 + i * k + j] -= s
    for j in range(k):
        p, big = j, abs(M[d0 + j * k + j])
        for i in range(j + 1, k):
            if abs(M[d0 + i * k + j]) > big:
                p, big = i, abs(M[d0 + i * k + j])
        M[piv + j] = p
        if big == 0.0:
            return 1
        if p != j:
            for c in range(k):
                t = M[d0 + j * k + c]
                M[d0 + j * k + c] = M[d0 + p * k + c]
                M[d0 + p * k + c] = t
        inv = 1.0 / M[d0 + j * k + j]
        for i in range(j + 1, k):
            m = M[d0 + i * k + j] * inv
            M[d0 + i * k + j] = m
            if m != 0.0:
                for c in range(j + 1, k):
                    M[d0 + i * k + c] -= m * M[d0 + j * k + c]
    return 0


@_jit
def solve(M, n, theta0, b, x):
    """x = A⁻¹ b for the matrix :func:`factor` factored in ``M`` (b and x over y)."""
    k = BORDER
    b0, c0, d0 = 3 * n, 3 * n + k * n, 3 * n + 2 * k * n
    piv, cols, rows = d0 + k * k, d0 + k * k + k, d0 + k * k + 2 * k
    xt = x[theta0:theta0 + n]
    for c in range(n):
        xt[c] = b[theta0 + c]
    _tridiagonal_solve(M, n, xt)
    r = M[d0 + k * k + 3 * k:d0 + k * k + 4 * k]
    for i in range(k):
        bi = b[i] if i < theta0 else b[i + n]
        if M[rows + i] != 0.0:
            s = 0.0
            for c in range(n):
                s += M[c0 + i * n + c] * xt[c]
            bi -= s
        r[i] = bi
    for j in range(k):  # S x_B = r: the row swaps, then L, then U
        p = int(M[piv + j])
        if p != j:
            r[j], r[p] = r[p], r[j]
    for i in range(1, k):
        s = r[i]
        for j in range(i):
            s -= M[d0 + i * k + j] * r[j]
        r[i] = s
    for i in range(k - 1, -1, -1):
        s = r[i]
        for j in range(i + 1, k):
            s -= M[d0 + i * k + j] * r[j]
        r[i] = s / M[d0 + i * k + i]
    for j in range(k):
        if M[cols + j] != 0.0 and r[j] != 0.0:
            w = M[b0 + j * n:b0 + (j + 1) * n]
            for c in range(n):
                xt[c] -= w[c] * r[j]
        if j < theta0:
            x[j] = r[j]
        else:
            x[j + n] = r[j]
