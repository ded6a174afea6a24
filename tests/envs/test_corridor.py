"""Corridor-v2: spillback between junctions, coordination, the emergency lane, incidents, metrics.

Junction ``j``'s approach from arm ``arm`` is ``j * 4 + arm`` (arms N, E, S, W = 0..3);
the arterial runs W -> E through junctions 0..J-1, so the link from junction ``j`` to
``j + 1`` is approach ``(j + 1) * 4 + 3``. Default phases: 0 NS through+right, 1 NS
left, 2 EW through+right, 3 EW left. Response times are compared over common random
numbers: a seed fixes the arrivals and the ambulance's entry time whatever the control.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import evcorridor  # noqa: F401  (registers the env ids)
from evcorridor.network.lane_graph import SIG_GREEN
from evcorridor.sim import kernel as K

ENV_ID = "EVCorridor/Corridor-v2"
ARM_W = 3
NS_THROUGH, EW_THROUGH = 0, 2
NONE, GREEN_WAVE, OPEN_LANE = 0, 3, 4
CO2_KG_PER_L_PETROL = (2.0, 2.6)  # tank-to-wheel CO2 of a litre of petrol is about 2.3 kg


def make(**config):
    return gym.make(ENV_ID, config=config)


def run_episode(env, seed: int, policy) -> dict:
    """Run one episode with ``policy(unwrapped_env, obs, step) -> action``; return its metrics."""
    obs, _ = env.reset(seed=seed)
    u = env.unwrapped
    k = 0
    while True:
        obs, _, terminated, truncated, info = env.step(policy(u, obs, k))
        k += 1
        if terminated or truncated:
            return info["metrics"]


def constant(action: int):
    return lambda u, obs, k: action  # noqa: ARG005


def response_times(config: dict, policy, seeds) -> list[float]:
    env = make(**config)
    return [run_episode(env, s, policy)["ev_response_time_s"] for s in seeds]


def check_core_invariants(core) -> None:
    """No overlap in any lane, no red-light entry, no vehicle lost, nobody parked."""
    vi, vf = core.vi, core.vf
    alive = np.flatnonzero(vi[K.I_ALIVE] == 1)
    assert not np.any(vi[K.I_CLASS, alive] == K.CLASS_PARKED)
    lane, pos, length = vi[K.I_LANE, alive], vf[K.F_POS, alive], vf[K.F_LEN, alive]
    assert np.all(np.isfinite(pos)) and np.all(np.isfinite(vf[K.F_SPEED, alive]))
    order = np.lexsort((pos, lane))
    lane, pos, length = lane[order], pos[order], length[order]
    same = lane[1:] == lane[:-1]
    overlap = (pos[1:] - length[1:] < pos[:-1] - 1e-6) & same
    assert not overlap.any(), f"vehicles overlap on lanes {np.unique(lane[1:][overlap]).tolist()}"
    assert core.si[K.SI_COLLISIONS] == 0
    assert core.si[K.SI_RED_VIOLATIONS] == 0
    entered, exited = int(core.si[K.SI_ENTERED]), int(core.si[K.SI_EXITED])
    assert entered == core.n_vehicles + exited, "a vehicle appeared or vanished"
    ev_entered = int(core.si[K.SI_EV_STATE] in (K.EV_IN_NETWORK, K.EV_DONE))
    assert entered == int(core.arr_ptr.sum()) + ev_entered, "entries do not match the arrivals taken from the backlogs"


# ----------------------------------------------------------------------------- spillback


def _lane_occupancy(core, lanes: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per lane: vehicles, halted vehicles, rear position of the last vehicle (inf if empty)."""
    vi, vf = core.vi, core.vf
    alive = vi[K.I_ALIVE] == 1
    n, halted, tail = [], [], []
    for ln in lanes:
        on = np.flatnonzero(alive & (vi[K.I_LANE] == ln))
        n.append(on.size)
        halted.append(int((vf[K.F_SPEED, on] < 0.1).sum()))
        tail.append(float((vf[K.F_POS, on] - vf[K.F_LEN, on]).min()) if on.size else np.inf)
    return np.array(n), np.array(halted), np.array(tail)


