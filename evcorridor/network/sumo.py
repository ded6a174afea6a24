"""Generator: a SUMO network (``.net.xml``) as a :class:`~evcorridor.network.spec.NetworkSpec`.

The importer reads the file with ``sumolib`` (the ``[sumo]`` extra), SUMO's own reader. Nodes with
three or four roads are junctions; a node where one road meets one road (it changes shape or lane
count there) folds into the road, and a dead end is the network boundary (a boundary road may be
one-way). An unsignalized node of three or more roads at the network's edge, one of its roads
one-way (every road of it but one ends at dead ends, that one leads to a traffic light: a merge or
a fork just outside the junction), folds into that junction's boundary road: its roads enter and
leave the network there, the boundary road's entry as long as its longest feeding branch (the
queue it can hold), and its right of way is not modelled (noted). Each road of a junction is an
arm at the heading it leaves the junction by (``ArmSpec.heading_deg``); the arms take the slots
N, E, S, W whose turns are SUMO's own (every connection's ``dir``: the slot of the road it leads
into is the one the turn names), or where no naming allows that (a road merging into a through
road, both ``s`` in SUMO), the naming that renames the fewest connections, each noted. A road
between two junctions leaves each along its own heading: straight, or bending between them (each
end at most ``MAX_BEND_DEG`` off the line joining the two), or, winding further off, along SUMO's
shape (``ArmSpec.shape``, noted); where its lane count changes on the way it has the arriving end's
(noted). A turning loop (a road from a node round to itself through one node of two roads) is not
imported (noted), as a road here joins two junctions. Through movements may bend by up to
``SUMO_THROUGH_BEND_DEG`` (SUMO names them straight).

Nodes whose roads between them are too short for two of this model's boxes and a car between
(``build.short_links``) are joined into one junction (:class:`_Joined`), round by round, while the joined
nodes lie within ``JOIN_WITHIN_M`` of each other: its roads are those leaving the group, its centre
the mean of its nodes', its connections SUMO's ways through them (from a lane arriving at the group,
over the edges between its nodes, to an edge leaving it), so a turn without a way does not exist
(``ArmSpec.no_turns``) and a route drives the edges between the nodes (``SumoNetwork.inner_edges``) as
that turn. At a joined light a way that passes no signal (a slip road past it) goes in every phase,
giving way, and a movement that gives way at an unsignalized node inside to another green with it is
permitted there; a one-way road from the boundary that merges inside the group into another boundary
road enters by that road (noted, its right of way not modelled); an on-ramp (a one-way road from the network's
edge merging beside another road) whose merge would join the nodes round it past ``JOIN_WITHIN_M`` is not
imported, its vehicles entering by the road it merges into (``SumoNetwork.entered_by``, noted); where more than
four roads remain, the road of
lowest SUMO priority among those leaving it at a member without a light is cut off it (from its other end a road
to the network's edge; noted, and the vehicles routed over the cut are left out). Nodes with lights of their own
joined into one junction run their programs together as one light: a phase wherever one of them changes, a
shorter cycle stretched to the longest (noted); a way through two of them goes where the light it enters by
shows green (one box: it does not wait between them), permitted where a later one's green is permissive. Each
join is noted. A joined junction's
roads leave it at the headings they leave its members by, or, where two of those lie within
``SIDE_BY_SIDE_DEG`` (a slip road beside the main road, each at a node of its own) or bend its movements
more than their names allow, at the headings from its centre. Where all the roads to join at once would
spread over more than ``JOIN_WITHIN_M`` (a box swollen by two arms at a small angle makes its neighbours
close), the shortest are joined first.

A traffic light's program becomes the junction's phase plan: a phase lists the movements all of
whose links are green, yellow and all-red phases are the transitions the core makes itself, and
the green durations are kept for a fixed-time controller. Two movements a phase runs together whose
paths here cross or merge (SUMO's lane-exact connections keep them apart, this model's lane rule does
not) are resolved, noted: the minor one gives way in that phase, or, both leading into one road, goes
only in a phase of its own it has besides. A priority or right-before-left node
becomes a priority junction (``control="priority"``): no signals, and each movement gives way to
those whose links SUMO's junction logic lets forbid one of its own (``JunctionSpec.gives_way``,
SUMO's ``<request>`` foes and responses); where those go round in a circle (each giving way to the
next, possible at right-before-left nodes) one pair is dropped, noted.

Permissive green (``g``: a turn giving way to oncoming traffic inside its phase) is imported as
``permissive`` says: ``"yield"`` makes the turn permitted in that phase
(``JunctionSpec.permitted``: green, giving way by gap acceptance to the phase's protected movements
it crosses or merges with, as SUMO's junction logic has it); ``"protected"`` lets it go only where
it is protected, and one that never is gets a protected phase appended to the cycle (with the
others compatible with it under SUMO's junction logic, at the duration of the phase it went in);
``"error"`` (the default) refuses it, naming the light, phase and link.

What the spec cannot hold raises :class:`~evcorridor.errors.ConfigError` naming the node, edge,
traffic light or phase: junctions of more than four roads (but for the cut above), other node types (``allway_stop``,
``traffic_light_unregulated``, ...), a road bending more than ``MAX_BEND_DEG`` whose two carriageways end at
different nodes, a movement green on some
of its lanes only. A ``zipper`` node is a priority junction (SUMO's drivers merge there taking turns;
here the junction logic's circle of giving way is broken, one road giving way, noted), and so is a
``traffic_light`` node whose file has no program for any of its links (noted). A road's heading at a
node is taken along the edge after a stub shorter than ``STUB_M``; the two edges of a two-way road
shorter than ``HEADING_PROBE_M`` whose headings from the node lie more than ``ARM_SPREAD_DEG`` apart
(netconvert's 0.2-3 m links between two nodes of one crossing, their lanes off the line between the
nodes) lie along the line to the node at its other end. A divided road whose two carriageways end at
different junctions is one arm whose leaving lanes go elsewhere than its arriving ones come from
(``ArmSpec.out_to``). What it approximates is listed in ``notes``: the folded edge nodes, the lanes each turn may use (SUMO's connections per lane,
``ArmSpec.lane_turns``, unless they leave a lane without a turn or a turn without a lane: then this
model's rule), the lane count of a folded road at its junction end, right on red (``s``, red here),
U-turn connections (left out). Each road keeps its own speed limit (``ArmSpec.speed_in_share``, a share
of the network's fastest; a road of several edges at their travel-time mean).

:func:`read_routes` reads a ``.rou.xml`` on an imported network: every vehicle's route (its edges)
becomes its entry and the turn it takes at each junction; a trip (``from`` and ``to`` only) is
routed at import by the shortest free-flow time on the network (SUMO routes it at departure by
the travel times it measures, so the two may differ under congestion: ``driven`` takes SUMO's
``--vehroute-output`` instead, to compare like with like). Vehicles this model cannot carry (departing or
arriving inside the network, a U-turn, a route off the imported roads) are counted in ``notes``
by reason, with an example id.

>>> net = read_net(EXAMPLE, permissive="protected")  # a skewed crossroads made by netconvert
>>> net.junction_ids, [round(net.spec.junctions[0].arms[a].heading_deg) for a in range(4)]
(('C',), [342, 84, 169, 261])
>>> net.spec.junctions[0].phases  # SUMO's two green phases, then protected phases for its permissive lefts
(('ER', 'ET', 'WR', 'WT'), ('NR', 'NT', 'SR', 'ST'), ('EL', 'WL'), ('NL', 'SL'))
>>> net.arm_edges[(0, 3)]  # the west road: two edges each way, folded at node W
ArmEdges(incoming=('W2_in', 'W_in'), outgoing=('W_out', 'W2_out'))
>>> print(net.notes[0])
traffic light C: EL, NL, SL, WL are green only permissively ('g'); each group [('EL', 'WL'), ('NL', 'SL')] gets a protected phase appended to the cycle (42 s, 42 s)
>>> permitted = read_net(EXAMPLE, permissive="yield").spec.junctions[0]
>>> permitted.phases, permitted.permitted  # SUMO's two phases, their lefts permitted
((('ER', 'ET', 'WR', 'WT'), ('NR', 'NT', 'SR', 'ST')), (('EL', 'WL'), ('NL', 'SL')))
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import re
import weakref
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from evcorridor.errors import ConfigError
from evcorridor.network.build import PhaseConflict, build_network, permitted_lanes, short_link_error, short_links
from evcorridor.network.lane_graph import LaneGraph
from evcorridor.network.spec import (
    CONTROL_PRIORITY,
    MAX_BEND_DEG,
    TURN_NAMES,
    ArmSpec,
    JunctionSpec,
    NetworkSpec,
    bearing_direction,
    check_headings,
    direction_bearing,
    gives_way_cycle,
    movement_code,
    movement_name,
    turn_target,
)
from evcorridor.sim.demand import THROUGH, V0_FACTOR_RANGE, ArrivalSchedule

SUMO_TURNS = {"l": 0, "L": 0, "s": 1, "r": 2, "R": 2}  # a connection's dir -> turn (0 left, 1 through, 2 right)
HEADING_PROBE_M = 15.0  # an arm's heading is taken this far along its road from the junction [m]
STUB_M = 1.0  # ... along the edge after an edge shorter than this, where the road goes on by one edge [m]
ARM_SPREAD_DEG = 45.0  # an arriving and a leaving edge this close in heading are one road's two directions [deg]
# ... and, where a node would otherwise have more than four roads, a one-way arriving and a one-way leaving road
# this close are one arm whose carriageways splay apart [deg]
ONE_WAY_PAIR_DEG = 75.0
JOIN_WITHIN_M = 90.0  # joined SUMO nodes lie at most this far apart (a large crossing with its slip roads) [m]
SIDE_BY_SIDE_DEG = 20.0  # a joined junction's roads this close in heading from its members: taken from its centre [deg]
JOINED_THROUGH_DEG = 30.0  # a way through a joined junction turning by at most this much goes through [deg]
PASS_THROUGH_DEG = 120.0  # a node of two roads this far apart is a bend in one road; closer, a dead end [deg]
SIGNAL_TYPES = ("traffic_light", "traffic_light_right_on_red")  # SUMO node types imported as signalized junctions
# ... as priority junctions, the right of way from SUMO's junction logic (at right-before-left nodes: the right's)
PRIORITY_TYPES = ("priority", "priority_stop", "right_before_left", "zipper")
SUMO_THROUGH_BEND_DEG = 80.0  # a through movement (SUMO's 's', as it names it) bends by at most this here [deg]
WINDING_POINTS = 40  # a winding road's shape: points along it, ends included
STRAIGHT_DEG = 2.0  # a road between two junctions may deviate this much from the line joining them [deg]
VEHICLE_CLASS = "passenger"  # lanes this class may not use (sidewalks, bike and bus lanes) are not counted
END_BEFORE_LINE_M = 3.0  # a trip ending on a road's last edge ends this far before the stop line [m]
EV_SPEED_FACTOR = 1.3  # the ambulance's desired speed over the limit, as in the built-in envs
TURN_LATERAL_ACCEL_MPS2 = 3.0  # turning speed sqrt(a * radius) where SUMO's file has no turn to learn it from [m/s2]
MIN_TURN_ANGLE_RAD = 0.3  # a path through a junction turning less than this is no turn (for its radius) [rad]
Permissive = Literal["error", "protected", "yield"]
EXAMPLE = Path(__file__).with_name("sumo_example") / "example.net.xml"  # made by netconvert: see its .nod.xml


@dataclass(frozen=True)
class ArmEdges:
    """The SUMO edges of one arm, in driving order: towards the junction, and away from it."""

    incoming: tuple[str, ...]
    outgoing: tuple[str, ...]


@dataclass(frozen=True)
class SumoNetwork:
    """An imported SUMO network: the spec, which SUMO node and edges each part came from, the traffic
    lights' green durations, and what was approximated."""

    spec: NetworkSpec
    junction_ids: tuple[str, ...]  # SUMO node id of each junction
    arm_edges: dict[tuple[int, int], ArmEdges]  # (junction, arm slot) -> its edges
    green_s: tuple[tuple[float, ...], ...]  # per junction, the green duration of each phase of its plan [s]
    notes: tuple[str, ...]  # every approximation, naming what it concerns
    edge_length_m: dict[str, float] = field(default_factory=dict, compare=False)  # every arm edge's length [m]
    inner_edges: frozenset[str] = frozenset()  # the edges inside joined junctions (a route drives them as its turn)
    # the edges of on-ramps, not imported -> the edge their vehicles enter by instead (the road the ramp merges into)
    entered_by: Mapping[str, str] = field(default_factory=dict, compare=False)


