"""Any :class:`~evcorridor.network.spec.NetworkSpec` -> the lane graph the core runs on, and highway-env lanes.

One builder for every layout. Lanes get ids in a fixed order: the approach lanes of every
junction (arm by arm, median lane first), then the boundary exits, then the connectors
(approach, turn, lane; the regular path, then the wide one). Path conflicts are measured on
the connectors' geometry, once per junction shape (arms, their lanes and headings) and shared by every
junction of that shape.

Who may turn from which lane (lane 0 the median lane), the rule every approach is built with:

>>> [permitted_lanes(3, turn) for turn in (0, 1, 2)]  # left, through, right: an exclusive left lane
[(0,), (1, 2), (2,)]
>>> [permitted_lanes(2, turn) for turn in (0, 1, 2)]  # left+through and through+right
[(0,), (0, 1), (1,)]
>>> [permitted_lanes(2, turn, turns=(0, 2)) for turn in (0, 1, 2)]  # a T's stem: no through movement
[(0,), (), (1,)]
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from highway_env.road.lane import AbstractLane, CircularLane, LineType, PolyLaneFixedWidth, StraightLane
from highway_env.road.road import RoadNetwork

from evcorridor.errors import ConfigError
from evcorridor.network.lane_graph import (
    KIND_APPROACH,
    KIND_CONNECTOR,
    KIND_EXIT,
    PERM_EV,
    PERM_NORMAL,
    PERM_SHARED,
    LaneGraph,
)
from evcorridor.network.spec import (
    BENT_DEG,
    CONTROL_PRIORITY,
    MIN_LINK_M,
    JunctionSpec,
    NetworkSpec,
    direction_bearing,
    movement_code,
    movement_name,
    turn_target,
)

LANE_WIDTH = AbstractLane.DEFAULT_WIDTH  # 4 m, highway-env's default
CURB_RADIUS = 3.0  # extra box half-size beyond the lanes, room for right turns [m]
GIVE_WAY_CURB_M = 8.0  # ... at a give-way junction (a roundabout's entries and exits are wider curves) [m]
CONFLICT_DISTANCE = 3.0  # two paths closer than this (centre lines) conflict [m]
VEHICLE_WIDTH_M = 2.0  # two paths from one lane share the road until their centre lines are this far apart [m]
THROUGH_KINK_DEG = 2.0  # a through path bends between the headings of the lanes it joins beyond this angle [deg]
SHORT_ROAD_DECEL_MPS2 = 3.0  # a road between junctions is driven no faster than one can stop on it at this [m/s2]


def _right(d: np.ndarray) -> np.ndarray:
    """Unit vector to the right of heading ``d`` in screen coordinates."""
    return np.array([-d[1], d[0]])


def permitted_lanes(n: int, turn: int, turns: tuple[int, ...] = (0, 1, 2)) -> tuple[int, ...]:
    """Return the lanes (of ``n``) from which ordinary traffic may make ``turn`` (0 L, 1 T, 2 R) on an approach
    whose existing turns are ``turns``.

    With a through movement: three or more lanes give an exclusive left lane (0), through lanes and a
    shared through/right curb lane; two lanes left+through (0) and through+right (1). Without a left
    turn every lane carries through traffic. A T's stem (no through) splits its lanes: the median half
    turns left, the curb half right (one lane: both).
    """
    if turn not in turns:
        return ()
    if 1 not in turns:  # a stem: left and right only
        if 0 not in turns or 2 not in turns or n == 1:
            return tuple(range(n))
        k = max(n // 2, 1)  # left from the median lanes, right from the rest
        return tuple(range(k)) if turn == 0 else tuple(range(k, n))
    if turn == 0:
        return (0,)
    if turn == 2:
        return (n - 1,)
    if 0 not in turns or n == 1:
        return tuple(range(n))
    return tuple(range(1, n)) if n >= 3 else (0, 1)


def ordinary_lanes(jn: JunctionSpec, arm: int, turn: int) -> tuple[int, ...]:
    """Return the lanes of ``arm``'s approach from which ordinary traffic may make ``turn``: the arm's own
    ``lane_turns`` if it states them, else :func:`permitted_lanes`."""
    spec = jn.arms[arm]
    assert spec is not None
    if spec.lane_turns:
        return tuple(i for i, turns in enumerate(spec.lane_turns) if turn in turns)
    return permitted_lanes(spec.lanes_in, turn, jn.turns(arm))


def lane_shift(n: int, m: int, turn: int, normal: tuple[int, ...]) -> int:
    """Return the shift by which ``turn``'s paths from an approach of ``n`` lanes enter a road of ``m``: lane i
    into lane ``min(max(i - shift, 0), m - 1)``. Where the counts differ the median lanes line up for left turns,
    the curb lanes for right turns, and through lanes drop at the median (a left-turn bay ends); unless the lanes
    ordinary traffic makes the turn from (``normal``) would then share target lanes while others stay unused (a
    road's through lanes beside the median with right-turn lanes at its curb): then the nearest shift that keeps
    as many of them apart as there are target lanes for them."""
    preferred = 0 if turn == 0 else n - m if turn == 2 else max(n - m, 0)

    def apart(shift: int) -> int:
        return len({min(max(i - shift, 0), m - 1) for i in normal})

    best = min(len(normal), m)
    if not normal or apart(preferred) >= best:
        return preferred
    return min((s for s in range(-m, n + 1) if apart(s) >= best), key=lambda s: (abs(s - preferred), s))


def _has_exclusive_lefts(jn: JunctionSpec) -> bool:
    """Whether every approach with both a left and a through movement has an exclusive left lane."""
    for a in jn.arm_ids:
        turns = jn.turns(a)
        if 0 in turns and 1 in turns:
            if set(ordinary_lanes(jn, a, 0)) & set(ordinary_lanes(jn, a, 1)):
                return False
    return True


def default_phases(jn: JunctionSpec) -> tuple[tuple[str, ...], ...]:
    """Return a junction's default phase plan.

    Four arms: protected lefts where every left has its own lane (N-S through and right, N-S lefts,
    E-W through and right, E-W lefts), else split phasing (one approach at a time): a shared
    left+through lane would let one waiting left-turner block through traffic. Three arms (a T):
    the major road's through and right movements, its protected left, then the stem; split phasing
    for the major road when its left shares a lane.
    """
    arms = jn.arm_ids
    names = {a: [movement_name(a, t) for t in jn.turns(a)] for a in arms}
    if len(arms) == 4:
        if _has_exclusive_lefts(jn):
            return (("NT", "NR", "ST", "SR"), ("NL", "SL"), ("ET", "ER", "WT", "WR"), ("EL", "WL"))
        return tuple(tuple(names[a]) for a in arms)
    stem = next(a for a in arms if (a + 2) % 4 not in arms)
    major = [a for a in arms if a != stem]
    if _has_exclusive_lefts(jn):
        main = tuple(m for a in major for m in names[a] if m[1] != "L")
        lefts = tuple(m for a in major for m in names[a] if m[1] == "L")
        return tuple(p for p in (main, lefts, tuple(names[stem])) if p)
    return tuple(tuple(names[a]) for a in (*major, stem))


@dataclass
class Network:
    """A built network: lane graph for the core, highway-env lanes for drawing, and the spec it came from."""

    graph: LaneGraph
    road_network: RoadNetwork
    lanes: list[AbstractLane]  # highway-env lane object of every lane id
    spec: NetworkSpec
    phase_plans: tuple[tuple[tuple[str, ...], ...], ...]  # per junction: movement names green in each phase
    box_half_m: np.ndarray  # [J] distance from each junction centre to its stop lines [m]
    centres: np.ndarray  # [J, 2] junction centres [m]

    def __getstate__(self) -> dict:
        # highway-env's spline lanes hold local functions and do not pickle; they are
        # rebuilt from the spec (the arrays of the lane graph travel as they are)
        state = self.__dict__.copy()
        state["lanes"] = None
        state["road_network"] = None
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        fresh = build_network(self.spec)
        self.lanes, self.road_network = fresh.lanes, fresh.road_network

    @property
    def n_junctions(self) -> int:
        """Number of junctions."""
        return self.spec.n_junctions

    @property
    def phases(self) -> tuple[tuple[str, ...], ...]:
        """The phase plan every junction shares; ValueError when junctions differ (see ``phase_plans``)."""
        if any(p != self.phase_plans[0] for p in self.phase_plans):
            raise ValueError("junctions of this network have different phase plans: use network.phase_plans[j]")
        return self.phase_plans[0]

    @property
    def n(self) -> int:
        """Lanes per road where every road has the same count; ValueError otherwise (see ``graph.approach_n``)."""
        counts = set(self.graph.approach_n.tolist()) | set((self.graph.exit_lanes >= 0).sum(axis=1).tolist())
        if len(counts) != 1:
            raise ValueError("roads of this network have different lane counts: use graph.approach_n")
        return counts.pop()

    def movement_id(self, j: int, name: str) -> int:
        """Return the id (``core.mov_state`` index) of movement ``name`` (``"ST"``) at junction ``j``; KeyError if
        the junction has no such movement."""
        code = movement_code(name)
        movements = self.spec.junctions[j].movements()
        if code not in movements:
            raise KeyError(f"junction {j} has no movement {name}")
        return int(self.graph.movement_start[j]) + movements.index(code)

    def neighbour(self, j: int, arm: int) -> int:
        """Return the junction beyond ``arm`` of junction ``j``, -1 at the boundary or where there is no arm."""
        spec = self.spec.junctions[j].arms[arm]
        return -1 if spec is None else spec.to


def short_links(spec: NetworkSpec) -> list[tuple[int, int, int, float, float]]:
    """Return (junction, arm, junction it leads to, spacing [m], spacing needed [m]) of every road between two
    junctions too short for their two boxes (each as far out as its widest road and its arms' angles need) and
    ``MIN_LINK_M`` between them."""
    juncs = spec.junctions
    half = [_box_half(jn, LANE_WIDTH) for jn in juncs]
    out = []
    for j, jn in enumerate(juncs):
        for a in jn.arm_ids:
            to, shape = jn.arms[a].to, jn.arms[a].shape  # type: ignore[union-attr]
            straight = to >= 0 and (jn.far_arm(a) == (a + 2) % 4 or jn.skewed or juncs[to].skewed)
            d = math.hypot(juncs[to].x_m - jn.x_m, juncs[to].y_m - jn.y_m) if straight else math.inf
            if to >= 0 and shape:  # (a winding road: along its points)
                line = np.array([(jn.x_m, jn.y_m), *shape, (juncs[to].x_m, juncs[to].y_m)])
                d = float(np.linalg.norm(np.diff(line, axis=0), axis=1).sum())
            if d < half[j] + half[to] + MIN_LINK_M:
                out.append((j, a, to, d, half[j] + half[to] + MIN_LINK_M))
    return out


def short_link_error(link: tuple[int, int, int, float, float]) -> str:
    """Return the error message for one road of :func:`short_links`."""
    j, a, to, d, need = link
    return (
        f"junction spacing {d:.1f} m is too short (junction {j} arm {'NESW'[a]} to junction {to}): needs "
        f"at least {need:.0f} m, the two boxes and {MIN_LINK_M:.0f} m between"
    )


def check_spacing(spec: NetworkSpec) -> None:
    """Raise ConfigError naming the first road :func:`short_links` finds, if any."""
    short = short_links(spec)
    if short:
        raise ConfigError(short_link_error(short[0]))


def build_network(spec: NetworkSpec) -> Network:
    """Return the built network for ``spec``; raises ConfigError on an inconsistent spec or a bad phase plan (a
    :class:`PhaseConflict` lists the first such conflict of every junction that has one)."""
    spec.validate()
    check_spacing(spec)
    w, vmax = LANE_WIDTH, spec.speed_limit_mps
    juncs = spec.junctions
    n_j = len(juncs)
    half = np.array([_box_half(jn, w) for jn in juncs])
    centres = np.array([[jn.x_m, jn.y_m] for jn in juncs], dtype=np.float64).reshape(-1, 2)
    n_max = max(max(arm.lanes_in, arm.lanes_out) for jn in juncs for arm in jn.arms if arm is not None)
    solid, striped, none = LineType.CONTINUOUS, LineType.STRIPED, LineType.NONE

    hw: list[AbstractLane] = []
    rows_data: list[dict] = []
    net = RoadNetwork()

    def add(a_node: str, b_node: str, lane: AbstractLane, **row) -> int:
        net.add_lane(a_node, b_node, lane)
        hw.append(lane)
        rows_data.append(row)
        return len(hw) - 1

    def lines(i: int, n: int) -> tuple[LineType, LineType]:
        return (solid if i == 0 else striped, solid if i == n - 1 else none)

    def road(
        a_node: str, b_node: str, j: int, u: np.ndarray, n: int, d0: float, d1: float, limit: float, **row
    ) -> list[int]:
        # n straight lanes along arm direction u of junction j, from d0 to d1 metres out from its centre,
        # driving towards the centre (an approach) or away (an exit), at speed limit `limit`; lane 0 on the
        # driver's left
        heading = u if d1 > d0 else -u
        ids = []
        for i in range(n):
            off = (i + 0.5) * w * _right(heading)
            start, end = centres[j] + d0 * u + off, centres[j] + d1 * u + off
            lane = StraightLane(start, end, line_types=lines(i, n), speed_limit=limit)
            ids.append(add(a_node, b_node, lane, **row, speed=limit, speed_ev=limit * spec.ev_speed_factor))
        return ids

    def arc(
        a_node: str,
        b_node: str,
        j: int,
        arm: int,
        nb: int,
        nb_arm: int,
        n: int,
        limit: float,
        bent: bool = False,
        **row,
    ) -> list[int]:
        # n lanes from junction nb's box edge along its arm nb_arm to junction j's along arm: a roundabout's ring
        # (an arc joining the two headings) or a bent road between two junctions (a curve from one heading to
        # the other); lane 0 on the driver's left; its speed follows its radius
        d0, d1 = np.array(juncs[nb].direction(nb_arm)), -np.array(juncs[j].direction(arm))
        turn = 2 if d0[0] * d1[1] - d0[1] * d1[0] > 0 else 0  # (bending clockwise on screen: a right-hand arc)
        ids = []
        for i in range(n):
            p0 = centres[nb] + half[nb] * d0 + (i + 0.5) * w * _right(d0)
            p1 = centres[j] - half[j] * d1 + (i + 0.5) * w * _right(d1)
            if bent:
                lane, radius = _bend_path(p0, d0, p1, d1, lines(i, n))
            else:
                lane, radius = _turn_path(p0, d0, p1, d1, turn, lines(i, n))
            if lane.length < MIN_LINK_M:
                raise ConfigError(
                    f"junction {nb} arm {nb_arm} to junction {j}: the road is {lane.length:.0f} m long, "
                    f"needs at least {MIN_LINK_M:.0f} m"
                )
            bend_limit = float(np.sqrt(spec.turn_lateral_accel_mps2 * radius))
            speed = min(limit, bend_limit)
            # (a bent road: the ambulance as fast as on a straight one where the bend allows; a ring: as traffic)
            speed_ev = min(limit * spec.ev_speed_factor, bend_limit) if bent else speed
            ids.append(add(a_node, b_node, lane, **row, speed=speed, speed_ev=speed_ev))
        return ids

    def winding(a_node: str, b_node: str, j: int, arm: int, n: int, limit: float, **row) -> list[int]:
        # n lanes along a winding road (its spec's points) from junction nb's box edge to junction j's, driving
        # towards j, lane 0 on the driver's left beside the road's centre line; at the road's own limit (as SUMO
        # drives its edges, however they wind)
        spec_arm = juncs[j].arms[arm]
        assert spec_arm is not None
        nb = spec_arm.to
        centre = _winding_centre_line(
            centres[nb] + half[nb] * np.array(juncs[nb].direction(juncs[j].far_arm(arm))),
            centres[j] + half[j] * np.array(juncs[j].direction(arm)),
            np.array(spec_arm.shape[::-1], dtype=np.float64).reshape(-1, 2),
            (centres[nb], half[nb]),
            (centres[j], half[j]),
        )
        ids = []
        for i in range(n):
            lane = PolyLaneFixedWidth(
                [tuple(p) for p in _offset_right(centre, (i + 0.5) * w)], line_types=lines(i, n), speed_limit=limit
            )
            if lane.length < MIN_LINK_M:
                raise ConfigError(
                    f"junction {nb} to junction {j} arm {'NESW'[arm]}: the road is {lane.length:.0f} m long, "
                    f"needs at least {MIN_LINK_M:.0f} m"
                )
            ids.append(add(a_node, b_node, lane, **row, speed=limit, speed_ev=limit * spec.ev_speed_factor))
        return ids

    # Approach lanes: every junction, every arm (from a neighbour's box or the boundary).
    approach_of: dict[tuple[int, int], int] = {}
    app_lanes: list[list[int]] = []
    app_rows: list[tuple[int, int]] = []  # (junction, arm) of each approach
    entries: list[int] = []  # approach ids vehicles enter by: at the boundary (then, inner_entries, the links')
    for j, jn in enumerate(juncs):
        for arm in jn.arm_ids:
            spec_arm = jn.arms[arm]
            assert spec_arm is not None
            u = np.array(jn.direction(arm))
            nb, n = spec_arm.to, spec_arm.lanes_in
            if n < 1:
                continue  # one-way, leaving only
            a_id = len(app_rows)
            approach_of[(j, arm)] = a_id
            app_rows.append((j, arm))
            if nb < 0:
                entries.append(a_id)
            nodes = (f"s{j}_{arm}", f"ir{j}_{arm}")
            limit = vmax * spec_arm.speed_in_share
            headed = nb >= 0 and (jn.skewed or juncs[nb].skewed)  # (a road between headings: straight or bent)
            if nb >= 0 and spec_arm.shape:
                ids = winding(*nodes, j, arm, n, limit, kind=KIND_APPROACH, approach=a_id, junction=j)
            elif headed and spec.link_bend_deg(j, arm) > BENT_DEG:
                ids = arc(
                    *nodes,
                    j,
                    arm,
                    nb,
                    jn.far_arm(arm),
                    n,
                    limit,
                    kind=KIND_APPROACH,
                    approach=a_id,
                    junction=j,
                    bent=True,
                )
            elif nb >= 0 and not headed and jn.far_arm(arm) != (arm + 2) % 4:
                ids = arc(*nodes, j, arm, nb, jn.far_arm(arm), n, limit, kind=KIND_APPROACH, approach=a_id, junction=j)
            else:
                start_dist = (
                    np.linalg.norm(centres[nb] - centres[j]) - half[nb]
                    if nb >= 0
                    else half[j] + spec_arm.entry_length_m
                )
                ids = road(*nodes, j, u, n, start_dist, half[j], limit, kind=KIND_APPROACH, approach=a_id, junction=j)
            app_lanes.append(ids)
    if spec.inner_entries:  # every road between two junctions takes departures too, after the boundary's entries
        entries += [a for a, (j, arm) in enumerate(app_rows) if juncs[j].arms[arm].to >= 0]  # type: ignore[union-attr]
    # Boundary exits.
    exit_rows: list[tuple[int, int]] = []
    exit_lanes_list: list[list[int]] = []
    exit_of_arm: dict[tuple[int, int], int] = {}
    for j, jn in enumerate(juncs):
        for arm in jn.arm_ids:
            spec_arm = jn.arms[arm]
            assert spec_arm is not None
            if spec_arm.dest >= 0 or spec_arm.lanes_out < 1:
                continue  # (a link, or a one-way road into the network)
            u = np.array(jn.direction(arm))
            end_m = half[j] + spec_arm.exit_length_m
            limit = vmax * spec_arm.speed_out_share
            ids = road(f"il{j}_{arm}", f"x{j}_{arm}", j, u, spec_arm.lanes_out, half[j], end_m, limit, kind=KIND_EXIT)
            exit_of_arm[(j, arm)] = len(exit_rows)
            exit_rows.append((j, arm))
            exit_lanes_list.append(ids)

    # Movements (arm-major per junction) and connectors: every approach lane to every turn
    # (permission says who may use it).
    n_app = len(app_rows)
    next_approach = np.full((n_app, 3), -1, dtype=np.int64)
    exit_index = np.full((n_app, 3), -1, dtype=np.int64)
    approach_movement = np.full((n_app, 3), -1, dtype=np.int64)
    movement_start = np.zeros(n_j + 1, dtype=np.int64)
    conn_rows: list[tuple[int, int, int]] = []
    for j, jn in enumerate(juncs):
        movements = jn.movements()
        movement_start[j + 1] = movement_start[j] + len(movements)
        for local, (arm, turn) in enumerate(movements):
            a_id = approach_of[(j, arm)]
            approach_movement[a_id, turn] = movement_start[j] + local
            d0 = -np.array(jn.direction(arm))
            b = turn_target(arm, turn)
            d1 = np.array(jn.direction(b))
            nb = jn.arms[b].dest  # type: ignore[union-attr]
            if nb >= 0:
                nxt = approach_of[(nb, jn.out_far_arm(b))]
                target = app_lanes[nxt]
                next_approach[a_id, turn] = nxt
                share_out = juncs[nb].arms[jn.out_far_arm(b)].speed_in_share  # type: ignore[union-attr]
            else:
                target = exit_lanes_list[exit_of_arm[(j, b)]]
                exit_index[a_id, turn] = exit_of_arm[(j, b)]
                share_out = jn.arms[b].speed_out_share  # type: ignore[union-attr]
            # a path is no faster than the roads it joins (the lower limit where they differ)
            limit = vmax * min(jn.arms[arm].speed_in_share, share_out)  # type: ignore[union-attr]
            n, m = len(app_lanes[a_id]), len(target)
            normal = _give_way_lanes(jn, arm, turn, n) if jn.yield_entry else ordinary_lanes(jn, arm, turn)
            shift = lane_shift(n, m, turn, normal)
            # (a lane shared while the median one is an emergency lane; a give-way junction has none)
            shared = normal == (0,) and not jn.give_way
            for i in range(n):
                perm = PERM_NORMAL if i in normal else PERM_SHARED if shared and i == 1 else PERM_EV
                src = app_lanes[a_id][i]
                p0 = hw[src].position(hw[src].length, 0)
                base = min(max(i - shift, 0), m - 1)
                # the regular path into lane i, and a wider one into lane i + 1 that
                # cars take when lane i of the road they enter is an emergency lane
                for k, tgt in enumerate((base, base + 1)):
                    if tgt >= m or (k == 1 and jn.yield_entry):  # (a roundabout has no emergency lanes)
                        continue
                    p1 = hw[target[tgt]].position(0, 0)
                    lane, radius = _turn_path(p0, d0, p1, d1, turn, curved_through=spec.curved_through_paths)
                    speed = limit if turn == 1 else min(limit, float(np.sqrt(spec.turn_lateral_accel_mps2 * radius)))
                    if jn.yield_entry and turn == 1:
                        # a roundabout's ring between its arcs: no faster than the arcs either side
                        speed = min(speed, rows_data[src]["speed"], rows_data[target[tgt]]["speed"])
                    cid = add(
                        f"ir{j}_{arm}",
                        f"c{j}_{b}",
                        lane,
                        kind=KIND_CONNECTOR,
                        approach=a_id,
                        junction=j,
                        speed=speed,
                        speed_ev=speed * spec.ev_speed_factor if turn == 1 else speed,
                        perm=perm,
                        movement=int(approach_movement[a_id, turn]),
                        source=int(src),
                        next=int(target[tgt]),
                        wide=k,
                    )
                    conn_rows.append((int(src), turn + 3 * k, cid))

    n_total = len(hw)
    conn = np.full((n_total, 3), -1, dtype=np.int64)
    conn_wide = np.full((n_total, 3), -1, dtype=np.int64)
    for lane_id, key, cid in conn_rows:
        (conn if key < 3 else conn_wide)[lane_id, key % 3] = cid

    def col(key: str, default, dtype) -> np.ndarray:
        return np.array([r.get(key, default) for r in rows_data], dtype=dtype)

    def padded(groups: list[list[int]]) -> np.ndarray:
        out = np.full((len(groups), n_max), -1, dtype=np.int64)
        for r, ids in enumerate(groups):
            out[r, : len(ids)] = ids
        return out

    kind = col("kind", 0, np.int64)
    left = np.full(n_total, -1, dtype=np.int64)
    right = np.full(n_total, -1, dtype=np.int64)
    for link in (*app_lanes, *exit_lanes_list):
        for i in range(len(link)):
            if i > 0:
                left[link[i]] = link[i - 1]
            if i < len(link) - 1:
                right[link[i]] = link[i + 1]

    source = col("source", -1, np.int64)
    movement = col("movement", -1, np.int64)
    perm = col("perm", PERM_NORMAL, np.int64)
    junction = col("junction", -1, np.int64)
    wide = col("wide", 0, np.int64)
    conflict = np.zeros((n_total, n_total), dtype=bool)
    shared = np.zeros(n_total)
    give_way = np.zeros(n_total, dtype=bool)
    yields: dict[int, list[tuple[int, float]]] = {}
    # one measurement per junction shape, in the junction's own creation order of connectors
    shapes: dict[tuple, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    plans: list[tuple[tuple[str, ...], ...]] = []
    permitted_plans: list[tuple[tuple[str, ...], ...]] = []  # per junction and phase, its permitted movements
    local_mov: list[np.ndarray] = []
    clashes: list[PhaseConflict] = []  # (each junction's first: an importer resolves them all at once)
    for j, jn in enumerate(juncs):
        ids = np.flatnonzero((kind == KIND_CONNECTOR) & (junction == j))
        # (the shape: lanes, control, curb and where each arm points, which moves the paths of a skewed junction)
        key = (
            jn.control,
            jn.curb_m,
            *((a, arm.lanes_in, arm.lanes_out, arm.heading_deg) if arm else None for a, arm in enumerate(jn.arms)),
        )
        if key not in shapes:
            local = _path_conflicts(hw, ids, source)
            starts = _shared_starts(hw, ids, source)
            n_mov = len(jn.movements())
            mov_conflict = np.zeros((n_mov, n_mov), dtype=bool)
            normal = np.flatnonzero((perm[ids] == PERM_NORMAL) & (wide[ids] == 0))
            loc_m = movement[ids] - movement_start[j]
            for x in normal:
                for y in normal:
                    # two lanes of one movement merging (a dropped lane) take turns in the box, as the kernel
                    # does for any merging paths: no conflict between movements
                    if local[x, y] and loc_m[x] != loc_m[y]:
                        mov_conflict[loc_m[x], loc_m[y]] = True
            shapes[key] = (local, starts, mov_conflict)
        local, starts, mov_conflict = shapes[key]
        conflict[np.ix_(ids, ids)] = local
        shared[ids] = starts
        try:
            plan, permitted = _check_phases(j, jn, mov_conflict)
        except PhaseConflict as clash:
            clashes.append(clash)
            continue
        if clashes:
            continue
        plans.append(plan)
        permitted_plans.append(permitted)
        if jn.give_way:
            _give_way(hw, jn, ids, movement - movement_start[j], mov_conflict, give_way, yields)
        elif any(permitted):
            _permitted(hw, jn, plan, permitted, ids, movement - movement_start[j], mov_conflict, yields)
        local_mov.append(mov_conflict)

    if clashes:
        raise PhaseConflict(str(clashes[0]), clashes[0].junction, clashes[0].phase, clashes[0].movements, clashes)
    p_max = max(len(p) for p in plans)
    m_max = int(np.diff(movement_start).max())
    phase_mov = np.zeros((n_j, p_max, m_max), dtype=bool)
    phase_permitted = np.zeros((n_j, p_max, m_max), dtype=bool)
    ped_guard = np.full(int(movement_start[-1]), -1, dtype=np.int64)
    phase_walk = np.zeros((n_j, p_max), dtype=bool)
    for j, jn in enumerate(juncs):
        movements = jn.movements()
        index = {mv: k for k, mv in enumerate(movements)}
        for p, phase in enumerate(plans[j]):
            for name in phase:
                phase_mov[j, p, index[movement_code(name)]] = True
            for name in permitted_plans[j][p]:
                phase_permitted[j, p, index[movement_code(name)]] = True
        # pedestrians cross the arm a turn enters while that arm's traffic is red (its through movement,
        # or on a T's stem its first movement); a phase walks when it has through traffic or serves a stem
        for k, (arm, turn) in enumerate(movements):
            if turn == 1 or jn.give_way:  # (no signals, no pedestrian phases)
                continue
            b = turn_target(arm, turn)
            guard = (b, 1) if (b, 1) in index else next((mv for mv in movements if mv[0] == b), None)
            ped_guard[movement_start[j] + k] = index[guard] if guard is not None else -1
        stems = [a for a in jn.arm_ids if 1 not in jn.turns(a)]
        for p in range(len(plans[j])):
            on = [movements[k] for k in np.flatnonzero(phase_mov[j, p, : len(movements)])]
            phase_walk[j, p] = not jn.give_way and any(t == 1 or a in stems for a, t in on)

    approach_lanes = padded(app_lanes)
    next_lane = col("next", -1, np.int64)
    pairs = [yields.get(c, []) for c in range(n_total)]
    yield_ptr, yield_idx = _csr([[o for o, _ in p] for p in pairs])
    yield_at = np.array([m for p in pairs for _, m in p], dtype=np.float64)
    # merging where one path gives way to the other is settled by car following (ordered by the way left to the
    # merge), both ways
    merges: list[list[int]] = [[] for _ in range(n_total)]
    for c, p in enumerate(pairs):
        for o, _ in p:
            if next_lane[o] == next_lane[c]:
                merges[c].append(o)
                merges[o].append(c)
    merge_ptr, merge_idx = _csr(merges)
    merge_m = _shared_ends(hw, merges)
    junction_give_way = np.array([jn.give_way for jn in juncs], dtype=bool)
    at_priority = np.array(
        [juncs[int(j)].control == CONTROL_PRIORITY if j >= 0 else False for j in junction], dtype=bool
    )
    feed_ptr, feed_idx = _csr([[] for _ in range(n_total)], next_lane, kind == KIND_CONNECTOR)
    # lane choice looks one junction ahead where the lane a path leads to limits the turns there (a give-way
    # junction's spiral lanes): whether connector c's next lane serves each turn
    next_serves = np.ones((n_total, 3), dtype=bool)
    for c in np.flatnonzero(kind == KIND_CONNECTOR):
        nl = next_lane[c]
        if nl >= 0 and kind[nl] == KIND_APPROACH and juncs[junction[nl]].yield_entry:
            nc = conn[nl]
            next_serves[c] = (nc >= 0) & (perm[np.maximum(nc, 0)] == PERM_NORMAL)
    # the approach lanes where that matters: every lane of an approach one of whose paths leads to such a lane
    looks_ahead = np.zeros(n_total, dtype=bool)
    limited = np.flatnonzero((kind == KIND_CONNECTOR) & ~next_serves.all(axis=1))
    for a_id in set(col("approach", -1, np.int64)[limited].tolist()):
        looks_ahead[app_lanes[a_id]] = True
    speed, speed_ev = col("speed", vmax, np.float64), col("speed_ev", vmax, np.float64)
    _slow_short_roads(hw, app_rows, app_lanes, juncs, next_lane, kind, speed, speed_ev)
    graph = LaneGraph(
        length=np.array([ln.length for ln in hw], dtype=np.float64),
        speed=speed,
        speed_ev=speed_ev,
        kind=kind,
        left=left,
        right=right,
        approach=col("approach", -1, np.int64),
        junction=junction,
        next=next_lane,
        conn=conn,
        conn_wide=conn_wide,
        perm=perm,
        movement=movement,
        source=source,
        conflict=conflict,
        shared_m=shared,
        entry_lanes=approach_lanes[np.array(entries, dtype=np.int64)],
        exit_lanes=padded(exit_lanes_list),
        phase_movements=phase_mov,
        phase_permitted=phase_permitted,
        n_phases=np.array([len(p) for p in plans], dtype=np.int64),
        movement_start=movement_start,
        ped_guard=ped_guard,
        phase_walk=phase_walk,
        approach_lanes=approach_lanes,
        approach_n=np.array([len(ids) for ids in app_lanes], dtype=np.int64),
        approach_junction=np.array([r[0] for r in app_rows], dtype=np.int64),
        approach_arm=np.array([r[1] for r in app_rows], dtype=np.int64),
        approach_movement=approach_movement,
        entry_approach=np.array(entries, dtype=np.int64),
        next_approach=next_approach,
        exit_index=exit_index,
        exit_junction_arm=np.array(exit_rows, dtype=np.int64).reshape(-1, 2),
        junction_give_way=junction_give_way,
        junction_room_by_length=spec.exit_room_by_length & ~junction_give_way,
        give_way=give_way,
        look_back=give_way & at_priority,
        merge_ahead=~np.array([juncs[int(j)].yield_entry if j >= 0 else True for j in junction], dtype=bool)
        & (np.diff(merge_ptr) > 0),
        yield_ptr=yield_ptr,
        yield_idx=yield_idx,
        yield_at_m=yield_at,
        merge_ptr=merge_ptr,
        merge_idx=merge_idx,
        merge_m=merge_m,
        feed_ptr=feed_ptr,
        feed_idx=feed_idx,
        next_serves=next_serves,
        looks_ahead=looks_ahead,
    )
    return Network(graph, net, hw, spec, tuple(plans), half, centres)


class PhaseConflict(ConfigError):
    """A phase plan runs two movements together whose paths cross or merge: which junction, phase and movements (the
    first such); ``every``: the first of each junction that has one."""

    def __init__(
        self,
        message: str,
        junction: int,
        phase: int,
        movements: tuple[str, str],
        every: list[PhaseConflict] | None = None,
    ) -> None:
        super().__init__(message)
        self.junction, self.phase, self.movements = junction, phase, movements
        self.every: list[PhaseConflict] = every if every is not None else [self]


def _check_phases(
    j: int, jn: JunctionSpec, mov_conflict: np.ndarray
) -> tuple[tuple[tuple[str, ...], ...], tuple[tuple[str, ...], ...]]:
    """Return junction ``j``'s phase plan (its own or the default; each phase with every movement green in it,
    its permitted ones last) and each phase's permitted movements; raises ConfigError on a movement it does
    not have, two conflicting protected movements in one phase, or a permitted
    plan that does not match the phases."""
    index = {mv: k for k, mv in enumerate(jn.movements())}
    if jn.give_way:
        if jn.phases or jn.permitted:
            raise ConfigError(f"config field 'phases': junction {j} gives way (no signals) and takes no phase plan")
        return (tuple(movement_name(*mv) for mv in index),), ((),)  # one "phase": everyone may go, giving way
    phases = jn.phases or default_phases(jn)
    permitted = jn.permitted or tuple(() for _ in phases)
    if len(permitted) != len(phases):
        raise ConfigError(
            f"junction {j}: {len(permitted)} lists of permitted movements for {len(phases)} phases; one per phase"
        )

    def ids_of(names: tuple[str, ...], p: int) -> list[int]:
        out = []
        for name in names:
            code = movement_code(name)
            if code not in index:
                raise ConfigError(f"config field 'phases': junction {j} has no movement {name} (phase {p})")
            out.append(index[code])
        return out

    for p, (phase, allowed) in enumerate(zip(phases, permitted, strict=True)):
        both = set(phase) & set(allowed)
        if both:
            raise ConfigError(f"junction {j}, phase {p}: {sorted(both)} both protected and permitted")
        # (two permitted movements that cross take turns, whoever reaches the crossing first; so do opposing left
        # turns, which real junctions run together, where their paths cross on a small or skewed junction)
        ids_of(allowed, p)
        ids = ids_of(phase, p)
        for x in ids:
            for y in ids:
                mx, my = jn.movements()[x], jn.movements()[y]
                opposing_lefts = mx[1] == my[1] == 0 and mx[0] == (my[0] + 2) % 4
                if mov_conflict[x, y] and not opposing_lefts:
                    raise PhaseConflict(
                        f"config field 'phases': phase {p} {tuple(phase)!r} contains conflicting movements "
                        f"{movement_name(*mx)} and {movement_name(*my)}",
                        j,
                        p,
                        (movement_name(*mx), movement_name(*my)),
                    )
    return tuple(tuple(p) + tuple(a) for p, a in zip(phases, permitted, strict=True)), tuple(map(tuple, permitted))


def _box_half(jn: JunctionSpec, lane_width_m: float) -> float:
    """Return how far from junction ``jn``'s centre its approaches end and its exits begin [m]: its widest road,
    and where two neighbouring arms meet at less than a right angle, as far out as their roads need to clear each
    other (half-width / tan(angle / 2)), plus the curb. Two arms with no lanes between them (a one-way road leaving
    clockwise of one arriving: each keeps its lanes on its driver's right, away from the other) need nothing."""
    curb = jn.curb_m if jn.curb_m is not None else GIVE_WAY_CURB_M if jn.yield_entry else CURB_RADIUS
    if not jn.skewed:
        return jn.max_lanes * lane_width_m + curb
    arms = sorted(jn.arm_ids, key=lambda a: direction_bearing(jn.direction(a)))
    gaps = [
        (direction_bearing(jn.direction(b)) - direction_bearing(jn.direction(a))) % 360.0
        for a, b in zip(arms, arms[1:] + arms[:1], strict=True)
        if jn.arms[a].lanes_out or jn.arms[b].lanes_in  # type: ignore[union-attr]
    ]
    spread = max(1.0, 1.0 / np.tan(np.radians(min(gaps, default=180.0)) / 2.0))
    return jn.max_lanes * lane_width_m * spread + curb


def _turn_path(
    p0: np.ndarray,
    d0: np.ndarray,
    p1: np.ndarray,
    d1: np.ndarray,
    turn: int,
    line_types: tuple[LineType, LineType] = (LineType.NONE, LineType.NONE),
    curved_through: bool = False,
) -> tuple[AbstractLane, float]:
    """Return the path from p0 (heading d0) to p1 (heading d1) and its smallest radius [m]:
    straight for through (with ``curved_through``, a cubic Bezier between the two headings where the line from
    p0 to p1 is more than ``THROUGH_KINK_DEG`` off either: a road leaving a junction offset from the one
    arriving), a circular arc when the two offsets match, else a quadratic Bezier through the tangents'
    intersection."""
    if turn == 1:
        chord = (p1 - p0) / max(float(np.linalg.norm(p1 - p0)), 1e-9)
        if curved_through and min(float(chord @ d0), float(chord @ d1)) < np.cos(np.radians(THROUGH_KINK_DEG)):
            # (a straight line would leave its lane at an angle, towards the paths of the lanes beside it)
            return _bend_path(p0, d0, p1, d1, line_types)
        return StraightLane(p0, p1, line_types=line_types), np.inf
    n0 = _right(d0) if turn == 2 else -_right(d0)
    n1 = _right(d1) if turn == 2 else -_right(d1)
    t, u = np.linalg.solve(np.column_stack([n0, -n1]), p1 - p0)
    if abs(abs(t) - abs(u)) < 1e-6:
        centre, radius = p0 + t * n0, abs(t)
        phi0 = float(np.arctan2(*(p0 - centre)[::-1]))
        clockwise = turn == 2  # right turns sweep clockwise on screen (the phase grows)
        # (to where p1 lies: a quarter circle at a right angle, more or less on a skewed junction)
        sweep = (float(np.arctan2(*(p1 - centre)[::-1])) - phi0) % (2 * np.pi)
        phi1 = phi0 + (sweep if clockwise else sweep - 2 * np.pi)
        return CircularLane(centre, radius, phi0, phi1, clockwise=clockwise, line_types=line_types), radius
    a, _ = np.linalg.solve(np.column_stack([d0, -d1]), p1 - p0)
    corner = p0 + a * d0
    s = np.linspace(0.0, 1.0, 16)[:, None]
    pts = (1 - s) ** 2 * p0 + 2 * (1 - s) * s * corner + s**2 * p1
    return PolyLaneFixedWidth([tuple(p) for p in pts], line_types=line_types), min(abs(t), abs(u))


def _slow_short_roads(
    lanes: list[AbstractLane],
    app_rows: list[tuple[int, int]],
    app_lanes: list[list[int]],
    juncs: tuple[JunctionSpec, ...],
    next_lane: np.ndarray,
    kind: np.ndarray,
    speed: np.ndarray,
    speed_ev: np.ndarray,
) -> None:
    """Lower, in ``speed`` and ``speed_ev``, the speed of every road between two junctions too short to stop on from
    it at ``SHORT_ROAD_DECEL_MPS2`` and of the paths into it, so that a driver leaving one junction can always
    stop at the next one's line. Returns None."""
    feeding: dict[int, list[int]] = {}
    for c in np.flatnonzero(kind == KIND_CONNECTOR):
        feeding.setdefault(int(next_lane[c]), []).append(int(c))
    for (j, arm), ids in zip(app_rows, app_lanes, strict=True):
        if juncs[j].arms[arm].to < 0:  # type: ignore[union-attr]
            continue
        for ln in ids:
            cap = float(np.sqrt(2.0 * SHORT_ROAD_DECEL_MPS2 * lanes[ln].length))
            for lane in [ln, *feeding.get(ln, [])]:
                speed[lane] = min(speed[lane], cap)
                speed_ev[lane] = min(speed_ev[lane], cap)


def _bend_path(
    p0: np.ndarray, d0: np.ndarray, p1: np.ndarray, d1: np.ndarray, line_types: tuple[LineType, LineType]
) -> tuple[AbstractLane, float]:
    """Return a bent road from p0 (heading d0) to p1 (heading d1), a cubic Bezier whose control points lie a third
    of the way along each heading, and its smallest radius of curvature [m]."""
    k = float(np.linalg.norm(p1 - p0)) / 3.0
    c0, c1 = p0 + k * d0, p1 - k * d1
    s = np.linspace(0.0, 1.0, 33)[:, None]
    pts = (1 - s) ** 3 * p0 + 3 * (1 - s) ** 2 * s * c0 + 3 * (1 - s) * s**2 * c1 + s**3 * p1
    first = 3 * ((1 - s) ** 2 * (c0 - p0) + 2 * (1 - s) * s * (c1 - c0) + s**2 * (p1 - c1))
    second = 6 * ((1 - s) * (c1 - 2 * c0 + p0) + s * (p1 - 2 * c1 + c0))
    cross = np.abs(first[:, 0] * second[:, 1] - first[:, 1] * second[:, 0])
    radius = float(np.min(np.linalg.norm(first, axis=1) ** 3 / np.maximum(cross, 1e-12)))
    return PolyLaneFixedWidth([tuple(p) for p in pts], line_types=line_types), radius


def _winding_centre_line(
    p0: np.ndarray,
    p1: np.ndarray,
    shape: np.ndarray,
    start_box: tuple[np.ndarray, float],
    end_box: tuple[np.ndarray, float],
) -> np.ndarray:
    """Return [k, 2] the centre line of a winding road from p0 (a box edge) through the points of ``shape`` that
    lie outside both boxes (centre, half-size) to p1."""
    outside = [
        q
        for q in shape
        if all(np.linalg.norm(q - c) > h + LANE_WIDTH for c, h in (start_box, end_box))  # (clear of either box)
    ]
    points = [p0, *outside, p1]
    return np.array([q for k, q in enumerate(points) if k == 0 or np.linalg.norm(q - points[k - 1]) > 1e-6])


def _offset_right(line: np.ndarray, offset_m: float) -> np.ndarray:
    """Return polyline ``line`` [k, 2] moved ``offset_m`` to the right of its direction of travel, each corner
    along the bisector of its two segments' normals (mitred, at most twice the offset out)."""
    seg = np.diff(line, axis=0)
    seg /= np.linalg.norm(seg, axis=1, keepdims=True)
    normals = np.stack([-seg[:, 1], seg[:, 0]], axis=1)  # (screen coordinates, y down: the driver's right)
    at = np.vstack([normals[:1], normals[:-1] + normals[1:], normals[-1:]])
    at /= np.maximum(np.linalg.norm(at, axis=1, keepdims=True), 1e-12)
    cos = np.sum(at * np.vstack([normals[:1], normals]), axis=1)
    return line + at * (offset_m / np.maximum(cos, 0.5))[:, None]


def centre_points(lane: AbstractLane, stations: np.ndarray) -> np.ndarray:
    """Return [n, 2] the centre line of ``lane`` at ``stations`` along it [m]: ``lane.position(s, 0)`` for each,
    a polyline's and a straight lane's all at once (the same arithmetic, one call instead of one per point)."""
    stations = np.asarray(stations, dtype=np.float64)
    if isinstance(lane, PolyLaneFixedWidth):
        return np.stack([lane.curve.x_curve(stations), lane.curve.y_curve(stations)], axis=1)
    if isinstance(lane, StraightLane):
        return lane.start + stations[:, None] * lane.direction + 0.0 * lane.direction_lateral
    return np.array([lane.position(s, 0) for s in stations]).reshape(-1, 2)


def _path_conflicts(lanes: list[AbstractLane], ids: np.ndarray, source: np.ndarray) -> np.ndarray:
    """Return [k, k] booleans over connectors ``ids`` of one junction: paths that cross or merge.

    Connectors leaving the same approach lane share their first metres; the core keeps
    their vehicles apart by car following instead (``last_entrant`` in the kernel).
    """
    if len(ids) == 0:
        return np.zeros((0, 0), dtype=bool)
    samples = np.stack([centre_points(lanes[i], np.linspace(0, lanes[i].length, 24)) for i in ids])  # [k, 24, 2]
    src = source[ids]
    local = np.zeros((len(ids), len(ids)), dtype=bool)
    for a in range(len(ids) - 1):
        b = a + 1 + np.flatnonzero(src[a + 1 :] != src[a])  # the later paths from another approach lane
        # each one's closest approach to path a [m], over their 24 x 24 sample pairs
        gaps = np.linalg.norm(samples[a][None, :, None, :] - samples[b][:, None, :, :], axis=-1).min(axis=(1, 2))
        local[a, b] = local[b, a] = gaps < CONFLICT_DISTANCE
    return local


SHARE_STEP_M = 0.25  # spacing of the centre-line samples that measure where two paths share the road [m]


def _sampled(lane: AbstractLane, from_end: bool = False) -> np.ndarray:
    """Return [n, 2] ``lane``'s centre line every ``SHARE_STEP_M`` from its start (or back from its end)."""
    s = np.arange(0.0, lane.length, SHARE_STEP_M)
    return centre_points(lane, lane.length - s if from_end else s)


def _together_m(a: np.ndarray, b: np.ndarray) -> float:
    """Return how far [m] two centre lines, sampled from a common end (:func:`_sampled`), stay closer than a
    vehicle width."""
    n = min(len(a), len(b))
    apart = np.flatnonzero(np.linalg.norm(a[:n] - b[:n], axis=1) >= VEHICLE_WIDTH_M)
    return float(apart[0] if apart.size else n) * SHARE_STEP_M


def _shared_starts(lanes: list[AbstractLane], ids: np.ndarray, source: np.ndarray) -> np.ndarray:
    """Return [k] for each connector of ``ids`` the length along it [m] over which it still shares the road with
    another connector from the same approach lane (centre lines closer than a vehicle width)."""
    pts = {int(c): _sampled(lanes[c]) for c in ids}
    local = np.zeros(len(ids))
    for a, x in enumerate(ids):
        for y in ids:
            if x == y or source[x] != source[y]:
                continue
            local[a] = max(local[a], _together_m(pts[int(x)], pts[int(y)]))
    return local


def _shared_ends(lanes: list[AbstractLane], merges: list[list[int]]) -> np.ndarray:
    """Return, as merge_idx flattens ``merges`` (connector c -> the paths merging with it), the last metres [m]
    over which each pair of paths shares the road (centre lines closer than a vehicle width): where their
    vehicles could touch. Before that they run apart, however near their distances to the merge."""
    pts: dict[int, np.ndarray] = {}

    def back(c: int) -> np.ndarray:
        if c not in pts:
            pts[c] = _sampled(lanes[c], from_end=True)
        return pts[c]

    return np.array([_together_m(back(c), back(o)) for c, others in enumerate(merges) for o in others])


def _give_way_lanes(jn: JunctionSpec, arm: int, turn: int, n: int) -> tuple[int, ...]:
    """Return the lanes (of ``n``) of a give-way junction's ``arm`` that serve ``turn``: every lane, lane to lane,
    but on a priority approach of two or more lanes the curb lane only leaves (a spiral, as on a two-lane
    roundabout: no path crosses another lane's)."""
    if jn.arms[arm].priority and turn == 1 and n >= 2:  # type: ignore[union-attr]
        return tuple(range(n - 1))
    return tuple(range(n))


def _meeting_points(lanes: list[AbstractLane], own: np.ndarray, others: list[int]) -> list[tuple[int, float]]:
    """Return, for each connector of ``others``, the distance along it to where it first comes closer than
    ``CONFLICT_DISTANCE`` to any of the paths ``own`` (0 if it never does) [m]."""
    step = 0.5

    def points(c: int) -> np.ndarray:
        return centre_points(lanes[c], np.arange(0.0, lanes[c].length + step, step))

    mine = np.concatenate([points(int(c)) for c in own])
    out = []
    for o in others:
        near = np.linalg.norm(points(o)[:, None, :] - mine[None, :, :], axis=-1).min(axis=1) < CONFLICT_DISTANCE
        out.append((int(o), float(np.argmax(near) * step) if near.any() else 0.0))
    return out


def _permitted(
    lanes: list[AbstractLane],
    jn: JunctionSpec,
    plan: tuple[tuple[str, ...], ...],
    permitted: tuple[tuple[str, ...], ...],
    ids: np.ndarray,
    local_movement: np.ndarray,
    mov_conflict: np.ndarray,
    yields: dict[int, list[tuple[int, float]]],
) -> None:
    """List, for each connector of signalized junction ``jn`` whose movement is permitted in some phase, the
    connectors it gives way to there (those of the phase's protected movements it crosses or merges with)
    with the distance along each to where the paths meet. Returns None."""
    index = {mv: k for k, mv in enumerate(jn.movements())}
    for m in sorted({index[movement_code(n)] for names in permitted for n in names}):
        protected_with = {
            index[movement_code(n)]
            for phase, allowed in zip(plan, permitted, strict=True)
            if any(index[movement_code(a)] == m for a in allowed)
            for n in phase
            if n not in allowed
        }
        own = ids[local_movement[ids] == m]
        others = [int(o) for o in ids if local_movement[o] in protected_with and mov_conflict[m, local_movement[o]]]
        pairs = _meeting_points(lanes, own, others)
        for c in own:
            yields[int(c)] = pairs


def _give_way(
    lanes: list[AbstractLane],
    jn: JunctionSpec,
    ids: np.ndarray,
    local_movement: np.ndarray,
    mov_conflict: np.ndarray,
    give_way: np.ndarray,
    yields: dict[int, list[tuple[int, float]]],
) -> None:
    """Mark the connectors ``ids`` of unsignalized junction ``jn`` that give way and list, for each, the
    connectors it yields to, with the distance along each to where the paths first meet (closer than
    ``CONFLICT_DISTANCE``): every path of a movement it gives way to (``jn.gives_way``, else every priority
    arm's movement) that crosses or merges with its own (HCM's circulating flow: all its lanes). Returns None."""
    movements = jn.movements()
    index = {mv: k for k, mv in enumerate(movements)}
    yields_to = np.zeros((len(movements), len(movements)), dtype=bool)  # [minor, major]
    if jn.gives_way:
        for minor, major in jn.gives_way:
            yields_to[index[movement_code(minor)], index[movement_code(major)]] = True
    else:
        major = np.array([jn.arms[a].priority for a, _ in movements], dtype=bool)  # type: ignore[union-attr]
        yields_to[np.ix_(~major, major)] = True
    minor = yields_to.any(axis=1)  # (marked even where no path of theirs meets one they give way to)
    yields_to &= mov_conflict
    for m in sorted({int(x) for x in local_movement[ids]} & set(np.flatnonzero(minor).tolist())):
        own = ids[local_movement[ids] == m]  # (one movement's paths share their list: measured once)
        others = [int(o) for o in ids if yields_to[m, local_movement[o]]]
        pairs = _meeting_points(lanes, own, others)
        if jn.control == CONTROL_PRIORITY:
            # a path merging into the lane own enters meets it where they join, at its end, wherever they first
            # come close on a skewed junction: its vehicles count until they have left it
            ends = {tuple(np.round(lanes[int(c)].position(lanes[int(c)].length, 0), 3)) for c in own}
            pairs = [
                (o, lanes[o].length if tuple(np.round(lanes[o].position(lanes[o].length, 0), 3)) in ends else at)
                for o, at in pairs
            ]
        for c in own:
            give_way[c] = True
            yields[int(c)] = pairs


def _csr(groups: list[list[int]], parent: np.ndarray | None = None, mask: np.ndarray | None = None):
    """Return (ptr [L + 1], idx) of per-lane lists: ``groups``, or with ``parent``, the lanes ``i`` (where
    ``mask``) listed under ``parent[i]``."""
    if parent is not None:
        for i in np.flatnonzero(mask):
            groups[int(parent[i])].append(int(i))
    ptr = np.zeros(len(groups) + 1, dtype=np.int64)
    ptr[1:] = np.cumsum([len(g) for g in groups])
    idx = np.array([i for g in groups for i in g], dtype=np.int64)
    return ptr, idx