def test_spillback_blocks_the_upstream_junction_and_clears():
    # Through traffic only, W -> E, no side streets: junction 2 shows NS green forever, so
    # the link 1 -> 2 fills and its queue reaches back into junction 1, which then has
    # green but cannot discharge. Then junction 2 turns green for the arterial.
    env = make(
        action_mode="raw",
        arterial_demand_vph=(2000.0, 0.0),
        side_demand_vph=(0.0,),
        arterial_turn_ratios=(0.0, 1.0, 0.0),
        warmup_s=0.0,
        horizon_s=900.0,
        ev_entry_time_s=(890.0, 890.0),  # the ambulance does not appear within the test
    )
    u = env.unwrapped
    env.reset(seed=0)
    core, g, jf = u.core, u.network.graph, u.core.jf
    n_em = len(u.emergency_lane_sites)
    link = g.approach_lanes[2 * 4 + ARM_W]  # junction 1 -> 2
    upstream = g.approach_lanes[1 * 4 + ARM_W]  # junction 0 -> 1
    through = link[1:]  # lane 0 is the exclusive left lane: empty with through traffic only
    jam = u.scenario.vehicle_length_m + u.params.s0
    capacity = g.length[through[0]] / jam
    wt1 = 1 * 12 + ARM_W * 3 + 1  # movement W-through of junction 1

    def action(phase_j2: int) -> np.ndarray:
        phases = [EW_THROUGH] * u.n_junctions
        phases[2] = phase_j2
        return np.array(phases + [0] * n_em)

    # Hold red for the arterial at junction 2 until the link is full back to its start.
    full_at = None
    for k in range(400):
        env.step(action(NS_THROUGH))
        check_core_invariants(core)
        n, halted, tail = _lane_occupancy(core, through)
        if np.all(halted >= capacity - 2) and np.all(tail < jam):
            full_at = k
            break
    assert full_at is not None, f"link 1->2 never filled: {n.tolist()} vehicles, capacity {capacity:.0f}/lane"
    assert jf[2, K.JF_CROSS] == 0, "a vehicle crossed junction 2 on red"

    # Junction 1 has green for the arterial but nobody can enter the full link (after the
    # last vehicles already in the box have left it).
    for _ in range(20):
        env.step(action(NS_THROUGH))
        check_core_invariants(core)
    cross1, spill1 = jf[1, K.JF_CROSS], jf[1, K.JF_SPILL_S]
    for _ in range(40):
        env.step(action(NS_THROUGH))
        check_core_invariants(core)
        assert core.mov_state[wt1] == SIG_GREEN
    assert jf[1, K.JF_CROSS] == cross1, "vehicles crossed junction 1 into the full link"
    assert jf[1, K.JF_SPILL_S] - spill1 == pytest.approx(40.0, abs=0.5), "spillback at junction 1 not counted"
    assert jf[1, K.JF_SPILL_EVENTS] >= 1
    n_up, halted_up, _ = _lane_occupancy(core, upstream[1:])
    heads = [
        int(np.argmax(np.where((core.vi[K.I_ALIVE] == 1) & (core.vi[K.I_LANE] == ln), core.vf[K.F_POS], -1.0)))
        for ln in upstream[1:]
    ]
    assert all(g.length[ln] - core.vf[K.F_POS, s] < 2.0 for ln, s in zip(upstream[1:], heads, strict=True))
    assert all(core.vf[K.F_SPEED, s] < 0.1 for s in heads), "vehicles at junction 1's green stop line should wait"
    assert halted_up.sum() >= 10, "the queue should reach back onto the link 0 -> 1"
    assert u.metrics()["junction_spillback_events"][1] >= 1

    # Green at junction 2: the link drains and junction 1 discharges again.
    halted_full = _lane_occupancy(core, through)[1].sum()
    cross1 = jf[1, K.JF_CROSS]
    spill_track = []
    for _ in range(120):
        env.step(action(EW_THROUGH))
        check_core_invariants(core)
        spill_track.append(jf[1, K.JF_SPILL_S])
    _, halted_after, _ = _lane_occupancy(core, through)
    assert halted_after.sum() < 0.1 * halted_full, f"link queue did not clear: {halted_after.tolist()}"
    assert jf[1, K.JF_CROSS] - cross1 >= 40, "junction 1 did not discharge after the spillback cleared"
    assert spill_track[-1] == spill_track[-40], "junction 1 still blocked 80 s after the release"
    assert jf[2, K.JF_CROSS] >= 40


