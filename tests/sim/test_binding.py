"""Bound calls (evcorridor.sim.binding): the kernel and the sensing pass through address tables give the same
results as plain calls, on every env; what cannot be bound is called plainly."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from numba import njit, types

import evcorridor
from evcorridor.envs import network_observation, observation
from evcorridor.envs.intersection import IntersectionEnv
from evcorridor.envs.network_observation import sense_lanes
from evcorridor.sim import binding as B
from evcorridor.sim import kernel as K


def _plain(function, arrays) -> B.Bound:
    return B.Bound(lambda *lead: function(*lead, *arrays), tuple(arrays), False)


@pytest.mark.parametrize("env_id", evcorridor.ENV_IDS)
def test_bound_calls_equal_plain_calls(env_id: str) -> None:
    bound, plain = (gym.make(env_id, config={"warmup_s": 30.0}).unwrapped for _ in range(2))
    obs_b, _ = bound.reset(seed=2)
    obs_p, _ = plain.reset(seed=2)
    fast = (bound.core._kernel_call, bound._sense_call, bound._observe_call)
    assert all(call.fast for call in fast), "every env binds (the fast calls are used)"
    assemble = observation.assemble if isinstance(plain, IntersectionEnv) else network_observation.assemble
    plain.core._kernel_call = _plain(K.advance, plain.core._kernel_call.arrays)
    plain._sense_call = _plain(sense_lanes, plain._sense_call.arrays)
    plain._observe_call = _plain(assemble, plain._observe_call.arrays)
    for t in range(120):
        obs_b, r_b, *_ = bound.step(t // 15 % bound.action_space.n)
        obs_p, r_p, *_ = plain.step(t // 15 % plain.action_space.n)
        np.testing.assert_array_equal(obs_b, obs_p)
        assert r_b == r_p
    for a, b in zip(bound.core._kernel_call.arrays, plain.core._kernel_call.arrays, strict=True):
        np.testing.assert_array_equal(a, b)
    assert bound.core.si[K.SI_N] > 10, "traffic in the network"


@njit(cache=True)
def _scale(k, x, a, m, flags):
    if k < 0:
        raise ValueError("k must not be negative")
    a[:] *= x
    m[-1, -1] = k
    flags[0] = True


LEADING = (types.int64, types.float64)


def test_bound_call_writes_into_the_arrays_and_raises_what_the_function_raises() -> None:
    a, m, flags = np.ones(3), np.zeros((2, 3), dtype=np.int64), np.zeros(4, dtype=bool)
    bound = B.bind(_scale, LEADING, (a, m, flags))
    assert bound.fast
    bound.call(7, 2.5)
    np.testing.assert_array_equal(a, 2.5)
    assert m[1, 2] == 7 and flags[0]
    with pytest.raises(ValueError, match="must not be negative"):
        bound.call(-1, 1.0)
    with pytest.raises(Exception, match="do not match"):
        bound.call(1.5, 1.0)  # a float where the compiled code takes an int64


@pytest.mark.parametrize(
    "odd",
    [np.ones(6)[::2], np.ones(3, dtype=np.int32), np.ones(()), np.ones((1, 1, 1, 1)), "not an array"],
    ids=["strided", "int32", "0-d", "4-d", "str"],
)
def test_what_cannot_be_bound_is_called_plainly(odd) -> None:
    calls = []
    bound = B.bind(lambda *args: calls.append(args), LEADING, (odd,))
    assert not bound.fast
    bound.call(1, 2.0)
    assert calls == [(1, 2.0, odd)]


def test_read_only_arrays_are_not_bound() -> None:
    a = np.ones(3)
    a.flags.writeable = False
    assert not B.bind(_scale, LEADING, (a, np.zeros((1, 1), dtype=np.int64), np.zeros(1, dtype=bool))).fast


def test_arrays_bound_by_name_follow_the_parameters_and_refuse_a_mismatch() -> None:
    core = gym.make("EVCorridor/Intersection-v2").unwrapped.core
    args = dict(core._args)
    swapped = {**args, "g_left": args["g_right"], "g_right": args["g_left"]}
    assert B.by_name(K.advance, 1, swapped)[list(args).index("g_left")] is args["g_right"]
    del args["g_left"]
    args["g_lefft"] = core.graph.left
    with pytest.raises(TypeError, match=r"missing \['g_left'\], unknown \['g_lefft'\]"):
        B.bind(K.advance, (types.int64,), args)
