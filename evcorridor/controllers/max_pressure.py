"""Max-pressure signal control (Varaiya 2013), from the sensed lane counts.

At every junction, once its phase has been green for ``min_green_s`` (default 20 s, see
``DEFAULT_MIN_GREEN_S``), the controller picks
the phase of largest pressure: the vehicles on the approach lanes its movements leave from
minus the vehicles on the lanes they feed (the next junction's approach lanes inside a
network, the exit lanes of Intersection-v2; a road leaving the network counts empty). Ties
keep the phase shown. It never opens an emergency lane. The weights come from the lane graph
at construction; ``predict`` reads only the observation.

>>> import gymnasium as gym, evcorridor
>>> env = gym.make("EVCorridor/Intersection-v2", config={"horizon_s": 60})
>>> obs, info = env.reset(seed=0)
>>> controller = MaxPressureController.for_env(env, record=True)
>>> controller.pressures(obs).round(1).tolist()  # [junction][phase], vehicles
[[11.3, -0.1, 17.9, 1.9]]
>>> action, state = controller.predict(obs)
>>> int(action), controller.decisions[-1].rule  # phase 1 keeps its green until DEFAULT_MIN_GREEN_S
(1, 'min-green')
"""

from __future__ import annotations

import numpy as np

from evcorridor.controllers.base import Decision, as_batch, per_env_state
from evcorridor.network.lane_graph import KIND_APPROACH, PERM_NORMAL, LaneGraph

# Seconds a phase stays green before max-pressure reconsiders it. Chosen on tuning seeds 100-109
# (never the evaluation seeds), Intersection-v2, mean delay against Webster fixed-time: at high
# demand (1350/900 veh/h) 10 s gives +2.0 s, 15 s -2.9 s, 20 s -8.3 s, 30 s -10.3 s; at the default
# demand 10 s gives -3.9 s, 20 s +0.2 s, 30 s +6.3 s. Short greens lose a yellow and all-red per
# switch while saturated queues keep trading the largest pressure; 20 s is the best compromise.
DEFAULT_MIN_GREEN_S = 20.0