def read_net(path: str | Path, *, permissive: Permissive = "error", name: str | None = None) -> SumoNetwork:
    """Return the SUMO network at ``path`` as a spec; raises ConfigError naming anything it cannot represent,
    ImportError without sumolib (``pip install "evcorridor[sumo]"``)."""
    try:
        import sumolib
    except ImportError as err:  # pragma: no cover - the extra is installed in the test environment
        raise ImportError('reading SUMO networks needs sumolib: pip install "evcorridor[sumo]"') from err
    if permissive not in ("error", "protected", "yield"):
        raise ConfigError(f"permissive = {permissive!r}: 'error', 'protected' or 'yield'")
    if not Path(str(path)).is_file():
        raise ConfigError(f"no SUMO network at {path}")
    net = sumolib.net.readNet(str(path), withPrograms=True, withInternal=True)
    return _Importer(net, permissive, name or Path(str(path)).name).run()


@dataclass
class _Road:
    """One road of a node while importing: its heading and edges at the node, and where each direction leads."""

    bearing: float  # [deg] the road leaves the node along
    inc: Any = None  # the edge arriving at the node (None: one-way, leaving only)
    out: Any = None  # the edge leaving it
    inc_chain: list[Any] = field(default_factory=list)  # edges towards the node, in driving order
    out_chain: list[Any] = field(default_factory=list)  # edges away from it
    # the nodes the two directions reach, arriving from and leaving to (a junction or the network's edge; None: no
    # lanes that way, or a folded edge node)
    inc_end: Any = None
    out_end: Any = None
    feeders: list[list[Any]] = field(default_factory=list)  # a folded edge node's branches into inc_chain
    exits: list[list[Any]] = field(default_factory=list)  # ... and out of out_chain

    def edge(self, kind: str) -> Any:
        return self.inc if kind == "inc" else self.out


def _mean_bearing(a: float, b: float) -> float:
    """Return the bearing halfway between bearings a and b [deg]."""
    (x0, y0), (x1, y1) = bearing_direction(a), bearing_direction(b)
    return direction_bearing(_unit(x0 + x1, y0 + y1))


def _unit(dx: float, dy: float) -> tuple[float, float]:
    n = math.hypot(dx, dy)
    return (dx / n, dy / n) if n > 0 else (0.0, 0.0)


def _angle_deg(a: float, b: float) -> float:
    """The smallest angle between two bearings [deg]."""
    d = abs(a - b) % 360.0
    return min(d, 360.0 - d)


class _TooClose(Exception):
    """Roads between two junctions too short for their boxes: the SUMO nodes at their ends, and the error."""

    def __init__(self, pairs: list[tuple[str, str]], error: str, spacing: list[float]) -> None:
        super().__init__(error)
        self.pairs, self.error, self.spacing = pairs, error, spacing  # (spacing: each road's, between the centres [m])


class _Bent(Exception):
    """A joined junction's movements bend more than their names allow (``spec.check_headings``), its headings taken
    from the members its roads leave."""

    def __init__(self, nodes: frozenset[str], error: ConfigError) -> None:
        super().__init__(str(error))
        self.nodes, self.error = nodes, error


class _TooWide(ConfigError):
    """Nodes that would have to be joined spread over more than ``JOIN_WITHIN_M``: the error and those nodes."""

    def __init__(self, error: str, nodes: frozenset[str]) -> None:
        super().__init__(error)
        self.nodes = nodes


class _Cut(Exception):
    """A joined junction of more than four roads: the edges (both directions) of the road cut off it."""

    def __init__(self, edges: frozenset[str]) -> None:
        super().__init__(", ".join(sorted(edges)))
        self.edges = edges


def _lane_heading(shape: list[tuple[float, float]], last: bool) -> float:
    """Return the bearing [deg] of a lane's first (or ``last``) segment (SUMO's y points north)."""
    (x0, y0), (x1, y1) = shape[-2:] if last else shape[:2]
    return direction_bearing(_unit(x1 - x0, y0 - y1))


class _Path:
    """A way through a joined junction: SUMO's connections from a lane arriving at it to an edge leaving it, in
    driving order. It answers as one sumolib connection does (from, to, lanes, direction, traffic light)."""

    def __init__(self, conns: tuple[Any, ...]) -> None:
        self.conns = conns
        # whether each connection leaves from the lane the one before led to (no lane change on an inner edge)
        self.lane_exact = all(b.getFromLane() is a.getToLane() for a, b in itertools.pairwise(conns))

    def getFrom(self) -> Any:  # noqa: N802 (sumolib's names)
        return self.conns[0].getFrom()

    def getTo(self) -> Any:  # noqa: N802
        return self.conns[-1].getTo()

    def getFromLane(self) -> Any:  # noqa: N802
        return self.conns[0].getFromLane()

    def getToLane(self) -> Any:  # noqa: N802
        return self.conns[-1].getToLane()

    def getViaLaneID(self) -> str:  # noqa: N802 (its internal lanes are several: its turn speed is not learnt from it)
        return ""

    def getDirection(self) -> str:  # noqa: N802
        """Return the path's turn as SUMO names one (``s``, ``l``, ``r``, ``t``), from its ends' headings: a
        single connection's own."""
        if len(self.conns) == 1:
            return self.conns[0].getDirection()
        turned = _lane_heading(self.getToLane().getShape(), False) - _lane_heading(self.getFromLane().getShape(), True)
        turned = (turned + 180.0) % 360.0 - 180.0  # [-180, 180), clockwise positive: to the right
        if abs(turned) <= JOINED_THROUGH_DEG:
            return "s"
        if abs(turned) >= 180.0 - JOINED_THROUGH_DEG:
            return "t"
        return "r" if turned > 0 else "l"

    def getTLSID(self) -> str:  # noqa: N802
        return next((c.getTLSID() for c in self.conns if c.getTLSID()), "")

    def tl_links(self) -> list[tuple[str, int]]:
        """Return the traffic-light links (light, link index) of its connections."""
        return [(c.getTLSID(), c.getTLLinkIndex()) for c in self.conns if c.getTLSID()]

    def __str__(self) -> str:
        return " -> ".join([self.getFrom().getID()] + [c.getTo().getID() for c in self.conns])


_LINK_INDEX: weakref.WeakKeyDictionary[Any, dict[int, int]] = weakref.WeakKeyDictionary()
_FORBIDS: weakref.WeakKeyDictionary[Any, dict[tuple[int, int], bool]] = weakref.WeakKeyDictionary()


def _link_index(conn: Any) -> int:
    """Return SUMO connection ``conn``'s link index at its node (``Node.getLinkIndex``, which searches the node's
    lanes at every call: its table here is made once per node)."""
    node = conn.getJunction()
    table = _LINK_INDEX.get(node)
    if table is None:
        table = {id(c): node.getLinkIndex(c) for c in node.getConnections()}
        _LINK_INDEX[node] = table
    index = table.get(id(conn))
    return node.getLinkIndex(conn) if index is None else index


def _sumo_forbids(prohibitor: Any, prohibited: Any) -> bool:
    """Return whether, at their node, SUMO's junction logic lets connection ``prohibitor`` forbid ``prohibited``
    (``Node.forbids``, which finds both link indices by search: each pair's answer is kept, as an import asks again
    in every round of joins)."""
    node = prohibitor.getJunction()
    answers = _FORBIDS.setdefault(node, {})
    key = (id(prohibitor), id(prohibited))
    if key not in answers:
        answers[key] = bool(node.forbids(prohibitor, prohibited))
    return answers[key]


def _forbids_at(node: Any, prohibitor: Any, prohibited: Any) -> bool:
    """Return whether ``prohibitor`` may forbid ``prohibited`` at junction ``node``: a joined junction's ways, at a
    node they both pass, or two connections of one SUMO node."""
    return node.forbids(prohibitor, prohibited) if isinstance(node, _Joined) else _sumo_forbids(prohibitor, prohibited)


def _tl_links(conn: Any) -> list[tuple[str, int]]:
    """Return the traffic-light links (light, link index) of a connection or of a joined junction's path."""
    if isinstance(conn, _Path):
        return conn.tl_links()
    return [(conn.getTLSID(), conn.getTLLinkIndex())] if conn.getTLSID() else []


def _joint_program(tl_ids: list[str], programs: list[Any]) -> list[tuple[float, dict[tuple[str, int], str]]]:
    """Return the phases (duration [s], state of each link (light, index)) of the lights ``tl_ids`` running
    ``programs`` together from one start: a phase wherever one of them changes (one light: its own phases). A
    shorter cycle is stretched to the longest (its phases in proportion), as one junction runs one cycle."""
    cycles = [sum(float(ph.duration) for ph in prog.getPhases()) for prog in programs]
    ends = [
        [t * max(cycles) / c for t in itertools.accumulate(float(ph.duration) for ph in prog.getPhases())]
        for prog, c in zip(programs, cycles, strict=True)
    ]
    out, start = [], 0.0
    for end in sorted({round(t, 6) for e in ends for t in e}):
        state = {}
        for tl_id, prog, e in zip(tl_ids, programs, ends, strict=True):
            phase = prog.getPhases()[next(k for k, t in enumerate(e) if t > start + 1e-6)]
            state.update({(tl_id, i): ch for i, ch in enumerate(phase.state)})
        out.append((end - start, state))
        start = end
    return out


class _Joined:
    """SUMO nodes joined into one junction, because the roads between them are too short for this model's boxes
    (``build.short_links``). It answers as one sumolib node does: its roads are those that leave the group, its
    connections the ways through it (:class:`_Path`), its right of way that of the nodes on them."""

    def __init__(
        self, net: Any, ids: set[str], junctions: set[str], lanes: Any, cut: frozenset[str] = frozenset()
    ) -> None:
        self.nodes = sorted(ids)  # every SUMO node inside it: ``junctions`` and the bends of the roads between them
        self.members = [net.getNode(i) for i in self.nodes if i in junctions]
        inside = set(ids)
        self.inner = sorted(  # the edges between its nodes
            e.getID()
            for i in self.nodes
            for e in net.getNode(i).getOutgoing()
            if e.getToNode().getID() in inside and lanes(e)
        )
        inner = set(self.inner)
        nodes = [net.getNode(i) for i in self.nodes]
        # (a road cut off it, see _Importer._cut_road, is none of its roads)
        self._inc = [e for n in nodes for e in n.getIncoming() if lanes(e) and e.getID() not in inner | cut]
        self._out = [e for n in nodes for e in n.getOutgoing() if lanes(e) and e.getID() not in inner | cut]
        xs, ys = zip(*(m.getCoord() for m in self.members), strict=True)
        self._coord = (float(np.mean(xs)), float(np.mean(ys)))
        self.spread_m = max(math.dist(self._coord, m.getCoord()) for m in self.members)  # centre to furthest [m]
        self._paths = self._ways(inner, cut)

    def _ways(self, inner: set[str], cut: frozenset[str]) -> list[_Path]:
        """Return a way from each lane arriving at the group to each edge leaving it: the shortest (fewest
        connections), of those one that keeps to its lanes if any does (else it changes lanes on an inner edge)."""
        out = []
        for edge in self._inc:
            for lane in edge.getLanes():
                if not lane.allows(VEHICLE_CLASS):
                    continue
                found: dict[str, _Path] = {}
                frontier: list[tuple[Any, ...]] = [(c,) for c in lane.getOutgoing()]
                seen: set[tuple[str, str]] = set()  # (inner edge, lane) already gone on from
                while frontier:
                    later = []
                    for way in frontier:
                        to = way[-1].getTo()
                        if to.getID() in cut:
                            continue
                        if to.getID() not in inner:
                            path = _Path(way)
                            best = found.get(to.getID())
                            if best is None or (len(way), not path.lane_exact) < (len(best.conns), not best.lane_exact):
                                found[to.getID()] = path
                        elif (to.getID(), way[-1].getToLane().getID()) not in seen:
                            seen.add((to.getID(), way[-1].getToLane().getID()))
                            passed = {c.getJunction().getID() for c in way}
                            later += [
                                way + (c,)
                                for ln in to.getLanes()
                                if ln.allows(VEHICLE_CLASS)
                                for c in ln.getOutgoing()
                                if c.getDirection() != "t"
                                and c.getJunction().getID() not in passed  # (no turning back)
                            ]
                    frontier = later
                out.extend(found.values())
        return out

    def getID(self) -> str:  # noqa: N802 (sumolib's names)
        return "+".join(m.getID() for m in self.members)

    def getCoord(self) -> tuple[float, float]:  # noqa: N802 (the mean of its junction nodes')
        return self._coord

    def getType(self) -> str:  # noqa: N802
        """Return ``traffic_light`` where a light drives any of its nodes, else its nodes' type where they share one
        this importer reads (``priority``), else the first other."""
        types = [m.getType() for m in self.members]
        if any(t in SIGNAL_TYPES for t in types):
            return "traffic_light"
        other = [t for t in types if t not in PRIORITY_TYPES]
        return other[0] if other else "priority"

    def getIncoming(self) -> list[Any]:  # noqa: N802
        return self._inc

    def getOutgoing(self) -> list[Any]:  # noqa: N802
        return self._out

    def getConnections(self) -> list[_Path]:  # noqa: N802
        return self._paths

    def forbids(self, prohibitor: _Path, prohibited: _Path, unsignalized: bool = False) -> bool:
        """Return whether, at a node both ways pass (with ``unsignalized``, one without a light), SUMO's junction
        logic lets ``prohibitor``'s link forbid ``prohibited``'s."""
        return any(
            not (unsignalized and x.getTLSID()) and _sumo_forbids(x, y)
            for x, y in _at_shared_nodes(prohibitor, prohibited)
        )

    def note(self) -> str:
        """Return the note saying which nodes this junction joins."""
        return (
            f"nodes {', '.join(m.getID() for m in self.members)}: one junction here (roads between them too short for "
            f"two boxes; inner edges {', '.join(self.inner)}), {2 * self.spread_m:.0f} m across, its centre theirs"
        )


