"""The one place where evcorridor's environments are registered with gymnasium.

Ids follow ``EVCorridor/<Task>-v<N>`` (RESCO's scenarios ``EVCorridor/RESCO-<scenario>-v<N>``,
``RESCO_IDS``): a change to dynamics, reward or defaults gets
a new version and the old id stays registered. ``ENV_IDS`` are the current ids;
``LEGACY_IDS`` the older ones still registered:

- ``-v2`` (0.4.0) changed the default reward weights only (ambulance delay 20 instead of 1,
  queue 0 instead of 0.01): ``-v1`` is v2's dynamics, observations and metrics with v1's reward.
- ``Roundabout-v3`` changed the entry rule (the critical headway counted from where a driver
  stands); ``Roundabout-v2`` keeps v2's, and ``Roundabout-v1`` is v2's with v1's reward.

>>> ENV_IDS[0], LEGACY_IDS["EVCorridor/Grid-v1"], LEGACY_IDS["EVCorridor/Roundabout-v1"]
('EVCorridor/Intersection-v2', 'EVCorridor/Grid-v2', 'EVCorridor/Roundabout-v3')
>>> [v.version for v in VERSIONS["Intersection"]]  # oldest first; each env page shows its history
['v0', 'v1', 'v2']
"""

from __future__ import annotations

from functools import cache
from typing import NamedTuple

import gymnasium as gym
from gymnasium.envs.registration import load_env_creator

_ENTRY_POINTS = {
    "EVCorridor/Intersection-v2": "evcorridor.envs.intersection:IntersectionEnv",
    "EVCorridor/Corridor-v2": "evcorridor.envs.corridor:CorridorEnv",
    "EVCorridor/Grid-v2": "evcorridor.envs.grid:GridEnv",
    "EVCorridor/Arterial-v2": "evcorridor.envs.arterial:ArterialEnv",
    "EVCorridor/Roundabout-v3": "evcorridor.envs.roundabout:RoundaboutEnv",
}
ENV_IDS: tuple[str, ...] = tuple(_ENTRY_POINTS)
# the -v2 of every task (its -v1 is that with v1's reward weights): the current id, or the released one kept
_V2_ENTRY_POINTS = {
    **{env_id: ep for env_id, ep in _ENTRY_POINTS.items() if env_id.endswith("-v2")},
    "EVCorridor/Roundabout-v2": "evcorridor.envs.roundabout:RoundaboutEnvV2",
}
_RESCO_ENTRY_POINTS = {
    "EVCorridor/RESCO-cologne1-v0": "evcorridor.envs.resco:Cologne1Env",
    "EVCorridor/RESCO-cologne3-v0": "evcorridor.envs.resco:Cologne3Env",
    "EVCorridor/RESCO-cologne8-v0": "evcorridor.envs.resco:Cologne8Env",
    "EVCorridor/RESCO-ingolstadt1-v0": "evcorridor.envs.resco:Ingolstadt1Env",
    "EVCorridor/RESCO-ingolstadt7-v0": "evcorridor.envs.resco:Ingolstadt7Env",
    "EVCorridor/RESCO-ingolstadt21-v0": "evcorridor.envs.resco:Ingolstadt21Env",
    "EVCorridor/RESCO-grid4x4-v0": "evcorridor.envs.resco:Grid4x4Env",
    "EVCorridor/RESCO-arterial4x4-v0": "evcorridor.envs.resco:Arterial4x4Env",
}
RESCO_IDS: tuple[str, ...] = tuple(_RESCO_ENTRY_POINTS)
"""RESCO's scenarios that import, as ``EVCorridor/RESCO-<scenario>-v0`` (RESCO's own scenario names; they need
the ``[sumo]`` extra, whose sumo-rl package holds the files)."""
ALL_IDS: tuple[str, ...] = ENV_IDS + RESCO_IDS
"""Every current id: the built-in networks, then the RESCO scenarios."""


class Version(NamedTuple):
    """One version of an env id: its suffix, the release that brought it, and what changed."""

    version: str
    release: str
    change: str


