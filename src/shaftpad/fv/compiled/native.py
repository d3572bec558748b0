"""Calls into C from numba-compiled code, by address: the few numba intrinsics that the
compiled callbacks and step loop need, and IDA's C signatures.

A C function is called through its address passed at run time, never a ctypes object
captured by the compiled code: a captured object (or address constant) would be frozen into
the machine code, which then could not be kept for another process, as addresses differ
between processes. The user data that IDA hands to every callback is a
:data:`~shaftpad.fv.compiled.layout.USER_DATA`-long int64 array of addresses and sizes, so
the compiled code depends on neither the problem's size nor its parameters.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import carray, njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from shaftpad.fv.compiled.layout import (
    H_DATA,
    H_GET_ARRAY,
    H_LDIM,
    H_LINEAR,
    H_MATRIX_DATA,
    H_N_DATA,
    H_N_LINEAR,
    H_ROOTS,
    H_SIZE,
    H_SMU,
    USER_DATA,
)

__all__ = ["JAC_SIGNATURE", "LS_SETUP_SIGNATURE", "LS_SOLVE_SIGNATURE", "LS_TYPE_SIGNATURE",
           "RES_SIGNATURE", "ROOT_SIGNATURE", "array_at", "bordered_args", "ida_solve",
           "int_call", "jacobian_args", "linear_solver_args", "residual_args", "roots_args"]

#: IDA's C signatures: IDAResFn, IDARootFn, IDALsJacFn; and a SUNLinearSolver's gettype,
#: setup and solve
LS_TYPE_SIGNATURE = types.intc(types.voidptr)
LS_SETUP_SIGNATURE = types.intc(types.voidptr, types.voidptr)
LS_SOLVE_SIGNATURE = types.intc(types.voidptr, types.voidptr, types.voidptr, types.voidptr,
                                types.double)
RES_SIGNATURE = types.intc(types.double, types.voidptr, types.voidptr, types.voidptr,
                           types.voidptr)
ROOT_SIGNATURE = types.intc(types.double, types.voidptr, types.voidptr,
                            types.CPointer(types.double), types.voidptr)
JAC_SIGNATURE = types.intc(types.double, types.double, *(types.voidptr,) * 8)

_void_p = cgutils.voidptr_t


@intrinsic
def _pointer_call(typingctx, function, argument):
    """``void *function(void *argument)``, the function given by its address (int64)."""
    sig = types.CPointer(types.float64)(types.int64, types.voidptr)

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(_void_p, [_void_p])
        fn = builder.inttoptr(args[0], fnty.as_pointer())
        result = builder.call(fn, [args[1]])
        return builder.bitcast(result, context.get_value_type(signature.return_type))

    return sig, codegen


@intrinsic
def _as_pointer(typingctx, address):
    """The float64 pointer at an int64 address."""
    sig = types.CPointer(types.float64)(types.int64)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(signature.return_type))

    return sig, codegen


@intrinsic
def int_call(typingctx, function, a, b):
    """``int function(void *a, void *b)``, all three given as int64 addresses."""
    sig = types.int32(types.int64, types.int64, types.int64)

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.IntType(32), [_void_p, _void_p])
        fn = builder.inttoptr(args[0], fnty.as_pointer())
        return builder.call(fn, [builder.inttoptr(args[1], _void_p),
                                 builder.inttoptr(args[2], _void_p)])

    return sig, codegen


@intrinsic
def ida_solve(typingctx, function, mem, tout, tret, yret, ypret, itask):
    """``IDASolve(mem, tout, tret, yret, ypret, itask)`` at the address ``function``; the
    pointers given as int64 addresses."""
    sig = types.int32(types.int64, types.int64, types.float64, types.int64, types.int64,
                      types.int64, types.int32)

    def codegen(context, builder, signature, args):
        double = ir.DoubleType()
        fnty = ir.FunctionType(ir.IntType(32), [_void_p, double, double.as_pointer(),
                                                _void_p, _void_p, ir.IntType(32)])
        fn = builder.inttoptr(args[0], fnty.as_pointer())
        f, mem_, tout_, tret_, y_, yp_, itask_ = args
        return builder.call(fn, [builder.inttoptr(mem_, _void_p), tout_,
                                 builder.inttoptr(tret_, double.as_pointer()),
                                 builder.inttoptr(y_, _void_p), builder.inttoptr(yp_, _void_p),
                                 itask_])

    return sig, codegen


@intrinsic
def _void_pointer(typingctx, address):
    """The untyped pointer at an int64 address."""
    sig = types.voidptr(types.int64)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], _void_p)

    return sig, codegen


@njit(cache=True, inline="always")
def array_at(address, shape, dtype):
    """The array of ``shape`` and ``dtype`` whose data start at the int64 ``address``."""
    return carray(_void_pointer(address), shape, dtype)


@njit(cache=True, inline="always")
def header_of(user_data):
    """The user data's int64 slots."""
    return carray(user_data, USER_DATA, np.int64)