class _Importer:
    """One import: nodes to junctions, roads to arms, programs to phase plans."""

    def __init__(self, net: Any, permissive: Permissive, name: str) -> None:
        self.net, self.permissive, self.name = net, permissive, name
        self.notes: list[str] = []
        self._arm_cache: dict[str, list[_Road]] = {}
        self._u_turns: dict[str, list[str]] = {}  # node -> its U-turn connections
        self._joined_of: dict[str, _Joined] = {}  # SUMO node id -> the joined junction it is part of
        self._centred: set[frozenset[str]] = set()  # joined junctions whose roads' headings are from their centre
        self._cut: frozenset[str] = frozenset()  # edges of roads cut off joined junctions of five roads (_cut_road)
        self._cut_notes: list[str] = []  # ... and what each cut was
        self._ramps: dict[str, str] = {}  # on-ramp edges, not imported -> the edge their vehicles enter by (_on_ramps)
        self._loops: set[str] = set()  # edges of turning loops, not imported (_turning_loops)

    # ---- topology
    def _bearing(self, node: Any, edge: Any, centred: bool = False) -> float:
        """Return the bearing [deg] from ``node`` along ``edge``'s first (or, arriving, last) metres."""
        from sumolib.geomhelper import positionAtShapeOffset

        leaving = self._node(edge.getFromNode()) is node
        # (a joined junction: from the member it leaves, or with ``centred``, from its centre)
        x0, y0 = node.getCoord() if centred else (edge.getFromNode() if leaving else edge.getToNode()).getCoord()
        edge = self._past_stubs(edge, leaving)
        length = edge.getLength()
        at = min(HEADING_PROBE_M, length) if leaving else max(0.0, length - HEADING_PROBE_M)
        x, y = positionAtShapeOffset(edge.getShape(), at)
        return direction_bearing(_unit(x - x0, y0 - y))  # (SUMO's y points north, the spec's screen y south)

    def _past_stubs(self, edge: Any, leaving: bool) -> Any:
        """Return the edge a road's heading is taken along: ``edge``, or where it is a stub shorter than ``STUB_M``
        (netconvert's 0.2 m edges between two nodes of one crossing) ending at a node where the road goes on by one
        edge only, that edge (and so on)."""
        seen = {edge}
        while edge.getLength() < STUB_M:
            node = edge.getToNode() if leaving else edge.getFromNode()
            back = edge.getFromNode() if leaving else edge.getToNode()
            on = [
                e
                for e in (node.getOutgoing() if leaving else node.getIncoming())
                if self._lanes(e) and (e.getToNode() if leaving else e.getFromNode()) is not back
            ]
            if len(on) != 1 or on[0] in seen:
                break
            edge = on[0]
            seen.add(edge)
        return edge

    def _arms(self, node: Any) -> list[_Road]:
        """Return the roads of ``node``: its edges grouped by heading, at most one arriving and one leaving per
        road (a divided road's two edges may come from different nodes), clockwise from north."""
        if node.getID() in self._arm_cache:
            return self._arm_cache[node.getID()]
        if not isinstance(node, _Joined):
            roads = self._roads(node, centred=False)
        else:  # (headings from the members its roads leave; from its centre where two of those lie side by side, or
            # where they bend its movements more than their names allow: see run)
            centred = frozenset(node.nodes) in self._centred
            start = len(self.notes)
            roads = self._roads(node, centred)
            if not centred and _smallest_gap_deg(roads) < SIDE_BY_SIDE_DEG:
                del self.notes[start:]  # (the members' reading is dropped, and what it noted)
                roads = self._roads(node, centred=True)
        self._arm_cache[node.getID()] = roads
        return roads

    def _roads(self, node: Any, centred: bool) -> list[_Road]:
        """Return the roads of ``node`` (see :meth:`_arms`), headings taken from its centre if ``centred``."""
        ends = [(self._bearing(node, e, centred), "inc", e) for e in node.getIncoming() if self._lanes(e)]
        ends += [(self._bearing(node, e, centred), "out", e) for e in node.getOutgoing() if self._lanes(e)]
        ends = sorted(self._short_links_along(node, ends), key=lambda x: x[0])
        roads: list[_Road] = []
        # first the two-way roads: an arriving edge with the leaving one back to the node it comes from (the nearest in
        # heading, within ARM_SPREAD_DEG), then the rest by heading
        for bearing, _, edge in [x for x in ends if x[1] == "inc"]:
            back = [
                (_angle_deg(bearing, b), b, f)
                for b, k, f in ends
                if k == "out"
                and f.getToNode() is edge.getFromNode()
                and _angle_deg(bearing, b) <= ARM_SPREAD_DEG
                and not any(r.out is f for r in roads)
            ]
            if back:
                _, b, f = min(back, key=lambda x: x[0])
                roads.append(_Road(_mean_bearing(bearing, b), inc=edge, out=f))
        paired = {id(e) for r in roads for e in (r.inc, r.out)}
        ends = [x for x in ends if id(x[2]) not in paired]
        for bearing, kind, edge in ends:
            near = [r for r in roads if r.edge(kind) is None and _angle_deg(r.bearing, bearing) <= ARM_SPREAD_DEG]
            if near:
                road = min(near, key=lambda r: _angle_deg(r.bearing, bearing))
                road.bearing = _mean_bearing(road.bearing, bearing)
            else:
                road = _Road(bearing)
                roads.append(road)
            setattr(road, kind, edge)
        roads.sort(key=lambda r: r.bearing)
        while self._pair_one_way(node, roads, same_end=len(roads) <= 4):
            pass
        return roads

    def _short_links_along(self, node: Any, ends: list[tuple[float, str, Any]]) -> list[tuple[float, str, Any]]:
        """Return ``ends`` (bearing, kind, edge) with the two edges of each two-way road shorter than HEADING_PROBE_M
        to another node, whose bearings from ``node`` lie more than ARM_SPREAD_DEG apart (their lanes off the line
        between the nodes' centres, as netconvert draws a link of 0.2-3 m between two nodes of one crossing), both
        at the bearing of the line to that node."""
        here = node.getCoord() if not isinstance(node, _Joined) else None
        out = list(ends)
        for i, (b_in, kind, e) in enumerate(ends):
            if kind != "inc" or here is None or e.getLength() >= HEADING_PROBE_M:
                continue
            far = e.getFromNode()
            for k, (b_out, kind2, f) in enumerate(ends):
                if kind2 == "out" and f.getToNode() is far and f.getLength() < HEADING_PROBE_M:
                    if _angle_deg(b_in, b_out) > ARM_SPREAD_DEG:
                        x, y = far.getCoord()
                        line = direction_bearing(_unit(x - here[0], here[1] - y))
                        out[i], out[k] = (line, kind, e), (line, kind2, f)
        return out

    def _pair_one_way(self, node: Any, roads: list[_Road], same_end: bool) -> bool:
        """Merge the closest pair of neighbouring one-way roads, one arriving only and one leaving only, within
        ONE_WAY_PAIR_DEG into one arm (a divided road whose carriageways splay apart at ``node``, beyond
        ARM_SPREAD_DEG); with ``same_end``, only a pair whose far ends are one node. Note it and return True, or
        return False when no such pair is there."""
        n = len(roads)
        if n < 2:
            return False
        pairs = [
            (_angle_deg(a.bearing, b.bearing), a, b)
            for a, b in ((roads[i], roads[(i + 1) % n]) for i in range(n))
            if (a.inc is None) != (b.inc is None)
            and (a.out is None) != (b.out is None)
            and _angle_deg(a.bearing, b.bearing) <= ONE_WAY_PAIR_DEG
            and (not same_end or self._one_way_end(a.inc or b.inc, True) is self._one_way_end(a.out or b.out, False))
        ]
        if not pairs:
            return False
        angle, a, b = min(pairs, key=lambda p: p[0])
        inc, out = (a, b) if a.inc is not None else (b, a)
        merged = _Road(_mean_bearing(a.bearing, b.bearing), inc=inc.inc, out=out.out)
        roads[roads.index(a)] = merged
        roads.remove(b)
        roads.sort(key=lambda r: r.bearing)
        self.notes.append(
            f"node {node.getID()}: one-way edges {inc.inc.getID()} (arriving, {inc.bearing:.0f} deg) and "
            f"{out.out.getID()} (leaving, {out.bearing:.0f} deg), {angle:.0f} deg apart, are one arm (at "
            f"{merged.bearing:.0f} deg)"
            + (": both lead to the same node" if same_end else ": a junction has at most four roads")
        )
        return True

    def _one_way_end(self, edge: Any, arriving: bool) -> Any:
        """Return the node a one-way road of ``edge`` starts at (``arriving``) or ends at: followed back or on
        through nodes of one arriving and one leaving edge."""
        seen = {edge}
        while True:
            node = self._node(edge.getFromNode() if arriving else edge.getToNode())
            inc = [e for e in node.getIncoming() if self._lanes(e)]
            out = [e for e in node.getOutgoing() if self._lanes(e)]
            if len(inc) != 1 or len(out) != 1:
                return node
            edge = inc[0] if arriving else out[0]
            if edge in seen:
                return node
            seen.add(edge)

    def _follow(self, edge: Any, arriving: bool, joined: bool = True) -> tuple[list[Any], Any]:
        """Follow one direction of a junction's road from its ``edge`` (arriving: back against the traffic) through
        nodes of two roads; return its edges in driving order and the node where it ends (a junction or dead end;
        with ``joined`` False, a SUMO node even inside a joined junction)."""
        chain, e = [edge], edge
        while True:
            node = e.getFromNode() if arriving else e.getToNode()
            node = self._node(node) if joined else node  # (joined: a joined junction's node ends the road there)
            roads = self._arms(node)
            if len(roads) != 2 or _angle_deg(roads[0].bearing, roads[1].bearing) < PASS_THROUGH_DEG:
                return chain, node  # a junction, or a dead end (where a divided road turns round too)
            here = next(r for r in roads if (r.out if arriving else r.inc) is e)
            other = next(r for r in roads if r is not here)
            e = other.inc if arriving else other.out
            if e is None or e in chain:  # a one-way road begins or ends here
                return chain, node
            if arriving:
                chain.insert(0, e)
            else:
                chain.append(e)

    def _speed_share(self, chain: list[Any]) -> float:
        """Return the speed limit of a road of edges ``chain`` (their travel-time mean) as a share of the
        network's fastest (1 for no edges)."""
        if not chain:
            return 1.0
        return min(_length(chain) / _free_flow_s(chain) / self._vmax, 1.0)

    def _lanes(self, edge: Any | None) -> int:
        """Return the lanes of ``edge`` cars may use (0 for none, or for a path inside a junction)."""
        if (
            edge is None
            or edge.getFunction() == "internal"
            or edge.getID() in self._ramps
            or edge.getID() in self._loops
        ):
            return 0
        return sum(1 for lane in edge.getLanes() if lane.allows(VEHICLE_CLASS))

    # ---- the import
    def _ends_of(self, node: Any) -> set[str]:
        """Return the ids of the nodes ``node``'s roads lead to (through nodes of two roads), itself left out."""
        ends = set()
        for road in self._arms(node):
            if road.inc is not None:
                ends.add(self._follow(road.inc, True)[1].getID())
            if road.out is not None:
                ends.add(self._follow(road.out, False)[1].getID())
        return ends - {node.getID()}

    def _edge_nodes(self, candidates: list[Any]) -> dict[str, Any]:
        """Return the unsignalized nodes of three or more roads at the network's edge (every road but one leads
        to a dead end, that one to a signalized junction), by id: they fold into that junction's boundary road."""
        ids = {n.getID() for n in candidates}
        signalized = {n.getID() for n in candidates if self._signalized(n)}
        out = {}
        for node in candidates:
            if node.getID() in signalized:
                continue
            roads = self._arms(node)
            if not self._signalized(node) and all(r.inc is not None and r.out is not None for r in roads):
                continue  # (a priority junction of two-way roads is imported as one)
            inner = self._ends_of(node) & ids
            if len(inner) == 1 and inner <= signalized:
                out[node.getID()] = node
        return out

    def _branches(self, node: Any, arriving: bool, skip: Any) -> list[list[Any]]:
        """Return the chains of edges arriving at (``arriving``) or leaving folded edge node ``node``, each in
        driving order, but the one of edge ``skip`` (its road to the junction)."""
        edges = node.getIncoming() if arriving else node.getOutgoing()
        return [self._follow(e, arriving)[0] for e in edges if e is not skip and self._lanes(e)]

    def _fold_merges(self, node: _Joined, arms: list[_Road], junctions: list[Any]) -> list[_Road]:
        """Return the roads of joined junction ``node`` with each one-way road from the network's boundary that merges
        into another boundary road inside it (at a node of one leaving edge, before any other) folded into that road
        as a branch of its entry (as a folded edge node's), while more than four roads remain; each noted."""

        def boundary(end: Any) -> bool:
            return end is None or end not in junctions

        for road in [r for r in arms if r.out is None and boundary(r.inc_end) and not r.feeders]:
            if len(arms) <= 4:
                break
            merge = road.inc.getToNode()
            into = [r for r in arms if r is not road and r.inc is not None and r.inc.getToNode() is merge]
            if len([e for e in merge.getOutgoing() if self._lanes(e)]) != 1 or len(into) != 1:
                continue
            if not boundary(into[0].inc_end):
                continue
            into[0].feeders.append(road.inc_chain)
            arms = [r for r in arms if r is not road]
            self.notes.append(
                f"node {merge.getID()} (in junction {node.getID()}): one-way edge {road.inc.getID()} merges there into "
                f"{into[0].inc.getID()}; both enter the network by that road (its right of way is not modelled)"
            )
        self._arm_cache[node.getID()] = arms
        return arms

    def _turning_loops(self) -> tuple[set[str], list[str]]:
        """Return the edges of the turning loops and their notes: a node of two roads both of which lead (through
        nodes of two roads) to one other node, a road round from that node back to itself. This model's roads join
        two junctions; the loop is not imported, and its vehicles (a U-turn at its node) are left out."""
        edges: set[str] = set()
        notes = []
        for node in self.net.getNodes():
            roads = self._arms(node)
            if len(roads) != 2 or not all(r.inc is not None and r.out is not None for r in roads):
                continue
            ends, chains = set(), []
            for road in roads:
                inc, start = self._follow(road.inc, True, joined=False)
                out, end = self._follow(road.out, False, joined=False)
                ends |= {start.getID(), end.getID()}
                chains += [e.getID() for e in inc + out]
            if len(ends) == 1 and node.getID() not in ends and not set(chains) & edges:
                edges |= set(chains)
                notes.append(
                    f"node {node.getID()}: on a loop from node {next(iter(ends))} round to itself (edges "
                    f"{', '.join(sorted(chains))}), not imported: a road here joins two junctions; its vehicles are "
                    "left out"
                )
        return edges, notes

    def _on_ramps(self) -> dict[str, tuple[list[str], str, str]]:
        """Return the on-ramps by the node where each merges: its edges, the edge its vehicles enter by instead, and
        the note. An on-ramp is a one-way road from the network's edge (back through nodes of one edge in and one
        out to a node nothing arrives at) that merges, at a node without a light where it and one other road arrive
        and one road leaves, into that other road within ``SIDE_BY_SIDE_DEG`` of it. Where the box that merge needs
        (the two roads' lanes arrive side by side) would join more than ``JOIN_WITHIN_M`` of nodes round it
        (:meth:`run`), the ramp is not imported and its vehicles enter at the start of the road it merges into."""
        ramps: dict[str, tuple[list[str], str, str]] = {}
        for node in self.net.getNodes():
            inc = [e for e in node.getIncoming() if self._lanes(e)]
            out = [e for e in node.getOutgoing() if self._lanes(e)]
            if node.getType() in SIGNAL_TYPES or len(inc) != 2 or len(out) != 1:
                continue
            if any(e.getFromNode() is out[0].getToNode() for e in inc):
                continue  # (a two-way road, not a merge)
            apart = _angle_deg(*(self._bearing(node, e) for e in inc))
            if apart > SIDE_BY_SIDE_DEG:
                continue
            chains = {e.getID(): self._from_the_edge(e) for e in inc}
            ramp = [e for e in inc if chains[e.getID()]]
            if not ramp:
                continue
            edge = min(ramp, key=lambda e: (e.getPriority(), self._lanes(e), e.getID()))
            into = next(e for e in inc if e is not edge)
            ramps[node.getID()] = (
                chains[edge.getID()],
                into.getID(),
                f"node {node.getID()}: the one-way road of edges {', '.join(chains[edge.getID()])} from the network's "
                f"edge merges there into {into.getID()}, {apart:.0f} deg apart (side by side: the box it needs would "
                f"join the nodes round it): not imported; its vehicles enter by {into.getID()}, at its start",
            )
        return ramps

    def _from_the_edge(self, edge: Any) -> list[str]:
        """Return the edge ids of the one-way road ending with ``edge``, in driving order, if it begins at the
        network's edge (followed back through nodes of one edge in and one out to a node nothing arrives at); else
        []."""
        chain = [edge]
        while True:
            node = chain[0].getFromNode()
            inc = [e for e in node.getIncoming() if self._lanes(e)]
            out = [e for e in node.getOutgoing() if self._lanes(e)]
            if not inc:
                return [e.getID() for e in chain]
            if len(inc) != 1 or len(out) != 1 or inc[0] in chain or inc[0].getFromNode() is chain[0].getToNode():
                return []
            chain.insert(0, inc[0])

    def _cut_road(self, node: _Joined, arms: list[_Road]) -> None:
        """Raise _Cut with the road to cut off joined junction ``node`` of more than four roads: of those leaving it
        at a member without a light, the one of lowest SUMO priority (then fewest lanes), noted; from its other end
        it is a boundary road. Return where none is left to cut (the caller then refuses the junction)."""

        def member(road: _Road) -> Any:
            return road.inc.getToNode() if road.inc is not None else road.out.getFromNode()

        def rank(road: _Road) -> tuple[int, int, str]:
            edges = [e for e in (road.inc, road.out) if e is not None]
            return max(e.getPriority() for e in edges), sum(self._lanes(e) for e in edges), edges[0].getID()

        candidates = [r for r in arms if not self._signalized(member(r))]
        if not candidates:
            return
        road = min(candidates, key=rank)
        edges = frozenset(e.getID() for e in (road.inc, road.out) if e is not None)
        if edges <= self._cut:
            return
        end = road.inc_end if road.inc is not None else road.out_end
        self._cut_notes.append(
            f"junction {node.getID()}: {len(arms)} roads meet there, a junction has at most four; the road of edges "
            f"{', '.join(sorted(edges))} (SUMO priority {rank(road)[0]}, the lowest of those at node "
            f"{member(road).getID()}, which has no light) is cut off it"
            + (f"; at node {end.getID()} it is a road to the network's edge" if end is not None else "")
        )
        raise _Cut(edges)

    def _signalized(self, node: Any) -> bool:
        """Return whether ``node`` is a traffic light driving some of its links (a ``traffic_light`` node whose file
        has no program for any of them gives way as SUMO's junction logic says, as a priority node does: noted)."""
        if node.getType() not in SIGNAL_TYPES:
            return False
        if any(c.getTLSID() for c in node.getConnections()):
            return True
        note = f"node {node.getID()}: a traffic light without a program for any of its links; it gives way as a priority node"
        if note not in self.notes:
            self.notes.append(note)
        return False

    def _node(self, node: Any) -> Any:
        """Return the junction SUMO node ``node`` is part of: its joined junction, else itself."""
        return self._joined_of.get(node.getID(), node)

    def run(self) -> SumoNetwork:
        """Return the imported network; raises ConfigError naming the first thing it cannot represent. Nodes whose
        roads between them are too short for two boxes are joined into one junction, round by round."""
        self._loops, loop_notes = self._turning_loops()
        self._arm_cache = {}
        ramps = self._on_ramps()  # (node -> its ramp's edges, the edge they enter by, the note: where needed)
        applied: list[str] = []
        while True:
            try:
                return self._rounds(loop_notes + [ramps[n][2] for n in applied])
            except _TooWide as wide:
                near = [n for n in sorted(ramps) if n in wide.nodes and n not in applied]
                if not near:
                    raise
                # (the ramp's merge swells the boxes round it past joining: without it, from the start)
                applied.append(near[0])
                self._ramps.update(dict.fromkeys(ramps[near[0]][0], ramps[near[0]][1]))
                self._arm_cache, self._cut, self._cut_notes, self._centred = {}, frozenset(), [], set()
                self._joined_of = {}

    def _rounds(self, notes: list[str]) -> SumoNetwork:
        """Return the imported network, joining nodes round by round (see :meth:`run`), ``notes`` first among the
        cuts'; raises _TooWide where a join would spread too far."""
        self._cut_notes.extend(notes)
        candidates = [n for n in self.net.getNodes() if len(self._arms(n)) >= 3]
        self._folded = self._edge_nodes(candidates)
        groups: list[set[str]] = []
        while True:
            self.notes, self._arm_cache, self._u_turns = [], {}, {}
            self._joined_of = {}
            for group in groups:
                joined = _Joined(self.net, group, {n.getID() for n in candidates}, self._lanes, self._cut)
                self._joined_of.update(dict.fromkeys(joined.nodes, joined))
            try:
                return self._import(candidates)
            except _Cut as cut:  # (then imported again without it)
                self._cut |= cut.edges
            except _Bent as bent:  # (its headings from its centre, once)
                if bent.nodes in self._centred:
                    raise bent.error from None
                self._centred.add(bent.nodes)
            except _TooClose as close:
                try:
                    groups = self._join(groups, close)
                except ConfigError:
                    # too wide at once (a box swollen by arms at a small angle makes its neighbours too close):
                    # the shortest roads first
                    first = min(close.spacing)
                    shortest = [p for p, d in zip(close.pairs, close.spacing, strict=True) if d <= first + 1e-6]
                    if len(shortest) < len(close.pairs):
                        try:
                            groups = self._join(groups, _TooClose(shortest, close.error, [first] * len(shortest)))
                            continue
                        except ConfigError:
                            pass
                    raise

    def _join(self, groups: list[set[str]], close: _TooClose) -> list[set[str]]:
        """Return ``groups`` (sets of SUMO node ids, each one junction) with the nodes of each road ``close`` names
        joined, and the nodes between them; raises its error where the joined nodes would spread over more than
        ``JOIN_WITHIN_M``."""
        out = [set(g) for g in groups]
        for a, b in close.pairs:
            ids = {a, b} | set(self._between(a, b))
            touching = [g for g in out if g & ids]
            merged = ids.union(*touching)
            out = [g for g in out if not g & ids] + [merged]
            members = [n for n in (self.net.getNode(i) for i in merged) if len(self._arms(n)) >= 3]
            spread = max((math.dist(m.getCoord(), n.getCoord()) for m in members for n in members), default=0.0)
            if spread > JOIN_WITHIN_M:
                raise _TooWide(
                    f"{close.error} (joining them and the nodes near would make one junction {spread:.0f} m across; "
                    f"at most {JOIN_WITHIN_M:.0f} m)",
                    frozenset(merged),
                )
        return out

    def _between(self, a: str, b: str) -> list[str]:
        """Return the ids of the nodes along the roads from SUMO node ``a`` to ``b`` and back (nodes of two roads:
        bends, changes of lane count), which a join of ``a`` and ``b`` takes in too."""
        out = []
        for start, end in ((a, b), (b, a)):
            for edge in self.net.getNode(start).getOutgoing():
                if not self._lanes(edge):
                    continue
                chain, node = self._follow(edge, False, joined=False)
                if node.getID() == end:
                    out.extend(e.getToNode().getID() for e in chain[:-1])
        return out

    def _import(self, candidates: list[Any]) -> SumoNetwork:
        """Return the imported network with the joins of this round; raises _TooClose with the roads too short."""
        junctions = list(dict.fromkeys(self._node(n) for n in candidates))
        junctions = [n for n in junctions if len(self._arms(n)) >= 3 and n.getID() not in self._folded]
        if not junctions:
            raise ConfigError(f"{self.name}: no node joins three or more roads: there is no junction to import")
        for joined in dict.fromkeys(self._joined_of.values()):
            self.notes.append(joined.note())
        self.notes.extend(self._cut_notes)
        for node_id, node in sorted(self._folded.items()):
            self.notes.append(
                f"node {node_id} ({node.getType()}, {len(self._arms(node))} roads, at the network's edge): folded into "
                "the boundary road it joins; its roads enter and leave there, its right of way is not modelled"
            )
        index = {n.getID(): j for j, n in enumerate(junctions)}
        arms_of: list[list[_Road]] = []
        for node in junctions:
            arms = self._arms(node)
            if node.getType() not in SIGNAL_TYPES + PRIORITY_TYPES:
                raise ConfigError(
                    f"node {node.getID()}: type {node.getType()!r} is not imported yet; traffic-light and priority "
                    "junctions are"
                )
            for road in arms:
                inc_end = out_end = None
                if road.inc is not None:
                    road.inc_chain, inc_end = self._follow(road.inc, True)
                    if inc_end.getID() in self._folded:  # its branches feed the boundary entry
                        road.feeders = self._branches(inc_end, True, road.inc_chain[0])
                if road.out is not None:
                    road.out_chain, out_end = self._follow(road.out, False)
                    if out_end.getID() in self._folded:
                        road.exits = self._branches(out_end, False, road.out_chain[-1])
                # (a road cut off a joined junction ends at the network's edge there)
                road.inc_end, road.out_end = (
                    n
                    if n is not None and n.getID() not in self._folded and not {e.getID() for e in chain} & self._cut
                    else None
                    for n, chain in ((inc_end, road.inc_chain), (out_end, road.out_chain))
                )
            if len(arms) > 4 and isinstance(node, _Joined):
                arms = self._fold_merges(node, arms, junctions)
                if len(arms) > 4:
                    self._cut_road(node, arms)
            if len(arms) > 4:
                raise ConfigError(f"node {node.getID()}: {len(arms)} roads meet there; a junction has at most four")
            arms_of.append(arms)
        turns_of = [self._turns(node, arms) for node, arms in zip(junctions, arms_of, strict=True)]
        slots = [self._slots(node, arms, turns) for node, arms, turns in zip(junctions, arms_of, turns_of, strict=True)]
        # (each connection's turn as its slots name it: SUMO's, but where no naming could keep it)
        turns_of = [
            [(a, b, _slot_turn(s[a], s[b]), c) for a, b, _, c in turns]
            for turns, s in zip(turns_of, slots, strict=True)
        ]
        # each road at its own limit, a share of the fastest (a road of several edges: their travel-time mean)
        vmax = max(e.getSpeed() for arms in arms_of for arm in arms for e in arm.inc_chain + arm.out_chain)
        self._vmax = vmax
        specs, arm_edges, greens = [], {}, []
        for j, (node, arms) in enumerate(zip(junctions, arms_of, strict=True)):
            arm_specs: list[ArmSpec | None] = [None] * 4
            for arm, slot in zip(arms, slots[j], strict=True):
                arm_specs[slot] = self._arm_spec(node, arm, index, slot, arms_of, slots)
                arm_edges[(j, slot)] = ArmEdges(
                    tuple(e.getID() for chain in arm.feeders for e in chain) + tuple(e.getID() for e in arm.inc_chain),
                    tuple(e.getID() for e in arm.out_chain) + tuple(e.getID() for chain in arm.exits for e in chain),
                )
            x, y = node.getCoord()
            jn = JunctionSpec(x, -y, tuple(arm_specs))  # type: ignore[arg-type]
            jn = self._lane_turns(node, turns_of[j], slots[j], jn)
            if not self._signalized(node):
                pairs = self._right_of_way(node, turns_of[j], slots[j])
                specs.append(JunctionSpec(x, -y, jn.arms, control=CONTROL_PRIORITY, gives_way=pairs))
                greens.append(())
                continue
            plan, permitted, green = self._program(node, turns_of[j], slots[j])
            specs.append(JunctionSpec(x, -y, jn.arms, plan, permitted=permitted))
            greens.append(green)
        for node_id, names in self._u_turns.items():
            self.notes.append(
                f"node {node_id}: {len(names)} U-turn connections are left out (e.g. {names[0]}); "
                "routes through them are not read"
            )
        specs = self._match_link_lanes(specs, junctions)
        spec = NetworkSpec(
            tuple(specs),
            vmax,
            self._turn_lateral_accel(junctions),
            EV_SPEED_FACTOR,
            max_route_junctions=len(specs) + 2,
            name=self.name,
            exit_room_by_length=True,  # (SUMO's drivers do not enter a junction they could not leave)
            curved_through_paths=True,  # (SUMO's through lanes inside a junction follow the lanes they join)
            inner_entries=True,  # (SUMO's trips may begin on any edge, between junctions too)
            through_bend_deg=SUMO_THROUGH_BEND_DEG,
        )

        def named(message: str) -> str:  # (each junction named by its SUMO node too)
            return re.sub(
                r"junction (\d+)", lambda m: f"junction {m[1]} (node {junctions[int(m[1])].getID()})", message
            )

        short = short_links(spec)  # (before the geometry is checked: once joined, close nodes' roads may fit)
        if short:  # (joined in the next round: the road's two end nodes, as SUMO has them)
            message = f"{self.name}: {named(short_link_error(short[0]))}"
            ends = [arm_edges[(j, a)] for j, a, *_ in short]
            # (the road short_links measures leads to the junction the arm's arriving lanes come from, if any)
            pairs = [
                (
                    self.net.getEdge(e.incoming[-1]).getToNode().getID(),
                    self.net.getEdge(e.incoming[0]).getFromNode().getID(),
                )
                if e.incoming
                else (
                    self.net.getEdge(e.outgoing[0]).getFromNode().getID(),
                    self.net.getEdge(e.outgoing[-1]).getToNode().getID(),
                )
                for e in ends
            ]
            raise _TooClose(pairs, message, [d for *_, d, _ in short])
        for j, node in enumerate(junctions):  # (a joined junction whose turns bend more than the built-in networks'
            # allow takes its headings from its centre, once; then a through movement may bend as far as SUMO's do)
            if isinstance(node, _Joined) and frozenset(node.nodes) not in self._centred and spec.junctions[j].skewed:
                try:
                    check_headings(f"junction {j}", spec.junctions[j])
                except ConfigError as err:
                    raise _Bent(frozenset(node.nodes), ConfigError(f"{self.name}: {named(str(err))}")) from err
        try:
            spec.validate()
        except ConfigError as err:
            error = ConfigError(f"{self.name}: {named(str(err))}")
            where = re.match(r"junction (\d+): movement", str(err))
            if where and isinstance(junctions[int(where[1])], _Joined):
                raise _Bent(frozenset(junctions[int(where[1])].nodes), error) from err
            raise error from err
        spec = self._give_way_where_paths_meet(spec, junctions, turns_of, slots)
        lengths = {
            e: self.net.getEdge(e).getLength() for ends in arm_edges.values() for e in ends.incoming + ends.outgoing
        }
        inner = frozenset(e for n in junctions if isinstance(n, _Joined) for e in n.inner)
        return SumoNetwork(
            spec,
            tuple(n.getID() for n in junctions),
            arm_edges,
            tuple(greens),
            tuple(self.notes),
            lengths,
            inner,
            dict(self._ramps),
        )

    def _give_way_where_paths_meet(
        self,
        spec: NetworkSpec,
        junctions: list[Any],
        turns_of: list[list[tuple[int, int, int, Any]]],
        slots: list[list[int]],
    ) -> NetworkSpec:
        """Return ``spec`` with each pair of movements a SUMO phase runs together whose paths here cross or merge
        (SUMO's lanes keep them apart where this model's lane rule does not, or they pass within
        ``build.CONFLICT_DISTANCE``, :class:`~evcorridor.network.build.PhaseConflict`) resolved, noted: the minor one
        (the one SUMO's junction logic makes yield to the other, else the one that turns) gives way to the other in
        that phase (permitted), or, where the two lead into one road and it has a phase of its own besides, goes in
        that one only."""
        while True:
            try:
                build_network(spec)
                return spec
            except PhaseConflict as clashes:
                for clash in clashes.every:  # (one a junction: each resolved as it alone would be)
                    j, p = clash.junction, clash.phase
                    node, jn = junctions[j], spec.junctions[j]
                    links = _links_by_movement(turns_of[j], slots[j])
                    x, y = clash.movements
                    if any(_forbids_at(node, q, r) for q in links.get(x, []) for r in links.get(y, [])):
                        major, minor = x, y
                    elif any(_forbids_at(node, q, r) for q in links.get(y, []) for r in links.get(x, [])):
                        major, minor = y, x
                    else:  # (neither yields in SUMO: the one going straight on goes first)
                        straight = {m for m, conns in links.items() if all(c.getDirection() == "s" for c in conns)}
                        major, minor = (y, x) if y in straight and x not in straight else (x, y)
                    permitted = list(jn.permitted or tuple(() for _ in jn.phases))
                    phases = list(jn.phases)
                    phases[p] = tuple(m for m in phases[p] if m != minor)
                    # (two streams into one road: the one that has a phase of its own besides leaves this one, as giving
                    # way at the end of paths that run together through the box is not modelled)
                    into = {turn_target(*movement_code(m)) for m in (minor, major)}
                    elsewhere = [k for k, phase in enumerate(phases) if minor in phase] if len(into) == 1 else []
                    if not elsewhere:
                        permitted[p] = (*permitted[p], minor)
                    junction = dataclasses.replace(jn, phases=tuple(phases), permitted=tuple(permitted))
                    spec = dataclasses.replace(
                        spec, junctions=(*spec.junctions[:j], junction, *spec.junctions[j + 1 :])
                    )
                    self.notes.append(
                        f"junction {node.getID()}, phase {p}: {minor} and {major} go together in SUMO's program and their "
                        f"paths here cross or merge; {minor} "
                        + (
                            f"goes in phase {', '.join(map(str, elsewhere))} only"
                            if elsewhere
                            else f"gives way to {major} there (permitted)"
                        )
                    )

    def _match_link_lanes(self, specs: list[JunctionSpec], junctions: list[Any]) -> list[JunctionSpec]:
        """Return ``specs`` with every road between two junctions leaving one with the lanes it arrives at the other
        with (where its lane count changes on the way: the arriving end's, where the queue forms; noted)."""
        out = []
        for j, jn in enumerate(specs):
            arms = list(jn.arms)
            for a in jn.arm_ids:
                arm = arms[a]
                assert arm is not None
                if arm.dest < 0 or arm.lanes_out == 0:
                    continue
                other = specs[arm.dest].arms[jn.out_far_arm(a)]
                assert other is not None
                if other.lanes_in != arm.lanes_out:
                    self.notes.append(
                        f"the road from node {junctions[j].getID()} to node {junctions[arm.dest].getID()} leaves with "
                        f"{arm.lanes_out} lanes and arrives with {other.lanes_in}; here it has {other.lanes_in}"
                    )
                    arms[a] = dataclasses.replace(arm, lanes_out=other.lanes_in)
            out.append(dataclasses.replace(jn, arms=tuple(arms)))
        return out

    def _turn_lateral_accel(self, junctions: list[Any]) -> float:
        """Return the lateral acceleration [m/s2] SUMO's turn speeds imply (its internal lanes' speed limits, set
        by netconvert's ``junctions.limit-turn-speed`` or not at all): the median of v^2 / radius over the
        junctions' left and right turns, the radius their paths' length over the angle they turn (noted)."""
        from sumolib.geomhelper import angleTo2D

        implied = []
        for node in (m for n in junctions for m in getattr(n, "members", [n])):
            for conn in node.getConnections():
                if conn.getDirection() not in ("l", "L", "r", "R") or not conn.getViaLaneID():
                    continue
                lane, length, shape = self.net.getLane(conn.getViaLaneID()), 0.0, []
                speed = lane.getSpeed()
                while lane is not None and lane.getEdge().getFunction() == "internal":  # (a left may wait midway)
                    length += lane.getLength()
                    shape += lane.getShape()
                    nxt = [c.getToLane() for c in lane.getOutgoing()]
                    lane = nxt[0] if nxt else None
                if len(shape) < 3 or length <= 0:
                    continue
                turned = angleTo2D(shape[-2], shape[-1]) - angleTo2D(shape[0], shape[1])
                angle = abs((turned + math.pi) % (2 * math.pi) - math.pi)
                if angle >= MIN_TURN_ANGLE_RAD:
                    implied.append(speed * speed * angle / length)
        if not implied:
            return TURN_LATERAL_ACCEL_MPS2
        value = float(np.median(implied))
        self.notes.append(
            f"turn speeds: SUMO's internal lanes imply a lateral acceleration of {value:.1f} m/s2 (median of "
            f"{len(implied)} turns); turns here go at sqrt({value:.1f} x radius), at most the limit of the roads they join"
        )
        return value

    def _slots(self, node: Any, arms: list[_Road], turns: list[tuple[int, int, int, Any]]) -> list[int]:
        """Return the slot (N 0, E 1, S 2, W 3) of each arm: in clockwise order, such that the fewest connections
        get another turn than SUMO's ``dir`` (none, where an assignment allows), then nearest the compass. Where
        some must (a road merging into a through road: SUMO calls both ``s``), each is noted; the junction's
        geometry checks that its turns bend as their names say."""
        order = sorted(range(len(arms)), key=lambda k: arms[k].bearing)
        best: tuple[int, float, list[int]] | None = None
        for chosen in itertools.combinations(range(4), len(arms)):
            for r in range(len(arms)):
                slots = [0] * len(arms)
                for pos, k in enumerate(order):
                    slots[k] = chosen[(pos + r) % len(arms)]
                cost = sum(_angle_deg(arms[k].bearing, 90.0 * slots[k]) for k in range(len(arms)))
                renamed = len({(a, b) for a, b, t, _ in turns if turn_target(slots[a], t) != slots[b]})
                if best is None or (renamed, cost) < best[:2]:
                    best = (renamed, cost, slots)
        assert best is not None
        slots = best[2]
        seen = set()
        for a, b, t, conn in turns:
            ours = _slot_turn(slots[a], slots[b])
            if ours != t and (a, b) not in seen:
                seen.add((a, b))
                self.notes.append(
                    f"node {node.getID()}: {conn.getFrom().getID()} -> {conn.getTo().getID()} (SUMO's dir "
                    f"{conn.getDirection()!r}) is a {TURN_NAMES[ours]} turn here, {movement_name(slots[a], ours)}: "
                    "no naming of the roads as N, E, S, W gives every connection its SUMO turn"
                )
        return slots

    def _turns(self, node: Any, arms: list[_Road]) -> list[tuple[int, int, int, Any]]:
        """Return (from arm, to arm, turn, connection) of every connection through ``node`` but its U-turns (noted);
        raises ConfigError on a direction with no turn."""
        arm_in = {arm.inc.getID(): k for k, arm in enumerate(arms) if arm.inc is not None}
        arm_out = {arm.out.getID(): k for k, arm in enumerate(arms) if arm.out is not None}
        out = []
        for conn in node.getConnections():
            f, t, d = conn.getFrom().getID(), conn.getTo().getID(), conn.getDirection()
            if f not in arm_in or t not in arm_out or not conn.getFromLane().allows(VEHICLE_CLASS):
                continue
            name = f"{f} lane {conn.getFromLane().getIndex()} -> {t}"
            back = isinstance(conn, _Path) and arms[arm_in[f]].inc_end is arms[arm_out[t]].out_end is not None
            if d == "t" or arm_in[f] == arm_out[t] or back:  # (back along its own road: a splayed divided road's 'l')
                self._u_turns.setdefault(node.getID(), []).append(name)
                continue
            if d not in SUMO_TURNS:
                raise ConfigError(
                    f"node {node.getID()}: connection {name} has dir {d!r}; only left, through and right turns "
                    "(and U-turns, left out) are imported"
                )
            out.append((arm_in[f], arm_out[t], SUMO_TURNS[d], conn))
        return out

    def _arm_spec(
        self,
        node: Any,
        arm: _Road,
        index: dict[str, int],
        slot: int,
        arms_of: list[list[_Road]],
        slots: list[list[int]],
    ) -> ArmSpec:
        """Return the spec of one arm (in ``slot``): a boundary road (its lengths) or a link to another junction
        (arriving there in the slot its road has at that end; straight, or bending between its ends' headings)."""
        inc, out = arm.inc_chain, arm.out_chain
        lanes_in, lanes_out = self._lanes(arm.inc), self._lanes(arm.out)
        shares = {"speed_in_share": self._speed_share(inc), "speed_out_share": self._speed_share(out)}
        for e, n in [(e, lanes_in) for e in inc[:-1]] + [(e, lanes_out) for e in out[1:]]:
            if self._lanes(e) != n:
                self.notes.append(
                    f"edge {e.getID()}: {self._lanes(e)} lanes; its road has {n} at junction {node.getID()}, "
                    "which it keeps"
                )
        heading = arm.bearing
        # the junction each direction links to (-1: the boundary, a dead end or where a one-way road begins); a
        # one-way road, its one direction's; a divided road whose carriageways end at different nodes, each its own
        ks = [index.get(end.getID(), -1) if end is not None else -1 for end in (arm.inc_end, arm.out_end)]
        k_in, k_out = (ks[0] if lanes_in else ks[1]), (ks[1] if lanes_out else ks[0])
        # (the arriving road is drawn here, along the line to its junction where nearly straight)
        line, arms_at = heading, {}
        ends = ((k_in, arm.inc_end if lanes_in else arm.out_end), (k_out, arm.out_end if lanes_out else arm.inc_end))
        ways = (inc if lanes_in else out, out if lanes_out else inc)  # (each direction's edges)
        x0, y0 = node.getCoord()
        shape: tuple[tuple[float, float], ...] = ()
        for d, (k, end) in enumerate(ends):
            if k < 0:
                continue
            x1, y1 = end.getCoord()
            to_end = direction_bearing(_unit(x1 - x0, y0 - y1))
            off = _angle_deg(to_end, heading)
            mine = {e.getID() for e in ways[d]}
            far_road, far = next(
                (road, s)
                for road, s in zip(arms_of[k], slots[k], strict=True)
                if mine & {e.getID() for e in (road.inc, road.out) if e}
            )
            # (how far the road leaves the other end off the line back here: the same test at both ends)
            off_there = _angle_deg(direction_bearing(_unit(x0 - x1, y1 - y0)), far_road.bearing)
            if max(off, off_there) > MAX_BEND_DEG:
                if k_in != k_out or not {e.getID() for e in inc + out} <= set().union(
                    *({e.getID() for e in c} for c in (far_road.inc_chain, far_road.out_chain))
                ):
                    raise ConfigError(
                        f"the road from node {node.getID()} to node {end.getID()} leaves it at {heading:.1f} deg, "
                        f"{off:.0f} deg off the line to that node ({to_end:.1f} deg), and its two carriageways end at "
                        f"different nodes; a road between junctions bends by at most {MAX_BEND_DEG:.0f} deg, unless "
                        "it is one road winding between two"
                    )
                shape = self._winding_shape(node, end, inc, out)
                ids = sorted((node.getID(), end.getID()))
                self._note_once(
                    f"the road between nodes {ids[0]} and {ids[1]} ({max(_length(out), _length(inc)):.0f} m) leaves its ends up "
                    f"to {max(off, off_there):.0f} deg off the line between them: it follows SUMO's shape"
                )
            if d == 0 or k_in < 0:
                line = to_end if off <= STRAIGHT_DEG else heading
            arms_at[d] = -1 if far == (slot + 2) % 4 else far
        # (a divided road whose carriageways end at different junctions, or at different arms of one)
        split = k_in != k_out or (k_in >= 0 and arms_at.get(0) != arms_at.get(1))
        # (a boundary direction's length: a folded edge node's longest branch counts, the queue it can store)
        return ArmSpec(
            lanes_in,
            lanes_out,
            k_in,
            _length(inc) + max((_length(c) for c in arm.feeders), default=0.0) if lanes_in and k_in < 0 else 0.0,
            _length(out) + max((_length(c) for c in arm.exits), default=0.0) if lanes_out and k_out < 0 else 0.0,
            to_arm=arms_at.get(0, -1),
            heading_deg=line,
            out_to=k_out if split else None,
            out_to_arm=arms_at.get(1, -1) if split else -1,
            shape=shape,
            **shares,
        )

    def _note_once(self, note: str) -> None:
        """Add ``note`` to the notes unless it is there (one road's two ends may each find it)."""
        if note not in self.notes:
            self.notes.append(note)

    def _winding_shape(self, node: Any, end: Any, inc: list[Any], out: list[Any]) -> tuple[tuple[float, float], ...]:
        """Return the points of a winding road from ``node`` to ``end`` (the spec's coordinates, y down): the mean of
        its two directions' SUMO shapes (edges ``out`` from here, ``inc`` towards here), each resampled at
        ``WINDING_POINTS`` points evenly along it, taken from the end of lower node id so that both ends list the
        same points; one direction's on a one-way road."""
        from sumolib.geomhelper import polyLength, positionAtShapeOffset

        lines = []
        for chain, forward in ((out, True), (inc, False)):
            if not chain:
                continue
            points = [p for e in chain for p in e.getShape()]
            lines.append(points if forward else points[::-1])
        here_first = node.getID() < end.getID()
        if not here_first:
            lines = [line[::-1] for line in lines]
        sampled = [
            [positionAtShapeOffset(line, polyLength(line) * t) for t in np.linspace(0.0, 1.0, WINDING_POINTS)]
            for line in lines
        ]
        mean = np.mean(np.array(sampled, dtype=np.float64), axis=0)[1:-1]  # (the ends: the junctions' box edges)
        points = tuple((float(x), -float(y)) for x, y in mean)
        return points if here_first else points[::-1]

    def _right_of_way(
        self, node: Any, conns: list[tuple[int, int, int, Any]], slots: list[int]
    ) -> tuple[tuple[str, str], ...]:
        """Return priority node ``node``'s right of way as (minor, major) movement pairs: a movement gives way to
        another where SUMO's junction logic lets a link of that one forbid a link of this one."""
        links = _links_by_movement(conns, slots)
        pairs = [
            (minor, major)
            for minor, mine in sorted(links.items())
            for major, theirs in sorted(links.items())
            if major != minor and any(_forbids_at(node, p, q) for p in theirs for q in mine)
        ]
        while cycle := gives_way_cycle(tuple(pairs)):  # (SUMO resolves such circles as they occur; here, dropped)
            pairs.remove((cycle[-2], cycle[-1]))
            self.notes.append(
                f"node {node.getID()}: its right of way goes round in a circle ({' -> '.join(cycle)}); here "
                f"{cycle[-2]} does not give way to {cycle[-1]} (whoever reaches their crossing first goes)"
            )
        if node.getType() == "zipper":
            self.notes.append(
                f"node {node.getID()}: a zipper merge, where SUMO's drivers take turns; here "
                + ", ".join(f"{minor} gives way to {major}" for minor, major in pairs)
            )
        return tuple(pairs)

    def _program(
        self, node: Any, conns: list[tuple[int, int, int, Any]], slots: list[int]
    ) -> tuple[tuple[tuple[str, ...], ...], tuple[tuple[str, ...], ...], tuple[float, ...]]:
        """Return the phase plan, each phase's permitted movements (``permissive="yield"``) and the green durations
        [s] of ``node``'s traffic light (its first program), from its connections ``conns`` (:meth:`_turns`)."""
        owners = sorted({tl for *_, c in conns for tl, _ in _tl_links(c)})
        programs = []
        for owner in owners:
            tl = next(tl for tl in self.net.getTrafficLights() if tl.getID() == owner)
            if any(self._node(c.getFrom().getToNode()) is not node for c in self._tl_connections(tl)):
                raise ConfigError(f"traffic light {owner} drives several junctions; a light drives one junction here")
            programs.append(next(iter(tl.getPrograms().values())))
        tl_id = "+".join(owners)  # (lights of nodes joined into one junction run their programs together: noted)
        phases = _joint_program(owners, programs)
        if len(owners) > 1:
            cycles = [sum(float(ph.duration) for ph in prog.getPhases()) for prog in programs]
            self.notes.append(
                f"junction {node.getID()}: traffic lights {', '.join(owners)} (cycles "
                f"{', '.join(f'{c:g} s' for c in cycles)}"
                + (f", here all {max(cycles):g} s" if max(cycles) - min(cycles) > 1e-6 else "")
                + f") run together as one, {len(phases)} phases where one changes; a way through two goes where it "
                "enters (it does not wait between them), giving way where a later one is permissive"
            )
        links = _links_by_movement(conns, slots)
        # (a joined junction's way that passes no signal, e.g. a slip road past it: permitted in every phase)
        free = sorted(mv for mv, cs in links.items() if not any(_tl_links(c) for c in cs))
        links = {mv: cs for mv, cs in links.items() if mv not in free}
        plan, allowed, green = [], [], []
        right_on_red: dict[str, list[int]] = {}
        permissive: dict[str, list[int]] = {}  # movement -> phases it is green in permissively
        durations = [d for d, _ in phases]
        for p, (duration, state) in enumerate(phases):
            if "y" in state.values() or "Y" in state.values():
                continue  # a transition: the core's own yellow and all-red
            on, yielding = [], []
            for mv, cs in sorted(links.items()):
                idx = [i for c in cs for i in _tl_links(c)]
                chars = {_way_state([state[i] for i in _tl_links(c)]) for c in cs if _tl_links(c)}
                if chars <= {"G"}:
                    on.append(mv)
                elif "g" in chars and chars <= {"G", "g"}:
                    if self.permissive == "error":
                        first = next(i for i in idx if state[i] == "g")
                        raise ConfigError(
                            f"traffic light {tl_id}, phase {p}: the {TURN_NAMES[_turn_of(mv)]} turn {mv} "
                            f"(link {_link_name(first, owners)}) "
                            "has permissive green 'g' (permissive='yield' lets it go permitted, giving way; "
                            "'protected' makes it wait for a protected phase)"
                        )
                    permissive.setdefault(mv, []).append(p)
                    if self.permissive == "yield":
                        yielding.append(mv)
                elif not chars <= {"r", "s"}:
                    raise ConfigError(
                        f"traffic light {tl_id}, phase {p}: movement {mv} "
                        f"(links {[_link_name(i, owners) for i in idx]}) shows "
                        f"{''.join(state[i] for i in idx)!r}; a movement is green or red on all its lanes"
                    )
                elif "s" in chars:
                    right_on_red.setdefault(mv, []).append(p)
            if on or yielding:
                plan.append(tuple(on))
                allowed.append(tuple(yielding))
                green.append(duration)
        if not plan:
            raise ConfigError(f"traffic light {tl_id}: no phase shows green to a whole movement")
        if self.permissive == "yield":
            if permissive:
                self.notes.append(
                    f"traffic light {tl_id}: {', '.join(sorted(permissive))} go permitted in their 'g' phases, giving "
                    "way (by the critical headway) to the phase's protected movements they cross"
                )
        else:
            self._protect(tl_id, durations, plan, green, permissive, links)
            allowed = []  # (nothing permitted: SUMO's permissive turns wait for protected phases)
        if isinstance(node, _Joined):
            allowed = self._give_way_inside(node, links, plan, allowed or [()] * len(plan))
        if free:
            allowed = [tuple(a) + tuple(free) for a in (allowed or [()] * len(plan))]
            self.notes.append(
                f"junction {node.getID()}: {', '.join(free)} pass no signal of light {tl_id}; here they go in every "
                "phase, giving way to its protected movements they cross or merge with"
            )
        for mv, phases in sorted(right_on_red.items()):
            self.notes.append(f"traffic light {tl_id}: right on red 's' for {mv} (phases {phases}) is red here")
        return tuple(plan), tuple(allowed), tuple(green)

    def _give_way_inside(
        self, node: _Joined, links: dict[str, list[Any]], plan: list[tuple[str, ...]], allowed: list[tuple[str, ...]]
    ) -> list[tuple[str, ...]]:
        """Return ``allowed`` with each movement green in a phase of joined junction ``node``'s ``plan`` that gives way,
        at one of its unsignalized nodes, to another green in that phase (SUMO's junction logic) moved from the phase's
        protected to its permitted movements (in ``plan`` too); each noted."""
        out = []
        for p, phase in enumerate(plan):
            minor = sorted(
                mv
                for mv in phase
                if any(
                    node.forbids(d, c, unsignalized=True)
                    for other in phase
                    if other != mv
                    for c in links[mv]
                    for d in links[other]
                    if isinstance(c, _Path) and isinstance(d, _Path)
                )
            )
            if minor:
                plan[p] = tuple(mv for mv in phase if mv not in minor)
                self.notes.append(
                    f"junction {node.getID()}, phase {p}: {', '.join(minor)} give way inside it, at a node without "
                    "a light, to movements green with them: permitted there"
                )
            out.append(tuple(allowed[p]) + tuple(minor))
        return out

    def _protect(
        self,
        tl_id: str,
        durations: list[float],
        plan: list[tuple[str, ...]],
        green: list[float],
        permissive: dict[str, list[int]],
        links: dict[str, list[Any]],
    ) -> None:
        """Make ``permissive`` turns (movement -> the phases they are green in permissively) go only where they are
        protected: appends to ``plan`` and ``green`` a protected phase for each group of those that never are
        (grouped so that none of SUMO's foes go together, at the shortest duration they went in), noted."""
        served = {mv for phase in plan for mv in phase}
        for mv, phases in sorted(permissive.items()):
            if mv in served:
                self.notes.append(
                    f"traffic light {tl_id}: the permissive green 'g' of {mv} (phases {phases}) is red here; it goes "
                    "in its protected phases"
                )
        never = sorted(mv for mv in permissive if mv not in served)
        groups = self._compatible_groups(never, links)
        for group in groups:  # turns SUMO only lets go permissively: a protected phase of their own
            plan.append(tuple(group))
            green.append(min(durations[p] for mv in group for p in permissive[mv]))
        if groups:
            self.notes.append(
                f"traffic light {tl_id}: {', '.join(never)} are green only permissively ('g'); each group "
                f"{[tuple(g) for g in groups]} gets a protected phase appended to the cycle "
                f"({', '.join(f'{x:.0f} s' for x in green[-len(groups) :])})"
            )

    def _compatible_groups(self, movements: list[str], links: dict[str, list[Any]]) -> list[list[str]]:
        """Return ``movements`` in groups none of whose links SUMO's junction logic makes foes (first fit)."""
        groups: list[list[str]] = []
        for mv in movements:
            for group in groups:
                if not any(_foes(c, d) for other in group for c in links[mv] for d in links[other]):
                    group.append(mv)
                    break
            else:
                groups.append([mv])
        return groups

    def _tl_connections(self, tl: Any) -> list[Any]:
        """Return the connections traffic light ``tl`` drives."""
        out = []
        for in_lane, out_lane, _ in tl.getConnections():
            out.extend(c for c in in_lane.getOutgoing() if c.getToLane() is out_lane)
        return out

    def _lane_turns(
        self, node: Any, turns: list[tuple[int, int, int, Any]], slots: list[int], jn: JunctionSpec
    ) -> JunctionSpec:
        """Return ``jn`` with each approach's turns per lane as SUMO's connections have them (``lane_turns``); an
        approach where they leave a lane without a turn or a turn without a lane keeps the lane rule (noted)."""
        sumo: dict[tuple[int, int], set[int]] = {}
        exists = {(slots[a], t) for a, _, t, _ in turns}
        for a, _, t, c in turns:
            if isinstance(c, _Path) and not c.lane_exact:
                continue  # (a lane change on the way: the lane it starts from is not the turn's)
            usable = [lane for lane in c.getFrom().getLanes() if lane.allows(VEHICLE_CLASS)]  # SUMO: curb first
            median_first = len(usable) - 1 - usable.index(c.getFromLane())
            sumo.setdefault((slots[a], t), set()).add(median_first)
        arms = list(jn.arms)
        if isinstance(node, _Joined):  # (its turns are its ways: a turn without one does not exist)
            for slot in jn.arm_ids:
                absent = tuple(t for t in jn.turns(slot) if (slot, t) not in exists)
                arms[slot] = dataclasses.replace(arms[slot], no_turns=absent)  # type: ignore[arg-type]
            jn = dataclasses.replace(jn, arms=tuple(arms))
        for slot in jn.arm_ids:
            arm = arms[slot]
            assert arm is not None
            lane_turns = tuple(
                tuple(t for t in jn.turns(slot) if i in sumo.get((slot, t), ())) for i in range(arm.lanes_in)
            )
            served = {t for lane in lane_turns for t in lane}
            if all(lane_turns) and served == set(jn.turns(slot)):
                arms[slot] = dataclasses.replace(arm, lane_turns=lane_turns)
                continue
            for t in sorted(set(jn.turns(slot)) - served):
                why = "no lane reaches it without changing lanes inside" if (slot, t) in exists else "no connection"
                self.notes.append(
                    f"node {node.getID()}: SUMO has {why} for {movement_name(slot, t)}; here it is allowed"
                )
            for t in sorted(served):
                ours = set(permitted_lanes(arm.lanes_in, t, jn.turns(slot)))
                if ours != sumo[(slot, t)]:
                    self.notes.append(
                        f"node {node.getID()}: {movement_name(slot, t)} uses lanes {sorted(ours)} (counted from the "
                        f"median); SUMO's connections use {sorted(sumo[(slot, t)])}"
                    )
        return dataclasses.replace(jn, arms=tuple(arms))


