"""Every registered env id (built-in and RESCO; RESCO's but one in the slow run, tests/conftest.py): checkers, seeded determinism, pickling, spawn subprocess."""

from __future__ import annotations

import multiprocessing as mp
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import evcorridor

SHORT = {"horizon_s": 40, "warmup_s": 30, "ev_entry_time_s": (0.0, 10.0)}


def _make(env_id: str, **kwargs):
    return gym.make(env_id, config=dict(SHORT), **kwargs)


@pytest.mark.parametrize("env_id", evcorridor.ALL_IDS)
def test_gymnasium_check_env(env_id: str) -> None:
    env = _make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=False)


@pytest.mark.parametrize("env_id", evcorridor.ALL_IDS)
def test_sb3_check_env(env_id: str) -> None:
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check_env(_make(env_id).unwrapped, warn=True)


# options that change an env's geometry: the checkers and determinism again, with the option set
GEOMETRY_OPTIONS = [
    ("EVCorridor/Intersection-v2", {"arm_headings_deg": (330.0, 60.0, 160.0, 250.0)}),
    ("EVCorridor/Intersection-v2", {"arm_headings_deg": (20.0, 90.0, 200.0, 270.0), "lanes": 4}),
]


@pytest.mark.parametrize(("env_id", "option"), GEOMETRY_OPTIONS, ids=["skewed", "skewed-4-lanes"])
def test_checkers_and_determinism_with_geometry_options(env_id: str, option: dict) -> None:
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gym.make(env_id, config={**SHORT, **option}).unwrapped, skip_render_check=False)
        sb3_check_env(gym.make(env_id, config={**SHORT, **option}).unwrapped, warn=True)
    runs = [_rollout(gym.make(env_id, config={**SHORT, **option}), seed=3) for _ in range(2)]
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    assert runs[0][1] == runs[1][1] and runs[0][2]["metrics"] == runs[1][2]["metrics"]


def _rollout(env, seed: int, steps: int = 40) -> tuple[np.ndarray, list[float], dict]:
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    trace, rewards, info = [obs], [], {}
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(int(rng.integers(env.action_space.n)))
        trace.append(obs)
        rewards.append(r)
        if term or trunc:
            break
    return np.array(trace), rewards, info


@pytest.mark.parametrize("env_id", evcorridor.ALL_IDS)
def test_seeded_determinism_any_order(env_id: str) -> None:
    a = _make(env_id)
    obs_a, rew_a, info_a = _rollout(a, seed=3)
    # another env built and stepped in between must not change anything
    other = gym.make(env_id, config={"idm_preset": "highway-env", "speed_limit_mps": 11.0})
    _rollout(other, seed=11)
    b = _make(env_id)
    obs_b, rew_b, info_b = _rollout(b, seed=3)
    np.testing.assert_array_equal(obs_a, obs_b)
    assert rew_a == rew_b
    assert info_a["metrics"] == info_b["metrics"]
    # and a different seed gives a different episode
    obs_c, _, _ = _rollout(_make(env_id), seed=4)
    assert not np.array_equal(obs_a, obs_c)


@pytest.mark.parametrize("env_id", evcorridor.ALL_IDS)
def test_pickle_mid_episode(env_id: str) -> None:
    env = _make(env_id).unwrapped
    env.reset(seed=5)
    for _ in range(10):
        env.step(1 % env.action_space.n)
    clone = pickle.loads(pickle.dumps(env))
    for k in range(20):
        o1, r1, *_ = env.step(k % env.action_space.n)
        o2, r2, *_ = clone.step(k % env.action_space.n)
        np.testing.assert_array_equal(o1, o2)
        assert r1 == r2


def _spawn_rollout(env_id: str, queue) -> None:
    import gymnasium as gym

    import evcorridor  # noqa: F401  (registers the ids in the fresh interpreter)

    env = gym.make(env_id, config=dict(SHORT))
    obs, _ = env.reset(seed=7)
    for _ in range(15):
        obs, *_ = env.step(2 % env.action_space.n)
    queue.put(obs)


@pytest.mark.parametrize("env_id", evcorridor.ALL_IDS)
def test_make_in_spawn_subprocess(env_id: str) -> None:
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    proc = ctx.Process(target=_spawn_rollout, args=(env_id, queue))
    proc.start()
    remote = queue.get(timeout=240)
    proc.join(timeout=60)
    assert proc.exitcode == 0
    env = _make(env_id)
    obs, _ = env.reset(seed=7)
    for _ in range(15):
        obs, *_ = env.step(2 % env.action_space.n)
    np.testing.assert_array_equal(remote, obs)


@pytest.mark.parametrize("env_id", evcorridor.ALL_IDS)
def test_render_rgb_array(env_id: str) -> None:
    env = _make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    env.step(0)
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
    assert frame.std() > 5  # not a blank frame


@pytest.mark.parametrize("env_id", ["EVCorridor/Intersection-v2", "EVCorridor/Corridor-v2", "EVCorridor/Grid-v2"])
def test_the_v0_ids_point_to_the_current_version(env_id: str) -> None:
    # v1 changed dynamics, observations and metrics; v0 is gone and gymnasium says so by name
    old = env_id.replace("-v2", "-v0")
    with pytest.warns(DeprecationWarning), pytest.raises(gym.error.DeprecatedEnv, match=env_id):
        gym.make(old)


HIGHWAY_VEHICLE_API = {
    "_simulate": (),
    "simplify": (),
    "change_vehicles": ("highway_env.vehicle.behavior.IDMVehicle",),
    "set_preferred_lane": (0,),
    "set_route_at_intersection": ("o1",),
    "set_vehicle_field": (("speed", 1.0),),
    "call_vehicle_method": (("act", ()),),
    "randomize_behavior": (),
    "to_finite_mdp": (),
}


@pytest.mark.parametrize("env_id", evcorridor.ALL_IDS)
def test_highway_env_vehicle_api_says_what_to_use_instead(env_id: str) -> None:
    env = _make(env_id).unwrapped
    env.reset(seed=0)
    for name, args in HIGHWAY_VEHICLE_API.items():
        with pytest.raises(NotImplementedError, match=rf"{name}\(\) is highway-env's vehicle-object API"):
            getattr(env, name)(*args)
    assert env.get_available_actions() == list(range(env.action_space.n))


@pytest.mark.parametrize("env_id", evcorridor.ALL_IDS)
def test_every_path_ends_where_the_lane_after_it_begins(env_id: str) -> None:
    # (a turn's arc on a skewed junction once swept a quarter circle whatever its angle: 25 m off on cologne8)
    net = gym.make(env_id).unwrapped.network
    g = net.graph
    for c in np.flatnonzero(g.next >= 0):
        end, start = net.lanes[c].position(net.lanes[c].length, 0), net.lanes[g.next[c]].position(0, 0)
        assert np.linalg.norm(end - start) < 0.05, (c, end, start)
