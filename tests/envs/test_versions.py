"""The legacy ids: -v1 is -v2's dynamics with v1's default reward weights; Roundabout-v2 keeps its released entry
rule beside Roundabout-v3."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import evcorridor
from evcorridor.envs.metrics import weighted_reward
from evcorridor.envs.registration import LEGACY_IDS, env_class
from evcorridor.scenario.config import V1_REWARD_WEIGHTS, RewardWeights


def test_every_current_id_has_its_v1_registered() -> None:
    assert set(LEGACY_IDS.values()) == set(evcorridor.ENV_IDS)
    assert {i.rsplit("-v", 1)[0] + "-v1" for i in evcorridor.ENV_IDS} <= set(LEGACY_IDS)
    for old in LEGACY_IDS:
        assert old in gym.registry


@pytest.mark.parametrize("lanes", [1, 2])
def test_roundabout_v2_keeps_its_entry_rule(lanes: int) -> None:
    # v1 and v2 share v2's rule (the start-up to the line on top of 4.98 s); v3 counts from where a driver stands
    # and takes HCM's critical headway per lane count; same seed, same arrivals, so only the entries differ
    cores = {v: gym.make(f"EVCorridor/Roundabout-v{v}", config={"lanes": lanes}).unwrapped for v in (1, 2, 3)}
    for env in cores.values():
        env.reset(seed=0)
    settings = {
        v: (env.core.settings.give_way_head_start, env.core.settings.critical_gap_s) for v, env in cores.items()
    }
    assert settings == {1: (False, 4.98), 2: (False, 4.98), 3: (True, 4.98 if lanes == 1 else 4.54)}
    assert env_class("EVCorridor/Roundabout-v2") is not env_class("EVCorridor/Roundabout-v3")
    assert issubclass(env_class("EVCorridor/Roundabout-v1"), env_class("EVCorridor/Roundabout-v2"))


@pytest.mark.parametrize("old", ["EVCorridor/Intersection-v1", "EVCorridor/Corridor-v1"])
def test_v1_is_v2_with_the_v1_reward(old: str) -> None:
    new = LEGACY_IDS[old]
    assert env_class(old).config_class().reward_weights.model_dump() == {
        "ev_delay": 1.0,
        "others_delay": 0.02,
        "queue": 0.01,
        "switch": 0.1,
    }
    assert gym.make(new).unwrapped.scenario.reward_weights == RewardWeights()
    envs = [gym.make(i, config={"horizon_s": 40}) for i in (old, new)]
    (o1, _), (o2, _) = (e.reset(seed=3) for e in envs)
    rng = np.random.default_rng(0)
    for _ in range(40):
        a = int(rng.integers(envs[0].action_space.n))
        (o1, r1, _, t1, i1), (o2, r2, _, t2, i2) = (e.step(a) for e in envs)
        np.testing.assert_array_equal(o1, o2)
        assert i1["rewards"] == i2["rewards"]
        assert r1 == pytest.approx(weighted_reward(i1["rewards"], V1_REWARD_WEIGHTS))
        assert r2 == pytest.approx(weighted_reward(i2["rewards"], RewardWeights()))
    assert t1 and t2 and i1["metrics"] == i2["metrics"]


def test_v1_user_config_still_applies() -> None:
    # a nested key keeps v1's other defaults (not v2's)
    env = gym.make("EVCorridor/Intersection-v1", config={"reward_weights": {"queue": 0.5}})
    assert env.unwrapped.scenario.reward_weights == V1_REWARD_WEIGHTS.replace(queue=0.5)
    assert env.unwrapped.scenario.reward_weights.ev_delay == 1.0