def _way_state(chars: list[str]) -> str:
    """Return the signal state of a way through a junction from its links' states in driving order: its first's
    (where it enters), permissive ``g`` where that is green and a later one's is (it gives way there). A way
    through two lights of one joined junction does not wait between them for the second (one box, no room to
    stand between), so a later red or yellow is not waited for."""
    first = chars[0]
    return "g" if first == "G" and "g" in chars[1:] else first


def _link_name(link: tuple[str, int], owners: list[str]) -> str:
    """Return how a message names traffic-light link (light, index): its index, with its light where several
    drive the junction."""
    return str(link[1]) if len(owners) == 1 else f"{link[0]} {link[1]}"


def _links_by_movement(conns: list[tuple[int, int, int, Any]], slots: list[int]) -> dict[str, list[Any]]:
    """Return a junction's connections (from arm, to arm, turn, connection) by the movement they belong to."""
    links: dict[str, list[Any]] = {}
    for a, _, t, c in conns:
        links.setdefault(movement_name(slots[a], t), []).append(c)
    return links


def _smallest_gap_deg(roads: list[_Road]) -> float:
    """Return the smallest angle between two neighbouring roads of ``roads`` (sorted by bearing) [deg]."""
    bearings = [r.bearing for r in roads]
    return min(((b - a) % 360.0 for a, b in zip(bearings, bearings[1:] + bearings[:1], strict=True)), default=360.0)


