"""Generator: an irregular arterial W-E, four-arm junctions and T-junctions, lane counts varying by road.

Junction ``j`` (W to E) sits ``spacing`` metres east of the previous one; arterial road ``k``
(0 the W entry, then the links, last the E exit) has ``arterial_lanes[k]`` lanes per direction,
so a lane is added or dropped at a junction where two roads differ; side streets are boundary
arms with their own lane counts.

>>> from evcorridor.scenario.config import ArterialConfig
>>> cfg = ArterialConfig()
>>> cfg.arterial_lanes, cfg.side_streets  # lanes of each arterial road W to E; side streets per junction
((3, 3, 4, 3, 2, 3), ('NS', 'S', 'NS', 'N', 'NS'))
>>> spec = arterial_spec(cfg, speed_limit_mps=13.9)
>>> [jn.arm_ids for jn in spec.junctions]  # 0 N, 1 E, 2 S, 3 W: junctions 1 and 3 are T-junctions
[(0, 1, 2, 3), (1, 2, 3), (0, 1, 2, 3), (0, 1, 3), (0, 1, 2, 3)]
>>> [(jn.arms[ARM_W].lanes_in, jn.arms[ARM_E].lanes_in) for jn in spec.junctions][:3]  # a lane added at junction 1
[(3, 3), (3, 4), (4, 3)]
"""

from __future__ import annotations

import numpy as np

from evcorridor.network.spec import ARM_E, ARM_N, ARM_S, ARM_W, ArmSpec, JunctionSpec, NetworkSpec
from evcorridor.scenario.config import ArterialConfig


def arterial_spec(cfg: ArterialConfig, speed_limit_mps: float) -> NetworkSpec:
    """Return the network spec of the arterial ``cfg`` describes, at ``speed_limit_mps``."""
    k = cfg.junctions
    spacing = cfg.spacing_m * (k - 1) if len(cfg.spacing_m) == 1 else cfg.spacing_m
    xs = np.concatenate([[0.0], np.cumsum(spacing)])
    side = cfg.side_lanes * k if len(cfg.side_lanes) == 1 else cfg.side_lanes
    plans = cfg.junction_phases or ((),) * k
    art, side_in, exit_m = cfg.arterial_entry_length_m, cfg.side_entry_length_m, cfg.exit_length_m
    junctions = []
    for j in range(k):
        arms: list[ArmSpec | None] = [None] * 4
        west, east = cfg.arterial_lanes[j], cfg.arterial_lanes[j + 1]
        arms[ARM_W] = ArmSpec(west, west, j - 1) if j > 0 else ArmSpec(west, west, -1, art, exit_m)
        arms[ARM_E] = ArmSpec(east, east, j + 1) if j < k - 1 else ArmSpec(east, east, -1, art, exit_m)
        for name, arm in (("N", ARM_N), ("S", ARM_S)):
            if name in cfg.side_streets[j]:
                arms[arm] = ArmSpec(side[j], side[j], -1, side_in, exit_m)
        junctions.append(JunctionSpec(float(xs[j]), 0.0, tuple(arms), tuple(plans[j])))  # type: ignore[arg-type]
    return NetworkSpec(
        junctions=tuple(junctions),
        speed_limit_mps=speed_limit_mps,
        turn_lateral_accel_mps2=cfg.turn_lateral_accel_mps2,
        ev_speed_factor=cfg.ev_speed_factor,
        max_route_junctions=k + 2,  # a tree: no route visits a junction twice
        name=f"arterial of {k} junctions",
    )
