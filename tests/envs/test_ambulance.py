"""The ambulance: free-flow time, emergency lane, crossing on red at a crawl, yielding.

Scenarios are built either through ``EVCorridor/Intersection-v2`` (config dicts, one
decision per second) or, where individual vehicles have to be placed, directly on the
core with a hand-made arrival schedule. Approach S (index 2) is the ambulance's
approach throughout; lane 0 of a road is its median lane, the emergency lane.
"""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
from constructed import movement_id

import evcorridor  # noqa: F401  (registers the env ids)
from evcorridor.network.intersection import build_intersection
from evcorridor.network.lane_graph import KIND_APPROACH, KIND_CONNECTOR, SIG_GREEN, SIG_RED
from evcorridor.scenario.config import APPROACHES, IntersectionConfig
from evcorridor.sim import kernel as K
from evcorridor.sim.core import CoreSettings, TrafficCore
from evcorridor.sim.demand import ArrivalSchedule
from evcorridor.sim.params import PRESETS

ENV_ID = "EVCorridor/Intersection-v2"
S = APPROACHES.index("S")
EM_S = S + 1  # emergency code of the action: 0 closed, 1..4 = N, E, S, W
LEFT, THROUGH = 0, 1
TURN_CODE = {"L": LEFT, "T": THROUGH, "R": 2}


def make_env(**config):
    return gym.make(ENV_ID, config=config)


def phase_with(u, *movements: str) -> int:
    """Index of the first phase showing green to all ``movements`` (e.g. "ST")."""
    return next(i for i, p in enumerate(u.network.phases) if all(m in p for m in movements))


def phase_without_approach(u, arm: str) -> int:
    """Index of the first phase that shows red to every movement of ``arm``."""
    return next(i for i, p in enumerate(u.network.phases) if not any(m[0] == arm for m in p))


def arrival_schedule(n_entries: int, entry: int, times, turns, v0_factor: float = 1.0) -> ArrivalSchedule:
    """Arrivals at one entry only (the others empty), for hand-built scenarios."""
    k = len(times)
    width = max(k, 1)
    time = np.full((n_entries, width), np.inf)
    time[entry, :k] = times
    turn = np.ones((n_entries, width), dtype=np.int64)
    turn[entry, :k] = turns
    v0f = np.ones((n_entries, width))
    v0f[entry, :k] = v0_factor
    count = np.zeros(n_entries, dtype=np.int64)
    count[entry] = k
    if "route" in {f.name for f in dataclasses.fields(ArrivalSchedule)}:
        # one turn per junction on the way: a single junction here
        return ArrivalSchedule(time=time, route=turn[:, :, None], v0_factor=v0f, count=count)
    return ArrivalSchedule(time=time, turn=turn, v0_factor=v0f, count=count)


def make_core(cfg: IntersectionConfig):
    net = build_intersection(cfg)
    settings = CoreSettings(
        dt=cfg.dt,
        min_green_s=cfg.min_green_s,
        yellow_s=cfg.yellow_s,
        all_red_s=cfg.all_red_s,
        ev_crawl_speed_mps=cfg.ev_red_crawl_speed_mps,
        ev_yield_distance_m=cfg.ev_yield_distance_m,
        halt_speed_mps=cfg.halt_speed_mps,
        vehicle_length_m=cfg.vehicle_length_m,
    )
    return net, TrafficCore(net.graph, PRESETS[cfg.idm_preset], settings)


def ev_response(core) -> float:
    """Exit minus scheduled entry time of the ambulance, inf if it has not left."""
    if core.si[K.SI_EV_STATE] != K.EV_DONE:
        return np.inf
    return float(core.sf[K.SF_EV_EXIT] - core.sf[K.SF_EV_SPAWN])


# ---------------------------------------------------------------- a. free flow


def _free_flow_episode(lanes: int, turn: str):
    env = make_env(
        lanes=lanes,
        demand_vph=(0.0, 0.0, 0.0, 0.0),
        warmup_s=0.0,
        horizon_s=60.0,
        ev_entry_time_s=(5.0, 5.0),
        ev_approaches=("S",),
        ev_turn=turn,
    )
    env.reset(seed=0)
    u = env.unwrapped
    action = phase_with(u, "S" + turn)  # emergency lanes closed
    info: dict = {}
    while "metrics" not in info:
        _, _, _, _, info = env.step(action)
    return info["metrics"], u