@njit(cache=True, inline="always")
def vector_of(head, vector):
    """The float64 entries of an N_Vector (through N_VGetArrayPointer)."""
    return carray(_pointer_call(head[H_GET_ARRAY], vector), head[H_SIZE])


@njit(cache=True, inline="always")
def roots_of(head, gout):
    """IDA's array of root function values."""
    return carray(gout, head[H_ROOTS])


@njit(cache=True, inline="always")
def data_of(head):
    """The problem's data buffer."""
    return carray(_as_pointer(head[H_DATA]), head[H_N_DATA])


@njit(cache=True, inline="always")
def matrix_of(head, matrix):
    """A SUNMatrix's storage as (columns, column length): J[j, i] is element (i, j) of a
    dense matrix, B[j, i − j + smu] of a band one (SUNDIALS stores by columns)."""
    n, ldim = head[H_SIZE], head[H_LDIM]
    return carray(_pointer_call(head[H_MATRIX_DATA], matrix), (n, ldim if ldim > 0 else n))


# the arguments of the kernels' four functions (shaftpad.fv.compiled.kernels), from those
# of IDA's callbacks: one line per callback, whatever the problem


@njit(cache=True, inline="always")
def residual_args(user_data, yy, yp, rr):
    """(y, ẏ, res, data) of an IDAResFn's arguments."""
    head = header_of(user_data)
    return vector_of(head, yy), vector_of(head, yp), vector_of(head, rr), data_of(head)


@njit(cache=True, inline="always")
def roots_args(user_data, yy, yp, gout):
    """(y, ẏ, gout, data) of an IDARootFn's arguments."""
    head = header_of(user_data)
    return vector_of(head, yy), vector_of(head, yp), roots_of(head, gout), data_of(head)


@njit(cache=True, inline="always")
def jacobian_args(user_data, yy, yp, jac):
    """(y, ẏ, M, smu, data) of an IDALsJacFn's arguments: M the matrix's storage
    (:func:`matrix_of`), smu the band storage's upper bandwidth (0 for dense)."""
    head = header_of(user_data)
    return (vector_of(head, yy), vector_of(head, yp), matrix_of(head, jac), head[H_SMU],
            data_of(head))


@njit(cache=True, inline="always")
def linear_of(head):
    """The bordered LU's storage, as one row (:mod:`~shaftpad.fv.compiled.bordered`)."""
    return array_at(head[H_LINEAR], (1, head[H_N_LINEAR]), np.float64)


@njit(cache=True, inline="always")
def bordered_args(user_data, yy, yp):
    """(y, ẏ, M, data) of an IDALsJacFn's arguments for the bordered LU's storage M (IDA's
    matrix argument is a placeholder)."""
    head = header_of(user_data)
    return vector_of(head, yy), vector_of(head, yp), linear_of(head), data_of(head)


@njit(cache=True, inline="always")
def linear_solver_args(solver):
    """(M, data, header) of a SUNLinearSolver whose content is the user data's address."""
    head = array_at(carray(solver, 1, np.int64)[0], USER_DATA, np.int64)
    return linear_of(head)[0], data_of(head), head
