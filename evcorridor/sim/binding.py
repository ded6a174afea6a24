"""Cheap calls of compiled functions that take many arrays: the arrays are bound once into an address table.

numba unboxes every array argument at every call (about 0.3 us each); the kernel takes 49 of
them, which costs more than a substep of a small network. A bound call passes one int64 table
instead, a row per array (address, dtype code, ndim, shape), and the compiled callee views the
arrays again with ``carray``: the same memory, no copy, no unboxing per call.

The table does not keep its arrays alive: whoever uses it keeps them referenced
(``TrafficCore`` keeps its argument tuple next to its table). Only C-contiguous float64, int64
and bool arrays of 1 to 3 dimensions bind; the view helpers check each row's dtype and ndim, so a
table that does not fit the function raises instead of reading the wrong memory.

numba's on-disk cache does not notice edits to the *other* files a cached function calls into
(it would keep running their old code). A compiled function that calls across files is therefore
made in a factory whose closure holds :func:`source_digest` of those files: closure values are
part of numba's cache key, so an edit there recompiles it.
"""

from __future__ import annotations

import hashlib
import inspect
import sys
from collections.abc import Sequence
from types import ModuleType

import numpy as np
from numba import carray, config, njit, types
from numba.core.extending import intrinsic

F8, I8, B1 = 0, 1, 2  # dtype codes in the table
_CODES = {np.dtype(np.float64): F8, np.dtype(np.int64): I8, np.dtype(np.bool_): B1}
ADDRESS, DTYPE, NDIM, SHAPE = 0, 1, 2, 3  # table columns; SHAPE.. holds up to 3 extents
MAX_NDIM = 3


def source_digest(*modules: ModuleType) -> str:
    """Return a digest of the source files of ``modules`` and of this module (whose helpers every bound
    function compiles in), for a compiled function's closure: see the module docstring."""
    h = hashlib.sha256()
    for module in (*modules, sys.modules[__name__]):
        with open(inspect.getsourcefile(module), "rb") as f:
            h.update(f.read())
    return h.hexdigest()


def address_table(arrays: Sequence[np.ndarray]) -> np.ndarray | None:
    """Return the [len(arrays), 6] int64 table binding ``arrays``, or None if one of them cannot be bound
    (not a C-contiguous float64, int64 or bool array of 1 to 3 dimensions) or nothing is compiled
    (``NUMBA_DISABLE_JIT``): the caller then passes the arrays themselves."""
    if config.DISABLE_JIT:
        return None
    table = np.zeros((len(arrays), SHAPE + MAX_NDIM), dtype=np.int64)
    for k, a in enumerate(arrays):
        code = _CODES.get(a.dtype) if isinstance(a, np.ndarray) else None
        if code is None or not 1 <= a.ndim <= MAX_NDIM or not a.flags.c_contiguous:
            return None
        table[k, ADDRESS] = a.ctypes.data
        table[k, DTYPE] = code
        table[k, NDIM] = a.ndim
        table[k, SHAPE : SHAPE + a.ndim] = a.shape
    return table


@intrinsic
def _as_pointer(typingctx, address, dtype):
    """Return the int64 ``address`` as a pointer to ``dtype`` values (compiled code only)."""
    pointer = types.CPointer(dtype.dtype)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(pointer))

    return pointer(address, dtype), codegen


@njit
def _check(t, k, code, ndim):
    """Raise unless row ``k`` of table ``t`` binds an array of dtype ``code`` and ``ndim`` dimensions."""
    if t[k, DTYPE] != code or t[k, NDIM] != ndim:
        raise TypeError("a bound array has another dtype or number of dimensions than the function expects")


# Views of row k of a table, one per dtype and number of dimensions (compiled code only).
@njit
def f8_1(t, k):
    """Return the float64 1-d array bound in row ``k`` of ``t``."""
    _check(t, k, F8, 1)
    return carray(_as_pointer(t[k, ADDRESS], np.float64), (t[k, SHAPE],))


@njit
def f8_2(t, k):
    """Return the float64 2-d array bound in row ``k`` of ``t``."""
    _check(t, k, F8, 2)
    return carray(_as_pointer(t[k, ADDRESS], np.float64), (t[k, SHAPE], t[k, SHAPE + 1]))


@njit
def f8_3(t, k):
    """Return the float64 3-d array bound in row ``k`` of ``t``."""
    _check(t, k, F8, 3)
    return carray(_as_pointer(t[k, ADDRESS], np.float64), (t[k, SHAPE], t[k, SHAPE + 1], t[k, SHAPE + 2]))


@njit
def i8_1(t, k):
    """Return the int64 1-d array bound in row ``k`` of ``t``."""
    _check(t, k, I8, 1)
    return carray(_as_pointer(t[k, ADDRESS], np.int64), (t[k, SHAPE],))


@njit
def i8_2(t, k):
    """Return the int64 2-d array bound in row ``k`` of ``t``."""
    _check(t, k, I8, 2)
    return carray(_as_pointer(t[k, ADDRESS], np.int64), (t[k, SHAPE], t[k, SHAPE + 1]))


@njit
def i8_3(t, k):
    """Return the int64 3-d array bound in row ``k`` of ``t``."""
    _check(t, k, I8, 3)
    return carray(_as_pointer(t[k, ADDRESS], np.int64), (t[k, SHAPE], t[k, SHAPE + 1], t[k, SHAPE + 2]))


@njit
def b1_1(t, k):
    """Return the bool 1-d array bound in row ``k`` of ``t``."""
    _check(t, k, B1, 1)
    return carray(_as_pointer(t[k, ADDRESS], np.bool_), (t[k, SHAPE],))


@njit
def b1_2(t, k):
    """Return the bool 2-d array bound in row ``k`` of ``t``."""
    _check(t, k, B1, 2)
    return carray(_as_pointer(t[k, ADDRESS], np.bool_), (t[k, SHAPE], t[k, SHAPE + 1]))


@njit
def b1_3(t, k):
    """Return the bool 3-d array bound in row ``k`` of ``t``."""
    _check(t, k, B1, 3)
    return carray(_as_pointer(t[k, ADDRESS], np.bool_), (t[k, SHAPE], t[k, SHAPE + 1], t[k, SHAPE + 2]))