@pytest.mark.parametrize(
    ("lanes", "turn"), [(3, "T"), (3, "L"), (2, "T"), (2, "L")], ids=["3lanes-T", "3lanes-L", "2lanes-T", "2lanes-L"]
)
def test_free_flow_response_time(lanes, turn):
    # Empty network, the ambulance's movement green the whole time. The free-flow time
    # is length / desired speed on every lane of its path (speed changes instantaneous).
    # Going straight it keeps its desired speed, so it must match within 2%. A turn is
    # slower (sqrt(a_lat * radius)): the ambulance brakes before it and re-accelerates
    # after it, which the free-flow reference does not include, so there it must be no
    # faster than free flow and no more than 30% slower (about 20-25% measured: IDM's
    # delta = 4 approach to the desired speed after a slow turn takes ~10 s).
    m, u = _free_flow_episode(lanes, turn)
    dt = u.core.settings.dt
    resp, free = m["ev_response_time_s"], m["ev_free_flow_s"]
    print(f"\n{lanes} lanes, turn {turn}: response {resp:.2f} s, free flow {free:.2f} s, ratio {resp / free:.4f}")
    assert m["ev_completed"]
    assert m["ev_stops"] == 0
    assert resp >= free - dt, f"response {resp:.2f} s beats the free-flow time {free:.2f} s"
    limit = 0.02 if turn == "T" else 0.30
    assert resp / free - 1.0 <= limit, f"response {resp:.2f} s vs free flow {free:.2f} s"


@pytest.mark.parametrize("lanes", [3, 2])
def test_ambulance_slows_to_the_turn_speed_before_turning(lanes):
    # A turn connector's desired speed is sqrt(turn_lateral_accel * radius); a vehicle
    # that enters the turn much faster than that takes the curve at a lateral
    # acceleration far above the configured one. Empty network, left turn on green.
    cfg = IntersectionConfig(lanes=lanes)
    net, core = make_core(cfg)
    g = net.graph
    core.reset(
        arrival_schedule(g.entry_lanes.shape[0], S, times=[], turns=[]), ev_time=0.0, ev_approach=S, ev_turn=LEFT
    )
    core.request_phase(0, next(i for i, p in enumerate(net.phases) if "SL" in p))
    entry = None
    while core.time < 60.0 and core.si[K.SI_EV_STATE] != K.EV_DONE:
        ev = int(core.si[K.SI_EV_SLOT])
        lane0 = int(core.vi[K.I_LANE, ev]) if ev >= 0 else -1
        v0 = float(core.vf[K.F_SPEED, ev]) if ev >= 0 else 0.0
        core.advance(core.settings.dt)
        if entry is None and ev >= 0 and g.kind[lane0] == KIND_APPROACH and core.vi[K.I_LANE, ev] != lane0:
            entry = (int(core.vi[K.I_LANE, ev]), v0)
    assert entry is not None
    conn, v_entry = entry
    v_turn = float(g.speed_ev[conn])
    ratio = v_entry / v_turn
    print(f"\n{lanes} lanes: enters the left turn at {v_entry:.2f} m/s, turn speed {v_turn:.2f} m/s")
    assert v_entry <= v_turn + 0.5, (
        f"ambulance enters the left turn at {v_entry:.2f} m/s, {ratio:.1f}x the turn speed {v_turn:.2f} m/s "
        f"(lateral acceleration {ratio**2:.1f}x the configured one)"
    )


# ---------------------------------------------------------------- b. emergency lane

QUEUE_SEEDS = range(6)


def _queue_episode(seed: int, open_lane: bool, lanes: int = 3) -> dict:
    """High demand on S behind a red held for S all episode; the ambulance arrives on S
    at 60 s; S's emergency lane open from the first decision (before the queue forms)
    or closed."""
    env = make_env(
        lanes=lanes,
        demand_vph=(300.0, 300.0, 1400.0, 300.0),
        warmup_s=0.0,
        horizon_s=150.0,
        ev_entry_time_s=(60.0, 60.0),
        ev_approaches=("S",),
        ev_turn="T",
    )
    env.reset(seed=seed)
    u = env.unwrapped
    core, g = u.core, u.network.graph
    red = phase_without_approach(u, "S")
    action = red + u.n_phases * (EM_S if open_lane else 0)
    lanes_s = g.entry_lanes[S]
    in_lane0, queued_others, s_green = [], [], []
    info: dict = {}
    while "metrics" not in info:
        _, _, _, _, info = env.step(action)
        al = core.alive()
        car = core.vi[K.I_CLASS, al] == K.CLASS_CAR
        ln = core.vi[K.I_LANE, al]
        halted = core.vf[K.F_SPEED, al] < core.settings.halt_speed_mps
        in_lane0.append(int((car & (ln == lanes_s[0])).sum()))
        queued_others.append(int((car & halted & np.isin(ln, lanes_s[1:])).sum()))
        s_green.append(any(core.mov_state[movement_id("S" + t)] == SIG_GREEN for t in "LTR"))
    m = info["metrics"]
    return {
        "response": m["ev_response_time_s"],
        "completed": m["ev_completed"],
        "in_lane0": np.array(in_lane0),
        "queued_others": np.array(queued_others),
        "s_green": np.array(s_green),
    }


