"""Tabular Q-learning: the classic baseline, and the source paper's Q-table step.

One-step Q-learning, ``Q[s, a] += alpha * (r + gamma * max_a' Q[s', a'] - Q[s, a])`` on every
transition as it happens (no replay of old ones), epsilon-greedy, on a small documented
discretization of the observation (:class:`Discretizer`), read through the env's own
``decode(obs)``:

- **Intersection-v2** (800 states): the phase shown (4) x the ambulance (none, or its approach
  (4) x its turn (3) x whether it is detected within ``NEAR_M`` of the stop line (2): 25) x the
  phase with the most vehicles queued per lane it serves (4) x whether the shown phase has had
  its minimum green (2).
- **Corridor-v2, Grid-v2, Arterial-v2** (operator actions, 96 states): the ambulance (not
  dispatched; dispatched and not detected; detected farther than ``NEAR_M``; within ``NEAR_M``) x
  whether its next junction shows the phase serving it (2) x the vehicles queued on its approach
  (0, 1-4, 5 or more: 3) x whether that approach's emergency lane is open (2) x whether the
  junction shows green (2).

:class:`QLearning` is stable-baselines3's DQN with the network replaced by the table
(:class:`TabularQPolicy`) and its gradient step by the update above on the newest transition,
so training, checkpoints, callbacks, logging, ``save``/``load`` and ``predict`` are SB3's own.
``learning_rate`` is ``alpha``.

>>> import gymnasium as gym, evcorridor
>>> from evcorridor.learning.qlearning import Discretizer
>>> env = gym.make("EVCorridor/Intersection-v2")
>>> d = Discretizer(env)
>>> d.n_states
800
>>> obs, _ = env.reset(seed=0)
>>> 0 <= d.state(obs) < d.n_states
True
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3 import DQN
from stable_baselines3.common.policies import BasePolicy

NEAR_M = 150.0  # the ambulance "near" its stop line (the decision-quality radius) [m]
QUEUE_BINS = (1.0, 5.0)  # vehicles queued on the ambulance's approach: 0, 1-4, 5 or more [veh]


class Discretizer:
    """Maps an observation of one env to a state index (see the module docstring)."""

    def __init__(self, env: gym.Env) -> None:
        from evcorridor.controllers.base import phase_lanes
        from evcorridor.envs.intersection import IntersectionEnv
        from evcorridor.envs.network_env import NetworkEnv

        base = env.unwrapped
        self._decode = base.decode
        if isinstance(base, IntersectionEnv):
            self.kind = "intersection"
            self._p = int(base.n_phases)
            self._lanes = phase_lanes(env)  # [P, 4, n]
            self._lane_n = self._lanes.sum(axis=(1, 2))
            self._min_green = float(base.scenario.min_green_s)
            self.n_states = self._p * 25 * self._p * 2
        elif isinstance(base, NetworkEnv) and base.scenario.action_mode == "operator" and base.action_space.n > 1:
            from evcorridor.controllers.preemption import CorridorPreemptionController

            self.kind = "network"
            raw = gym.make(base.spec.id, config={**base.config, "action_mode": "raw"})
            self._path = CorridorPreemptionController.for_env(raw).path  # the ambulance's path from ev_route
            raw.close()
            g = base.network.graph
            self._serving = np.array([[g.serving_phase(a, t) for t in range(3)] for a in range(g.n_approaches)])
            self._junction = g.approach_junction
            self.n_states = 4 * 2 * 3 * 2 * 2
        else:
            raise ValueError(f"no Q-learning discretization for {base.spec.id}")

    def state(self, observation: np.ndarray) -> int:
        """Return the state index of one observation."""
        d = self._decode(np.asarray(observation))
        if self.kind == "intersection":
            p = self._p
            phase = max(int(d.phase), 0)
            ev = 0
            if d.ev_dispatched and d.ev_approach >= 0:
                a = int(d.ev_approach)
                near = bool(d.ev_detected[a]) and float(d.ev_distance_m[a]) <= NEAR_M
                ev = 1 + (a * 3 + max(int(d.ev_turn), 0)) * 2 + int(near)
            queued = np.array([d.lane_queue[self._lanes[q]].sum() for q in range(p)]) / np.maximum(self._lane_n, 1)
            busiest = int(np.argmax(queued))
            served = int(d.signal_state == "green" and d.time_in_state_s >= self._min_green)
            return ((phase * 25 + ev) * p + busiest) * 2 + served
        path = self._path(d.ev_route) if d.ev_dispatched else []
        if not path:
            return 0
        a, turn = path[0]
        j = int(self._junction[a])
        if not d.ev_detected[a]:
            ev = 1
        else:
            ev = 3 if float(d.ev_distance_m[a]) <= NEAR_M else 2
        serves = int(int(d.phase[j]) == int(self._serving[a, turn]))
        queue = int(np.searchsorted(QUEUE_BINS, float(d.lane_queue[a].sum()), side="right"))
        lane = int(bool(d.emergency_lane[a]))
        green = int(d.signal_state[j] == "green")
        return (((ev * 2 + serves) * 3 + queue) * 2 + lane) * 2 + green


class QTable(th.nn.Module):
    """The Q-table as a module (so SB3 saves, loads and copies it like a network)."""

    def __init__(self, n_states: int, n_actions: int) -> None:
        super().__init__()
        self.table = th.nn.Parameter(th.zeros(n_states, n_actions, dtype=th.float64), requires_grad=False)


class TabularQPolicy(BasePolicy):
    """Greedy on the Q-table of the discretized observation. ``env_id`` and ``env_config`` name the env
    whose :class:`Discretizer` it uses (saved with the model, so ``load`` rebuilds it)."""

    def __init__(
        self, observation_space, action_space, lr_schedule, *, env_id: str, env_config: dict | None = None, **_: Any
    ) -> None:
        super().__init__(observation_space, action_space)
        env = gym.make(env_id, config=dict(env_config or {}))
        self.discretizer = Discretizer(env)
        env.close()
        n = int(action_space.n)
        self.q_net = QTable(self.discretizer.n_states, n)
        self.q_net_target = QTable(self.discretizer.n_states, n)
        self.optimizer = th.optim.SGD(self.parameters(), lr=float(lr_schedule(1.0)))  # unused: SB3 saves one

    def states(self, observation: np.ndarray) -> np.ndarray:
        """Return the state index of each observation of a batch [(B,) D]."""
        obs = np.asarray(observation).reshape(-1, np.asarray(observation).shape[-1])
        return np.array([self.discretizer.state(o) for o in obs], dtype=np.int64)

    def _predict(self, observation: th.Tensor, deterministic: bool = True) -> th.Tensor:  # noqa: ARG002
        s = th.as_tensor(self.states(observation.cpu().numpy()))
        return self.q_net.table[s].argmax(dim=1)

    def forward(self, observation: th.Tensor, deterministic: bool = True) -> th.Tensor:
        return self._predict(observation, deterministic)

    def set_training_mode(self, mode: bool) -> None:
        self.train(mode)
        self.training = mode


class QLearning(DQN):
    """Tabular one-step Q-learning with SB3's machinery (see the module docstring). ``policy`` must be
    ``"MlpPolicy"`` or :class:`TabularQPolicy`; ``env_id`` / ``env_config`` go to the policy."""

    def __init__(self, policy: Any, env: Any, *, env_id: str | None = None, env_config: dict | None = None, **kw):
        if env_id is not None:
            kw["policy_kwargs"] = {**kw.get("policy_kwargs", {}), "env_id": env_id, "env_config": env_config or {}}
        if policy == "MlpPolicy":
            policy = TabularQPolicy
        kw.setdefault("train_freq", 1)
        kw.setdefault("gradient_steps", 1)
        kw.setdefault("learning_starts", 0)
        kw.setdefault("target_update_interval", 1)
        super().__init__(policy, env, **kw)

    def train(self, gradient_steps: int, batch_size: int = 1) -> None:  # noqa: ARG002
        """Update the table on the newest transition (called after every step, ``train_freq=1``)."""
        buf = self.replay_buffer
        i = (buf.pos - 1) % buf.buffer_size
        table = self.policy.q_net.table.data
        policy = self.policy
        alpha = float(self.lr_schedule(self._current_progress_remaining))
        for e in range(buf.n_envs):
            s = int(policy.states(buf.observations[i, e])[0])
            s2 = int(policy.states(buf.next_observations[i, e])[0])
            a = int(buf.actions[i, e].reshape(-1)[0])
            terminal = float(buf.dones[i, e]) * (1.0 - float(buf.timeouts[i, e]))
            target = float(buf.rewards[i, e]) + self.gamma * (1.0 - terminal) * float(table[s2].max())
            table[s, a] += alpha * (target - table[s, a])
        self._n_updates += 1
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/visited_states", int((table != 0).any(dim=1).sum()))
