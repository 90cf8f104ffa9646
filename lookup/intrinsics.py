"""Three LLVM-level helpers numba lacks, used by the `lookup.kernels` hot paths.

``borrow(a)``: a view of a C-contiguous array (any shape and dtype) without a reference count;
other layouts pass through unchanged. numba increments and decrements (atomically, through a
call) the count of an array each time an inlined function takes it as an argument or a view of
it is made; inside a query that costs more than the interpolation (measured on the creep
lookup: 106 -> 65 ns per random query). The view is only valid while the caller holds the
array, which a kernel call always does.

``prefetch(array, index)``: LLVM ``llvm.prefetch`` (read, high temporal locality, data cache;
numba has none). The batch kernels of `lookup.kernels` locate query k + D while they
interpolate query k and prefetch the lines query k + D will read, so the random reads of a
large table overlap instead of stalling one after the other. A prefetch never faults.

``load(array, index)``: ``array.flat[index]`` without numba's negative-index wraparound (a
compare and a conditional move per read, which numba emits for every signed index it cannot
prove non-negative). The kernels compute their flat indices from located cells, which are
never negative; no bounds check either way (numba has none by default). Measured on the creep
lookup (48 table reads per query): 44 -> 35 ns per query in cache, 65-80 -> 50-60 ns random.
"""

import numba
from llvmlite import ir
from numba.core import cgutils
from numba.extending import intrinsic, overload

__all__ = ["borrow", "load", "prefetch"]

_I8P = ir.IntType(8).as_pointer()
_I32 = ir.IntType(32)


@intrinsic
def prefetch(typingctx, arr, index):
    """Hint that ``arr.flat[index]`` (a C-contiguous array, int index) will be read soon."""
    if not isinstance(arr, numba.types.Array) or not isinstance(index, numba.types.Integer):
        return None
    sig = numba.types.void(arr, index)

    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        base = builder.bitcast(ary.data, _I8P)
        index = context.cast(builder, args[1], signature.args[1], numba.types.intp)
        size = context.get_constant(numba.types.intp, aryty.dtype.bitwidth // 8)
        offset = builder.mul(index, size)
        ptr = builder.gep(base, [offset])
        fnty = ir.FunctionType(ir.VoidType(), [_I8P, _I32, _I32, _I32])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.prefetch.p0i8")
        builder.call(fn, [ptr, ir.Constant(_I32, 0), ir.Constant(_I32, 3), ir.Constant(_I32, 1)])
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def load(typingctx, arr, index):
    """``arr.flat[index]`` of a C-contiguous array without the negative-index wraparound."""
    if not isinstance(arr, numba.types.Array) or not isinstance(index, numba.types.Integer):
        return None
    sig = arr.dtype(arr, index)

    def codegen(context, builder, signature, args):
        ary = context.make_array(signature.args[0])(context, builder, args[0])
        index = context.cast(builder, args[1], signature.args[1], numba.types.intp)
        return builder.load(builder.gep(ary.data, [index], inbounds=True))

    return sig, codegen


@intrinsic
def _address_as_pointer(typingctx, address):
    """The integer ``address`` as a void pointer."""
    if not isinstance(address, numba.types.Integer):
        return None

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], cgutils.voidptr_t)

    return numba.types.voidptr(address), codegen


def borrow(a):
    """``a`` as an array without reference counting, for C-contiguous arrays (other layouts
    are returned as they are). Read and write through it only while the caller holds ``a``."""
    return a


@overload(borrow, inline="always")
def _borrow(a):
    if not isinstance(a, numba.types.Array) or a.layout != "C":
        return lambda a: a
    dtype = a.dtype

    def impl(a):
        return numba.carray(_address_as_pointer(a.ctypes.data), a.shape, dtype=dtype)

    return impl
