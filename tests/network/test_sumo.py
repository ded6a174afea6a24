"""The SUMO importer against what SUMO itself reports for the same file (read with sumolib): junctions, arms and
their headings, lanes, every connection's turn and where it leads, conflicts, the signal program; and the errors
naming what it cannot represent.

The example network is netconvert's, made once (the file is in the package):
``netconvert -n example.nod.xml -e example.edg.xml -o example.net.xml --no-turnarounds true`` (SUMO 1.29).
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

sumolib = pytest.importorskip("sumolib")

from evcorridor.errors import ConfigError  # noqa: E402
from evcorridor.network.build import build_network  # noqa: E402
from evcorridor.network.lane_graph import PERM_NORMAL  # noqa: E402
from evcorridor.network.spec import movement_name, turn_target  # noqa: E402
from evcorridor.network.sumo import EXAMPLE, SUMO_TURNS, ArmEdges, read_net, read_routes  # noqa: E402


@pytest.fixture(scope="module")
def imported():
    return read_net(EXAMPLE, permissive="protected")


@pytest.fixture(scope="module")
def sumo_net():
    return sumolib.net.readNet(str(EXAMPLE), withPrograms=True)


def _slot_of(imported, edge_id: str) -> int:
    return next(arm for (_, arm), edges in imported.arm_edges.items() if edge_id in edges.incoming + edges.outgoing)


def test_arms_lanes_and_headings_are_sumos(imported, sumo_net) -> None:
    (jn,) = imported.spec.junctions
    centre = sumo_net.getNode("C").getCoord()
    assert (jn.x_m, jn.y_m) == (centre[0], -centre[1])  # (the spec's y points south)
    for far in ("N", "E", "S", "W"):
        slot = _slot_of(imported, f"{far}_in")
        edge_in, edge_out = sumo_net.getEdge(f"{far}_in"), sumo_net.getEdge(f"{far}_out")
        arm = jn.arms[slot]
        assert (arm.lanes_in, arm.lanes_out) == (edge_in.getLaneNumber(), edge_out.getLaneNumber())
        x, y = sumo_net.getNode(far).getCoord()  # the roads are straight: the heading is the far node's bearing
        assert abs(arm.heading_deg - math.degrees(math.atan2(x - centre[0], y - centre[1])) % 360.0) < 0.5
    assert [jn.arms[s] is not None for s in range(4)] == [True] * 4
    # the west road folds node W (where one road meets one road) into one arm: both edges' lengths
    west = jn.arms[_slot_of(imported, "W_in")]
    lengths = sum(sumo_net.getEdge(e).getLength() for e in ("W2_in", "W_in"))
    assert west.to == -1 and abs(west.entry_length_m - lengths) < 1e-9
    assert imported.junction_ids == ("C",)


def test_every_connection_is_a_movement_leading_where_sumo_says(imported, sumo_net) -> None:
    net = build_network(imported.spec)
    g = net.graph
    seen = set()
    for conn in sumo_net.getNode("C").getConnections():
        a, b = _slot_of(imported, conn.getFrom().getID()), _slot_of(imported, conn.getTo().getID())
        turn = SUMO_TURNS[conn.getDirection()]
        assert turn_target(a, turn) == b, (conn.getFrom().getID(), conn.getTo().getID(), conn.getDirection())
        approach = g.approach_at(0, a)
        exit_ = int(g.exit_index[approach, turn])
        assert tuple(g.exit_junction_arm[exit_]) == (0, b)
        seen.add(movement_name(a, turn))
    assert seen == {movement_name(a, t) for a, t in imported.spec.junctions[0].movements()}  # no more, no fewer


def test_each_lane_makes_the_turns_sumos_connections_give_it(imported, sumo_net) -> None:
    g = build_network(imported.spec).graph
    for edge in sumo_net.getNode("C").getIncoming():
        a = _slot_of(imported, edge.getID())
        lanes = [lane for lane in edge.getLanes() if lane.allows("passenger")]  # SUMO counts from the curb
        for k, lane in enumerate(lanes):
            ours = g.approach_lanes[g.approach_at(0, a), len(lanes) - 1 - k]  # here from the median
            sumo_turns = {SUMO_TURNS[c.getDirection()] for c in lane.getOutgoing()}
            assert {t for t in range(3) if g.conn[ours, t] >= 0 and g.perm[g.conn[ours, t]] == PERM_NORMAL} == (
                sumo_turns
            ), (edge.getID(), k)


def test_every_road_keeps_its_own_speed_limit() -> None:
    # a 4-lane avenue at 50 km/h crossing a street at 30 km/h: each road, and the paths joining them, at its own
    import subprocess
    import tempfile
    from pathlib import Path

    sumo = pytest.importorskip("sumo", reason="netconvert comes with the sumo-compare extra")
    with tempfile.TemporaryDirectory() as folder:
        nodes = '<nodes><node id="C" x="0" y="0" type="traffic_light"/><node id="W" x="-200" y="0"/>'
        nodes += '<node id="E" x="200" y="0"/><node id="N" x="0" y="200"/><node id="S" x="0" y="-200"/></nodes>'
        roads = [("W", "C", 13.89), ("E", "C", 13.89), ("N", "C", 8.33), ("S", "C", 8.33)]
        edges = "".join(
            f'<edge id="{x}_{y}" from="{x}" to="{y}" numLanes="2" speed="{v}"/>'
            for a, b, v in roads
            for x, y in ((a, b), (b, a))
        )
        Path(folder, "n.nod.xml").write_text(nodes)
        Path(folder, "n.edg.xml").write_text(f"<edges>{edges}</edges>")
        netconvert = str(Path(sumo.SUMO_HOME) / "bin" / "netconvert")
        command = [netconvert, "-n", "n.nod.xml", "-e", "n.edg.xml", "-o", "n.net.xml", "--no-turnarounds", "true"]
        subprocess.run(command, cwd=folder, check=True, capture_output=True)
        imported = read_net(Path(folder, "n.net.xml"), permissive="yield")
    assert imported.spec.speed_limit_mps == pytest.approx(13.89)
    g = build_network(imported.spec).graph
    jn = imported.spec.junctions[0]
    for a in jn.arm_ids:
        street = "N" in imported.arm_edges[(0, a)].incoming[0] or "S" in imported.arm_edges[(0, a)].incoming[0]
        limit = 8.33 if street else 13.89
        assert jn.arms[a].speed_in_share == pytest.approx(limit / 13.89)
        np.testing.assert_allclose(g.speed[g.approach_lanes[g.approach_at(0, a), :2]], limit, rtol=1e-9)
        through = g.conn[g.approach_lanes[g.approach_at(0, a), 1], 1]
        assert g.speed[through] == pytest.approx(limit)  # (into the road opposite, at the same limit)
    assert not [n for n in imported.notes if n.startswith("speed limits")]  # (no longer one limit for all)


def test_conflicts_agree_with_sumos_foes(imported, sumo_net) -> None:
    # SUMO's junction logic (its <request> foes) against the conflicts measured on this model's paths
    net = build_network(imported.spec)
    g = net.graph
    node = sumo_net.getNode("C")
    by_movement: dict[str, list] = {}
    for conn in node.getConnections():
        a = _slot_of(imported, conn.getFrom().getID())
        by_movement.setdefault(movement_name(a, SUMO_TURNS[conn.getDirection()]), []).append(conn)

    regular = np.zeros(g.n_lanes, dtype=bool)  # the paths ordinary traffic drives (not ambulance-only or wide ones)
    regular[g.conn[g.conn >= 0]] = True

    def paths(m: str) -> np.ndarray:
        return np.flatnonzero(regular & (g.movement == net.movement_id(0, m)) & (g.perm == PERM_NORMAL))

    def ours(x: str, y: str) -> bool:
        return bool(g.conflict[np.ix_(paths(x), paths(y))].any())

    def sumos(x: str, y: str) -> bool:
        return any(
            node.areFoes(node.getLinkIndex(p), node.getLinkIndex(q)) for p in by_movement[x] for q in by_movement[y]
        )

    names = sorted(by_movement)
    disagree = [(x, y) for x in names for y in names if x[0] != y[0] and x < y and ours(x, y) != sumos(x, y)]
    assert not disagree, disagree


def test_the_signal_program_becomes_the_phase_plan(imported, sumo_net) -> None:
    (program,) = sumo_net.getTrafficLights()[0].getPrograms().values()
    greens = [p for p in program.getPhases() if "y" not in p.state]
    phases = imported.spec.junctions[0].phases
    # SUMO's green phases first, with their durations; every movement green in one of them shows 'G' on all its
    # links in SUMO's phase
    assert imported.green_s[0][: len(greens)] == tuple(float(p.duration) for p in greens)
    node = sumo_net.getNode("C")
    for phase, sumo_phase in zip(phases, greens, strict=False):
        for conn in node.getConnections():
            name = movement_name(_slot_of(imported, conn.getFrom().getID()), SUMO_TURNS[conn.getDirection()])
            assert (name in phase) == (sumo_phase.state[conn.getTLLinkIndex()] == "G"), name
    # the left turns SUMO lets go only permissively ('g') get protected phases of their own, grouped so that none
    # of SUMO's foes go together, at the duration of the phase they went in; the note says so
    assert phases[len(greens) :] == (("EL", "WL"), ("NL", "SL"))
    assert imported.green_s[0][len(greens) :] == (42.0, 42.0)
    (note,) = [n for n in imported.notes if "permissively" in n]
    assert note.startswith("traffic light C: EL, NL, SL, WL are green only permissively ('g')")
    assert build_network(imported.spec).phase_plans == (phases,)  # and the builder finds no conflict within them


def test_routes_become_entries_and_turns_and_trips_are_routed(imported) -> None:
    graph = build_network(imported.spec).graph
    demand = read_routes(EXAMPLE.with_name("example.rou.xml"), imported, graph)
    assert demand.ids == ("n_to_s", "w_to_n", "e_to_w", "s_to_e", "w_later_edge")
    entry_arm = [int(graph.approach_arm[graph.entry_approach[e]]) for e in demand.entry]
    assert entry_arm == [_slot_of(imported, e) for e in ("N_in", "W_in", "E_in", "S_in", "W_in")]
    assert demand.route[:, 0].tolist() == [1, 0, 1, 2, 1]  # N->S through, W->N left, E->W, S->E right, W->E
    assert demand.depart_s.tolist() == [0.0, 2.0, 3.0, 5.0, 6.0]
    assert set(demand.notes) == {
        "1 vehicles left out: it departs on a road out of the network (e.g. on_exit)",
        "1 vehicles left out: it makes a U-turn or a turn the junction does not have (e.g. back)",
        "1 vehicles depart on a later edge of their entry road and enter at its start (e.g. w_later_edge)",
    }
    schedule = demand.schedule(1.0, 6.0, len(graph.entry_approach))  # departures in [1, 6) s, times from 1 s
    assert schedule.count.sum() == 3 and sorted(schedule.time[np.isfinite(schedule.time)].tolist()) == [1.0, 2.0, 4.0]
    with pytest.raises(ConfigError, match="no SUMO route file at"):
        read_routes(EXAMPLE.with_name("missing.rou.xml"), imported, graph)


def test_trips_take_the_routes_sumo_drove_where_given(imported) -> None:
    # SUMO routes a trip when it departs, by the travel times it measures: its --vehroute-output says where each
    # went; those routes replace this model's free-flow routing (here s_to_e recorded going straight on)
    graph = build_network(imported.spec).graph
    demand = read_routes(EXAMPLE.with_name("example.rou.xml"), imported, graph, driven={"s_to_e": ("S_in", "N_out")})
    turn = dict(zip(demand.ids, demand.route[:, 0].tolist(), strict=True))
    assert turn["s_to_e"] == 1 and turn["e_to_w"] == 1  # through as driven; e_to_w, not recorded, routed here
    assert demand.trips == 2
    assert "1 of 2 trips take the route SUMO drove; 0 whose route this model cannot drive" in " ".join(demand.notes)
    # a recorded route it cannot drive (a U-turn): its own
    back = read_routes(EXAMPLE.with_name("example.rou.xml"), imported, graph, driven={"s_to_e": ("S_in", "S_out")})
    assert back.route[list(back.ids).index("s_to_e"), 0] == 2
    assert "0 of 2 trips take the route SUMO drove; 1 whose route" in " ".join(back.notes)
    assert read_routes(EXAMPLE.with_name("example.rou.xml"), imported, graph).route[:, 0].tolist()[3] == 2


def test_permissive_green_is_an_error_unless_asked_to_protect() -> None:
    with pytest.raises(ConfigError, match=r"traffic light C, phase 0: the left turn EL \(link 3\) has permissive"):
        read_net(EXAMPLE)
    with pytest.raises(ConfigError, match="permissive = 'sometimes'"):
        read_net(EXAMPLE, permissive="sometimes")  # type: ignore[arg-type]


def _edited(tmp_path, old: str, new: str, count: int = 1):
    text = EXAMPLE.read_text()
    assert old in text
    path = tmp_path / "edited.net.xml"
    path.write_text(text.replace(old, new, count))
    return path


def test_what_it_cannot_represent_is_named(tmp_path) -> None:
    with pytest.raises(ConfigError, match="no SUMO network at"):
        read_net(tmp_path / "missing.net.xml")
    unsignalized = _edited(tmp_path, 'id="C" type="traffic_light"', 'id="C" type="allway_stop"')
    with pytest.raises(ConfigError, match="node C: type 'allway_stop' is not imported yet"):
        read_net(unsignalized, permissive="protected")
    u_turn = _edited(tmp_path, 'linkIndex="0" dir="r"', 'linkIndex="0" dir="t"')  # (marked so, whatever its path)
    notes = read_net(u_turn, permissive="protected").notes
    assert (
        "node C: 1 U-turn connections are left out (e.g. E_in lane 0 -> N_out); routes through them are not read"
        in notes
    )
    invalid = _edited(tmp_path, 'linkIndex="0" dir="r"', 'linkIndex="0" dir="invalid"')
    with pytest.raises(ConfigError, match="node C: connection E_in lane 0 -> N_out has dir 'invalid'; only left"):
        read_net(invalid, permissive="protected")


def test_permissive_green_can_go_permitted_giving_way_as_sumo_says(sumo_net) -> None:
    imported = read_net(EXAMPLE, permissive="yield")
    (jn,) = imported.spec.junctions
    # SUMO's two green phases, nothing appended: the lefts ('g') go in them, permitted
    assert jn.phases == (("ER", "ET", "WR", "WT"), ("NR", "NT", "SR", "ST"))
    assert jn.permitted == (("EL", "WL"), ("NL", "SL")) and imported.green_s == ((42.0, 42.0),)
    graph = build_network(imported.spec).graph
    node = sumo_net.getNode("C")
    by_name = {}
    for conn in node.getConnections():
        name = movement_name(_slot_of(imported, conn.getFrom().getID()), SUMO_TURNS[conn.getDirection()])
        by_name.setdefault(name, []).append(conn)
    movements = jn.movements()
    for p, permitted in enumerate(jn.permitted):
        for name in permitted:
            a, t = movements[[movement_name(*m) for m in movements].index(name)]
            lane = graph.approach_lanes[graph.approach_at(0, a), 0]
            c = int(graph.conn[lane, t])
            ours = {
                movement_name(*movements[int(graph.movement[q] - graph.movement_start[0])])
                for q in graph.yield_idx[graph.yield_ptr[c] : graph.yield_ptr[c + 1]]
            }
            # SUMO's right of way: the phase's movements whose links forbid this one's
            theirs = {
                other
                for other in jn.phases[p]
                if any(node.forbids(x, y) for x in by_name[other] for y in by_name[name])
            }
            assert ours == theirs and theirs, (name, ours, theirs)


@pytest.mark.parametrize(("permissive", "lag_s"), [("protected", 4.5), ("yield", 4.5), ("yield", 1.0)])
def test_the_imported_network_runs_and_the_checker_finds_nothing(permissive: str, lag_s: float) -> None:
    # (lag_s 1.0: drivers taking 1 s lags against the 4.5 s the checker is told: it must find them)
    from evcorridor.network.lane_graph import KIND_APPROACH
    from evcorridor.safety.checker import SafetyMonitor
    from evcorridor.sim import kernel as K
    from evcorridor.sim.core import CoreSettings, TrafficCore
    from evcorridor.sim.demand import poisson_arrivals
    from evcorridor.sim.params import PRESETS

    imported = read_net(EXAMPLE, permissive=permissive)  # type: ignore[arg-type]
    graph = build_network(imported.spec).graph
    core = TrafficCore(graph, PRESETS["urban"], CoreSettings(permitted_gap_s=lag_s))
    demand = np.full(len(graph.entry_approach), 700.0)  # veh/h per entry
    ratios = np.array([0.3, 0.55, 0.15])  # (many lefts, against busy oncoming traffic)
    core.reset(poisson_arrivals(np.random.default_rng(0), demand, ratios, 900.0), 60.0, 0)
    monitor = SafetyMonitor(graph)
    monitor.permitted_gap_s = 4.5
    core.attach_monitor(monitor)
    monitor.start(core)
    phases = len(imported.spec.junctions[0].phases)
    approach_lanes = np.flatnonzero(graph.kind == KIND_APPROACH)
    lefts = {int(c) for c in graph.conn[approach_lanes, 0].tolist() + graph.conn_wide[approach_lanes, 0].tolist()}
    permitted_lefts = 0
    for k in range(600):
        if k % 30 == 0:
            core.request_phase(0, (k // 30) % phases)  # the plan's phases in turn
        lane0 = core.vi[K.I_LANE].copy()
        yielding = core.mov_yield.copy()
        core.advance(1.0)
        moved = (core.vi[K.I_ALIVE] == 1) & (graph.kind[lane0] == KIND_APPROACH) & (core.vi[K.I_LANE] != lane0)
        into = core.vi[K.I_LANE, np.flatnonzero(moved)]
        permitted_lefts += sum(1 for c in into.tolist() if c in lefts and yielding[graph.movement[c]])
    report = monitor.finish(core)
    if lag_s < 4.5:
        assert report.counts["failed_to_give_way"] > 0, report.summary()
        return
    assert report.findings == 0, report.summary()
    assert report.crossings > 200
    # permitted lefts find gaps in the oncoming stream (none of them inside the critical headway: the checker)
    assert (permitted_lefts > 20) == (permissive == "yield"), permitted_lefts


# a light C and, 250 m east, a priority crossroads P: the W-E road (2 lanes, priority 3) has the right of way,
# the side roads (1 lane, priority 1) give way; C's north road is one-way, into the network, and the road from C
# to P bends (a shape through (125, 35)); made by netconvert in the test
PRIORITY_NODES = """<nodes>
  <node id="C" x="0" y="0" type="traffic_light"/> <node id="P" x="250" y="0" type="priority"/>
  <node id="W" x="-200" y="0"/> <node id="E" x="450" y="0"/> <node id="CN" x="0" y="200"/>
  <node id="CS" x="0" y="-200"/> <node id="PN" x="250" y="200"/> <node id="PS" x="250" y="-200"/>