@pytest.fixture(scope="module")
def queue_runs() -> dict[bool, list[dict]]:
    return {open_lane: [_queue_episode(seed, open_lane) for seed in QUEUE_SEEDS] for open_lane in (False, True)}


def test_emergency_lane_gets_the_ambulance_past_a_standing_queue(queue_runs):
    closed = np.array([r["response"] for r in queue_runs[False]])
    opened = np.array([r["response"] for r in queue_runs[True]])
    print(f"\nresponse with S's emergency lane open {np.round(opened, 1)}, closed {np.round(closed, 1)} s")
    for r in queue_runs[False] + queue_runs[True]:
        assert not r["s_green"][10:].any()  # red for S held (after the initial clearance)
        assert r["queued_others"][60] >= 8  # a real standing queue when the ambulance arrives
    assert all(r["completed"] for r in queue_runs[True])
    assert (opened <= closed).all()
    # measured (2026-12-15, the corridor model): open 34.2 s, closed 41.2 s on average (with the lane
    # closed the ambulance still gets through: the cars held at the red ahead of it make way one at
    # a time, and it counts a discharging queue by the vehicles ahead of it when it picks a lane)
    assert opened.mean() <= 0.9 * closed.mean()
    assert closed.mean() - opened.mean() >= 5.0


def test_open_emergency_lane_stays_free_of_ordinary_traffic(queue_runs):
    # Opened before any vehicle arrived: none may enter it (at the entry or by a lane
    # change) while the other lanes of S fill up behind the red.
    for r in queue_runs[True]:
        assert r["in_lane0"].max() == 0, f"ordinary vehicles in S's emergency lane: {r['in_lane0'].tolist()}"
        assert r["queued_others"][-1] >= 15
    # ... whereas with the lane closed the median lane is used (left-turners queue there)
    assert sum(r["in_lane0"][59] for r in queue_runs[False]) >= len(QUEUE_SEEDS)


SPLIT_PHASES = (("SL", "ST", "SR"), ("NL", "NT", "NR"), ("EL", "ET", "ER"), ("WL", "WT", "WR"))


def _lane0_counts(seed: int, open_at: int | None) -> np.ndarray:
    """Ordinary vehicles in S's lane 0 after every decision. S gets all its movements
    green all episode (split phasing), half of S's traffic turns left, so the left lane
    (lane 0) carries moving traffic with gaps beside it in lane 1."""
    env = make_env(
        phases=SPLIT_PHASES,
        demand_vph=(300.0, 300.0, 1000.0, 300.0),
        turn_ratios=(0.5, 0.4, 0.1),
        warmup_s=0.0,
        horizon_s=90.0,
        ev_entry_time_s=(80.0, 80.0),
        ev_approaches=("N",),
    )
    env.reset(seed=seed)
    u = env.unwrapped
    core, g = u.core, u.network.graph
    s_green = phase_with(u, "SL", "ST", "SR")
    lane0 = int(g.entry_lanes[S, 0])
    counts = []
    for t in range(90):
        opened = open_at is not None and t >= open_at
        env.step(s_green + u.n_phases * (EM_S if opened else 0))
        al = core.alive()
        counts.append(int(((core.vi[K.I_LANE, al] == lane0) & (core.vi[K.I_CLASS, al] == K.CLASS_CAR)).sum()))
    assert core.si[K.SI_COLLISIONS] == 0
    return np.array(counts)


