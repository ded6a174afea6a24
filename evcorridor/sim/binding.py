"""Cheap calls of compiled functions that take many arrays: the arrays are bound once into an address table.

numba unboxes every array argument at every call (about 0.3 us each); the kernel takes 49 of
them, which costs more than a substep of a small network. :func:`bind` binds the arrays once: an
int64 table holds a row per array (address, dtype code, ndim, shape), and a tiny compiled caller
rebuilds the arrays from it in machine code (the same memory, no copy) and calls the function's
own compiled code by address, as numba calls its functions (its exceptions propagate). Nothing
is compiled twice, and an edit of the function is always what runs.

A bound call is only valid while its arrays are: :class:`Bound` keeps them referenced, and its
owner binds again when it replaces one (``TrafficCore`` on reset). Only C-contiguous, writeable
float64, float32, int64 and bool arrays of 1 to 3 dimensions bind; otherwise, and when nothing is
compiled (``NUMBA_DISABLE_JIT``), :func:`bind` returns a plain call.

numba's on-disk cache does not notice edits to the *other* files a cached function compiles in
(it would keep running their old code). A compiled function that does so is made in a factory
whose closure holds :func:`source_digest` of those files: closure values are part of numba's
cache key, so an edit there recompiles it. The closure must hold nothing else (a dispatcher there
would change the key at every run).

>>> from numba import njit, types
>>> @njit
... def scale_into(k, out, x):
...     for i in range(x.shape[0]):
...         out[i] = k * x[i]
>>> x, out = np.arange(3.0), np.zeros(3)
>>> bound = bind(scale_into, (types.float64,), {"out": out, "x": x})  # by name: two arrays are never swapped
>>> bound.fast
True
>>> bound.call(2.0)
>>> out.tolist()
[0.0, 2.0, 4.0]
>>> x[:] = 10.0  # the same memory: the bound call sees changes made in place
>>> bound.call(0.5)
>>> out.tolist()
[5.0, 5.0, 5.0]
"""

from __future__ import annotations

import hashlib
import inspect
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import cache, partial
from types import ModuleType

import numpy as np
from llvmlite import ir
from numba import config, njit, types
from numba.core import cgutils
from numba.core.dispatcher import Dispatcher
from numba.core.errors import TypingError
from numba.core.extending import intrinsic

ADDRESS, SHAPE = 0, 3  # table columns: address, dtype code, ndim, then up to MAX_NDIM extents
MAX_NDIM = 3
N_COLUMNS = SHAPE + MAX_NDIM
_CODES = {np.dtype(np.float64): "f8", np.dtype(np.float32): "f4", np.dtype(np.int64): "i8", np.dtype(np.bool_): "b1"}
_DTYPES = {"f8": types.float64, "f4": types.float32, "i8": types.int64, "b1": types.boolean}


def source_digest(*modules: ModuleType) -> str:
    """Return a digest of the source files of ``modules`` and of this module, for a compiled function's
    closure (see the module docstring)."""
    h = hashlib.sha256()
    for module in (*modules, sys.modules[__name__]):
        with open(inspect.getsourcefile(module), "rb") as f:
            h.update(f.read())
    return h.hexdigest()


@dataclass(frozen=True)
class Bound:
    """A function with its arrays bound: ``call(*leading)`` runs ``function(*leading, *arrays)``."""

    call: Callable[..., None]
    arrays: tuple[np.ndarray, ...]  # kept referenced: the table holds their addresses only
    fast: bool  # through the address table (False: a plain call)


def bind(
    function: Dispatcher, leading: tuple[types.Type, ...], arrays: Sequence[np.ndarray] | Mapping[str, np.ndarray]
) -> Bound:
    """Return ``function`` (compiled, returning None) bound to ``arrays``, its last arguments, after
    scalars of the numba types ``leading``; a plain call when the arrays cannot be bound.

    Given as a mapping, the arrays are matched to ``function``'s parameters by name (a sequence
    must already be in parameter order): a missing or unknown name raises ``TypeError``, so two
    arrays of one type can never be swapped silently."""
    if isinstance(arrays, Mapping):
        arrays = by_name(function, len(leading), arrays)
    arrays = tuple(arrays)
    tokens = [_token(a) for a in arrays]
    if config.DISABLE_JIT or None in tokens:
        return Bound(lambda *lead: function(*lead, *arrays), arrays, False)
    table = np.zeros((len(arrays), N_COLUMNS), dtype=np.int64)
    for k, a in enumerate(arrays):
        table[k, ADDRESS] = a.ctypes.data
        table[k, SHAPE : SHAPE + a.ndim] = a.shape
    spec = " ".join(str(t) for t in leading) + "|" + " ".join(tokens)
    caller = _caller(spec)
    address = _native_address(function, leading, spec)
    return Bound(partial(caller, address, table), arrays, True)