def _at_shared_nodes(c: Any, d: Any) -> list[tuple[Any, Any]]:
    """Return (link of ``c``, link of ``d``) at each node both pass: two connections, or ways through a joined
    junction (:class:`_Path`), whose SUMO connections each belong to one node."""
    ds = {x.getJunction().getID(): x for x in (d.conns if isinstance(d, _Path) else (d,))}
    cs = c.conns if isinstance(c, _Path) else (c,)
    return [(x, ds[x.getJunction().getID()]) for x in cs if x.getJunction().getID() in ds]


def _foes(c: Any, d: Any) -> bool:
    """Return whether SUMO's junction logic makes two connections (or ways through a joined junction) foes at a
    node they both pass."""
    return any(x.getJunction().areFoes(_link_index(x), _link_index(y)) for x, y in _at_shared_nodes(c, d))


def _slot_turn(from_slot: int, to_slot: int) -> int:
    """Return the turn (0 left, 1 through, 2 right) from arm slot ``from_slot`` into ``to_slot`` (another slot)."""
    return next(t for t in range(3) if turn_target(from_slot, t) == to_slot)


def _free_flow_s(chain: list[Any]) -> float:
    """Return the time to drive a chain of edges at their speed limits [s]."""
    return float(sum(e.getLength() / e.getSpeed() for e in chain))


