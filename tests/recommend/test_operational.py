"""Operational recommendations: each rule fires in its situation, stays silent otherwise, and its
reason names the quantities of the state."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from constructed import intersection_observation

import evcorridor  # noqa: F401  (registers the ids)
from evcorridor.recommend import RecommendationController, Recommender
from evcorridor.recommend import operational as O


@pytest.fixture
def env():
    env = gym.make("EVCorridor/Intersection-v1", config={"sensing": "perfect"})
    env.reset(seed=0)
    return env


def _rules(recs) -> list[str]:
    return [r.rule for r in recs]


def test_a_quiet_junction_gets_no_recommendation(env) -> None:
    rec = Recommender(env)
    assert rec.recommend(intersection_observation(env.unwrapped, phase=0)) == []


def test_green_split_fires_for_a_much_longer_queue_after_min_green_only(env) -> None:
    u = env.unwrapped
    rec = Recommender(env)
    other = 2
    queue = np.zeros((4, u.layout.n))
    lanes = rec.phase_lanes(other) & ~rec.phase_lanes(0)
    queue[lanes] = 5.0
    recs = rec.recommend(intersection_observation(u, queue=queue, phase=0, t_state_s=30.0))
    assert _rules(recs) == ["green-split"] and recs[0].action == other
    assert f"{5.0 * lanes.sum():.0f} vehicles queued" in recs[0].reason and "vs 0" in recs[0].reason
    early = intersection_observation(u, queue=queue, phase=0, t_state_s=u.scenario.min_green_s - 1.0)
    assert rec.recommend(early) == []
    small = np.where(lanes, O.SPLIT_MIN_VEH / (2 * lanes.sum()), 0.0)
    assert rec.recommend(intersection_observation(u, queue=small, phase=0)) == []


def test_the_ambulance_brings_the_lane_and_then_preemption(env) -> None:
    u = env.unwrapped
    rec = Recommender(env)
    queue = np.zeros((4, u.layout.n))
    queue[1] = 1.0  # one halted on every lane of E: its green can wait while the ambulance is far
    far = intersection_observation(u, queue=queue, phase=0, ev=(1, 1, 230.0))
    recs = rec.recommend(far)
    assert _rules(recs) == ["emergency-lane"]
    assert recs[0].action == 0 + u.n_phases * 2 and f"{1.0 * u.layout.n:.0f} vehicles queued" in recs[0].reason
    near = intersection_observation(u, queue=queue, phase=0, ev=(1, 1, 60.0))
    recs = rec.recommend(near)
    assert _rules(recs)[:1] == ["preemption"] and "60 m out on E" in recs[0].reason


def test_the_follower_combines_the_phase_and_the_lane(env) -> None:
    u = env.unwrapped
    controller = RecommendationController.for_env(env, record=True)
    queue = np.zeros((4, u.layout.n))
    queue[1] = 1.0
    action, _ = controller.predict(intersection_observation(u, queue=queue, phase=0, ev=(1, 1, 230.0)))
    assert action == 0 + u.n_phases * 2  # phase kept, E's lane open
    assert _rules(controller.log[-1]) == ["emergency-lane"]


def test_the_follower_runs_an_episode_from_the_registry() -> None:
    from evcorridor.controllers import registry

    env = gym.make("EVCorridor/Intersection-v1", config={"horizon_s": 120.0, "ev_entry_time_s": (10.0, 20.0)})
    obs, _ = env.reset(seed=1)
    controller = registry.get("recommendations").make(env)
    info: dict = {}
    while "metrics" not in info:
        action, _ = controller.predict(obs)
        assert env.action_space.contains(action)
        obs, _, _, _, info = env.step(action)
    assert info["metrics"]["ev_completed"]
