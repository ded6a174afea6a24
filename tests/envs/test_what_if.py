"""What-if options: each switch changes the traffic the way traffic engineering says."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import evcorridor  # noqa: F401
from evcorridor.sim import kernel as K

ENV = "EVCorridor/Corridor-v2"
BASE = {"junctions": 3, "horizon_s": 180, "warmup_s": 60, "ev_entry_time_s": (10.0, 20.0)}
SEEDS = range(4)


def _episodes(config: dict, action: int = 0, inspect=None, seeds=SEEDS) -> list[dict]:
    out = []
    for seed in seeds:
        env = gym.make(ENV, config={**BASE, **config})
        env.reset(seed=seed)
        info: dict = {}
        while "metrics" not in info:
            *_, info = env.step(action)
            if inspect is not None:
                inspect(env.unwrapped)
        m = info["metrics"]
        assert m["collisions"] == 0 and m["red_violations"] == 0
        out.append(m)
    return out


def _mean(episodes: list[dict], key: str) -> float:
    return float(np.mean([e[key] for e in episodes]))


def test_reserved_lane_keeps_ordinary_traffic_out_and_speeds_the_ambulance() -> None:
    def no_car_in_lane0(env) -> None:
        core, g = env.core, env.network.graph
        lane0 = g.approach_lanes[env.arterial_approaches(), 0]
        cars = (core.vi[K.I_ALIVE] == 1) & (core.vi[K.I_CLASS] == K.CLASS_CAR)
        assert not np.isin(core.vi[K.I_LANE, cars], lane0).any()

    reserved = _episodes({"reserved_lane": True, "arterial_demand_vph": (1400.0, 1400.0)}, inspect=no_car_in_lane0)
    normal = _episodes({"arterial_demand_vph": (1400.0, 1400.0)})
    assert _mean(reserved, "ev_response_time_s") < _mean(normal, "ev_response_time_s")
    # one lane less for everybody else
    assert _mean(reserved, "mean_delay_s") > _mean(normal, "mean_delay_s")


def test_parked_cars_near_junctions_cost_capacity_and_removing_them_restores_it() -> None:
    # Curb parking from the 25 m no-parking zone back to 150 m before each arterial stop
    # line takes queue storage and forces merges; at high demand that costs delay.
    busy = {"arterial_demand_vph": (1500.0, 1500.0)}
    parked = _episodes({**busy, "parking_zone_m": 150.0}, seeds=range(6))
    clear = _episodes({**busy, "parking_zone_m": 0.0}, seeds=range(6))
    env = gym.make(ENV, config={**BASE, "parking_zone_m": 150.0}).unwrapped
    env.reset(seed=0)
    assert (env.core.vi[K.I_CLASS] == K.CLASS_PARKED).sum() > 0
    assert _mean(parked, "mean_delay_s") > _mean(clear, "mean_delay_s")
    assert _mean(parked, "throughput_vph") < _mean(clear, "throughput_vph")


def test_pedestrian_phases_delay_turning_traffic() -> None:
    with_peds = _episodes({"pedestrian_phases": True})
    without = _episodes({"pedestrian_phases": False})
    env = gym.make(ENV, config={**BASE, "pedestrian_phases": True}).unwrapped
    env.reset(seed=0)
    assert env.core.sf[K.SF_PED_BLOCK] > 0 and env.min_green_s > BASE.get("min_green_s", 5.0)
    assert _mean(with_peds, "mean_delay_s") > _mean(without, "mean_delay_s")


def test_an_exclusive_pedestrian_interval_holds_every_movement_and_costs_more_delay() -> None:
    config = {**BASE, "pedestrian_phases": True, "pedestrian_interval": "exclusive"}
    env = gym.make(ENV, config=config).unwrapped
    env.reset(seed=0)
    core, g = env.core, env.network.graph
    walk_s = float(core.sf[K.SF_PED_BLOCK])
    assert core.sf[K.SF_PED_EXCLUSIVE] == 1.0 and env.min_green_s >= walk_s + env.scenario.min_green_s
    held = served = 0
    for _ in range(120):
        env.step(0)
        green, t_state = core.signal_states() == K.GS_GREEN, core.time_in_state_s()
        for j in np.flatnonzero(green):
            if not g.phase_walk[j, core.current_phase(j)]:
                continue  # (a protected left turn: no crossing runs with it)
            states = core.mov_state[g.movement_start[j] : g.movement_start[j + 1]]
            if t_state[j] < walk_s - 0.5:
                held += 1
                assert (states == K.SIG_RED).all(), (j, states)  # pedestrians cross: every movement waits
            elif t_state[j] > walk_s + 0.5:
                served += 1
                assert (states == K.SIG_GREEN).any()
    assert held and served
    exclusive = _episodes(config)
    concurrent = _episodes({**config, "pedestrian_interval": "concurrent"})
    assert _mean(exclusive, "mean_delay_s") > _mean(concurrent, "mean_delay_s")


@pytest.mark.parametrize(("env_id", "base"), [(ENV, BASE), ("EVCorridor/Intersection-v2", {"warmup_s": 60})])
def test_am_peak_profile_ramps_demand_up_and_down_within_the_episode(env_id: str, base: dict) -> None:
    env = gym.make(env_id, config={**base, "demand_profile": "am_peak", "horizon_s": 600}).unwrapped
    env.reset(seed=1)
    t = env.core.arrivals.time
    t = t[np.isfinite(t)] - env.scenario.warmup_s
    thirds = np.histogram(t, bins=[0, 200, 400, 600])[0]
    assert thirds[1] > 1.2 * thirds[0] and thirds[1] > 1.2 * thirds[2]
    flat = gym.make(env_id, config={**base, "horizon_s": 600}).unwrapped
    flat.reset(seed=1)
    tf = flat.core.arrivals.time
    tf = tf[np.isfinite(tf)] - flat.scenario.warmup_s
    f_thirds = np.histogram(tf, bins=[0, 200, 400, 600])[0]
    assert abs(f_thirds[1] - f_thirds[0]) < 0.2 * f_thirds[0]


@pytest.mark.parametrize("weather", ["rain", "snow"])
def test_weather_slows_everybody(weather: str) -> None:
    # lower desired speeds: more delay against the clear-weather free-flow time, which
    # stays the reference; longer headways: at demand near capacity fewer vehicles get
    # through (the saturation-flow drop itself is measured against the published shares
    # in tests/sim/test_traffic_sanity.py)
    busy = {"arterial_demand_vph": (1800.0, 1800.0), "side_demand_vph": (400.0,)}
    bad = _episodes({**busy, "weather": weather})
    clear = _episodes({**busy, "weather": "clear"})
    assert _mean(bad, "ev_free_flow_s") == pytest.approx(_mean(clear, "ev_free_flow_s"), rel=0.02)
    assert _mean(bad, "mean_delay_s") > _mean(clear, "mean_delay_s")
    assert _mean(bad, "throughput_vph") < _mean(clear, "throughput_vph")
