"""Operational recommendations: each rule fires in its situation, stays silent otherwise, and its
reason names the quantities of the state."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from constructed import intersection_observation, network_observation

import evcorridor  # noqa: F401  (registers the ids)
from evcorridor.recommend import RecommendationController, Recommender
from evcorridor.recommend import operational as O


@pytest.fixture
def env():
    env = gym.make("EVCorridor/Intersection-v2", config={"sensing": "perfect"})
    env.reset(seed=0)
    return env


def _rules(recs) -> list[str]:
    return [r.rule for r in recs]


def test_a_quiet_junction_gets_no_recommendation(env) -> None:
    rec = Recommender(env)
    assert rec.recommend(intersection_observation(env.unwrapped, phase=0)) == []


def test_green_split_fires_for_a_much_longer_queue_after_min_green_only(env) -> None:
    u = env.unwrapped
    rec = Recommender(env)
    other = 2
    queue = np.zeros((4, u.layout.n))
    lanes = rec.phase_lanes(other) & ~rec.phase_lanes(0)
    queue[lanes] = 5.0
    recs = rec.recommend(intersection_observation(u, queue=queue, phase=0, t_state_s=30.0))
    assert _rules(recs) == ["green-split"] and recs[0].action == other
    assert f"{5.0 * lanes.sum():.0f} vehicles queued" in recs[0].reason and "vs 0" in recs[0].reason
    early = intersection_observation(u, queue=queue, phase=0, t_state_s=u.scenario.min_green_s - 1.0)
    assert rec.recommend(early) == []
    small = np.where(lanes, O.SPLIT_MIN_PER_LANE / 2, 0.0)
    assert rec.recommend(intersection_observation(u, queue=small, phase=0)) == []


def test_the_ambulance_brings_the_lane_and_then_preemption(env) -> None:
    u = env.unwrapped
    rec = Recommender(env)
    queue = np.zeros((4, u.layout.n))
    queue[1] = 1.0  # one halted on every lane of E: its green can wait while the ambulance is far
    queue[rec.phase_lanes(0)] = 1.0  # as many on phase 0's lanes (N-S through): no green split
    far = intersection_observation(u, queue=queue, phase=0, ev=(1, 1, 230.0))
    recs = rec.recommend(far)
    assert _rules(recs) == ["emergency-lane"]
    assert recs[0].action == 0 + u.n_phases * 2 and f"{1.0 * u.layout.n:.0f} vehicles queued" in recs[0].reason
    near = intersection_observation(u, queue=queue, phase=0, ev=(1, 1, 60.0))
    recs = rec.recommend(near)
    assert _rules(recs)[:1] == ["preemption"] and "60 m out on E" in recs[0].reason


def test_the_follower_combines_the_phase_and_the_lane(env) -> None:
    u = env.unwrapped
    controller = RecommendationController.for_env(env, record=True)
    queue = np.zeros((4, u.layout.n))
    queue[1] = 1.0
    queue[controller.recommender.phase_lanes(0)] = 1.0  # as many on phase 0's lanes: no green split
    action, _ = controller.predict(intersection_observation(u, queue=queue, phase=0, ev=(1, 1, 230.0)))
    assert action == 0 + u.n_phases * 2  # phase kept, E's lane open
    assert _rules(controller.log[-1]) == ["emergency-lane"]


def test_the_follower_runs_an_episode_from_the_registry() -> None:
    from evcorridor.controllers import registry

    env = gym.make("EVCorridor/Intersection-v2", config={"horizon_s": 120.0, "ev_entry_time_s": (10.0, 20.0)})
    obs, _ = env.reset(seed=1)
    controller = registry.get("recommendations").make(env)
    info: dict = {}
    while "metrics" not in info:
        action, _ = controller.predict(obs)
        assert env.action_space.contains(action)
        obs, _, _, _, info = env.step(action)
    assert info["metrics"]["ev_completed"]


# ------------------------------------------------------------------ the networks (raw action mode)
@pytest.fixture(params=["EVCorridor/Corridor-v2", "EVCorridor/Grid-v2", "EVCorridor/Arterial-v2"])
def net(request):
    env = gym.make(request.param, config={"action_mode": "raw", "sensing": "perfect"})
    env.reset(seed=0)
    return env


def test_a_quiet_network_gets_no_recommendation(net) -> None:
    rec = O.NetworkRecommender(net)
    assert rec.recommend(network_observation(net.unwrapped)) == []


def test_green_split_fires_at_the_junction_with_the_longer_queue_after_min_green_only(net) -> None:
    u = net.unwrapped
    rec = O.NetworkRecommender(net)
    j = u.n_junctions - 1
    lanes = rec.phase_lanes(j, 1) & ~rec.phase_lanes(j, 0)
    queue = np.where(lanes, 4.0, 0.0)
    recs = rec.recommend(network_observation(u, queue=queue))
    assert _rules(recs) == ["green-split"] and dict(recs[0].action) == {f"phase[j{j}]": 1}
    assert f"junction {j}: give phase 1" in recs[0].reason
    assert f"{4.0 * lanes.sum():.0f} vehicles queued" in recs[0].reason
    assert rec.recommend(network_observation(u, queue=queue, t_state_s=u.min_green_s - 1.0)) == []
    small = np.where(lanes, O.SPLIT_MIN_PER_LANE / 2, 0.0)
    assert rec.recommend(network_observation(u, queue=small)) == []


def test_the_ambulance_brings_lanes_ahead_and_then_preemption(net) -> None:
    u = net.unwrapped
    first, turn = u.ev_plan[0]
    j = int(u.network.graph.approach_junction[first])
    phase = int(u.network.graph.serving_phase(first, turn))
    path = [a for a, _ in u.ev_plan]
    sites = [int(a) for a in u.emergency_lane_sites if int(a) in path[: O.LANE_AHEAD_APPROACHES]]
    queue = np.zeros((u.layout.n_approaches, u.layout.n_max))
    queue[first, : u.layout.approach_n[first]] = 1.0  # one halted per lane: its green can wait while it is far
    far = O.NetworkRecommender(net).recommend(network_observation(u, queue=queue, ev=(first, 400.0)))
    lanes = [r for r in far if r.rule == "emergency-lane"]
    assert "preemption" not in _rules(far)
    assert [next(iter(r.action)) for r in lanes] == [f"emergency_lane[approach {a}]" for a in sites if a == first]
    near = O.NetworkRecommender(net).recommend(network_observation(u, queue=queue, ev=(first, 40.0)))
    assert _rules(near)[0] == "preemption" and near[0].action[f"phase[j{j}]"] == phase
    assert f"junction {j}: ambulance 40 m out" in near[0].reason


def test_the_network_follower_keeps_what_nobody_recommends(net) -> None:
    from evcorridor.envs.operator import KEEP_PLAN

    u = net.unwrapped
    controller = RecommendationController.for_env(net, record=True)
    shown = np.arange(u.n_junctions) % 2
    action, _ = controller.predict(network_observation(u, phases=shown))
    assert controller.log[-1] == [] and net.action_space.contains(action)
    assert action[: u.n_junctions].tolist() == shown.tolist()
    assert not action[u.n_junctions : u.n_junctions + len(u.emergency_lane_sites)].any()  # lanes closed
    if u.routable:
        assert action[-2:].tolist() == [KEEP_PLAN, 0]


def test_on_a_grid_a_queued_next_link_brings_a_reroute_and_the_follower_takes_it() -> None:
    from evcorridor.controllers.preemption import TURN_LOCK_M

    env = gym.make("EVCorridor/Grid-v2", config={"action_mode": "raw"})
    env.reset(seed=0)
    u = env.unwrapped
    g = u.network.graph
    a, turn = u.ev_plan[0]
    b = int(g.next_approach[a, turn])
    full = np.zeros((u.layout.n_approaches, u.layout.n_max))
    full[b, : u.layout.approach_n[b]] = u.layout.lane_capacity.max()  # every lane of its next link halted
    recs = O.NetworkRecommender(env).recommend(network_observation(u, queue=full, ev=(a, 300.0)))
    reroute = [r for r in recs if r.rule == "reroute"]
    assert len(reroute) == 1 and f"approach {b}" in reroute[0].reason
    alt = reroute[0].action["ev_next_turn"]
    assert alt != turn and g.next_approach[a, alt] >= 0
    assert "reroute" not in _rules(O.NetworkRecommender(env).recommend(network_observation(u, ev=(a, 300.0))))
    near = network_observation(u, queue=full, ev=(a, TURN_LOCK_M - 5.0))
    assert "reroute" not in _rules(O.NetworkRecommender(env).recommend(near))  # its turn is fixed by then
    controller = RecommendationController.for_env(env)
    action, _ = controller.predict(network_observation(u, queue=full, ev=(a, 300.0)))
    assert action[u.raw_action_names.index("ev_next_turn")] == alt
