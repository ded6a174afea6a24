"""Constructed Intersection-v2 observations for rule tests: a state written block by block."""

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
    """Return the core's movement id of ``name`` (``"ST"``) at the Intersection-v2 junction (any lane count:
    a four-arm junction always has the same twelve movements)."""
    from evcorridor.network.intersection import build_intersection
    from evcorridor.scenario.config import IntersectionConfig

    return build_intersection(IntersectionConfig()).movement_id(0, name)


def network_observation(
    u,
    *,
    queue: np.ndarray | None = None,
    phases: np.ndarray | None = None,
    t_state_s: float = 30.0,
    ev: tuple[int, float] | None = None,
) -> np.ndarray:
    """Return an observation of network env ``u`` (the unwrapped NetworkEnv): ``queue`` halted vehicles per
    approach lane [A, n_max] (counted on the lanes too), every junction green on ``phases`` (default 0) for
    ``t_state_s``, and ``ev`` = (approach, distance to the line [m]): the ambulance dispatched, detected
    there, its planned path the rest of ``u.ev_plan`` from that approach."""
    lay = u.layout
    obs = np.zeros(lay.size)  # float64: the blocks are views of it
    b = lay.blocks(obs)
    n_j, p = lay.n_junctions, lay.n_phases
    rows = np.arange(lay.n_max)[None, :] < lay.approach_n[:, None]
    if queue is not None:
        q = np.asarray(queue, dtype=float)[rows] / lay.lane_capacity
        b["lane_queue"][:] = q
        b["lane_count"][:] = q
    shown = np.zeros(n_j, dtype=int) if phases is None else np.asarray(phases)
    b["phase"].reshape(n_j, p)[np.arange(n_j), shown] = 1.0
    b["signal_state"].reshape(n_j, 3)[:, 0] = 1.0  # green
    b["time_in_state"][:] = min(t_state_s / TIME_SCALE_S, 1.0)
    if ev is not None:
        approach, distance_m = ev
        path = [a for a, _ in u.ev_plan]
        b["ev_dispatched"][0] = 1.0
        b["ev_route"][path[path.index(approach) :]] = 1.0
        b["ev_detected"][approach] = 1.0
        b["ev_distance"][approach] = distance_m / lay.ev_distance_scale_m
    return obs
