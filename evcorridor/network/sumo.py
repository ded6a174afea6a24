"""Generator: a SUMO network (``.net.xml``) as a :class:`~evcorridor.network.spec.NetworkSpec`.

The importer reads the file with ``sumolib`` (the ``[sumo]`` extra), SUMO's own reader. Nodes with
three or four roads are junctions; a node where one road meets one road (it changes shape or lane
count there) folds into the road, and a dead end is the network boundary. Each road of a junction
is an arm at the heading it leaves the junction by (``ArmSpec.heading_deg``); the arms take the
slots N, E, S, W whose turns are SUMO's own (every connection's ``dir``: the slot of the road it
leads into must be the one the turn names). A traffic light's program becomes the junction's phase
plan: a phase lists the movements all of whose links are green, yellow and all-red phases are the
transitions the core makes itself, and the green durations are kept for a fixed-time controller.

What the spec cannot hold raises :class:`~evcorridor.errors.ConfigError` naming the node, edge,
traffic light or phase: junctions of more than four roads, junctions without a traffic light
(their right-of-way rules are not imported yet), U-turns, a road between two junctions that bends,
a movement green on some of its lanes only, and permissive green (``g``: a turn yielding to
oncoming traffic inside its phase) unless ``permissive="protected"`` makes such turns wait for a
phase of their own. What it approximates is listed in ``notes``: the lanes each turn may use
(this model's rule, when SUMO's connections differ), one speed limit for the network, the lane
count of a folded road at its junction end.

>>> net = read_net(EXAMPLE, permissive="protected")  # a skewed crossroads made by netconvert
>>> net.junction_ids, [round(net.spec.junctions[0].arms[a].heading_deg) for a in range(4)]
(('C',), [342, 84, 169, 261])
>>> net.spec.junctions[0].phases, net.green_s
((('ER', 'ET', 'WR', 'WT'), ('NR', 'NT', 'SR', 'ST')), ((42.0, 42.0),))
>>> net.arm_edges[(0, 3)]  # the west road: two edges each way, folded at node W
ArmEdges(incoming=('W2_in', 'W_in'), outgoing=('W_out', 'W2_out'))
>>> print(net.notes[1])
traffic light C, phase 0: the left turn EL (link 3) has permissive green 'g'; it goes in no phase of its own
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from evcorridor.errors import ConfigError
from evcorridor.network.build import permitted_lanes
from evcorridor.network.spec import (
    ArmSpec,
    JunctionSpec,
    NetworkSpec,
    bearing_direction,
    direction_bearing,
    movement_name,
    turn_target,
)

SUMO_TURNS = {"l": 0, "L": 0, "s": 1, "r": 2, "R": 2}  # a connection's dir -> turn (0 left, 1 through, 2 right)
HEADING_PROBE_M = 15.0  # an arm's heading is taken this far along its road from the junction [m]
ARM_SPREAD_DEG = 45.0  # an arriving and a leaving edge this close in heading are one road's two directions [deg]
PASS_THROUGH_DEG = 120.0  # a node of two roads this far apart is a bend in one road; closer, a dead end [deg]
SIGNAL_TYPES = ("traffic_light", "traffic_light_right_on_red")  # SUMO node types imported as signalized junctions
STRAIGHT_DEG = 2.0  # a road between two junctions may deviate this much from the line joining them [deg]
VEHICLE_CLASS = "passenger"  # lanes this class may not use (sidewalks, bike and bus lanes) are not counted
EV_SPEED_FACTOR = 1.3  # the ambulance's desired speed over the limit, as in the built-in envs
TURN_LATERAL_ACCEL_MPS2 = 3.0  # turning speed sqrt(a * radius), as in the built-in envs' default [m/s2]
Permissive = Literal["error", "protected"]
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


def read_net(path: str | Path, *, permissive: Permissive = "error", name: str | None = None) -> SumoNetwork:
    """Return the SUMO network at ``path`` as a spec; raises ConfigError naming anything it cannot represent,
    ImportError without sumolib (``pip install "evcorridor[sumo]"``)."""
    try:
        import sumolib
    except ImportError as err:  # pragma: no cover - the extra is installed in the test environment
        raise ImportError('reading SUMO networks needs sumolib: pip install "evcorridor[sumo]"') from err
    if permissive not in ("error", "protected"):
        raise ConfigError(f"permissive = {permissive!r}: 'error' or 'protected'")
    if not Path(str(path)).is_file():
        raise ConfigError(f"no SUMO network at {path}")
    net = sumolib.net.readNet(str(path), withPrograms=True)
    return _Importer(net, permissive, name or Path(str(path)).name).run()


@dataclass
class _Road:
    """One road of a node while importing: its heading and edges at the node, and where each direction leads."""

    bearing: float  # [deg] the road leaves the node along
    inc: Any = None  # the edge arriving at the node (None: one-way, leaving only)
    out: Any = None  # the edge leaving it
    inc_chain: list[Any] = field(default_factory=list)  # edges towards the node, in driving order
    out_chain: list[Any] = field(default_factory=list)  # edges away from it
    ends: tuple[Any, ...] = ()  # the nodes the two directions reach (a junction or the network's edge)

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


class _Importer:
    """One import: nodes to junctions, roads to arms, programs to phase plans."""

    def __init__(self, net: Any, permissive: Permissive, name: str) -> None:
        self.net, self.permissive, self.name = net, permissive, name
        self.notes: list[str] = []
        self._arm_cache: dict[str, list[_Road]] = {}

    # ---- topology
    def _bearing(self, node: Any, edge: Any) -> float:
        """Return the bearing [deg] from ``node`` along ``edge``'s first (or, arriving, last) metres."""
        from sumolib.geomhelper import positionAtShapeOffset

        x0, y0 = node.getCoord()
        length = edge.getLength()
        at = min(HEADING_PROBE_M, length) if edge.getFromNode() is node else max(0.0, length - HEADING_PROBE_M)
        x, y = positionAtShapeOffset(edge.getShape(), at)
        return direction_bearing(_unit(x - x0, y0 - y))  # (SUMO's y points north, the spec's screen y south)

    def _arms(self, node: Any) -> list[_Road]:
        """Return the roads of ``node``: its edges grouped by heading, at most one arriving and one leaving per
        road (a divided road's two edges may come from different nodes), clockwise from north."""
        if node.getID() in self._arm_cache:
            return self._arm_cache[node.getID()]
        ends = sorted(
            [(self._bearing(node, e), "inc", e) for e in node.getIncoming() if self._lanes(e)]
            + [(self._bearing(node, e), "out", e) for e in node.getOutgoing() if self._lanes(e)],
            key=lambda x: x[0],
        )
        roads: list[_Road] = []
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
        self._arm_cache[node.getID()] = roads
        return roads

    def _follow(self, edge: Any, arriving: bool) -> tuple[list[Any], Any]:
        """Follow one direction of a junction's road from its ``edge`` (arriving: back against the traffic) through
        nodes of two roads; return its edges in driving order and the node where it ends (a junction or dead end)."""
        chain, e = [edge], edge
        while True:
            node = e.getFromNode() if arriving else e.getToNode()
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

    def _lanes(self, edge: Any | None) -> int:
        return 0 if edge is None else sum(1 for lane in edge.getLanes() if lane.allows(VEHICLE_CLASS))

    # ---- the import
    def run(self) -> SumoNetwork:
        nodes = self.net.getNodes()
        junctions = [n for n in nodes if len(self._arms(n)) >= 3]
        if not junctions:
            raise ConfigError(f"{self.name}: no node joins three or more roads: there is no junction to import")
        index = {n.getID(): j for j, n in enumerate(junctions)}
        arms_of: list[list[_Road]] = []
        for node in junctions:
            arms = self._arms(node)
            if len(arms) > 4:
                raise ConfigError(f"node {node.getID()}: {len(arms)} roads meet there; a junction has at most four")
            if node.getType() not in SIGNAL_TYPES:
                raise ConfigError(
                    f"node {node.getID()}: type {node.getType()!r} (right of way without signals) is not imported "
                    "yet; only traffic-light junctions are"
                )
            for road in arms:
                inc_end = out_end = None
                if road.inc is not None:
                    road.inc_chain, inc_end = self._follow(road.inc, True)
                if road.out is not None:
                    road.out_chain, out_end = self._follow(road.out, False)
                road.ends = tuple(n for n in (inc_end, out_end) if n is not None)
            arms_of.append(arms)
        slots = [self._slots(node, arms) for node, arms in zip(junctions, arms_of, strict=True)]
        speeds = {e.getSpeed() for arms in arms_of for arm in arms for e in arm.inc_chain + arm.out_chain}
        vmax = max(speeds)
        if len(speeds) > 1:
            self.notes.append(
                f"speed limits {sorted(round(s, 2) for s in speeds)} m/s: the network runs at one, {vmax:.2f} m/s"
            )
        specs, arm_edges, greens = [], {}, []
        for j, (node, arms) in enumerate(zip(junctions, arms_of, strict=True)):
            arm_specs: list[ArmSpec | None] = [None] * 4
            for arm, slot in zip(arms, slots[j], strict=True):
                arm_specs[slot] = self._arm_spec(node, arm, index)
                arm_edges[(j, slot)] = ArmEdges(
                    tuple(e.getID() for e in arm.inc_chain), tuple(e.getID() for e in arm.out_chain)
                )
            x, y = node.getCoord()
            jn = JunctionSpec(x, -y, tuple(arm_specs))  # type: ignore[arg-type]
            plan, green = self._program(node, arms, slots[j])
            self._check_lanes(node, arms, slots[j], jn)
            specs.append(JunctionSpec(x, -y, jn.arms, plan))
            greens.append(green)
        spec = NetworkSpec(
            tuple(specs),
            vmax,
            TURN_LATERAL_ACCEL_MPS2,
            EV_SPEED_FACTOR,
            max_route_junctions=len(specs) + 2,
            name=self.name,
        )
        try:
            spec.validate()
        except ConfigError as err:
            ids = ", ".join(f"{j} = node {n.getID()}" for j, n in enumerate(junctions))
            raise ConfigError(f"{self.name}: {err} (junctions: {ids})") from err
        return SumoNetwork(spec, tuple(n.getID() for n in junctions), arm_edges, tuple(greens), tuple(self.notes))

    def _slots(self, node: Any, arms: list[_Road]) -> list[int]:
        """Return the slot (N 0, E 1, S 2, W 3) of each arm: in clockwise order, nearest the compass, and such
        that every connection's turn is the one its slots name; raises ConfigError if no assignment is."""
        order = sorted(range(len(arms)), key=lambda k: arms[k].bearing)
        turns = self._turns(node, arms)
        best: tuple[float, list[int]] | None = None
        for chosen in itertools.combinations(range(4), len(arms)):
            for r in range(len(arms)):
                slots = [0] * len(arms)
                for pos, k in enumerate(order):
                    slots[k] = chosen[(pos + r) % len(arms)]
                cost = sum(_angle_deg(arms[k].bearing, 90.0 * slots[k]) for k in range(len(arms)))
                if all(turn_target(slots[a], t) == slots[b] for a, b, t, _ in turns) and (
                    best is None or cost < best[0]
                ):
                    best = (cost, slots)
        if best is None:
            a, b, t, conn = turns[0]
            raise ConfigError(
                f"node {node.getID()}: no naming of its roads as N, E, S, W gives every connection its SUMO turn "
                f"(e.g. {conn.getFrom().getID()} -> {conn.getTo().getID()}, dir {conn.getDirection()!r})"
            )
        return best[1]

    def _turns(self, node: Any, arms: list[_Road]) -> list[tuple[int, int, int, Any]]:
        """Return (from arm, to arm, turn, connection) of every connection through ``node``; raises ConfigError on a
        U-turn or a direction with no turn."""
        arm_in = {arm.inc.getID(): k for k, arm in enumerate(arms) if arm.inc is not None}
        arm_out = {arm.out.getID(): k for k, arm in enumerate(arms) if arm.out is not None}
        out = []
        for conn in node.getConnections():
            f, t, d = conn.getFrom().getID(), conn.getTo().getID(), conn.getDirection()
            if f not in arm_in or t not in arm_out or not conn.getFromLane().allows(VEHICLE_CLASS):
                continue
            if d not in SUMO_TURNS:
                raise ConfigError(
                    f"node {node.getID()}: connection {f} lane {conn.getFromLane().getIndex()} -> {t} has dir {d!r}; "
                    "only left, through and right turns are imported (U-turns are not)"
                )
            out.append((arm_in[f], arm_out[t], SUMO_TURNS[d], conn))
        return out

    def _arm_spec(self, node: Any, arm: _Road, index: dict[str, int]) -> ArmSpec:
        """Return the spec of one arm: a boundary road (its lengths) or a straight link to another junction."""
        inc, out = arm.inc_chain, arm.out_chain
        lanes_in, lanes_out = self._lanes(arm.inc), self._lanes(arm.out)
        for e, n in [(e, lanes_in) for e in inc[:-1]] + [(e, lanes_out) for e in out[1:]]:
            if self._lanes(e) != n:
                self.notes.append(
                    f"edge {e.getID()}: {self._lanes(e)} lanes; its road has {n} at junction {node.getID()}, "
                    "which it keeps"
                )
        ends = {end.getID() for end in arm.ends}
        far = [e for e in ends if e in index]
        heading = arm.bearing
        if not far:  # dead ends (or where a one-way road begins): the boundary
            if lanes_in < 1 or lanes_out < 1:
                raise ConfigError(
                    f"node {node.getID()}: its road at {heading:.0f} deg is one-way out of the network; a boundary "
                    "road needs lanes both ways here"
                )
            return ArmSpec(
                lanes_in,
                lanes_out,
                -1,
                sum(e.getLength() for e in inc),
                sum(e.getLength() for e in out),
                heading_deg=heading,
            )
        if len(ends) != 1:
            raise ConfigError(
                f"node {node.getID()}: the two directions of its road at {heading:.0f} deg end at different nodes "
                f"{sorted(ends)}; a road links one junction to one junction"
            )
        end = self.net.getNode(far[0])
        x0, y0 = node.getCoord()
        x1, y1 = end.getCoord()
        line = direction_bearing(_unit(x1 - x0, y0 - y1))
        if _angle_deg(line, heading) > STRAIGHT_DEG:
            raise ConfigError(
                f"the road from node {node.getID()} to node {end.getID()} bends (it leaves at {heading:.1f} deg, "
                f"the nodes lie at {line:.1f} deg); roads between junctions must be straight"
            )
        return ArmSpec(lanes_in, lanes_out, index[end.getID()], heading_deg=line)

    def _program(
        self, node: Any, arms: list[_Road], slots: list[int]
    ) -> tuple[tuple[tuple[str, ...], ...], tuple[float, ...]]:
        """Return the phase plan and the green durations [s] of ``node``'s traffic light (its first program)."""
        conns = self._turns(node, arms)
        owners = sorted({c.getTLSID() for *_, c in conns})
        if len(owners) != 1 or not owners[0]:
            raise ConfigError(
                f"node {node.getID()}: its links belong to traffic lights {owners}; one light per junction"
            )
        tl_id = owners[0]
        tl = next(tl for tl in self.net.getTrafficLights() if tl.getID() == tl_id)
        if any(c.getFrom().getToNode() is not node for c in self._tl_connections(tl)):
            raise ConfigError(f"traffic light {tl_id} drives several nodes; one light per junction is imported")
        program = next(iter(tl.getPrograms().values()))
        links: dict[str, list[int]] = {}
        for a, _, t, c in conns:
            links.setdefault(movement_name(slots[a], t), []).append(c.getTLLinkIndex())
        plan, green = [], []
        right_on_red: dict[str, list[int]] = {}
        for p, phase in enumerate(program.getPhases()):
            state = phase.state
            if "y" in state or "Y" in state:
                continue  # a transition: the core's own yellow and all-red
            on = []
            for mv, idx in sorted(links.items()):
                chars = {state[i] for i in idx}
                if chars <= {"G"}:
                    on.append(mv)
                elif "g" in chars and chars <= {"G", "g"}:
                    first = next(i for i in idx if state[i] == "g")
                    msg = (
                        f"traffic light {tl_id}, phase {p}: the {('left', 'through', 'right')[_turn_of(mv)]} turn "
                        f"{mv} (link {first}) has permissive green 'g'"
                    )
                    if self.permissive == "error":
                        raise ConfigError(
                            msg + "; a phase's movements may not conflict here (permissive='protected' makes the "
                            "turn wait for a phase of its own)"
                        )
                    self.notes.append(msg + "; it goes in no phase of its own")
                elif not chars <= {"r", "s"}:
                    raise ConfigError(
                        f"traffic light {tl_id}, phase {p}: movement {mv} (links {idx}) shows {''.join(state[i] for i in idx)!r}"
                        "; a movement is green or red on all its lanes"
                    )
                elif "s" in chars:
                    right_on_red.setdefault(mv, []).append(p)
            if on:
                plan.append(tuple(on))
                green.append(float(phase.duration))
        for mv, phases in sorted(right_on_red.items()):
            self.notes.append(f"traffic light {tl_id}: right on red 's' for {mv} (phases {phases}) is red here")
        if not plan:
            raise ConfigError(f"traffic light {tl_id}: no phase shows green to a whole movement")
        return tuple(plan), tuple(green)

    def _tl_connections(self, tl: Any) -> list[Any]:
        """Return the connections traffic light ``tl`` drives."""
        out = []
        for in_lane, out_lane, _ in tl.getConnections():
            out.extend(c for c in in_lane.getOutgoing() if c.getToLane() is out_lane)
        return out

    def _check_lanes(self, node: Any, arms: list[_Road], slots: list[int], jn: JunctionSpec) -> None:
        """Note every approach whose lanes SUMO lets make other turns than this model's lane rule does."""
        sumo: dict[tuple[int, int], set[int]] = {}
        for a, _, t, c in self._turns(node, arms):
            n = self._lanes(c.getFrom())
            median_first = n - 1 - c.getFromLane().getIndex()  # SUMO counts from the curb
            sumo.setdefault((slots[a], t), set()).add(median_first)
        for (slot, t), lanes in sorted(sumo.items()):
            ours = set(permitted_lanes(jn.arms[slot].lanes_in, t, jn.turns(slot)))  # type: ignore[union-attr]
            if ours != lanes:
                self.notes.append(
                    f"node {node.getID()}: {movement_name(slot, t)} uses lanes {sorted(ours)} (counted from the median); "
                    f"SUMO's connections use {sorted(lanes)}"
                )


def _turn_of(movement: str) -> int:
    return "LTR".index(movement[1])
