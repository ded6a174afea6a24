"""Episode metrics as their definitions in :mod:`evcorridor.envs.metrics` state them.

Trip delay (depart delay + time loss = arrival - scheduled arrival - free-flow time of the lanes
driven) is checked on hand-computable cases built directly on the core; the ambulance's delay in
an empty network; the clear-weather reference; the queue keys; and the per-trip records, from
which every aggregate is recomputed on all three envs.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from constructed import movement_id

import evcorridor  # noqa: F401  (registers the env ids)
from evcorridor.controllers import baseline_for
from evcorridor.network.intersection import build_intersection
from evcorridor.network.lane_graph import SIG_GREEN
from evcorridor.scenario.config import APPROACHES, IntersectionConfig
from evcorridor.sim import kernel as K
from evcorridor.sim.core import CoreSettings, TrafficCore
from evcorridor.sim.demand import ArrivalSchedule
from evcorridor.sim.params import PRESETS

S = APPROACHES.index("S")
THROUGH = 1
DT = 0.2
V0 = 13.9  # speed limit; the cars below have desired-speed factor 1
# Time loss is a sum of per-substep terms and the exit moment an interpolation in closed form:
# what remains is floating-point rounding (~1e-12 s over a trip); 1 ms leaves room for that
# while any lost substep (0.2 s) or half-substep stamping error would fail.
TOL_S = 1e-3


def _core(lanes: int = 3):
    cfg = IntersectionConfig(lanes=lanes)
    net = build_intersection(cfg)
    core = TrafficCore(net.graph, PRESETS["urban"], CoreSettings(dt=DT), trip_records=True)
    return net, core


def _through_arrivals(n_entries: int, times: list[float]) -> ArrivalSchedule:
    """Through cars at entry S only, desired-speed factor 1."""
    k = len(times)
    time = np.full((n_entries, k), np.inf)
    time[S] = times
    count = np.zeros(n_entries, dtype=np.int64)
    count[S] = k
    return ArrivalSchedule(time, np.full((n_entries, k, 1), THROUGH), np.ones((n_entries, k)), count)


def _trips(core: TrafficCore) -> list[dict]:
    f, _ = core.trip_table()
    return [
        {
            "index": int(f[K.TR_INDEX, k]),
            "entry": f[K.TR_ARRIVE, k],
            "depart": f[K.TR_DEPART, k],
            "arrival": f[K.TR_EXIT, k],
            "loss": f[K.TR_LOSS, k],
            "stops": int(f[K.TR_STOPS, k]),
        }
        for k in range(f.shape[1])
    ]


def _phase(net, movement: str) -> int:
    return next(i for i, p in enumerate(net.phases) if movement in p)


def test_free_flow_trip_arrives_after_exactly_its_free_flow_time():
    # One car through on a green the whole time. It is scheduled at 1.1 s, which the substep clock
    # makes 1.2 s; it enters then at its desired speed and keeps it: its front crosses the exit
    # end after (approach 250 m + box 30 m + exit 150 m) / 13.9 m/s, and it lost nothing.
    net, core = _core()
    core.reset(_through_arrivals(4, [1.1]), ev_time=np.inf, ev_approach=0)
    core.request_phase(0, _phase(net, "ST"))
    core.advance(40.0)
    (trip,) = _trips(core)
    free_flow = (250.0 + 2 * net.box_half_m[0] + 150.0) / V0
    assert trip["entry"] == pytest.approx(1.2, abs=1e-12) and trip["depart"] == pytest.approx(1.2, abs=1e-12)
    assert trip["arrival"] == pytest.approx(1.2 + free_flow, abs=1e-9)
    assert abs(trip["loss"]) < 1e-9
    assert core.trip_sum[S, K.TS_N] == 1 and abs(core.trip_sum[S, K.TS_DELAY]) < 1e-9


def test_waiting_at_a_blocked_entry_is_delay():
    # Both through lanes of S are blocked at the entry (a standing car 6 m in: no room to insert)
    # until t = 20 s. Cars scheduled at 2.0 s and 3.0 s wait in the backlog; the first substep that
    # can use the free entry places them there at its end, 20.2 s, one in each lane, at their
    # desired speed, and they drive at it: their delay is the wait, 18.2 s and 17.2 s, all of it
    # depart delay, and they arrive 20.2 s + free-flow time.
    net, core = _core()
    g = net.graph
    core.reset(_through_arrivals(4, [2.0, 3.0]), ev_time=np.inf, ev_approach=0)
    core.request_phase(0, _phase(net, "ST"))
    blockers = []
    for lane in g.entry_lanes[S][1:]:  # the lanes serving through traffic
        core.park(int(lane), np.array([6.0]))
        blockers.append(int(np.flatnonzero((core.vi[K.I_ALIVE] == 1) & (core.vi[K.I_LANE] == lane))[0]))
    core.advance(20.0)
    assert core.backlog()[S] == 2
    core.vi[K.I_ALIVE, blockers] = 0  # the entry is free from 20 s on
    core.advance(1.0)
    loss_waiting = core.sf[K.SF_LOSS_STEP]
    core.advance(40.0)
    trips = sorted(_trips(core), key=lambda t: t["index"])
    free_flow = (250.0 + 2 * net.box_half_m[0] + 150.0) / V0
    for trip, scheduled in zip(trips, (2.0, 3.0), strict=True):
        assert trip["depart"] == pytest.approx(20.2, abs=1e-12)
        assert trip["depart"] - trip["entry"] == pytest.approx(20.2 - scheduled, abs=1e-12)
        assert abs(trip["loss"]) < 1e-9
        assert trip["arrival"] == pytest.approx(20.2 + free_flow, abs=1e-9)
    assert core.trip_sum[S, K.TS_DELAY] == pytest.approx(18.2 + 17.2, abs=1e-9)
    assert loss_waiting == pytest.approx(2 * DT, abs=1e-12)  # the last substep of waiting, 2 cars


def test_red_of_known_length():
    # S has red from the start (the EW phase shows) until the controller asks for NS at 30 s; after
    # the EW phase's yellow (3 s) and all-red (2 s), S through turns green at 35 s. A car scheduled
    # at 0.2 s would cross the line at 0.2 + 250 / 13.9 = 18.19 s in free flow; it cannot before
    # 35 s, so its delay is at least 35 - 18.19 s, plus braking and accelerating. The
    # delay is its arrival minus its schedule minus the free-flow time, and it is the sum of
    # dt (1 - v / v0) over the substeps it drove (one speed per substep, and all its lanes have the
    # same desired speed), the last substep cut at the moment its front reaches the exit end.
    net, core = _core()
    core.reset(_through_arrivals(4, [0.2]), ev_time=np.inf, ev_approach=0)
    ew = _phase(net, "ET")
    core.sig_i[0, K.G_PHASE] = core.sig_i[0, K.G_NEXT] = core.sig_i[0, K.G_REQ] = ew
    loss_trace = 0.0
    green_at = None
    m_st = movement_id("ST")
    while core.si[K.SI_EXITED] == 0 and core.time < 120.0:
        if core.time >= 30.0 - 1e-9:
            core.request_phase(0, _phase(net, "ST"))
        alive = np.flatnonzero((core.vi[K.I_ALIVE] == 1) & (core.vi[K.I_CLASS] == K.CLASS_CAR))
        v = float(core.vf[K.F_SPEED, alive[0]]) if alive.size else None
        x = float(core.vf[K.F_POS, alive[0]]) if alive.size else 0.0
        lane = int(core.vi[K.I_LANE, alive[0]]) if alive.size else -1
        t = core.time
        core.advance(DT)
        if green_at is None and core.mov_state[m_st] == SIG_GREEN:
            green_at = t
        if v is None:
            continue
        if core.si[K.SI_EXITED] == 1:
            # the exit lane's end was reached within this substep, driving at v
            d = net.graph.length[lane] - x
            loss_trace += d / v - d / V0
        else:
            loss_trace += DT * (1.0 - v / V0)
    (trip,) = _trips(core)
    free_flow = (250.0 + 2 * net.box_half_m[0] + 150.0) / V0
    delay = trip["depart"] - trip["entry"] + trip["loss"]
    assert green_at == pytest.approx(35.0, abs=1e-9)
    assert trip["stops"] == 1
    assert delay == pytest.approx(trip["arrival"] - trip["entry"] - free_flow, abs=1e-9)
    assert trip["loss"] == pytest.approx(loss_trace, abs=1e-9)
    earliest = green_at - (0.2 + 250.0 / V0)
    assert earliest < delay < earliest + 15.0, delay


# ------------------------------------------------------------------ the ambulance


def _empty_intersection(turn: str, seed: int) -> dict:
    env = gym.make(
        "EVCorridor/Intersection-v2",
        config={
            "demand_vph": (0.0,) * 4,
            "warmup_s": 0.0,
            "horizon_s": 60.0,
            "ev_entry_time_s": (5.0, 15.0),
            "ev_turn": turn,
        },
    )
    env.reset(seed=seed)
    u = env.unwrapped
    movement = APPROACHES[int(u.core.si[K.SI_EV_APPROACH])] + turn
    action = next(i for i, p in enumerate(u.network.phases) if movement in p)
    info: dict = {}
    while "metrics" not in info:
        _, _, _, _, info = env.step(action)
    return info["metrics"]


SEEDS = range(4)  # different approaches and entry moments within a substep


def test_ambulance_going_straight_through_an_empty_network_has_no_delay():
    # Its movement green, nobody else: it enters at its desired speed at its scheduled moment and
    # keeps that speed, so its response time is its free-flow time (TOL_S: rounding only).
    for seed in SEEDS:
        m = _empty_intersection("T", seed)
        assert m["ev_completed"] and m["ev_stops"] == 0
        assert abs(m["ev_delay_s"]) < TOL_S, m
        assert abs(m["ev_response_time_s"] - m["ev_free_flow_s"]) < TOL_S, m


@pytest.mark.parametrize("turn", ["L", "R"])
def test_ambulance_turning_in_an_empty_network_loses_only_its_turn_slowdown(turn):
    # The free-flow reference has no acceleration: braking to the turn speed and accelerating after
    # the turn count as delay (module docstring). That slowdown is the same whatever the approach
    # or the moment of entry (exact scheduling and exit interpolation), and well below a third of
    # the trip.
    delays = [_empty_intersection(turn, seed) for seed in SEEDS]
    values = [m["ev_delay_s"] for m in delays]
    print(f"\nturn {turn}: ambulance delay in an empty network {values[0]:.3f} s")
    assert max(values) - min(values) < TOL_S, values
    assert all(0.0 < m["ev_delay_s"] < 0.3 * m["ev_free_flow_s"] for m in delays)
    assert all(abs(m["ev_response_time_s"] - m["ev_free_flow_s"] - m["ev_delay_s"]) < 1e-9 for m in delays)


@pytest.mark.parametrize(
    ("env_id", "config"),
    [
        ("EVCorridor/Corridor-v2", {"arterial_demand_vph": (0.0, 0.0), "side_demand_vph": (0.0,)}),
        ("EVCorridor/Grid-v2", {"demand_vph": (0.0,), "ev_origin": (0, "W"), "ev_destination": (2, "E")}),
    ],
    ids=["corridor", "grid"],
)
def test_ambulance_along_an_empty_arterial_has_no_delay(env_id, config):
    # Straight through every junction of an empty network, every signal showing the EW through phase.
    for seed in range(2):
        m = _empty_arterial(env_id, config, seed)
        assert m["ev_completed"] and m["ev_stops"] == 0, m
        assert abs(m["ev_delay_s"]) < TOL_S, m
        assert abs(m["ev_response_time_s"] - m["ev_free_flow_s"]) < TOL_S, m


def test_ambulance_in_rain_is_delayed_by_its_lower_speed():
    # The same empty arterial in rain: the ambulance drives at 0.9 x its clear-weather speed the
    # whole way (all straight), and the reference stays the clear-weather one.
    config = {"arterial_demand_vph": (0.0, 0.0), "side_demand_vph": (0.0,)}
    clear = _empty_arterial("EVCorridor/Corridor-v2", config, 0)
    rain = _empty_arterial("EVCorridor/Corridor-v2", {**config, "weather": "rain"}, 0)
    factor = 0.9  # evcorridor.sim.weather: rain
    assert rain["ev_completed"] and rain["ev_stops"] == 0, rain
    assert rain["ev_free_flow_s"] == pytest.approx(clear["ev_free_flow_s"], abs=1e-9)
    assert rain["ev_response_time_s"] == pytest.approx(clear["ev_free_flow_s"] / factor, abs=TOL_S)
    assert rain["ev_delay_s"] == pytest.approx(clear["ev_free_flow_s"] * (1.0 / factor - 1.0), abs=TOL_S)


def _empty_arterial(env_id: str, config: dict, seed: int) -> dict:
    """Metrics of an episode with every signal showing the EW through phase (raw actions)."""
    env = gym.make(
        env_id,
        config={**config, "warmup_s": 0.0, "horizon_s": 150.0, "ev_entry_time_s": (20.0, 30.0), "action_mode": "raw"},
    )
    env.reset(seed=seed)
    u = env.unwrapped
    ew = next(i for i, p in enumerate(u.network.phases) if "ET" in p)
    action = np.zeros(len(u.raw_action_nvec), dtype=np.int64)
    action[: u.n_junctions] = ew
    info: dict = {}
    while "metrics" not in info:
        if u.routable:
            action[-2] = u.ev_planned_turn()
        _, _, _, _, info = env.step(action)
    return info["metrics"]


# ------------------------------------------------------------------ weather, queues


def _episodes(env: str | gym.Env, seeds, **config) -> list[dict]:
    """Return the last step's info of an episode per seed under the env's baseline controller."""
    if isinstance(env, str):
        env = gym.make(env, config=config)
    out = []
    for seed in seeds:
        obs, _ = env.reset(seed=seed)
        controller = baseline_for(env)
        state, info = None, {}
        while "metrics" not in info:
            action, state = controller.predict(obs, state=state)
            obs, _, _, _, info = env.step(action)
        out.append(info)
    return out


@pytest.mark.parametrize(
    ("env_id", "demand"),
    [
        ("EVCorridor/Corridor-v2", {"arterial_demand_vph": (400.0, 400.0), "side_demand_vph": (100.0,)}),
        ("EVCorridor/Intersection-v2", {"demand_vph": (400.0, 300.0, 400.0, 300.0)}),
    ],
)
def test_rain_shows_more_delay_than_clear_weather(env_id: str, demand: dict):
    # Delay is measured against the clear-weather desired speeds: in rain everybody drives slower
    # (and keeps longer headways), so on the same seeds (the same vehicles) delay is larger. Below
    # capacity, where the slower speeds rather than the signals' reactions decide it, on every seed.
    config = {"horizon_s": 200.0, **demand}
    seeds = range(3)
    clear = [i["metrics"] for i in _episodes(env_id, seeds, weather="clear", **config)]
    rain = [i["metrics"] for i in _episodes(env_id, seeds, weather="rain", **config)]
    for c, r in zip(clear, rain, strict=True):
        assert r["mean_delay_s"] > c["mean_delay_s"] + 2.0, (c["mean_delay_s"], r["mean_delay_s"])
        assert r["ev_free_flow_s"] == pytest.approx(c["ev_free_flow_s"], abs=1e-9)  # one reference for both


def test_queue_keys_compare_like_with_like():
    (info,) = _episodes("EVCorridor/Corridor-v2", [0], horizon_s=100.0)
    m = info["metrics"]
    assert m["mean_queue_per_approach_veh"] == pytest.approx(m["mean_queue_veh"] / (4 * 4))
    assert m["mean_queue_per_approach_veh"] <= m["max_queue_veh"]


# ------------------------------------------------------------------ trip records

RECORD_CASES = [
    ("EVCorridor/Intersection-v2", {}),
    ("EVCorridor/Corridor-v2", {}),
    ("EVCorridor/Corridor-v2", {"ev_incident_segment": 1}),
    ("EVCorridor/Grid-v2", {}),
]


@pytest.mark.parametrize(("env_id", "config"), RECORD_CASES, ids=["intersection", "corridor", "incident", "grid"])
def test_metrics_recomputed_from_the_trip_records(env_id, config):
    env = gym.make(env_id, config={**config, "trip_records": True})
    (info,) = _episodes(env, [1])
    m, trips = info["metrics"], info["trips"]
    g = env.unwrapped.network.graph
    cars = [t for t in trips if t["vclass"] == "car"]
    done = [t for t in cars if t["completed"]]
    unfinished = [t for t in cars if not t["completed"]]
    horizon_h = 300.0 / 3600.0
    assert len(cars) == m["vehicles_served"]
    assert np.mean([t["delay_s"] for t in cars]) == pytest.approx(m["mean_delay_s"], abs=1e-9)
    assert len(done) == m["completed_veh"] > 0 and len(unfinished) == m["unfinished_veh"]
    assert np.mean([t["delay_s"] for t in done]) == pytest.approx(m["completed_delay_s"], abs=1e-9)
    assert np.mean([t["delay_s"] for t in unfinished]) == pytest.approx(m["unfinished_delay_s"], abs=1e-9)
    assert len(done) / horizon_h == pytest.approx(m["throughput_vph"], abs=1e-9)
    for e in range(g.entry_lanes.shape[0]):
        mine = [t["delay_s"] for t in cars if t["origin"] == e]
        assert len(mine) == m["approach_trips_veh"][e]
        assert (np.mean(mine) if mine else 0.0) == pytest.approx(m["approach_delay_s"][e], abs=1e-9)
    (ev,) = [t for t in trips if t["vclass"] == "ambulance"]
    assert ev["completed"] == m["ev_completed"]
    assert ev["delay_s"] == pytest.approx(m["ev_delay_s"], abs=1e-9)
    if ev["completed"]:
        assert ev["arrival_s"] - ev["entry_time_s"] == pytest.approx(m["ev_response_time_s"], abs=1e-9)
        assert ev["free_flow_s"] == pytest.approx(m["ev_free_flow_s"], abs=1e-9)
        assert (ev["destination"] == -1) == ("ev_incident_segment" in config)
    # every completed trip: delay = arrival - scheduled arrival - free-flow time, in the window
    warmup = 120.0
    for t in done:
        assert warmup < t["arrival_s"] <= warmup + 300.0 + 1e-9
        assert t["delay_s"] == pytest.approx(t["arrival_s"] - t["entry_time_s"] - t["free_flow_s"], abs=1e-9)
        assert t["depart_delay_s"] >= -1e-12 and t["free_flow_s"] > 0.0
        assert t["destination"] >= 0 and t["route"][0] == g.entry_approach[t["origin"]]
        assert t["stops"] == 0 or t["waiting_time_s"] > 0.0
    ids = [t["trip_id"] for t in trips]
    assert len(set(ids)) == len(ids), "trip ids repeat"


def test_trip_records_change_nothing_and_follow_the_vehicle_across_controllers():
    on = _episodes("EVCorridor/Intersection-v2", [3], trip_records=True, horizon_s=120.0)[0]
    off = _episodes("EVCorridor/Intersection-v2", [3], horizon_s=120.0)[0]
    assert on["metrics"] == off["metrics"]
    assert "trips" not in off
    env = gym.make("EVCorridor/Intersection-v2", config={"trip_records": True, "horizon_s": 120.0})
    env.reset(seed=3)
    for _ in range(120):
        env.step(0)  # one phase held: other delays, the same vehicles
    held = {t["trip_id"]: t for t in env.unwrapped.trip_records()}
    base = {t["trip_id"]: t for t in on["trips"]}
    common = set(held) & set(base)
    assert len(common) > 50
    assert all(held[i]["entry_time_s"] == base[i]["entry_time_s"] for i in common)
    assert all(held[i]["origin"] == base[i]["origin"] for i in common)


def test_trip_records_need_the_flag():
    env = gym.make("EVCorridor/Intersection-v2", config={"horizon_s": 20.0})
    env.reset(seed=0)
    with pytest.raises(RuntimeError, match="trip_records"):
        env.unwrapped.trip_records()
