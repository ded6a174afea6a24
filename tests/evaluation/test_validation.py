"""The simulated delay at a fixed-time junction agrees with Webster's formula (the docs' traffic-model table)."""

from __future__ import annotations

import pytest

from evcorridor.evaluation.validation import delay_check

WEBSTER_TOLERANCE = 0.08  # Webster's formula itself overstates delay by several % near saturation


@pytest.mark.slow  # about 10 s
@pytest.mark.parametrize("demand_vph", [300.0, 900.0, 1250.0])
def test_fixed_time_delay_is_webster_s_within_8_percent(demand_vph: float) -> None:
    row = delay_check(demand_vph, seeds=range(100, 120), horizon_s=900.0)
    lo, hi = row.interval()
    assert lo <= row.simulated_s.mean() <= hi
    assert abs(row.simulated_s.mean() / row.webster_s - 1) < WEBSTER_TOLERANCE, (row.simulated_s.mean(), row.webster_s)
    assert row.simulated_s.mean() < row.hcm_s * 1.02  # HCM's 15-minute incremental delay is the more conservative
