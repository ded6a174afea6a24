"""Roundabout-v1: the ring of give-way junctions, its routes, its entries' capacity, and the arrivals it shares
with Intersection-v1."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import evcorridor  # noqa: F401 (registers the ids)
from evcorridor.errors import ConfigError
from evcorridor.network.build import build_network
from evcorridor.network.lane_graph import PERM_NORMAL
from evcorridor.network.roundabout import roundabout_routes, roundabout_spec
from evcorridor.safety.checker import SafetyMonitor
from evcorridor.scenario.config import APPROACHES, RoundaboutConfig
from evcorridor.sim import kernel as K

ROUNDABOUT = "EVCorridor/Roundabout-v1"


def _graph(**cfg):
    return build_network(roundabout_spec(RoundaboutConfig(**cfg), 13.9)).graph


def test_ring_of_give_way_nodes():
    g = _graph()
    assert g.junction_give_way.all() and g.n_junctions == 4
    # every node: the entry gives way to the ring's through path, where the two meet inside the box
    for j in range(4):
        entry = g.approach_at(j, j)
        c = int(g.conn[g.approach_lanes[entry, 0], 2])
        assert g.give_way[c]
        ring = g.approach_at(j, (j + 1) % 4)
        through = int(g.conn[g.approach_lanes[ring, 0], 1])
        assert not g.give_way[through]
        assert g.yield_idx[g.yield_ptr[c] : g.yield_ptr[c + 1]].tolist() == [through]
        assert 0 < g.yield_at_m[g.yield_ptr[c]] < g.length[through]
        assert g.next[c] == g.next[through]  # a merge: car following orders it (both ways)
        assert through in g.merge_idx[g.merge_ptr[c] : g.merge_ptr[c + 1]]


@pytest.mark.parametrize("turn, quarters", [(0, 3), (1, 2), (2, 1)])
def test_routes_leave_where_the_intersection_turn_would(turn, quarters):
    g = _graph()
    table = roundabout_routes(g)
    for e, a in enumerate(g.entry_approach):
        arm = int(g.approach_arm[a])
        nodes = 0
        for t in table[e, turn]:
            nodes += 1
            if g.next_approach[a, t] < 0:
                break
            a = int(g.next_approach[a, t])
        assert nodes == quarters + 1  # entered at one node, left at the node ``quarters`` quarter arcs on
        exit_arm = int(g.exit_junction_arm[g.exit_index[a, t], 1])
        assert exit_arm == (arm + (1, 2, 3)[turn]) % 4  # left leaves by the arm to the driver's left, ...


def test_same_seed_same_arrivals_and_ambulance_as_intersection():
    demand = {"demand_vph": (700.0, 500.0, 800.0, 400.0), "horizon_s": 60, "ev_turn": "random"}
    inter = gym.make("EVCorridor/Intersection-v1", config=demand).unwrapped
    rb = gym.make(ROUNDABOUT, config=demand).unwrapped
    for seed in (0, 7):
        inter.reset(seed=seed)
        rb.reset(seed=seed)
        a, b = inter.core.arrivals, rb.core.arrivals
        g = rb.network.graph
        arms = g.approach_arm[g.entry_approach]  # roundabout entry e is the intersection's approach arms[e]
        np.testing.assert_array_equal(b.count, a.count[arms])
        np.testing.assert_array_equal(b.time, a.time[arms])
        np.testing.assert_array_equal(b.v0_factor, a.v0_factor[arms])
        table = roundabout_routes(g)
        for e, arm in enumerate(arms):
            k = a.count[arm]
            np.testing.assert_array_equal(b.route[e, :k], table[e, a.turn[arm, :k]])
        assert inter.core.sf[K.SF_EV_SPAWN] == rb.core.sf[K.SF_EV_SPAWN]
        entry = int(g.approach_arm[g.entry_approach[rb.core.si[K.SI_EV_APPROACH]]])
        assert APPROACHES[entry] == APPROACHES[int(inter.core.si[K.SI_EV_APPROACH])]


def test_two_lanes_spiral_and_lane_choice_by_route():
    g = _graph(lanes=2)
    for j in range(4):
        ring = g.approach_at(j, (j + 1) % 4)
        inner, outer = g.approach_lanes[ring, :2]
        assert g.perm[g.conn[inner, 1]] == PERM_NORMAL and g.perm[g.conn[outer, 1]] != PERM_NORMAL  # outer leaves
        assert g.perm[g.conn[outer, 2]] == PERM_NORMAL and g.perm[g.conn[inner, 2]] == PERM_NORMAL
        entry = g.approach_at(j, j)
        inner_in, outer_in = (int(g.conn[ln, 2]) for ln in g.approach_lanes[entry, :2])
        assert g.next_serves[inner_in, 1] and not g.next_serves[outer_in, 1]  # going on round: the inner lane
    env = gym.make(ROUNDABOUT, config={"lanes": 2, "horizon_s": 300, "demand_vph": (800.0, 600.0, 800.0, 600.0)})
    env.reset(seed=3)
    core = env.unwrapped.core
    outer_ring = [int(g.approach_lanes[g.approach_at(j, (j + 1) % 4), 1]) for j in range(4)]
    seen = 0
    for _ in range(300):
        env.step(0)
        cars = (core.vi[K.I_ALIVE] == 1) & (core.vi[K.I_CLASS] == K.CLASS_CAR)
        on = np.flatnonzero(cars & np.isin(core.vi[K.I_LANE], outer_ring))
        seen += on.size
        # every car in the outer lane leaves at the next arm (the ambulance may go on round there, on its own path)
        assert (core.vi[K.I_TURN, on] == 2).all()
    assert seen > 100
    check_env(gym.make(ROUNDABOUT, config={"lanes": 2, "horizon_s": 30}).unwrapped, skip_render_check=True)


def test_nothing_to_command():
    env = gym.make(ROUNDABOUT, config={"horizon_s": 30})
    assert env.action_space == gym.spaces.Discrete(1)
    raw = gym.make(ROUNDABOUT, config={"horizon_s": 30, "action_mode": "raw"})
    assert raw.action_space == gym.spaces.MultiDiscrete([1, 1, 1, 1])
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(1)
    with pytest.raises(ConfigError, match="phases"):
        gym.make(ROUNDABOUT, config={"phases": [["NT"]]})


def test_checker_catches_an_entry_inside_the_critical_headway():
    # drivers accepting 2 s lags, judged against the 4.98 s the checker is told: it must find them
    env = gym.make(ROUNDABOUT, config={"critical_headway_s": 2.0, "horizon_s": 120, "demand_vph": (1500.0,) * 4})
    env.reset(seed=0)
    monitor = SafetyMonitor.for_env(env)
    monitor.critical_gap_s = 4.98
    monitor.start(env.unwrapped.core)
    for _ in range(120):
        env.step(0)
    report = monitor.finish(env.unwrapped.core)
    assert report.counts["failed_to_give_way"] > 0, report.summary()


# HCM 6th ed. single-lane entry capacity: c = 1380 exp(-1.02e-3 v_c) [veh/h], v_c the circulating flow in front
# of the entry. The tolerance: the field measurements that curve was fitted to scatter by about this much around
# it, and HCM asks for local calibration of its two constants.
HCM_TOLERANCE = 0.25


def _entry_capacity(q_vph: float, seed: int, horizon_s: float = 1200.0) -> tuple[float, float]:  # one lane
    """Return (vehicles/h entering from N, circulating vehicles/h passing N's entry) with the N entry saturated
    and ``q_vph`` on each other arm; from the trip records of trips finished in the window."""
    env = gym.make(
        ROUNDABOUT,
        config={
            "demand_vph": (2600.0, q_vph, q_vph, q_vph),
            "horizon_s": horizon_s,
            "warmup_s": 300.0,
            "trip_records": True,
            "sensing": "perfect",
        },
    ).unwrapped
    env.reset(seed=seed)
    for _ in range(int(horizon_s)):
        env.step(0)
    g = env.network.graph
    n_entry, n_ring = g.approach_at(0, 0), g.approach_at(0, 1)
    entered = circulated = 0
    for trip in env.trip_records():
        if not trip["completed"] or trip["vclass"] != "car":
            continue
        route = trip["route"]
        entered += route[0] == n_entry
        circulated += n_ring in route[:-1]  # crossed N's ring line and went on round, past the entry
    return entered * 3600.0 / horizon_s, circulated * 3600.0 / horizon_s


def _lane_capacity(q_vph: float, seed: int, horizon_s: float = 1200.0) -> tuple[float, float]:
    """Two lanes: return (vehicles/h entering from N's inner lane, saturated; vehicles/h going on round in the
    inner ring lane past N's entry), counted from lane changes sampled every second."""
    env = gym.make(
        ROUNDABOUT,
        config={"lanes": 2, "demand_vph": (3000.0, q_vph, q_vph, q_vph), "horizon_s": horizon_s, "sensing": "perfect"},
    ).unwrapped
    env.reset(seed=seed)
    g, core = env.network.graph, env.core
    inner_in = int(g.approach_lanes[g.approach_at(0, 0), 0])
    ring_inner = int(g.approach_lanes[g.approach_at(0, 1), 0])
    round_path = int(g.conn[ring_inner, 1])
    entered = circulated = 0
    prev = core.vi[K.I_LANE].copy()
    for _ in range(int(horizon_s)):
        env.step(0)
        lane, alive = core.vi[K.I_LANE], core.vi[K.I_ALIVE] == 1
        entered += int((alive & (prev == inner_in) & (lane != inner_in)).sum())
        circulated += int((alive & (prev != round_path) & (lane == round_path)).sum())
        prev = lane.copy()
    return entered * 3600.0 / horizon_s, circulated * 3600.0 / horizon_s


def _check_against_hcm(measure, a_vph: float, b_per_vph: float) -> None:
    """Assert ``measure(q, seed) -> (entry veh/h, circulating veh/h)`` against HCM's c = A exp(-B v_c): within the
    tolerance at no and low circulating flow, capacity falling as it grows, faster than HCM's by a bounded share."""
    points = []
    for q_vph in (0.0, 150.0, 300.0, 450.0):
        entry, circulating = np.mean([measure(q_vph, seed) for seed in (0, 1)], axis=0)
        points.append((circulating, entry, entry / (a_vph * np.exp(-b_per_vph * circulating))))
    (_, c0, r0), (v1, c1, r1), (v2, c2, r2), (v3, c3, r3) = points
    assert abs(r0 - 1.0) < HCM_TOLERANCE and abs(r1 - 1.0) < HCM_TOLERANCE, points
    assert c0 > c1 > c2 > c3 and 0.0 < v1 < v2 < v3, points
    assert 0.5 < r3 < r2 < r1 <= r0, points


@pytest.mark.slow
def test_entry_capacity_against_hcm():
    # HCM 6th ed. single lane: c = 1380 exp(-1.02e-3 v_c). Agreement within the tolerance holds up to a
    # circulating flow of about 200 veh/h only; above it the model enters fewer than HCM: 0.71 of it at 300
    # veh/h, 0.61 at 450 (5 seeds; circulating traffic arrives in platoons behind the vehicles that merged
    # upstream, and entrants want the critical headway at the moment they will be at their line). README and
    # CHANGELOG state the gap; this test keeps the range that agrees and the curve's shape from regressing.
    _check_against_hcm(_entry_capacity, 1380.0, 1.02e-3)


@pytest.mark.slow
def test_two_lane_entry_capacity_against_hcm():
    # HCM 6th ed. two-lane entry, one circulating lane (the spiral: the outer ring lane leaves before the entry):
    # c = 1420 exp(-0.91e-3 v_c) veh/h per entry lane. As one lane: within the tolerance to about 200 veh/h
    # circulating, below HCM beyond (0.73 at 270 veh/h, 0.64 at 420; 3 seeds of 1,800 s)
    _check_against_hcm(_lane_capacity, 1420.0, 0.91e-3)
