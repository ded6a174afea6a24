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

Every random number comes from the ``numpy.random.Generator`` given to the detectors:
three standard normals (count, queue, occupancy) and one uniform (dropout) per lane and
measurement, drawn ``BLOCK_STEPS`` measurements at a time (one generator call per block
instead of per step; fewer for very many lanes), so a seed gives the same noise
realisation for different noise levels (common random numbers). Noiseless detectors (no
noise, no dropout: ``sensing="perfect"``) draw nothing.

>>> detectors = LaneDetectors(3, DetectorConfig(), np.random.default_rng(0))
>>> reading = detectors.measure(true_count=np.array([4.0, 7.0, 0.0]), true_queue=np.array([2.0, 6.0, 0.0]),
...                             true_occupancy=np.array([0.3, 0.8, 0.0]))
>>> reading.count.round(2).tolist(), reading.queue.round(2).tolist()  # queue <= count, both >= 0
([4.06, 6.93, 0.32], [2.05, 5.73, 0.18])
>>> reading.dropped.tolist()  # the first reading after a reset is always delivered
[False, False, False]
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


BLOCK_STEPS = 256  # measurements of random numbers drawn per generator call
BLOCK_MAX_VALUES = 1 << 18  # a block holds at most this many numbers (very wide detector banks draw fewer steps)


class LaneDetectors:
    """One detector per lane; ``measure`` turns ground truth into a noisy reading.

    ``kept`` [3, n_lanes] (count, queue, occupancy) and ``dropped`` [n_lanes] hold the latest
    reading, updated in place by every measurement (``last`` views them as a ``DetectorReading``):
    the env reads them without copies; ``measure`` returns copies. ``block`` holds the random
    numbers drawn ahead and ``params`` the noise model, for the env's compiled sensing call.
    """

    def __init__(self, n_lanes: int, config: DetectorConfig, rng: np.random.Generator) -> None:
        if isinstance(n_lanes, bool) or not isinstance(n_lanes, (int, np.integer)) or n_lanes < 1:
            raise ValueError(f"n_lanes must be a positive integer, got {n_lanes!r}")
        if not isinstance(config, DetectorConfig):
            raise TypeError(f"config must be a DetectorConfig, got {type(config).__name__}")
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
        n = int(n_lanes)
        self.n_lanes = n
        self.config = config
        self.rng = rng
        # std of the count, queue and occupancy noise, then the dropout probability (compiled code reads these)
        self.params = np.array(
            [config.count_noise_std_veh, config.queue_noise_std_veh, config.occupancy_noise_std, config.dropout_prob]
        )
        self.noiseless = not self.params.any()
        steps = 1 if self.noiseless else max(1, min(BLOCK_STEPS, BLOCK_MAX_VALUES // (4 * n)))
        # [steps, 4, n_lanes]: per measurement, normals for count, queue, occupancy, then the dropout uniforms;
        # all zeros (never drawn) for noiseless detectors. Refilled in place: ``block`` is the same array throughout.
        self.block = np.zeros((steps, 4, n))
        self.kept = np.zeros((3, n))
        self.dropped = np.zeros(n, dtype=bool)
        self.last = DetectorReading(
            count=self.kept[0], queue=self.kept[1], occupancy=self.kept[2], dropped=self.dropped
        )
        self.reset()

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Forget the previous reading and any random numbers drawn ahead (new episode), optionally switching
        generator; returns None."""
        if rng is not None:
            if not isinstance(rng, np.random.Generator):
                raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
            self.rng = rng
        self._first = True
        self._row = 0 if self.noiseless else self.block.shape[0]  # next row of ``block``; a used-up block is redrawn

    def next_draws(self) -> tuple[int, bool]:
        """Return (row, first) for the next measurement, made by the caller's compiled pass (the env's
        ``sense_lanes``) or by ``measure``: its random numbers are ``block[row]``; ``first``: the first
        measurement since the reset (nothing to repeat on dropout). Draws the next block when one is used up."""
        first = self._first
        self._first = False
        if self.noiseless:
            return 0, first
        block = self.block
        if self._row == block.shape[0]:
            steps, n = block.shape[0], self.n_lanes
            block[:, :3] = self.rng.standard_normal((steps, 3, n))
            block[:, 3] = self.rng.random((steps, n))
            self._row = 0
        row = self._row
        self._row += 1
        return row, first

    def _lane_array(self, value: np.ndarray, name: str) -> np.ndarray:
        arr = np.asarray(value, dtype=np.float64)
        if arr.shape != (self.n_lanes,):
            raise ValueError(f"{name} must have shape ({self.n_lanes},), got {arr.shape}")
        return arr

    def measure(self, true_count: np.ndarray, true_queue: np.ndarray, true_occupancy: np.ndarray) -> DetectorReading:
        """Return the noisy reading of this step for the true per-lane values (shape [n_lanes]), as fresh arrays."""
        count_true = self._lane_array(true_count, "true_count")
        queue_true = self._lane_array(true_queue, "true_queue")
        occ_true = self._lane_array(true_occupancy, "true_occupancy")
        row, first = self.next_draws()
        _noisy_reading(count_true, queue_true, occ_true, self.block, row, first, self.params, self.kept, self.dropped)
        # The kept reading is private: the caller gets copies it may modify.
        kept = self.kept
        return DetectorReading(
            count=kept[0].copy(), queue=kept[1].copy(), occupancy=kept[2].copy(), dropped=self.dropped.copy()
        )


@njit(cache=True, error_model="numpy", inline="always")
def noisy_lane(i, count_true, queue_true, occ_true, block, row, first, params, kept, dropped):
    """Measure lane ``i`` (true count, queue and occupancy given) with the random numbers ``block[row, :, i]``:
    write its reading into ``kept[:, i]`` unless it drops out (``dropped[i]``: it keeps last step's values).
    Returns None."""
    drop = not first and block[row, 3, i] < params[3]
    dropped[i] = drop
    if drop:
        return
    c = max(count_true + params[0] * block[row, 0, i], 0.0)
    kept[0, i] = c
    kept[1, i] = min(max(queue_true + params[1] * block[row, 1, i], 0.0), c)
    kept[2, i] = min(max(occ_true + params[2] * block[row, 2, i], 0.0), 1.0)


@njit(cache=True, error_model="numpy")
def _noisy_reading(count_true, queue_true, occ_true, block, row, first, params, kept, dropped):
    for i in range(count_true.shape[0]):
        noisy_lane(i, count_true[i], queue_true[i], occ_true[i], block, row, first, params, kept, dropped)
