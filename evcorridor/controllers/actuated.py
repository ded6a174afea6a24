"""Baselines of the multi-junction envs' operator action space.

``ActuatedController``: no intervention, every junction runs its gap-out/max-out
actuated timing (:mod:`evcorridor.sim.actuated`). ``OperatorRuleController``: the same
operator intervention every step (e.g. a green wave ahead of the ambulance).
``IntersectionActuatedController``: that timing on Intersection-v2, read from the sensed lanes;
:func:`actuated_for_env` picks the actuated baseline of any env.

>>> import gymnasium as gym, evcorridor
>>> env = gym.make("EVCorridor/Intersection-v2", config={"horizon_s": 60})
>>> obs, info = env.reset(seed=0)
>>> controller = IntersectionActuatedController.for_env(env, record=True)
>>> action, state = controller.predict(obs)
>>> print(controller.decisions[-1].reason)
phase 1 gap-out at 7 s; phase 2 has 4 halted
>>> corridor = gym.make("EVCorridor/Corridor-v2", config={"horizon_s": 60, "junctions": 2})
>>> obs, info = corridor.reset(seed=0)
>>> controller = actuated_for_env(corridor)  # operator action 0, "none": the junctions' own timing
>>> type(controller).__name__, int(controller.predict(obs)[0])
('ActuatedController', 0)
"""

from __future__ import annotations

import numpy as np

from evcorridor.controllers.base import Decision, as_batch, per_env_state, phase_lanes


class OperatorRuleController:
    """Always the same operator intervention; SB3's ``predict`` signature. With ``record`` each step's
    decision is kept (:attr:`decisions`): the intervention, and that the junctions it does not command
    run their actuated timing."""

    def __init__(self, obs_size: int, action: int = 0, intervention: str = "none", record: bool = False) -> None:
        self.obs_size = obs_size
        self.action = action
        self.intervention = intervention
        self.record = record
        self.decisions: list[Decision] = []

    @classmethod
    def for_env(cls, env, intervention: str = "none", record: bool = False) -> OperatorRuleController:
        """Return the controller issuing ``intervention`` (a name of OPERATOR_ACTIONS) on ``env``; ``record``
        keeps every step's decision."""
        from evcorridor.envs.network_env import OPERATOR_ACTIONS, NetworkEnv

        base = env.unwrapped
        if not isinstance(base, NetworkEnv) or base.scenario.action_mode != "operator":
            raise ValueError("this controller drives the operator action space of Corridor-v2 / Grid-v2 / Arterial-v2")
        if intervention not in OPERATOR_ACTIONS:
            raise ValueError(f"unknown intervention {intervention!r}; valid: {', '.join(OPERATOR_ACTIONS)}")
        return cls(base.observation_space.shape[0], OPERATOR_ACTIONS.index(intervention), intervention, record)

    def predict(
        self,
        observation: np.ndarray,
        state: tuple[np.ndarray, ...] | None = None,  # noqa: ARG002
        episode_start: np.ndarray | None = None,  # noqa: ARG002
        deterministic: bool = True,  # noqa: ARG002
    ) -> tuple[np.ndarray, None]:
        """Return the fixed intervention for every observation."""
        obs, single = as_batch(observation, self.obs_size)
        actions = np.full(obs.shape[0], self.action, dtype=np.int64)
        if self.record:
            why = (
                "no intervention: every junction runs its actuated timing (gap-out / max-out)"
                if self.intervention == "none"
                else f"{self.intervention} every step; the junctions it does not command run their actuated timing"
            )
            self.decisions.extend(Decision(self.action, self.intervention, why) for _ in range(obs.shape[0]))
        return (actions[0] if single else actions), None

    def reset(self) -> None:
        """Forget the recorded decisions."""
        self.decisions = []


class ActuatedController(OperatorRuleController):
    """Operator action 0 ("none") every step: the actuated default timing everywhere."""

    @classmethod
    def for_env(cls, env, intervention: str = "none", record: bool = False) -> ActuatedController:
        """Return the actuated baseline for ``env`` (operator action mode)."""
        return super().for_env(env, intervention, record)


DEMAND_QUEUE_VEH = 2.0  # a lane reports demand from this many halted vehicles (above the sensing noise) [veh]