def by_name(function: Dispatcher, n_leading: int, arrays: Mapping[str, np.ndarray]) -> tuple[np.ndarray, ...]:
    """Return ``arrays`` in the order of ``function``'s parameters after its first ``n_leading``; raises
    ``TypeError`` naming every parameter without an array and every array without a parameter."""
    names = _parameters(function)[n_leading:]
    missing = [n for n in names if n not in arrays]
    unknown = [n for n in arrays if n not in names]
    if missing or unknown:
        raise TypeError(
            f"{getattr(function, '__name__', function)}: arrays bound by name must match its parameters; "
            f"missing {missing}, unknown {unknown}"
        )
    return tuple(arrays[n] for n in names)


@cache
def _parameters(function: Dispatcher) -> tuple[str, ...]:
    """Return the names of ``function``'s parameters (read once: envs bind again at every reset)."""
    return tuple(inspect.signature(getattr(function, "py_func", function)).parameters)


def _token(a: np.ndarray) -> str | None:
    """Return the spec token ("f8:2": dtype, ndim) of an array that binds, else None."""
    code = _CODES.get(a.dtype) if isinstance(a, np.ndarray) else None
    if code is None or not 1 <= a.ndim <= MAX_NDIM or not (a.flags.c_contiguous and a.flags.writeable):
        return None
    return f"{code}:{a.ndim}"


@cache
def _array_types(spec: str) -> tuple[types.Array, ...]:
    """Return the numba types of the arrays a spec ("leading types|f8:2 i8:1 ...") names."""
    return tuple(types.Array(_DTYPES[tok[:2]], int(tok[3:]), "C") for tok in spec.split("|")[1].split())


_native_addresses: dict[tuple, int] = {}


def _native_address(function: Dispatcher, leading: tuple[types.Type, ...], spec: str) -> int:
    """Return the address of ``function``'s compiled code for the scalars ``leading`` and the arrays ``spec``
    names (compiled, or loaded from its cache, on first use; looked up by the spec, not by the numba types,
    whose hashing costs more than the rest of a bind)."""
    key = (function, spec)
    if key not in _native_addresses:
        argtypes = (*leading, *_array_types(spec))
        function.compile(argtypes)
        compiled = function.overloads[argtypes]
        _native_addresses[key] = compiled.library.get_pointer_to_function(compiled.fndesc.llvm_func_name)
    return _native_addresses[key]


@intrinsic(prefer_literal=True)
def _call_bound(typingctx, address, leading, table, spec):  # noqa: ARG001
    """Call the compiled function at ``address`` with the values of the tuple ``leading``, then the arrays
    bound in ``table`` as the literal ``spec`` describes them (compiled code only). Returns None."""
    if not isinstance(spec, types.StringLiteral):
        return None  # typed again with the literal
    if " ".join(str(t) for t in leading.types) != spec.literal_value.split("|")[0]:
        raise TypingError(f"bound call: arguments {leading.types} do not match {spec.literal_value!r}")
    array_types = _array_types(spec.literal_value)
    argtypes = (*leading.types, *array_types)

    def codegen(context, builder, signature, args):
        addr, lead, tab, _spec = args
        data = context.make_array(signature.args[2])(context, builder, tab).data
        intp = context.get_value_type(types.intp)

        def cell(row: int, col: int) -> ir.Value:
            return builder.load(builder.gep(data, [ir.Constant(intp, row * N_COLUMNS + col)]))

        values = [builder.extract_value(lead, i) for i in range(len(leading.types))]
        for row, array_type in enumerate(array_types):
            view = context.make_array(array_type)(context, builder)
            itemsize = context.get_abi_sizeof(context.get_data_type(array_type.dtype))
            shape = [cell(row, SHAPE + d) for d in range(array_type.ndim)]
            strides, step = [], ir.Constant(intp, itemsize)
            for extent in reversed(shape):  # C order
                strides.insert(0, step)
                step = builder.mul(step, extent)
            context.populate_array(
                view,
                data=builder.inttoptr(cell(row, ADDRESS), view.data.type),
                shape=cgutils.pack_array(builder, shape),
                strides=cgutils.pack_array(builder, strides),
                itemsize=ir.Constant(intp, itemsize),
                meminfo=None,
            )
            values.append(view._getvalue())
        callee_type = context.call_conv.get_function_type(types.none, argtypes)
        callee = builder.inttoptr(addr, callee_type.as_pointer())
        status, _ = context.call_conv.call_function(builder, callee, types.none, argtypes, values)
        with cgutils.if_unlikely(builder, status.is_error):
            context.call_conv.return_status_propagate(builder, status)
        return context.get_dummy_value()

    return types.none(address, leading, table, spec), codegen


_callers: dict[str, Dispatcher] = {}


def _caller(spec: str) -> Dispatcher:
    """Return the compiled ``caller(address, table, *leading)`` for ``spec`` (one per spec, cached on disk)."""
    if spec not in _callers:
        _callers[spec] = _make_caller(spec, source_digest())
    return _callers[spec]


def _make_caller(spec: str, sources: str) -> Dispatcher:
    """Return a new compiled caller; ``spec`` and ``sources`` are its closure (its cache key)."""

    @njit(cache=True)
    def caller(address, table, *leading):
        sources  # noqa: B018  (referenced: a closure value)
        _call_bound(address, leading, table, spec)

    return caller
