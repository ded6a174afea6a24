"""Tabular Q-learning: the discretization, the one-step update, save / load, reproducible training."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from evcorridor.learning.qlearning import Discretizer, QLearning  # noqa: E402


@pytest.mark.parametrize(("env_id", "n_states"), [("EVCorridor/Intersection-v2", 800), ("EVCorridor/Corridor-v2", 96)])
def test_every_observation_maps_into_the_table(env_id: str, n_states: int) -> None:
    env = gym.make(env_id, config={"horizon_s": 200.0})
    d = Discretizer(env)
    assert d.n_states == n_states
    obs, _ = env.reset(seed=0)
    states = set()
    rng = np.random.default_rng(0)
    for _ in range(200):
        s = d.state(obs)
        assert 0 <= s < n_states
        states.add(s)
        obs, *_ = env.step(int(rng.integers(env.action_space.n)))
    assert len(states) > 5  # the ambulance and the queues move the state


def test_the_roundabout_has_no_table() -> None:
    with pytest.raises(ValueError, match="no Q-learning discretization"):
        Discretizer(gym.make("EVCorridor/Roundabout-v3"))


def _learner(seed: int = 0) -> QLearning:
    env = gym.make("EVCorridor/Intersection-v2", config={"horizon_s": 60.0})
    return QLearning("MlpPolicy", env, env_id="EVCorridor/Intersection-v2", learning_rate=0.5, gamma=0.9,
                     buffer_size=100, seed=seed, device="cpu")  # fmt: skip


def test_one_step_update_on_the_newest_transition() -> None:
    model = _learner()
    model.learn(150)
    table = model.policy.q_net.table.detach().clone()
    buf = model.replay_buffer
    i = (buf.pos - 1) % buf.buffer_size
    s = int(model.policy.states(buf.observations[i, 0])[0])
    s2 = int(model.policy.states(buf.next_observations[i, 0])[0])
    a = int(buf.actions[i, 0, 0])
    r = float(buf.rewards[i, 0])
    model.train(1)  # the same transition once more: exactly the update rule
    expected = table[s, a] + 0.5 * (r + 0.9 * float(table[s2].max()) - table[s, a])
    assert float(model.policy.q_net.table[s, a]) == pytest.approx(float(expected))
    changed = (model.policy.q_net.table != table).nonzero().tolist()
    assert changed == [[s, a]]


def test_same_seed_same_table_and_save_load(tmp_path) -> None:
    a = _learner(3)
    a.learn(200)
    b = _learner(3)  # (SB3 seeds the global generators when a model is made: one after the other)
    b.learn(200)
    assert (a.policy.q_net.table == b.policy.q_net.table).all()
    assert (a.policy.q_net.table != 0).any()
    a.save(tmp_path / "q.zip")
    loaded = QLearning.load(tmp_path / "q.zip", device="cpu")
    assert (loaded.policy.q_net.table == a.policy.q_net.table).all()
    env = gym.make("EVCorridor/Intersection-v2", config={"horizon_s": 60.0})
    obs, _ = env.reset(seed=5)
    for _ in range(30):
        assert loaded.predict(obs, deterministic=True)[0] == a.predict(obs, deterministic=True)[0]
        obs, *_ = env.step(int(a.predict(obs, deterministic=True)[0]))
