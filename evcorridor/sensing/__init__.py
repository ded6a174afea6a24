"""Precision traffic sensing: controllers see only what sensors report.

:mod:`~evcorridor.sensing.detectors` turns true per-lane counts, queues and occupancy
into noisy readings; :mod:`~evcorridor.sensing.ev_detection` reports ambulances at
junction approaches with a range, a latency, a precision and a recall;
:mod:`~evcorridor.sensing.presets` names typical set-ups. Ground truth goes to
``info``, never into observations.
"""

from __future__ import annotations

from evcorridor.sensing.detectors import DetectorConfig, DetectorReading, LaneDetectors
from evcorridor.sensing.ev_detection import EVDetectionConfig, EVDetectionCounts, EVDetections, EVDetector
from evcorridor.sensing.presets import SENSING_PRESETS, sensing_configs, sensing_preset

__all__ = [
    "SENSING_PRESETS",
    "DetectorConfig",
    "DetectorReading",
    "EVDetectionConfig",
    "EVDetectionCounts",
    "EVDetections",
    "EVDetector",
    "LaneDetectors",
    "sensing_configs",
    "sensing_preset",
]
