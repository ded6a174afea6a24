"""``EVCorridor/Grid-v2``: a small grid of signals; the ambulance's path can be chosen."""

from __future__ import annotations

import numpy as np

from evcorridor.envs.network_env import NetworkEnv
from evcorridor.network.spec import NetworkSpec
from evcorridor.scenario.config import GridConfig


class GridEnv(NetworkEnv):
    """A ``rows`` x ``cols`` grid of signalized intersections with demand on every boundary entry.

    ## Description
    Every road has ``lanes`` lanes per direction; every boundary arm is an entry with
    its own demand and an exit. The ambulance goes from an origin entry to a
    destination exit and has several shortest paths; the controller can choose its
    path (its turn at the next junction) and reroute ordinary traffic away from it.
    Junctions run a gap-out/max-out actuated timing unless commanded.

    ## Action Space
    ``action_mode="operator"`` (default): ``Discrete(8)`` as in Corridor-v2; here 6
    (reroute the ambulance) picks the best alternative turn at its next junction by
    free-flow time to the destination plus 2 s per sensed queued vehicle on the next
    link, and plans the rest of the way. ``action_mode="raw"``:
    ``MultiDiscrete([P] * J + [2] * 4J + [4, 2])``: every junction's next phase, every
    approach's emergency lane, the ambulance's turn at its next junction (0 L, 1 T,
    2 R; a turn that would leave the network away from its destination is refused;
    3 keeps its plan), and 1 to reroute the traffic ahead of it.

    ## Observation Space
    As Corridor-v2 (per approach lane detector readings, signals, emergency lanes,
    ambulance detections, dispatch flag, planned path).

    ## Rewards
    As Intersection-v2.

    ## Starting State
    ``warmup_s`` under the actuated timing.

    ## Episode End
    Truncated after ``horizon_s`` decisions; metrics as Corridor-v2.

    ## Arguments
    ``config`` keys: :class:`evcorridor.scenario.config.GridConfig`.

    ## Version History
    - v0: initial release.
    - v1: safe junctions on every network, an emergency lane that no longer strands the ambulance,
      exact delay metrics, strict configs, sensing on every env (CHANGELOG 0.2.0).
    - v2: default reward weights priced like the leaderboard's score (ambulance delay 20, queue 0);
      dynamics unchanged, the v1 id keeps v1's weights (CHANGELOG 0.4.0).

    >>> import gymnasium as gym, evcorridor
    >>> env = gym.make("EVCorridor/Grid-v2", config={"horizon_s": 60})
    >>> obs, info = env.reset(seed=0)
    >>> obs, reward, terminated, truncated, info = env.step(6)  # reroute the ambulance
    """

    config_class = GridConfig
    scenario: GridConfig
    _routable = True

    def _network_spec(self, speed_limit_mps: float) -> NetworkSpec:
        cfg = self.scenario
        n_x, n_y = cfg.cols - 1, cfg.rows - 1
        if len(cfg.spacing_m) == 1:
            sx, sy = cfg.spacing_m * n_x, cfg.spacing_m * n_y
        else:
            sx, sy = cfg.spacing_m[:n_x], cfg.spacing_m[n_x:]
        return self._lattice(cfg.rows, cfg.cols, tuple(sx), tuple(sy), (cfg.entry_length_m,) * 4, speed_limit_mps)

    def _demand(self) -> tuple[np.ndarray, np.ndarray]:
        cfg, g = self.scenario, self.network.graph
        n_entries = len(g.entry_approach)  # the config checked 1 or 2 (rows + cols) values
        demand = np.broadcast_to(np.array(cfg.demand_vph, dtype=np.float64), (n_entries,)).copy()
        return demand, np.tile(np.array(cfg.turn_ratios), (g.n_approaches, 1))

    def _ev_trip(self) -> tuple[int, int, int, float]:
        g = self.network.graph
        j0, a0 = self.scenario.boundary_arm("ev_origin")
        j1, a1 = self.scenario.boundary_arm("ev_destination")
        entry = int(np.flatnonzero(g.entry_approach == g.approach_at(j0, a0))[0])
        exit_ = g.exit_at(j1, a1)
        return entry, exit_, -1, 0.0

    def _em_sites(self) -> np.ndarray:
        return np.arange(self.network.graph.n_approaches, dtype=np.int64)
