"""Fixed-time control timed by Webster's method from the configured demand.

Intersection-v2: one Webster plan. Corridor-v2 / Grid-v2 / Arterial-v2 (``action_mode="raw"``): a coordinated
plan as a city runs an arterial: every junction's Webster splits on the common cycle (the longest
junction optimum), each offset by the free-flow travel time from the west-most junction of its
row, so eastbound platoons meet green (a one-way progression; westbound gets what the offsets
leave). The expected flow at every junction comes from the entry demand carried downstream by
the turn ratios (:func:`evcorridor.sim.signal_timing.approach_flows`).

>>> import gymnasium as gym, evcorridor
>>> env = gym.make("EVCorridor/Intersection-v2", config={"horizon_s": 60})
>>> obs, info = env.reset(seed=0)
>>> controller = FixedTimeController.for_env(env, record=True)
>>> round(controller.plan.cycle_s, 1), [round(s, 1) for s in controller.plan.slot_s]  # slots: green + clearance
(76.4, [31.0, 12.8, 22.3, 10.2])
>>> action, (clock,) = controller.predict(obs)
>>> int(action), controller.decisions[-1].reason  # the clock goes on from the 120 s warm-up
(1, 'phase 1: 44 s into the 76 s Webster cycle')
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from evcorridor.controllers.base import Decision, as_batch, per_env_state
from evcorridor.envs.intersection import IntersectionEnv
from evcorridor.sim.signal_timing import (
    FixedTimePlan,
    junction_lane_flows,
    junction_served,
    webster_from_flows,
    webster_plan,
)


class FixedTimeController:
    """Cycles every junction through its phases on its Webster plan; never opens an emergency lane.

    The cycle clock is the recurrent ``state`` of SB3's ``predict``: one float per env, the seconds
    since the episode started (``episode_start`` resets it). Without a state passed in, the
    controller keeps its own clock.
    """

    def __init__(
        self,
        plans: list[FixedTimePlan],
        offsets_s: np.ndarray,
        obs_size: int,
        encode: Callable[[list[int]], object],
        record: bool = False,
    ) -> None:
        self.plans = plans
        self.offsets_s = np.asarray(offsets_s, dtype=np.float64)
        self._timing = tuple(zip(plans, self.offsets_s.tolist(), strict=True))  # (Python floats: cheaper per step)
        self.obs_size = obs_size
        self._encode = encode
        self.record = record
        self.decisions: list[Decision] = []
        self._clock: np.ndarray | None = None

    @property
    def plan(self) -> FixedTimePlan:
        """The plan of the first (on Intersection-v2 the only) junction."""
        return self.plans[0]

    @property
    def offset_s(self) -> float:
        """The first junction's clock offset [s]: where in its cycle the episode starts."""
        return float(self.offsets_s[0])

    @classmethod
    def for_env(cls, env, record: bool = False) -> FixedTimeController:
        """Return the Webster controller for ``env``: Intersection-v2, or Corridor-v2 / Grid-v2 / Arterial-v2 with
        ``action_mode="raw"`` (the coordinated plan); ``record`` keeps every decision (:class:`Decision`)."""
        from evcorridor.envs.network_env import KEEP_PLAN, NetworkEnv

        base = env.unwrapped
        if isinstance(base, IntersectionEnv):
            plan = webster_plan(base.scenario, base.network.phases)
            # continue the warm-up's cycle so the first decision does not force a switch
            return cls([plan], np.array([base.scenario.warmup_s]), base.layout.size, lambda p: int(p[0]), record)
        if not isinstance(base, NetworkEnv) or base.scenario.action_mode != "raw":
            raise ValueError(
                "fixed-time drives Intersection-v2, and Corridor-v2 / Grid-v2 / Arterial-v2 with action_mode='raw'"
            )
        cfg, net = base.scenario, base.network
        g = net.graph
        flows = base.expected_flows_vph()
        clearance = cfg.yellow_s + cfg.all_red_s
        served = [junction_served(g, j) for j in range(net.n_junctions)]
        lane = [junction_lane_flows(g, flows, j) for j in range(net.n_junctions)]
        own = [webster_from_flows(lane[j], served[j], clearance, cfg.min_green_s) for j in range(net.n_junctions)]
        common = max(p.cycle_s for p in own)
        plans = [webster_from_flows(lane[j], served[j], clearance, cfg.min_green_s, common) for j in range(len(own))]
        x = net.centres[:, 0]
        row_start = np.array([x[np.isclose(net.centres[:, 1], y)].min() for y in net.centres[:, 1]])
        # a junction d metres downstream sees the platoon d / v later: its cycle runs that much behind
        offsets = -(x - row_start) / cfg.speed_limit_mps
        tail = np.array([0] * len(base.emergency_lane_sites) + ([KEEP_PLAN, 0] if base.routable else []))

        def encode(phases: list[int]) -> np.ndarray:
            return np.concatenate([phases, tail]).astype(np.int64)

        return cls(plans, offsets, base.observation_space.shape[0], encode, record)

    def predict(
        self,
        observation: np.ndarray,
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,  # noqa: ARG002
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """Return (actions, (clock,)): per env, every junction's phase of the plan at its clock."""
        obs, single = as_batch(observation, self.obs_size)
        n = obs.shape[0]
        clock = per_env_state(state, self._clock, episode_start, (n,), 0.0, np.float64)
        actions = []
        for t in clock.tolist():
            phases = [plan.phase_at(off + t) for plan, off in self._timing]
            actions.append(self._encode(phases))
            if self.record:
                for j, (plan, off) in enumerate(self._timing):
                    into = (off + t) % plan.cycle_s
                    where = f"junction {j}: " if len(self.plans) > 1 else ""
                    why = f"{where}phase {phases[j]}: {into:.0f} s into the {plan.cycle_s:.0f} s Webster cycle"
                    self.decisions.append(Decision(int(phases[j]), "plan", why))
        clock = clock + 1.0
        self._clock = clock
        out = np.asarray(actions, dtype=np.int64)
        return (out[0] if single else out), (clock,)

    def reset(self) -> None:
        """Forget the internal clock and the recorded decisions (start of a new episode when no state is passed)."""
        self._clock = None
        self.decisions = []
