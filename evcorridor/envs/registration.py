"""The one place where evcorridor's environments are registered with gymnasium.

Ids follow ``EVCorridor/<Task>-v<N>``: a change to dynamics, reward or defaults gets
a new version and the old id stays registered.
"""

from __future__ import annotations

import gymnasium as gym
from gymnasium.envs.registration import load_env_creator

_ENTRY_POINTS = {
    "EVCorridor/Intersection-v1": "evcorridor.envs.intersection:IntersectionEnv",
    "EVCorridor/Corridor-v1": "evcorridor.envs.corridor:CorridorEnv",
    "EVCorridor/Grid-v1": "evcorridor.envs.grid:GridEnv",
    "EVCorridor/Arterial-v1": "evcorridor.envs.arterial:ArterialEnv",
    "EVCorridor/Roundabout-v1": "evcorridor.envs.roundabout:RoundaboutEnv",
}
ENV_IDS: tuple[str, ...] = tuple(_ENTRY_POINTS)


def register_envs() -> None:
    """Register every evcorridor env id (idempotent)."""
    for env_id in ENV_IDS:
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=_ENTRY_POINTS[env_id])


def env_class(env_id: str) -> type:
    """Return the env class registered as ``env_id``; raises ValueError naming the valid ids."""
    register_envs()
    if env_id not in gym.registry:
        raise ValueError(f"unknown env id {env_id!r}; evcorridor ids: {', '.join(ENV_IDS)}")
    entry_point = gym.spec(env_id).entry_point
    return load_env_creator(entry_point) if isinstance(entry_point, str) else entry_point
