"""``EVCorridor/Arterial-v2``: an irregular arterial of four-arm and T-junctions, lane counts varying by road."""

from __future__ import annotations

import numpy as np

from evcorridor.envs.corridor import arterial_demand
from evcorridor.envs.network_env import NetworkEnv
from evcorridor.network.arterial import arterial_spec
from evcorridor.network.spec import ARM_E, ARM_W, NetworkSpec
from evcorridor.scenario.config import ArterialConfig


class ArterialEnv(NetworkEnv):
    """An arterial (W-E) through signalized junctions that differ: four-arm and T-junctions, 2 to 4 lanes.

    ## Description
    The default arterial has five signals at unequal spacing (220, 340, 180, 290 m): four-arm
    junctions at 0, 2 and 4, T-junctions with a side street to the S at 1 and to the N at 3.
    Arterial roads have 3, 3, 4, 3, 2, 3 lanes per direction W to E, so lanes are added and
    dropped at junctions (a dropped lane ends at the median: through traffic in it merges
    across the box); side streets have 2 or 3 lanes. Every junction runs its own phase plan
    (``junction_phases``, default: protected lefts where each left has its own lane, split
    phasing where a left shares one; a T serves its major road, its protected left, then its
    stem). Queues spill back between junctions. The ambulance crosses from one end to the
    other. Junctions run a gap-out/max-out actuated timing unless the controller commands them.

    ## Action Space
    ``action_mode="operator"`` (default): ``Discrete(8)`` as in Corridor-v2 (6, reroute the
    ambulance, has no alternative on an arterial: no-op). ``action_mode="raw"``:
    ``MultiDiscrete([P_0, ..., P_{J-1}] + [2] * 2J)``: each junction's next phase (junction ``j`` has
    ``P_j`` phases, ``env.unwrapped.junction_phases``), then the emergency lane (0 closed, 1 open) of
    every arterial approach (junction-major, E then W arm).

    ## Observation Space
    As Corridor-v2, with the approaches each junction really has (a T has three) and as many
    lane rows as each approach has lanes; the phase one-hot is as wide as the largest plan.
    ``env.unwrapped.decode(obs)`` returns per-lane arrays [approach, lane], 0 past an
    approach's lanes.

    ## Rewards
    As Intersection-v2: ``info["rewards"]`` holds ``ev_delay``, ``others_delay``, ``queue``,
    ``switch``; ``reward = -sum(w_k * r_k)``.

    ## Starting State
    ``warmup_s`` under the actuated timing.

    ## Episode End
    Truncated after ``horizon_s`` decisions; metrics as Corridor-v2.

    ## Arguments
    ``config`` keys: :class:`evcorridor.scenario.config.ArterialConfig`.

    ## Version History
    - v1: initial release (0.3.0).
    - v2: default reward weights priced like the leaderboard's score (ambulance delay 20, queue 0);
      dynamics unchanged, the v1 id keeps v1's weights (CHANGELOG 0.4.0).

    >>> import gymnasium as gym, evcorridor
    >>> env = gym.make("EVCorridor/Arterial-v2", config={"horizon_s": 60})
    >>> obs, info = env.reset(seed=0)
    >>> obs, reward, terminated, truncated, info = env.step(2)  # preempt the next junction
    """

    config_class = ArterialConfig
    scenario: ArterialConfig

    def _network_spec(self, speed_limit_mps: float) -> NetworkSpec:
        return arterial_spec(self.scenario, speed_limit_mps)

    def _demand(self) -> tuple[np.ndarray, np.ndarray]:
        g = self.network.graph
        demand, base = arterial_demand(g, self.scenario)
        # a turn the approach does not have gets no traffic; the others keep their proportions (or share
        # evenly when all of them are 0: a stem under side_turn_ratios (0, 1, 0))
        exists = g.approach_movement >= 0
        ratios = np.where(exists, base, 0.0)
        ratios = np.where(ratios.sum(axis=1, keepdims=True) > 0, ratios, exists.astype(np.float64))
        ratios /= ratios.sum(axis=1, keepdims=True)
        return demand, ratios

    def _ev_trip(self) -> tuple[int, int, int, float]:
        cfg, g = self.scenario, self.network.graph
        k = cfg.junctions
        start, end, arm_in, arm_out = (0, k - 1, ARM_W, ARM_E) if cfg.ev_origin == "W" else (k - 1, 0, ARM_E, ARM_W)
        entry = int(np.flatnonzero(g.entry_approach == g.approach_at(start, arm_in))[0])
        return entry, g.exit_at(end, arm_out), -1, 0.0

    def _em_sites(self) -> np.ndarray:
        g = self.network.graph
        return np.array(
            [g.approach_at(j, arm) for j in range(self.scenario.junctions) for arm in (ARM_E, ARM_W)], dtype=np.int64
        )
