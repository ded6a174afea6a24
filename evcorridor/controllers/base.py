"""The controller interface: stable-baselines3's ``predict()``.

Every controller, hand-written or learned, exposes
``predict(observation, state=None, episode_start=None, deterministic=True)`` and
returns ``(actions, state)``, so SB3's ``evaluate_policy`` and the benchmark treat a
DQN and a rule the same way. Observations may be one vector or a batch (n_envs, D).

A controller of a 4-value observation that always requests phase 0:

>>> import numpy as np
>>> class PhaseZero:
...     def predict(self, observation, state=None, episode_start=None, deterministic=True):
...         obs, single = as_batch(observation, 4)  # one vector or (n_envs, 4)
...         actions = np.zeros(obs.shape[0], dtype=np.int64)
...         return (actions[0] if single else actions), state
>>> int(PhaseZero().predict(np.zeros(4))[0])
0
>>> PhaseZero().predict(np.zeros((3, 4)))[0].tolist()
[0, 0, 0]
>>> as_batch(np.zeros(5), 4)
Traceback (most recent call last):
...
ValueError: observation has 5 values, expected 4
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from evcorridor.network.spec import movement_code


@dataclass(frozen=True)
class Decision:
    """One decision of a rule-based controller: the action (a junction's phase, or the env action),
    the rule that made it, why, naming the quantities, and the junction whose phase it sets (-1: the
    decision is the env action)."""

    action: int
    rule: str
    reason: str
    junction: int = -1


class Controller(Protocol):
    """Anything with SB3's ``predict`` signature."""

    def predict(
        self,
        observation: np.ndarray,
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """Return the actions for ``observation`` and the next recurrent state."""
        ...


def as_batch(observation: np.ndarray, obs_size: int) -> tuple[np.ndarray, bool]:
    """Return ``observation`` as (n_envs, obs_size) and whether it was a single vector."""
    obs = np.asarray(observation)
    if obs.ndim == 1:
        if obs.shape[0] != obs_size:
            raise ValueError(f"observation has {obs.shape[0]} values, expected {obs_size}")
        return obs[None, :], True
    if obs.ndim != 2 or obs.shape[1] != obs_size:
        raise ValueError(f"observation batch has shape {obs.shape}, expected (n_envs, {obs_size})")
    return obs, False


def lanes_serving(graph, approach: int, turn: int) -> list[int]:
    """Return the lane indices (0 = median) of ``approach`` whose ordinary path serves ``turn``
    (the ambulance-only and shared paths every lane also has do not count)."""
    from evcorridor.network.lane_graph import PERM_NORMAL

    lanes = graph.approach_lanes[approach, : graph.approach_n[approach]]
    return [
        i
        for i, lane in enumerate(lanes)
        if graph.conn[lane, turn] >= 0 and graph.perm[graph.conn[lane, turn]] == PERM_NORMAL
    ]


def phase_lanes(env) -> np.ndarray:
    """Return bool [P, 4, n]: the approach lanes each phase of Intersection-v2 ``env`` serves."""
    base = env.unwrapped
    g, n = base.network.graph, base.network.n
    out = np.zeros((base.n_phases, 4, n), dtype=bool)
    for p, movements in enumerate(base.network.phases):
        for name in movements:
            arm, turn = movement_code(name)
            out[p, arm, lanes_serving(g, g.approach_at(0, arm), turn)] = True
    return out


def per_env_state(
    state: tuple[np.ndarray, ...] | None,
    own: np.ndarray | None,
    episode_start: np.ndarray | None,
    shape: tuple[int, ...],
    fresh: float | int | bool,
    dtype: type,
) -> np.ndarray:
    """Return a controller's per-env recurrent array of ``shape`` (n_envs first): a copy of
    ``state[0]`` when SB3 passes a state, else the controller's own array ``own`` when it fits the
    batch, else a new one filled with ``fresh``; the rows of envs starting an episode are ``fresh``."""
    if state is not None:
        arr = np.asarray(state[0], dtype=dtype).reshape(shape).copy()
    elif own is not None and own.shape == shape:
        arr = own
    else:
        arr = np.full(shape, fresh, dtype=dtype)
    if episode_start is not None:
        arr[np.asarray(episode_start, dtype=bool).reshape(shape[0])] = fresh
    return arr
