"""Planning what-ifs: the reported effect is the paired difference recomputed here; the verdict
follows the intervals."""

from __future__ import annotations

import numpy as np

from evcorridor.controllers.actuated import ActuatedController
from evcorridor.controllers.fixed_time import FixedTimeController
from evcorridor.controllers.give_way import GiveWayController
from evcorridor.evaluation.runner import evaluate
from evcorridor.recommend import planning as P
from evcorridor.scenario.config import IntersectionConfig, NetworkConfig

ENV = "EVCorridor/Corridor-v2"
CONFIG = {"parking_zone_m": 60.0, "horizon_s": 150.0, "ev_entry_time_s": (10.0, 40.0)}


def test_the_reported_effect_is_the_paired_difference_with_and_without_the_change() -> None:
    seeds = [0, 1]
    report = P.planning_report(ENV, seeds, config=CONFIG)
    assert [w["name"] for w in report] == ["reserved-lane", "no-parking-zone"]
    for w in report:
        without = evaluate(ENV, ActuatedController.for_env, seeds, config=CONFIG)
        with_ = evaluate(ENV, ActuatedController.for_env, seeds, config={**CONFIG, **w["change"]})
        for key in P.EFFECT_METRICS:
            expected = np.mean([a[key] - b[key] for a, b in zip(with_, without, strict=True)])
            assert w["effects"][key]["paired_difference"] == expected, (w["name"], key)


def test_synchronized_pedestrian_intervals_are_measured_against_an_exclusive_interval() -> None:
    config = {**CONFIG, "parking_zone_m": 0.0, "reserved_lane": True, "pedestrian_phases": True}
    config["pedestrian_interval"] = "exclusive"
    seeds = [0, 1, 2]
    (w,) = P.planning_report(ENV, seeds, config=config)
    assert (w["name"], w["rule"], w["change"]) == (
        "synchronized-pedestrian-intervals",
        "rule 5",
        {"pedestrian_interval": "concurrent"},
    )
    without = evaluate(ENV, ActuatedController.for_env, seeds, config=config)
    with_ = evaluate(ENV, ActuatedController.for_env, seeds, config={**config, "pedestrian_interval": "concurrent"})
    for key in P.EFFECT_METRICS:
        expected = np.mean([a[key] - b[key] for a, b in zip(with_, without, strict=True)])
        assert w["effects"][key]["paired_difference"] == expected, key


def test_a_roundabout_instead_of_the_signals_is_measured_on_the_same_demand() -> None:
    config = {"lanes": 2, "demand_vph": (500.0, 350.0, 500.0, 350.0), "horizon_s": 150.0, "warmup_s": 60.0}
    seeds = [0, 1, 2]
    report = P.planning_report(P.INTERSECTION, seeds, config=config)
    assert [(w["name"], w["env_id"], w["rule"]) for w in report] == [
        ("roundabout-1-lane", P.ROUNDABOUT, "rule 3"),
        ("roundabout-2-lanes", P.ROUNDABOUT, "rule 3"),
    ]
    without = evaluate(P.INTERSECTION, FixedTimeController.for_env, seeds, config=config)
    shared = {k: v for k, v in config.items() if k != "lanes"}  # the demand and the episode, not the lanes
    for w, lanes in zip(report, (1, 2), strict=True):
        with_ = evaluate(P.ROUNDABOUT, GiveWayController.for_env, seeds, config={**shared, "lanes": lanes})
        assert [r["seed"] for r in with_] == seeds
        for key in P.EFFECT_METRICS:
            expected = np.mean([a[key] - b[key] for a, b in zip(with_, without, strict=True)])
            assert w["effects"][key]["paired_difference"] == expected, (w["name"], key)
        # a roundabout cuts everyone's delay here
        assert w["effects"]["mean_delay_s"]["ci_high"] < 0.0


def test_only_the_what_ifs_that_change_the_scenario_are_measured() -> None:
    assert P.planning_report("EVCorridor/Roundabout-v3", [0]) == []  # no design what-ifs there
    reserved = NetworkConfig.from_dict({"reserved_lane": True})
    assert [w.name for w in P.WHAT_IFS if w.applies(ENV, reserved)] == []  # reserved already, no parking to remove
    exclusive = NetworkConfig.from_dict({"pedestrian_phases": True, "pedestrian_interval": "exclusive"})
    assert [w.name for w in P.WHAT_IFS if w.applies(ENV, exclusive)] == [
        "reserved-lane",
        "synchronized-pedestrian-intervals",
    ]
    concurrent = NetworkConfig.from_dict({"pedestrian_phases": True})  # synchronized already
    assert "synchronized-pedestrian-intervals" not in [w.name for w in P.WHAT_IFS if w.applies(ENV, concurrent)]
    intersection = IntersectionConfig()
    assert [w.name for w in P.WHAT_IFS if w.applies(P.INTERSECTION, intersection)] == [
        "roundabout-1-lane",
        "roundabout-2-lanes",
    ]


def _effects(primary: tuple[float, float], other: tuple[float, float]) -> dict:
    def e(ci):
        return {"paired_difference": float(np.mean(ci)), "ci_low": ci[0], "ci_high": ci[1]}

    return {"ev_response_time_s": e(primary), "mean_delay_s": e(other), "mean_queue_veh": e((-1.0, 1.0))}


def test_a_change_is_recommended_only_when_its_interval_supports_it() -> None:
    lane = P.WHAT_IFS[0]  # primary: ambulance response time
    assert P._verdict(lane, _effects((-9.0, -2.0), (-1.0, 3.0)))["recommended"]  # noqa: SLF001
    no_gain = P._verdict(lane, _effects((-9.0, 0.5), (-1.0, 3.0)))  # noqa: SLF001
    assert not no_gain["recommended"] and "no measured gain" in no_gain["verdict"]
    costly = P._verdict(lane, _effects((-9.0, -2.0), (4.0, 9.0)))  # noqa: SLF001
    assert not costly["recommended"] and "costs mean_delay_s" in costly["verdict"]
