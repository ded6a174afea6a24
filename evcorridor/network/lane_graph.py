"""The compact lane graph the traffic core runs on: plain arrays, no objects.

Every lane of the network (approach lanes, junction connectors, exit lanes) has an
integer id. Vehicles store a lane id and a position along it; everything the core
needs about lanes is a lookup in the arrays below.

>>> from evcorridor.network.intersection import build_intersection
>>> from evcorridor.scenario.config import IntersectionConfig
>>> g = build_intersection(IntersectionConfig(lanes=3)).graph
>>> g.n_lanes, g.n_approaches
(84, 4)
>>> west = g.approach_at(0, 3)  # junction 0, arm W
>>> median = int(g.approach_lanes[west, 0])
>>> int(g.kind[median]) == KIND_APPROACH, float(g.length[median])
(True, 250.0)
>>> [int(g.perm[c]) for c in g.conn[median]]  # its left, through, right paths: PERM_NORMAL, then PERM_EV
[0, 2, 2]
>>> g.serving_phase(west, 1)  # the phase giving its through movement green
2
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Lane kinds
KIND_APPROACH = 0  # ends at a stop line; the next lane depends on the vehicle's turn
KIND_CONNECTOR = 1  # a path through a junction box, from one approach lane to one exit lane
KIND_EXIT = 2  # leaves a junction; next lane is lane_next (-1: the network ends)

# Connector permissions
PERM_NORMAL = 0  # ordinary traffic may use it
PERM_SHARED = 1  # ordinary traffic may use it while the emergency lane of its approach is open
PERM_EV = 2  # only the ambulance may use it

# Signal state of a movement
SIG_RED, SIG_YELLOW, SIG_GREEN = 0, 1, 2


@dataclass
class LaneGraph:
    """Arrays describing every lane; index = lane id (see module docstring).

    Approaches are numbered in the builder's order (junction by junction, arm by arm); rows of
    ``[A, n_max]`` and ``[X, n_max]`` arrays are padded with -1 past an approach's or exit's lanes.
    Junction ``j``'s movements are ids ``movement_start[j]`` .. ``movement_start[j + 1] - 1``; its
    local movement ``m`` (``id - movement_start[j]``) indexes ``phase_movements[j, :, m]``.
    """

    length: np.ndarray  # float64 [L] lane length [m]
    speed: np.ndarray  # float64 [L] speed limit for ordinary vehicles [m/s]
    speed_ev: np.ndarray  # float64 [L] desired speed of the ambulance [m/s]
    kind: np.ndarray  # int64 [L] KIND_*
    left: np.ndarray  # int64 [L] neighbour lane towards the median, -1 if none
    right: np.ndarray  # int64 [L] neighbour lane towards the curb, -1 if none
    approach: np.ndarray  # int64 [L] approach id (approach lanes, connectors), else -1
    junction: np.ndarray  # int64 [L] junction at the end (approach) or inside (connector), -1
    next: np.ndarray  # int64 [L] next lane for connectors / exits; -1 = leaves the network
    conn: np.ndarray  # int64 [L, 3] connector for (approach lane, turn), -1 if none
    conn_wide: np.ndarray  # int64 [L, 3] the same turn into the next lane over (lane i -> i + 1), -1 if none
    perm: np.ndarray  # int64 [L] PERM_* of a connector
    movement: np.ndarray  # int64 [L] movement id of a connector, -1
    source: np.ndarray  # int64 [L] approach lane a connector starts from, -1
    conflict: np.ndarray  # bool [L, L] connectors of one junction whose paths cross or merge
    shared_m: np.ndarray  # float64 [L] connectors: length along which it shares the road with a sibling [m]
    # int64 [E, n_max] approach lanes of each network entry (a boundary approach; with NetworkSpec.inner_entries,
    # then every link's), -1 padded
    entry_lanes: np.ndarray
    exit_lanes: np.ndarray  # int64 [X, n_max] lanes of each network exit, -1 padded
    phase_movements: np.ndarray  # bool [J, P_max, M_max] local movements green in each phase
    phase_permitted: np.ndarray  # bool [J, P_max, M_max] ... of them, those permitted (giving way: yield_idx)
    n_phases: np.ndarray  # int64 [J] phases of each junction (rows of phase_movements past it are unused)
    movement_start: np.ndarray  # int64 [J + 1] first movement id of each junction
    ped_guard: np.ndarray  # int64 [M] local movement whose red lets pedestrians cross where movement m enters, -1
    phase_walk: np.ndarray  # bool [J, P_max] the phase carries pedestrian crossings
    approach_lanes: np.ndarray  # int64 [A, n_max] lanes of each approach, median lane first, -1 padded
    approach_n: np.ndarray  # int64 [A] lanes of each approach
    approach_junction: np.ndarray  # int64 [A] junction each approach ends at
    approach_arm: np.ndarray  # int64 [A] its compass arm there (0 N, 1 E, 2 S, 3 W)
    approach_movement: np.ndarray  # int64 [A, 3] movement id of each turn (0 L, 1 T, 2 R), -1 if none
    entry_approach: np.ndarray  # int64 [E] approach id of each entry
    next_approach: np.ndarray  # int64 [A, 3] approach reached by a turn, -1 if it leaves the network or is none
    exit_index: np.ndarray  # int64 [A, 3] exit reached by a turn, -1 if it stays in the network or is none
    exit_junction_arm: np.ndarray  # int64 [X, 2] junction and arm of each exit
    junction_give_way: np.ndarray  # bool [J] give-way junction (no signals; its one "phase" lets everyone go)
    # bool [J] signals whose drivers enter only with room on the lane after by the lengths on it (NetworkSpec's
    # exit_room_by_length)
    junction_room_by_length: np.ndarray
    give_way: np.ndarray  # bool [L] connectors that give way (from an arm without priority at a give-way junction)
    # bool [L] give-way connectors of priority junctions: their drivers count as priority traffic for the junction
    # after it already, as far as they could get there within the lag (one taking its gap there need not stop)
    look_back: np.ndarray
    # bool [L] connectors of priority junctions and signals (a permitted turn) merging with another path into one lane:
    # a driver before its line already keeps behind a vehicle on a merging path nearer the merge (the roundabout's
    # entries keep their released dynamics: their drivers see such a vehicle once on their own path)
    merge_ahead: np.ndarray
    yield_ptr: np.ndarray  # int64 [L + 1] connector c gives way (always, or while permitted) to yield_idx[...]
    yield_idx: np.ndarray  # int64 the priority connectors crossing or merging with its movement
    yield_at_m: np.ndarray  # float64 (as yield_idx) how far along that connector the two movements meet [m]
    merge_ptr: np.ndarray  # int64 [L + 1] the connectors one of which gives way to the other, merging into the
    merge_idx: np.ndarray  # int64 same next lane as connector c (merge_idx[merge_ptr[c]:merge_ptr[c + 1]])
    merge_m: np.ndarray  # float64 (as merge_idx) the last metres over which the two paths share the road [m]
    feed_ptr: np.ndarray  # int64 [L + 1] lane q is entered from connectors feed_idx[feed_ptr[q]:feed_ptr[q + 1]]
    feed_idx: np.ndarray  # int64
    next_serves: np.ndarray  # bool [L, 3] connector c's next lane serves turn t there (False only where a give-way
    # junction's lane limits its turns: lane choice looks one junction ahead there)
    looks_ahead: np.ndarray  # bool [L] approach lanes whose approach has such a path (the only ones that look ahead)

    @property
    def lane_entry(self) -> np.ndarray:
        """Return int64 [L] the entry (row of ``entry_lanes``) each lane belongs to, -1 for none."""
        out = np.full(self.n_lanes, -1, dtype=np.int64)
        for e, row in enumerate(self.entry_lanes):
            out[row[row >= 0]] = e
        return out

    @property
    def n_lanes(self) -> int:
        """Number of lanes (approach, connector and exit) in the graph."""
        return int(self.length.shape[0])

    @property
    def n_junctions(self) -> int:
        """Number of signalized junctions."""
        return int(self.phase_movements.shape[0])

    @property
    def n_approaches(self) -> int:
        """Number of approaches (inbound roads at a junction)."""
        return int(self.approach_lanes.shape[0])

    def approach_at(self, junction: int, arm: int) -> int:
        """Return the approach id arriving at ``junction`` along compass ``arm``, -1 if it has no such arm."""
        hit = np.flatnonzero((self.approach_junction == junction) & (self.approach_arm == arm))
        return int(hit[0]) if hit.size else -1

    def junction_approaches(self, junction: int) -> np.ndarray:
        """Return the approach ids of ``junction``, in arm order."""
        return np.flatnonzero(self.approach_junction == junction)

    def exit_at(self, junction: int, arm: int) -> int:
        """Return the network exit leaving ``junction`` along ``arm``, -1 if that arm is not a boundary exit."""
        hit = np.flatnonzero((self.exit_junction_arm[:, 0] == junction) & (self.exit_junction_arm[:, 1] == arm))
        return int(hit[0]) if hit.size else -1

    def approach_lane_ids(self) -> np.ndarray:
        """Return every approach lane, approach by approach, median lane first (the detector row order)."""
        lanes = self.approach_lanes.reshape(-1)
        return lanes[lanes >= 0]

    def approach_row_start(self) -> np.ndarray:
        """Return [A + 1]: approach ``a``'s lanes are rows ``start[a]`` .. ``start[a + 1] - 1`` of
        ``approach_lane_ids()``."""
        return np.concatenate([[0], np.cumsum(self.approach_n)]).astype(np.int64)

    def local_movement(self, approach: int, turn: int) -> int:
        """Return the local movement index (``phase_movements``' last axis) of ``turn`` at ``approach``, -1 if none."""
        m = int(self.approach_movement[approach, turn])
        return m - int(self.movement_start[self.approach_junction[approach]]) if m >= 0 else -1

    def serving_phases(self, approach: int, turn: int) -> np.ndarray:
        """Return the phases of ``approach``'s junction in which ``turn`` there is green (empty if none)."""
        m = self.local_movement(approach, turn)
        if m < 0:
            return np.zeros(0, dtype=np.int64)
        j = int(self.approach_junction[approach])
        return np.flatnonzero(self.phase_movements[j, : self.n_phases[j], m])

    def serving_phase(self, approach: int, turn: int) -> int:
        """Return the first phase serving ``turn`` at ``approach``, -1 if none does."""
        phases = self.serving_phases(approach, turn)
        return int(phases[0]) if phases.size else -1
