"""Invalid actions are rejected with a message naming the action and the space."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import evcorridor

ENV = "EVCorridor/Intersection-v2"


@pytest.fixture()
def env():
    e = gym.make(ENV, config={"horizon_s": 20, "warmup_s": 10, "ev_entry_time_s": (0.0, 5.0)}).unwrapped
    e.reset(seed=0)
    return e


@pytest.mark.parametrize("bad", [20, -1, 1000])
def test_out_of_space(env, bad: int) -> None:
    with pytest.raises(ValueError, match=rf"invalid action {bad}: outside the action space Discrete\(20\)"):
        env.step(bad)


@pytest.mark.parametrize("bad", [1.5, "2", None, True, np.array([1.0]), [1, 2]])
def test_wrong_type(env, bad) -> None:
    with pytest.raises(ValueError, match=r"invalid action .*: expected an integer in \[0, 20\)"):
        env.step(bad)


def test_numpy_integers_are_accepted(env) -> None:
    env.step(np.int64(3))
    env.step(np.array(7))
    env.step(np.array([2]))


def test_step_after_end_raises(env) -> None:
    done = False
    while not done:
        *_, trunc, _ = env.step(0)
        done = trunc
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(0)


def test_emergency_lane_action_opens_the_lane(env) -> None:
    p = env.n_phases
    obs, *_ = env.step(0 + p * 3)  # open on S (emergency 3 -> approach 2)
    assert env.decode(obs).emergency_lane == 2
    assert env.core.em_lane[env.network.graph.entry_lanes[2, 0]]
    obs, *_ = env.step(0)
    assert env.decode(obs).emergency_lane == -1
    assert not env.core.em_lane.any()


# ---------------------------------------------------------------- every action type x every env
MATRIX_CONFIG = {"horizon_s": 60, "warmup_s": 5, "ev_entry_time_s": (0.0, 5.0)}
RAW_ENVS = [e for e in evcorridor.ALL_IDS if e != ENV]  # the network envs also have a MultiDiscrete mode


def _discrete_cases(n: int) -> tuple[list, list]:
    ints = [np.int8, np.int16, np.int32, np.int64, np.uint8, np.uint16, np.uint32, np.uint64]
    k1, k2 = min(1, n - 1), min(2, n - 1)  # (Roundabout-v3 has the one action 0)
    valid = [0, n - 1, *(t(k1) for t in ints), np.array(k1), np.array([k1]), np.array([k2], dtype=np.int32)]
    valid += [np.array(k1, dtype=np.uint16)]
    invalid = [1.0, np.float32(1.0), np.float64(2.0), True, False, np.bool_(True), "1", b"1", None, 1 + 0j, {}]
    invalid += [-1, n, 10**30, np.int64(-1), np.uint64(n), [1], (1,), [[1]], np.array([[1]]), np.array([[[1]]])]
    invalid += [np.array([1, 2]), np.array([]), np.array([1.0]), np.array(1.0), np.array([True]), np.array(["1"])]
    return valid, invalid


def _multidiscrete_cases(nvec: np.ndarray) -> tuple[list, list]:
    n = nvec.shape[0]
    zeros = np.zeros(n, dtype=np.int64)
    valid = [zeros, zeros.tolist(), tuple(zeros.tolist()), zeros.astype(np.int32), zeros.astype(np.uint8), nvec - 1]
    too_big, negative = zeros.copy(), zeros.copy()
    too_big[-1], negative[0] = nvec[-1], -1
    invalid = [zeros[:-1], np.zeros(n + 1, dtype=np.int64), zeros.reshape(1, n), zeros.astype(np.float64)]
    invalid += [zeros.astype(bool), ["0"] * n, None, 0, np.int64(0), too_big, negative, [[0], [0, 0]]]
    invalid += [[0.0] * n, [True] * n, "0" * n]
    return valid, invalid


def _check_matrix(env, valid: list, invalid: list, space: str) -> None:
    env.reset(seed=0)
    for action in invalid:
        with pytest.raises(ValueError, match=r"invalid action") as err:
            env.step(action)
        assert space in str(err.value), (action, str(err.value))
    for action in valid:
        env.step(action)


@pytest.mark.parametrize("env_id", evcorridor.ALL_IDS)
def test_every_action_type_discrete(env_id: str) -> None:
    env = gym.make(env_id, config=MATRIX_CONFIG).unwrapped
    n = int(env.action_space.n)
    _check_matrix(env, *_discrete_cases(n), f"Discrete({n})")


@pytest.mark.parametrize("env_id", RAW_ENVS)
def test_every_action_type_multidiscrete(env_id: str) -> None:
    env = gym.make(env_id, config={**MATRIX_CONFIG, "action_mode": "raw"}).unwrapped
    nvec = env.action_space.nvec
    _check_matrix(env, *_multidiscrete_cases(nvec), "MultiDiscrete(")