</nodes>"""
PRIORITY_ROADS = [("W", "C", 2, 3), ("C", "P", 2, 3), ("P", "E", 2, 3), ("CN", "C", 1, 1), ("CS", "C", 1, 1)]
PRIORITY_ROADS += [("PN", "P", 1, 1), ("PS", "P", 1, 1)]


@pytest.fixture(scope="module")
def priority_net(tmp_path_factory):
    import subprocess
    from pathlib import Path

    sumo = pytest.importorskip("sumo", reason="netconvert comes with the sumo-compare extra")
    folder = tmp_path_factory.mktemp("priority")
    edges = "".join(
        f'<edge id="{x}_{y}" from="{x}" to="{y}" numLanes="{n}" speed="13.89" priority="{p}"'
        + (
            ' shape="0,0 125,35 250,0"/>'
            if (x, y) == ("C", "P")
            else ' shape="250,0 125,35 0,0"/>'
            if (x, y) == ("P", "C")
            else "/>"
        )
        for a, b, n, p in PRIORITY_ROADS
        for x, y in ((a, b), (b, a))
        if (x, y) != ("C", "CN")
    )
    (folder / "p.nod.xml").write_text(PRIORITY_NODES)
    (folder / "p.edg.xml").write_text(f"<edges>{edges}</edges>")
    netconvert = str(Path(sumo.SUMO_HOME) / "bin" / "netconvert")
    command = [netconvert, "-n", "p.nod.xml", "-e", "p.edg.xml", "-o", "p.net.xml", "--no-turnarounds", "true"]
    subprocess.run(command, cwd=folder, check=True, capture_output=True)
    return folder / "p.net.xml"


def _slot_of_edge(imported, edge_id: str) -> int:
    return next(a for (_, a), e in imported.arm_edges.items() if edge_id in e.incoming)


def test_a_priority_junction_gives_way_as_sumos_junction_logic_says(priority_net) -> None:
    imported = read_net(priority_net, permissive="yield")
    assert imported.junction_ids == ("C", "P")
    light, jn = imported.spec.junctions
    assert (light.control, jn.control, imported.green_s[1]) == ("signal", "priority", ())
    north = light.arms[_slot_of_edge(imported, "CN_C")]
    assert (north.lanes_in, north.lanes_out, north.to) == (1, 0, -1)  # one-way, into the network
    node = sumolib.net.readNet(str(priority_net)).getNode("P")
    by_name: dict[str, list] = {}
    for conn in node.getConnections():
        arm = next(a for (j, a), e in imported.arm_edges.items() if j == 1 and conn.getFrom().getID() in e.incoming)
        by_name.setdefault(movement_name(arm, SUMO_TURNS[conn.getDirection()]), []).append(conn)
    minor = {m for m, _ in jn.gives_way}
    # the movements SUMO makes wait ('m') give way to some, those with the right of way ('M') to none
    assert minor == {m for m, cs in by_name.items() if any(c.getState() == "m" for c in cs)}
    assert not minor & {m for m, cs in by_name.items() if all(c.getState() == "M" for c in cs)}
    # the side roads give way to the main road's through traffic; a main-road left to the oncoming through
    assert {("NT", "ET"), ("NT", "WT"), ("ST", "ET"), ("ST", "WT"), ("EL", "WT"), ("WL", "ET")} <= set(jn.gives_way)
    assert not minor & {"ET", "WT"}  # the main road's through traffic gives way to no one
    graph = build_network(imported.spec).graph
    connectors = np.flatnonzero(graph.junction == 1)
    waiting = {
        movement_name(*jn.movements()[int(graph.movement[c] - graph.movement_start[1])])
        for c in connectors[graph.give_way[connectors]]
    }
    assert waiting == minor
    # its light's drivers enter only with room on the lane after by the lengths on it (SUMO's rule), not P's
    assert graph.junction_room_by_length.tolist() == [True, False]
    # a driver before its line there keeps behind a vehicle already on a path merging with its own (the soak's
    # cologne8 finding: one waiting inside its path 10 m before the merge); at the light too, where a permitted turn
    # merges (ingolstadt7's soak: a right turn entering 2 m behind a left turn that had taken its gap)
    merging = np.diff(graph.merge_ptr) > 0
    assert graph.merge_ahead[connectors].any()
    np.testing.assert_array_equal(graph.merge_ahead, merging)


def _monitored_core(imported, demand_vph: float, duration_s: float):
    """Return (core, monitor): the ``imported`` network loaded with Poisson demand of ``demand_vph`` per entry over
    ``duration_s`` (each approach's own turns, left:through:right 1:2:1; routes across the whole network), its safety
    monitor started."""
    from evcorridor.safety.checker import SafetyMonitor
    from evcorridor.sim.core import CoreSettings, TrafficCore
    from evcorridor.sim.demand import poisson_arrivals
    from evcorridor.sim.params import PRESETS

    graph = build_network(imported.spec).graph
    core = TrafficCore(graph, PRESETS["urban"], CoreSettings(), route_len=imported.spec.max_route_junctions)
    # (a turn an approach lacks would never find a lane and block its entry)
    ratios = np.where(graph.approach_movement >= 0, np.array([0.25, 0.5, 0.25]), 0.0)
    arrivals = poisson_arrivals(
        np.random.default_rng(0),
        np.full(len(graph.entry_approach), demand_vph),
        ratios / ratios.sum(axis=1, keepdims=True),
        duration_s,
        entry_approach=graph.entry_approach,
        next_approach=graph.next_approach,
        route_len=core.route_len,
    )
    core.reset(arrivals, 60.0, 0)
    monitor = SafetyMonitor(graph)
    core.attach_monitor(monitor)
    monitor.start(core)
    return core, monitor


def _random_phases(imported, demand_vph: float, seed: int):
    """Return the safety report of ``imported`` (one light, junction 0) under ``demand_vph`` per entry for 900 s, the
    light asked for a random phase (drawn with ``seed``) every 15 s."""
    core, monitor = _monitored_core(imported, demand_vph, 900.0)
    rng = np.random.default_rng(seed)
    for k in range(900):
        if k % 15 == 0:
            core.request_phase(0, int(rng.integers(core.graph.n_phases[0])))
        core.advance(1.0)
    return monitor.finish(core)


def test_the_priority_network_runs_and_the_checker_finds_nothing(priority_net) -> None:
    from evcorridor.network.lane_graph import KIND_APPROACH
    from evcorridor.sim import kernel as K

    core, monitor = _monitored_core(read_net(priority_net, permissive="yield"), 900.0, 900.0)  # side roads saturate
    graph = core.graph
    rng, gave_way = np.random.default_rng(1), 0
    for k in range(600):
        if k % 20 == 0:
            core.request_phase(0, int(rng.integers(graph.n_phases[0])))  # the light: random phases
        lane0 = core.vi[K.I_LANE].copy()
        core.advance(1.0)
        moved = (core.vi[K.I_ALIVE] == 1) & (graph.kind[lane0] == KIND_APPROACH) & (core.vi[K.I_LANE] != lane0)
        gave_way += int(graph.give_way[core.vi[K.I_LANE, np.flatnonzero(moved)]].sum())
    report = monitor.finish(core)
    assert report.findings == 0, report.summary()
    # (measured: 612 crossings, 60 of them giving way: routes run on from the light into P's main road, whose
    # stream leaves the side roads fewer gaps than when every route ended at its first junction)
    assert report.crossings > 250 and gave_way > 40, (report.crossings, gave_way)


def test_trips_may_start_and_end_on_a_road_between_two_junctions(priority_net, tmp_path) -> None:
    # C_P runs from the light C to the priority junction P: SUMO's trips may begin or end on it (on any edge)
    from evcorridor.safety.checker import SafetyMonitor
    from evcorridor.sim import kernel as K
    from evcorridor.sim.core import CoreSettings, TrafficCore
    from evcorridor.sim.params import PRESETS

    imported = read_net(priority_net, permissive="yield")
    graph = build_network(imported.spec).graph
    link = graph.approach_at(1, _slot_of_edge(imported, "C_P"))  # P's approach from C
    assert link in graph.entry_approach.tolist()[-2:]  # (the links' entries follow the boundary's)
    (tmp_path / "r.rou.xml").write_text(
        "<routes>"
        + "".join(
            f'<trip id="{i}" depart="{t}" from="{a}" to="{b}"/>'
            for i, t, a, b in [
                ("on_link", 0, "C_P", "P_E"),
                ("to_link", 1, "W_C", "C_P"),
                ("link_only", 2, "C_P", "C_P"),
            ]
        )
        + '<vehicle id="routed_to_link" depart="3"><route edges="W_C C_P"/></vehicle></routes>'
    )
    demand = read_routes(tmp_path / "r.rou.xml", imported, graph)
    assert demand.ids == ("on_link", "to_link", "link_only", "routed_to_link") and not demand.notes
    west = graph.approach_at(0, _slot_of_edge(imported, "W_C"))
    assert graph.entry_approach[demand.entry].tolist() == [link, west, link, west]
    lanes = graph.approach_lanes[link, : graph.approach_n[link]]
    end = float(graph.length[lanes].min()) - 3.0  # (SUMO's trip ends at its last edge's end: here before the line)
    assert demand.dest_approach.tolist() == [-1, link, link, link]
    assert demand.dest_m[1:].tolist() == pytest.approx([end] * 3)
    core = TrafficCore(
        graph, PRESETS["urban"], CoreSettings(), route_len=imported.spec.max_route_junctions, trip_records=True
    )
    core.reset(demand.schedule(0.0, 10.0, len(graph.entry_approach)), np.inf, 0)
    monitor = SafetyMonitor(graph)
    core.attach_monitor(monitor)
    monitor.start(core)
    for _ in range(120):
        core.advance(1.0)
    assert monitor.finish(core).findings == 0
    f, _ = core.trip_table()
    assert f.shape[1] == 4 and core.n_vehicles == 0  # every trip finished
    ended_on_link = np.isin(f[K.TR_LANE].astype(int), lanes)
    assert ended_on_link.sum() == 3  # the three ending on C_P left there, the other by P's east exit


def _netconvert(tmp_path, nodes: dict, edges: list[tuple[str, str, str]], priority: dict[str, int] | None = None):
    """Return the network netconvert makes of ``nodes`` (id -> x, y, type; "" for a dead end) and one-way
    ``edges`` (from, to, shape: "" for straight), two lanes each, read by the importer; ``priority``: edge id
    (``"A_B"``) -> its SUMO priority, where not netconvert's default."""
    priority = priority or {}
    import subprocess
    from pathlib import Path

    sumo = pytest.importorskip("sumo", reason="netconvert comes with the sumo-compare extra")
    (tmp_path / "s.nod.xml").write_text(
        "<nodes>"
        + "".join(
            f'<node id="{n}" x="{x}" y="{y}"' + (f' type="{t}"/>' if t else "/>") for n, (x, y, t) in nodes.items()
        )
        + "</nodes>"
    )
    (tmp_path / "s.edg.xml").write_text(
        "<edges>"
        + "".join(
            f'<edge id="{a}_{b}" from="{a}" to="{b}" numLanes="2" speed="13.89"'
            + (f' priority="{priority[f"{a}_{b}"]}"' if f"{a}_{b}" in priority else "")
            + (f' shape="{sh}"/>' if sh else "/>")
            for a, b, sh in edges
        )
        + "</edges>"
    )
    netconvert = str(Path(sumo.SUMO_HOME) / "bin" / "netconvert")
    command = [netconvert, "-n", "s.nod.xml", "-e", "s.edg.xml", "-o", "s.net.xml", "--no-turnarounds", "true"]
    subprocess.run(command, cwd=tmp_path, check=True, capture_output=True)
    return read_net(tmp_path / "s.net.xml", permissive="yield")


def test_a_divided_road_whose_carriageways_end_at_different_junctions(tmp_path) -> None:
    # the light C's east road: eastbound (2 lanes) to the priority node P, south-east, westbound (2 lanes) from the
    # priority node Q, north-east; P and Q linked, each with two more roads to the boundary; made by netconvert
    from evcorridor.network.lane_graph import KIND_APPROACH
    from evcorridor.sim import kernel as K

    nodes = {"C": (0, 0, "traffic_light"), "P": (250, -25, "priority"), "Q": (250, 25, "priority")}
    nodes |= {"W": (-200, 0, ""), "CN": (0, 200, ""), "CS": (0, -200, "")}
    nodes |= {"PS": (250, -175, ""), "PE": (450, -25, ""), "QN": (250, 175, ""), "QE": (450, 25, "")}
    roads = [("W", "C"), ("CN", "C"), ("CS", "C"), ("P", "PS"), ("P", "PE"), ("Q", "QN"), ("Q", "QE"), ("P", "Q")]
    edges = [(a, b, "") for x, y in roads for a, b in ((x, y), (y, x))] + [("C", "P", ""), ("Q", "C", "")]
    imported = _netconvert(tmp_path, nodes, edges)
    c, p, q = (imported.junction_ids.index(n) for n in "CPQ")
    east = next(a for (j, a), e in imported.arm_edges.items() if j == c and "C_P" in e.outgoing)
    arm = imported.spec.junctions[c].arms[east]
    assert (arm.to, arm.out_to, arm.lanes_in, arm.lanes_out) == (q, p, 2, 2)
    assert "Q_C" in imported.arm_edges[(c, east)].incoming
    # the two ends must agree: C's leaving lanes cannot go to Q as well (Q's road to C is one-way)
    from dataclasses import replace

    arms = list(imported.spec.junctions[c].arms)
    arms[east] = replace(arm, out_to=None)
    junctions = list(imported.spec.junctions)
    junctions[c] = replace(junctions[c], arms=tuple(arms))
    with pytest.raises(
        ConfigError, match=f"junction {c} arm E: lane counts disagree with junction {q}'s end of the road"
    ):
        replace(imported.spec, junctions=tuple(junctions)).validate()
    graph = build_network(imported.spec).graph
    into_p = graph.approach_lanes[graph.approach_at(p, imported.spec.junctions[c].out_far_arm(east)), :2]
    into_c = graph.approach_lanes[graph.approach_at(c, east), :2]
    west = graph.approach_lanes[graph.approach_at(c, (east + 2) % 4), :2]
    assert set(graph.next[graph.conn[west, 1]].tolist()) <= set(into_p.tolist())  # from the west on through to P
    # random demand on every entry, the light on random phases: the checker finds nothing, both carriageways used
    core, monitor = _monitored_core(imported, 600.0, 600.0)
    rng, used = np.random.default_rng(1), {"P": 0, "C": 0}
    for k in range(600):
        if k % 20 == 0:
            core.request_phase(c, int(rng.integers(graph.n_phases[c])))
        lane0 = core.vi[K.I_LANE].copy()
        core.advance(1.0)
        lane1 = core.vi[K.I_LANE]
        entered = (core.vi[K.I_ALIVE] == 1) & (lane1 != lane0) & (graph.kind[lane1] == KIND_APPROACH)
        used["P"] += int(np.isin(lane1[entered], into_p).sum())
        used["C"] += int(np.isin(lane1[entered], into_c).sum())
    report = monitor.finish(core)
    assert report.findings == 0, report.summary()
    assert min(used.values()) > 20, used


def test_one_way_carriageways_splayed_apart_are_one_arm(tmp_path) -> None:
    # the light C's east road is divided: C -> P leaves north-east, P -> C arrives from the south-east, 60 deg
    # apart at C (beyond ARM_SPREAD_DEG), both to the same node: one arm; P has three more roads to the boundary
    nodes = {"C": (0, 0, "traffic_light"), "P": (300, 0, "priority")}
    nodes |= {"W": (-200, 0, ""), "CN": (0, 200, ""), "CS": (0, -200, ""), "PE": (500, 0, "")}
    nodes |= {"PN": (300, 200, ""), "PS": (300, -200, "")}
    two_way = [("W", "C"), ("CN", "C"), ("CS", "C"), ("P", "PE"), ("P", "PN"), ("P", "PS")]
    edges = [(a, b, "") for x, y in two_way for a, b in ((x, y), (y, x))]
    edges += [("C", "P", "0,0 60,35 150,45 240,35 300,0"), ("P", "C", "300,0 240,-35 150,-45 60,-35 0,0")]
    imported = _netconvert(tmp_path, nodes, edges)
    c, p = (imported.junction_ids.index(n) for n in "CP")
    east = next(a for (j, a), e in imported.arm_edges.items() if j == c and "C_P" in e.outgoing)
    assert "P_C" in imported.arm_edges[(c, east)].incoming
    arm = imported.spec.junctions[c].arms[east]
    assert (arm.to, arm.lanes_in, arm.lanes_out, len(imported.spec.junctions[c].arm_ids)) == (p, 2, 2, 4)
    assert any(n.startswith("node C: one-way edges P_C (arriving") and "are one arm" in n for n in imported.notes)
    core, monitor = _monitored_core(imported, 600.0, 600.0)
    rng = np.random.default_rng(2)
    for k in range(600):
        if k % 20 == 0:
            core.request_phase(c, int(rng.integers(core.graph.n_phases[c])))
        core.advance(1.0)
    report = monitor.finish(core)
    assert report.findings == 0 and report.crossings > 300, report.summary()


def test_a_node_of_five_roads_pairs_two_one_way_roads_into_one_arm(tmp_path) -> None:
    # C has three two-way roads and two one-way ones to different dead ends about 60 deg apart: a junction has at most
    # four arms, so the two are one arm (as at cologne3's light); two one-way roads of one direction never are
    nodes = {"C": (0, 0, "traffic_light"), "W": (-200, 0, ""), "N": (0, 200, ""), "S": (0, -200, "")}
    nodes |= {"EA": (200, 93, ""), "EB": (200, -93, "")}
    edges = [(a, b, "") for x, y in (("W", "C"), ("N", "C"), ("S", "C")) for a, b in ((x, y), (y, x))]
    imported = _netconvert(tmp_path, nodes, edges + [("EA", "C", ""), ("C", "EB", "")])
    c = imported.junction_ids.index("C")
    east = next(a for (j, a), e in imported.arm_edges.items() if j == c and "C_EB" in e.outgoing)
    assert imported.arm_edges[(c, east)].incoming == ("EA_C",)
    pattern = (
        r"node C: one-way edges EA_C \(arriving, \d+ deg\) and C_EB \(leaving, \d+ deg\), \d+ deg apart, are one arm"
    )
    assert any(re.match(pattern, n) for n in imported.notes), imported.notes
    with pytest.raises(ConfigError, match="node C: 5 roads meet there; a junction has at most four"):
        _netconvert(tmp_path, nodes, edges + [("C", "EA", ""), ("C", "EB", "")])


def test_a_bent_road_is_a_curve_between_its_ends_headings(priority_net) -> None:
    imported = read_net(priority_net, permissive="yield")
    spec = imported.spec
    east = _slot_of_edge(imported, "P_C")  # C's arm towards P
    # SUMO's shape leaves C at 15.6 deg north of east (atan(35 / 125)); each end's arm points along it
    assert spec.link_bend_deg(0, east) == pytest.approx(math.degrees(math.atan2(35, 125)), abs=0.5)
    graph = build_network(spec).graph
    lane = graph.approach_lanes[graph.approach_at(1, spec.junctions[0].far_arm(east)), 0]  # C -> P, lane 0
    chord = 250.0 - 2 * 12.0  # between the two boxes, were it straight (2 lanes + curb: 11 m; skewed: more)
    assert chord < graph.length[lane] < chord * 1.1


def _joined_t(tmp_path):
    """Return the imported network of a T-junction light C (roads west, south, east) whose east road meets, 15 m
    on, priority node P (a road north, and on east): too close for two boxes; made by netconvert."""
    nodes = {"C": (0, 0, "traffic_light"), "P": (15, 0, "priority")}
    nodes |= {"W": (-200, 0, ""), "S": (0, -200, ""), "PN": (15, 200, ""), "E": (215, 0, "")}
    roads = [("W", "C"), ("S", "C"), ("C", "P"), ("P", "PN"), ("P", "E")]
    return _netconvert(tmp_path, nodes, [(a, b, "") for x, y in roads for a, b in ((x, y), (y, x))])


def test_nodes_too_close_for_two_boxes_are_one_junction_through_which_sumos_ways_lead(tmp_path) -> None:
    imported = _joined_t(tmp_path)
    assert imported.junction_ids == ("C+P",) and imported.inner_edges == {"C_P", "P_C"}
    assert "nodes C, P: one junction here (roads between them too short for two boxes; inner edges C_P, P_C)" in (
        " ".join(imported.notes)
    )
    jn = imported.spec.junctions[0]
    assert (jn.control, len(jn.arm_ids)) == ("signal", 4)
    arm_in = {e.incoming[-1]: a for (_, a), e in imported.arm_edges.items() if e.incoming}
    arm_out = {e.outgoing[0]: a for (_, a), e in imported.arm_edges.items() if e.outgoing}
    # every way SUMO has through the two nodes (from an edge into them, over the inner edges, to an edge out of them;
    # U-turns left out) is a movement from its arm into the arm of its last edge, and no other movement exists
    net = sumolib.net.readNet(str(tmp_path / "s.net.xml"))
    ways = set()
    for first in arm_in:
        todo = [net.getEdge(first)]
        while todo:
            for nxt in todo.pop().getOutgoing():
                if nxt.getID() in imported.inner_edges:
                    todo.append(nxt)
                elif nxt.getID() != "_".join(reversed(first.split("_"))):
                    ways.add((arm_in[first], arm_out[nxt.getID()]))
    assert ways == {(a, turn_target(a, t)) for a, t in jn.movements()}

    def name(f: str, t: str) -> str:
        a = arm_in[f]
        return movement_name(a, next(k for k in range(3) if turn_target(a, k) == arm_out[t]))

    # the ways that pass no signal (P's right turn north, and from its north road on east) go in every phase, giving
    # way; the left from the west gives way at P to the stream from the east green with it; the rest are C's
    free = {name("E_P", "P_PN"), name("PN_P", "P_E")}
    assert all(free <= set(allowed) for allowed in jn.permitted) and len(jn.permitted) == len(jn.phases)
    east_west = jn.phases.index(next(p for p in jn.phases if name("E_P", "C_W") in p))
    assert name("W_C", "P_PN") in jn.permitted[east_west]
    assert any(f"junction C+P, phase {east_west}: " in n and "give way inside it" in n for n in imported.notes)
    every = {m for phase in jn.phases for m in phase} | {m for allowed in jn.permitted for m in allowed}
    assert every == {movement_name(a, t) for a, t in jn.movements()}


def test_routes_drive_a_joined_junctions_inner_edges_as_its_turn(tmp_path) -> None:
    from evcorridor.network.sumo import INSIDE_JOINED

    imported = _joined_t(tmp_path)
    graph = build_network(imported.spec).graph
    (tmp_path / "r.rou.xml").write_text(
        "<routes>"
        '<vehicle id="through" depart="0"><route edges="W_C C_P P_E"/></vehicle>'
        '<vehicle id="left" depart="1"><route edges="W_C C_P P_PN"/></vehicle>'
        '<vehicle id="inside" depart="2"><route edges="C_P P_E"/></vehicle>'
        '<trip id="trip" depart="3" from="S_C" to="P_PN"/>'
        "</routes>"
    )
    demand = read_routes(tmp_path / "r.rou.xml", imported, graph)
    assert demand.ids == ("through", "left", "trip")
    assert demand.notes == (f"1 vehicles left out: {INSIDE_JOINED} (e.g. inside)",)
    arm_in = {e.incoming[-1]: a for (_, a), e in imported.arm_edges.items() if e.incoming}
    arm_out = {e.outgoing[0]: a for (_, a), e in imported.arm_edges.items() if e.outgoing}
    starts = (arm_in["W_C"], arm_in["W_C"], arm_in["S_C"])
    assert [turn_target(a, int(t)) for a, t in zip(starts, demand.route[:, 0], strict=True)] == [
        arm_out["P_E"],
        arm_out["P_PN"],
        arm_out["P_PN"],
    ]


def test_a_joined_junction_runs_and_the_checker_finds_nothing(tmp_path) -> None:
    report = _random_phases(_joined_t(tmp_path), 700.0, seed=3)
    # (measured: 323 crossings; the entries saturate, and the ways past the light give way through each change)
    assert report.findings == 0 and report.crossings > 250, report.summary()


def test_a_road_winding_between_two_junctions_follows_sumos_shape(tmp_path) -> None:
    # priority nodes P and Q 80 m apart, linked straight and by a road looping 380 m round to the west (leaving P
    # 113 deg off the line to Q: no curve between the two headings is that road), each with two boundary roads
    nodes = {"P": (0, 0, "priority"), "Q": (0, -80, "priority"), "M": (-160, -40, "priority")}
    nodes |= {"N": (0, 200, ""), "S": (0, -280, ""), "E": (200, 0, ""), "F": (200, -80, "")}
    shapes = {("P", "M"): "0,0 -60,25 -140,10 -160,-40", ("M", "Q"): "-160,-40 -140,-90 -60,-105 0,-80"}
    edges = []
    for a, b in [("N", "P"), ("P", "Q"), ("Q", "S"), ("P", "E"), ("Q", "F"), ("P", "M"), ("M", "Q")]:
        shape = shapes.get((a, b), "")
        edges += [(a, b, shape), (b, a, " ".join(reversed(shape.split())))]
    imported = _netconvert(tmp_path, nodes, edges)
    assert imported.junction_ids == ("P", "Q")
    assert (
        "the road between nodes P and Q (379 m) leaves its ends up to 113 deg off the line between them: it follows "
        "SUMO's shape"
    ) in imported.notes
    (j, a), ends = next(((j, a), e) for (j, a), e in imported.arm_edges.items() if "M_Q" in e.incoming)
    arm = imported.spec.junctions[j].arms[a]
    assert len(arm.shape) > 10 and imported.spec.junctions[arm.to].arms[imported.spec.junctions[j].far_arm(a)].shape
    graph = build_network(imported.spec).graph
    lanes = [int(ln) for ln in graph.approach_lanes[graph.approach_at(j, a)] if ln >= 0]
    # each lane as long as SUMO's road, give or take the boxes at its two ends and its offset from the centre line
    # round the loop's 270 deg (the inner lane shorter, the outer longer)
    sumo_m = sum(imported.edge_length_m[e] for e in ends.incoming)
    assert all(0.9 * sumo_m < graph.length[ln] < 1.1 * sumo_m for ln in lanes), [graph.length[ln] for ln in lanes]
    core, monitor = _monitored_core(imported, 600.0, 900.0)
    core.advance(900.0)
    report = monitor.finish(core)
    assert report.findings == 0 and report.crossings > 250, report.summary()


def _two_lights(tmp_path):
    """Return the imported network of two T-junction lights 24 m apart on one north-south road, A (a road east)
    and B (a road west), each with netconvert's program of its own: too close for two boxes; made by netconvert."""
    nodes = {"A": (0, 12, "traffic_light"), "B": (0, -12, "traffic_light")}
    nodes |= {"N": (0, 200, ""), "S": (0, -200, ""), "E": (200, 12, ""), "W": (-200, -12, "")}
    roads = [("N", "A"), ("A", "B"), ("B", "S"), ("A", "E"), ("B", "W")]
    return _netconvert(tmp_path, nodes, [(a, b, "") for x, y in roads for a, b in ((x, y), (y, x))])


def test_two_lights_joined_into_one_junction_run_their_programs_together(tmp_path) -> None:
    imported = _two_lights(tmp_path)
    assert imported.junction_ids == ("A+B",)
    jn = imported.spec.junctions[0]
    assert jn.control == "signal" and len(jn.arm_ids) == 4
    assert any(
        n.startswith("junction A+B: traffic lights A, B (cycles 90 s, 90 s) run together") for n in imported.notes
    )
    net = sumolib.net.readNet(str(tmp_path / "s.net.xml"), withPrograms=True)
    states = {
        tl.getID(): [p.state for p in next(iter(tl.getPrograms().values())).getPhases()]
        for tl in net.getTrafficLights()
    }
    # (both run 42 s green, 3 s yellow, twice: their green phases 0 and 2 go together)
    assert imported.green_s == ((42.0, 42.0),) and len(jn.phases) == 2
    arm_in = {e.incoming[-1]: a for (_, a), e in imported.arm_edges.items() if e.incoming}
    arm_out = {e.outgoing[0]: a for (_, a), e in imported.arm_edges.items() if e.outgoing}
    # each movement's ways: the light link each enters the junction by (from an edge into it, maybe over an inner
    # edge, to an edge out of it)
    entry: dict[str, set[tuple[str, int]]] = {}
    for first in arm_in:
        for c in net.getEdge(first).getOutgoing().values():
            for conn in c:
                ends = [conn.getTo()]
                if conn.getTo().getID() in imported.inner_edges:
                    ends = list(conn.getTo().getOutgoing())
                for end in ends:
                    a, b = arm_in[first], arm_out.get(end.getID())
                    if b is None or a == b:
                        continue  # (a U-turn)
                    name = movement_name(a, next(k for k in range(3) if turn_target(a, k) == b))
                    entry.setdefault(name, set()).add((conn.getTLSID(), conn.getTLLinkIndex()))
    assert set(entry) == {movement_name(a, t) for a, t in jn.movements()}
    # a movement goes in a phase where the light it enters by shows green to it, whatever the other shows (a way
    # through both does not wait between them): the east road's left turn south crosses A green and B red
    for p, k in enumerate((0, 2)):
        going = set(jn.phases[p]) | set(jn.permitted[p])
        shown = {mv: {states[tl][k][i] for tl, i in links} for mv, links in entry.items()}
        assert going == {mv for mv, chars in shown.items() if chars <= {"G", "g"}}, (p, shown)
    # random phases every 15 s at 700 vehicles/h an entry: the north and south roads' median lanes are shared by
    # the permitted left and the through movement; each left at the head of one gives way to the through cars
    # queued behind the other, and until those stood behind a waiting driver no threat (SUMO's rule) the two
    # locked the junction (measured: 136 crossings in 900 s, none after 600 s)
    report = _random_phases(imported, 700.0, seed=5)
    assert report.findings == 0 and report.crossings > 250, report.summary()


def test_a_joined_junction_of_five_roads_cuts_the_least_of_its_unsignalized_nodes_roads(tmp_path) -> None:
    # the light C (roads west, south, north) with priority node P 15 m east: P's roads east (priority 3) and north
    # (netconvert's default, -1) to priority node Q, a T of its own: C and P joined have five roads
    nodes = {"C": (0, 0, "traffic_light"), "P": (15, 0, "priority"), "Q": (15, 200, "priority")}
    nodes |= {"W": (-200, 0, ""), "S": (0, -200, ""), "N": (0, 200, ""), "E": (215, 0, "")}
    nodes |= {"QW": (-185, 200, ""), "QE": (215, 200, "")}
    roads = [("W", "C"), ("S", "C"), ("N", "C"), ("C", "P"), ("P", "E"), ("P", "Q"), ("Q", "QW"), ("Q", "QE")]
    edges = [(a, b, "") for x, y in roads for a, b in ((x, y), (y, x))]
    imported = _netconvert(tmp_path, nodes, edges, priority={"P_E": 3, "E_P": 3})
    assert imported.junction_ids == ("C+P", "Q")
    assert (
        "junction C+P: 5 roads meet there, a junction has at most four; the road of edges P_Q, Q_P (SUMO priority -1, "
        "the lowest of those at node P, which has no light) is cut off it; at node Q it is a road to the network's edge"
    ) in imported.notes
    joined, q = imported.spec.junctions
    assert len(joined.arm_ids) == 4 and all(joined.arms[a].to == -1 for a in joined.arm_ids)
    south = next(a for (j, a), e in imported.arm_edges.items() if j == 1 and "Q_P" in e.outgoing)
    arm = q.arms[south]
    assert arm.to == -1 and arm.entry_length_m == pytest.approx(imported.edge_length_m["P_Q"])
    graph = build_network(imported.spec).graph
    (tmp_path / "r.rou.xml").write_text(
        "<routes>"
        '<vehicle id="on" depart="0"><route edges="W_C C_P P_E"/></vehicle>'
        '<vehicle id="cut" depart="1"><route edges="W_C C_P P_Q Q_QE"/></vehicle>'
        '<vehicle id="from_q" depart="2"><route edges="P_Q Q_QE"/></vehicle>'
        "</routes>"
    )
    demand = read_routes(tmp_path / "r.rou.xml", imported, graph)
    assert demand.ids == ("on", "from_q")
    assert len(demand.notes) == 1 and "(e.g. cut)" in demand.notes[0]
    core, monitor = _monitored_core(imported, 700.0, 900.0)
    for k in range(900):
        if k % 20 == 0:
            core.request_phase(0, k // 20 % int(core.graph.n_phases[0]))
        core.advance(1.0)
    report = monitor.finish(core)
    assert report.findings == 0 and report.crossings > 250, report.summary()


def test_nodes_are_joined_only_within_a_junctions_reach(tmp_path) -> None:
    # priority nodes 15 m apart along one road, each with a road north: joined, they would span 90 m
    nodes = {f"P{k}": (15.0 * k, 0, "priority") for k in range(8)}
    nodes |= {f"N{k}": (15.0 * k, 200, "") for k in range(8)} | {"W": (-200, 0, ""), "E": (305, 0, "")}
    roads = [("W", "P0"), ("P7", "E")] + [(f"P{k}", f"P{k + 1}") for k in range(7)]
    roads += [(f"P{k}", f"N{k}") for k in range(8)]
    with pytest.raises(ConfigError, match=r"joining them and the nodes near would make one junction \d+ m across"):
        _netconvert(tmp_path, nodes, [(a, b, "") for x, y in roads for a, b in ((x, y), (y, x))])


def _two_way(roads: list[tuple[str, str]]) -> list[tuple[str, str, str]]:
    return [(a, b, "") for x, y in roads for a, b in ((x, y), (y, x))]


@pytest.mark.parametrize("apart_m", [3.0, 6.0])
def test_two_nodes_a_few_metres_apart_linked_by_a_stub_are_one_junction(tmp_path, apart_m: float) -> None:
    # netconvert links them by two 0.2 m edges whose lanes lie off the line between the nodes: taken from the nodes'
    # centres, the two directions of that link pointed 50-130 deg apart, two roads of a bent link (before: an error)
    nodes = {"P": (0, 0, "priority"), "Q": (apart_m, 0, "priority")}
    nodes |= {"W": (-200, 0, ""), "N": (0, 200, ""), "S": (apart_m, -200, ""), "E": (apart_m + 200, 0, "")}
    imported = _netconvert(tmp_path, nodes, _two_way([("W", "P"), ("N", "P"), ("P", "Q"), ("Q", "S"), ("Q", "E")]))
    net = sumolib.net.readNet(str(tmp_path / "s.net.xml"))
    assert net.getEdge("P_Q").getLength() < 1.0  # (the stub)
    assert imported.junction_ids == ("P+Q",) and imported.inner_edges == {"P_Q", "Q_P"}
    headings = sorted(round(arm.heading_deg) % 360 for arm in imported.spec.junctions[0].arms if arm is not None)
    assert headings == [0, 90, 180, 270]


def test_a_road_s_heading_is_taken_past_a_stub_to_a_bend(tmp_path) -> None:
    # P's road east is a 0.2 m stub to node M, where it turns north-east: the arm points along the road after M
    nodes = {"P": (0, 0, "priority"), "M": (2, 0, "priority"), "W": (-200, 0, ""), "N": (0, 200, "")}
    nodes |= {"S": (0, -200, ""), "E": (152, 150, "")}
    imported = _netconvert(tmp_path, nodes, _two_way([("W", "P"), ("N", "P"), ("S", "P"), ("P", "M"), ("M", "E")]))
    assert imported.junction_ids == ("P",)
    east = imported.spec.junctions[0].arms[1]
    assert east is not None and 40 < east.heading_deg < 60  # (north-east; the stub itself points anywhere)
    assert imported.arm_edges[(0, 1)] == ArmEdges(("E_M", "M_P"), ("P_M", "M_E"))  # (M folds into the road)


def test_a_zipper_merge_is_a_priority_junction_where_one_road_gives_way(tmp_path) -> None:
    nodes = {"Z": (0, 0, "zipper"), "A": (-200, 0, ""), "B": (-200, -60, ""), "E": (200, 0, "")}
    imported = _netconvert(tmp_path, nodes, [("A", "Z", ""), ("B", "Z", ""), ("Z", "E", "")])
    jn = imported.spec.junctions[0]
    arm_in = {e.incoming[-1]: a for (_, a), e in imported.arm_edges.items() if e.incoming}
    from_a, from_b = (movement_name(arm_in[e], jn.turns(arm_in[e])[0]) for e in ("A_Z", "B_Z"))
    # SUMO's drivers take turns; its junction logic has each give way to the other, a circle broken here
    assert jn.control == "priority" and len(jn.gives_way) == 1 and set(jn.gives_way[0]) == {from_a, from_b}
    minor, major = jn.gives_way[0]
    assert (
        f"node Z: a zipper merge, where SUMO's drivers take turns; here {minor} gives way to {major}" in imported.notes
    )
    core, monitor = _monitored_core(imported, 1200.0, 900.0)  # (two roads of two lanes into one, saturated)
    for _ in range(900):
        core.advance(1.0)
    report = monitor.finish(core)
    # (measured: 310 crossings, most from the road with priority: the minor one enters only into its gaps, where
    # SUMO's drivers would take turns)
    assert report.findings == 0 and report.crossings > 250, report.summary()


def test_a_traffic_light_without_a_program_gives_way_as_a_priority_node(tmp_path) -> None:
    nodes = {"C": (0, 0, "traffic_light"), "W": (-200, 0, ""), "E": (200, 0, ""), "S": (0, -200, "")}
    _netconvert(tmp_path, nodes, _two_way([("W", "C"), ("C", "E"), ("C", "S")]))
    path = tmp_path / "s.net.xml"
    text = re.sub(r"<tlLogic .*?</tlLogic>", "", path.read_text(), flags=re.S)  # (as a file whose program is gone)
    path.write_text(re.sub(r' tl="[^"]*" linkIndex="\d+"', "", text))
    imported = read_net(path, permissive="yield")
    assert imported.spec.junctions[0].control == "priority" and imported.green_s == ((),)
    assert "node C: a traffic light without a program for any of its links; it gives way as a priority node" in (
        imported.notes
    )
    assert imported.spec.junctions[0].gives_way  # (SUMO's junction logic: the stem gives way to the road)
