"""``prefetch(array, index)``: a hint, for compiled kernels, that the CPU load the cache line
holding ``array[index]`` now, because the kernel will read it soon.

It changes no result, only when memory is read: the projection onto the reference paths
reads a few samples of a table far larger than the cache for every UAV, and one UAV's
arithmetic is too long for the CPU to reach the next UAV's reads on its own, so without the
hint each UAV waits for its samples in turn. The hint is LLVM's ``llvm.prefetch`` (a
prefetch instruction where the CPU has one, nothing where not); a hint for an address the
process cannot read is dropped by the CPU, never a fault, but callers keep the index within
the array anyway.
"""

from __future__ import annotations

from typing import Any

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

#: ``llvm.prefetch`` arguments: a read (0, not a write), kept in every cache level (3: high
#: locality), of data (1, not instructions).
_READ, _LOCALITY, _DATA = 0, 3, 1


@intrinsic
def prefetch(typingctx: Any, array: Any, index: Any) -> Any:
    """Prefetch ``array[index]`` (``index`` a tuple of one integer per dimension)."""
    kinds = tuple(getattr(index, "types", ()))  # a tuple type's element types
    if not isinstance(array, types.Array) or not isinstance(index, types.BaseTuple) \
            or len(kinds) != array.ndim or not all(isinstance(t, types.Integer) for t in kinds):
        return None

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        array_type, index_type = signature.args
        data = context.make_array(array_type)(context, builder, args[0])
        at = [context.cast(builder, value, kind, types.intp)
              for value, kind in zip(cgutils.unpack_tuple(builder, args[1], len(index_type)),
                                     index_type, strict=True)]
        pointer = cgutils.get_item_pointer(context, builder, array_type, data, at,
                                           wraparound=False)
        byte_pointer = ir.PointerType(ir.IntType(8))
        i32 = ir.IntType(32)
        hint = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(ir.VoidType(), [byte_pointer, i32, i32, i32]),
            "llvm.prefetch.p0")
        builder.call(hint, [builder.bitcast(pointer, byte_pointer), ir.Constant(i32, _READ),
                            ir.Constant(i32, _LOCALITY), ir.Constant(i32, _DATA)])
        return context.get_dummy_value()

    return types.void(array, index), codegen
