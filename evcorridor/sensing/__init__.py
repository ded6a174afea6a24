"""Precision traffic sensing: controllers see only what sensors report.

:mod:`~evcorridor.sensing.detectors` turns true per-lane counts, queues and occupancy
into noisy readings; :mod:`~evcorridor.sensing.ev_detection` reports ambulances at
junction approaches with a range, a latency, a precision and a recall;
:mod:`~evcorridor.sensing.presets` names typical set-ups. Ground truth goes to
``info``, never into observations.

An env's config picks a preset; the same traffic, sensed perfectly or by a camera:

>>> import gymnasium as gym, evcorridor
>>> for preset in ("perfect", "camera"):
...     env = gym.make("EVCorridor/Intersection-v2", config={"horizon_s": 60, "sensing": preset})
...     obs, info = env.reset(seed=0)
...     sensed = env.unwrapped.decode(obs).lane_count[0].round(2).tolist()  # approach N, per lane [veh]
...     print(preset, sensed)
perfect [0.0, 5.0, 4.0]
camera [1.28, 4.46, 4.11]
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
