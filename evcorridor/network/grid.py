"""Road networks of signalized four-arm junctions on a rectangular lattice.

One builder serves every env: the intersection is a 1x1 lattice, the corridor a 1xK
lattice (the arterial runs W-E, side streets are boundary arms), the grid an RxC one.
Screen coordinates as highway-env draws them (x right, y down). Arms are N, E, S, W
(clockwise); traffic keeps right. Lane 0 of every road is the median lane (the
emergency lane), lane n-1 the curb lane. Every junction box has the same geometry, so
path conflicts are computed once and shared.

Ids: junction ``j = r * cols + c``; approach ``j * 4 + arm`` (every junction has four
inbound approaches, from a neighbour or from the boundary); movement
``j * 12 + arm * 3 + turn``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from highway_env.road.lane import AbstractLane, CircularLane, LineType, PolyLaneFixedWidth, StraightLane
from highway_env.road.road import RoadNetwork

from evcorridor.network.lane_graph import (
    KIND_APPROACH,
    KIND_CONNECTOR,
    KIND_EXIT,
    PERM_EV,
    PERM_NORMAL,
    PERM_SHARED,
    LaneGraph,
)
from evcorridor.scenario.config import APPROACHES, TURNS, ConfigError

LANE_WIDTH = AbstractLane.DEFAULT_WIDTH  # 4 m, highway-env's default
CURB_RADIUS = 3.0  # extra box half-size beyond the lanes, room for right turns [m]
CONFLICT_DISTANCE = 3.0  # two paths closer than this (centre lines) conflict [m]
ARM_DIRECTION = {0: (0.0, -1.0), 1: (1.0, 0.0), 2: (0.0, 1.0), 3: (-1.0, 0.0)}  # outward unit vectors
TURN_TARGET = (1, 2, 3)  # turn -> arm offset: left = a+1, through = a+2, right = a+3


def _right(d: np.ndarray) -> np.ndarray:
    """Unit vector to the right of heading ``d`` in screen coordinates."""
    return np.array([-d[1], d[0]])


def permitted_lanes(n: int, turn: int) -> tuple[int, ...]:
    """Return the lanes from which ordinary traffic may make ``turn`` (0 L, 1 T, 2 R).

    Three or more lanes: an exclusive left lane (0), through lanes, a shared
    through/right curb lane. Two lanes: left+through (0) and through+right (1).
    """
    if turn == 0:
        return (0,)
    if turn == 2:
        return (n - 1,)
    return tuple(range(1, n)) if n >= 3 else (0, 1)


def default_phases(n: int) -> tuple[tuple[str, ...], ...]:
    """Return the default phase plan: protected lefts with >= 3 lanes, split phasing with 2.

    With two lanes the median lane is shared by left and through traffic, so a
    protected-left plan would let one waiting left-turner block the through lane.
    """
    if n >= 3:
        return (("NT", "NR", "ST", "SR"), ("NL", "SL"), ("ET", "ER", "WT", "WR"), ("EL", "WL"))
    return tuple(tuple(a + t for t in TURNS) for a in APPROACHES)


def movement_id(name: str) -> int:
    """Return the local movement id (arm * 3 + turn) of a name like ``"NT"``."""
    return APPROACHES.index(name[0]) * 3 + TURNS.index(name[1])


def movement_name(m: int) -> str:
    """Return the name (``"NT"``) of local movement id ``m``."""
    return APPROACHES[m % 12 // 3] + TURNS[m % 3]


@dataclass(frozen=True)
class GridSpec:
    """Geometry and speeds of a lattice network (units in the names)."""

    rows: int
    cols: int
    lanes: int
    spacing_x_m: tuple[float, ...]  # centre-to-centre distances between columns (cols - 1 values)
    spacing_y_m: tuple[float, ...]  # between rows (rows - 1 values)
    entry_length_m: tuple[float, float, float, float]  # boundary approach length per arm N, E, S, W
    exit_length_m: tuple[float, float, float, float]  # boundary exit length per arm
    speed_limit_mps: float
    turn_lateral_accel_mps2: float
    ev_speed_factor: float
    phases: tuple[tuple[str, ...], ...]


@dataclass
class Network:
    """A built network: lane graph for the core, highway-env lanes for drawing."""

    graph: LaneGraph
    road_network: RoadNetwork
    lanes: list[AbstractLane]  # highway-env lane object of every lane id
    phases: tuple[tuple[str, ...], ...]
    movement_conflicts: np.ndarray  # bool [12, 12], local movements of any junction
    n: int  # lanes per road
    box_half_size: float  # distance from a junction centre to its stop lines [m]
    rows: int
    cols: int
    centres: np.ndarray  # [J, 2] junction centres [m]
    spec: GridSpec

    def __getstate__(self) -> dict:
        # highway-env's spline lanes hold local functions and do not pickle; they are
        # rebuilt from the spec (the arrays of the lane graph travel as they are)
        state = self.__dict__.copy()
        state["lanes"] = None
        state["road_network"] = None
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        fresh = build_grid(self.spec)
        self.lanes, self.road_network = fresh.lanes, fresh.road_network

    @property
    def n_junctions(self) -> int:
        """Number of signalized junctions."""
        return self.rows * self.cols

    def neighbour(self, j: int, arm: int) -> int:
        """Return the junction beyond ``arm`` of junction ``j``, -1 at the boundary."""
        r, c = divmod(j, self.cols)
        dr, dc = {0: (-1, 0), 1: (0, 1), 2: (1, 0), 3: (0, -1)}[arm]
        r, c = r + dr, c + dc
        return r * self.cols + c if 0 <= r < self.rows and 0 <= c < self.cols else -1


def build_grid(spec: GridSpec) -> Network:
    """Return the lattice network for ``spec``; raises ConfigError on a bad phase plan."""
    n, w = spec.lanes, LANE_WIDTH
    half = n * w + CURB_RADIUS
    vmax = spec.speed_limit_mps
    rows, cols = spec.rows, spec.cols
    n_j = rows * cols
    for d in (*spec.spacing_x_m, *spec.spacing_y_m):
        if d < 2 * half + 20.0:
            raise ConfigError(f"junction spacing {d} m is too short: needs at least {2 * half + 20.0:.0f} m")
    xs = np.concatenate([[0.0], np.cumsum(spec.spacing_x_m)])
    ys = np.concatenate([[0.0], np.cumsum(spec.spacing_y_m)])
    centres = np.array([[xs[j % cols], ys[j // cols]] for j in range(n_j)])
    solid, striped, none = LineType.CONTINUOUS, LineType.STRIPED, LineType.NONE

    def neighbour(j: int, arm: int) -> int:
        r, c = divmod(j, cols)
        dr, dc = {0: (-1, 0), 1: (0, 1), 2: (1, 0), 3: (0, -1)}[arm]
        r, c = r + dr, c + dc
        return r * cols + c if 0 <= r < rows and 0 <= c < cols else -1

    hw: list[AbstractLane] = []
    rows_data: list[dict] = []
    net = RoadNetwork()

    def add(a_node: str, b_node: str, lane: AbstractLane, **row) -> int:
        net.add_lane(a_node, b_node, lane)
        hw.append(lane)
        rows_data.append(row)
        return len(hw) - 1

    def lines(i: int) -> tuple[LineType, LineType]:
        return (solid if i == 0 else striped, solid if i == n - 1 else none)

    # Approach lanes: every junction, every arm (from a neighbour's box or the boundary).
    approach_lanes = np.full((4 * n_j, n), -1, dtype=np.int64)
    entries: list[int] = []  # approach ids at the boundary
    for j in range(n_j):
        for arm in range(4):
            u = np.array(ARM_DIRECTION[arm])
            nb = neighbour(j, arm)
            start_dist = np.linalg.norm(centres[nb] - centres[j]) - half if nb >= 0 else half + spec.entry_length_m[arm]
            if nb < 0:
                entries.append(j * 4 + arm)
            for i in range(n):
                off = (i + 0.5) * w * _right(-u)
                start, end = centres[j] + start_dist * u + off, centres[j] + half * u + off
                approach_lanes[j * 4 + arm, i] = add(
                    f"s{j}_{arm}",
                    f"ir{j}_{arm}",
                    StraightLane(start, end, line_types=lines(i), speed_limit=vmax),
                    kind=KIND_APPROACH,
                    approach=j * 4 + arm,
                    lane_in_link=i,
                    junction=j,
                    speed=vmax,
                    speed_ev=vmax * spec.ev_speed_factor,
                )
    # Boundary exits.
    exit_rows: list[tuple[int, int]] = []
    exit_lanes_list: list[list[int]] = []
    exit_of_arm = -np.ones((n_j, 4), dtype=np.int64)
    for j in range(n_j):
        for arm in range(4):
            if neighbour(j, arm) >= 0:
                continue
            u = np.array(ARM_DIRECTION[arm])
            ids = []
            for i in range(n):
                off = (i + 0.5) * w * _right(u)
                start = centres[j] + half * u + off
                end = centres[j] + (half + spec.exit_length_m[arm]) * u + off
                ids.append(
                    add(
                        f"il{j}_{arm}",
                        f"x{j}_{arm}",
                        StraightLane(start, end, line_types=lines(i), speed_limit=vmax),
                        kind=KIND_EXIT,
                        lane_in_link=i,
                        speed=vmax,
                        speed_ev=vmax * spec.ev_speed_factor,
                    )
                )
            exit_of_arm[j, arm] = len(exit_rows)
            exit_rows.append((j, arm))
            exit_lanes_list.append(ids)

    # Connectors: every approach lane to every turn (permission says who may use it).
    next_approach = np.full((4 * n_j, 3), -1, dtype=np.int64)
    exit_index = np.full((4 * n_j, 3), -1, dtype=np.int64)
    conn_rows: list[tuple[int, int, int]] = []
    for j in range(n_j):
        for arm in range(4):
            d0 = -np.array(ARM_DIRECTION[arm])
            for turn in range(3):
                b = (arm + TURN_TARGET[turn]) % 4
                d1 = np.array(ARM_DIRECTION[b])
                nb = neighbour(j, b)
                if nb >= 0:
                    target = approach_lanes[nb * 4 + (b + 2) % 4]
                    next_approach[j * 4 + arm, turn] = nb * 4 + (b + 2) % 4
                else:
                    target = np.array(exit_lanes_list[exit_of_arm[j, b]])
                    exit_index[j * 4 + arm, turn] = exit_of_arm[j, b]
                normal = permitted_lanes(n, turn)
                for i in range(n):
                    perm = PERM_NORMAL if i in normal else PERM_SHARED if normal == (0,) and i == 1 else PERM_EV
                    src = approach_lanes[j * 4 + arm, i]
                    p0 = hw[src].position(hw[src].length, 0)
                    # the regular path into lane i, and a wider one into lane i + 1 that
                    # cars take when lane i of the road they enter is an emergency lane
                    for k, tgt in enumerate((i, i + 1)):
                        if tgt >= n:
                            continue
                        p1 = hw[target[tgt]].position(0, 0)
                        lane, radius = _turn_path(p0, d0, p1, d1, turn)
                        speed = vmax if turn == 1 else min(vmax, float(np.sqrt(spec.turn_lateral_accel_mps2 * radius)))
                        cid = add(
                            f"ir{j}_{arm}",
                            f"c{j}_{b}",
                            lane,
                            kind=KIND_CONNECTOR,
                            approach=j * 4 + arm,
                            lane_in_link=i,
                            junction=j,
                            speed=speed,
                            speed_ev=speed * spec.ev_speed_factor if turn == 1 else speed,
                            perm=perm,
                            movement=j * 12 + arm * 3 + turn,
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

    kind = col("kind", 0, np.int64)
    exit_lanes = np.array(exit_lanes_list, dtype=np.int64).reshape(-1, n)
    left = np.full(n_total, -1, dtype=np.int64)
    right = np.full(n_total, -1, dtype=np.int64)
    for group in (approach_lanes, exit_lanes):
        for link in group:
            for i in range(n):
                if i > 0:
                    left[link[i]] = link[i - 1]
                if i < n - 1:
                    right[link[i]] = link[i + 1]

    source = col("source", -1, np.int64)
    movement = col("movement", -1, np.int64)
    perm = col("perm", PERM_NORMAL, np.int64)
    conflict = _path_conflicts(hw, kind, source, col("junction", -1, np.int64))
    shared = _shared_starts(hw, kind, source, col("junction", -1, np.int64))
    # Junction 0's local conflicts stand for every junction (same geometry).
    mov_conflict = np.zeros((12, 12), dtype=bool)
    regular = col("wide", 0, np.int64) == 0
    normal = np.flatnonzero(
        (kind == KIND_CONNECTOR) & (perm == PERM_NORMAL) & regular & (col("junction", -1, np.int64) == 0)
    )
    for x in normal:
        for y in normal:
            if conflict[x, y]:
                mov_conflict[movement[x] % 12, movement[y] % 12] = True

    phases = spec.phases or default_phases(n)
    phase_mov = np.zeros((n_j, len(phases), 12), dtype=bool)
    for p, phase in enumerate(phases):
        ids = [movement_id(m) for m in phase]
        for x in ids:
            for y in ids:
                if mov_conflict[x, y]:
                    raise ConfigError(
                        f"config field 'phases': phase {p} {phase!r} contains conflicting movements "
                        f"{movement_name(x)} and {movement_name(y)}"
                    )
        phase_mov[:, p, ids] = True
    # pedestrians: a turn enters arm b = (arm + TURN_TARGET[turn]) % 4, whose crosswalk walks while
    # b's through movement is red in a phase that has a through movement
    ped_guard = np.array(
        [-1 if t == 1 else ((a + TURN_TARGET[t]) % 4) * 3 + 1 for _ in range(n_j) for a in range(4) for t in range(3)],
        dtype=np.int64,
    )
    phase_walk = phase_mov[:, :, [a * 3 + 1 for a in range(4)]].any(axis=2)

    graph = LaneGraph(
        length=np.array([ln.length for ln in hw], dtype=np.float64),
        speed=col("speed", vmax, np.float64),
        speed_ev=col("speed_ev", vmax, np.float64),
        kind=kind,
        left=left,
        right=right,
        approach=col("approach", -1, np.int64),
        lane_in_link=col("lane_in_link", 0, np.int64),
        junction=col("junction", -1, np.int64),
        next=col("next", -1, np.int64),
        conn=conn,
        conn_wide=conn_wide,
        perm=perm,
        movement=movement,
        source=source,
        conflict=conflict,
        shared_m=shared,
        entry_lanes=approach_lanes[np.array(entries, dtype=np.int64)],
        exit_lanes=exit_lanes,
        phase_movements=phase_mov,
        n_phases=np.full(n_j, len(phases), dtype=np.int64),
        movement_start=np.arange(n_j + 1, dtype=np.int64) * 12,
        ped_guard=ped_guard,
        phase_walk=phase_walk,
        approach_lanes=approach_lanes,
        entry_approach=np.array(entries, dtype=np.int64),
        next_approach=next_approach,
        exit_index=exit_index,
        exit_junction_arm=np.array(exit_rows, dtype=np.int64).reshape(-1, 2),
    )
    return Network(graph, net, hw, tuple(tuple(p) for p in phases), mov_conflict, n, half, rows, cols, centres, spec)


def _turn_path(p0: np.ndarray, d0: np.ndarray, p1: np.ndarray, d1: np.ndarray, turn: int) -> tuple[AbstractLane, float]:
    """Return the path from p0 (heading d0) to p1 (heading d1) and its smallest radius [m]:
    straight for through, a circular arc when the two offsets match, else a quadratic
    Bezier through the tangents' intersection."""
    none = LineType.NONE
    if turn == 1:
        return StraightLane(p0, p1, line_types=(none, none)), np.inf
    n0 = _right(d0) if turn == 2 else -_right(d0)
    n1 = _right(d1) if turn == 2 else -_right(d1)
    t, u = np.linalg.solve(np.column_stack([n0, -n1]), p1 - p0)
    if abs(abs(t) - abs(u)) < 1e-6:
        centre, radius = p0 + t * n0, abs(t)
        phi0 = float(np.arctan2(*(p0 - centre)[::-1]))
        clockwise = turn == 2  # right turns sweep clockwise on screen
        phi1 = phi0 + (np.pi / 2 if clockwise else -np.pi / 2)
        return CircularLane(centre, radius, phi0, phi1, clockwise=clockwise, line_types=(none, none)), radius
    a, _ = np.linalg.solve(np.column_stack([d0, -d1]), p1 - p0)
    corner = p0 + a * d0
    s = np.linspace(0.0, 1.0, 16)[:, None]
    pts = (1 - s) ** 2 * p0 + 2 * (1 - s) * s * corner + s**2 * p1
    return PolyLaneFixedWidth([tuple(p) for p in pts], line_types=(none, none)), min(abs(t), abs(u))


