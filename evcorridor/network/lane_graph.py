"""The compact lane graph the traffic core runs on: plain arrays, no objects.

Every lane of the network (approach lanes, junction connectors, exit lanes) has an
integer id. Vehicles store a lane id and a position along it; everything the core
needs about lanes is a lookup in the arrays below.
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
    """Arrays describing every lane; index = lane id (see module docstring)."""

    length: np.ndarray  # float64 [L] lane length [m]
    speed: np.ndarray  # float64 [L] speed limit for ordinary vehicles [m/s]
    speed_ev: np.ndarray  # float64 [L] desired speed of the ambulance [m/s]
    kind: np.ndarray  # int64 [L] KIND_*
    left: np.ndarray  # int64 [L] neighbour lane towards the median, -1 if none
    right: np.ndarray  # int64 [L] neighbour lane towards the curb, -1 if none
    approach: np.ndarray  # int64 [L] approach id j*4+arm (approach lanes, connectors), else -1
    lane_in_link: np.ndarray  # int64 [L] index across the road (0 = median lane)
    junction: np.ndarray  # int64 [L] junction at the end (approach) or inside (connector), -1
    next: np.ndarray  # int64 [L] next lane for connectors / exits; -1 = leaves the network
    conn: np.ndarray  # int64 [L, 3] connector for (approach lane, turn), -1 if none
    conn_wide: np.ndarray  # int64 [L, 3] the same turn into the next lane over (lane i -> i + 1), -1 if none
    perm: np.ndarray  # int64 [L] PERM_* of a connector
    movement: np.ndarray  # int64 [L] movement id of a connector (junction * 12 + arm * 3 + turn), -1
    source: np.ndarray  # int64 [L] approach lane a connector starts from, -1
    conflict: np.ndarray  # bool [L, L] connectors of one junction whose paths cross or merge
    shared_m: np.ndarray  # float64 [L] connectors: length along which it shares the road with a sibling [m]
    entry_lanes: np.ndarray  # int64 [E, n] approach lanes of each network entry (boundary approach)
    exit_lanes: np.ndarray  # int64 [X, n] lanes of each network exit
    phase_movements: np.ndarray  # bool [J, P, M_max] local movements green in each phase
    n_phases: np.ndarray  # int64 [J]
    movement_start: np.ndarray  # int64 [J + 1] junction j's movements are ids movement_start[j] .. [j + 1] - 1
    ped_guard: np.ndarray  # int64 [M] local movement whose red lets pedestrians cross where movement m enters, -1
    phase_walk: np.ndarray  # bool [J, P] the phase carries pedestrian crossings (it has a through movement)
    approach_lanes: np.ndarray  # int64 [4J, n] lanes of approach j*4+arm
    entry_approach: np.ndarray  # int64 [E] approach id of each entry
    next_approach: np.ndarray  # int64 [4J, 3] approach reached by a turn, -1 if it leaves the network
    exit_index: np.ndarray  # int64 [4J, 3] exit reached by a turn, -1 if it stays in the network
    exit_junction_arm: np.ndarray  # int64 [X, 2] junction and arm of each exit

    @property
    def n_lanes(self) -> int:
        """Number of lanes (approach, connector and exit) in the graph."""
        return int(self.length.shape[0])

    @property
    def n_junctions(self) -> int:
        """Number of signalized junctions."""
        return int(self.phase_movements.shape[0])
