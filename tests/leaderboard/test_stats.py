"""The leaderboard's statistics match their definitions on hand-made arrays, their intervals cover
the truth at about the nominal rate, and they refuse what cannot be estimated."""

from __future__ import annotations

import numpy as np
import pytest

from evcorridor.leaderboard import stats


def test_iqm_is_the_mean_of_the_middle_half() -> None:
    x = np.array([-100.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 1000.0])
    assert stats.iqm(x) == pytest.approx(np.mean([2.0, 3.0, 4.0, 5.0]))


def test_paired_difference_is_the_mean_of_differences_seed_by_seed() -> None:
    x, y = np.array([10.0, 20.0, 30.0, 40.0]), np.array([9.0, 18.0, 27.0, 36.0])
    d = stats.paired_difference(x, y)
    assert d.value == pytest.approx(2.5) and d.low <= 2.5 <= d.high and d.n == 4
    # a constant offset has no spread: the interval is the point
    same = stats.paired_difference(x + 3.0, x)
    assert (same.value, same.low, same.high) == (3.0, 3.0, 3.0)


def test_probability_of_improvement_counts_pairs_and_half_ties() -> None:
    x, y = np.array([1.0, 3.0]), np.array([2.0, 3.0])
    # pairs (x<y): (1,2) yes, (1,3) yes, (3,2) no, (3,3) tie = 0.5 -> 2.5 / 4
    assert stats.probability_of_improvement(x, y) == pytest.approx(0.625)
    assert stats.probability_of_improvement(x, y, lower_is_better=False) == pytest.approx(0.375)  # (3,2) + tie


def test_normalized_score_is_zero_at_the_reference_and_one_at_free_flow() -> None:
    assert stats.normalized_score(20.0, 20.0, 40.0, 40.0) == 0.0
    assert stats.normalized_score(0.0, 20.0, 40.0, 40.0) == 1.0
    assert stats.normalized_score(0.0, 20.0, 36.0, 40.0) == 1.0  # less delay to others is not a bonus
    assert stats.normalized_score(10.0, 20.0, 44.0, 40.0) == pytest.approx(0.5 - 0.1)  # 10% added delay costs 0.1


def test_aggregate_is_the_iqm_over_scenarios_of_their_scores() -> None:
    rng = np.random.default_rng(1)
    scenarios = []
    for _ in range(8):
        ev_ref = rng.uniform(20, 30, 10)
        scenarios.append(np.stack([ev_ref * rng.uniform(0.2, 0.8), ev_ref, np.full(10, 40.0), np.full(10, 40.0)]))
    per = [stats.normalized_score(*s.mean(axis=1)) for s in scenarios]
    agg = stats.aggregate_score(scenarios)
    assert agg.value == pytest.approx(stats.iqm(np.array(per)))
    assert agg.low <= agg.value <= agg.high


def test_bootstrap_intervals_cover_the_true_mean_at_about_the_nominal_rate() -> None:
    rng = np.random.default_rng(0)
    trials, n, true = 300, 20, 5.0
    covered = 0
    for k in range(trials):
        e = stats.mean_ci(rng.exponential(true, n), seed=k)  # skewed, like delays
        covered += e.low <= true <= e.high
    # the percentile bootstrap undercovers a little at n = 20 on skewed data (about 0.91-0.93)
    assert 0.88 <= covered / trials <= 0.99, covered / trials


def test_paired_difference_intervals_cover_at_about_the_nominal_rate() -> None:
    rng = np.random.default_rng(2)
    covered = 0
    for k in range(300):
        base = rng.normal(60, 15, 20)  # seeds differ a lot; the pairing removes it
        x = base - 4.0 + rng.normal(0, 2, 20)
        e = stats.paired_difference(x, base, seed=k)
        covered += e.low <= -4.0 <= e.high
    assert 0.88 <= covered / 300 <= 0.99


def test_one_seed_and_mismatched_or_repeated_seeds_are_refused() -> None:
    with pytest.raises(ValueError, match="at least two seeds"):
        stats.mean_ci(np.array([1.0]))
    with pytest.raises(ValueError, match="at least two seeds"):
        stats.aggregate_score([np.ones((4, 1))])
    with pytest.raises(ValueError, match=r"seeds repeat \[3\]"):
        stats.check_paired_seeds([1, 3, 3], [1, 3, 3])
    with pytest.raises(ValueError, match="same seeds in the same order"):
        stats.check_paired_seeds([1, 2], [2, 1])
    with pytest.raises(ValueError, match="equal lengths"):
        stats.paired_difference(np.ones(3), np.ones(4))
