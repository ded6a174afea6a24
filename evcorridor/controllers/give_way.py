"""The roundabout's controller: there is nothing to command, drivers give way by themselves.

>>> import gymnasium as gym, evcorridor
>>> env = gym.make("EVCorridor/Roundabout-v3")
>>> obs, info = env.reset(seed=0)
>>> controller = GiveWayController.for_env(env)
>>> env.action_space, int(controller.predict(obs)[0])
(Discrete(1), 0)
>>> GiveWayController.for_env(gym.make("EVCorridor/Intersection-v2"))
Traceback (most recent call last):
...
ValueError: it has actions to choose from; the give-way controller only drives envs with one
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from evcorridor.controllers.base import as_batch


class GiveWayController:
    """Always the one action of an env with nothing to command (Roundabout-v3): ``predict`` returns it."""

    def __init__(self, action_space: gym.spaces.Space, obs_size: int) -> None:
        self._zero = np.zeros(action_space.shape, dtype=np.int64)
        self._obs_size = obs_size

    @classmethod
    def for_env(cls, env: gym.Env) -> GiveWayController:
        """Return the controller of ``env``; ValueError if the env has something to command."""
        space = env.action_space
        n = int(np.prod(space.nvec)) if isinstance(space, gym.spaces.MultiDiscrete) else getattr(space, "n", 0)
        if n != 1:
            raise ValueError("it has actions to choose from; the give-way controller only drives envs with one")
        return cls(space, int(env.observation_space.shape[0]))

    def predict(
        self,
        observation: np.ndarray,
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,  # noqa: ARG002 (SB3's signature)
        deterministic: bool = True,  # noqa: ARG002
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """Return the env's only action (per observation of a batch) and ``state`` unchanged."""
        obs, single = as_batch(observation, self._obs_size)
        actions = np.repeat(self._zero[None], obs.shape[0], axis=0)
        return (actions[0] if single else actions), state
