"""RESCO's scenarios from the installed sumo-rl package, replayed in this core against SUMO's own figures for the
same files (SUMO 1.29, seed 0), and the city networks' first unsupported element, named."""

from __future__ import annotations

import importlib.util

import pytest

if importlib.util.find_spec("sumo_rl") is None or importlib.util.find_spec("sumolib") is None:
    pytest.skip("RESCO's scenarios need the sumo extra", allow_module_level=True)

from evcorridor.evaluation.sumo_replay import (  # noqa: E402
    MIN_ROAD_VEHICLE_S,
    SUMO_REFERENCE,
    SUMO_REFERENCE_VERSION,
    SumoRun,
    replay,
    resco_dir,
    road_speeds,
    sumo_figures,
    sumo_run,
    sumo_same_vehicles,
)

TOLERANCE = 0.15  # the bar for mean travel time against SUMO; here for time loss too


def test_road_speeds_compare_each_road_over_its_edges() -> None:
    ours = replay("cologne1")
    assert len(ours.road_edges) == len(ours.road_speed_mps) == 4  # (its four approaches, each its SUMO edges)
    # a made-up SUMO run: the first road's edges at half its speed (one edge, the others without traffic), the
    # second's at its speed, the third with too little traffic to compare
    first, second, third = ours.road_edges[:3]
    edges = {first[-1]: (1000.0, ours.road_speed_mps[0] / 2), second[-1]: (3000.0, ours.road_speed_mps[1])}
    edges[third[-1]] = (MIN_ROAD_VEHICLE_S / 2, 1.0)
    got = road_speeds(ours, SumoRun({}, edges, {}))
    assert got.roads == 2 and got.ratios == pytest.approx((2.0, 1.0))
    assert got.within_20pct == 0.5 and got.median_ratio == pytest.approx(1.5)
    assert got.weighted_error == pytest.approx(0.25)  # (|2 - 1| x 1000 + 0 x 3000) / 4000
    assert all(s > 0 for s in ours.road_vehicle_s)


def test_road_speeds_against_sumo_on_the_grid() -> None:
    # measured: 64 of 64 roads compared, median 0.95 of SUMO's speed, all within 20%, weighted mean error 6.5%
    pytest.importorskip("sumo", reason="SUMO itself comes with the sumo-compare extra")
    got = road_speeds(replay("grid4x4"), sumo_run("grid4x4"))
    assert got.roads == 64
    assert got.within_20pct > 0.9 and got.weighted_error < 0.1


def test_grid4x4_replays_as_sumo_runs_it() -> None:
    # measured: 1,439 trips (SUMO 1,439), 213.9 s mean travel time (204.0: +4.8%), 103.4 s time loss (92.0: +12.4%)
    ours, sumo = replay("grid4x4"), SUMO_REFERENCE["grid4x4"]
    assert ours.loaded == 1473 and not [n for n in ours.notes if "left out" in n]  # every vehicle of the file
    assert abs(ours.finished / sumo.finished - 1) < 0.02
    assert abs(ours.mean_travel_time_s / sumo.mean_travel_time_s - 1) < TOLERANCE
    assert abs(ours.mean_time_loss_s / sumo.mean_time_loss_s - 1) < TOLERANCE


@pytest.mark.parametrize("name", ["cologne1", "ingolstadt1"])
def test_the_single_junction_cities_replay_within_the_bar(name: str) -> None:
    # measured: cologne1 56.8 s mean travel time (SUMO 60.6: -6.3%), time loss 33.3 (37.8); ingolstadt1 48.6
    # (48.6: -0.0%), 28.3 (27.6); their permissive lefts go permitted (giving way), turns at the speeds SUMO's
    # internal lanes imply, each road at its own limit; the vehicles left out need U-turns
    ours, sumo = replay(name), SUMO_REFERENCE[name]
    assert abs(ours.mean_travel_time_s / sumo.mean_travel_time_s - 1) < TOLERANCE
    left_out = sum(int(n.split()[0]) for n in ours.notes if "vehicles left out" in n)
    assert left_out < 0.12 * (ours.loaded + left_out)
    u_turns = sum(int(n.split()[0]) for n in ours.notes if "leaves by the road it came by (a U-turn)" in n)
    assert u_turns > 0.9 * left_out  # (nearly all of them: 179 of 184, 170 of 171)
    assert any("folded into the boundary road" in n for n in ours.notes)
    assert ours.finished > 0.97 * ours.loaded  # (the window's last departures finish after it)


