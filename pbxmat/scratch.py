"""Scratch arrays and fixed views for the compiled kernels, without the heap.

Inside a numba kernel ``np.empty(6)`` allocates on the heap (``NRT_MemInfo_alloc``, malloc and
free) and counts references to the new array with atomic operations every time the kernel runs,
and ``y[a:a + 30].reshape(5, 6)`` calls numba's reshape helper and counts references to the view.
The material rates, the mixed-control solve and the column's cell update create such small
arrays in every call (millions per drop-weight evaluation), where their allocation cost more
than some of the arithmetic (docs/model.md "Compiled kernels").  These intrinsics give the same
arrays without either:

- :func:`local_vector` and :func:`local_matrix` reserve a C-contiguous float64 array of a
  constant shape in the calling kernel's stack frame, uninitialised like ``np.empty``;
- :func:`borrowed_matrix` is a (rows, cols) view of a float64 vector from an element on,
  the numbers of ``a[start:start + rows * cols].reshape(rows, cols)``, bounds checked
  (IndexError with a constant message).

Their arrays carry no reference count (a null meminfo), so each lives as long as what it
points to: a scratch array until its kernel returns, a borrowed view as long as its source.
They must therefore never leave the kernel that made them (never returned, never stored in a
structure that outlives the call); passing them to the kernels it calls is what they are for.
Their types are those of the arrays they replace (C layout; a view of a read-only vector is
read-only), so no kernel compiles a second specialisation for them, and the arithmetic on them
is the same, bit for bit.  Callable only from compiled code.  They build their arrays with
numba's own array constructors (``numba.np.arrayobj.make_array``, ``populate_array``), not a
public API: tests/test_scratch.py checks them on every numba version the suite runs on.
"""

from __future__ import annotations

from typing import Any

from numba import types
from numba.core import cgutils
from numba.core.errors import TypingError
from numba.extending import intrinsic
from numba.np.arrayobj import make_array, populate_array

#: bytes per float64
_ITEM = 8


def _array(context: Any, builder: Any, arrty: types.Array, data: Any,
           shape: tuple[int, ...]) -> Any:
    """An array value of type ``arrty`` (C layout) on ``data`` with a constant ``shape`` and no
    meminfo."""
    intp = context.get_constant
    strides, step = [], _ITEM
    for n in reversed(shape):
        strides.insert(0, step)
        step *= n
    ary = make_array(arrty)(context, builder)
    populate_array(ary, data=data, shape=[intp(types.intp, n) for n in shape],
                   strides=[intp(types.intp, s) for s in strides],
                   itemsize=intp(types.intp, _ITEM), meminfo=None)
    return ary._getvalue()


def _constant_shape(name: str, *dims: Any) -> tuple[int, ...]:
    """The literal values of ``dims``, or a TypingError naming ``name``."""
    if not all(isinstance(d, types.IntegerLiteral) and d.literal_value > 0 for d in dims):
        raise TypingError(f"{name}: the shape must be positive integer constants")
    return tuple(d.literal_value for d in dims)


def _stack(context: Any, builder: Any, arrty: types.Array, shape: tuple[int, ...]) -> Any:
    count = 1
    for n in shape:
        count *= n
    data = cgutils.alloca_once(builder, context.get_value_type(types.float64), size=count)
    return _array(context, builder, arrty, data, shape)


@intrinsic
def local_vector(typingctx: Any, n: Any) -> Any:
    """An uninitialised (n,) float64 array in the calling kernel's stack frame; n a constant
    (a literal or a module-level integer)."""
    shape = _constant_shape("local_vector", n)
    arrty = types.Array(types.float64, 1, "C")

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        return _stack(context, builder, arrty, shape)
    return arrty(n), codegen


@intrinsic
def local_matrix(typingctx: Any, rows: Any, cols: Any) -> Any:
    """An uninitialised (rows, cols) float64 array (C order) in the calling kernel's stack
    frame; rows and cols constants."""
    shape = _constant_shape("local_matrix", rows, cols)
    arrty = types.Array(types.float64, 2, "C")

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        return _stack(context, builder, arrty, shape)
    return arrty(rows, cols), codegen


@intrinsic
def borrowed_matrix(typingctx: Any, a: Any, start: Any, rows: Any, cols: Any) -> Any:
    """The (rows, cols) view (C order) of the C-contiguous float64 vector ``a`` from element
    ``start`` on: ``a[start:start + rows * cols].reshape(rows, cols)``; rows and cols
    constants, IndexError unless the view lies inside ``a``."""
    if not (isinstance(a, types.Array) and a.ndim == 1 and a.layout == "C"
            and a.dtype == types.float64):
        raise TypingError("borrowed_matrix: the source must be a C-contiguous float64 vector")
    if not isinstance(start, types.Integer):
        raise TypingError("borrowed_matrix: the start must be an integer")
    shape = _constant_shape("borrowed_matrix", rows, cols)
    arrty = types.Array(types.float64, 2, "C", readonly=not a.mutable)

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        src = make_array(sig.args[0])(context, builder, value=args[0])
        offset = context.cast(builder, args[1], sig.args[1], types.intp)
        end = builder.add(offset, context.get_constant(types.intp, shape[0] * shape[1]))
        outside = builder.or_(
            builder.icmp_signed("<", offset, context.get_constant(types.intp, 0)),
            builder.icmp_signed(">", end, builder.extract_value(src.shape, 0)))
        with cgutils.if_unlikely(builder, outside):
            context.call_conv.return_user_exc(builder, IndexError,
                                              ("borrowed_matrix: the view leaves the vector",))
        return _array(context, builder, arrty, builder.gep(src.data, [offset]), shape)
    return arrty(a, start, rows, cols), codegen