@pytest.mark.parametrize("seed", range(6))
def test_vehicles_leave_an_opened_emergency_lane_where_gaps_allow(seed):
    # Opened at 60 s with vehicles in it: they move out where gaps allow (lane 1 flows
    # beside them) and nobody takes their place, so the lane is empty 20 s later. With
    # the lane closed it keeps being used.
    opened, closed = _lane0_counts(seed, open_at=60), _lane0_counts(seed, open_at=None)
    assert opened[59] >= 1, "scenario: nobody in lane 0 when it opens"
    assert (opened[:60] == closed[:60]).all()  # same traffic until the opening
    assert closed[80:].max() >= 1
    assert (opened[80:] == 0).all(), f"S lane 0 after opening at 60 s: {opened[59:].tolist()}"


def test_vehicle_caught_in_an_opened_emergency_lane_does_not_strand_the_ambulance():
    # A left-turner stands at the S stop line in lane 0 with the through lanes queued
    # beside it (red for S). Then S's emergency lane opens, the ambulance (through)
    # arrives on S and the left phase starts: the left-turner can neither move aside
    # (no gap) nor, if it is kept from entering the box from the emergency lane, drive
    # off on its own green, and the ambulance would wait behind it for good.
    def run(open_lane: bool) -> float:
        cfg = IntersectionConfig()
        net, core = make_core(cfg)
        g = net.graph
        times, turns = [0.0] * 7, [LEFT] + [THROUGH] * 6
        core.reset(
            arrival_schedule(g.entry_lanes.shape[0], S, times, turns), ev_time=40.0, ev_approach=S, ev_turn=THROUGH
        )
        core.request_phase(0, next(i for i, p in enumerate(net.phases) if not any(m[0] == "S" for m in p)))
        core.advance(40.0)
        lane0 = int(g.entry_lanes[S, 0])
        al = core.alive()
        assert ((core.vi[K.I_LANE, al] == lane0) & (core.vi[K.I_TURN, al] == LEFT)).sum() == 1
        cars = al[core.vi[K.I_CLASS, al] == K.CLASS_CAR]
        assert (core.vf[K.F_SPEED, cars] < 0.1).all()  # everybody standing at the red (the ambulance just arrives)
        if open_lane:
            core.set_emergency_lane(S)
        core.request_phase(0, next(i for i, p in enumerate(net.phases) if "SL" in p))
        while core.time < 160.0 and core.si[K.SI_EV_STATE] != K.EV_DONE:
            core.advance(core.settings.dt)
        return ev_response(core)

    closed, opened = run(False), run(True)
    print(f"\nstranded scenario: response closed {closed:.1f} s, opened {opened:.1f} s")
    # The opened lane (its left-turner drives off on the left arrow) must let it through soon;
    # with the lane closed the ambulance picks the free left lane itself (measured: 34.8 s both).
    assert opened < 60.0, f"with the emergency lane open the ambulance needed {opened:.1f} s"
    assert opened <= closed


# ---------------------------------------------------------------- c. crossing on red


@pytest.mark.parametrize(
    ("crawl", "cross_vph"),
    [(5.0, 0.0), (5.0, 600.0), (3.0, 0.0)],
    ids=["crawl5-empty", "crawl5-cross-traffic", "crawl3-empty"],
)
def test_ambulance_crosses_a_red_at_crawl_speed(crawl, cross_vph):
    env = make_env(
        demand_vph=(0.0, cross_vph, 0.0, cross_vph),
        warmup_s=0.0,
        horizon_s=90.0,
        ev_entry_time_s=(20.0, 20.0),
        ev_approaches=("S",),
        ev_turn="T",
        ev_red_crawl_speed_mps=crawl,
    )
    env.reset(seed=1)
    u = env.unwrapped
    core, g = u.core, u.network.graph
    red = phase_without_approach(u, "S")
    core.request_phase(0, red)  # held all episode; the core is stepped substep by substep
    st = movement_id("ST")
    crossing_speed, conn_speeds, red_throughout, conflicts = None, [], True, []
    while core.time < 90.0 and core.si[K.SI_EV_STATE] != K.EV_DONE:
        ev = int(core.si[K.SI_EV_SLOT])
        lane0 = int(core.vi[K.I_LANE, ev]) if ev >= 0 else -1
        v_before = float(core.vf[K.F_SPEED, ev]) if ev >= 0 else 0.0
        core.advance(core.settings.dt)
        if core.si[K.SI_EV_STATE] == K.EV_PENDING:
            continue
        red_throughout &= bool(core.mov_state[st] == SIG_RED)
        if ev < 0 or not core.vi[K.I_ALIVE, ev]:
            continue
        lane1 = int(core.vi[K.I_LANE, ev])
        if g.kind[lane1] == KIND_CONNECTOR:
            conn_speeds.append(float(core.vf[K.F_SPEED, ev]))
            if g.kind[lane0] == KIND_APPROACH:
                crossing_speed = v_before
                al = core.alive()
                on = al[(g.kind[core.vi[K.I_LANE, al]] == KIND_CONNECTOR) & (al != ev)]
                conflicts += [int(s) for s in on if g.conflict[lane1, core.vi[K.I_LANE, s]]]
    m = u.metrics()
    print(
        f"\ncrawl {crawl} m/s, cross traffic {cross_vph} veh/h: crossed the stop line at {crossing_speed} m/s, "
        f"max {max(conn_speeds, default=0):.2f} m/s in the box; response {m['ev_response_time_s']:.1f} s "
        f"(free flow {m['ev_free_flow_s']:.1f} s)"
    )
    assert m["ev_completed"], "the ambulance did not get across the red"
    assert red_throughout, "S through was not red the whole time"
    assert not conflicts, f"entered the box while crossing paths were occupied by {conflicts}"
    assert m["collisions"] == 0
    assert crossing_speed <= crawl + 0.5, f"crossed the red stop line at {crossing_speed:.2f} m/s (crawl {crawl})"
    assert max(conn_speeds) <= crawl + 0.5, f"{max(conn_speeds):.2f} m/s in the box on red (crawl {crawl})"


