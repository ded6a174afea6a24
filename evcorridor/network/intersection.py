"""Generator: a four-arm signalized intersection, the 1x1 lattice.

>>> from evcorridor.scenario.config import IntersectionConfig
>>> network = build_intersection(IntersectionConfig(lanes=3))
>>> network.n_junctions, network.n, network.graph.n_approaches
(1, 3, 4)
>>> network.phases  # the default plan with exclusive left lanes: protected lefts
(('NT', 'NR', 'ST', 'SR'), ('NL', 'SL'), ('ET', 'ER', 'WT', 'WR'), ('EL', 'WL'))
"""

from __future__ import annotations

from evcorridor.network.build import Network
from evcorridor.network.lattice import GridSpec, build_grid
from evcorridor.scenario.config import IntersectionConfig


def build_intersection(cfg: IntersectionConfig, speed_limit_mps: float | None = None) -> Network:
    """Return the single-junction network for ``cfg`` (at ``speed_limit_mps``, default the config's);
    raises ConfigError on a bad phase plan."""
    return build_grid(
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
