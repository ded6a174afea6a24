"""Suites: the shipped one loads; malformed ones are refused naming the problem."""

from __future__ import annotations

from pathlib import Path

import pytest

from evcorridor.evaluation.runner import duplicate_seeds, evaluate
from evcorridor.evaluation.suite import SuiteError, load_suite

ROOT = Path(__file__).resolve().parents[2]


def write(tmp_path, seeds: str, scenario: str = "") -> Path:
    path = tmp_path / "s.toml"
    path.write_text(f'env_id = "EVCorridor/Intersection-v1"\nseeds = {seeds}\n[scenarios.a]\n{scenario}')
    return path


def test_shipped_suite_loads() -> None:
    suite = load_suite(ROOT / "envs" / "intersection.toml")
    assert suite.seeds == tuple(range(10)) and set(suite.scenarios) == {"low", "default", "high"}


def test_duplicate_seeds_are_named() -> None:
    assert duplicate_seeds([3, 0, 3, 1, 0, 0]) == [0, 3] and duplicate_seeds(range(4)) == []


@pytest.mark.parametrize(
    ("seeds", "scenario", "match"),
    [
        ("[0, 0, 0]", "", r"'seeds' repeat \[0\]"),
        ("[]", "", "non-empty list"),
        ("[-1]", "", "non-negative"),
        ("[0]", "horizon_s = 1", "scenario 'a'.*horizon_s"),
    ],
)
def test_malformed_suites_are_refused(tmp_path, seeds: str, scenario: str, match: str) -> None:
    with pytest.raises(SuiteError, match=match):
        load_suite(write(tmp_path, seeds, scenario))


def test_runner_refuses_repeated_seeds() -> None:
    with pytest.raises(ValueError, match=r"seeds repeat \[1\]"):
        evaluate("EVCorridor/Intersection-v1", lambda env: None, [1, 2, 1])  # noqa: ARG005
