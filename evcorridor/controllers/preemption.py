"""Ambulance preemption as signal controllers deploy it, on Intersection-v1.

Normal operation is the Webster fixed-time plan (:class:`FixedTimeController`). When the
ambulance is detected on the approach its dispatch data name, the controller computes when
its phase must turn green to flush the queue ahead of it by the time it arrives:

    flush_s = STARTUP_LOST_S + queue * HEADWAY_S      (queue: the most halted vehicles on a
                                                        lane of its approach serving its turn)
    lead_s  = flush_s + clearance_s                   (clearance_s: the rest of the minimum
                                                        green, yellow and all-red, if its phase
                                                        is not the one shown)
    arrival_s = distance / speed                      (detected distance, desired speed)

and preempts (requests its phase) once ``arrival_s <= lead_s + MARGIN_S``; it opens the
emergency lane of that approach when the queue cannot be flushed in time
(``lead_s > arrival_s``), so the cars in it pull aside. Recovery is *short way*: once the
ambulance is no longer detected the lane closes and the plan resumes at the phase its clock
shows (the clock never stopped), so the cycle stays where coordination expects it.

Every decision can be recorded with the rule that made it and a reason naming the quantities
(``record=True``; :attr:`PreemptionController.decisions`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from evcorridor.controllers.base import as_batch
from evcorridor.controllers.fixed_time import FixedTimeController
from evcorridor.network.grid import movement_name

STARTUP_LOST_S = 2.0  # start-up lost time of a queue discharging at green (HCM's default) [s]
HEADWAY_S = 2.0  # saturation headway per lane: 1800 veh/h, the core's measured discharge [s/veh]
MARGIN_S = 2.0  # preempt this much earlier than the computed lead [s]


@dataclass(frozen=True)
class Decision:
    """One step's decision of a rule-based controller: the action, the rule, and why."""

    action: int
    rule: str  # "plan", "preempt", "preempt+lane" or "recover"
    reason: str


class PreemptionController:
    """Fixed-time with ambulance preemption and short-way recovery; SB3's ``predict`` signature.

    The fixed-time clock is the recurrent ``state`` (as :class:`FixedTimeController`)."""

    def __init__(self, fixed: FixedTimeController, env_info: dict, record: bool = False) -> None:
        self.fixed = fixed
        self.obs_size = fixed.obs_size
        self._info = env_info
        self.record = record
        self.decisions: list[Decision] = []
        self._preempting: np.ndarray | None = None

    @classmethod
    def for_env(cls, env, record: bool = False) -> PreemptionController:
        """Return the controller for ``env`` (Intersection-v1); ``record`` keeps every step's :class:`Decision`."""
        fixed = FixedTimeController.for_env(env)  # refuses other envs
        base = env.unwrapped
        cfg = base.scenario
        graph = base.network.graph
        served = {}
        for a in range(4):
            for turn in range(3):
                name = "NESW"[a] + "LTR"[turn]
                phase = next((i for i, ph in enumerate(base.network.phases) if name in ph), -1)
                lanes = [i for i in range(base.network.n) if graph.conn[graph.approach_lanes[a, i], turn] >= 0]
                served[a, turn] = (phase, lanes)
        info = {
            "decode": base.decode,
            "n_phases": base.n_phases,
            "served": served,
            "speed_mps": cfg.speed_limit_mps * cfg.ev_speed_factor,
            "clearance_s": cfg.yellow_s + cfg.all_red_s,
            "min_green_s": cfg.min_green_s,
        }
        return cls(fixed, info, record)

    def decide(self, observation: np.ndarray, plan_phase: int, mode: int) -> tuple[Decision, int]:
        """Return (the decision for one observation, the mode afterwards): ``mode`` is 0 on the plan,
        1 preempting, 2 preempting with the emergency lane open (kept open until recovery)."""
        info = self._info
        d = info["decode"](observation)
        a, turn = d.ev_approach, d.ev_turn
        if a < 0 or not d.ev_detected[a]:
            if mode:
                why = f"ambulance no longer detected: back to the plan, phase {plan_phase}"
                return Decision(plan_phase, "recover", why), 0
            return Decision(plan_phase, "plan", f"fixed-time plan, phase {plan_phase}"), 0
        phase, lanes = info["served"][a, turn]
        queue = float(max((d.lane_queue[a, i] for i in lanes), default=0.0))
        flush = STARTUP_LOST_S + queue * HEADWAY_S
        shown_serves = d.phase == phase and d.signal_state == "green"
        clearance = 0.0 if shown_serves else info["clearance_s"] + max(info["min_green_s"] - d.time_in_state_s, 0.0)
        lead = flush + clearance
        arrival = float(d.ev_distance_m[a]) / info["speed_mps"]
        where = (
            f"ambulance {d.ev_distance_m[a]:.0f} m out on {'NESW'[a]} ({arrival:.1f} s at {info['speed_mps']:.1f} m/s)"
        )
        if not mode and arrival > lead + MARGIN_S:
            return Decision(plan_phase, "plan", f"{where}; {queue:.0f} queued flush in {lead:.1f} s: not yet"), 0
        lane = mode == 2 or lead > arrival
        action = phase + info["n_phases"] * ((a + 1) if lane else 0)
        why = (
            f"{where}; {queue:.0f} queued need {flush:.1f} s to flush"
            + (f" after {clearance:.1f} s clearance" if clearance else "")
            + f": {movement_name(a * 3 + turn)} green"
            + (" and its emergency lane open (the queue cannot clear in time)" if lane else "")
        )
        return Decision(int(action), "preempt+lane" if lane else "preempt", why), 2 if lane else 1

    def predict(
        self,
        observation: np.ndarray,
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """Return (actions, (clock,)): the plan's phase, or the ambulance's phase (and lane) while preempting."""
        obs, single = as_batch(observation, self.obs_size)
        n = obs.shape[0]
        plan, fixed_state = self.fixed.predict(obs, state, episode_start, deterministic)
        plan = np.atleast_1d(plan)
        if self._preempting is None or self._preempting.shape[0] != n:
            self._preempting = np.zeros(n, dtype=np.int64)
        if episode_start is not None:
            self._preempting[np.asarray(episode_start, dtype=bool).reshape(n)] = 0
        actions = np.empty(n, dtype=np.int64)
        for e in range(n):
            decision, self._preempting[e] = self.decide(obs[e], int(plan[e]), int(self._preempting[e]))
            actions[e] = decision.action
            if self.record:
                self.decisions.append(decision)
        return (actions[0] if single else actions), fixed_state

    def reset(self) -> None:
        """Forget the clock, the preemption state and the recorded decisions."""
        self.fixed.reset()
        self._preempting = None
        self.decisions = []
