"""Continuous learning: a trained DQN (or hybrid) that keeps learning from the episodes it controls.

:class:`OnlineLearner` acts like the frozen model (greedy, one decision every ``decision_s`` steps)
and meanwhile stores each decision's transition (observation, action, the reward summed over the
held steps, the next decision's observation) in a bounded replay buffer of its own
(``buffer_size`` transitions, the oldest dropped first), and every ``update_every`` decisions takes
one DQN gradient step on a batch from it, until ``max_updates`` steps have been spent (the update
budget); the target network follows every ``target_every`` updates. Rewards are the env's own
(``info["rewards"]`` under the episode's ``reward_weights``). It needs the runner's per-step
``observe`` hook (:func:`evcorridor.evaluation.runner.run_episode`), which ``evcorridor evaluate
--online`` passes. Episodes must run in order in one process: learning carries over from each to
the next, so an online evaluation is serial, and it is never on the leaderboard's main track.

>>> from evcorridor.learning.online import OnlineLearner
>>> OnlineLearner.__init__.__kwdefaults__["buffer_size"]
10000
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from evcorridor.envs.metrics import weighted_reward


class OnlineLearner:
    """A DQN controller that learns while it acts (see the module docstring); SB3's ``predict``."""

    def __init__(
        self,
        model: Any,
        env: gym.Env,
        *,
        decision_s: int = 1,
        buffer_size: int = 10_000,
        batch_size: int = 64,
        update_every: int = 1,
        target_every: int = 250,
        max_updates: int = 100_000,
        learning_starts: int = 64,
        features: Any = None,
    ) -> None:
        from stable_baselines3.common.buffers import ReplayBuffer
        from stable_baselines3.common.logger import Logger

        if not hasattr(model, "q_net"):
            raise ValueError(f"online learning needs a DQN model, got {type(model).__name__}")
        self.model = model
        self.decision_s = int(decision_s)
        self.batch_size, self.update_every, self.target_every = int(batch_size), int(update_every), int(target_every)
        self.max_updates, self.learning_starts = int(max_updates), int(learning_starts)
        self.features = features  # the hybrid's advisor, or None
        self.buffer = ReplayBuffer(
            int(buffer_size), model.observation_space, model.action_space, device="cpu", n_envs=1,
            handle_timeout_termination=False,
        )  # fmt: skip
        model.replay_buffer = self.buffer
        model.set_logger(Logger(folder=None, output_formats=[]))
        self.observation_space, self.action_space = env.observation_space, env.action_space
        self.updates = 0
        self.decisions = 0
        self._pending: tuple[np.ndarray, int] | None = None  # the last decision's (observation, action)
        self._reward = 0.0
        self._age = 0
        self._action: Any = None

    def _model_obs(self, observation: np.ndarray) -> np.ndarray:
        obs = np.asarray(observation, dtype=np.float32)
        return obs if self.features is None else np.concatenate([obs, self.features.features(obs)])

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):  # noqa: ARG002
        """Return (the action, state): the model's greedy choice every ``decision_s`` steps, held in between;
        at each decision the previous one's transition is stored and the learner may update."""
        fresh = episode_start is not None and bool(np.asarray(episode_start).reshape(-1)[0])
        if fresh:
            self._pending, self._reward, self._action = None, 0.0, None
            if self.features is not None:
                self.features.reset()
        obs = self._model_obs(observation)
        if self._action is not None and self._age < self.decision_s:
            self._age += 1
            return self._action, state
        if self._pending is not None:
            prev, action = self._pending
            self.buffer.add(prev, obs, np.array([action]), np.array([self._reward]), np.array([False]), [{}])
            self._learn()
        action, _ = self.model.predict(obs, deterministic=True)
        self._action, self._age, self._reward = action, 1, 0.0
        self._pending = (obs, int(action))
        self.decisions += 1
        return action, state

    def observe(self, env: gym.Env, info: dict[str, Any]) -> None:
        """Add this step's reward (the env's weights) to the decision being held; forget it at the episode end."""
        self._reward += weighted_reward(info["rewards"], env.unwrapped.scenario.reward_weights)
        if "metrics" in info:  # the episode ended: its last decision has no next observation
            self._pending = None

    def _learn(self) -> None:
        if self.updates >= self.max_updates or self.buffer.size() < self.learning_starts:
            return
        if self.decisions % self.update_every:
            return
        self.model.train(gradient_steps=1, batch_size=self.batch_size)
        self.updates += 1
        if self.updates % self.target_every == 0:
            self.model.q_net_target.load_state_dict(self.model.q_net.state_dict())


def online_entry(path: str, **learner: Any) -> Any:
    """Return a controller registry entry whose factory returns one :class:`OnlineLearner` for the model
    saved at ``path`` (built on the first env, then the same learner for every episode, so learning
    carries over); ``learner`` are its keyword arguments."""
    from evcorridor.controllers.registry import ControllerEntry
    from evcorridor.learning.train import _load, model_entry, read_card

    frozen = model_entry(path)  # checks the spaces on every env, as for the frozen model
    model, algo = _load(path)
    decision_s = int(read_card(path).get("decision_s", 1))
    made: list[OnlineLearner] = []

    def factory(env: gym.Env) -> OnlineLearner:
        frozen.make(env)
        if not made:
            features = None
            if algo == "hybrid":
                from evcorridor.learning.hybrid import Advisor

                features = Advisor(env)
            made.append(OnlineLearner(model, env, decision_s=decision_s, features=features, **learner))
        return made[0]

    return ControllerEntry(f"{path} (online)", factory, f"{algo} model {path}, learning online")
