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
from evcorridor.envs.observation import IntersectionObservation
from evcorridor.sim import kernel as K

EPISODE = {"sensing": "perfect", "horizon_s": 120.0, "warmup_s": 60.0, "ev_entry_time_s": (0.0, 10.0)}
NETWORKS = {
    "EVCorridor/Corridor-v2": {"arterial_entry_length_m": 600.0},  # beyond the default 300 m detection range
    "EVCorridor/Grid-v2": {"rows": 2, "cols": 3, "entry_length_m": 600.0},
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
    rows = u.detector_rows
    cap = rows.capacity.reshape(-1, n)
    on_approach = 0
    for k in range(120):
        d = u.decode(obs)
        assert isinstance(d, NetworkObservation)
        count, queue, occ_m, _zone = (a.reshape(-1, n) for a in u.row_truth())
        _close(d.lane_count, count, cap)
        _close(d.lane_queue, queue, cap)
        np.testing.assert_allclose(d.lane_occupancy, np.minimum(occ_m / rows.length_m.reshape(-1, n), 1.0), atol=1e-6)
        np.testing.assert_array_equal(d.phase, core.sig_i[:, K.G_PHASE])
        assert d.signal_state == tuple(SIGNAL_STATES[s] for s in core.sig_i[:, K.G_STATE])
        _close(d.time_in_state_s, core.sig_f[:, 0], TIME_SCALE_S)
        np.testing.assert_array_equal(d.emergency_lane, core.em_approach_open)
        on_approach += _check_ambulance(d.ev_detected, d.ev_distance_m, info["truth"])
        assert d.ev_dispatched == (core.si[K.SI_EV_STATE] in (K.EV_WAITING, K.EV_IN_NETWORK))
        np.testing.assert_array_equal(d.ev_route, np.isin(np.arange(d.ev_route.size), u.ev_route_ahead()))
        assert d["ev_detected"] is d.ev_detected  # fields also by name, as the earlier dict
        obs, _, _, truncated, info = env.step(3 if k % 20 < 10 else 4)  # green wave, then open the lane
        if truncated:
            break
    assert on_approach >= 20, "the ambulance was on an approach too briefly to check the detections"
    assert 300.0 < u.ev_distance_scale_m == 600.0  # the longest approach: exact beyond the default range


def test_intersection_decode_is_the_ground_truth_under_perfect_sensing() -> None:
    env = gym.make("EVCorridor/Intersection-v2", config={**EPISODE, "approach_length_m": 400.0})
    u = env.unwrapped
    core, n, p = u.core, u.network.n, u.n_phases
    obs, info = env.reset(seed=1)
    n4 = 4 * n
    _, length, cap = u.detector_rows
    on_approach = 0
    for k in range(120):
        d = u.decode(obs)
        assert isinstance(d, IntersectionObservation)
        count, queue, occ_m, _zone = u.row_truth()
        # the flat observation is exactly what ground truth gives, block by block
        b = u.layout.blocks(obs)
        np.testing.assert_array_equal(b["lane_count"], np.float32(np.minimum(count[:n4] / cap[:n4], 1.0)))
        np.testing.assert_array_equal(b["lane_queue"], np.float32(np.minimum(queue[:n4] / cap[:n4], 1.0)))
        np.testing.assert_array_equal(b["lane_occupancy"], np.float32(np.minimum(occ_m[:n4] / length[:n4], 1.0)))
        np.testing.assert_array_equal(b["exit_count"], np.float32(np.minimum(count[n4:] / cap[n4:], 1.0)))
        # and decodes to it in physical units
        _close(d.lane_count, count[:n4].reshape(4, n), cap[:n4].reshape(4, n))
        _close(d.lane_queue, queue[:n4].reshape(4, n), cap[:n4].reshape(4, n))
        _close(d.exit_count, count[n4:].reshape(4, n), cap[n4:].reshape(4, n))
        assert d.phase == core.sig_i[0, K.G_PHASE]
        assert d.signal_state == SIGNAL_STATES[core.sig_i[0, K.G_STATE]]
        _close(np.array([d.time_in_state_s]), core.sig_f[0, :1], TIME_SCALE_S)
        assert d.emergency_lane == (
            int(np.flatnonzero(core.em_approach_open)[0]) if core.em_approach_open.any() else -1
        )
        state = core.si[K.SI_EV_STATE]
        dispatched = state in (K.EV_WAITING, K.EV_IN_NETWORK)
        assert d.ev_dispatched == dispatched
        assert (d.ev_approach, d.ev_turn) == (
            (core.si[K.SI_EV_APPROACH], core.si[K.SI_EV_TURN]) if dispatched else (-1, -1)
        )
        on_approach += _check_ambulance(d.ev_detected, d.ev_distance_m, info["truth"])
        serve = 2 if d.ev_approach in (1, 3) else 0
        open_lane = (k // 10) % 2  # its emergency lane open 10 s, closed 10 s
        obs, _, _, truncated, info = env.step(serve + p * (1 + max(d.ev_approach, 0)) * open_lane)
        if truncated:
            break
    assert on_approach >= 15, "the ambulance was on an approach too briefly to check the detections"
    assert u.ev_distance_scale_m == 400.0
    m = info["metrics"]
    assert m["ev_completed"] and (m["ev_detection_precision"], m["ev_detection_recall"]) == (1.0, 1.0)


def test_decode_refuses_an_observation_of_the_wrong_size(default_ids: tuple[str, ...]) -> None:
    for env_id in default_ids:
        u = gym.make(env_id).unwrapped
        with pytest.raises(ValueError, match=f"the layout expects {u.observation_space.shape[0]}"):
            u.decode(np.zeros(u.observation_space.shape[0] + 1, dtype=np.float32))
