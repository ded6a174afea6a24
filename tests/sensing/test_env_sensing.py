"""Sensing inside the envs: measured detection rates, and no ground truth in observations.

The ambulance detectors count *approach events* (one stay of the ambulance on one
approach within range): recall = detected true events / true events, precision =
detected true events / (detected true events + false alarms). A short two-junction
corridor gives two events per episode (approaches 3 and 7, the W arms of junctions 0
and 1), the intersection one (the ambulance's approach), so many short episodes measure
the configured rates.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import evcorridor  # noqa: F401  (registers the env ids)
from evcorridor.scenario.config import IntersectionConfig
from evcorridor.sensing import sensing_configs
from evcorridor.sensing.presets import SENSING_PRESETS
from evcorridor.sim import kernel as K

GREEN_WAVE = 3
DEFAULT_EV = SENSING_PRESETS["default"][1]


def _serve_the_ambulance(u, obs: np.ndarray) -> int:
    """Intersection: green for the ambulance's approach (dispatch data): NS (0) or EW (2) through."""
    return 2 if u.decode(obs).ev_approach in (1, 3) else 0


@dataclass(frozen=True)
class Setup:
    """An env for the sensing tests: how to make it and drive the ambulance through."""

    env_id: str
    rates: dict[str, Any]  # short episodes with one ambulance trip each
    events: int  # true approach events per episode
    far: dict[str, Any]  # the ambulance enters 800 m before its first stop line
    far_seed: int  # a seed on which the default sensors detect it there (recall 0.98)
    policy: Callable[[Any, np.ndarray], int]


SETUPS = {
    "corridor": Setup(
        "EVCorridor/Corridor-v2",
        {"junctions": 2, "arterial_demand_vph": (300.0, 300.0), "side_demand_vph": (100.0,)},
        2,
        {"arterial_entry_length_m": 800.0},
        3,
        lambda u, obs: GREEN_WAVE,  # noqa: ARG005
    ),
    "intersection": Setup(
        "EVCorridor/Intersection-v2",
        {"demand_vph": (300.0,) * 4},
        1,
        {"approach_length_m": 800.0},
        4,
        _serve_the_ambulance,
    ),
}


def _run(env, seed: int, policy) -> dict:
    obs, _ = env.reset(seed=seed)
    while True:
        obs, _, _, truncated, info = env.step(policy(env.unwrapped, obs))
        if truncated:
            return info


@pytest.mark.parametrize(
    ("kind", "override", "episodes"),
    [
        ("corridor", None, 400),
        ("corridor", (0.8, 0.6), 200),
        pytest.param("intersection", None, 600, marks=pytest.mark.slow),  # 8 s: the config case covers the path
        pytest.param("intersection", (0.8, 0.6), 300, marks=pytest.mark.slow),  # 9 s; the corridor cases stay
    ],
    ids=["corridor-preset-0.98-0.98", "corridor-config-0.8-0.6", "intersection-preset", "intersection-config"],
)
def test_detection_precision_and_recall_match_the_configuration(kind, override, episodes):
    # Long enough after the last true report (at most ~60 s in) for every false alarm
    # it schedules (delay <= 30 s) to have started: pending ones are dropped at the end.
    setup = SETUPS[kind]
    extra = {} if override is None else {"ev_detection_precision": override[0], "ev_detection_recall": override[1]}
    config = {**extra, **setup.rates, "sensing": "default", "warmup_s": 10.0, "horizon_s": 120.0}
    env = gym.make(setup.env_id, config={**config, "ev_entry_time_s": (0.0, 5.0)})
    u = env.unwrapped
    true = detected = false = 0
    recalls = []
    for seed in range(episodes):
        info = _run(env, seed, setup.policy)
        m, counts = info["metrics"], u.ev_detection_counts
        assert m["ev_completed"]
        assert counts.true_events == setup.events, "one event per approach of the path"
        assert m["ev_detection_recall"] == counts.recall
        assert m["ev_detection_precision"] == counts.precision or (
            math.isnan(m["ev_detection_precision"]) and math.isnan(counts.precision)
        )
        true += counts.true_events
        detected += counts.detected_true_events
        false += counts.false_events
        recalls.append(m["ev_detection_recall"])
    recall = detected / true
    precision = detected / (detected + false)
    p, r = (DEFAULT_EV.precision, DEFAULT_EV.recall) if override is None else override
    tol_r = 4.0 * math.sqrt(r * (1 - r) / true)
    tol_p = 4.0 * math.sqrt(p * (1 - p) / (detected + false))
    print(f"{kind}: recall {recall:.4f} (of {true} events), precision {precision:.4f} ({false} false alarms)")
    assert recall == pytest.approx(r, abs=tol_r)
    assert precision == pytest.approx(p, abs=tol_p)
    assert false > 0, "no false alarm at all: precision < 1 is not modelled"
    # the same number of events in every episode: the mean of the per-episode recall is the pooled one
    assert np.mean(recalls) == pytest.approx(recall)


def _true_lane_count(u, width: int) -> np.ndarray:
    """Return the observation's lane_count block as ground truth would fill it (approach lanes first)."""
    return np.minimum(u.row_truth().count[:width] / u.detector_rows.capacity[:width], 1.0).astype(np.float32)


