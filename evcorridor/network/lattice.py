"""Generator: a rectangular lattice of four-arm junctions (the Intersection, Corridor and Grid envs).

Junction ``j = r * cols + c``; every junction has four arms, each to a neighbour or to the
boundary, and every road ``lanes`` lanes per direction.

>>> grid = GridSpec(rows=2, cols=3, lanes=2, spacing_x_m=(200.0, 200.0), spacing_y_m=(250.0,),
...                 entry_length_m=(150.0,) * 4, exit_length_m=(100.0,) * 4, speed_limit_mps=13.9,
...                 turn_lateral_accel_mps2=2.0, ev_speed_factor=1.3, phases=())
>>> spec = lattice_spec(grid)
>>> spec.name, [(j.x_m, j.y_m) for j in spec.junctions][:4]
('lattice 2x3', [(0.0, 0.0), (200.0, 0.0), (400.0, 0.0), (0.0, 250.0)])
>>> [arm.to for arm in spec.junctions[4].arms]  # junction 4 (row 1, col 1): N, E, S, W neighbours; -1 the boundary
[1, 5, -1, 3]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from evcorridor.network.build import Network, build_network
from evcorridor.network.spec import ArmSpec, JunctionSpec, NetworkSpec

NEIGHBOUR_STEP = {0: (-1, 0), 1: (0, 1), 2: (1, 0), 3: (0, -1)}  # arm -> (row, col) offset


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


def lattice_spec(spec: GridSpec) -> NetworkSpec:
    """Return the network spec of the lattice ``spec`` describes."""
    xs = np.concatenate([[0.0], np.cumsum(spec.spacing_x_m)])
    ys = np.concatenate([[0.0], np.cumsum(spec.spacing_y_m)])
    junctions = []
    for j in range(spec.rows * spec.cols):
        r, c = divmod(j, spec.cols)
        arms = []
        for arm in range(4):
            dr, dc = NEIGHBOUR_STEP[arm]
            rr, cc = r + dr, c + dc
            inside = 0 <= rr < spec.rows and 0 <= cc < spec.cols
            to = rr * spec.cols + cc if inside else -1
            lengths = (0.0, 0.0) if inside else (spec.entry_length_m[arm], spec.exit_length_m[arm])
            arms.append(ArmSpec(spec.lanes, spec.lanes, to, *lengths))
        junctions.append(JunctionSpec(float(xs[c]), float(ys[r]), tuple(arms), spec.phases))  # type: ignore[arg-type]
    return NetworkSpec(
        junctions=tuple(junctions),
        speed_limit_mps=spec.speed_limit_mps,
        turn_lateral_accel_mps2=spec.turn_lateral_accel_mps2,
        ev_speed_factor=spec.ev_speed_factor,
        max_route_junctions=2 * (spec.rows + spec.cols) + 4,
        name=f"lattice {spec.rows}x{spec.cols}",
    )


def build_grid(spec: GridSpec) -> Network:
    """Return the built lattice network for ``spec``; raises ConfigError on a bad phase plan or spacing."""
    return build_network(lattice_spec(spec))
