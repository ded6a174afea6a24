"""Max-pressure: the phase of largest pressure, from constructed observations and in episodes."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from constructed import intersection_observation

import evcorridor  # noqa: F401  (registers the ids)
from evcorridor.controllers import registry
from evcorridor.controllers.max_pressure import MaxPressureController


def _intersection():
    env = gym.make("EVCorridor/Intersection-v2", config={"sensing": "perfect"})
    env.reset(seed=0)
    return env, env.unwrapped


def _constructed(u, queued_lanes: np.ndarray, phase: int, t_state_s: float) -> np.ndarray:
    """An observation with 10 vehicles on the given approach lanes, nothing elsewhere, phase green."""
    counts = np.zeros((4, u.layout.n))
    counts.reshape(-1)[queued_lanes] = 10.0
    return intersection_observation(u, counts=counts, phase=phase, t_state_s=t_state_s)


def test_it_switches_to_the_phase_whose_lanes_are_loaded_once_min_green_is_over() -> None:
    env, u = _intersection()
    mp = MaxPressureController.for_env(env)
    # load exactly the lanes phase 1's movements leave from
    loaded = np.flatnonzero(mp.w_in[0, 1])
    obs = _constructed(u, loaded, phase=0, t_state_s=30.0)
    p = mp.pressures(obs)[0]
    assert int(np.argmax(p)) == 1 and p[1] == pytest.approx(10.0 * loaded.size)
    action, (target,) = mp.predict(obs)
    assert action == 1 and target[0, 0] == 1
    # before the minimum green it keeps the phase shown
    mp.reset()
    early = _constructed(u, loaded, phase=0, t_state_s=mp.min_green_s - 1.0)
    assert mp.predict(early)[0] == 0


def test_an_empty_junction_keeps_its_phase() -> None:
    env, u = _intersection()
    mp = MaxPressureController.for_env(env)
    obs = _constructed(u, np.array([], dtype=np.int64), phase=2, t_state_s=59.0)
    assert mp.predict(obs)[0] == 2  # all pressures 0: a tie keeps the phase


def test_downstream_vehicles_lower_the_pressure() -> None:
    env, u = _intersection()
    mp = MaxPressureController.for_env(env)
    loaded = np.flatnonzero(mp.w_in[0, 1])
    obs = _constructed(u, loaded, phase=0, t_state_s=30.0)
    b = u.layout.blocks(obs)
    fed = np.flatnonzero(mp.w_out[0, 1])
    exits = np.zeros(b["exit_count"].shape)
    exits[fed] = 1.0  # the lanes phase 1 feeds are full
    b["exit_count"][:] = exits
    full = (u.layout.exit_capacity.reshape(-1)[fed]).sum()
    assert mp.pressures(obs)[0, 1] == pytest.approx(10.0 * loaded.size - full, rel=1e-5)


@pytest.mark.parametrize(
    ("env_id", "config"),
    [
        ("EVCorridor/Intersection-v2", {}),
        ("EVCorridor/Corridor-v2", {"action_mode": "raw"}),
        ("EVCorridor/Grid-v2", {"action_mode": "raw"}),
    ],
)
def test_it_runs_whole_episodes_from_the_registry(env_id: str, config: dict) -> None:
    env = gym.make(env_id, config={**config, "horizon_s": 120.0, "ev_entry_time_s": (10.0, 20.0)})
    obs, _ = env.reset(seed=3)
    mp = registry.get("max-pressure").make(env)
    info: dict = {}
    while "metrics" not in info:
        action, _ = mp.predict(obs)
        assert env.action_space.contains(action)
        obs, _, _, _, info = env.step(action)
    assert info["metrics"]["vehicles_served"] > 0


def test_it_refuses_the_operator_action_mode() -> None:
    env = gym.make("EVCorridor/Corridor-v2")
    env.reset(seed=0)
    with pytest.raises(registry.ControllerSupportError, match="action_mode='raw'"):
        registry.get("max-pressure").make(env)


HIGH_DEMAND = [
    ("EVCorridor/Intersection-v2", {"demand_vph": (1350.0, 900.0, 1350.0, 900.0)}),  # 1.5x the default
    pytest.param(
        "EVCorridor/Arterial-v2",
        {"action_mode": "raw", "arterial_demand_vph": (1500.0, 1500.0), "side_demand_vph": (375.0,)},
        marks=pytest.mark.slow,
    ),
]


@pytest.mark.parametrize(("env_id", "config"), HIGH_DEMAND)
def test_it_beats_fixed_time_on_mean_delay_at_high_demand(env_id: str, config: dict) -> None:
    # not on Corridor-v2 and Grid-v2, where the coordinated fixed-time plan wins (docs/controllers.md)
    from evcorridor.evaluation.runner import evaluate
    from evcorridor.evaluation.statistics import summarize

    seeds = list(range(10))
    delay = {
        name: np.array([m["mean_delay_s"] for m in evaluate(env_id, registry.get(name).make, seeds, config=config)])
        for name in ("fixed-time", "max-pressure")
    }
    paired = summarize(delay["max-pressure"] - delay["fixed-time"])
    # measured 2026-12-15: Intersection-v2, seeds 0-9, -7.9 s (fixed-time 60.1 s); Arterial-v2, seeds
    # 0-19, -16.1 s [-17.7, -14.4]; the whole 95% CI below 0
    assert paired.high < 0.0, paired
