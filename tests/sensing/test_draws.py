"""What the detectors draw from their generator: blocks of lane noise, nothing when idle or noiseless."""

from __future__ import annotations

import numpy as np

from evcorridor.sensing import DetectorConfig, EVDetectionConfig, EVDetector, LaneDetectors
from evcorridor.sensing.detectors import BLOCK_STEPS

NOISELESS = DetectorConfig(count_noise_std_veh=0.0, queue_noise_std_veh=0.0, occupancy_noise_std=0.0, dropout_prob=0.0)


def _state(rng: np.random.Generator) -> dict:
    return rng.bit_generator.state


def test_lane_noise_is_drawn_a_block_at_a_time() -> None:
    n = 6
    rng = np.random.default_rng(0)
    det = LaneDetectors(n, DetectorConfig(), rng)
    truth = (np.full(n, 10.0), np.full(n, 4.0), np.full(n, 0.5))
    det.measure(*truth)
    after_first = _state(rng)
    for _ in range(BLOCK_STEPS - 1):
        det.measure(*truth)
    assert _state(rng) == after_first, "the rest of the block comes from the numbers already drawn"
    det.measure(*truth)
    assert _state(rng) != after_first, "a new block"
    # a block holds the normals, then the uniforms, of BLOCK_STEPS measurements
    ref = np.random.default_rng(0)
    normals = ref.standard_normal((BLOCK_STEPS, 3, n))
    ref.random((BLOCK_STEPS, n))
    again = LaneDetectors(n, DetectorConfig(dropout_prob=0.0), np.random.default_rng(0))
    r = again.measure(*truth)
    np.testing.assert_allclose(r.count, np.maximum(10.0 + 0.5 * normals[0, 0], 0.0))


def test_noiseless_detectors_draw_nothing_and_report_the_truth() -> None:
    rng = np.random.default_rng(1)
    before = _state(rng)
    det = LaneDetectors(4, NOISELESS, rng)
    count, queue, occ = np.array([3.0, 0.0, 7.0, 1.0]), np.array([1.0, 0.0, 7.0, 0.0]), np.array([0.1, 0, 1, 0.4])
    for _ in range(BLOCK_STEPS + 3):
        r = det.measure(count, queue, occ)
    assert _state(rng) == before
    np.testing.assert_array_equal(r.count, count)
    np.testing.assert_array_equal(r.queue, queue)
    np.testing.assert_array_equal(r.occupancy, occ)


def test_reset_discards_the_numbers_drawn_ahead() -> None:
    a = LaneDetectors(5, DetectorConfig(), np.random.default_rng(2))
    b = LaneDetectors(5, DetectorConfig(), np.random.default_rng(9))
    truth = (np.full(5, 8.0), np.full(5, 2.0), np.full(5, 0.3))
    for _ in range(3):
        b.measure(*truth)
    b.reset(np.random.default_rng(2))
    for _ in range(4):
        np.testing.assert_array_equal(a.measure(*truth).count, b.measure(*truth).count)


def test_last_views_the_latest_reading_and_measure_returns_copies() -> None:
    det = LaneDetectors(3, DetectorConfig(), np.random.default_rng(3))
    r = det.measure(np.full(3, 5.0), np.full(3, 1.0), np.full(3, 0.2))
    np.testing.assert_array_equal(det.last.count, r.count)
    r.count[:] = -1.0
    assert (det.last.count >= 0).all()


def test_idle_ambulance_detector_draws_nothing_and_reports_nothing() -> None:
    rng = np.random.default_rng(4)
    det = EVDetector(4, EVDetectionConfig(range_m=200.0, latency_s=0.0, precision=0.5, recall=1.0), rng)
    before = _state(rng)
    for _ in range(10):
        out = det.step(-1, 0.0)
        assert not out.detected.any() and not out.distance_m.any()
        det.step(2, 350.0)  # on an approach, out of range
    assert _state(rng) == before
    # an event: reports, then false alarms scheduled; once all are over, idle again
    for d in np.arange(190.0, 0.0, -10.0):
        out = det.step(2, float(d))
        assert out.detected[2]
    for _ in range(80):
        det.step(-1, 0.0)
    assert det.counts.false_events >= 1
    assert not det.last.detected.any() and not det.last.distance_m.any() and not det.false_alarm_mask.any()
    idle = _state(rng)
    det.step(-1, 0.0)
    assert _state(rng) == idle
