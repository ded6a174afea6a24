"""RESCO's scenarios from the installed sumo-rl package, replayed in this core against SUMO's own figures for the
same files (SUMO 1.29, seed 0), and the city networks' first unsupported element, named."""

from __future__ import annotations

import importlib.util

import pytest

if importlib.util.find_spec("sumo_rl") is None or importlib.util.find_spec("sumolib") is None:
    pytest.skip("RESCO's scenarios need the sumo extra", allow_module_level=True)

from evcorridor.errors import ConfigError  # noqa: E402
from evcorridor.evaluation.sumo_replay import RESCO, SUMO_REFERENCE, replay, resco_dir  # noqa: E402

TOLERANCE = 0.15  # the bar for mean travel time against SUMO; here for time loss too


def test_grid4x4_replays_as_sumo_runs_it() -> None:
    # measured: 1,440 trips (SUMO 1,439), 208.2 s mean travel time (204.0: +2.1%), 99.8 s time loss (92.0: +8.5%)
    ours, sumo = replay("grid4x4"), SUMO_REFERENCE["grid4x4"]
    assert ours.loaded == 1473 and not [n for n in ours.notes if "left out" in n]  # every vehicle of the file
    assert abs(ours.finished / sumo.finished - 1) < 0.02
    assert abs(ours.mean_travel_time_s / sumo.mean_travel_time_s - 1) < TOLERANCE
    assert abs(ours.mean_time_loss_s / sumo.mean_time_loss_s - 1) < TOLERANCE


@pytest.mark.parametrize("name", ["cologne1", "ingolstadt1"])
def test_the_single_junction_cities_replay_within_the_bar(name: str) -> None:
    # measured: cologne1 55.4 s mean travel time (SUMO 60.6: -8.7%), time loss 36.6 (37.8); ingolstadt1 49.0
    # (48.6: +0.7%), 28.5 (27.6); their permissive lefts go permitted (giving way), turns at the speeds SUMO's
    # internal lanes imply; the vehicles left out need U-turns
    ours, sumo = replay(name), SUMO_REFERENCE[name]
    assert abs(ours.mean_travel_time_s / sumo.mean_travel_time_s - 1) < TOLERANCE
    left_out = sum(int(n.split()[0]) for n in ours.notes if "vehicles left out" in n)
    assert left_out < 0.12 * (ours.loaded + left_out)
    assert any("folded into the boundary road" in n for n in ours.notes)
    assert ours.finished > 0.97 * ours.loaded  # (the window's last departures finish after it)


@pytest.mark.slow  # every substep checked: about 12 s and 21 s (the cities about 5 s each)
@pytest.mark.parametrize(
    ("name", "random_phases"),
    [("grid4x4", None), ("arterial4x4", None), ("cologne1", None), ("ingolstadt1", None), ("cologne1", 0)]
    + [("cologne1", 7), ("cologne1", 28), ("ingolstadt1", 0), ("grid4x4", 0)],
)
def test_the_replays_find_nothing_under_the_safety_checker(name: str, random_phases: int | None) -> None:
    # arterial4x4 is oversaturated in SUMO too (898 of 2,484 never inserted): no agreement is claimed there;
    # random_phases: each light asked for a random phase every 5-40 s instead of its program (cologne1's seeds 7
    # and 28 found a hard stop and an entry in front of a vehicle just arrived at the network's edge)
    ours = replay(name, check=True, random_phases=random_phases)
    assert ours.findings == 0 and ours.finished > 500


@pytest.mark.parametrize(
    ("name", "why"),
    [
        ("cologne3", "node 33202549: type 'priority'"),
        ("cologne8", "node 247380547: type 'right_before_left'"),
        ("ingolstadt7", "node 1200363932: type 'priority'"),
        ("ingolstadt21", "node 1137585389: type 'priority'"),
    ],
)
def test_the_city_networks_name_what_is_not_imported_yet(name: str, why: str) -> None:
    assert (resco_dir(name) / RESCO[name].net).is_file()
    with pytest.raises(ConfigError, match=why):
        replay(name)


def test_an_unknown_scenario_is_named() -> None:
    with pytest.raises(KeyError, match="unknown RESCO scenario 'cologne2'; known: cologne1"):
        resco_dir("cologne2")