# ----------------------------------------------------------------------------- coordination

FIXED_SLOTS_S = (20.0, 11.0, 40.0, 13.0)  # green + 5 s clearance per phase: NS T+R, NS L, EW T+R, EW L


def fixed_time(u, obs, k) -> np.ndarray:  # noqa: ARG001
    """Raw-mode fixed-time plan, same cycle and zero offset everywhere, lanes closed."""
    t = (k + u.scenario.warmup_s) % sum(FIXED_SLOTS_S)
    phase = int(np.searchsorted(np.cumsum(FIXED_SLOTS_S), t, side="right"))
    return np.array([phase] * u.n_junctions + [0] * len(u.emergency_lane_sites))


COORD_SEEDS = range(6)
THROUGH_ONLY = {"arterial_turn_ratios": (0.0, 1.0, 0.0), "side_turn_ratios": (0.0, 1.0, 0.0)}


def test_green_wave_beats_actuated_and_fixed_time_with_through_traffic():
    # Without turning traffic no vehicle has to change lanes to turn, so what is compared
    # is the signal coordination alone.
    actuated = response_times(THROUGH_ONLY, constant(NONE), COORD_SEEDS)
    wave = response_times(THROUGH_ONLY, constant(GREEN_WAVE), COORD_SEEDS)
    fixed = response_times({**THROUGH_ONLY, "action_mode": "raw"}, fixed_time, COORD_SEEDS)
    print(
        f"through traffic: green wave {np.mean(wave):.1f} s, actuated {np.mean(actuated):.1f} s, fixed {np.mean(fixed):.1f} s"
    )
    assert np.mean(wave) < np.mean(actuated) - 10.0, (wave, actuated)
    assert np.mean(wave) < np.mean(fixed) - 10.0, (wave, fixed)
    # with every junction ahead green the ambulance never stops
    env = make(**THROUGH_ONLY)
    for s in COORD_SEEDS[:3]:
        m = run_episode(env, s, constant(GREEN_WAVE))
        assert m["ev_completed"] and m["ev_stops"] == 0, m


def test_green_wave_beats_actuated_at_default_demand():
    actuated = response_times({}, constant(NONE), COORD_SEEDS)
    wave = response_times({}, constant(GREEN_WAVE), COORD_SEEDS)
    print(f"default demand: green wave {np.mean(wave):.1f} s, actuated {np.mean(actuated):.1f} s")
    assert np.mean(wave) < 0.85 * np.mean(actuated), (wave, actuated)


# ----------------------------------------------------------------------------- emergency lane

HIGH_DEMAND = {"arterial_demand_vph": (1600.0, 1600.0), "side_demand_vph": (400.0,)}
LANE_SEEDS = range(8)


def lane_then_green_wave(u, obs, k) -> int:  # noqa: ARG001
    """Open the emergency lane where the planned path still has it closed, else green wave."""
    d = u.decode(obs)
    closed_on_route = (d["ev_route"] > 0.5) & (d["emergency_lane"] < 0.5)
    closed_on_route[np.setdiff1d(np.arange(closed_on_route.size), u.emergency_lane_sites)] = False
    return OPEN_LANE if closed_on_route.any() else GREEN_WAVE


def test_emergency_lane_shortens_the_response_at_high_demand():
    env = make(**HIGH_DEMAND)
    closed = [run_episode(env, s, constant(NONE)) for s in LANE_SEEDS]
    opened = [run_episode(env, s, constant(OPEN_LANE)) for s in LANE_SEEDS]
    both = [run_episode(env, s, lane_then_green_wave) for s in LANE_SEEDS]
    t_closed = np.mean([m["ev_response_time_s"] for m in closed])
    t_open = np.mean([m["ev_response_time_s"] for m in opened])
    t_both = np.mean([m["ev_response_time_s"] for m in both])
    print(f"high demand: lane open {t_open:.1f} s, closed {t_closed:.1f} s, lane + green wave {t_both:.1f} s")
    assert t_open < t_closed - 15.0, (t_open, t_closed)
    assert sum(m["ev_completed"] for m in opened) >= sum(m["ev_completed"] for m in closed)
    assert t_both < t_open, (t_both, t_open)
    for m in opened + both:
        assert m["collisions"] == 0 and m["red_violations"] == 0