def _within_the_bar_on_the_window_and_the_same_vehicles(name: str):
    """Return the replay of ``name``, asserting its mean travel time within TOLERANCE of SUMO's whole window and of
    SUMO's own for the vehicles it finished, nearly all of which finish in SUMO's window too."""
    pytest.importorskip("sumo", reason="SUMO itself comes with the sumo-compare extra")
    ours = replay(name, driven=sumo_run(name))  # (trips, if any, on the routes SUMO drove)
    assert abs(ours.mean_travel_time_s / SUMO_REFERENCE[name].mean_travel_time_s - 1) < TOLERANCE
    theirs = sumo_same_vehicles(name, ours.finished_ids)
    assert abs(ours.mean_travel_time_s / theirs.mean_travel_time_s - 1) < TOLERANCE
    assert theirs.finished > 0.97 * ours.finished  # (cologne3 2,295 of 2,297; cologne8 1,806 of 1,811)
    return ours


def test_cologne8_replays_within_the_bar_on_its_window_and_against_the_same_vehicles_in_sumo() -> None:
    # measured on the routes SUMO drove: 1,809 trips finished (SUMO 2,001), 126.0 s mean travel time against SUMO's
    # whole window 114.9 s (+9.6%) and SUMO's for the same vehicles 114.2 s (+10.4%); routed here by free-flow time
    # instead, 1,811 trips, 129.4 s (+12.6%); its roads' limits differ (2.8 to 13.9 m/s), each kept; the trips
    # starting or ending on a road inside the network are carried (before they were left out: 1,155 trips, 105.1 s)
    ours = _within_the_bar_on_the_window_and_the_same_vehicles("cologne8")
    assert ours.finished > 0.85 * SUMO_REFERENCE["cologne8"].finished
    left_out = sum(int(n.split()[0]) for n in ours.notes if "vehicles left out" in n)
    assert 0 < left_out < 200  # (79 depart on a road out of the network, 86 find no route here: stated, not hidden)
    # SUMO's routes for nearly all; those with a U-turn, which this model has not, routed here
    (routed,) = [n for n in ours.notes if "trips take the route SUMO drove" in n]
    took, trips = int(routed.split()[0]), int(routed.split()[2])
    assert trips == ours.trips and took > 0.8 * trips
    # its unsignalized junctions give way as SUMO's junction logic says (circles of right of way noted)
    assert sum("goes round in a circle" in n for n in ours.notes) == 2


@pytest.mark.slow  # about 10 s
def test_cologne3_replays_within_the_bar_with_its_close_nodes_joined() -> None:
    # measured: 2,297 trips finished (SUMO 2,813), 69.3 s mean travel time (71.2: -2.7%), SUMO's for the same vehicles
    # 70.4 s (-1.5%); its light and the three priority nodes 5-18 m around it are one junction, and so are two
    # priority nodes 11 m apart; a one-way road merging inside the joined junction enters by the road it joins
    ours = _within_the_bar_on_the_window_and_the_same_vehicles("cologne3")
    assert ours.finished > 0.75 * SUMO_REFERENCE["cologne3"].finished
    assert sum("one junction here" in n for n in ours.notes) == 2
    assert any("merges there into 319261593#12" in n for n in ours.notes)
    left_out = {n.split(": ", 1)[1].rsplit(" (e.g.", 1)[0]: int(n.split()[0]) for n in ours.notes if "left out:" in n}
    assert sum(left_out.values()) < 0.2 * SUMO_REFERENCE["cologne3"].finished, left_out  # (each reason stated)


@pytest.mark.slow  # about 15 s
def test_ingolstadt7_replays_within_the_bar_with_its_clusters_joined() -> None:
    # measured on the routes SUMO drove: 2,813 trips finished (SUMO 2,868), 138.6 s mean travel time against SUMO's
    # whole window 139.3 s (-0.6%) and SUMO's for the same vehicles 141.4 s (-2.0%); routed here by free-flow time,
    # 2,814 trips, 132.9 s (-4.7%); six joined junctions; at one light SUMO runs together two movements whose
    # paths here merge: one goes only in its other phase. Before its through paths followed their lanes'
    # headings, a left turn gave way to the through lane beside it (+20.4%), and a right turn to another
    ours = _within_the_bar_on_the_window_and_the_same_vehicles("ingolstadt7")
    assert ours.finished > 0.95 * SUMO_REFERENCE["ingolstadt7"].finished
    assert sum("one junction here" in n for n in ours.notes) == 6
    resolved = [n for n in ours.notes if "go together in SUMO's program and their paths here cross or merge" in n]
    assert len(resolved) == 1 and "only" in resolved[0]  # (the right turn's path once crossed the through one's)
    left_out = sum(int(n.split()[0]) for n in ours.notes if "vehicles left out" in n)
    assert left_out < 0.01 * ours.loaded  # (10: a dead-end spur, inside a joined junction, a road out of the network)


@pytest.mark.slow  # about 10 s
def test_arterial4x4_keeps_flowing_as_in_sumo() -> None:
    # oversaturated in SUMO too (898 of 2,484 never inserted); measured: 1,295 trips finished (SUMO 1,138), 660.0 s
    # mean travel time (822.7: -19.8%, outside the bar; docs/traffic-model.md says how the set-ups differ). Drivers
    # enter a junction only with room on the lane after it by the
    # lengths on that lane (SUMO's rule): with room behind a moving queue's last car instead, cars stuck in the
    # boxes locked the grid (933 trips finished, 433.6 s, most of the network standing at the end)
    ours, sumo = replay("arterial4x4"), SUMO_REFERENCE["arterial4x4"]
    assert ours.finished > sumo.finished
    assert abs(ours.mean_travel_time_s / sumo.mean_travel_time_s - 1) < 0.25


