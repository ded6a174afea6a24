"""A road network as data: junctions, their arms, lane counts, links and phase plans.

A generator (``lattice.py``, ``arterial.py``, ...) writes a :class:`NetworkSpec`; one builder
(:func:`evcorridor.network.build.build_network`) turns any spec into the lane graph the core
runs on and the lanes highway-env draws. Nothing downstream knows which generator made it.

Arms are the compass directions N, E, S, W (clockwise, screen coordinates: x right, y down),
each pointing away from the junction centre; a junction has three or four of them. An arm may
point elsewhere (``heading_deg``, a compass bearing): its slot still names it and says which
turn leads where (from N a left turn leaves by E), its heading says where its road lies, and the
builder draws the paths between headings (a skewed junction). An arm
is a two-way road: ``lanes_in`` lanes arrive at the junction along it (its approach),
``lanes_out`` lanes leave (its exit). It leads either to another junction (``to``, whose
opposite arm, or ``to_arm``, leads back) or out of the network (a boundary entry and exit). A
one-way road has 0 lanes in one direction. Lane 0 of every road is the median lane (the
emergency lane; on a one-way road the leftmost), the last one the curb lane. A road between two
arms that do not face each other along one straight line (``to_arm`` set, e.g. a roundabout's
ring) is drawn as an arc.

A divided road whose two carriageways end at different junctions is one arm whose leaving lanes
go elsewhere (``out_to``, ``out_to_arm``) than its arriving lanes come from (``to``).

A junction is signalized (``control="signal"``: its phase plan says who may go) or gives way
without signals: a give-way entry (``control="yield"``, where a roundabout's arm meets its ring:
movements from its ``priority`` arms go first, the others enter only into a gap in every
priority movement they cross or merge with; every lane lane to lane, a priority road's curb lane
only leaving), or a priority junction (``control="priority"``, an unsignalized crossroads: the
lanes as at a signal, and the movements that give way and to which in ``gives_way``, pairs of
movement names, else as at a give-way entry from the arms' ``priority``). A phase
may also let movements go *permitted* (``permitted``, e.g. a left turn across oncoming traffic):
green, but giving way, by the same gap acceptance, to the phase's protected movements they cross
or merge with.

A movement is an approach and a turn (0 left, 1 through, 2 right): it exists where the arm it
turns into exists. Its name is the arm letter and the turn letter, ``"NT"``, ``"WL"``.

>>> road = ArmSpec(lanes_in=2, lanes_out=2, to=-1, entry_length_m=100.0, exit_length_m=100.0)
>>> t_junction = JunctionSpec(0.0, 0.0, arms=(None, road, road, road))  # no N arm
>>> [movement_name(arm, turn) for arm, turn in t_junction.movements()]
['EL', 'ET', 'SL', 'SR', 'WT', 'WR']
>>> movement_code("WL"), ARMS[turn_target(ARM_W, 0)]  # from the west a left turn leaves by the north arm
((3, 0), 'N')
>>> from dataclasses import replace
>>> skewed = JunctionSpec(0.0, 0.0, arms=(replace(road, heading_deg=20.0), road, road, road))
>>> [round(float(x), 3) for x in skewed.direction(ARM_N)], skewed.direction(ARM_E)  # the N arm points NNE
([0.342, -0.94], (1.0, 0.0))
>>> corner = JunctionSpec(0.0, 0.0, arms=(None, None, road, road))
>>> NetworkSpec((corner,), 13.9, 2.0, 1.3, max_route_junctions=1).validate()
Traceback (most recent call last):
...
evcorridor.errors.ConfigError: junction 0 has 2 arms: a junction needs three or four
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

from evcorridor.errors import ConfigError
from evcorridor.scenario.config import APPROACHES as ARMS
from evcorridor.scenario.config import TURNS

ARM_N, ARM_E, ARM_S, ARM_W = range(4)  # compass arms, the index into ARMS (clockwise)
ARM_DIRECTION: dict[int, tuple[float, float]] = {0: (0.0, -1.0), 1: (1.0, 0.0), 2: (0.0, 1.0), 3: (-1.0, 0.0)}
"""Outward unit vector of each arm (screen coordinates)."""
TURN_TARGET: tuple[int, ...] = (1, 2, 3)
"""Turn -> arm offset: from arm ``a`` a left turn leaves by arm ``a + 1``, through ``a + 2``, right ``a + 3`` (mod 4)."""
MIN_LINK_M = 8.0  # shortest road between two junction boxes: room for one car standing [m]
MAX_BEND_DEG = 90.0  # a road between two junctions leaves each at most this far off the line joining them [deg]
BENT_DEG = 1e-4  # ... and above this, it bends: drawn as a curve between the two ends' headings [deg]
TURN_ANGLE_DEG = (10.0, 150.0)  # a left or right turn bends by this much at least and at most (a fork: little) [deg]
THROUGH_BEND_DEG = 60.0  # a through movement bends by at most this much [deg]
STRAIGHT_TOL = 1e-6  # a road between junctions lies along its arms: sine of the angle allowed
CONTROL_SIGNAL, CONTROL_YIELD, CONTROL_PRIORITY = "signal", "yield", "priority"
TURN_NAMES = ("left", "through", "right")


def check_lane_turns(where: str, arm: ArmSpec, turns: tuple[int, ...]) -> None:
    """Raise ConfigError unless ``arm.lane_turns`` is empty or gives every approach lane some of the arm's
    ``turns`` and every one of them some lane (``where`` names the arm)."""
    if not arm.lane_turns:
        return
    if len(arm.lane_turns) != arm.lanes_in:
        raise ConfigError(f"{where}: lane_turns lists {len(arm.lane_turns)} lanes; the arm has {arm.lanes_in} arriving")
    for i, lane in enumerate(arm.lane_turns):
        if not lane or not set(lane) <= set(turns):
            raise ConfigError(f"{where}: lane {i} serves turns {lane}; each lane needs some of the arm's turns {turns}")
    missing = set(turns) - {t for lane in arm.lane_turns for t in lane}
    if missing:
        raise ConfigError(f"{where}: no lane serves {[TURN_NAMES[t] for t in sorted(missing)]}")


def bearing_direction(bearing_deg: float) -> tuple[float, float]:
    """Return the outward unit vector (screen coordinates) of a compass bearing [deg, clockwise from north]."""
    rad = math.radians(bearing_deg)
    return (math.sin(rad), -math.cos(rad))


def direction_bearing(d: tuple[float, float]) -> float:
    """Return the compass bearing [deg, 0-360] of outward screen direction ``d`` (the inverse of the above)."""
    return math.degrees(math.atan2(d[0], -d[1])) % 360.0


def turn_target(arm: int, turn: int) -> int:
    """Return the arm a vehicle arriving along ``arm`` leaves by after ``turn``."""
    return (arm + TURN_TARGET[turn]) % 4


def movement_name(arm: int, turn: int) -> str:
    """Return the name (``"NT"``) of the movement from ``arm`` with ``turn``."""
    return ARMS[arm] + TURNS[turn]


def movement_code(name: str) -> tuple[int, int]:
    """Return (arm, turn) of a movement name like ``"NT"``; raises ConfigError on an unknown name."""
    if len(name) != 2 or name[0] not in ARMS or name[1] not in TURNS:
        raise ConfigError(f"unknown movement {name!r}: an arm of {ARMS} and a turn of {TURNS}, e.g. 'NT'")
    return ARMS.index(name[0]), TURNS.index(name[1])


@dataclass(frozen=True)
class ArmSpec:
    """One arm of a junction: a two-way road (units in the names)."""

    lanes_in: int  # lanes arriving at the junction (its approach); 0: one-way, leaving only
    lanes_out: int  # lanes leaving it (its exit); 0: one-way, arriving only
    to: int = -1  # junction at the far end; -1: the network boundary
    entry_length_m: float = 0.0  # boundary arms: length of the entry approach
    exit_length_m: float = 0.0  # boundary arms: length of the exit
    to_arm: int = -1  # the arm of junction ``to`` this road ends at; -1: the opposite arm (a straight road)
    priority: bool = False  # give-way junctions: traffic arriving along this arm has the right of way
    heading_deg: float | None = None  # compass bearing the arm points along [deg]; None: its slot's (N 0, E 90, ...)
    # per approach lane (median first), the turns ordinary traffic may make from it; (): the lane rule of
    # evcorridor.network.build.permitted_lanes (an imported network states its own, as its connections are)
    lane_turns: tuple[tuple[int, ...], ...] = ()
    # turns that do not exist from this approach although the arm they lead into has lanes out (an imported
    # junction whose file has no connection for them); (): none
    no_turns: tuple[int, ...] = ()
    speed_in_share: float = 1.0  # speed limit of the lanes arriving along this arm, a share of the network's (0, 1]
    speed_out_share: float = 1.0  # ... of the lanes leaving along it to the boundary (a link: the far arm's _in)
    # a divided road whose two carriageways end at different junctions: where the lanes leaving along this arm
    # go (a junction, or -1 the boundary, then ``exit_length_m``) and the arm they arrive along there (-1: the
    # opposite one); None: where the arriving lanes come from (``to``, ``to_arm``)
    out_to: int | None = None
    out_to_arm: int = -1
    # a road between two junctions that winds (an imported loop road): the points its centre line passes through
    # on the way, from this junction to the other (network coordinates [m]; the other end's arm lists them
    # reversed); (): straight, or a curve between its two ends' headings
    shape: tuple[tuple[float, float], ...] = ()

    @property
    def dest(self) -> int:
        """Return the junction the lanes leaving along this arm lead to (-1: the boundary)."""
        return self.to if self.out_to is None else self.out_to


@dataclass(frozen=True)
class JunctionSpec:
    """A junction: centre, arms by compass direction (None: no arm), how it is controlled, phase plan."""

    x_m: float
    y_m: float
    arms: tuple[ArmSpec | None, ArmSpec | None, ArmSpec | None, ArmSpec | None]
    phases: tuple[tuple[str, ...], ...] = ()  # movement names green in each phase; (): the default plan
    control: str = "signal"  # "signal" or "yield" (give way, see the module docstring)
    # per phase of ``phases``, movements also green in it but permitted, not protected: they give way to the
    # phase's movements they cross or merge with (HCM's permitted left turn); (): none
    permitted: tuple[tuple[str, ...], ...] = ()
    # unsignalized junctions: (minor, major) pairs, movement ``minor`` gives way to ``major`` where their paths
    # cross or merge; (): every movement of an arm without priority to every movement of a priority arm
    gives_way: tuple[tuple[str, str], ...] = ()
    # how far the box reaches beyond its widest road, room for the turns' curves [m]; None: the builder's default
    # for its control (``build.CURB_RADIUS``, ``build.GIVE_WAY_CURB_M``)
    curb_m: float | None = None

    @property
    def give_way(self) -> bool:
        """Whether this junction has no signals (a give-way entry or a priority junction)."""
        return self.control in (CONTROL_YIELD, CONTROL_PRIORITY)

    @property
    def yield_entry(self) -> bool:
        """Whether this is a give-way entry (``control="yield"``: a roundabout's lanes, lane to lane)."""
        return self.control == CONTROL_YIELD

    @property
    def arm_ids(self) -> tuple[int, ...]:
        """Return the compass arms this junction has, in order."""
        return tuple(a for a in range(4) if self.arms[a] is not None)

    def direction(self, arm: int) -> tuple[float, float]:
        """Return the outward unit vector of ``arm`` (screen coordinates): its heading's, else its slot's."""
        spec = self.arms[arm]
        if spec is None or spec.heading_deg is None:
            return ARM_DIRECTION[arm]
        return bearing_direction(spec.heading_deg)

    @property
    def skewed(self) -> bool:
        """Whether any arm has a heading of its own (not its slot's compass direction)."""
        return any(arm is not None and arm.heading_deg is not None for arm in self.arms)

    def smallest_angle_deg(self) -> float:
        """Return the smallest angle between two neighbouring arms [deg] (90 at a compass junction)."""
        bearings = sorted(direction_bearing(self.direction(a)) for a in self.arm_ids)
        gaps = [(b - a) % 360.0 for a, b in zip(bearings, bearings[1:] + bearings[:1], strict=True)]
        return min(gaps)

    def turns(self, arm: int) -> tuple[int, ...]:
        """Return the turns that exist from ``arm`` (traffic arrives along it and the arm they lead into
        has lanes leaving)."""
        spec = self.arms[arm]
        if spec is None or spec.lanes_in < 1:
            return ()
        out = (self.arms[turn_target(arm, t)] for t in range(3))
        return tuple(t for t, o in enumerate(out) if o is not None and o.lanes_out >= 1 and t not in spec.no_turns)

    def movements(self) -> tuple[tuple[int, int], ...]:
        """Return every movement (arm, turn), arm-major: the junction's local movement order."""
        return tuple((a, t) for a in self.arm_ids for t in self.turns(a))

    def far_arm(self, arm: int) -> int:
        """Return the arm of junction ``arms[arm].to`` that the road along ``arm`` ends at."""
        spec = self.arms[arm]
        assert spec is not None
        return (arm + 2) % 4 if spec.to_arm < 0 else spec.to_arm

    def out_far_arm(self, arm: int) -> int:
        """Return the arm of junction ``arms[arm].dest`` that the lanes leaving along ``arm`` arrive along."""
        spec = self.arms[arm]
        assert spec is not None
        if spec.out_to is None:
            return self.far_arm(arm)
        return (arm + 2) % 4 if spec.out_to_arm < 0 else spec.out_to_arm

    @property
    def max_lanes(self) -> int:
        """Return the most lanes any road of this junction has in one direction."""
        return max(max(arm.lanes_in, arm.lanes_out) for arm in self.arms if arm is not None)


@dataclass(frozen=True)
class NetworkSpec:
    """Everything the builder needs: junctions and the speeds on their roads."""

    junctions: tuple[JunctionSpec, ...]
    speed_limit_mps: float
    turn_lateral_accel_mps2: float  # turning speed = sqrt(this * path radius), at most the limit
    ev_speed_factor: float  # the ambulance's desired speed / limit on straight paths
    max_route_junctions: int  # longest route a vehicle may be drawn, in junctions
    name: str = field(default="network", compare=False)
    # at a signal a driver enters only if the lane after it has room for it: True, room left by the lengths (plus
    # gaps) of the vehicles on that lane, SUMO's rule (an imported network); False, behind its last vehicle if that
    # one stands, else the whole lane (a moving queue makes room as fast as one follows it; the built-in networks)
    exit_room_by_length: bool = False
    # a through path between a lane and one offset from its line: True, a curve leaving and joining the two lanes
    # along their headings (an imported network, as SUMO's internal lanes); False, a straight line (the built-in
    # networks, whose offset through paths keep their released shape)
    curved_through_paths: bool = False
    # vehicles may also depart at the start of every road between two junctions (an imported network: SUMO's trips
    # begin on any edge); those entries follow the boundary's, in approach order
    inner_entries: bool = False
    # a through movement bends by at most this much (an imported network: as far as SUMO names some straight) [deg]
    through_bend_deg: float = THROUGH_BEND_DEG

    @property
    def n_junctions(self) -> int:
        """Return the number of junctions."""
        return len(self.junctions)

    def validate(self) -> None:
        """Raise ConfigError naming the first inconsistency: a junction with fewer than three arms or an unknown
        control, a road with no lanes, a link whose two ends disagree (lanes, geometry), a boundary arm without
        the lengths of its directions, a give-way entry without priority arms, a negative curb, a bad ``gives_way``."""
        for j, jn in enumerate(self.junctions):
            if len(jn.arm_ids) < 3:
                raise ConfigError(f"junction {j} has {len(jn.arm_ids)} arms: a junction needs three or four")
            if jn.control not in (CONTROL_SIGNAL, CONTROL_YIELD, CONTROL_PRIORITY):
                raise ConfigError(f"junction {j}: control {jn.control!r} is not 'signal', 'yield' or 'priority'")
            has_major = any(jn.arms[a].priority and jn.turns(a) for a in jn.arm_ids)  # type: ignore[union-attr]
            if jn.yield_entry and not has_major:
                raise ConfigError(f"junction {j}: a give-way junction needs an arm with priority traffic")
            if jn.curb_m is not None and not jn.curb_m >= 0.0:
                raise ConfigError(f"junction {j}: curb_m = {jn.curb_m} m; it must be at least 0")
            check_gives_way(f"junction {j}", jn)
            if jn.skewed:
                check_headings(f"junction {j}", jn, self.through_bend_deg)
            for a in jn.arm_ids:
                arm = jn.arms[a]
                assert arm is not None
                where = f"junction {j} arm {ARMS[a]}"
                if arm.lanes_in < 0 or arm.lanes_out < 0 or arm.lanes_in + arm.lanes_out < 1:
                    raise ConfigError(f"{where}: a road needs at least one lane (lanes_in, lanes_out >= 0)")
                if not (0.0 < arm.speed_in_share <= 1.0 and 0.0 < arm.speed_out_share <= 1.0):
                    raise ConfigError(f"{where}: speed shares must be in (0, 1], the network's limit the highest")
                if not set(arm.no_turns) <= {0, 1, 2}:
                    raise ConfigError(f"{where}: no_turns {arm.no_turns} must be turns 0 (left), 1, 2 (right)")
                if arm.no_turns and arm.lanes_in > 0 and not jn.turns(a):
                    raise ConfigError(
                        f"{where}: its {arm.lanes_in} arriving lanes lead nowhere (no_turns {arm.no_turns})"
                    )
                check_lane_turns(where, arm, jn.turns(a))
                if (arm.to < 0 and arm.lanes_in > 0 and arm.entry_length_m <= 0) or (
                    arm.dest < 0 and arm.lanes_out > 0 and arm.exit_length_m <= 0
                ):
                    raise ConfigError(f"{where}: a boundary arm needs positive entry and exit lengths")
                for k in (arm.to, arm.dest):
                    if k >= 0 and (k >= len(self.junctions) or k == j):
                        raise ConfigError(f"{where}: leads to junction {k}, which does not exist")
                # the leaving lanes: junction dest's arm there arrives from here (a one-way road: its one
                # direction; the other end's arm may be a divided road's)
                if arm.dest >= 0 and arm.lanes_out > 0:
                    b = jn.out_far_arm(a)
                    other = self.junctions[arm.dest].arms[b] if 0 <= b < 4 else None
                    if other is None or other.to != j or self.junctions[arm.dest].far_arm(b) != a:
                        raise ConfigError(f"{where}: junction {arm.dest} has no arm {ARMS[b % 4]} leading back")
                    if other.lanes_in != arm.lanes_out:
                        raise ConfigError(f"{where}: lane counts disagree with junction {arm.dest}'s end of the road")
                if arm.to < 0 or arm.lanes_in == 0:
                    continue
                b = jn.far_arm(a)  # the arriving lanes: junction to's arm there leaves towards here
                other = self.junctions[arm.to].arms[b] if 0 <= b < 4 else None
                if other is None or other.dest != j or self.junctions[arm.to].out_far_arm(b) != a:
                    raise ConfigError(f"{where}: junction {arm.to} has no arm {ARMS[b % 4]} leading back")
                if other.lanes_out != arm.lanes_in:
                    raise ConfigError(f"{where}: lane counts disagree with junction {arm.to}'s end of the road")
                nb = self.junctions[arm.to]
                dx, dy = jn.direction(a)
                along = (nb.x_m - jn.x_m) * dx + (nb.y_m - jn.y_m) * dy
                if arm.shape or other.shape:  # a winding road: both ends list its points
                    if other.shape != tuple(reversed(arm.shape)):
                        raise ConfigError(
                            f"{where}: its shape and junction {arm.to}'s end of the road disagree (each end lists the "
                            "road's points from itself to the other)"
                        )
                elif jn.skewed or nb.skewed:  # a road between headings: straight, or bending from one to the other
                    if self.link_bend_deg(j, a) > MAX_BEND_DEG:
                        raise ConfigError(
                            f"{where}: junction {arm.to} does not lie along that arm: the road would leave an end "
                            f"{self.link_bend_deg(j, a):.0f} deg off the line joining them (at most "
                            f"{MAX_BEND_DEG:.0f} deg)"
                        )
                elif b == (a + 2) % 4:
                    across = (nb.x_m - jn.x_m) * dy - (nb.y_m - jn.y_m) * dx
                    ex, ey = nb.direction(b)
                    tol = (
                        1e-9
                        if not (jn.skewed or nb.skewed)
                        else STRAIGHT_TOL * math.hypot(nb.x_m - jn.x_m, nb.y_m - jn.y_m)
                    )
                    if along <= 0 or abs(across) > tol or abs(ex + dx) + abs(ey + dy) > 2 * STRAIGHT_TOL:
                        raise ConfigError(
                            f"{where}: junction {arm.to} does not lie along that arm (between compass arms a road is "
                            "straight, both ends' arms along it at opposite headings; where an end has a heading of "
                            f"its own it may bend, leaving each end at most {MAX_BEND_DEG:.0f} deg off the line "
                            "joining them)"
                        )
                elif b == a or along <= 0:
                    raise ConfigError(f"{where}: an arc to junction {arm.to}'s arm {ARMS[b]} must turn, outwards")

    def link_bend_deg(self, j: int, arm: int) -> float:
        """Return how far the road along junction ``j``'s ``arm`` (to the junction opposite) leaves either end off
        the line joining the two junctions [deg]: 0 for a straight road, else it bends (a curve between the
        two ends' headings)."""
        jn = self.junctions[j]
        spec = jn.arms[arm]
        assert spec is not None and spec.to >= 0
        nb = self.junctions[spec.to]
        chord = (nb.x_m - jn.x_m, nb.y_m - jn.y_m)
        worst = 0.0
        for (x, y), (cx, cy) in ((jn.direction(arm), chord), (nb.direction(jn.far_arm(arm)), (-chord[0], -chord[1]))):
            cos = (x * cx + y * cy) / max(math.hypot(cx, cy), 1e-12)
            worst = max(worst, math.degrees(math.acos(max(-1.0, min(1.0, cos)))))
        return worst


def check_gives_way(where: str, jn: JunctionSpec) -> None:
    """Raise ConfigError (starting with ``where``) unless ``jn.gives_way`` pairs movements the junction has, on an
    unsignalized junction, with no circle of movements each giving way to the next (two giving way to each
    other, or one to itself, among them)."""
    if not jn.gives_way:
        return
    if not jn.give_way:
        raise ConfigError(f"{where}: 'gives_way' is for junctions without signals; a signal's phases say who goes")
    names = {movement_name(*mv) for mv in jn.movements()}
    for minor, major in jn.gives_way:
        for name in (minor, major):
            if name not in names:
                raise ConfigError(f"{where}: gives_way names movement {name!r}, which it does not have")
    cycle = gives_way_cycle(jn.gives_way)
    if cycle:
        raise ConfigError(
            f"{where}: gives_way goes round in a circle ({' -> '.join(cycle)}: each gives way to the next), "
            "which could leave them all waiting"
        )


def gives_way_cycle(pairs: tuple[tuple[str, str], ...]) -> list[str] | None:
    """Return a circle of movements in (minor, major) ``pairs``, each giving way to the next, the first repeated
    at the end (``["NT", "WT", "NT"]``), or None if there is none.

    >>> gives_way_cycle((("NT", "ET"), ("ET", "WL"), ("WL", "NT")))  # (from the first name in sorted order)
    ['ET', 'WL', 'NT', 'ET']
    >>> gives_way_cycle((("NT", "ET"), ("ET", "WL"))) is None
    True
    """
    ahead: dict[str, list[str]] = {}
    for minor, major in pairs:
        ahead.setdefault(minor, []).append(major)

    def cycle_from(path: list[str]) -> list[str] | None:
        for nxt in ahead.get(path[-1], []):
            if nxt in path:
                return path[path.index(nxt) :] + [nxt]
            found = cycle_from([*path, nxt])
            if found:
                return found
        return None

    for start in sorted(ahead):
        cycle = cycle_from([start])
        if cycle:
            return cycle
    return None


def check_headings(where: str, jn: JunctionSpec, through_bend_deg: float = THROUGH_BEND_DEG) -> None:
    """Raise ConfigError (starting with ``where``) unless the arms of skewed junction ``jn`` lie clockwise in slot
    order (N, E, S, W) and every turn bends as its name says: left and right by ``TURN_ANGLE_DEG``, through by at
    most ``through_bend_deg``."""
    bearings = [direction_bearing(jn.direction(a)) for a in jn.arm_ids]
    start = bearings[0]
    turned = [(b - start) % 360.0 for b in bearings]
    if any(y <= x for x, y in itertools.pairwise(turned)):
        names = ", ".join(f"{ARMS[a]} {b:.0f}" for a, b in zip(jn.arm_ids, bearings, strict=True))
        raise ConfigError(f"{where}: arm headings {names} [deg] are not clockwise in the order N, E, S, W")
    for a in jn.arm_ids:
        for t in jn.turns(a):
            b = turn_target(a, t)
            (x0, y0), (x1, y1) = jn.direction(a), jn.direction(b)
            # the bend: 180 deg minus the angle between the two arms' outward directions
            bend = 180.0 - math.degrees(math.acos(max(-1.0, min(1.0, x0 * x1 + y0 * y1))))
            low, high = (0.0, through_bend_deg) if t == 1 else TURN_ANGLE_DEG
            if not low <= bend <= high:
                raise ConfigError(
                    f"{where}: movement {movement_name(a, t)} bends by {bend:.0f} deg; "
                    f"a {TURN_NAMES[t]} movement must bend by {low:.0f}-{high:.0f} deg (move the arm headings)"
                )
