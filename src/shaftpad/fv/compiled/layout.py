"""The layouts that the compiled code and the Python feeding it share: the slots of the DAE's
data buffer, of the user data IDA hands to every callback, and of the step loop's frame.

This module imports neither numba nor any compiled code, so the Python side of the compiled
backend (:mod:`~shaftpad.fv.compiled.pack`, :mod:`~shaftpad.fv.compiled.engine`) runs in a
process that never imports numba: the machine code comes from the image of
:mod:`shaftpad.fv.compiled.image`.
"""

from __future__ import annotations

from shaftpad.model.hybrid import SLOTS

__all__ = ["BORDER", "FRAME", "HEADER", "HERMITE_FRAME", "N_ROOTS", "USER_DATA", "bordered_size"]

# --- the data buffer of the kernels (shaftpad.fv.compiled.pack fills it) ------------------

#: root functions: the model's switching slots (the runaway bound the last), the section
N_ROOTS = len(SLOTS) + 1
#: slots of the header of ``data``
(MODE, SET_VALUED, ARCHARD, N_CELLS, BLOCK, N_BLOCKS, STRIDE, THETA0,
 I_PHI1, I_PHI2, I_OMEGA2, I_W, I_UZ, I_TS, I_P, I_LAM,
 EPSILON, A_M, BI, GAMMA, H, DELTA, M0, K_Z, WEAR_M, WEAR_N, KAPPA, F0, ALPHA, BETA, EPS0,
 MARGIN, C_S, C_N, C_NM1, RF_N,
 SEC_ACTIVE, SEC_OFFSET, SEC_COUNT, SIZE) = range(40)
#: the header's length; then the arrays volumes, low, diag, up (N each; the heat
#: operator's bands, low[0] = up[N − 1] = 0), section positions and weights (SIZE each)
HEADER = 48

# --- the bordered LU's storage (shaftpad.fv.compiled.bordered) ------------------------------

#: the unknowns outside the cells: φ1, φ2, ω2, w, u_z before them, θ_s, p, λ after
BORDER = 8


def bordered_size(n_cells: int) -> int:
    """The float64 entries of the bordered LU's storage for ``n_cells`` cells: T's three
    diagonals, B and C (BORDER × N each), D (BORDER²), then the pivots, the non-zero
    columns and rows, and a solve's scratch (BORDER each)."""
    n, k = n_cells, BORDER
    return 3 * n + 2 * k * n + k * k + 4 * k


# --- the callbacks' user data (int64) -----------------------------------------------------

#: N_VGetArrayPointer's address, the matrix data accessor's (SUNDenseMatrix_Data or
#: SUNBandMatrix_Data), the data buffer and its length, the unknowns, the root functions,
#: the band storage's upper bandwidth and column length (0 for dense), the bordered LU's
#: storage and its length (0 for IDA's own LU)
(H_GET_ARRAY, H_MATRIX_DATA, H_DATA, H_N_DATA, H_SIZE, H_ROOTS, H_SMU, H_LDIM, H_LINEAR,
 H_N_LINEAR) = range(10)
USER_DATA = 10

# --- the step loop --------------------------------------------------------------------------

#: the slots of the loop's addresses: IDASolve, IDAGetRootInfo, the IDA object, the output
#: N_Vectors y and ẏ (whose data are the loop's ``y`` and ``yp``), the returned time, the
#: root flags
A_SOLVE, A_ROOT_INFO, A_MEM, A_Y, A_YP, A_TRET, A_ROOTS = range(7)
ADDRESSES = 7
#: the slots of the loop's counters: rows and roots written, steps taken, steps in a row
#: without progress, the status, the budget spent, stalled
S_ROWS, S_ROOTS, S_STEPS, S_STILL, S_STATUS, S_SPENT, S_STALLED = range(7)
COUNTERS = 7
#: the loop's return codes: the segment ended, the row arrays are full, the root arrays are
LOOP_DONE, LOOP_ROWS_FULL, LOOP_ROOTS_FULL = 0, 1, 2
#: the slots of the loop's frame (int64): the addresses of its arrays, their sizes (the
#: unknowns, the roots, the rows and root rows the output arrays hold) and the step budget
(F_ADDRESSES, F_Y, F_YP, F_FLAGS, F_TERMINAL, F_CLOCK, F_STATE, F_OUT_T, F_OUT_Y, F_OUT_YP,
 F_ROOT_T, F_ROOT_Y, F_ROOT_YP, F_ROOT_FLAGS, F_SIZE, F_N_ROOTS, F_ROWS, F_ROOT_ROWS,
 F_BUDGET) = range(19)
FRAME = 19
#: the slots of the Hermite interpolation's frame (int64): the addresses of the step times,
#: states and rates, the output times and the output, the steps, the columns, the times
(R_T, R_Y, R_YP, R_TIMES, R_OUT, R_STEPS, R_COLUMNS, R_N_TIMES) = range(8)
HERMITE_FRAME = 8
