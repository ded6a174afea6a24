"""The default reward ranks the rule baselines as the leaderboard's score does (on fixed seeds)."""

from __future__ import annotations

import pytest

from evcorridor.learning.reward_check import episode_return, reward_agreement
from evcorridor.scenario.config import V1_REWARD_WEIGHTS


@pytest.fixture(scope="module")
def intersection():
    return reward_agreement("intersection", "medium", seeds=range(10000, 10008))


def test_the_default_reward_orders_the_intersection_rules_as_the_score(intersection) -> None:
    assert intersection.order("return") == intersection.order("score")
    assert intersection.spearman == pytest.approx(1.0)
    assert set(intersection.controllers) >= {"fixed-time", "actuated", "max-pressure", "preemption"}
    assert 0.2 < intersection.ev_share < 0.8  # the ambulance's part is visible, not the whole


def test_v1_weights_did_not(intersection) -> None:
    # the same episodes priced with the v1 weights: the recommendations fall below fixed-time
    v1 = V1_REWARD_WEIGHTS.model_dump()
    returns = {c: episode_return(intersection.components[c], v1) for c in intersection.controllers}
    assert sorted(intersection.controllers, key=lambda c: -returns[c]) != intersection.order("score")


def test_an_unknown_scenario_is_named() -> None:
    with pytest.raises(ValueError, match="no scenario 'rush'"):
        reward_agreement("intersection", "rush")
