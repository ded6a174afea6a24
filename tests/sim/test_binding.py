"""The kernel called through an address table: the same simulation as the plain call, on every env."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from numba import njit

import evcorridor
from evcorridor.sim import binding as B


@pytest.mark.parametrize("env_id", evcorridor.ENV_IDS)
def test_bound_kernel_call_equals_the_plain_call(env_id: str) -> None:
    bound, plain = (gym.make(env_id, config={"warmup_s": 30.0}).unwrapped for _ in range(2))
    bound.reset(seed=2)
    plain.reset(seed=2)
    assert bound.core._table is not None, "every env's kernel arguments bind (the fast call is used)"
    plain.core._table = None  # the plain numba call of the same kernel
    for t in range(120):
        bound.step(t // 15 % bound.action_space.n)
        plain.step(t // 15 % plain.action_space.n)
    for a, b in zip(bound.core._args, plain.core._args, strict=True):
        np.testing.assert_array_equal(a, b)
    assert bound.core.si[0] > 10, "traffic in the network"


def test_address_table_refuses_what_it_cannot_bind() -> None:
    assert B.address_table([np.zeros((3, 4)), np.zeros(2, dtype=np.int64)]) is not None
    assert B.address_table([np.zeros((3, 4))[:, ::2]]) is None  # not C-contiguous
    assert B.address_table([np.zeros(3, dtype=np.float32)]) is None  # another dtype
    assert B.address_table([np.zeros(())]) is None  # 0-d


@njit
def _sum_f8_1(t):
    return B.f8_1(t, 0).sum()


@njit
def _fill_i8_2(t, value):
    B.i8_2(t, 0)[:] = value


def test_views_share_memory_and_check_the_dtype() -> None:
    x = np.arange(5.0)
    assert _sum_f8_1(B.address_table([x])) == 10.0
    m = np.zeros((2, 3), dtype=np.int64)
    _fill_i8_2(B.address_table([m]), 7)
    assert (m == 7).all(), "a view writes into the bound array"
    with pytest.raises(TypeError, match="another dtype"):
        _sum_f8_1(B.address_table([np.arange(5)]))  # int64 where float64 is expected
    with pytest.raises(TypeError, match="another dtype"):
        _fill_i8_2(B.address_table([np.zeros(3, dtype=np.int64)]), 1)  # 1-d where 2-d is expected
