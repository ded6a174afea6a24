"""Targeted safety regressions on hand-built scenarios at one junction.

Random actions at maximum demand on every env, checked substep by substep, are in
``tests/safety/``; these cases pin down situations random control rarely produces.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from constructed import movement_id

import evcorridor  # noqa: F401  (registers the env ids)
from evcorridor.network.intersection import build_intersection
from evcorridor.network.lane_graph import (
    KIND_CONNECTOR,
    SIG_GREEN,
)
from evcorridor.scenario.config import APPROACHES, IntersectionConfig
from evcorridor.sim import kernel as K
from evcorridor.sim.core import CoreSettings, TrafficCore
from evcorridor.sim.demand import ArrivalSchedule
from evcorridor.sim.params import PRESETS

# ---------------------------------------------------------------- targeted regressions

S = APPROACHES.index("S")
THROUGH = 1


def arrival_schedule(n_entries: int, entry: int, times, turns, v0_factor: float = 1.0) -> ArrivalSchedule:
    """Arrivals at one entry only (the others empty), for hand-built scenarios."""
    k = len(times)
    time = np.full((n_entries, k), np.inf)
    time[entry] = times
    turn = np.ones((n_entries, k), dtype=np.int64)
    turn[entry] = turns
    v0f = np.ones((n_entries, k))
    v0f[entry] = v0_factor
    count = np.zeros(n_entries, dtype=np.int64)
    count[entry] = k
    if "route" in {f.name for f in dataclasses.fields(ArrivalSchedule)}:
        # one turn per junction on the way: a single junction here
        return ArrivalSchedule(time=time, route=turn[:, :, None], v0_factor=v0f, count=count)
    return ArrivalSchedule(time=time, turn=turn, v0_factor=v0f, count=count)


def _green_ends_before_the_line(open_emergency_lane: bool) -> TrafficCore:
    """Two through vehicles side by side on S (two lanes per road) at 50 km/h towards a
    green; when they are a few metres from the stop line, too close to stop, the green
    ends and (optionally) S's emergency lane, the lane of one of them, opens. The
    vehicle beside it leaves it no gap to move out sideways.
    """
    cfg = IntersectionConfig(lanes=2)
    net = build_intersection(cfg)
    g = net.graph
    s_phase = next(i for i, p in enumerate(net.phases) if "ST" in p)
    other_phase = next(i for i, p in enumerate(net.phases) if "ST" not in p)
    core = TrafficCore(g, PRESETS[cfg.idm_preset], CoreSettings(dt=cfg.dt))
    core.reset(
        arrival_schedule(g.entry_lanes.shape[0], S, times=[0.0, 0.0], turns=[THROUGH, THROUGH]),
        ev_time=np.inf,
        ev_approach=0,
        ev_turn=THROUGH,
    )
    core.request_phase(0, s_phase)
    lanes = [int(x) for x in g.entry_lanes[S]]
    st = movement_id("ST")
    b = PRESETS[cfg.idm_preset].b
    switched = False
    while core.time < 60.0 and core.si[K.SI_EXITED] < 2:
        core.advance(core.settings.dt)
        if switched:
            continue
        al = core.alive()
        if al.size == 2 and sorted(core.vi[K.I_LANE, al].tolist()) == sorted(lanes):
            dist = g.length[lanes[0]] - core.vf[K.F_POS, al]
            v = core.vf[K.F_SPEED, al]
            if dist.max() < 8.0:
                assert core.mov_state[st] == SIG_GREEN
                assert abs(core.vf[K.F_POS, al[0]] - core.vf[K.F_POS, al[1]]) < 0.5  # abreast
                assert (v * v / (2.0 * b) > dist + 10.0).all()  # neither can stop comfortably
                core.request_phase(0, other_phase)
                if open_emergency_lane:
                    core.set_emergency_lane(S)
                switched = True
    assert switched, "scenario did not develop as intended"
    return core


@pytest.mark.parametrize("open_emergency_lane", [False, True], ids=["lane-closed", "lane-opened-at-yellow"])
def test_no_clamp_when_the_green_ends_just_before_the_stop_line(open_emergency_lane):
    # A vehicle that cannot stop when its green ends is let through on yellow; the same
    # must hold if its lane becomes the emergency lane at that moment (random control
    # does both in the same second, and a controller may well open the ambulance's lane
    # as it ends the cross street's green).
    core = _green_ends_before_the_line(open_emergency_lane)
    assert core.si[K.SI_HARD_STOPS] == 0, "a vehicle was clamped at the stop line (braking beyond acc_max)"
    assert core.si[K.SI_RED_VIOLATIONS] == 0
    assert core.si[K.SI_COLLISIONS] == 0


def test_ambulance_never_shares_the_box_with_a_crossing_left_turner():
    # Two lanes per road, S's emergency lane open and S green (split phasing: all of S's
    # movements): a left-turner displaced from lane 0 turns from lane 1 (the shared
    # connector, which crosses the through path from lane 0), and the ambulance arrives
    # in the open lane 0 a few seconds behind it, at speed. The box-conflict rule must
    # keep them off the crossing paths at the same time.
    cfg = IntersectionConfig(lanes=2)
    net = build_intersection(cfg)
    g = net.graph
    s_phase = next(i for i, p in enumerate(net.phases) if "ST" in p and "SL" in p)
    core = TrafficCore(g, PRESETS[cfg.idm_preset], CoreSettings(dt=cfg.dt))
    core.reset(
        arrival_schedule(g.entry_lanes.shape[0], S, times=[0.0], turns=[0]),
        ev_time=4.0,
        ev_approach=S,
        ev_turn=THROUGH,
    )
    core.set_emergency_lane(S)
    core.request_phase(0, s_phase)
    used: set[tuple[int, int]] = set()  # (class, connector)
    shared_box: list[str] = []
    while core.time < 60.0 and core.si[K.SI_EXITED] < 2:
        core.advance(core.settings.dt)
        al = core.alive()
        on = al[g.kind[core.vi[K.I_LANE, al]] == KIND_CONNECTOR]
        used |= {(int(core.vi[K.I_CLASS, s]), int(core.vi[K.I_LANE, s])) for s in on}
        if on.size == 2 and g.conflict[core.vi[K.I_LANE, on[0]], core.vi[K.I_LANE, on[1]]]:
            shared_box.append(f"t={core.time:.1f} x={np.round(core.vf[K.F_POS, on], 2).tolist()}")
    lane0, lane1 = (int(x) for x in g.entry_lanes[S])
    assert (K.CLASS_CAR, int(g.conn[lane1, 0])) in used, "the left-turner should turn from lane 1"
    assert (K.CLASS_EV, int(g.conn[lane0, THROUGH])) in used, "the ambulance should go through from lane 0"
    assert core.si[K.SI_EXITED] == 2
    assert not shared_box, "ambulance and left-turner on crossing paths at once: " + ", ".join(shared_box)


def test_a_path_sharing_the_road_follows_the_nearest_vehicle_ahead_on_its_sibling():
    """Two paths leaving one lane share its first metres: a vehicle on one keeps behind the nearest vehicle
    ahead on the other, even when a later one has entered that path behind it (it looked at the rearmost
    only, found it behind, and drove into the one ahead: ingolstadt7, random actions)."""
    g = build_intersection(IntersectionConfig(lanes=2)).graph
    own, other = next(
        (int(a), int(b))
        for a in np.flatnonzero(g.kind == KIND_CONNECTOR)
        for b in np.flatnonzero((g.kind == KIND_CONNECTOR) & (g.source == g.source[a]))
        if a != b and min(g.shared_m[a], g.shared_m[b]) > 6.0
    )
    core = TrafficCore(g, PRESETS["urban"], CoreSettings())
    length = core.settings.vehicle_length_m
    ahead, later = 0, 1  # on `other`: one whose rear is still on the shared road, and one behind us
    vf = np.zeros((K.F_DEST_M + 1, 2))
    vf[K.F_POS] = (g.shared_m[other] - 1.0 + length, 0.5)
    vf[K.F_LEN] = length
    n_lanes = g.n_lanes
    lane_start, lane_n = np.zeros(n_lanes, dtype=np.int64), np.zeros(n_lanes, dtype=np.int64)
    lane_n[other] = 2
    order = np.array([later, ahead])  # rear first
    x_own = 1.0  # our front, between the two
    gap, _ = K._sibling_gap(
        own, g.source[own], x_own, order, lane_start, lane_n, vf, g.conn, g.conn_wide, g.shared_m, core.params
    )
    assert gap == pytest.approx(vf[K.F_POS, ahead] - length - x_own, abs=1e-9)