def _length(chain: list[Any]) -> float:
    """Return the length of a chain of edges [m]."""
    return float(sum(e.getLength() for e in chain))


def _turn_of(movement: str) -> int:
    """Return the turn (0 left, 1 through, 2 right) of a movement name like ``"NL"``."""
    return "LTR".index(movement[1])


@dataclass(frozen=True)
class SumoDemand:
    """The vehicles of a route file on an imported network, in departure order."""

    ids: tuple[str, ...]  # SUMO vehicle ids
    depart_s: np.ndarray  # float64 [V] departure times [s]
    entry: np.ndarray  # int64 [V] the entry each enters by (a row of ``graph.entry_approach``)
    route: np.ndarray  # int64 [V, R] the turn at each junction on the way (THROUGH past the route's end)
    notes: tuple[str, ...]  # the vehicles left out, counted by reason
    dest_approach: np.ndarray  # int64 [V] the approach a trip ends on inside the network, -1: it leaves by an exit
    dest_m: np.ndarray  # float64 [V] ... how far along it [m] (the end of SUMO's last edge, before the line)
    trips: int = 0  # the file's trips (``from`` and ``to`` only; routed on reading), those left out included

    def schedule(
        self, begin_s: float, end_s: float, n_entries: int, rng: np.random.Generator | None = None
    ) -> ArrivalSchedule:
        """Return the arrivals of the vehicles departing in ``[begin_s, end_s)``, times from ``begin_s``, as the core
        loads them: every driver at the speed limit, or, with ``rng``, at a desired speed drawn as the built-in envs
        draw it (``V0_FACTOR_RANGE``)."""
        keep = (self.depart_s >= begin_s) & (self.depart_s < end_s)
        counts = np.bincount(self.entry[keep], minlength=n_entries)
        width = max(int(counts.max(initial=0)), 1)
        time = np.full((n_entries, width), np.inf)
        route = np.full((n_entries, width, self.route.shape[1]), THROUGH, dtype=np.int64)
        dest, dest_m = np.full((n_entries, width), -1, dtype=np.int64), np.zeros((n_entries, width))
        for a in range(n_entries):
            rows = np.flatnonzero(keep & (self.entry == a))
            time[a, : len(rows)] = self.depart_s[rows] - begin_s
            route[a, : len(rows)] = self.route[rows]
            dest[a, : len(rows)] = self.dest_approach[rows]
            dest_m[a, : len(rows)] = self.dest_m[rows]
        v0f = np.ones((n_entries, width))
        if rng is not None:
            for a in range(n_entries):
                v0f[a, : counts[a]] = rng.uniform(*V0_FACTOR_RANGE, size=int(counts[a]))
        return ArrivalSchedule(time, route, v0f, counts.astype(np.int64), dest, dest_m)