# ---------------------------------------------------------------- d. yielding


def _platoon_run(yield_distance_m: float) -> dict:
    """Two lanes per road, S green held. Eight slow through cars (half the speed limit)
    enter S two seconds apart and spread over both lanes; the ambulance enters behind
    them at full speed and catches up within its yield distance."""
    cfg = IntersectionConfig(lanes=2, ev_yield_distance_m=yield_distance_m)
    net, core = make_core(cfg)
    g = net.graph
    n = 8
    core.reset(
        arrival_schedule(g.entry_lanes.shape[0], S, times=2.0 * np.arange(n), turns=[THROUGH] * n, v0_factor=0.5),
        ev_time=2.0 * n,
        ev_approach=S,
        ev_turn=THROUGH,
    )
    core.request_phase(0, next(i for i, p in enumerate(net.phases) if "ST" in p))
    ahead, yielded, path = set(), set(), []
    while core.time < 200.0 and core.si[K.SI_EV_STATE] != K.EV_DONE:
        ev = int(core.si[K.SI_EV_SLOT])
        before = np.zeros(0, dtype=np.int64)
        if ev >= 0:
            lane = int(core.vi[K.I_LANE, ev])
            if not path or path[-1] != lane:
                path.append(lane)
            if g.kind[lane] == KIND_APPROACH:
                al = core.alive()
                gap = core.vf[K.F_POS, al] - core.vf[K.F_POS, ev]
                zone = (core.vi[K.I_LANE, al] == lane) & (gap > 0) & (gap < cfg.ev_yield_distance_m)
                before = al[zone & (core.vi[K.I_CLASS, al] == K.CLASS_CAR)]
                ahead.update(before.tolist())
        core.advance(core.settings.dt)
        for s in before:
            new = core.vi[K.I_LANE, s]
            if g.kind[new] == KIND_APPROACH and new != lane:
                yielded.add(int(s))  # moved to another lane while the ambulance was close behind
    free = float(sum(g.length[ln] / g.speed_ev[ln] for ln in path))
    return {
        "response": ev_response(core),
        "free": free,
        "ahead": ahead,
        "yielded": yielded,
        "collisions": int(core.si[K.SI_COLLISIONS]),
        "hard_stops": int(core.si[K.SI_HARD_STOPS]),
    }


def test_vehicles_ahead_of_the_ambulance_yield():
    r = _platoon_run(100.0)
    control = _platoon_run(0.0)  # nobody yields: the ambulance is stuck behind a slow car
    print(
        f"\nyield: {len(r['yielded'])}/{len(r['ahead'])} vehicles ahead moved aside, response {r['response']:.1f} s "
        f"(free flow {r['free']:.1f} s); without yielding {control['response']:.1f} s"
    )
    assert len(r["ahead"]) >= 3
    assert r["yielded"] == r["ahead"], f"did not yield: {sorted(r['ahead'] - r['yielded'])}"
    assert r["collisions"] == 0 and r["hard_stops"] == 0
    assert r["response"] <= 1.15 * r["free"]
    assert control["response"] >= r["response"] + 20.0
