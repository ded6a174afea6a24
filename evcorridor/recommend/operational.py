"""Operational recommendations for Intersection-v1, from the sensed state of one step.

Three rules, in priority order (the first that fires decides what a follower does):

1. *Preemption* (the ambulance is detected on the approach its dispatch data name): switch to
   the phase serving it once the queue ahead of it needs the green now, with the emergency lane
   open when that queue cannot clear in time (the timing of
   :class:`~evcorridor.controllers.preemption.PreemptionController`).
2. *Emergency lane* (the source paper's rule 2): the ambulance is dispatched towards an approach
   with vehicles queued on it: open that approach's emergency lane, so the cars in it pull aside.
3. *Adaptive green split* (the source paper's rule 1): the phase shown has had its minimum green
   and another phase has at least ``SPLIT_RATIO`` times as many vehicles queued on its lanes (and
   ``SPLIT_MIN_VEH`` or more): switch to it.

Each :class:`Recommendation` carries the action (``phase + P * emergency`` of the env), the
rule's name, a reason with the quantities, and the expected effect as the rule's own estimate
(vehicles served, seconds of green needed); measured effects are the evaluation's job.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from evcorridor.controllers.base import as_batch, phase_lanes
from evcorridor.controllers.preemption import HEADWAY_S, PreemptionController

SPLIT_RATIO = 2.0  # another phase's queue at least this many times the shown one's switches the green
SPLIT_MIN_VEH = 6.0  # ... and at least this many vehicles [veh]


@dataclass(frozen=True)
class Recommendation:
    """One recommendation: an env action, the rule that made it, why, and its expected effect."""

    action: int
    rule: str  # "preemption", "emergency-lane" or "green-split"
    reason: str
    effect: str


class Recommender:
    """Recommendations for one Intersection-v1 env (built from the env's structure; reads only observations)."""

    def __init__(self, env) -> None:
        self._preemption = PreemptionController.for_env(env)  # refuses other envs
        base = env.unwrapped
        self._decode = base.decode
        self.n_phases = base.n_phases
        self.obs_size = base.layout.size
        self._min_green = base.scenario.min_green_s
        self._phase_lanes = phase_lanes(env)  # [P, 4, n]: the approach lanes each phase serves

    def phase_lanes(self, phase: int) -> np.ndarray:
        """Return bool [4, n]: the approach lanes ``phase`` serves."""
        return self._phase_lanes[phase].copy()

    def phase_shown(self, observation: np.ndarray) -> int:
        """Return the phase shown (or being cleared) in ``observation``."""
        return max(self._decode(np.asarray(observation)).phase, 0)

    def recommend(self, observation: np.ndarray, plan_phase: int = -1) -> list[Recommendation]:
        """Return the recommendations for one observation, the highest priority first (may be empty).
        ``plan_phase`` is the phase a plan would show now (-1: the phase shown)."""
        d = self._decode(np.asarray(observation))
        p = self.n_phases
        shown = d.phase if plan_phase < 0 else plan_phase
        out: list[Recommendation] = []
        decision, mode = self._preemption.decide(observation, shown, 0)
        if mode:
            out.append(
                Recommendation(
                    decision.action,
                    "preemption",
                    decision.reason,
                    "the queue ahead of the ambulance discharges before it arrives",
                )
            )
        a = d.ev_approach
        if d.ev_dispatched and a >= 0:
            queued = float(d.lane_queue[a].sum())
            if queued >= 1.0 and d.emergency_lane != a:
                out.append(
                    Recommendation(
                        shown + p * (a + 1),
                        "emergency-lane",
                        f"ambulance dispatched towards {'NESW'[a]}, {queued:.0f} vehicles queued there",
                        f"the {float(d.lane_queue[a, 0]):.0f} cars in its median lane pull aside as it comes",
                    )
                )
        if d.signal_state == "green" and d.time_in_state_s >= self._min_green and d.phase >= 0:
            per_phase = np.array([d.lane_queue[self._phase_lanes[q]].sum() for q in range(p)])
            best = int(np.argmax(per_phase))
            here = float(per_phase[d.phase])
            if best != d.phase and per_phase[best] >= max(SPLIT_RATIO * here, SPLIT_MIN_VEH):
                lanes = int(self._phase_lanes[best].sum())
                out.append(
                    Recommendation(
                        best,
                        "green-split",
                        f"give phase {best} the green: {per_phase[best]:.0f} vehicles queued on its lanes vs "
                        f"{here:.0f} on phase {d.phase}'s",
                        f"about {per_phase[best] * HEADWAY_S / max(lanes, 1):.0f} s of green serves that queue",
                    )
                )
        return out


class RecommendationController:
    """Follows the recommendations; SB3's ``predict``. The phase is the first recommendation's that
    sets one (preemption, else a green split), else the phase shown; the emergency lane is the first
    recommendation's that opens one (all closed otherwise)."""

    def __init__(self, recommender: Recommender, record: bool = False) -> None:
        self.recommender = recommender
        self.obs_size = recommender.obs_size
        self.record = record
        self.log: list[list[Recommendation]] = []

    @classmethod
    def for_env(cls, env, record: bool = False) -> RecommendationController:
        """Return the controller for ``env`` (Intersection-v1); ``record`` keeps every step's recommendations."""
        return cls(Recommender(env), record)

    def predict(
        self,
        observation: np.ndarray,
        state: tuple[np.ndarray, ...] | None = None,  # noqa: ARG002
        episode_start: np.ndarray | None = None,  # noqa: ARG002
        deterministic: bool = True,  # noqa: ARG002
    ) -> tuple[np.ndarray, None]:
        """Return the actions: each observation's first recommendation, or its phase shown."""
        obs, single = as_batch(observation, self.obs_size)
        p = self.recommender.n_phases
        actions = np.empty(obs.shape[0], dtype=np.int64)
        for e in range(obs.shape[0]):
            recs = self.recommender.recommend(obs[e])
            phase = next((r.action % p for r in recs if r.rule != "emergency-lane"), None)
            lane = next((r.action // p for r in recs if r.action // p), 0)
            actions[e] = (self.recommender.phase_shown(obs[e]) if phase is None else phase) + p * lane
            if self.record:
                self.log.append(recs)
        return (actions[0] if single else actions), None