def read_routes(
    path: str | Path, net: SumoNetwork, graph: LaneGraph, driven: Mapping[str, Sequence[str]] | None = None
) -> SumoDemand:
    """Return the vehicles and trips of the SUMO route file at ``path`` on ``net`` (built as ``graph``); raises
    ConfigError if the file is missing (a vehicle on edges the import has not is left out, counted in ``notes``).

    A trip is routed by the shortest free-flow time, unless ``driven`` (vehicle id -> edges, as SUMO's
    ``--vehroute-output`` records the routes its vehicles drove) has a route for it that this model can drive:
    then it takes that one."""
    import sumolib

    if not Path(str(path)).is_file():
        raise ConfigError(f"no SUMO route file at {path}")
    where = _edge_places(net)
    to_exit: dict[tuple[str, int], np.ndarray] = {}
    width = net.spec.max_route_junctions
    ids, departs, entries, routes = [], [], [], []
    dests: list[tuple[int, float]] = []  # (approach, metres along it) where a trip ends inside, else (-1, 0)
    skipped: dict[str, list[str]] = {}
    later: list[str] = []  # vehicles departing on a later edge of their entry road
    ramped: list[str] = []  # ... on an on-ramp, not imported (SumoNetwork.entered_by)
    trips = took_driven = fell_back = 0
    for veh in sumolib.xml.parse(str(path), ["vehicle", "trip"]):
        if veh.name == "vehicle" and veh.hasChild("route"):
            first = veh.route[0].edges.split()[0]
            walk = _walk(veh.route[0].edges.split(), where, net, graph)
        elif veh.name == "trip" and driven is not None and veh.id in driven:
            first = veh.attr_from
            walk = _walk(list(driven[veh.id]), where, net, graph)
            if isinstance(walk, str):  # (a U-turn, most often: this model's own route, if it has one)
                walk = _route_trip(first, veh.to, where, net, graph, to_exit)
                fell_back += not isinstance(walk, str)
            else:
                took_driven += 1
        elif veh.name == "trip":
            first = veh.attr_from
            walk = _route_trip(first, veh.to, where, net, graph, to_exit)
        else:
            walk = "a vehicle without a route of its own (a route id or a flow) is not read yet"
        trips += veh.name == "trip"
        if isinstance(walk, str):
            skipped.setdefault(walk, []).append(veh.id)
            continue
        entry, turns, dest = walk
        if first in net.entered_by:
            ramped.append(veh.id)
            first = net.entered_by[first]
        if len(turns) > width:
            skipped.setdefault(f"its route crosses more than {width} junctions", []).append(veh.id)
            continue
        j, arm, _ = where[first]
        if first != net.arm_edges[(j, arm)].incoming[0]:
            later.append(veh.id)
        ids.append(veh.id)
        departs.append(float(veh.depart))
        entries.append(entry)
        routes.append(turns + [THROUGH] * (width - len(turns)))
        dests.append(dest)
    order = np.argsort(np.array(departs, dtype=np.float64), kind="stable")
    notes = tuple(f"{len(v)} vehicles left out: {why} (e.g. {v[0]})" for why, v in skipped.items())
    if later:
        notes += (
            f"{len(later)} vehicles depart on a later edge of their entry road and enter at its start (e.g. {later[0]})",
        )
    if ramped:
        notes += (
            f"{len(ramped)} vehicles depart on an on-ramp and enter at the start of the road it merges into (e.g. "
            f"{ramped[0]})",
        )
    if driven is not None and trips:
        notes += (
            f"{took_driven} of {trips} trips take the route SUMO drove; {fell_back} whose route this model cannot "
            "drive (a U-turn, most often) and those SUMO did not insert in its run, the shortest by free-flow time",
        )
    return SumoDemand(
        tuple(ids[i] for i in order),
        np.array(departs, dtype=np.float64)[order],
        np.array(entries, dtype=np.int64)[order],
        np.array(routes, dtype=np.int64).reshape(-1, width)[order],
        notes,
        np.array([d[0] for d in dests], dtype=np.int64)[order],
        np.array([d[1] for d in dests], dtype=np.float64)[order],
        trips,
    )


