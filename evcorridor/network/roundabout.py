"""Generator: a four-arm roundabout of one or two lanes, a ring of four give-way junctions.

Each arm meets the ring at a junction of its own (node ``a`` for arm ``a``, at the island's edge
in that direction): traffic on the ring arrives from the next node clockwise and has priority;
traffic from the arm gives way and enters to the right. Vehicles circulate anticlockwise (driving on
the right), so node ``a``'s ring arrives along arm ``a + 1`` and leaves along arm ``a + 3`` (mod 4);
the ring between two nodes is a quarter arc. A vehicle leaves the ring at the first node whose exit
its route takes (routes are built per origin and destination, :func:`roundabout_routes`).

With two lanes, lane goes to lane (entry, ring, exit) and the ring's outer lane always leaves at the
next arm (a spiral): nobody crosses another lane's path. Who goes on round enters in the inner lane
(lane choice looks one junction ahead, ``LaneGraph.next_serves``); who leaves at the next arm may take
either. The entry's two lanes both give way to the inner lane's traffic (HCM's "two-lane entry, one
circulating lane").

>>> from evcorridor.network.build import build_network
>>> from evcorridor.scenario.config import RoundaboutConfig
>>> spec = roundabout_spec(RoundaboutConfig(lanes=1), speed_limit_mps=13.9)
>>> spec.name, [jn.control for jn in spec.junctions]
('1-lane roundabout', ['yield', 'yield', 'yield', 'yield'])
>>> node = spec.junctions[0]  # arm N's node: its arm, the ring arriving (priority) and leaving
>>> [(a, node.arms[a].priority) for a in node.arm_ids]
[(0, False), (1, True), (3, False)]
>>> roundabout_routes(build_network(spec).graph)[0].tolist()  # from entry 0, per turn: ENTER, CIRCULATE, LEAVE
[[2, 1, 1, 2], [2, 1, 2, 1], [2, 2, 1, 1]]
"""

from __future__ import annotations

import numpy as np

from evcorridor.network.lane_graph import LaneGraph
from evcorridor.network.spec import ARM_DIRECTION, ArmSpec, JunctionSpec, NetworkSpec
from evcorridor.scenario.config import RoundaboutConfig

ENTER, CIRCULATE, LEAVE = 2, 1, 2  # the turns: into the ring (right), along it (through), out (right)
# HCM 6th ed.'s entry capacity c = A exp(-B v_c) [veh/h per entry lane], v_c the circulating flow in front of the
# entry [veh/h]: one lane; a two-lane entry with one circulating lane (per entry lane)
HCM_ENTRY_CAPACITY = {1: (1380.0, 1.02e-3), 2: (1420.0, 0.91e-3)}
QUARTERS = {0: 3, 1: 2, 2: 1}  # the intersection's turn (left, through, right) -> quarter arcs driven


# how far a node's box reaches beyond its lanes [m]: room for the entry's curve into the ring, short enough that an
# entrant starting from its line reaches the ring within HCM's critical headway with time to spare (Roundabout-v2's
# nodes had the builder's 8 m: entrants took about 4 s to reach the ring, a second more)
ENTRY_CURB_M = 6.0


def roundabout_spec(cfg: RoundaboutConfig, speed_limit_mps: float, curb_m: float = ENTRY_CURB_M) -> NetworkSpec:
    """Return the network spec of the roundabout ``cfg`` describes, at ``speed_limit_mps``, its nodes' boxes reaching
    ``curb_m`` beyond their lanes."""
    n, r = cfg.lanes, cfg.ring_radius_m
    junctions = []
    for a in range(4):
        arms: list[ArmSpec | None] = [None] * 4
        arms[a] = ArmSpec(n, n, -1, cfg.approach_length_m, cfg.exit_length_m)
        arms[(a + 1) % 4] = ArmSpec(n, 0, (a + 1) % 4, to_arm=a, priority=True)  # the ring arriving
        arms[(a + 3) % 4] = ArmSpec(0, n, (a + 3) % 4, to_arm=a)  # the ring leaving
        dx, dy = ARM_DIRECTION[a]
        junctions.append(JunctionSpec(r * dx, r * dy, tuple(arms), control="yield", curb_m=curb_m))  # type: ignore[arg-type]
    return NetworkSpec(
        junctions=tuple(junctions),
        speed_limit_mps=speed_limit_mps,
        turn_lateral_accel_mps2=cfg.turn_lateral_accel_mps2,
        ev_speed_factor=cfg.ev_speed_factor,
        max_route_junctions=4,
        name=f"{n}-lane roundabout",
    )


def roundabout_routes(g: LaneGraph) -> np.ndarray:
    """Return [E, 3, 4] the turns at every node of the route from each entry (``g.entry_approach`` order) for
    each of the intersection's turns (left, through, right): enter, circulate, leave (padding: circulate)."""
    table = np.full((len(g.entry_approach), 3, 4), CIRCULATE, dtype=np.int64)
    for turn, quarters in QUARTERS.items():
        table[:, turn, 0] = ENTER
        table[:, turn, quarters] = LEAVE
    return table


def hcm_entry_capacity_vph(lanes: int, circulating_vph: float) -> float:
    """Return HCM 6th ed.'s entry capacity of one entry lane of a ``lanes``-lane roundabout at ``circulating_vph``
    in front of it [veh/h]."""
    a, b = HCM_ENTRY_CAPACITY[lanes]
    return float(a * np.exp(-b * circulating_vph))


def hcm_headways_s(lanes: int) -> tuple[float, float]:
    """Return (critical headway, follow-up headway) [s] behind HCM's entry capacity for ``lanes``: the model is
    gap acceptance under random circulating arrivals, t_f = 3600 / A and t_c = 3600 B + t_f / 2 (one lane:
    4.98 and 2.61 s; two lanes: 4.54 and 2.54 s)."""
    a, b = HCM_ENTRY_CAPACITY[lanes]
    follow_up = 3600.0 / a
    return 3600.0 * b + follow_up / 2.0, follow_up
