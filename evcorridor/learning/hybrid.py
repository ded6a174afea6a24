"""The hybrid: Deep Q-Learning with the traffic-sense recommendations (the source paper's method).

The recommendations (:mod:`evcorridor.recommend.operational`) reach the agent three ways:

1. **As features.** :class:`AdvisedObservation` appends to every observation which rules fired
   (one flag per rule), the action following them (one-hot) and the actions they allow (below),
   so the Q-network sees what the rules would do.
2. **As advice while exploring.** :class:`AdvisedDQN` is SB3's DQN whose exploratory steps take
   the advised action with probability ``advice_p``, decaying linearly from ``advice_initial``
   to 0 over the first ``advice_fraction`` of training (a random action otherwise), so early
   experience contains the rules' good moves without the agent being bound to them.
3. **Optionally as a mask** (``mask=True``): when a preemption recommendation fires, the actions
   that would not serve the ambulance are masked out of the greedy choice (training and acting).

On Intersection-v2 the advised action is the env action following the recommendations; on the
networks (operator actions) preemption maps to ``green_wave``, an emergency lane to
``open_lane``, rerouting to ``reroute_ev`` and nothing else to ``none`` (the actuated default,
which already splits the green). Everything the agent needs is in its observation, so a saved
model acts in a fresh process once its env is wrapped again (:func:`hybrid_controller`).

>>> import gymnasium as gym, evcorridor
>>> from evcorridor.learning.hybrid import AdvisedObservation
>>> env = AdvisedObservation(gym.make("EVCorridor/Intersection-v2", config={"horizon_s": 10}))
>>> obs, _ = env.reset(seed=0)
>>> obs.shape[0] - env.unwrapped.observation_space.shape[0]  # 3 rule flags, 20 advice, 20 allowed
43
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3 import DQN
from stable_baselines3.dqn.policies import DQNPolicy, QNetwork

RULES: tuple[str, ...] = ("preemption", "emergency-lane", "green-split", "reroute")

# the operator actions a preemption recommendation leaves allowed under the mask, and the advice per rule
_OPERATOR_ADVICE = {"preemption": "green_wave", "emergency-lane": "open_lane", "reroute": "reroute_ev"}
_OPERATOR_SERVING = ("hold", "preempt", "green_wave", "open_lane")


class Advisor:
    """The recommendations of one env turned into (rule flags, advised action, allowed actions)."""

    def __init__(self, env: gym.Env) -> None:
        from evcorridor.envs.intersection import IntersectionEnv
        from evcorridor.envs.network_env import NetworkEnv
        from evcorridor.recommend.operational import NetworkRecommender, Recommender

        base = env.unwrapped
        if not isinstance(base.action_space, gym.spaces.Discrete):
            raise ValueError(f"the hybrid needs a discrete action space; {base.spec.id} has {base.action_space}")
        self.n_actions = int(base.action_space.n)
        if isinstance(base, IntersectionEnv):
            self.recommender: Any = Recommender(env)
            self.rules = RULES[:3]
            self._operator: tuple[str, ...] | None = None
        elif isinstance(base, NetworkEnv) and base.scenario.action_mode == "operator" and base.n_junctions > 0:
            from evcorridor.envs.operator import OPERATOR_ACTIONS

            # the same network in raw mode: its recommender reads the same observation (a test checks)
            twin = gym.make(base.spec.id, config={**base.config, "action_mode": "raw"})
            self.recommender = NetworkRecommender(twin)
            twin.close()
            self.rules = RULES
            self._operator = OPERATOR_ACTIONS
        else:
            raise ValueError(f"no recommendations for {base.spec.id} in this action mode")
        self.size = len(self.rules) + 2 * self.n_actions

    def reset(self) -> None:
        """Forget the episode (the network recommender's detections of the ambulance)."""
        if self._operator is not None:
            self.recommender.reset()

    def features(self, observation: np.ndarray) -> np.ndarray:
        """Return float32 [rules + 2 n]: the rules that fired, the advised action one-hot, the allowed actions."""
        recs = self.recommender.recommend(observation)
        fired = {r.rule for r in recs}
        flags = np.array([rule in fired for rule in self.rules], dtype=np.float32)
        advice = np.zeros(self.n_actions, dtype=np.float32)
        allowed = np.ones(self.n_actions, dtype=np.float32)
        if self._operator is None:
            action = int(self.recommender.follow(observation, recs))
            if "preemption" in fired:  # only the preempted phase serves the ambulance (any lane choice)
                p = self.recommender.n_phases
                allowed[:] = (np.arange(self.n_actions) % p) == action % p
        else:
            name = next((_OPERATOR_ADVICE[r.rule] for r in recs if r.rule in _OPERATOR_ADVICE), "none")
            action = self._operator.index(name)
            if "preemption" in fired:
                allowed[:] = [a in _OPERATOR_SERVING for a in self._operator]
        advice[action] = 1.0
        return np.concatenate([flags, advice, allowed])


class AdvisedObservation(gym.ObservationWrapper):
    """Appends the :class:`Advisor`'s features to every observation (in [0, 1], as the env's own)."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.advisor = Advisor(env)
        inner = env.observation_space
        n = inner.shape[0] + self.advisor.size
        self.observation_space = gym.spaces.Box(0.0, 1.0, (n,), np.float32)

    def reset(self, **kwargs):
        self.advisor.reset()
        return super().reset(**kwargs)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        return np.concatenate([np.asarray(observation, dtype=np.float32), self.advisor.features(observation)])


def advice_of(obs: np.ndarray, n_actions: int) -> tuple[np.ndarray, np.ndarray]:
    """Return (advised action per row, allowed mask per row) from advised observations [(B,) D]."""
    obs = np.asarray(obs).reshape(-1, np.asarray(obs).shape[-1])
    advice = obs[:, -2 * n_actions : -n_actions].argmax(axis=1)
    allowed = obs[:, -n_actions:] > 0.5
    return advice, allowed


class MaskedQNetwork(QNetwork):
    """A Q-network whose greedy choice skips the actions the observation's mask (its last n values) disallows."""

    def _predict(self, observation: th.Tensor, deterministic: bool = True) -> th.Tensor:  # noqa: ARG002
        q = self(observation)
        allowed = observation[:, -q.shape[1] :] > 0.5
        return th.where(allowed, q, th.full_like(q, -th.inf)).argmax(dim=1).reshape(-1)


class MaskedDQNPolicy(DQNPolicy):
    """SB3's DQN policy with :class:`MaskedQNetwork`."""

    def make_q_net(self) -> QNetwork:
        net_args = self._update_features_extractor(self.net_args, features_extractor=None)
        return MaskedQNetwork(**net_args).to(self.device)


class AdvisedDQN(DQN):
    """DQN taking the advised action on a share of its exploratory steps (see the module docstring).

    Extra keyword arguments: ``advice_initial`` (advice probability at the start, 0-1),
    ``advice_fraction`` (share of training over which it decays to 0) and ``mask`` (mask the greedy
    and the random choices as the rules allow). Exploring steps before ``learning_starts`` follow
    the advice too, with the same probability."""

    def __init__(
        self,
        policy: Any,
        env: Any,
        *,
        advice_initial: float = 0.5,
        advice_fraction: float = 0.5,
        mask: bool = False,
        **kwargs: Any,
    ) -> None:
        if mask and policy == "MlpPolicy":
            policy = MaskedDQNPolicy
        self.advice_initial, self.advice_fraction, self.mask = float(advice_initial), float(advice_fraction), mask
        super().__init__(policy, env, **kwargs)

    def advice_p(self) -> float:
        """Return the probability that an exploratory step follows the advice now."""
        if self.advice_fraction <= 0:
            return 0.0
        done = 1.0 - self._current_progress_remaining
        return self.advice_initial * max(0.0, 1.0 - done / self.advice_fraction)

    def _explore(self, observation: np.ndarray) -> np.ndarray:
        """Return exploratory actions: the advice with probability ``advice_p``, else random (allowed) ones."""
        n = int(self.action_space.n)
        advice, allowed = advice_of(observation, n)
        out = []
        for a, ok in zip(advice, allowed, strict=True):
            if np.random.rand() < self.advice_p():  # noqa: NPY002 (SB3's seeded global generator, as DQN's own)
                out.append(int(a))
            else:
                out.append(int(np.random.choice(np.flatnonzero(ok) if self.mask else np.arange(n))))  # noqa: NPY002
        return np.asarray(out)

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = False):
        """Return (actions, state): greedy when ``deterministic`` or with probability 1 - epsilon, else exploring."""
        if deterministic or np.random.rand() >= self.exploration_rate:  # noqa: NPY002 (as DQN.predict)
            return self.policy.predict(observation, state, episode_start, deterministic)
        actions = self._explore(observation)
        return (actions if np.asarray(observation).ndim > 1 else actions[0]), state

    def _sample_action(self, learning_starts: int, action_noise: Any = None, n_envs: int = 1):  # noqa: ARG002
        if self.num_timesteps < learning_starts:
            action = self._explore(self._last_obs)
        else:
            action, _ = self.predict(self._last_obs, deterministic=False)
        return action, action


class HybridController:
    """A trained hybrid acting on a plain env: builds the advice features from each observation; SB3's ``predict``."""

    def __init__(self, model: Any, env: gym.Env) -> None:
        self.model = model
        self.advisor = Advisor(env)
        self.observation_space, self.action_space = env.observation_space, env.action_space

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """Return (the action, state) the model chooses on ``observation`` with its advice features."""
        if episode_start is not None and bool(np.asarray(episode_start).reshape(-1)[0]):
            self.advisor.reset()
        obs = np.asarray(observation, dtype=np.float32)
        if obs.ndim == 1:
            full = np.concatenate([obs, self.advisor.features(obs)])
        else:
            full = np.stack([np.concatenate([o, self.advisor.features(o)]) for o in obs])
        return self.model.predict(full, state, episode_start, deterministic)
