"""Random actions at maximum demand on every registered env, every substep checked.

Each case is one soak episode (:mod:`evcorridor.safety.soak`): the largest demand the env's
config allows, one of its variants (2-4 lanes, operator and raw action modes, the whole
action space or signal commands only), the ambulance entering early. The independent
checker (:mod:`evcorridor.safety.checker`) and the kernel's own counters must find nothing,
and no ``step()`` may raise. ``evcorridor soak`` runs the same episodes at length.
"""

from __future__ import annotations

import pytest

import evcorridor
from evcorridor.safety.soak import VARIANTS, SoakResult, soak_episode, variant

CASES = [(env_id, i) for env_id in evcorridor.ENV_IDS for i in range(len(VARIANTS[env_id]))]


def _id(case: tuple[str, int]) -> str:
    env_id, i = case
    v = variant(env_id, i)
    return f"{env_id.split('/')[1]}-" + "-".join(str(x) for x in v.values())


def _episode(env_id: str, index: int, seed: int, horizon_s: float) -> SoakResult:
    result = SoakResult(env_id)
    soak_episode(env_id, index, seed, horizon_s, result)
    return result


@pytest.mark.parametrize(("env_id", "index"), CASES, ids=[_id(c) for c in CASES])
def test_random_actions_at_maximum_demand_find_nothing(env_id: str, index: int) -> None:
    r = _episode(env_id, index, seed=index, horizon_s=120.0)
    assert not r.exceptions, r.exceptions[0]
    assert r.report.findings == 0, r.report.summary()
    # the checks mean something only if the episode was busy and the ambulance took part
    assert r.report.crossings >= 30
    assert r.ev_entered == 1


@pytest.mark.slow
@pytest.mark.parametrize(("env_id", "index"), CASES, ids=[_id(c) for c in CASES])
def test_long_random_episodes_find_nothing(env_id: str, index: int) -> None:
    r = _episode(env_id, index, seed=1000 + index, horizon_s=900.0)
    assert not r.exceptions, r.exceptions[0]
    assert r.report.findings == 0, r.report.summary()
