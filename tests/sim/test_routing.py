"""The ambulance's plan on the approach graph (``evcorridor.sim.routing.AmbulancePlan``)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import evcorridor  # noqa: F401  (registers the ids)
from evcorridor.sim.routing import AmbulancePlan, cost_to_go, ev_free_flow_time


@pytest.fixture(scope="module")
def graph():
    env = gym.make("EVCorridor/Grid-v2", config={"rows": 3, "cols": 3})
    env.reset(seed=0)
    return env.unwrapped.network.graph


def _plan(graph, entry: int = 0, exit_: int | None = None) -> AmbulancePlan:
    exits = [
        x for x in range(graph.exit_lanes.shape[0]) if np.isfinite(cost_to_go(graph, x)[graph.entry_approach[entry]])
    ]
    return AmbulancePlan.from_entry(graph, entry, exits[-1] if exit_ is None else exit_, (-1, 0.0))


def test_a_plan_is_a_path_to_its_exit_at_the_free_flow_time_of_its_turns(graph) -> None:
    plan = _plan(graph)
    for (a, t), (b, _) in zip(plan.hops[:-1], plan.hops[1:], strict=True):
        assert graph.next_approach[a, t] == b
    a, t = plan.hops[-1]
    assert graph.exit_index[a, t] == plan.dest_exit
    assert plan.free_flow_s(graph) == pytest.approx(ev_free_flow_time(graph, 0, plan.turns()))
    # greedy on the cost-to-go is the fastest: no other plan from the entry is faster
    assert plan.free_flow_s(graph) == pytest.approx(
        cost_to_go(graph, plan.dest_exit)[graph.entry_approach[0]], rel=1e-9
    )


def test_replanning_keeps_the_way_so_far_and_refuses_a_turn_away_from_the_exit(graph) -> None:
    plan = _plan(graph)
    before = list(plan.hops)
    alt = plan.best_alternative(0, np.zeros(graph.approach_lanes.shape[0]))
    assert alt >= 0 and alt != before[0][1]
    assert plan.replan(0, alt) and plan.hops[0] == (before[0][0], alt) and plan.version == 1
    a, t = plan.hops[-1]
    assert graph.exit_index[a, t] == plan.dest_exit
    # a turn that leaves the network at another exit is refused and changes nothing
    for turn in range(3):
        away = graph.next_approach[a, turn] < 0 and graph.exit_index[a, turn] != plan.dest_exit
        if away:
            hops = list(plan.hops)
            assert not plan.replan(len(hops) - 1, turn) and plan.hops == hops


def test_detections_move_the_known_position_forward_only(graph) -> None:
    plan = _plan(graph)
    detected = np.zeros(graph.approach_lanes.shape[0], dtype=bool)
    detected[plan.hops[2][0]] = True
    plan.note_detections(detected, reporting=True, done=False)
    assert plan.known == 2 and plan.remaining_approaches() == [a for a, _ in plan.hops[2:]]
    detected[:] = False
    detected[plan.hops[1][0]] = True
    plan.note_detections(detected, reporting=True, done=False)
    assert plan.known == 2  # never back
    plan.note_detections(detected, reporting=False, done=True)
    assert plan.known == len(plan.hops) - 1


def test_a_route_given_as_links_is_the_plan_of_its_turns_and_a_broken_one_is_named(graph) -> None:
    from evcorridor.sim.routing import turns_along

    plan = _plan(graph)
    links = plan.links()
    assert turns_along(graph, links, plan.dest_exit).tolist() == plan.turns().tolist()
    again = AmbulancePlan.from_links(graph, links, plan.dest_exit)
    assert again.hops == plan.hops and again.free_flow_s(graph) == plan.free_flow_s(graph)
    a, t = plan.hops[0]
    stray = next(b for b in range(graph.n_approaches) if b not in graph.next_approach[a])
    with pytest.raises(ValueError, match=f"route link {a} does not lead to link {stray}"):
        turns_along(graph, [a, stray], plan.dest_exit)
    other_exit = next(x for x in range(graph.exit_lanes.shape[0]) if x != plan.dest_exit)
    with pytest.raises(ValueError, match=f"does not lead to exit {other_exit}"):
        turns_along(graph, links, other_exit)
    with pytest.raises(ValueError, match="not an approach"):
        turns_along(graph, [graph.n_approaches], plan.dest_exit)
