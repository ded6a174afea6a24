"""The hybrid: advice features that agree with the rules, advice while exploring, the mask."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from evcorridor.envs.operator import OPERATOR_ACTIONS  # noqa: E402
from evcorridor.learning.hybrid import (  # noqa: E402
    AdvisedDQN,
    AdvisedObservation,
    Advisor,
    MaskedDQNPolicy,
    advice_of,
)
from evcorridor.recommend.operational import RecommendationController  # noqa: E402

INTERSECTION = "EVCorridor/Intersection-v2"
CORRIDOR = "EVCorridor/Corridor-v2"


def _episode_features(env_id: str, steps: int, seed: int = 0) -> list[tuple[np.ndarray, np.ndarray]]:
    env = gym.make(env_id, config={"horizon_s": float(steps)})
    advisor = Advisor(env)
    obs, _ = env.reset(seed=seed)
    out = []
    for _ in range(steps):
        out.append((obs, advisor.features(obs)))
        obs, *_ = env.step(0)
    return out


def test_intersection_advice_is_what_following_the_recommendations_does() -> None:
    env = gym.make(INTERSECTION, config={"horizon_s": 120.0})
    advisor, rules = Advisor(env), RecommendationController.for_env(env)
    n = env.action_space.n
    obs, _ = env.reset(seed=1)
    fired = set()
    for _ in range(120):
        f = advisor.features(obs)
        advice, allowed = advice_of(f[None], n)
        assert int(advice[0]) == int(rules.predict(obs)[0])
        fired |= {rule for rule, flag in zip(advisor.rules, f[:3], strict=True) if flag}
        if f[0]:  # preemption: only the preempted phase is allowed, with any lane choice
            p = env.unwrapped.n_phases
            assert set(np.flatnonzero(allowed[0]) % p) == {int(advice[0]) % p}
        else:
            assert allowed.all()
        obs, *_ = env.step(int(advice[0]))
    assert "preemption" in fired  # the ambulance came and the rule saw it


def test_corridor_advice_speaks_the_operator_actions() -> None:
    seen = set()
    for _, f in _episode_features(CORRIDOR, 150, seed=2):
        n = len(OPERATOR_ACTIONS)
        flags, advice, allowed = f[:4], f[4 : 4 + n], f[4 + n :]
        assert advice.sum() == 1.0 and len(allowed) == n
        name = OPERATOR_ACTIONS[int(advice.argmax())]
        seen.add(name)
        if flags[0]:
            assert name == "green_wave"
            assert {OPERATOR_ACTIONS[a] for a in np.flatnonzero(allowed)} == {
                "hold",
                "preempt",
                "green_wave",
                "open_lane",
            }
    assert "green_wave" in seen and "none" in seen


def test_the_wrapper_appends_the_features_in_bounds() -> None:
    env = AdvisedObservation(gym.make(CORRIDOR, config={"horizon_s": 20.0}))
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    obs, *_ = env.step(0)
    assert env.observation_space.contains(obs)


def test_exploration_follows_the_advice_with_its_probability() -> None:
    env = AdvisedObservation(gym.make(INTERSECTION, config={"horizon_s": 30.0}))
    obs, _ = env.reset(seed=0)
    n = env.action_space.n
    always = AdvisedDQN("MlpPolicy", env, advice_initial=1.0, advice_fraction=1.0, seed=0, device="cpu")
    always._current_progress_remaining = 1.0
    advice, _ = advice_of(obs[None], n)
    assert [int(always._explore(obs[None])[0]) for _ in range(20)] == [int(advice[0])] * 20
    always._current_progress_remaining = 0.0  # the advice has decayed away: random actions
    assert len({int(always._explore(obs[None])[0]) for _ in range(60)}) > 5


def test_the_mask_restricts_the_greedy_and_the_random_choice() -> None:
    env = AdvisedObservation(gym.make(INTERSECTION, config={"horizon_s": 30.0}))
    model = AdvisedDQN("MlpPolicy", env, mask=True, advice_initial=0.0, seed=0, device="cpu")
    assert isinstance(model.policy, MaskedDQNPolicy)
    n = env.action_space.n
    obs = env.observation_space.sample()
    obs[-n:] = 0.0
    obs[-n + 7] = obs[-n + 11] = 1.0  # only actions 7 and 11 allowed
    assert int(model.predict(obs, deterministic=True)[0]) in (7, 11)
    assert {int(model._explore(obs[None])[0]) for _ in range(30)} <= {7, 11}
