"""Fixed-time control timed by Webster's method from the configured demand."""

from __future__ import annotations

import numpy as np

from evcorridor.controllers.base import Decision, as_batch, per_env_state
from evcorridor.envs.intersection import IntersectionEnv
from evcorridor.sim.signal_timing import FixedTimePlan, webster_plan


class FixedTimeController:
    """Cycles through the phases on Webster's plan; never opens the emergency lane
    (action = phase, i.e. emergency choice 0).

    The cycle clock is the recurrent ``state`` of SB3's ``predict``: one float per env,
    the seconds since the episode started (``episode_start`` resets it). Without a
    state passed in, the controller keeps its own clock.
    """

    def __init__(
        self, plan: FixedTimePlan, obs_size: int, n_phases: int, offset_s: float = 0.0, record: bool = False
    ) -> None:
        self.plan = plan
        self.obs_size = obs_size
        self.n_phases = n_phases
        self.offset_s = offset_s
        self.record = record
        self.decisions: list[Decision] = []
        self._clock: np.ndarray | None = None

    @classmethod
    def for_env(cls, env, record: bool = False) -> FixedTimeController:
        """Return the Webster controller for ``env`` (a gymnasium env or wrapper of IntersectionEnv);
        ``record`` keeps every decision (:class:`Decision`)."""
        base = env.unwrapped
        if not isinstance(base, IntersectionEnv):
            raise ValueError("the fixed-time controller drives the single intersection of Intersection-v1")
        plan = webster_plan(base.scenario, base.network.phases)
        # continue the warm-up's cycle so the first decision does not force a switch
        return cls(plan, base.layout.size, base.n_phases, offset_s=base.scenario.warmup_s, record=record)

    def predict(
        self,
        observation: np.ndarray,
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,  # noqa: ARG002
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """Return (actions, (clock,)): the phase of the plan at each env's clock."""
        obs, single = as_batch(observation, self.obs_size)
        n = obs.shape[0]
        clock = per_env_state(state, self._clock, episode_start, (n,), 0.0, np.float64)
        actions = np.array([self.plan.phase_at(self.offset_s + t) for t in clock], dtype=np.int64)
        if self.record:
            for a, t in zip(actions, clock, strict=True):
                into = (self.offset_s + t) % self.plan.cycle_s
                why = f"phase {a}: {into:.0f} s into the {self.plan.cycle_s:.0f} s Webster cycle"
                self.decisions.append(Decision(int(a), "plan", why))
        clock = clock + 1.0
        self._clock = clock
        return (actions[0] if single else actions), (clock,)

    def reset(self) -> None:
        """Forget the internal clock and the recorded decisions (start of a new episode when no state is passed)."""
        self._clock = None
        self.decisions = []
