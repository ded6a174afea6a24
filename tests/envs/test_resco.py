"""RESCO's scenarios as envs: their files' network, programs and vehicles; the ambulance's trip; config errors."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import evcorridor
from evcorridor.envs.registration import env_class
from evcorridor.envs.resco import imported_scenario
from evcorridor.network.resco import RESCO
from evcorridor.scenario.config import ConfigError
from evcorridor.sim import kernel as K

SHORT = {"warmup_s": 30, "horizon_s": 60}
pytest.importorskip("sumolib")


def _name(env_id: str) -> str:
    return env_id.split("RESCO-")[1].rsplit("-v", 1)[0]


@pytest.mark.parametrize("env_id", evcorridor.RESCO_IDS)
def test_defaults_are_the_files(env_id: str) -> None:
    name = _name(env_id)
    imported = imported_scenario(name)
    cfg = env_class(env_id).config_class()
    # the speed limit the config states is the network file's (the fastest of its roads)
    assert cfg.speed_limit_mps == pytest.approx(imported.net.spec.speed_limit_mps, abs=0.005)
    assert cfg.warmup_s + cfg.horizon_s == RESCO[name].end_s - RESCO[name].begin_s  # RESCO's hour
    env = gym.make(env_id, config=SHORT).unwrapped
    assert env.n_junctions == len(imported.net.junction_ids)
    # each light's phases are its program's green phases; a junction without a light has one "phase": go, giving way
    assert env.junction_phases.tolist() == [len(g) or 1 for g in imported.net.green_s]
    assert [bool(g) for g in imported.net.green_s] == [not u for u in env.network.graph.junction_give_way]
    assert env.import_notes == imported.notes and any("U-turn" in n or "speed" in n for n in env.import_notes)


@pytest.mark.parametrize("env_id", evcorridor.RESCO_IDS)
def test_an_episode_loads_the_route_files_vehicles_of_its_window(env_id: str) -> None:
    name = _name(env_id)
    demand, begin = imported_scenario(name).demand, RESCO[name].begin_s
    for offset, scale in ((0.0, 1.0), (600.0, 1.0), (300.0, 2.0)):
        env = gym.make(env_id, config={**SHORT, "window_offset_s": offset, "demand_scale": scale}).unwrapped
        env.reset(seed=0)
        arrivals = env.core.bound_arrays
        start, end = begin + offset * scale, begin + (offset + 90.0) * scale
        expected = int(((demand.depart_s >= start) & (demand.depart_s < end)).sum())
        assert int(arrivals["arr_n"].sum()) == expected > 0
        # played ``scale`` times faster: every departure within the episode's 90 s
        assert arrivals["arr_t"][np.isfinite(arrivals["arr_t"])].max() < 90.0
    # the seed draws the drivers' desired speeds, not the vehicles
    a, b = (gym.make(env_id, config=SHORT).unwrapped for _ in range(2))
    a.reset(seed=1)
    b.reset(seed=2)
    arr_a, arr_b = a.core.bound_arrays, b.core.bound_arrays
    np.testing.assert_array_equal(arr_a["arr_t"], arr_b["arr_t"])
    assert not np.array_equal(arr_a["arr_v0f"], arr_b["arr_v0f"])


@pytest.mark.parametrize("env_id", evcorridor.RESCO_IDS)
def test_turn_shares_are_the_routes(env_id: str) -> None:
    env = gym.make(env_id, config=SHORT).unwrapped
    flows = env.expected_flows_vph()
    g = env.network.graph
    assert np.all(flows[g.approach_movement < 0] == 0.0)  # no flow on a turn an approach lacks
    # what enters by each boundary entry per hour is what the window's vehicles there make (an entry on a road
    # between junctions also carries what comes from the junction before)
    boundary = ~np.isin(g.entry_approach, g.next_approach)
    entering = flows[g.entry_approach].sum(axis=1)
    demand = imported_scenario(_name(env_id)).demand
    name = _name(env_id)
    start = RESCO[name].begin_s
    keep = (demand.depart_s >= start) & (demand.depart_s < start + 90.0)
    per_entry = np.bincount(demand.entry[keep], minlength=len(g.entry_approach)) * 3600.0 / 90.0
    np.testing.assert_allclose(entering[boundary], per_entry[boundary])
    assert np.all(entering[~boundary] >= per_entry[~boundary] - 1e-9)


@pytest.mark.parametrize("env_id", evcorridor.RESCO_IDS)
def test_the_ambulance_drives_from_its_edge_to_its_edge(env_id: str) -> None:
    env = gym.make(env_id, config={**SHORT, "horizon_s": 600, "ev_entry_time_s": (0.0, 5.0)}).unwrapped
    net, g = imported_scenario(_name(env_id)).net, env.network.graph
    env.reset(seed=0)
    cfg = env.scenario
    first_approach, _ = env.ev_plan[0]
    j, arm = int(g.approach_junction[first_approach]), int(g.approach_arm[first_approach])
    assert cfg.ev_from_edge in net.arm_edges[(j, arm)].incoming
    exit_j, exit_arm = next((jj, a) for (jj, a) in net.arm_edges if g.exit_at(jj, a) == env.ev_destination_exit)
    assert cfg.ev_to_edge in net.arm_edges[(exit_j, exit_arm)].outgoing
    # its emergency-lane sites: the approaches of its route with room for a lane of their own
    assert set(env.emergency_lane_sites.tolist()) == {a for a in env.ev_route_ahead() if g.approach_n[a] >= 2}
    done = False
    while not done:
        *_, truncated, info = env.step(2)  # preempt its next junction
        done = truncated or env.core.si[K.SI_EV_STATE] == K.EV_DONE
    assert env.core.si[K.SI_EV_STATE] == K.EV_DONE
    assert env.metrics()["ev_response_time_s"] > 0


def test_config_errors_name_what_is_wrong() -> None:
    grid = "EVCorridor/RESCO-grid4x4-v0"
    with pytest.raises(ConfigError, match=r"'phases', 'spacing_m'.*do not apply to a RESCO scenario"):
        gym.make(grid, config={"spacing_m": (200.0,), "phases": (("NT",),)})
    with pytest.raises(ConfigError, match=r"'window_offset_s' \+ 'warmup_s' \+ 'horizon_s' = 3700.*1800 s"):
        gym.make(grid, config={"window_offset_s": 100.0, "demand_scale": 2.0, "warmup_s": 120, "horizon_s": 3480})
    with pytest.raises(
        ConfigError, match=r"edge 'top0A3' cannot be a destination: it leads into the network.*D3right3"
    ):
        gym.make(grid, config={**SHORT, "ev_to_edge": "top0A3"})
    with pytest.raises(ConfigError, match=r"edge 'A0A1' cannot be an origin: it lies on a road between two junctions"):
        gym.make(grid, config={**SHORT, "ev_from_edge": "A0A1"})
    with pytest.raises(ConfigError, match=r"edge 'nowhere' cannot be an origin: it is not on the imported network"):
        gym.make(grid, config={**SHORT, "ev_from_edge": "nowhere"})
    with pytest.raises(ConfigError, match="did you mean 'demand_scale'"):
        gym.make(grid, config={"demand_scal": 2.0})


def test_unknown_parallel_scenario_is_named() -> None:
    from evcorridor.envs.multi_agent import RescoParallelEnv

    with pytest.raises(ValueError, match="unknown RESCO scenario 'cologne2'; the ones that import: cologne1"):
        RescoParallelEnv("cologne2")


@pytest.mark.slow  # about 40 s
def test_the_ambulance_does_not_wait_for_a_driver_held_for_it() -> None:
    # ingolstadt21's soak, seeds 104 and 114: the ambulance, turning left from a lane only it may turn from, gave way to an
    # oncoming driver first at its line, who held for the ambulance's claim on its path; both waited (the checker:
    # stranded 5-7 s with its way through the empty junction clear). A driver held for the claim is no priority now
    from evcorridor.safety.soak import SoakResult, soak_episode

    result = SoakResult("EVCorridor/RESCO-ingolstadt21-v0")
    soak_episode("EVCorridor/RESCO-ingolstadt21-v0", 104, 104, 600.0, result)
    assert not result.exceptions and result.report.findings == 0, result.report.summary()
