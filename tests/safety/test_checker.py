"""The safety checker sees what it is meant to see, and watching changes nothing.

Each planted fault takes a real mid-episode state, lets the monitor record the start of
a substep, then corrupts the state the way a kernel bug would before the monitor checks
the end of it.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import evcorridor
from evcorridor.network.lane_graph import KIND_APPROACH, SIG_RED
from evcorridor.safety import SafetyMonitor
from evcorridor.sim import kernel as K

BUSY = {"EVCorridor/Intersection-v2": {"demand_vph": (1500.0,) * 4}}


def _busy_env(env_id: str = "EVCorridor/Intersection-v2", warmup_s: float = 120.0):
    env = gym.make(env_id, config={**BUSY.get(env_id, {}), "warmup_s": warmup_s})
    env.reset(seed=0)
    return env, env.unwrapped.core, env.unwrapped.network.graph


def _check(core, graph, corrupt) -> dict[str, int]:
    monitor = SafetyMonitor(graph)
    monitor.before_substep(core)
    corrupt()
    monitor.after_substep(core)
    monitor.after_second(core)
    return {k: v for k, v in monitor.report.counts.items() if v}


def _approach_cars(core, graph) -> np.ndarray:
    al = core.alive()
    return al[(graph.kind[core.vi[K.I_LANE, al]] == KIND_APPROACH) & (core.vi[K.I_CLASS, al] == K.CLASS_CAR)]


def test_overlap_in_a_lane_is_found() -> None:
    env, core, g = _busy_env()
    cars = _approach_cars(core, g)
    lanes, counts = np.unique(core.vi[K.I_LANE, cars], return_counts=True)
    lane = lanes[np.argmax(counts)]
    a, b = cars[core.vi[K.I_LANE, cars] == lane][:2]

    def corrupt() -> None:
        core.vf[K.F_POS, a] = core.vf[K.F_POS, b] - 1.0

    assert "overlaps" in _check(core, g, corrupt)


def test_red_entry_and_box_conflict_are_found() -> None:
    env, core, g = _busy_env()
    cars = _approach_cars(core, g)
    red = [s for s in cars if core.mov_state[g.movement[g.conn[core.vi[K.I_LANE, s], core.vi[K.I_TURN, s]]]] == SIG_RED]
    s = red[0]
    c = g.conn[core.vi[K.I_LANE, s], core.vi[K.I_TURN, s]]
    other = int(np.flatnonzero(g.conflict[c])[0])
    t = [x for x in cars if x != s][0]

    def corrupt() -> None:
        core.vi[K.I_LANE, s], core.vf[K.F_POS, s] = c, 6.0
        core.vi[K.I_LANE, t], core.vf[K.F_POS, t] = other, 6.0

    found = _check(core, g, corrupt)
    assert "red_entries" in found and "box_conflicts" in found


def test_entering_an_open_emergency_lane_is_found() -> None:
    env, core, g = _busy_env()
    approach = 0
    core.set_emergency_lane(approach)
    em = int(g.approach_lanes[approach, 0])
    cars = [s for s in _approach_cars(core, g) if core.vi[K.I_LANE, s] == g.approach_lanes[approach, 1]]
    s = cars[0]

    def corrupt() -> None:
        core.vi[K.I_LANE, s] = em
        core.vf[K.F_POS, s] = 1.0  # at the start of the lane: no overlap with anybody in it

    assert "emergency_lane_entries" in _check(core, g, corrupt)


def test_lost_vehicle_and_bad_state_are_found() -> None:
    env, core, g = _busy_env()
    s = _approach_cars(core, g)[0]

    def corrupt() -> None:
        core.vi[K.I_ALIVE, s] = 0  # vanishes without exiting
        core.vf[K.F_SPEED, _approach_cars(core, g)[0]] = np.nan

    found = _check(core, g, corrupt)
    assert "conservation" in found and "bad_state" in found


def _standing_ambulance():
    # a light-traffic intersection with the ambulance on its approach, stopped where it is
    env = gym.make("EVCorridor/Intersection-v2", config={"demand_vph": (100.0,) * 4, "ev_entry_time_s": (1.0, 1.0)})
    env.reset(seed=0)
    core, g = env.unwrapped.core, env.unwrapped.network.graph
    while core.si[K.SI_EV_SLOT] < 0 or core.vf[K.F_POS, core.si[K.SI_EV_SLOT]] < 50.0:
        env.step(0)
    ev = int(core.si[K.SI_EV_SLOT])
    assert g.kind[core.vi[K.I_LANE, ev]] == KIND_APPROACH
    core.vf[K.F_SPEED, ev] = 0.0
    return core, g


@pytest.mark.parametrize("open_lane", [True, False], ids=["lane-open", "lane-closed"])
def test_the_ambulance_passing_a_car_is_a_corridor_only_in_an_open_emergency_lane(open_lane: bool) -> None:
    core, g = _standing_ambulance()
    ev = int(core.si[K.SI_EV_SLOT])
    lane = int(core.vi[K.I_LANE, ev])
    approach = int(g.approach[lane])
    em = int(g.approach_lanes[approach, 0])
    if open_lane:
        core.set_emergency_lane(approach)
    car = next(s for s in core.alive() if s != ev and core.vi[K.I_CLASS, s] == K.CLASS_CAR)
    core.vi[K.I_LANE, car] = em  # a car standing in the median lane, ahead of the ambulance
    core.vf[K.F_POS, car] = core.vf[K.F_POS, ev] + 30.0
    core.vf[K.F_SPEED, car] = 0.0

    def corrupt() -> None:  # the ambulance moves into the median lane, side by side with it
        core.vi[K.I_LANE, ev] = em
        core.vf[K.F_POS, ev] = core.vf[K.F_POS, car] - 2.0

    monitor = SafetyMonitor(g)
    monitor.before_substep(core)
    corrupt()
    monitor.after_substep(core)
    found = {k: v for k, v in monitor.report.counts.items() if v}
    if open_lane:
        assert not found and monitor.report.corridor_passes == 1, found
    else:
        assert "overlaps" in found and monitor.report.corridor_passes == 0


def test_an_ambulance_standing_with_a_way_on_is_found_stranded() -> None:
    core, g = _standing_ambulance()
    monitor = SafetyMonitor(g)
    for _ in range(5):
        monitor.after_second(core)  # five seconds standing with a free lane beside it
    assert monitor.report.counts["ev_stranded"] == 1, monitor.report.summary()
    for _ in range(5):
        monitor.after_second(core)
    assert monitor.report.counts["ev_stranded"] == 1  # reported once per stop


def test_a_way_on_open_for_an_instant_is_not_yet_a_stranding() -> None:
    core, g = _standing_ambulance()
    monitor = SafetyMonitor(g)
    ev = int(core.si[K.SI_EV_SLOT])
    lane = core.vi[K.I_LANE, ev]
    # a car standing ahead of it, and one beside it on each side, for five seconds
    others = [s for s in core.alive() if s != ev][:3]
    saved = core.vi[K.I_LANE, others].copy(), core.vf[K.F_POS, others].copy(), core.vf[K.F_SPEED, others].copy()
    for s, ln in zip(others, [lane, g.left[lane], g.right[lane]], strict=True):
        core.vi[K.I_LANE, s] = ln if ln >= 0 else lane
        core.vf[K.F_POS, s] = core.vf[K.F_POS, ev] + (10.0 if ln == lane else 0.0)
        core.vf[K.F_SPEED, s] = 0.0
    for _ in range(5):
        monitor.after_second(core)
    assert monitor.report.counts["ev_stranded"] == 0, monitor.report.summary()
    core.vi[K.I_LANE, others], core.vf[K.F_POS, others], core.vf[K.F_SPEED, others] = saved
    monitor.after_second(core)  # the way opens: one second is not yet a missed chance
    assert monitor.report.counts["ev_stranded"] == 0, monitor.report.summary()
    monitor.after_second(core)
    assert monitor.report.counts["ev_stranded"] == 1


@pytest.mark.parametrize("env_id", evcorridor.ALL_IDS)
def test_a_watched_env_steps_exactly_as_an_unwatched_one(env_id: str) -> None:
    # The monitor drives the core one substep per kernel call; nothing may differ.
    plain, watched = gym.make(env_id), gym.make(env_id)
    obs_a, _ = plain.reset(seed=5)
    obs_b, _ = watched.reset(seed=5)
    SafetyMonitor.for_env(watched)
    plain.action_space.seed(5)
    for _ in range(80):
        action = plain.action_space.sample()
        obs_a, r_a, _, _, info_a = plain.step(action)
        obs_b, r_b, _, _, info_b = watched.step(action)
        np.testing.assert_array_equal(obs_a, obs_b)
        assert r_a == r_b and info_a["rewards"] == info_b["rewards"]
    assert plain.unwrapped.metrics() == watched.unwrapped.metrics()
    assert watched.unwrapped.core.si[K.SI_EXITED] > 10  # traffic went through the boxes meanwhile


@pytest.mark.parametrize("inside", [True, False])
def test_merging_paths_must_keep_their_order_where_they_share_the_road(inside: bool) -> None:
    # two paths into one lane (a roundabout's entry and its ring): level with each other, measured back from the
    # lane they run into, is an overlap on their last metres, where the centre lines lie within a vehicle width
    # (LaneGraph.merge_m); further back the paths run apart, however near their distances to the merge
    env, core, g = _busy_env("EVCorridor/Roundabout-v3", warmup_s=20.0)  # (its ring not yet full)
    length = core.settings.vehicle_length_m
    occupied = set(core.vi[K.I_LANE, core.alive()].tolist())
    (c, q, shared), *_ = [
        (c, int(g.merge_idx[k]), float(g.merge_m[k]))
        for c in range(g.n_lanes)
        for k in range(g.merge_ptr[c], g.merge_ptr[c + 1])
        if not {c, int(g.merge_idx[k])} & occupied
        and min(g.length[c], g.length[g.merge_idx[k]]) > g.merge_m[k] + length + 1.5
    ]
    assert shared > 1.0
    a, b = _approach_cars(core, g)[:2]
    back = 1.0 if inside else shared + 1.0  # [m] before the common end: the fronts inside the shared end, or not

    def corrupt() -> None:
        core.vi[K.I_LANE, a], core.vf[K.F_POS, a] = c, g.length[c] - back
        core.vi[K.I_LANE, b], core.vf[K.F_POS, b] = q, g.length[q] - back - 0.5

    assert ("overlaps" in _check(core, g, corrupt)) == inside
