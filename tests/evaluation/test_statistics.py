"""Summaries: a bootstrap CI from two or more values, none from one, zero width only when all agree."""

from __future__ import annotations

import math

import pytest

from evcorridor.envs.metrics import __doc__ as METRICS_DOC
from evcorridor.evaluation.statistics import METRIC_DEFINITIONS, NUMERIC_METRICS, summarize


def test_one_value_has_no_interval() -> None:
    s = summarize([12.5])
    assert s.mean == 12.5 and s.n == 1 and not s.has_ci
    assert math.isnan(s.low) and math.isnan(s.high)


def test_equal_values_have_a_zero_width_interval() -> None:
    s = summarize([3.0, 3.0, 3.0])
    assert s.has_ci and (s.low, s.mean, s.high) == (3.0, 3.0, 3.0)


def test_spread_gives_an_interval_around_the_mean() -> None:
    s = summarize([1.0, 2.0, 3.0, 4.0, 5.0])
    assert s.has_ci and s.low < s.mean == 3.0 < s.high


def test_empty_is_an_error() -> None:
    with pytest.raises(ValueError, match="empty"):
        summarize([])


def test_every_summarized_metric_has_a_definition_and_exists() -> None:
    assert NUMERIC_METRICS == tuple(METRIC_DEFINITIONS)
    assert all(f"``{key}``" in METRICS_DOC for key in NUMERIC_METRICS)
