"""The leaderboard's statistics: paired differences, interquartile means, probability of improvement
and a normalized score aggregated across scenarios, each with a 95% bootstrap interval (scipy).

Every controller is evaluated on the same seeded traffic, so controllers are compared seed by
seed (paired differences), never by best episodes. An interval needs at least two seeds, and
the seeds of two compared controllers must be the same distinct seeds: both are checked.
The aggregate follows rliable (Agarwal et al. 2021, "Deep RL at the edge of the statistical
precipice"): the interquartile mean over scenarios, with a stratified bootstrap (seeds
resampled within each scenario).

>>> import numpy as np
>>> float(iqm(np.array([1.0, 2.0, 3.0, 4.0, 100.0, -50.0, 2.5, 3.5])))
2.75
>>> probability_of_improvement(np.array([1.0, 2.0]), np.array([3.0, 4.0]))
1.0
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

from evcorridor.evaluation.runner import duplicate_seeds

CONFIDENCE = 0.95
N_RESAMPLES = 2000


@dataclass(frozen=True)
class Estimate:
    """A point estimate with its 95% bootstrap interval over ``n`` seeds."""

    value: float
    low: float
    high: float
    n: int

    def as_dict(self) -> dict[str, float | int]:
        """Return the estimate as JSON data (value, low, high, n)."""
        return {"value": self.value, "low": self.low, "high": self.high, "n": self.n}

    def excludes_zero(self) -> bool:
        """Return whether the interval lies entirely above or below zero."""
        return self.low > 0.0 or self.high < 0.0


def _need_two(n: int, what: str) -> None:
    if n < 2:
        raise ValueError(f"{what}: a confidence interval needs at least two seeds, got {n}")


def check_paired_seeds(seeds_a: Sequence[int], seeds_b: Sequence[int]) -> None:
    """Raise ValueError unless both seed lists are the same distinct seeds in the same order."""
    for seeds in (seeds_a, seeds_b):
        repeated = duplicate_seeds(seeds)
        if repeated:
            raise ValueError(f"seeds repeat {repeated}: each seed must be a distinct episode")
    if list(seeds_a) != list(seeds_b):
        raise ValueError("paired statistics need the same seeds in the same order for both controllers")


def _bootstrap(data: tuple[np.ndarray, ...], statistic, *, paired: bool, seed: int) -> tuple[float, float]:
    """Return the percentile interval of ``statistic`` (vectorized over the last axis) over resamples."""
    res = stats.bootstrap(
        data,
        statistic,
        paired=paired,
        vectorized=True,
        confidence_level=CONFIDENCE,
        n_resamples=N_RESAMPLES,
        method="percentile",
        random_state=np.random.default_rng(seed),
    )
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


def mean_ci(x: np.ndarray, *, seed: int = 0) -> Estimate:
    """Return the mean of ``x`` over seeds with its 95% bootstrap interval (zero width if all equal)."""
    x = np.asarray(x, dtype=np.float64)
    _need_two(x.size, "mean")
    m = float(x.mean())
    if np.all(x == x[0]):
        return Estimate(m, m, m, x.size)
    low, high = _bootstrap((x,), lambda a, axis: np.mean(a, axis=axis), paired=False, seed=seed)
    return Estimate(m, low, high, x.size)


def paired_difference(x: np.ndarray, y: np.ndarray, *, seed: int = 0) -> Estimate:
    """Return the mean of ``x - y`` seed by seed (x and y on the same seeds) with its 95% bootstrap
    interval: the difference a controller makes against a reference on the same traffic."""
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    if x.shape != y.shape:
        raise ValueError(f"paired values need equal lengths, got {x.size} and {y.size}")
    return mean_ci(x - y, seed=seed)


def iqm(x: np.ndarray, axis: int = -1) -> np.ndarray | float:
    """Return the interquartile mean of ``x`` along ``axis``: the mean of its middle 50% (25% trimmed
    from each end), robust to outlying episodes yet using more of the data than the median."""
    return stats.trim_mean(np.asarray(x, dtype=np.float64), 0.25, axis=axis)


def iqm_ci(x: np.ndarray, *, seed: int = 0) -> Estimate:
    """Return the interquartile mean of ``x`` over seeds with its 95% bootstrap interval."""
    x = np.asarray(x, dtype=np.float64)
    _need_two(x.size, "IQM")
    value = float(iqm(x))
    if np.all(x == x[0]):
        return Estimate(value, value, value, x.size)
    low, high = _bootstrap((x,), lambda a, axis: iqm(a, axis=axis), paired=False, seed=seed)
    return Estimate(value, low, high, x.size)


def _poi(x: np.ndarray, y: np.ndarray, lower_is_better: bool) -> np.ndarray:
    # P(X better than Y) + 0.5 P(tie) over all pairs along the last axes: the Mann-Whitney U statistic / (n m)
    xa, ya = np.expand_dims(x, -1), np.expand_dims(y, -2)
    better = (xa < ya) if lower_is_better else (xa > ya)
    return np.mean(better + 0.5 * (xa == ya), axis=(-2, -1))


def probability_of_improvement(x: np.ndarray, y: np.ndarray, *, lower_is_better: bool = True) -> float:
    """Return the probability that an episode of ``x`` is better than one of ``y`` (ties count half), as
    rliable defines it: the Mann-Whitney U statistic divided by the number of pairs."""
    return float(_poi(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64), lower_is_better))


def probability_of_improvement_ci(
    x: np.ndarray, y: np.ndarray, *, lower_is_better: bool = True, seed: int = 0
) -> Estimate:
    """Return :func:`probability_of_improvement` with its 95% bootstrap interval (both samples resampled)."""
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    _need_two(min(x.size, y.size), "probability of improvement")
    value = probability_of_improvement(x, y, lower_is_better=lower_is_better)
    if np.all(x == x[0]) and np.all(y == y[0]):
        return Estimate(value, value, value, x.size)
    low, high = _bootstrap(
        (x, y),
        lambda a, b, axis: _poi(np.moveaxis(a, axis, -1), np.moveaxis(b, axis, -1), lower_is_better),
        paired=False,
        seed=seed,
    )
    return Estimate(value, low, high, x.size)


def normalized_score(ev_delay: float, ev_delay_ref: float, delay: float, delay_ref: float) -> float:
    """Return the normalized score of a controller on one scenario from its means over seeds:
    ``1 - ev_delay / ev_delay_ref - max(0, delay / delay_ref - 1)``, where ``ev_delay`` is the
    ambulance's delay (response time minus free-flow time) and ``delay`` the mean delay of
    everybody else, ``*_ref`` the reference controller's. 0 is the reference; 1 is the ambulance
    at free flow with no delay added to others; every 1% of delay added to others costs 0.01."""
    ev_part = 1.0 - ev_delay / ev_delay_ref if ev_delay_ref > 0 else 0.0
    added = max(0.0, delay / delay_ref - 1.0) if delay_ref > 0 else 0.0
    return ev_part - added


def _scores(ev: np.ndarray, ev_ref: np.ndarray, d: np.ndarray, d_ref: np.ndarray) -> np.ndarray:
    """Vectorized :func:`normalized_score` on means over the last axis (leading axes: resamples)."""
    ev, ev_ref, d, d_ref = (np.mean(a, axis=-1) for a in (ev, ev_ref, d, d_ref))
    ev_part = np.where(ev_ref > 0, 1.0 - ev / np.where(ev_ref > 0, ev_ref, 1.0), 0.0)
    added = np.where(d_ref > 0, np.maximum(0.0, d / np.where(d_ref > 0, d_ref, 1.0) - 1.0), 0.0)
    return ev_part - added


def aggregate_score(scenarios: Sequence[np.ndarray], *, seed: int = 0) -> Estimate:
    """Return the IQM across scenarios of the normalized score, with a stratified bootstrap interval.

    Each element of ``scenarios`` is a (4, n_seeds) array of one scenario's per-seed values: the
    controller's ambulance delay, the reference's, the controller's mean delay to others, the
    reference's (paired by seed). Seeds are resampled within each scenario, keeping the pairs."""
    arrays = [np.asarray(s, dtype=np.float64) for s in scenarios]
    if not arrays:
        raise ValueError("aggregate_score needs at least one scenario")
    for s in arrays:
        if s.ndim != 2 or s.shape[0] != 4:
            raise ValueError(f"each scenario must be a (4, n_seeds) array, got shape {s.shape}")
        _need_two(s.shape[1], "aggregate score")

    value = float(iqm(np.array([_scores(*s) for s in arrays])))
    res = stats.bootstrap(
        tuple(arrays),
        # each sample arrives as (4, resamples, n_seeds): scores per resample, IQM across scenarios
        lambda *samples, axis: iqm(np.stack([_scores(*np.moveaxis(s, axis, -1)) for s in samples]), axis=0),
        paired=False,
        vectorized=True,
        axis=-1,
        confidence_level=CONFIDENCE,
        n_resamples=N_RESAMPLES,
        method="percentile",
        random_state=np.random.default_rng(seed),
    )
    return Estimate(value, float(res.confidence_interval.low), float(res.confidence_interval.high), arrays[0].shape[1])