class IntersectionActuatedController:
    """Gap-out / max-out actuated timing on Intersection-v2, from the sensed lanes; SB3's ``predict``.

    As the multi-junction envs' default timing (:mod:`evcorridor.sim.actuated`), but reading the
    observation: the phase shown is extended after its minimum green while a lane it serves
    reports demand, up to ``max_green_s``; then the next phase in cyclic order with demand is
    requested. Demand is ``DEMAND_QUEUE_VEH`` halted vehicles on a lane: the observation counts
    whole lanes, not a zone before the line, so a queue still waiting to discharge stands in for
    the detector call (moving vehicles would keep every green to its maximum). It never opens an
    emergency lane.
    """

    def __init__(
        self, decode, obs_size: int, serves: np.ndarray, min_green_s: float, max_green_s: float, record: bool = False
    ) -> None:
        self._decode = decode
        self.obs_size = obs_size
        self.serves = serves  # bool [P, 4, n]: the approach lanes each phase serves
        self.min_green_s = min_green_s
        self.max_green_s = max_green_s
        self.record = record
        self.decisions: list[Decision] = []
        self._target: np.ndarray | None = None

    @classmethod
    def for_env(cls, env, max_green_s: float = 45.0, record: bool = False) -> IntersectionActuatedController:
        """Return the controller for ``env`` (Intersection-v2); ``max_green_s``: longest green while demand
        persists; ``record``: keep every decision."""
        from evcorridor.envs.intersection import IntersectionEnv

        base = env.unwrapped
        if not isinstance(base, IntersectionEnv):
            raise ValueError("this actuated controller drives Intersection-v2 (the networks run their own)")
        min_green = base.scenario.min_green_s
        if not np.isfinite(max_green_s) or max_green_s < min_green:
            raise ValueError(f"max_green_s must be a number >= min_green_s ({min_green}), got {max_green_s!r}")
        serves = phase_lanes(env)
        return cls(base.decode, base.layout.size, serves, min_green, float(max_green_s), record)

    def decide(self, observation: np.ndarray, target: int) -> int:
        """Return the phase to request for one observation; ``target`` is the phase last requested
        (-1 at the start), kept through yellow and all-red."""
        decision = self.explain(observation, target)
        if self.record:
            self.decisions.append(decision)
        return decision.action

    def explain(self, observation: np.ndarray, target: int) -> Decision:
        """Return the decision for one observation with its rule and reason (see ``decide``)."""
        d = self._decode(observation)
        demand = d.lane_queue >= DEMAND_QUEUE_VEH
        cur, n_p = max(d.phase, 0), self.serves.shape[0]
        if target < 0:
            target = cur
        t = d.time_in_state_s
        if d.signal_state != "green" or cur != target:
            return Decision(target, "clearing", f"phase {target} requested, {d.signal_state} on phase {cur}")
        if t < self.min_green_s:
            return Decision(cur, "min-green", f"phase {cur} green {t:.0f} s < minimum {self.min_green_s:.0f} s")
        queued = float(d.lane_queue[self.serves[cur]].max(initial=0.0))
        if t < self.max_green_s and demand[self.serves[cur]].any():
            return Decision(
                cur, "extend", f"phase {cur} extended at {t:.0f} s: {queued:.0f} halted on a lane it serves"
            )
        why = "max-out" if t >= self.max_green_s else "gap-out"
        for k in range(1, n_p):
            p = (cur + k) % n_p
            if demand[self.serves[p]].any():
                waiting = float(d.lane_queue[self.serves[p]].max())
                return Decision(p, why, f"phase {cur} {why} at {t:.0f} s; phase {p} has {waiting:.0f} halted")
        return Decision(cur, "rest", f"phase {cur} rests in green: no demand elsewhere")

    def predict(
        self,
        observation: np.ndarray,
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,  # noqa: ARG002
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """Return (phases requested, (targets,)): per env the phase requested (emergency lanes closed)."""
        obs, single = as_batch(observation, self.obs_size)
        n = obs.shape[0]
        target = per_env_state(state, self._target, episode_start, (n,), -1, np.int64)
        for e in range(n):
            target[e] = self.decide(obs[e], int(target[e]))
        self._target = target
        actions = target.copy()
        return (actions[0] if single else actions), (target,)

    def reset(self) -> None:
        """Forget the phases requested and the recorded decisions (a new episode when no state is passed)."""
        self._target = None
        self.decisions = []


def actuated_for_env(env, max_green_s: float = 45.0):
    """Return the actuated baseline for ``env``: on Intersection-v2 the observation-driven one, on the
    networks operator action "none" (their own actuated timing; ``max_green_s`` is then the config's)."""
    from evcorridor.envs.intersection import IntersectionEnv

    if isinstance(env.unwrapped, IntersectionEnv):
        return IntersectionActuatedController.for_env(env, max_green_s)
    return ActuatedController.for_env(env)