_V1 = (
    "junction rules, the ambulance's behaviour, observations (sensing on every env) and metrics (per-trip delay) "
    "changed before any leaderboard was published; `-v0` is no longer registered (`gym.make` names its `-v1`)"
)
_V2 = (
    "default reward weights only: ambulance delay 20 (was 1), queue 0 (was 0.01); dynamics, observations and "
    "metrics as v1, which stays registered with v1's weights"
)
_ROUNDABOUT_V3 = (
    "entry rule: a driver standing at its line needs the critical headway exactly (v2 added its start-up to the "
    "line on top); default critical headway HCM's per lane count, 4.98 s (one lane) and 4.54 s (two lanes; v2: "
    "4.98); the ring nodes' boxes reach 6 m beyond their lanes (v2: 8 m); v2 stays registered with v2's rule"
)
VERSIONS: dict[str, tuple[Version, ...]] = {
    "Intersection": (Version("v0", "0.1.0", "first release"), Version("v1", "0.2.0", _V1), Version("v2", "0.4.0", _V2)),
    "Corridor": (Version("v1", "0.2.0", "first release"), Version("v2", "0.4.0", _V2)),
    "Grid": (Version("v1", "0.2.0", "first release"), Version("v2", "0.4.0", _V2)),
    "Arterial": (Version("v1", "0.3.0", "first release"), Version("v2", "0.4.0", _V2)),
    "Roundabout": (
        Version("v1", "0.3.0", "first release"),
        Version("v2", "0.4.0", _V2),
        Version("v3", "unreleased", _ROUNDABOUT_V3),
    ),
    **{
        env_id.split("/", 1)[1].rsplit("-v", 1)[0]: (Version("v0", "unreleased", "first release"),)
        for env_id in RESCO_IDS
    },
}
"""The version history of each env task (``EVCorridor/<Task>-v<N>``), oldest first; the last is the current id."""
_CURRENT = {env_id.rsplit("-v", 1)[0]: env_id for env_id in ENV_IDS}
LEGACY_IDS: dict[str, str] = {
    **{v2.replace("-v2", "-v1"): _CURRENT[v2.rsplit("-v", 1)[0]] for v2 in _V2_ENTRY_POINTS},
    **{v2: _CURRENT[v2.rsplit("-v", 1)[0]] for v2 in _V2_ENTRY_POINTS if v2 not in _ENTRY_POINTS},
}
"""Each older id still registered -> the current id it follows."""


@cache
def _v1_class(v2_id: str) -> type:
    """Return the env class of ``v2_id``'s ``-v1``: that env with the v1 default reward weights."""
    from evcorridor.scenario.config import with_v1_reward

    cls = load_env_creator(_V2_ENTRY_POINTS[v2_id])
    return type(
        f"{cls.__name__}V1", (cls,), {"config_class": with_v1_reward(cls.config_class), "__module__": cls.__module__}
    )


def _make_v1(v2_id: str):
    def make(**kwargs):
        return _v1_class(v2_id)(**kwargs)

    return make


def register_envs() -> None:
    """Register every evcorridor env id, current and legacy (idempotent)."""
    for env_id, entry_point in {**_V2_ENTRY_POINTS, **_ENTRY_POINTS, **_RESCO_ENTRY_POINTS}.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry_point)
    for v2 in _V2_ENTRY_POINTS:
        if v2.replace("-v2", "-v1") not in gym.registry:
            gym.register(id=v2.replace("-v2", "-v1"), entry_point=_make_v1(v2))


def env_class(env_id: str) -> type:
    """Return the env class registered as ``env_id``; raises ValueError naming the valid ids."""
    register_envs()
    if env_id.endswith("-v1") and env_id.replace("-v1", "-v2") in _V2_ENTRY_POINTS:
        return _v1_class(env_id.replace("-v1", "-v2"))
    if env_id not in gym.registry:
        raise ValueError(f"unknown env id {env_id!r}; evcorridor ids: {', '.join(ALL_IDS)}")
    entry_point = gym.spec(env_id).entry_point
    return load_env_creator(entry_point) if isinstance(entry_point, str) else entry_point
