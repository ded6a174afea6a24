"""Operational recommendations, from the sensed state of one step.

On Intersection-v2 (:class:`Recommender`) three rules, in priority order (the first that fires
decides what a follower does):

1. *Preemption* (the ambulance is detected on the approach its dispatch data name): switch to
   the phase serving it once the queue ahead of it needs the green now, with the emergency lane
   open when that queue cannot clear in time (the timing of
   :class:`~evcorridor.controllers.preemption.PreemptionController`).
2. *Emergency lane* (the source paper's rule 2): the ambulance is dispatched towards an approach
   with vehicles queued on it: open that approach's emergency lane, so the cars in it pull aside.
3. *Adaptive green split* (the source paper's rule 1): the phase shown has had its minimum green
   and another phase has at least ``SPLIT_RATIO`` times as many vehicles queued per lane it serves
   (and ``SPLIT_MIN_PER_LANE`` or more): switch to it (:func:`green_split`).

On Corridor-v2, Grid-v2 and Arterial-v2 in ``action_mode="raw"`` (:class:`NetworkRecommender`) the
same rules junction by junction along the ambulance's path, and a fourth:

1. *Preemption*: the timing of
   :class:`~evcorridor.controllers.preemption.CorridorPreemptionController` at every junction of
   its path (a green wave timed to its detected speed, lanes opened where a queue cannot clear).
2. *Emergency lane*: the next ``LANE_AHEAD_APPROACHES`` approaches of its path that have an
   emergency lane and vehicles queued.
3. *Adaptive green split* at every junction not preempted.
4. *Reroute* (grid): its next link is so queued that another is estimated ``REROUTE_MARGIN_S``
   faster (:func:`~evcorridor.controllers.preemption.better_next_turn`).

Each :class:`Recommendation` carries the action (Intersection-v2: the env action
``phase + P * emergency``; networks: the raw-action entries it sets, by the env's
``raw_action_names``), the rule's name, a reason with the quantities, and the expected effect as
the rule's own estimate (vehicles served, seconds of green needed); measured effects are the
evaluation's job.

>>> import gymnasium as gym, evcorridor
>>> env = gym.make("EVCorridor/Intersection-v2", config={"horizon_s": 60})
>>> obs, info = env.reset(seed=0)
>>> recommender = Recommender(env)
>>> recs = recommender.recommend(obs)
>>> [(r.rule, r.action) for r in recs]  # phase 1 shown, nobody waiting for it: give phase 2 the green
[('green-split', 2)]
>>> print(recs[0].reason)
give phase 2 the green: 13 vehicles queued on its 4 lanes vs 0 on phase 1's 2
>>> recommender.follow(obs, recs)  # the env action that follows them
2
>>> green_split(np.array([8.0, 1.0, 2.0]), np.array([2, 1, 2]), shown=1)  # 4 queued per lane against 1
0
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from evcorridor.controllers.base import as_batch, phase_lanes
from evcorridor.controllers.preemption import (
    HEADWAY_S,
    REROUTE_MARGIN_S,
    CorridorPreemptionController,
    PreemptionController,
    better_next_turn,
)

# The green split: another phase's queue per lane it serves at least SPLIT_RATIO times the shown
# one's, and at least SPLIT_MIN_PER_LANE, moves the green. Chosen on tuning seeds 100-109 (never the
# evaluation seeds), the follower's mean delay against fixed-time at the default demand, per lane
# 0.5 / 1.0 / 1.5 / 2.5 veh: Intersection-v2 +9.5 / +9.5 / +9.1 / +8.1 s, Grid-v2 -12.3 / -5.6 /
# +5.9 / +28.9 s, Arterial-v2 -6.4 / -6.8 / -5.9 / -2.0 s (the ratio, 1.5-5, changed little).
# Counting all the phase's vehicles instead (at least 6, the first version) gave +5.0, +15.7, -2.7 s:
# the lattice's 2-phase junctions held a green for minutes. No threshold suits every demand: the
# busy single junction wants long greens (+3.1 s at 3 veh per lane, ratio 5), the networks short ones.
SPLIT_RATIO = 2.0
SPLIT_MIN_PER_LANE = 0.5  # [veh per lane]


def green_split(queued: np.ndarray, lanes: np.ndarray, shown: int) -> int:
    """Return the phase the green should move to, or -1 to keep ``shown``: ``queued`` [P] vehicles queued on
    the lanes each phase serves, ``lanes`` [P] how many lanes that is (-inf queued: no such phase)."""
    per_lane = queued / np.maximum(lanes, 1)
    best = int(np.argmax(per_lane))
    keep = best == shown or per_lane[best] < max(SPLIT_RATIO * per_lane[shown], SPLIT_MIN_PER_LANE)
    return -1 if keep else best


def lane_recommendation(action, where: str, queued: float, median_queued: float, is_open: bool) -> Recommendation:
    """Return the emergency-lane recommendation for the ambulance coming ``where`` ("towards E", "through
    approach 7 (junction 1)") with ``queued`` vehicles there, ``median_queued`` of them in its median lane."""
    verb = "keep it open" if is_open else "open its emergency lane"
    n = round(median_queued)
    if n == 0:  # the queue is beside it: the lane is kept clear of newcomers, so the ambulance passes the queue
        effect = "its median lane stays clear: nobody enters it, and the ambulance passes the queue in it"
    else:
        effect = f"the {n} car{'s' if n > 1 else ''} in its median lane pull{'' if n > 1 else 's'} aside as it comes"
    return Recommendation(
        action, "emergency-lane", f"ambulance {where}, {queued:.0f} vehicles queued there: {verb}", effect
    )


def split_reason(queued: np.ndarray, lanes: np.ndarray, best: int, shown: int) -> tuple[str, str]:
    """Return (reason, expected effect) of moving the green from phase ``shown`` to ``best``."""
    reason = (
        f"give phase {best} the green: {queued[best]:.0f} vehicles queued on its {lanes[best]:.0f} lanes vs "
        f"{queued[shown]:.0f} on phase {shown}'s {lanes[shown]:.0f}"
    )
    return reason, f"about {queued[best] * HEADWAY_S / max(lanes[best], 1):.0f} s of green serves that queue"


LANE_AHEAD_APPROACHES = 2  # networks: emergency lanes recommended on the ambulance's approach and the next one


@dataclass(frozen=True)
class Recommendation:
    """One recommendation: an env action, the rule that made it, why, and its expected effect."""

    action: int | Mapping[str, int]  # Intersection-v2: the env action; networks: raw-action entry -> value
    rule: str  # "preemption", "emergency-lane", "green-split" or "reroute"
    reason: str
    effect: str


class Recommender:
    """Recommendations for one Intersection-v2 env (built from the env's structure; reads only observations)."""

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
            if queued >= 1.0:
                where = f"dispatched towards {'NESW'[a]}"
                lane = lane_recommendation(
                    shown + p * (a + 1), where, queued, d.lane_queue[a, 0], d.emergency_lane == a
                )
                out.append(lane)
        if d.signal_state == "green" and d.time_in_state_s >= self._min_green and d.phase >= 0:
            queued = np.array([d.lane_queue[self._phase_lanes[q]].sum() for q in range(p)])
            lanes = self._phase_lanes.sum(axis=(1, 2))
            best = green_split(queued, lanes, d.phase)
            if best >= 0:
                out.append(Recommendation(best, "green-split", *split_reason(queued, lanes, best, d.phase)))
        return out

    def follow(self, observation: np.ndarray, recs: list[Recommendation]) -> int:
        """Return the env action following ``recs``: the first phase they set (preemption, else a green
        split; else the phase shown), and the first emergency lane they open (all closed otherwise)."""
        p = self.n_phases
        phase = next((int(r.action) % p for r in recs if r.rule != "emergency-lane"), None)
        lane = next((int(r.action) // p for r in recs if int(r.action) // p), 0)
        return (self.phase_shown(observation) if phase is None else phase) + p * lane


class NetworkRecommender:
    """Recommendations for one Corridor-v2, Grid-v2 or Arterial-v2 env in ``action_mode="raw"``
    (built from the env's structure; reads only observations).

    Preemption times itself from the ambulance's detections over the episode (its last position and
    running speed), kept per episode in a ``memory`` dict: pass one per env, or leave it to the
    recommender's own (``reset()`` at a new episode)."""

    def __init__(self, env) -> None:
        from evcorridor.controllers.max_pressure import phase_mask, pressure_weights
        from evcorridor.envs.network_env import NetworkEnv
        from evcorridor.sim.routing import cost_to_go, hop_table

        base = env.unwrapped
        signals = isinstance(base, NetworkEnv) and isinstance(base.action_space, gym.spaces.MultiDiscrete)
        if not signals or base.scenario.action_mode != "raw":
            raise ValueError("network recommendations set the signals' raw actions: they need a network env "
                             "with signals and action_mode='raw'")  # fmt: skip
        self._preemption = CorridorPreemptionController.for_env(env)
        self._decode = base.decode
        self.obs_size = int(base.observation_space.shape[0])
        self.action_names = base.raw_action_names
        g = base.network.graph
        self._site_name = {int(a): f"emergency_lane[approach {int(a)}]" for a in base.emergency_lane_sites}
        self._junction = g.approach_junction
        self._n_junctions = int(base.n_junctions)
        w_in, _ = pressure_weights(g, g.approach_lanes)
        n_app, n_max = g.approach_lanes.shape
        self._phase_lanes = w_in.reshape(w_in.shape[0], w_in.shape[1], n_app, n_max) > 0  # [J, P, A, n_max]
        self._phase_lane_n = self._phase_lanes.sum(axis=(2, 3))  # [J, P] lanes each phase serves
        self._has_phase = phase_mask(g)
        self._min_green = base.min_green_s
        self._routes = (
            (g.next_approach, hop_table(g), cost_to_go(g, base.ev_destination_exit)) if base.routable else None
        )
        self._memory: dict = {}

    def reset(self) -> None:
        """Forget the episode kept in the recommender's own memory (the ambulance's last detection)."""
        self._memory.clear()

    def phase_lanes(self, junction: int, phase: int) -> np.ndarray:
        """Return bool [A, n_max]: the approach lanes ``phase`` of ``junction`` serves."""
        return self._phase_lanes[junction, phase].copy()

    def recommend(self, observation: np.ndarray, memory: dict | None = None) -> list[Recommendation]:
        """Return the recommendations for one observation, the highest priority first (may be empty)."""
        observation = np.asarray(observation)
        memory = self._memory if memory is None else memory
        d = self._decode(observation)
        out: list[Recommendation] = []
        action, decisions = self._preemption.decide(observation, d.phase.astype(np.int64), memory)
        preempted: set[int] = set()
        opened = {a for a, name in self._site_name.items() if action[self.action_names.index(name)] == 1}
        for dec in decisions:
            j = dec.junction
            preempted.add(j)
            change = {f"phase[j{j}]": int(dec.action)}
            for a in opened:
                if int(self._junction[a]) == j:
                    change[self._site_name[a]] = 1
            out.append(Recommendation(change, "preemption", dec.reason, "its queue discharges before it arrives"))
        ahead = [a for a, _ in self._preemption.path(d.ev_route)][:LANE_AHEAD_APPROACHES] if d.ev_dispatched else []
        for a in ahead:
            queued = float(d.lane_queue[a].sum())
            if a in self._site_name and queued >= 1.0:
                where = f"on its way through approach {a} (junction {int(self._junction[a])})"
                change = {self._site_name[a]: 1}
                out.append(lane_recommendation(change, where, queued, d.lane_queue[a, 0], bool(d.emergency_lane[a])))
        for j in range(self._n_junctions):
            if j in preempted or d.signal_state[j] != "green" or d.time_in_state_s[j] < self._min_green:
                continue
            lanes = self._phase_lanes[j]
            queued = np.where(self._has_phase[j], (lanes * d.lane_queue[None]).sum(axis=(1, 2)), -np.inf)
            shown = int(d.phase[j])
            best = green_split(queued, self._phase_lane_n[j], shown)
            if best >= 0:
                reason, effect = split_reason(queued, self._phase_lane_n[j], best, shown)
                out.append(Recommendation({f"phase[j{j}]": best}, "green-split", f"junction {j}: {reason}", effect))
        if self._routes is not None and d.ev_dispatched:
            turn, why = better_next_turn(d, self._routes)
            if turn >= 0:
                out.append(
                    Recommendation(
                        {"ev_next_turn": turn},
                        "reroute",
                        why,
                        f"the ambulance saves an estimated {REROUTE_MARGIN_S:.0f} s or more",
                    )
                )
        return out

    def follow(self, observation: np.ndarray, recs: list[Recommendation]) -> np.ndarray:
        """Return the raw action following ``recs``: each entry as the first recommendation setting it
        sets it; else every junction keeps the phase shown, every emergency lane closes, the
        ambulance's plan stands and nobody is rerouted."""
        from evcorridor.envs.operator import KEEP_PLAN

        d = self._decode(np.asarray(observation))
        action = np.zeros(len(self.action_names), dtype=np.int64)
        action[: self._n_junctions] = d.phase
        if self._routes is not None:
            action[self.action_names.index("ev_next_turn")] = KEEP_PLAN
        done: set[str] = set()
        for rec in recs:
            assert isinstance(rec.action, Mapping)
            for name, value in rec.action.items():
                if name not in done:
                    action[self.action_names.index(name)] = value
                    done.add(name)
        return action


def recommender_for(env) -> Recommender | NetworkRecommender:
    """Return the recommender for ``env``: Intersection-v2, or a network env in ``action_mode="raw"``."""
    from evcorridor.envs.intersection import IntersectionEnv

    if isinstance(env.unwrapped, IntersectionEnv):
        return Recommender(env)
    return NetworkRecommender(env)


class RecommendationController:
    """Follows the recommendations; SB3's ``predict``. Intersection-v2: the phase is the first
    recommendation's that sets one (preemption, else a green split), else the phase shown; the
    emergency lane is the first recommendation's that opens one (all closed otherwise). Networks
    (raw action mode): every raw-action entry as the first recommendation setting it sets it, else
    the phase shown, lanes closed, the ambulance's plan kept."""

    def __init__(self, recommender: Recommender | NetworkRecommender, record: bool = False) -> None:
        self.recommender = recommender
        self.obs_size = recommender.obs_size
        self.record = record
        self.log: list[list[Recommendation]] = []
        self._memories: list[dict] = []  # per env of the batch (network preemption's detections)

    @classmethod
    def for_env(cls, env, record: bool = False) -> RecommendationController:
        """Return the controller for ``env`` (Intersection-v2, or Corridor-v2 / Grid-v2 / Arterial-v2 with
        ``action_mode="raw"``); ``record`` keeps every step's recommendations."""
        return cls(recommender_for(env), record)

    def predict(
        self,
        observation: np.ndarray,
        state: tuple[np.ndarray, ...] | None = None,  # noqa: ARG002
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,  # noqa: ARG002
    ) -> tuple[np.ndarray, None]:
        """Return the actions: per observation, what following its recommendations does."""
        obs, single = as_batch(observation, self.obs_size)
        n = obs.shape[0]
        if len(self._memories) != n:
            self._memories = [{} for _ in range(n)]
        if episode_start is not None:
            for e in np.flatnonzero(np.asarray(episode_start, dtype=bool).reshape(n)):
                self._memories[e].clear()
        rec = self.recommender
        actions = []
        for e in range(n):
            if isinstance(rec, NetworkRecommender):
                recs = rec.recommend(obs[e], self._memories[e])
            else:
                recs = rec.recommend(obs[e])
            actions.append(rec.follow(obs[e], recs))
            if self.record:
                self.log.append(recs)
        out = np.asarray(actions, dtype=np.int64)
        return (out[0] if single else out), None

    def reset(self) -> None:
        """Forget the episode (the ambulance's detections) and the recorded recommendations."""
        self._memories = []
        self.log = []
