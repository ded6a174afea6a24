"""``decode(obs)`` gives every field in physical units; under perfect sensing it is the ground truth.

The truth is read from the core and the env's truth buffers (``_truth``: per detector
row count, halted count, occupied length; ``_ev_truth``: the ambulance's approach and
distance to its stop line), which is what the sensors measure. Counts and times are
compared below their saturation (lane capacity, ``TIME_SCALE_S``); float32 observations
leave a relative error of about 1e-7.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import evcorridor  # noqa: F401  (registers the env ids)
from evcorridor.envs.network_observation import SIGNAL_STATES, TIME_SCALE_S, NetworkObservation
from evcorridor.sim import kernel as K

EPISODE = {"sensing": "perfect", "horizon_s": 120.0, "warmup_s": 60.0, "ev_entry_time_s": (0.0, 10.0)}
NETWORKS = {
    "EVCorridor/Corridor-v0": {"arterial_entry_length_m": 600.0},  # beyond the default 300 m detection range
    "EVCorridor/Grid-v0": {"rows": 2, "cols": 3, "entry_length_m": 600.0},
}


def _close(decoded: np.ndarray, truth: np.ndarray, saturation: np.ndarray | float) -> None:
    """Assert decoded == truth, or == ``saturation`` where the truth reaches it."""
    expected = np.minimum(truth, saturation)
    np.testing.assert_allclose(decoded, expected, rtol=1e-6, atol=1e-4)


def _check_ambulance(ev_detected: np.ndarray, ev_distance_m: np.ndarray, truth: dict) -> bool:
    """Assert the detections are the ambulance's true approach and distance; return whether it was on one."""
    site = truth["ev_approach"]
    expected = np.zeros_like(ev_detected)
    if site >= 0:
        expected[site] = True
    np.testing.assert_array_equal(ev_detected, expected)
    distance = np.zeros_like(ev_distance_m)
    if site >= 0:
        distance[site] = truth["ev_distance_m"]
    np.testing.assert_allclose(ev_distance_m, distance, rtol=1e-6, atol=1e-3)
    return site >= 0


@pytest.mark.parametrize("env_id", NETWORKS)
def test_network_decode_is_the_ground_truth_under_perfect_sensing(env_id: str) -> None:
    env = gym.make(env_id, config={**EPISODE, **NETWORKS[env_id]})
    u = env.unwrapped
    core, n = u.core, u.network.n
    obs, info = env.reset(seed=2)
    cap = u._row_cap.reshape(-1, n)
    on_approach = 0
    for k in range(120):
        d = u.decode(obs)
        assert isinstance(d, NetworkObservation)
        count, queue, occ_m, _zone = (a.reshape(-1, n) for a in u._truth)
        _close(d.lane_count, count, cap)
        _close(d.lane_queue, queue, cap)
        np.testing.assert_allclose(d.lane_occupancy, np.minimum(occ_m / u._row_len.reshape(-1, n), 1.0), atol=1e-6)
        np.testing.assert_array_equal(d.phase, core.sig_i[:, K.G_PHASE])
        assert d.signal_state == tuple(SIGNAL_STATES[s] for s in core.sig_i[:, K.G_STATE])
        _close(d.time_in_state_s, core.sig_f[:, 0], TIME_SCALE_S)
        np.testing.assert_array_equal(d.emergency_lane, u._em_open)
        on_approach += _check_ambulance(d.ev_detected, d.ev_distance_m, info["truth"])
        assert d.ev_dispatched == (core.si[K.SI_EV_STATE] in (K.EV_WAITING, K.EV_IN_NETWORK))
        np.testing.assert_array_equal(d.ev_route, u._on_route > 0.5)
        assert d["ev_detected"] is d.ev_detected  # fields also by name, as the earlier dict
        obs, _, _, truncated, info = env.step(3 if k % 20 < 10 else 4)  # green wave, then open the lane
        if truncated:
            break
    assert on_approach >= 20, "the ambulance was on an approach too briefly to check the detections"
    assert 300.0 < u._ev_scale_m == 600.0  # the longest approach: exact beyond the default range


def test_decode_refuses_an_observation_of_the_wrong_size() -> None:
    for env_id in NETWORKS:
        u = gym.make(env_id).unwrapped
        with pytest.raises(ValueError, match=f"the layout expects {u.observation_space.shape[0]}"):
            u.decode(np.zeros(u.observation_space.shape[0] + 1, dtype=np.float32))