def _edge_places(net: SumoNetwork) -> dict[str, tuple[int, int, str]]:
    """Return, per edge of ``net``'s roads, (junction, arm, "inc" | "out"): the arm it lies on, towards the junction
    or away from it (a link's edges: where they arrive)."""
    where: dict[str, tuple[int, int, str]] = {}
    for (j, arm), edges in net.arm_edges.items():
        for e in edges.incoming:
            where[e] = (j, arm, "inc")
        for e in edges.outgoing:
            where.setdefault(e, (j, arm, "out"))  # (a link's edges leave one junction and arrive at the next)
    return where


def trip_ends(net: SumoNetwork, graph: LaneGraph, origin: str, destination: str) -> tuple[int, int]:
    """Return (entry row, exit id) of ``graph`` (``net`` built) for a trip from SUMO edge ``origin`` (on a boundary
    road, towards the network) to ``destination`` (on one, leaving it); raises ConfigError naming an edge that is
    neither, with the edges that are."""
    where = _edge_places(net)
    ends = []
    for edge, kind in ((origin, "inc"), (destination, "out")):
        if edge not in where:
            at: tuple[int, int] | str = "it is not on the imported network"
        elif _far_end(net, where[edge][0], where[edge][1], kind) >= 0:
            at = "it lies on a road between two junctions"
        elif where[edge][2] != kind:
            at = f"it leads {'out of' if kind == 'inc' else 'into'} the network"
        else:
            at = where[edge][:2]
        if isinstance(at, str):
            valid = sorted(
                e
                for (j, a), edges in net.arm_edges.items()
                if _far_end(net, j, a, kind) < 0
                for e in (edges.incoming[:1] if kind == "inc" else edges.outgoing[-1:])
            )
            role = "an origin" if kind == "inc" else "a destination"
            raise ConfigError(f"edge {edge!r} cannot be {role}: {at}; the network's are {', '.join(valid)}")
        ends.append(at)
    entry = int(np.flatnonzero(graph.entry_approach == graph.approach_at(*ends[0]))[0])
    return entry, graph.exit_at(*ends[1])


def _far_end(net: SumoNetwork, j: int, arm: int, kind: str) -> int:
    """Return the junction the ``kind`` ("inc": arriving, "out": leaving) lanes of junction ``j``'s ``arm`` link to
    (-1: the boundary)."""
    spec = net.spec.junctions[j].arms[arm]
    assert spec is not None
    return spec.to if kind == "inc" else spec.dest


INSIDE_JOINED = "it departs or arrives on a road inside a joined junction (between the SUMO nodes it joins)"
OFF_ROADS = "its route uses an edge off the imported roads (a dead-end spur, or beyond the network's junctions)"


def _boundary_arm(
    edge: str, kind: str, where: dict[str, tuple[int, int, str]], net: SumoNetwork
) -> tuple[int, int] | str:
    """Return (junction, arm) of the boundary road whose ``kind`` ("inc": entry, "out": exit) ``edge`` lies on, or
    why it is none."""
    if edge not in where:
        return OFF_ROADS
    j, arm, on = where[edge]
    spec = net.spec.junctions[j].arms[arm]
    if on != kind and _far_end(net, j, arm, on) < 0:
        return f"it {'departs' if kind == 'inc' else 'arrives'} on a road {'out of' if on == 'out' else 'into'} the network"
    if on != kind or spec is None or _far_end(net, j, arm, kind) >= 0:
        return f"it {'departs' if kind == 'inc' else 'arrives'} inside the network, not at its boundary"
    return j, arm


def _entry_of(edge: str, where: dict[str, tuple[int, int, str]], net: SumoNetwork, graph: LaneGraph) -> int | str:
    """Return the entry row of a route's first edge (a boundary road's, or a link's where ``graph`` has inner
    entries), or why it is none."""
    if edge in where and where[edge][2] == "inc":
        rows = np.flatnonzero(graph.entry_approach == graph.approach_at(*where[edge][:2]))
        if rows.size:
            return int(rows[0])
    why = _boundary_arm(edge, "inc", where, net)  # (a boundary road's first edge is an entry's: found above)
    assert isinstance(why, str)
    return why


def _walk(
    edges: list[str], where: dict[str, tuple[int, int, str]], net: SumoNetwork, graph: LaneGraph
) -> tuple[int, list[int], tuple[int, float]] | str:
    """Return (entry, turns, (approach, metres) where it ends inside the network, else (-1, 0)) of a route given as
    its edges, or why it cannot be driven here."""
    if edges[0] in net.entered_by:  # (an on-ramp, not imported: from the start of the road it merges into)
        ramp = list(itertools.takewhile(lambda e: e in net.entered_by, edges))
        edges = [net.entered_by[edges[0]]] + [e for e in edges[len(ramp) :] if e != net.entered_by[edges[0]]]
    if edges[0] in net.inner_edges or edges[-1] in net.inner_edges:
        return INSIDE_JOINED
    edges = [e for e in edges if e not in net.inner_edges]  # (a joined junction's inner edges: the turn through it)
    entry = _entry_of(edges[0], where, net, graph)
    if isinstance(entry, str):
        return entry
    if any(e not in where for e in edges):
        return OFF_ROADS
    j, arm, _ = where[edges[0]]
    turns: list[int] = []
    k = 0
    while True:
        chain = net.arm_edges[(j, arm)].incoming
        while k < len(edges) and edges[k] in chain:
            k += 1
        if k == len(edges):  # it ends on this road, before its junction
            return entry, turns, _inside_end(net, graph, j, arm, edges[-1])
        out_arms = [a for (jj, a), ed in net.arm_edges.items() if jj == j and edges[k] in ed.outgoing]
        if not out_arms:
            return "its route leaves the imported roads"
        b = out_arms[0]
        turn = next((t for t in range(3) if turn_target(arm, t) == b), None)
        if turn is None or turn not in net.spec.junctions[j].turns(arm):
            return "it makes a U-turn or a turn the junction does not have"
        turns.append(turn)
        spec = net.spec.junctions[j].arms[b]
        assert spec is not None
        if spec.dest < 0:  # out of the network: the rest of the route must be that exit road
            if set(edges[k:]) <= set(net.arm_edges[(j, b)].outgoing):
                return entry, turns, (-1, 0.0)
            return "its route leaves the imported roads"
        j, arm = spec.dest, net.spec.junctions[j].out_far_arm(b)


def _route_trip(
    origin: str,
    destination: str,
    where: dict[str, tuple[int, int, str]],
    net: SumoNetwork,
    graph: LaneGraph,
    to_exit: dict[tuple[str, int], np.ndarray],
) -> tuple[int, list[int], tuple[int, float]] | str:
    """Return (entry, turns, (approach, metres) where it ends inside the network, else (-1, 0)) of the fastest
    free-flow route of a trip, or why it has none here (``to_exit``: the cost to go to each exit, or approach,
    routed to so far, kept for the next trip)."""
    from evcorridor.sim.routing import cost_to_approach, cost_to_go, plan_from, plan_to_approach

    origin = net.entered_by.get(origin, origin)  # (an on-ramp, not imported: the road it merges into)
    if origin in net.inner_edges or destination in net.inner_edges:
        return INSIDE_JOINED
    entry = _entry_of(origin, where, net, graph)
    if isinstance(entry, str):
        return entry
    start = int(graph.entry_approach[entry])
    if destination in where and where[destination][2] == "inc":  # it ends on a road towards a junction
        j, arm, _ = where[destination]
        target = graph.approach_at(j, arm)
        if ("approach", target) not in to_exit:
            to_exit[("approach", target)] = cost_to_approach(graph, target)
        if not np.isfinite(to_exit[("approach", target)][start]):
            return "no route leads from its origin to its destination"
        turns = [t for _, t in plan_to_approach(graph, start, to_exit[("approach", target)], target)]
        return entry, turns, _inside_end(net, graph, j, arm, destination)
    at = _boundary_arm(destination, "out", where, net)
    if isinstance(at, str):
        return at
    exit_ = graph.exit_at(*at)
    if ("exit", exit_) not in to_exit:
        to_exit[("exit", exit_)] = cost_to_go(graph, exit_)
    ctg = to_exit[("exit", exit_)]
    if not np.isfinite(ctg[start]):
        if at == where[origin][:2]:
            return "no route leads from its origin to its destination: it leaves by the road it came by (a U-turn)"
        return "no route leads from its origin to its destination"
    return entry, [t for _, t in plan_from(graph, start, ctg, exit_)], (-1, 0.0)


def _inside_end(net: SumoNetwork, graph: LaneGraph, j: int, arm: int, edge: str) -> tuple[int, float]:
    """Return (approach, metres along it) where a trip ending on SUMO ``edge`` of junction ``j``'s ``arm`` road
    ends: the end of that edge, as a share of the road's edges' length, at most ``END_BEFORE_LINE_M`` short of the
    stop line (so that a red light cannot hold it short of its end)."""
    chain = net.arm_edges[(j, arm)].incoming
    lengths = [net.edge_length_m.get(e, 1.0) for e in chain]
    share = sum(lengths[: chain.index(edge) + 1]) / max(sum(lengths), 1e-9)
    approach = graph.approach_at(j, arm)
    lanes = graph.approach_lanes[approach, : graph.approach_n[approach]]
    length = float(graph.length[lanes].min())
    return approach, max(min(share * length, length - END_BEFORE_LINE_M), 0.0)