def _path_conflicts(
    lanes: list[AbstractLane], kind: np.ndarray, source: np.ndarray, junction: np.ndarray
) -> np.ndarray:
    """Return [L, L] booleans: connectors of one junction whose paths cross or merge.

    Connectors leaving the same approach lane share their first metres; the core keeps
    their vehicles apart by car following instead (``last_entrant`` in the kernel).
    Every box has the same shape, so junction 0's pattern is translated to the others.
    """
    n_total = len(lanes)
    out = np.zeros((n_total, n_total), dtype=bool)
    ids0 = np.flatnonzero((kind == KIND_CONNECTOR) & (junction == 0))
    samples = {i: np.array([lanes[i].position(s, 0) for s in np.linspace(0, lanes[i].length, 24)]) for i in ids0}
    local = np.zeros((len(ids0), len(ids0)), dtype=bool)
    for a, x in enumerate(ids0):
        for b, y in enumerate(ids0):
            if a < b and source[x] != source[y]:
                d = np.linalg.norm(samples[x][:, None, :] - samples[y][None, :, :], axis=-1).min()
                local[a, b] = local[b, a] = d < CONFLICT_DISTANCE
    for j in np.unique(junction[kind == KIND_CONNECTOR]):
        ids = np.flatnonzero((kind == KIND_CONNECTOR) & (junction == j))  # same creation order as junction 0
        out[np.ix_(ids, ids)] = local
    return out


