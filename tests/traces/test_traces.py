"""Every registered env reproduces its recorded black-box traces bit for bit (see ``tracing.py``)."""

from __future__ import annotations

import json

import pytest
from tracing import CASES, compare, path, record

from evcorridor.scenario.config import IntersectionConfig

SPEED = IntersectionConfig().speed_limit_mps

RUNS = [(name, env_id, config, seed) for name, env_id, config, seeds in CASES for seed in seeds]


@pytest.mark.parametrize(("name", "env_id", "config", "seed"), RUNS, ids=[f"{r[0]}-seed{r[3]}" for r in RUNS])
def test_trace_is_bit_identical(name: str, env_id: str, config: dict, seed: int) -> None:
    recorded = json.loads(path(name, seed).read_text())
    assert recorded["env_id"] == env_id and recorded["config"] == json.loads(json.dumps(config))
    diff = compare(recorded, record(env_id, config, seed))
    assert not diff, f"{name} seed {seed}: {diff}"


def test_every_registered_id_is_traced() -> None:
    # the traces were recorded on the -v1 ids, whose dynamics are the current ids' (tests/envs/test_versions.py), but
    # for Roundabout-v3's own (Roundabout-v1 keeps v2's)
    import evcorridor
    from evcorridor.envs.registration import LEGACY_IDS

    assert {LEGACY_IDS.get(env_id, env_id) for _, env_id, _, _ in CASES} == set(evcorridor.ENV_IDS)


def test_a_one_bit_change_in_the_dynamics_is_caught() -> None:
    # the same episode with the speed limit nudged by a micrometre per second departs from the recording
    recorded = json.loads(path("intersection", 0).read_text())
    nudged = record("EVCorridor/Intersection-v1", {"speed_limit_mps": SPEED + 1e-6}, 0)
    assert compare(recorded, nudged).startswith("first difference at")
