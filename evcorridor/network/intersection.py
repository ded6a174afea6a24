"""Generator: a four-arm signalized intersection, the 1x1 lattice.

>>> from evcorridor.scenario.config import IntersectionConfig
>>> network = build_intersection(IntersectionConfig(lanes=3))
>>> network.n_junctions, network.n, network.graph.n_approaches
(1, 3, 4)
>>> network.phases  # the default plan with exclusive left lanes: protected lefts
(('NT', 'NR', 'ST', 'SR'), ('NL', 'SL'), ('ET', 'ER', 'WT', 'WR'), ('EL', 'WL'))
>>> skewed = build_intersection(IntersectionConfig(arm_headings_deg=(20.0, 90.0, 200.0, 270.0)))
>>> skewed.spec.junctions[0].smallest_angle_deg()  # the N-S road crosses the E-W one at 70 degrees
70.0
"""

from __future__ import annotations

from dataclasses import replace

from evcorridor.network.build import Network, build_network
from evcorridor.network.lattice import GridSpec, lattice_spec
from evcorridor.scenario.config import COMPASS_BEARINGS, IntersectionConfig


def build_intersection(cfg: IntersectionConfig, speed_limit_mps: float | None = None) -> Network:
    """Return the single-junction network for ``cfg`` (at ``speed_limit_mps``, default the config's);
    raises ConfigError on a bad phase plan or arm headings."""
    spec = lattice_spec(
        GridSpec(
            rows=1,
            cols=1,
            lanes=cfg.lanes,
            spacing_x_m=(),
            spacing_y_m=(),
            entry_length_m=(cfg.approach_length_m,) * 4,
            exit_length_m=(cfg.exit_length_m,) * 4,
            speed_limit_mps=cfg.speed_limit_mps if speed_limit_mps is None else speed_limit_mps,
            turn_lateral_accel_mps2=cfg.turn_lateral_accel_mps2,
            ev_speed_factor=cfg.ev_speed_factor,
            phases=cfg.phases,
        )
    )
    (junction,) = spec.junctions
    arms = tuple(
        arm if bearing == compass else replace(arm, heading_deg=bearing)  # (a compass arm stays exactly one)
        for arm, bearing, compass in zip(junction.arms, cfg.arm_headings_deg, COMPASS_BEARINGS, strict=True)
    )
    return build_network(replace(spec, junctions=(replace(junction, arms=arms),)))
