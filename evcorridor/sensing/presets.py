"""Named sensing set-ups: (lane detector model, ambulance detector model).

The numbers of the non-ideal presets are illustrative, chosen to be plausible orders
of magnitude for each technology; they are not calibrated against a field study.
:func:`sensing_configs` applies an env config's ``sensing`` preset and its overrides
(``detector_noise_std_veh``, ``ev_detection_*``); every env builds its sensors from it.

>>> list(SENSING_PRESETS)
['perfect', 'default', 'camera', 'siren', 'v2i']
>>> lanes, ambulance = sensing_preset("siren")
>>> ambulance.range_m, ambulance.precision
(400.0, 0.85)
>>> from evcorridor.scenario.config import IntersectionConfig
>>> lanes, ambulance = sensing_configs(IntersectionConfig(sensing="siren", ev_detection_recall=0.5))
>>> ambulance.range_m, ambulance.recall  # the preset, with the config's override
(400.0, 0.5)
"""

from __future__ import annotations

from evcorridor.errors import ConfigError
from evcorridor.scenario.config import TrafficConfig
from evcorridor.sensing.detectors import DetectorConfig
from evcorridor.sensing.ev_detection import EVDetectionConfig

SENSING_PRESETS: dict[str, tuple[DetectorConfig, EVDetectionConfig]] = {
    # Ground truth: no noise, no dropout, every approach event seen at once, anywhere.
    "perfect": (
        DetectorConfig(count_noise_std_veh=0.0, queue_noise_std_veh=0.0, occupancy_noise_std=0.0, dropout_prob=0.0),
        EVDetectionConfig(range_m=1e6, latency_s=0.0, precision=1.0, recall=1.0, distance_noise_std_m=0.0),
    ),
    # The defaults: good loop detectors and a good, generic ambulance detector.
    "default": (DetectorConfig(), EVDetectionConfig()),
    # Video: lane counts from a junction camera (occlusion in dense queues), ambulance
    # recognised by a vision model; line of sight limits range, inference adds latency.
    "camera": (
        DetectorConfig(count_noise_std_veh=1.0, queue_noise_std_veh=1.0, occupancy_noise_std=0.05, dropout_prob=0.02),
        EVDetectionConfig(range_m=150.0, latency_s=1.0, precision=0.95, recall=0.90, distance_noise_std_m=10.0),
    ),
    # Acoustic siren detection: long range but poor direction finding between
    # approaches (reflections), hence lower precision and a coarse distance.
    "siren": (
        DetectorConfig(),
        EVDetectionConfig(range_m=400.0, latency_s=2.0, precision=0.85, recall=0.90, distance_noise_std_m=40.0),
    ),
    # V2I: the ambulance broadcasts its GNSS position (CAM/BSM style, ~10 Hz) to the
    # roadside unit; authenticated messages make false alarms rare, packet loss is
    # mostly covered by repetition, GNSS gives metre-level distance.
    "v2i": (
        DetectorConfig(),
        EVDetectionConfig(range_m=500.0, latency_s=1.0, precision=0.995, recall=0.99, distance_noise_std_m=3.0),
    ),
}


def sensing_preset(name: str) -> tuple[DetectorConfig, EVDetectionConfig]:
    """Return the (lane detector, ambulance detector) configs of preset ``name``."""
    try:
        return SENSING_PRESETS[name]
    except KeyError:
        raise ConfigError(f"unknown sensing preset {name!r}; valid presets: {', '.join(SENSING_PRESETS)}") from None


# env config field -> ambulance detector field it overrides
_EV_OVERRIDES: dict[str, str] = {
    "ev_detection_precision": "precision",
    "ev_detection_recall": "recall",
    "ev_detection_range_m": "range_m",
    "ev_detection_latency_s": "latency_s",
}


def sensing_configs(cfg: TrafficConfig) -> tuple[DetectorConfig, EVDetectionConfig]:
    """Return the (lane detector, ambulance detector) configs of an env config: its preset, overrides applied.

    An override of -1 keeps the preset's value; ``detector_noise_std_veh`` sets both the
    count and the queue noise.
    """
    det_cfg, ev_cfg = sensing_preset(cfg.sensing)
    if cfg.detector_noise_std_veh >= 0:
        det_cfg = det_cfg.replace(
            count_noise_std_veh=cfg.detector_noise_std_veh, queue_noise_std_veh=cfg.detector_noise_std_veh
        )
    ev_over = {field: getattr(cfg, name) for name, field in _EV_OVERRIDES.items() if getattr(cfg, name) >= 0}
    if ev_over:
        ev_cfg = ev_cfg.replace(**ev_over)
    return det_cfg, ev_cfg
