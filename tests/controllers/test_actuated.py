"""Actuated timing on Intersection-v2: minimum green, extension while its lanes are queued, max-out,
then the next phase with demand."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from constructed import intersection_observation

import evcorridor  # noqa: F401  (registers the ids)
from evcorridor.controllers import registry
from evcorridor.controllers.actuated import DEMAND_QUEUE_VEH, IntersectionActuatedController


@pytest.fixture
def setup():
    env = gym.make("EVCorridor/Intersection-v2", config={"sensing": "perfect"})
    env.reset(seed=0)
    return env.unwrapped, IntersectionActuatedController.for_env(env, max_green_s=40.0)


def _queued(u, ctl, phases: list[int]) -> np.ndarray:
    """Demand on the lanes only the given phases serve."""
    q = np.zeros((4, u.layout.n))
    for p in phases:
        others = np.any([ctl.serves[o] for o in range(ctl.serves.shape[0]) if o != p], axis=0)
        q[ctl.serves[p] & ~others] = DEMAND_QUEUE_VEH
    return q


def test_it_extends_while_its_lanes_are_queued_then_maxes_out(setup) -> None:
    u, ctl = setup
    q = _queued(u, ctl, [0, 2])
    assert ctl.decide(intersection_observation(u, queue=q, phase=0, t_state_s=20.0), 0) == 0
    assert ctl.decide(intersection_observation(u, queue=q, phase=0, t_state_s=41.0), 0) == 2  # max-out


def test_it_gaps_out_to_the_next_phase_with_demand_after_the_minimum_green(setup) -> None:
    u, ctl = setup
    q = _queued(u, ctl, [3])
    early = intersection_observation(u, queue=q, phase=0, t_state_s=u.scenario.min_green_s - 1.0)
    assert ctl.decide(early, 0) == 0  # minimum green first
    assert ctl.decide(intersection_observation(u, queue=q, phase=0, t_state_s=10.0), 0) == 3
    assert ctl.decide(intersection_observation(u, queue=np.zeros_like(q), phase=0, t_state_s=10.0), 0) == 0


def test_it_keeps_its_request_through_the_clearance(setup) -> None:
    u, ctl = setup
    obs = intersection_observation(u, phase=0, t_state_s=1.0)
    u.layout.blocks(obs)["signal_state"][:] = (0.0, 1.0, 0.0)  # yellow, phase 0 being cleared
    assert ctl.decide(obs, 3) == 3


def test_it_is_the_registry_actuated_on_the_intersection_and_refuses_a_short_max_green() -> None:
    env = gym.make("EVCorridor/Intersection-v2")
    env.reset(seed=0)
    assert isinstance(registry.get("actuated").make(env), IntersectionActuatedController)
    with pytest.raises(ValueError, match="max_green_s"):
        IntersectionActuatedController.for_env(env, max_green_s=1.0)
