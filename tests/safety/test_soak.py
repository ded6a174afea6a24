"""Random actions at maximum demand on every registered env, every substep checked.

Each case is one soak episode (:mod:`evcorridor.safety.soak`): the largest demand the env's
config allows, one of its variants (2-4 lanes, operator and raw action modes, the whole
action space or signal commands only), the ambulance entering early. The independent
checker (:mod:`evcorridor.safety.checker`) and the kernel's own counters must find nothing,
and no ``step()`` may raise. ``evcorridor soak`` runs the same episodes at length.
"""

from __future__ import annotations

import gymnasium as gym
import pytest

import evcorridor
from evcorridor.safety.soak import (
    VARIANTS,
    SoakResult,
    checked_episode,
    episode_config,
    soak,
    soak_episode,
    variant,
)

CASES = [(env_id, i) for env_id in evcorridor.ALL_IDS for i in range(len(VARIANTS[env_id]))]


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
    r = _episode(env_id, index, seed=1000 + index, horizon_s=600.0)  # twice the default episode
    assert not r.exceptions, r.exceptions[0]
    assert r.report.findings == 0, r.report.summary()


SIZES = [
    ("EVCorridor/Corridor-v2", {"junctions": 2}),
    ("EVCorridor/Corridor-v2", {"junctions": 8}),
    ("EVCorridor/Grid-v2", {"rows": 1, "cols": 2}),
    ("EVCorridor/Grid-v2", {"rows": 2, "cols": 3}),
    ("EVCorridor/Grid-v2", {"rows": 5, "cols": 5}),
    # two T-junctions facing each other; eight mixed junctions with lanes changing at every one
    (
        "EVCorridor/Arterial-v2",
        {"side_streets": ("S", "N"), "arterial_lanes": (2, 3, 2), "side_lanes": (2,), "spacing_m": (200.0,)},
    ),
    (
        "EVCorridor/Arterial-v2",
        {
            "side_streets": ("NS", "N", "S", "NS", "S", "N", "NS", "S"),
            "arterial_lanes": (3, 4, 3, 2, 3, 4, 3, 2, 3),
            "side_lanes": (2, 3, 2, 2, 3, 2, 2, 3),
            "spacing_m": (250.0,),
        },
    ),
]
SIZE_IDS = [
    "Corridor-2",
    "Corridor-8",
    "Grid-1x2",
    "Grid-2x3",
    "Grid-5x5",
    "Arterial-2-tees",
    "Arterial-8-mixed",
]


@pytest.mark.parametrize("action_mode", ["operator", "raw"])
@pytest.mark.parametrize(("env_id", "size"), SIZES, ids=SIZE_IDS)
def test_other_network_sizes_find_nothing(env_id: str, size: dict, action_mode: str) -> None:
    # the episode's variant fixes lanes and which actions; size and action mode come from here
    index = 0 if action_mode == "operator" else 2  # variants 0 and 2: 2 lanes, all actions
    result = SoakResult(env_id)
    soak_episode(env_id, index, seed=7, horizon_s=200.0, result=result, overrides={**size, "action_mode": action_mode})
    assert not result.exceptions, result.exceptions[0]
    assert result.report.findings == 0, result.report.summary()
    assert result.report.crossings >= 30


@pytest.mark.slow
@pytest.mark.parametrize(("env_id", "index"), CASES, ids=[_id(c) for c in CASES])
def test_the_coarsest_allowed_substep_finds_nothing(env_id: str, index: int) -> None:
    # simulation_frequency_hz = 2 (0.5 s substeps), the smallest the config allows
    result = SoakResult(env_id)
    soak_episode(env_id, index, 3000 + index, 300.0, result, overrides={"simulation_frequency_hz": 2})
    assert not result.exceptions, result.exceptions[0]
    assert result.report.findings == 0, result.report.summary()


def test_a_soak_names_the_episodes_with_findings_so_each_can_be_repeated(monkeypatch) -> None:
    from evcorridor.safety.checker import SafetyMonitor

    finish = SafetyMonitor.finish
    seen: list[int] = []

    def finish_with_a_finding_in_the_second(self, core):  # plant a finding in the second episode
        report = finish(self, core)
        seen.append(1)
        if len(seen) == 2:
            report.counts["overlaps"] += 1
        return report

    monkeypatch.setattr(SafetyMonitor, "finish", finish_with_a_finding_in_the_second)
    result = soak("EVCorridor/Intersection-v2", 3, first_seed=7, horizon_s=10.0)
    assert result.episodes == 3 and result.failed == [8]


def test_a_checked_episode_reports_the_step_that_raised_and_ends_there() -> None:
    class Breaks(gym.Wrapper):
        def step(self, action):
            if self.unwrapped.steps == 3:
                raise RuntimeError("controller bug")
            return self.env.step(action)

    env = Breaks(gym.make("EVCorridor/Corridor-v2", config={"horizon_s": 30}))
    episode = checked_episode(env, seed=0)
    assert episode.steps == 3 and episode.exception.startswith("step 3: action ")
    assert "RuntimeError: controller bug" in episode.exception and episode.report.findings == 0


def test_a_resco_episode_starts_later_on_only_as_late_as_its_hour_allows() -> None:
    # its "later on" variant starts 400 s into the hour (played 3 times faster: 1,200 s), or later no more than
    # the warm-up and the horizon leave room for: long soak episodes stay in the route file's demand
    env_id = "EVCorridor/RESCO-cologne1-v0"
    later = next(i for i, v in enumerate(VARIANTS[env_id]) if v.get("window_offset_s", 0.0) > 0)
    assert episode_config(env_id, later, 600.0)["window_offset_s"] == 400.0
    assert episode_config(env_id, later, 1100.0)["window_offset_s"] == 40.0  # (1,200 - 60 - 1,100)
    gym.make(env_id, config=episode_config(env_id, later, 1100.0))  # (it fits)


@pytest.mark.slow  # about 20 s
def test_a_driver_taking_its_gap_at_the_junction_before_is_given_way_to() -> None:
    # cologne3, 1,100 s: a car took its gap at 13.5 m/s at a priority junction 52 m before the next; a left turn
    # there, still able to stop, went as if it had to stop first (it counted only behind roads under 50 m)
    r = _episode("EVCorridor/RESCO-cologne3-v0", 304, seed=304, horizon_s=1100.0)
    assert not r.exceptions, r.exceptions[0]
    assert r.report.findings == 0, r.report.summary()