@pytest.mark.parametrize("kind", SETUPS)
@pytest.mark.parametrize("sensing", ["default", "perfect"])
def test_observation_shows_sensor_readings_not_ground_truth(kind, sensing):
    # The ambulance enters 800 m before its first stop line, beyond the default 300 m range.
    setup = SETUPS[kind]
    config = {**setup.far, "sensing": sensing, "ev_entry_time_s": (5.0, 10.0), "horizon_s": 120.0}
    env = gym.make(setup.env_id, config=config)
    u = env.unwrapped
    obs, info = env.reset(seed=setup.far_seed)
    assert info["truth"] == {"ev_approach": -1, "ev_distance_m": 0.0}
    ev_range = u.ev_distance_scale_m  # the observation's distance scale
    ev_cfg = u.sensor_configs[1]
    assert ev_range == (800.0 if sensing == "perfect" else ev_cfg.range_m)  # the longest approach, or the range
    lane_diff, far_steps, seen, errors = [], 0, False, []
    for _ in range(120):
        obs, _, _, truncated, info = env.step(setup.policy(u, obs))
        b = u.layout.blocks(obs)
        truth = _true_lane_count(u, b["lane_count"].size)
        lane_diff.append(np.mean(np.abs(b["lane_count"] - truth) > 1e-6))
        site, dist = info["truth"]["ev_approach"], info["truth"]["ev_distance_m"]
        if not seen and (site < 0 or dist > ev_cfg.range_m):
            # not yet in range anywhere: nothing reported, no false alarm yet either
            assert not b["ev_detected"].any() and not b["ev_distance"].any()
            far_steps += site >= 0
        if sensing == "perfect" and site >= 0:
            assert b["ev_detected"][site] > 0.5, "perfect sensing misses the ambulance"
        if site >= 0 and b["ev_detected"][site] > 0.5:
            seen = True
            exact = np.float32(min(dist / ev_range, 1.0))
            if sensing == "default":
                assert b["ev_distance"][site] != exact, "reported distance equals the true one"
            errors.append(float(b["ev_distance"][site] - exact) * ev_range)
        if truncated:
            break
    assert seen and len(errors) >= 10
    if sensing == "perfect":
        assert far_steps == 0  # its range covers everything
        assert max(lane_diff) == 0.0, "perfect sensing should show the true counts"
        np.testing.assert_allclose(errors, 0.0, atol=1e-3)
    else:
        assert far_steps >= 10, "the ambulance should spend a while beyond detection range"
        # noise on every lane (count + N(0, 0.5), clipped at 0): most rows differ on every step
        assert min(lane_diff) > 0.3, f"only {min(lane_diff):.0%} of the lane counts differ from the truth"
        noise = SENSING_PRESETS["default"][1].distance_noise_std_m
        mae = np.mean(np.abs(errors))
        assert 0.3 * noise < mae < 2.0 * noise, f"distance error {mae:.1f} m for a {noise} m noise"


@pytest.mark.parametrize("kind", SETUPS)
def test_lane_count_noise_has_the_configured_size(kind):
    setup = SETUPS[kind]
    env = gym.make(setup.env_id, config={"sensing": "default", "horizon_s": 60.0, "ev_entry_time_s": (0.0, 30.0)})
    u = env.unwrapped
    env.reset(seed=0)
    err = []
    for _ in range(60):
        obs, *_ = env.step(0)
        reported = u.decode(obs).lane_count.reshape(-1)  # the detectors' float readings [veh]
        true, cap = u.row_truth().count[: reported.size], u.detector_rows.capacity[: reported.size]
        ok = (true >= 3) & (true < 0.9 * cap)  # no clipping at 0 or at the lane capacity
        err.append(reported[ok] - true[ok])
    err = np.concatenate(err)
    sd = SENSING_PRESETS["default"][0].count_noise_std_veh
    assert err.size > 200
    assert abs(err.mean()) < 0.15
    # N(0, sd), plus a few repeated readings (1% dropout)
    assert 0.8 * sd < err.std() < 1.3 * sd, f"count error sd {err.std():.3f} for a noise sd {sd}"
    assert u.core.si[K.SI_COLLISIONS] == 0


def test_sensing_configs_apply_the_overrides_to_the_preset(default_ids: tuple[str, ...]):
    det, ev = sensing_configs(IntersectionConfig(sensing="camera"))
    assert (det, ev) == SENSING_PRESETS["camera"]
    cfg = IntersectionConfig(
        sensing="camera",
        detector_noise_std_veh=2.0,
        ev_detection_precision=0.5,
        ev_detection_recall=0.7,
        ev_detection_range_m=80.0,
        ev_detection_latency_s=3.0,
    )
    det, ev = sensing_configs(cfg)
    preset_det, preset_ev = SENSING_PRESETS["camera"]
    assert (det.count_noise_std_veh, det.queue_noise_std_veh) == (2.0, 2.0)
    assert (det.occupancy_noise_std, det.dropout_prob) == (preset_det.occupancy_noise_std, preset_det.dropout_prob)
    assert (ev.precision, ev.recall, ev.range_m, ev.latency_s) == (0.5, 0.7, 80.0, 3.0)
    assert ev.distance_noise_std_m == preset_ev.distance_noise_std_m
    # every env builds its detectors from these configs
    for env_id in default_ids:
        u = gym.make(env_id, config=cfg.to_dict() if env_id.endswith("Intersection-v2") else {"sensing": "v2i"})
        u = u.unwrapped
        assert u.sensor_configs == sensing_configs(u.scenario)
