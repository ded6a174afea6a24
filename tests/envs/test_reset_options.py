"""Reset options apply to one episode and never change a space; the episode API order is enforced."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import evcorridor
from evcorridor.scenario.config import ConfigError

SHORT = {"horizon_s": 20, "warmup_s": 10, "ev_entry_time_s": (0.0, 5.0)}
# a change that keeps the spaces, and one that changes them, per env
SAME_SPACES = {
    "EVCorridor/Intersection-v2": {"demand_vph": (100.0, 100.0, 100.0, 100.0)},
    "EVCorridor/Corridor-v2": {"arterial_demand_vph": (100.0, 100.0)},
    "EVCorridor/Grid-v2": {"demand_vph": (100.0,)},
    "EVCorridor/Arterial-v2": {"arterial_demand_vph": (100.0, 100.0)},
    "EVCorridor/Roundabout-v3": {"demand_vph": (100.0, 100.0, 100.0, 100.0)},
    **dict.fromkeys(evcorridor.RESCO_IDS, {"demand_scale": 0.5}),
}
NEW_SPACES = {
    "EVCorridor/Intersection-v2": {"lanes": 2},
    "EVCorridor/Corridor-v2": {"junctions": 3},
    "EVCorridor/Grid-v2": {"rows": 2},
    "EVCorridor/Arterial-v2": {"side_lanes": (3,)},
    "EVCorridor/Roundabout-v3": {"action_mode": "raw"},
    **dict.fromkeys(evcorridor.RESCO_IDS, {"action_mode": "raw"}),
}


def _make(env_id: str):
    return gym.make(env_id, config=dict(SHORT)).unwrapped


@pytest.mark.parametrize("env_id", evcorridor.ALL_IDS)
def test_reset_config_applies_to_one_episode(env_id: str) -> None:
    env = _make(env_id)
    own = env.scenario
    plain, _ = env.reset(seed=3)
    ((key, value),) = SAME_SPACES[env_id].items()
    env.reset(seed=3, options={"config": {key: value}})
    assert getattr(env.scenario, key) == value
    again, _ = env.reset(seed=3)
    assert env.scenario == own and env.config == own.to_dict()
    np.testing.assert_array_equal(plain, again)


@pytest.mark.parametrize("env_id", evcorridor.ALL_IDS)
def test_reset_config_may_not_change_a_space(env_id: str) -> None:
    env = _make(env_id)
    env.reset(seed=0)
    spaces = (env.observation_space, env.action_space)
    ((key, value),) = NEW_SPACES[env_id].items()
    with pytest.raises(ConfigError, match=rf"'{key}'.*would change the observation or action space"):
        env.reset(seed=0, options={"config": {key: value}})
    assert (env.observation_space, env.action_space) == spaces
    with pytest.raises(RuntimeError, match=r"call reset\(\) before step\(\)"):
        env.step(0)  # the failed reset left no episode running
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    env.step(0)


def test_reset_config_is_validated_like_make() -> None:
    env = _make("EVCorridor/Intersection-v2")
    with pytest.raises(ConfigError, match="did you mean 'demand_vph'"):
        env.reset(options={"config": {"demand_vhp": (1, 2, 3, 4)}})
    with pytest.raises(ConfigError, match="'ev_entry_time_s'.*must end before horizon_s"):
        env.reset(options={"config": {"ev_entry_time_s": (0.0, 50.0)}})  # the env has horizon_s = 20
    with pytest.raises(ValueError, match=r"unknown reset option\(s\) \['seed'\]"):
        env.reset(options={"seed": 1})


def test_short_horizon_derives_the_entry_window(default_ids: tuple[str, ...]) -> None:
    # the docs' own example: no ev_entry_time_s given, so it follows the horizon
    for env_id in default_ids:
        env = gym.make(env_id, config={"horizon_s": 60}).unwrapped
        assert env.scenario.ev_entry_time_s == pytest.approx((6.0, 18.0))


@pytest.mark.parametrize("env_id", evcorridor.ALL_IDS)
def test_step_before_reset_is_a_clear_error(env_id: str) -> None:
    env = _make(env_id)
    with pytest.raises(RuntimeError, match=r"call reset\(\) before step\(\)"):
        env.step(0)