@pytest.mark.slow  # every substep checked: about 12 s and 21 s (the cities about 5 s each)
@pytest.mark.parametrize(
    ("name", "random_phases"),
    [("grid4x4", None), ("arterial4x4", None), ("cologne1", None), ("ingolstadt1", None), ("cologne1", 0)]
    + [("cologne1", 7), ("cologne1", 28), ("ingolstadt1", 0), ("grid4x4", 0), ("cologne8", None), ("cologne8", 0)]
    + [("cologne8", 1), ("arterial4x4", 27), ("cologne3", None), ("cologne3", 0), ("cologne3", 1)]
    + [("ingolstadt7", None), ("ingolstadt7", 0), ("ingolstadt7", 1)],
)
def test_the_replays_find_nothing_under_the_safety_checker(name: str, random_phases: int | None) -> None:
    # arterial4x4 is oversaturated in SUMO too (898 of 2,484 never inserted): no agreement is claimed there;
    # random_phases: each light asked for a random phase every 5-40 s instead of its program (cologne1's seeds 7
    # and 28 found a hard stop and an entry in front of a vehicle just arrived at the network's edge; arterial4x4's
    # seed 27 a yellow commitment short of its line at red, before the room-by-lengths rule)
    ours = replay(name, check=True, random_phases=random_phases)
    assert ours.findings == 0 and ours.finished > 500


@pytest.mark.slow  # about 45 s, SUMO's run among them
def test_ingolstadt21_replays_within_the_bar_with_what_it_needed_imported() -> None:
    # measured on the routes SUMO drove: 3,612 trips finished (SUMO 4,005), 248.9 s mean travel time against SUMO's
    # whole window 284.0 s (-12.4%) and SUMO's for the same vehicles 281.1 s (-11.4%); routed here by free-flow
    # time, 3,549 trips, 256.6 s (-9.7%). Before a driver behind one waiting at its line for another path was no
    # threat to a driver giving way (SUMO's rule), shared-lane permitted turns locked four junctions round its
    # joined pair of lights: 3,054 trips, 171 vehicles standing over 900 s at the window's end
    ours = _within_the_bar_on_the_window_and_the_same_vehicles("ingolstadt21")
    assert ours.finished > 0.85 * SUMO_REFERENCE["ingolstadt21"].finished
    # what it needed, each noted: roads winding between two junctions drawn along SUMO's shapes, two pairs of
    # lights joined into one junction each running both programs, roads cut off joined junctions of five and six
    # roads, two turning loops and an on-ramp not imported (the ramp's vehicles enter by the road it joins)
    assert sum("it follows SUMO's shape" in n for n in ours.notes) == 3
    assert sum("run together as one" in n for n in ours.notes) == 2
    assert sum("is cut off it" in n for n in ours.notes) == 4
    assert sum("on a loop from node" in n for n in ours.notes) == 2
    assert sum("depart on an on-ramp" in n for n in ours.notes) == 1


def test_an_unknown_scenario_is_named() -> None:
    with pytest.raises(KeyError, match="unknown RESCO scenario 'cologne2'; known: cologne1"):
        resco_dir("cologne2")


@pytest.mark.parametrize(
    "name",
    [
        n if n in ("cologne1", "ingolstadt1", "cologne8") else pytest.param(n, marks=pytest.mark.slow)
        for n in SUMO_REFERENCE
    ],
)
def test_the_sumo_reference_is_what_sumo_gives(name: str) -> None:
    # the figures the replay is held to are SUMO's own, run here on the same files
    pytest.importorskip("sumo", reason="SUMO itself comes with the sumo-compare extra")
    figures, version = sumo_figures(name)
    if version != SUMO_REFERENCE_VERSION:
        pytest.skip(f"SUMO {version} installed; the reference is SUMO {SUMO_REFERENCE_VERSION}'s")
    assert figures == SUMO_REFERENCE[name]


@pytest.mark.slow
def test_speed_against_sumo_is_measured_side_by_side() -> None:
    pytest.importorskip("libsumo", reason="SUMO through libsumo comes with the sumo-compare extra")
    from evcorridor.evaluation.sumo_speed import WAYS, measure, table

    (row,) = measure(["ingolstadt1"], repeats=1)
    assert set(row.runs) == set(WAYS) and all(v[0] > 0 for v in row.runs.values())
    low, high = row.ratio("core", "sumo")
    assert low == high > 1.0  # (one repeat; the core replays faster than SUMO runs, measured 4.7-5.2x)
    assert table([row]).splitlines()[2].startswith("| ingolstadt1 | ")