def _shared_starts(
    lanes: list[AbstractLane], kind: np.ndarray, source: np.ndarray, junction: np.ndarray, width_m: float = 2.0
) -> np.ndarray:
    """Return [L] for each connector the length along it [m] over which it still shares the road with
    another connector from the same approach lane (centre lines closer than a vehicle ``width_m``);
    0 for other lanes. Junction 0's pattern is translated to the others (same box shape)."""
    out = np.zeros(len(lanes))
    ids0 = np.flatnonzero((kind == KIND_CONNECTOR) & (junction == 0))
    step = 0.25
    pts = {int(c): np.array([lanes[c].position(s, 0) for s in np.arange(0.0, lanes[c].length, step)]) for c in ids0}
    local = np.zeros(len(ids0))
    for a, x in enumerate(ids0):
        for y in ids0:
            if x == y or source[x] != source[y]:
                continue
            n = min(len(pts[int(x)]), len(pts[int(y)]))
            apart = np.flatnonzero(np.linalg.norm(pts[int(x)][:n] - pts[int(y)][:n], axis=1) >= width_m)
            local[a] = max(local[a], (apart[0] if apart.size else n) * step)
    for j in np.unique(junction[kind == KIND_CONNECTOR]):
        out[np.flatnonzero((kind == KIND_CONNECTOR) & (junction == j))] = local
    return out
