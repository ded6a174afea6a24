"""Aggregate per-episode metrics: mean with a 95% bootstrap confidence interval.

Two controllers run on the same seeds are compared through the per-seed differences:

>>> import numpy as np
>>> fixed_time = np.array([41.0, 38.5, 45.2, 39.9, 44.1])  # ambulance response time per seed [s]
>>> preemption = np.array([30.2, 31.0, 33.8, 29.5, 35.0])
>>> s = summarize(preemption - fixed_time)  # the paired difference, seeded bootstrap
>>> round(s.mean, 2), round(s.low, 2), round(s.high, 2), s.has_ci
(-9.84, -10.96, -8.6, True)
>>> summarize([12.5]).has_ci  # one value: no interval
False
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats


@dataclass(frozen=True)
class Summary:
    """Mean of a metric over episodes with its 95% bootstrap CI (percentile method).

    With one value there is no interval: ``low`` and ``high`` are NaN (``has_ci`` False).
    """

    mean: float
    low: float
    high: float
    n: int

    @property
    def has_ci(self) -> bool:
        """Return whether there is an interval (at least two values)."""
        return self.n >= 2


def summarize(values: list[float] | np.ndarray, *, confidence: float = 0.95, seed: int = 0) -> Summary:
    """Return the mean and bootstrap CI of ``values``: NaN bounds from one value (no spread to
    resample), a zero-width interval when all values are equal (every resample is)."""
    x = np.asarray(values, dtype=np.float64)
    if x.size == 0:
        raise ValueError("cannot summarize an empty list of values")
    mean = float(x.mean())
    if x.size < 2:
        return Summary(mean, float("nan"), float("nan"), 1)
    if np.all(x == x[0]):
        return Summary(mean, mean, mean, int(x.size))
    res = stats.bootstrap(
        (x,),
        np.mean,
        confidence_level=confidence,
        n_resamples=2000,
        method="percentile",
        random_state=np.random.default_rng(seed),
    )
    return Summary(mean, float(res.confidence_interval.low), float(res.confidence_interval.high), int(x.size))


# What each summarized key of ``info["metrics"]`` measures, as the evaluate table shows it
# (the full definitions are in evcorridor.envs.metrics).
METRIC_DEFINITIONS: dict[str, str] = {
    "ev_response_time_s": "ambulance: scheduled entry to arrival at its destination (s)",
    "ev_delay_s": "ambulance: response time minus free-flow time (s)",
    "ev_stops": "ambulance: times its speed fell below the halt speed",
    "mean_delay_s": "mean delay of the window's trips, completed and under way at its end: arrival (or the end) "
    "- scheduled entry - free-flow time (so far) (s/veh)",
    "unfinished_delay_s": "delay so far of vehicles still in the network or a backlog (s/veh)",
    "mean_queue_veh": "total queue, all approaches and backlogs, mean over steps (veh)",
    "mean_queue_per_approach_veh": "total queue / number of approaches, mean over steps (veh)",
    "max_queue_veh": "longest single-approach queue with its backlog, max over steps (veh)",
    "throughput_vph": "ordinary vehicles completing their trips (veh/h)",
    "collisions": "overlaps between vehicles (0 by construction)",
}
NUMERIC_METRICS: tuple[str, ...] = tuple(METRIC_DEFINITIONS)


def summarize_episodes(episodes: list[dict[str, Any]]) -> dict[str, Summary]:
    """Return a Summary per numeric metric over the given episodes."""
    return {k: summarize([float(e[k]) for e in episodes]) for k in NUMERIC_METRICS}