# ----------------------------------------------------------------------------- incident

MODERATE = {"arterial_demand_vph": (600.0, 600.0), "side_demand_vph": (150.0,)}


@pytest.mark.parametrize("seed", range(3))
def test_incident_destination_ends_the_trip_on_its_link(seed):
    near = run_episode(make(**MODERATE, ev_incident_segment=1), seed, constant(NONE))
    far = run_episode(make(**MODERATE), seed, constant(NONE))
    assert near["ev_completed"], near
    # the incident is on the link 1 -> 2: the ambulance crossed junctions 0 and 1 only
    assert near["ev_path"] == [0, 1]
    # approach lanes belong to the junction at their end: time lost on the incident's link
    # counts at junction 2, nothing at junction 3
    assert near["ev_junction_stops"][3] == 0 and near["ev_junction_time_lost_s"][3] == 0.0
    assert near["ev_free_flow_s"] < far["ev_free_flow_s"] - 20.0
    # the same traffic up to the incident: the far trip takes at least the rest of the way longer
    rest = far["ev_free_flow_s"] - near["ev_free_flow_s"]
    assert near["ev_response_time_s"] >= near["ev_free_flow_s"] - 0.5
    assert near["ev_response_time_s"] < far["ev_response_time_s"] - 0.5 * rest, (near, far)


# ----------------------------------------------------------------------------- metrics

PER_JUNCTION = ("junction_delay_s", "junction_mean_queue_veh", "junction_spillback_events", "junction_spillback_s")
PER_JUNCTION_EV = ("ev_junction_stops", "ev_junction_time_lost_s")


def check_metrics(m: dict, n_junctions: int) -> None:
    for key in PER_JUNCTION + PER_JUNCTION_EV:
        assert isinstance(m[key], list) and len(m[key]) == n_junctions, key
        assert all(x >= 0 for x in m[key]), key
    assert m["spillback_events"] == sum(m["junction_spillback_events"])
    assert sum(m["ev_junction_stops"]) <= m["ev_stops"]
    assert sum(m["ev_junction_time_lost_s"]) <= m["ev_response_time_s"] + 1e-6
    path = m["ev_path"]
    assert all(isinstance(j, int) for j in path)
    assert path == list(range(len(path))), f"ev_path {path} is not the arterial's junctions in order"
    if m["ev_completed"]:
        assert path == list(range(n_junctions))
        assert m["ev_response_time_s"] >= m["ev_free_flow_s"] - 0.5
    assert m["fuel_l"] > 0.0 and m["co2_kg"] > 0.0
    lo, hi = CO2_KG_PER_L_PETROL
    assert lo <= m["co2_kg"] / m["fuel_l"] <= hi
    assert m["collisions"] == 0
    assert m["red_violations"] == 0
    assert m["throughput_vph"] > 0 and m["vehicles_served"] > 0
    assert m["mean_delay_s"] >= 0 and m["los"] in "ABCDEF"


def test_metrics_present_and_sane_on_the_last_step():
    env = make(horizon_s=200.0, ev_entry_time_s=(10.0, 30.0))
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    for k in range(200):
        _, _, _, truncated, info = env.step(int(rng.integers(env.action_space.n)))
        assert ("metrics" in info) == (k == 199)
    assert truncated
    check_metrics(info["metrics"], env.unwrapped.n_junctions)
    # fuel per vehicle-kilometre is of the order of a passenger car's (5-30 l/100 km in town)
    core = env.unwrapped.core
    assert info["metrics"]["fuel_l"] < 0.5 * info["metrics"]["vehicles_served"]
    assert core.sf[K.SF_FUEL] > 0


def test_metrics_of_a_completed_trip():
    env = make(arterial_demand_vph=(400.0, 400.0), side_demand_vph=(100.0,))
    m = run_episode(env, 1, constant(GREEN_WAVE))
    assert m["ev_completed"]
    check_metrics(m, env.unwrapped.n_junctions)
    assert m["ev_path"] == [0, 1, 2, 3]