def pressure_weights(graph: LaneGraph, out_lanes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return (W_in [J, P, A n_max], W_out [J, P, R]): 1 where a phase's movements leave from / feed a
    lane. Approach lane ``approach_lanes[a, i]`` is column ``a * n_max + i`` of W_in (the decoded
    observation's ``lane_count.reshape(-1)``; padding columns stay 0); lane ``out_lanes.reshape(-1)[r]``
    (a -1 padded array of the lanes a movement may feed) is column ``r`` of W_out (lanes it does not
    name count empty)."""
    n_j, n_p = graph.phase_movements.shape[:2]
    rows_in = lane_columns(graph.approach_lanes)
    w_in = np.zeros((n_j, n_p, graph.approach_lanes.size))
    out_rows = lane_columns(out_lanes)
    w_out = np.zeros((n_j, n_p, out_lanes.size))
    for lane, r in rows_in.items():
        j = int(graph.junction[lane])
        for turn in range(3):
            c = int(graph.conn[lane, turn])
            if c < 0 or graph.perm[c] != PERM_NORMAL:
                continue
            local = int(graph.movement[c] - graph.movement_start[j])
            fed = _fed_lane(graph, int(graph.next[c]))
            for p in range(int(graph.n_phases[j])):
                if graph.phase_movements[j, p, local]:
                    w_in[j, p, r] = 1.0  # a lane serving two movements of the phase counts once
                    if fed in out_rows:
                        w_out[j, p, out_rows[fed]] = 1.0
    return w_in, w_out


def lane_columns(lanes: np.ndarray) -> dict[int, int]:
    """Return lane id -> its column in ``lanes.reshape(-1)`` (a -1 padded [rows, n_max] array)."""
    return {int(lane): r for r, lane in enumerate(lanes.reshape(-1)) if lane >= 0}


def phase_mask(graph: LaneGraph) -> np.ndarray:
    """Return bool [J, P]: the phases each junction has (junctions may have fewer than P)."""
    n_j, n_p = graph.phase_movements.shape[:2]
    return np.arange(n_p)[None, :] < graph.n_phases[:, None]


def _fed_lane(graph: LaneGraph, lane: int) -> int:
    """Return the first approach lane reached from ``lane`` along the road, else the last lane (an exit)."""
    last = lane
    while lane >= 0 and graph.kind[lane] != KIND_APPROACH:
        last, lane = lane, int(graph.next[lane])
    return lane if lane >= 0 else last


class MaxPressureController:
    """Max-pressure (Varaiya 2013) at every junction, with a minimum green; SB3's ``predict`` signature.

    The phases it is switching to are the recurrent ``state`` (one int per junction and env;
    ``episode_start`` or a new batch size resets them to the phases shown).
    """

    def __init__(
        self,
        decode,
        obs_size: int,
        w_in: np.ndarray,
        w_out: np.ndarray,
        min_green_s: float,
        encode,
        record: bool = False,
    ) -> None:
        self._decode = decode
        self.obs_size = obs_size
        self.w_in, self.w_out = w_in, w_out
        self.valid = np.ones(w_in.shape[:2], dtype=bool)
        self.min_green_s = min_green_s
        self._encode = encode
        self.record = record
        self.decisions: list[Decision] = []  # per junction and step, when recording
        self._target: np.ndarray | None = None

    @classmethod
    def for_env(
        cls, env, min_green_s: float | None = None, measure: str = "count", record: bool = False
    ) -> MaxPressureController:
        """Return the controller for ``env``: Intersection-v2, or Corridor-v2 / Grid-v2 / Arterial-v2 with ``action_mode="raw"``
        (``min_green_s``: seconds a phase stays green before it is reconsidered, default
        ``DEFAULT_MIN_GREEN_S`` and never less than the env's own minimum green;
        ``measure``: vehicles on a lane or halted ones; ``record``: keep every decision)."""
        from evcorridor.envs.intersection import IntersectionEnv
        from evcorridor.envs.network_env import KEEP_PLAN, NetworkEnv

        base = env.unwrapped
        g = base.network.graph
        if measure not in ("count", "queue"):
            raise ValueError(f"measure must be 'count' (vehicles on a lane) or 'queue' (halted ones), got {measure!r}")
        field = "lane_count" if measure == "count" else "lane_queue"
        hold = float(DEFAULT_MIN_GREEN_S if min_green_s is None else min_green_s)
        if hold < 0 or not np.isfinite(hold):
            raise ValueError(f"min_green_s must be a finite number >= 0, got {min_green_s!r}")
        hold = max(hold, float(base.core.settings.min_green_s))
        if isinstance(base, IntersectionEnv):
            out_lanes = g.exit_lanes
            n_phases = base.n_phases

            def decode(obs):
                d = base.decode(obs)
                return (
                    getattr(d, field).reshape(-1),
                    d.exit_count.reshape(-1),  # (exit lanes have no halted-vehicle detector: their count)
                    [d.phase],
                    [d.signal_state],
                    [d.time_in_state_s],
                )

            def encode(phases):
                return int(phases[0]) % n_phases  # emergency choice 0: no lane opened

            size = base.layout.size
        elif isinstance(base, NetworkEnv):
            if base.scenario.action_mode != "raw":
                raise ValueError("max-pressure sets every junction's phase: it needs action_mode='raw'")
            out_lanes = g.approach_lanes
            n_em = len(base.emergency_lane_sites)

            def decode(obs):
                d = base.decode(obs)
                counts = getattr(d, field).reshape(-1)
                return counts, counts, d.phase, d.signal_state, d.time_in_state_s

            # no emergency lane opened; on a grid the ambulance's plan stands and nobody is rerouted
            tail = np.array([0] * n_em + ([KEEP_PLAN, 0] if base.routable else []), dtype=np.int64)

            def encode(phases):
                return np.concatenate([phases, tail])

            size = base.observation_space.shape[0]
        else:
            raise ValueError(
                "max-pressure drives Intersection-v2, and Corridor-v2 / Grid-v2 / Arterial-v2 with action_mode='raw'"
            )
        w_in, w_out = pressure_weights(g, out_lanes)
        controller = cls(decode, size, w_in, w_out, hold, encode, record)
        controller.valid = phase_mask(g)
        return controller

    def pressures(self, observation: np.ndarray) -> np.ndarray:
        """Return the pressure of every junction's phases [J, P] for one observation [veh]; -inf where
        a junction has no such phase."""
        counts_in, counts_out, *_ = self._decode(np.asarray(observation))
        return np.where(self.valid, self.w_in @ counts_in - self.w_out @ counts_out, -np.inf)

    def predict(
        self,
        observation: np.ndarray,
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,  # noqa: ARG002
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """Return (actions, (target phases [n_envs, J],)): per env the action requesting each junction's phase."""
        obs, single = as_batch(observation, self.obs_size)
        n, n_j = obs.shape[0], self.w_in.shape[0]
        target = per_env_state(state, self._target, episode_start, (n, n_j), -1, np.int64)
        actions = []
        for e in range(n):
            _, _, phase, signal, t_state = self._decode(obs[e])
            pressure = self.pressures(obs[e])
            for j in range(n_j):
                if target[e, j] < 0:
                    target[e, j] = phase[j]  # first look: keep what is shown
                rule = "clearing" if signal[j] != "green" or phase[j] != target[e, j] else "min-green"
                if rule == "min-green" and t_state[j] >= self.min_green_s:
                    best = int(np.argmax(pressure[j]))
                    rule = "keep"
                    if pressure[j, best] > pressure[j, target[e, j]]:
                        target[e, j], rule = best, "switch"
                if self.record:
                    p = int(target[e, j])
                    why = (
                        f"junction {j}: phase {p} (pressure {pressure[j, p]:.1f} veh; highest {pressure[j].max():.1f})"
                    )
                    self.decisions.append(Decision(p, rule, why, j))
            actions.append(self._encode(target[e]))
        self._target = target
        out = np.asarray(actions, dtype=np.int64)
        return (out[0] if single else out), (target,)

    def reset(self) -> None:
        """Forget the phases being switched to and the recorded decisions (a new episode when no state is passed)."""
        self._target = None
        self.decisions = []
