"""Action validation shared by every env: a precise error instead of undefined behaviour.

Accepted: Python ints and numpy integers; for ``Discrete`` also a 0-d or shape-(1,)
integer array (what vectorized agents such as SB3's pass). Refused: bools (``True`` is
not an action index), floats even when integral (``1.0`` usually means a continuous
policy was plugged into a discrete space), strings, None, and arrays of another shape.

>>> import numpy as np
>>> check_discrete_action(np.array([2]), 4)  # as SB3's vectorized agents pass it
2
>>> check_discrete_action(1.0, 4)
Traceback (most recent call last):
...
ValueError: invalid action 1.0: expected an integer in [0, 4) (Discrete(4)), got a float; floats are refused, even integral ones: cast with int()
>>> check_multidiscrete_action([1, 5], np.array([4, 2]), ["phase[j0]", "emergency_lane[approach 1]"])
Traceback (most recent call last):
...
ValueError: invalid action: entry 1 (emergency_lane[approach 1]) = 5, allowed 0..1 (MultiDiscrete([4, 2]))
"""

from __future__ import annotations

from typing import Any

import numpy as np


def _is_int(value: Any) -> bool:
    """Return whether ``value`` is an integer scalar (bools excluded)."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _kind(action: Any) -> str:
    """Return a short description of what ``action`` is, for error messages."""
    if isinstance(action, np.ndarray):
        return f"an array of shape {action.shape} and dtype {action.dtype}"
    return f"a {type(action).__name__}"


def check_discrete_action(action: Any, n: int) -> int:
    """Return ``action`` as an int in [0, n); raise ValueError naming it and the space otherwise."""
    if type(action) is int or type(action) is np.int64:  # the usual actions, checked first (every step)
        if 0 <= action < n:
            return int(action)
    space = f"Discrete({n})"
    if _is_int(action):
        a = int(action)
    elif isinstance(action, np.ndarray) and action.shape in ((), (1,)) and np.issubdtype(action.dtype, np.integer):
        a = int(action.reshape(-1)[0])
    else:
        hint = ""
        if isinstance(action, np.ndarray) and action.shape not in ((), (1,)):
            hint = "; pass a scalar or an array of shape () or (1,)"
        elif isinstance(action, (float, np.floating)) or (
            isinstance(action, np.ndarray) and np.issubdtype(action.dtype, np.floating)
        ):
            hint = "; floats are refused, even integral ones: cast with int()"
        raise ValueError(
            f"invalid action {action!r}: expected an integer in [0, {n}) ({space}), got {_kind(action)}{hint}"
        )
    if not 0 <= a < n:
        raise ValueError(f"invalid action {a}: outside the action space {space}, valid actions are 0..{n - 1}")
    return a


def check_multidiscrete_action(action: Any, nvec: np.ndarray, names: list[str]) -> np.ndarray:
    """Return ``action`` as an int64 vector within ``nvec``; raise ValueError naming the problem and the space."""
    try:
        a = np.asarray(action)
    except (ValueError, TypeError):  # ragged nesting
        a = None
    if a is None or a.shape != nvec.shape or a.dtype.kind not in "iu":  # bool is not an integer kind
        space = f"MultiDiscrete({nvec.tolist()})"
        expected = f"expected {nvec.shape[0]} integers ({space})"
        if a is None:
            raise ValueError(f"invalid action {action!r}: {expected}, got a ragged {type(action).__name__}")
        if a.shape != nvec.shape:
            raise ValueError(f"invalid action {action!r}: {expected}, got shape {a.shape}")
        raise ValueError(f"invalid action {action!r}: {expected}, got dtype {a.dtype}")
    bad = np.flatnonzero((a < 0) | (a >= nvec))
    if bad.size:
        i = int(bad[0])
        raise ValueError(
            f"invalid action: entry {i} ({names[i]}) = {int(a[i])}, allowed 0..{int(nvec[i]) - 1} "
            f"(MultiDiscrete({nvec.tolist()}))"
        )
    return a.astype(np.int64)
