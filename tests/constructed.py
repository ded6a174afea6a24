"""Constructed Intersection-v1 observations for rule tests: a state written block by block."""

from __future__ import annotations

import functools

import numpy as np

from evcorridor.envs.observation import TIME_SCALE_S


def intersection_observation(
    u,
    *,
    counts: np.ndarray | None = None,
    queue: np.ndarray | None = None,
    phase: int = 0,
    t_state_s: float = 30.0,
    ev: tuple[int, int, float] | None = None,
) -> np.ndarray:
    """Return an observation of env ``u`` (the unwrapped IntersectionEnv): ``counts`` / ``queue``
    vehicles per approach lane [4, n] (queue defaults to none, counts to the queue), ``phase`` green
    for ``t_state_s``, and ``ev`` = (approach, turn, distance to the line [m]) dispatched and detected."""
    lay = u.layout
    obs = np.zeros(lay.size)  # float64: the blocks are views of it
    b = lay.blocks(obs)
    q = np.zeros((4, lay.n)) if queue is None else np.asarray(queue, dtype=float)
    c = q if counts is None else np.asarray(counts, dtype=float)
    b["lane_queue"][:] = (q / lay.lane_capacity).reshape(-1)
    b["lane_count"][:] = (c / lay.lane_capacity).reshape(-1)
    b["phase"][phase] = 1.0
    b["signal_state"][0] = 1.0  # green
    b["time_in_state"][0] = min(t_state_s / TIME_SCALE_S, 1.0)
    if ev is not None:
        approach, turn, distance_m = ev
        b["ev_dispatched"][0] = 1.0
        b["ev_approach"][approach] = 1.0
        b["ev_turn"][turn] = 1.0
        b["ev_detected"][approach] = 1.0
        b["ev_distance"][approach] = distance_m / lay.ev_distance_scale_m
    return obs


@functools.cache
def movement_id(name: str) -> int:
    """Return the core's movement id of ``name`` (``"ST"``) at the Intersection-v1 junction (any lane count:
    a four-arm junction always has the same twelve movements)."""
    from evcorridor.network.intersection import build_intersection
    from evcorridor.scenario.config import IntersectionConfig

    return build_intersection(IntersectionConfig()).movement_id(0, name)
