"""Baselines of the multi-junction envs' operator action space.

``ActuatedController``: no intervention, every junction runs its gap-out/max-out
actuated timing (:mod:`evcorridor.sim.actuated`). ``OperatorRuleController``: the same
operator intervention every step (e.g. a green wave ahead of the ambulance).
"""

from __future__ import annotations

import numpy as np

from evcorridor.controllers.base import as_batch


class OperatorRuleController:
    """Always the same operator intervention; SB3's ``predict`` signature."""

    def __init__(self, obs_size: int, action: int = 0) -> None:
        self.obs_size = obs_size
        self.action = action

    @classmethod
    def for_env(cls, env, intervention: str = "none") -> OperatorRuleController:
        """Return the controller issuing ``intervention`` (a name of OPERATOR_ACTIONS) on ``env``."""
        from evcorridor.envs.network_env import OPERATOR_ACTIONS, NetworkEnv

        base = env.unwrapped
        if not isinstance(base, NetworkEnv) or base.scenario.action_mode != "operator":
            raise ValueError("this controller drives the operator action space of Corridor-v1 / Grid-v1")
        if intervention not in OPERATOR_ACTIONS:
            raise ValueError(f"unknown intervention {intervention!r}; valid: {', '.join(OPERATOR_ACTIONS)}")
        return cls(base.observation_space.shape[0], OPERATOR_ACTIONS.index(intervention))

    def predict(
        self,
        observation: np.ndarray,
        state: tuple[np.ndarray, ...] | None = None,  # noqa: ARG002
        episode_start: np.ndarray | None = None,  # noqa: ARG002
        deterministic: bool = True,  # noqa: ARG002
    ) -> tuple[np.ndarray, None]:
        """Return the fixed intervention for every observation."""
        obs, single = as_batch(observation, self.obs_size)
        actions = np.full(obs.shape[0], self.action, dtype=np.int64)
        return (actions[0] if single else actions), None


class ActuatedController(OperatorRuleController):
    """Operator action 0 ("none") every step: the actuated default timing everywhere."""

    @classmethod
    def for_env(cls, env, intervention: str = "none") -> ActuatedController:
        """Return the actuated baseline for ``env`` (operator action mode)."""
        return super().for_env(env, intervention)
