"""Suites: every shipped one loads by name, its hash follows its content, and malformed ones are
refused naming the file and the problem."""

from __future__ import annotations

from pathlib import Path

import pytest

from evcorridor.envs.registration import ENV_IDS
from evcorridor.evaluation.runner import duplicate_seeds, evaluate
from evcorridor.evaluation.suite import SuiteError, load_suite, suite_names

ROOT = Path(__file__).resolve().parents[2]
GOOD = """
name = "t"
version = "1.0"
env_id = "EVCorridor/Intersection-v2"
seeds = {seeds}
[protocol]
horizon_s = 60.0
[scenarios.a]
demand_level = 1.0
{scenario}
"""


def write(tmp_path, seeds: str = "[0, 1]", scenario: str = "", text: str | None = None) -> Path:
    path = tmp_path / "s.toml"
    path.write_text(text if text is not None else GOOD.format(seeds=seeds, scenario=scenario))
    return path


def test_every_track_is_shipped_and_loads_by_name() -> None:
    names = suite_names()
    assert names == sorted(p.stem for p in (ROOT / "envs").glob("*.toml"))
    envs = set()
    for name in names:
        suite = load_suite(name)
        envs.add(suite.env_id)
        assert suite.name == name and suite.public_seeds and len(suite.seeds) >= 20
        levels = {s.demand_level for s in suite.scenarios.values() if s.condition == "baseline"}
        assert min(levels) < 1.0 < max(levels), name  # light to saturated
        conditions = {s.condition for s in suite.scenarios.values()}
        assert {"rain", "am peak"} <= conditions, name
    assert envs == set(ENV_IDS)  # one track per network


def test_a_path_loads_the_same_suite_as_its_name() -> None:
    assert load_suite(ROOT / "envs" / "corridor.toml").hash == load_suite("corridor").hash


def test_hash_follows_content_not_layout(tmp_path) -> None:
    base = load_suite(write(tmp_path)).hash
    commented = write(tmp_path, text="# a comment\n" + GOOD.format(seeds="[0,   1]", scenario=""))
    assert load_suite(commented).hash == base
    assert load_suite(write(tmp_path, seeds="[0, 2]")).hash != base
    assert load_suite(write(tmp_path, scenario='config = { sensing = "perfect" }')).hash != base


def test_private_seeds_keep_the_hash_and_cuts_change_it() -> None:
    suite = load_suite("intersection")
    private = suite.with_seeds([7, 3, 99])
    assert private.hash == suite.hash and private.seeds == (7, 3, 99) and not private.public_seeds
    cut = suite.restricted(["medium"], n_seeds=3)
    assert cut.hash != suite.hash and cut.seeds == suite.seeds[:3] and list(cut.scenarios) == ["medium"]
    with pytest.raises(SuiteError, match=r"repeat \[3\]"):
        suite.with_seeds([3, 3])


def test_scenario_config_is_the_protocol_updated_by_the_scenario() -> None:
    suite = load_suite("corridor")
    assert suite.config("rain") == {"horizon_s": 300.0, "weather": "rain"}


def test_duplicate_seeds_are_named() -> None:
    assert duplicate_seeds([3, 0, 3, 1, 0, 0]) == [0, 3] and duplicate_seeds(range(4)) == []


@pytest.mark.parametrize(
    ("seeds", "scenario", "text", "match"),
    [
        ("[0, 0, 0]", "", None, r"'seeds' repeat \[0\]"),
        ("[]", "", None, "seeds: List should have at least 1 item"),
        ("[-1]", "", None, "non-negative"),
        ("[0]", "config = { horizon_s = 1 }", None, "scenario 'a'.*horizon_s"),
        ("[0]", "config = { colour = 1 }", None, "scenario 'a'.*unknown config key.*'colour'"),
        ("[0]", "weather = 'rain'", None, "unknown key 'scenarios.a.weather'"),
        ("[0]", "demand_level = 'x'", None, "not valid TOML"),  # a repeated key
        ("[0]", "", 'version = "1.0"\nenv_id = "EVCorridor/Intersection-v2"\nseeds = [0]', "name: Field required"),
        (
            "[0]",
            "",
            GOOD.format(seeds="[0]", scenario="").replace("Intersection", "Nowhere"),
            "is not an evcorridor env",
        ),
        ("[0]", "", GOOD.format(seeds="[0]", scenario="")[:60], "not valid TOML"),
    ],
)
def test_malformed_suites_are_refused(tmp_path, seeds: str, scenario: str, text: str | None, match: str) -> None:
    with pytest.raises(SuiteError, match=match):
        load_suite(write(tmp_path, seeds, scenario, text))


def test_unknown_suite_names_the_shipped_ones() -> None:
    with pytest.raises(SuiteError, match="unknown suite 'nowhere'; shipped suites: arterial, corridor"):
        load_suite("nowhere")


def test_runner_refuses_repeated_seeds() -> None:
    with pytest.raises(ValueError, match=r"seeds repeat \[1\]"):
        evaluate("EVCorridor/Intersection-v2", lambda env: None, [1, 2, 1])  # noqa: ARG005


def test_an_env_ids_track_is_found_and_an_unknown_one_refused() -> None:
    from evcorridor.evaluation.suite import SuiteError, suite_for_env

    assert suite_for_env("EVCorridor/Corridor-v2").name == "corridor"
    with pytest.raises(SuiteError, match="no shipped suite runs 'EVCorridor/Nowhere-v0'"):
        suite_for_env("EVCorridor/Nowhere-v0")
