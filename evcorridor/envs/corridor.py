"""``EVCorridor/Corridor-v2``: an arterial of several signals, side streets, one ambulance."""

from __future__ import annotations

import numpy as np

from evcorridor.envs.network_env import NetworkEnv
from evcorridor.network.lane_graph import LaneGraph
from evcorridor.network.spec import ARM_E, ARM_W, NetworkSpec
from evcorridor.scenario.config import ArterialConfig, CorridorConfig


def arterial_demand(g: LaneGraph, cfg: CorridorConfig | ArterialConfig) -> tuple[np.ndarray, np.ndarray]:
    """Return (veh/h per entry, turn ratios [A, 3]) of a W-E arterial with side streets: the W and E entries
    get ``arterial_demand_vph``, the side entries (in entry order) ``side_demand_vph`` (one value for all, or
    one each); arterial approaches turn by ``arterial_turn_ratios``, side streets by ``side_turn_ratios``."""
    arterial = np.isin(g.approach_arm, (ARM_E, ARM_W))
    n_side = int((~arterial[g.entry_approach]).sum())
    side = list(cfg.side_demand_vph) * (n_side if len(cfg.side_demand_vph) == 1 else 1)
    demand, k_side = [], 0
    for a in g.entry_approach:
        arm = g.approach_arm[a]
        if arm == ARM_W:
            demand.append(cfg.arterial_demand_vph[0])
        elif arm == ARM_E:
            demand.append(cfg.arterial_demand_vph[1])
        else:
            demand.append(side[k_side])
            k_side += 1
    ratios = np.array([cfg.arterial_turn_ratios if art else cfg.side_turn_ratios for art in arterial])
    return np.array(demand, dtype=np.float64), ratios


class CorridorEnv(NetworkEnv):
    """An arterial (W-E) through ``junctions`` signalized intersections with side streets.

    ## Description
    The arterial has ``lanes`` lanes per direction; every junction has side streets
    N and S with their own demand and turning movements everywhere. Queues spill back
    between junctions: a vehicle enters a junction box only if its exit link has room,
    so a full link blocks the upstream junction (``junction_spillback_*`` metrics). The
    ambulance enters at the W (or E) end and must reach the far end or an incident
    point along the corridor. Junctions run a gap-out/max-out actuated timing unless
    the controller commands them.

    ## Action Space
    ``action_mode="operator"`` (default): ``Discrete(8)``, the interventions a traffic
    operator takes around the ambulance, relative to its last detected position on
    its planned path: 0 none, 1 hold the next junction's phase, 2 preempt the next
    junction (phase serving the ambulance), 3 green wave over the next
    ``green_wave_junctions`` junctions, 4 open the emergency lane on its current and
    next links, 5 close all emergency lanes, 6 reroute the ambulance (no alternative on
    a corridor: no-op), 7 reroute the traffic ahead of it on its path off it.
    ``action_mode="raw"``: ``MultiDiscrete([P] * junctions + [2] * 2 * junctions)``:
    every junction's next phase, then the emergency lane (0 closed, 1 open) of every
    arterial approach (junction-major, E then W arm).

    ## Observation Space
    ``Box(0, 1)``: per approach lane (approaches junction by junction, arms N, E, S, W; lane 0 first) the
    detector count, queue and occupancy (sensor noise from ``sensing``); per junction
    phase one-hot, signal state one-hot, time in state / 60 s; emergency lane state
    per approach; ambulance detections per approach (flag, distance / distance scale,
    from the ambulance detectors with their precision, recall, range and latency);
    dispatched flag; approaches left on its planned path. The layout and scaling are in
    :mod:`evcorridor.envs.network_observation`; ``env.unwrapped.decode(obs)`` returns
    named fields in physical units. Ground truth is in ``info["truth"]``.

    ## Rewards
    As Intersection-v2: ``info["rewards"]`` holds ``ev_delay``, ``others_delay``,
    ``queue``, ``switch``; ``reward = -sum(w_k * r_k)``.

    ## Starting State
    ``warmup_s`` under the actuated timing; queues have formed.

    ## Episode End
    Truncated after ``horizon_s`` one-second decisions. ``info["metrics"]`` adds to the
    shared metrics per-junction delays and spillback, the ambulance's stops and time
    lost per junction, ``ev_path``, ``fuel_l`` and ``co2_kg`` (HBEFA3), and the
    measured detection precision and recall; ``info["trips"]`` with ``trip_records=True``.

    ## Arguments
    ``config`` keys: :class:`evcorridor.scenario.config.CorridorConfig`.

    ## Version History
    - v0: initial release.
    - v1: safe junctions on every network, an emergency lane that no longer strands the ambulance,
      exact delay metrics, strict configs, sensing on every env (CHANGELOG 0.2.0).
    - v2: default reward weights priced like the leaderboard's score (ambulance delay 20, queue 0);
      dynamics unchanged, the v1 id keeps v1's weights (CHANGELOG 0.4.0).

    >>> import gymnasium as gym, evcorridor
    >>> env = gym.make("EVCorridor/Corridor-v2", config={"horizon_s": 60})
    >>> obs, info = env.reset(seed=0)
    >>> obs, reward, terminated, truncated, info = env.step(3)  # green wave
    """

    config_class = CorridorConfig
    scenario: CorridorConfig

    def _network_spec(self, speed_limit_mps: float) -> NetworkSpec:
        cfg = self.scenario
        k = cfg.junctions
        spacing = cfg.spacing_m * (k - 1) if len(cfg.spacing_m) == 1 else cfg.spacing_m
        side, art = cfg.side_entry_length_m, cfg.arterial_entry_length_m
        return self._lattice(1, k, tuple(spacing), (), (side, art, side, art), speed_limit_mps)

    def _demand(self) -> tuple[np.ndarray, np.ndarray]:
        return arterial_demand(self.network.graph, self.scenario)

    def _ev_trip(self) -> tuple[int, int, int, float]:
        cfg, g = self.scenario, self.network.graph
        k = cfg.junctions
        if cfg.ev_origin == "W":
            start, end, arm_in, arm_out = 0, k - 1, ARM_W, ARM_E
        else:
            start, end, arm_in, arm_out = k - 1, 0, ARM_E, ARM_W
        entry = int(np.flatnonzero(g.entry_approach == g.approach_at(start, arm_in))[0])
        exit_ = g.exit_at(end, arm_out)
        if cfg.ev_incident_segment < 0:
            return entry, exit_, -1, 0.0
        seg = cfg.ev_incident_segment
        j = seg + 1 if cfg.ev_origin == "W" else k - 2 - seg
        approach = g.approach_at(j, arm_in)
        length = float(g.length[g.approach_lanes[approach, 0]])
        return entry, exit_, approach, min(cfg.ev_incident_offset_m, length - 1.0)

    def _em_sites(self) -> np.ndarray:
        g = self.network.graph
        return np.array(
            [g.approach_at(j, arm) for j in range(self.scenario.junctions) for arm in (ARM_E, ARM_W)], dtype=np.int64
        )
