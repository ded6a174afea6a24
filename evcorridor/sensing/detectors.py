"""Noisy per-lane traffic detectors (loops or video zones at the stop line).

A controller sees traffic only through these readings; the exact counts stay in the
simulator (and may be put in ``info``, never in observations).

Model, per lane and per measurement (vectorized over lanes):

* ``count``: true vehicles on the lane + N(0, ``count_noise_std_veh``), clipped at 0.
  Kept as float: rounding would hide the noise level from a controller that averages.
* ``queue``: true halted vehicles + N(0, ``queue_noise_std_veh``), clipped to
  [0, reported count] so a reading is always self-consistent.
* ``occupancy``: true fraction of time the detector is covered
  + N(0, ``occupancy_noise_std``), clipped to [0, 1].
* dropout: with probability ``dropout_prob`` a lane's detector reports nothing this
  step, and the controller receives its previous reading (count, queue and occupancy
  together: they come from the same device). The first reading after a reset is always
  delivered, since there is nothing to repeat.

Every random number comes from the ``numpy.random.Generator`` given to the detectors,
and each call draws the same amount whatever the configuration, so a seed gives the
same noise realisation for different noise levels (common random numbers).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from pydantic import Field

from evcorridor.scenario.config import ConfigBase


class DetectorConfig(ConfigBase):
    """Noise model of the per-lane detectors (units in the field names)."""

    count_noise_std_veh: float = Field(0.5, ge=0.0, le=50.0, description="Gaussian std on vehicles per lane [veh]")
    queue_noise_std_veh: float = Field(
        0.5, ge=0.0, le=50.0, description="Gaussian std on halted vehicles per lane [veh]"
    )
    occupancy_noise_std: float = Field(0.02, ge=0.0, le=1.0, description="Gaussian std on occupancy [fraction of time]")
    dropout_prob: float = Field(
        0.01, ge=0.0, le=1.0, description="per lane and step: report the previous reading instead"
    )


@dataclass(frozen=True)
class DetectorReading:
    """What the detectors report for one step; arrays over lanes (float64 / bool)."""

    count: np.ndarray  # [n_lanes] vehicles [veh], >= 0
    queue: np.ndarray  # [n_lanes] halted vehicles [veh], 0 <= queue <= count
    occupancy: np.ndarray  # [n_lanes] fraction of time covered, in [0, 1]
    dropped: np.ndarray  # [n_lanes] bool: this lane repeated its previous reading


class LaneDetectors:
    """One detector per lane; ``measure`` turns ground truth into a noisy reading."""

    def __init__(self, n_lanes: int, config: DetectorConfig, rng: np.random.Generator) -> None:
        if isinstance(n_lanes, bool) or not isinstance(n_lanes, (int, np.integer)) or n_lanes < 1:
            raise ValueError(f"n_lanes must be a positive integer, got {n_lanes!r}")
        if not isinstance(config, DetectorConfig):
            raise TypeError(f"config must be a DetectorConfig, got {type(config).__name__}")
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
        self.n_lanes = int(n_lanes)
        self.config = config
        self.rng = rng
        self._last: DetectorReading | None = None

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Forget the previous reading (new episode), optionally switching generator; returns None."""
        if rng is not None:
            if not isinstance(rng, np.random.Generator):
                raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
            self.rng = rng
        self._last = None

    def _lane_array(self, value: np.ndarray, name: str) -> np.ndarray:
        arr = np.asarray(value, dtype=np.float64)
        if arr.shape != (self.n_lanes,):
            raise ValueError(f"{name} must have shape ({self.n_lanes},), got {arr.shape}")
        return arr

    def measure(self, true_count: np.ndarray, true_queue: np.ndarray, true_occupancy: np.ndarray) -> DetectorReading:
        """Return the noisy reading of this step for the true per-lane values (shape [n_lanes])."""
        count_true = self._lane_array(true_count, "true_count")
        queue_true = self._lane_array(true_queue, "true_queue")
        occ_true = self._lane_array(true_occupancy, "true_occupancy")
        cfg = self.config
        # Draw everything up front so the stream does not depend on the config.
        noise = self.rng.standard_normal((3, self.n_lanes))
        dropped = self.rng.random(self.n_lanes) < cfg.dropout_prob
        first = self._last is None
        if first:
            dropped[:] = False
            self._last = DetectorReading(
                count=np.zeros(self.n_lanes),
                queue=np.zeros(self.n_lanes),
                occupancy=np.zeros(self.n_lanes),
                dropped=dropped,
            )
        last = self._last
        _noisy_reading(
            count_true,
            queue_true,
            occ_true,
            noise,
            dropped,
            cfg.count_noise_std_veh,
            cfg.queue_noise_std_veh,
            cfg.occupancy_noise_std,
            last.count,
            last.queue,
            last.occupancy,
        )
        # The kept reading is private: the caller gets copies it may modify.
        reading = DetectorReading(
            count=last.count.copy(), queue=last.queue.copy(), occupancy=last.occupancy.copy(), dropped=dropped
        )
        return reading


@njit(cache=True, error_model="numpy")
def _noisy_reading(count_true, queue_true, occ_true, noise, dropped, sd_count, sd_queue, sd_occ, count, queue, occ):
    # In place: lanes that dropped out keep last step's values.
    for i in range(count_true.shape[0]):
        if dropped[i]:
            continue
        c = max(count_true[i] + sd_count * noise[0, i], 0.0)
        q = min(max(queue_true[i] + sd_queue * noise[1, i], 0.0), c)
        count[i] = c
        queue[i] = q
        occ[i] = min(max(occ_true[i] + sd_occ * noise[2, i], 0.0), 1.0)
