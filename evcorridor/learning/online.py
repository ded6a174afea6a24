"""Continuous learning: a trained DQN (or hybrid) that keeps learning from the episodes it controls.

:class:`OnlineLearner` acts like the frozen model (greedy, one decision every ``decision_s`` steps)
and meanwhile stores each decision's transition (observation, action, the reward summed over the
held steps, the next decision's observation) in a bounded replay buffer of its own
(``buffer_size`` transitions, the oldest dropped first), and every ``update_every`` decisions takes
one DQN gradient step on a batch from it, until ``max_updates`` steps have been spent (the update
budget); the target network follows every ``target_every`` updates. The defaults fine-tune rather
than retrain: a learning rate of 5e-5 (a tenth of DQN's default 5e-4) and no update before 1,000 transitions
(about 17 intersection episodes) of the new traffic, since updating at the trained rate from the
first few greedy transitions made the Intersection DQN worse on the very demand it was trained
for (the hand-set model shipped first: episode return -114 [-163, -65] over 20 episodes; the tuned
one: delay +2.6 s/veh [+0.4, +5.3] over 40). Rewards are the env's own
(``info["rewards"]`` under the episode's ``reward_weights``). It needs the runner's per-step
``observe`` hook (:func:`evcorridor.evaluation.runner.run_episode`), which ``evcorridor evaluate
--online`` passes. Episodes must run in order in one process: learning carries over from each to
the next, so an online evaluation is serial, and it is never on the leaderboard's main track.

:func:`demand_shift` measures adaptation: the frozen model and the online learner control the same
seeded episodes, first at the track's medium demand, then after a change of demand (a config
override such as heavier left turns); the result pairs them episode by episode.

>>> from evcorridor.learning.online import OnlineLearner
>>> OnlineLearner.__init__.__kwdefaults__["buffer_size"]
10000
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from evcorridor.envs.metrics import weighted_reward
from evcorridor.leaderboard.stats import Estimate, paired_difference


class OnlineLearner:
    """A DQN controller that learns while it acts (see the module docstring); SB3's ``predict``."""

    def __init__(
        self,
        model: Any,
        env: gym.Env,
        *,
        decision_s: int = 1,
        buffer_size: int = 10_000,
        batch_size: int = 64,
        learning_rate: float = 5e-5,
        update_every: int = 4,
        target_every: int = 1_000,
        max_updates: int = 100_000,
        learning_starts: int = 1_000,
        features: Any = None,
    ) -> None:
        from stable_baselines3.common.buffers import ReplayBuffer
        from stable_baselines3.common.logger import Logger

        try:
            from stable_baselines3.common.utils import FloatSchedule as schedule  # SB3 >= 2.6
        except ImportError:  # pragma: no cover
            from stable_baselines3.common.utils import get_schedule_fn as schedule

        if not hasattr(model, "q_net"):
            raise ValueError(f"online learning needs a DQN model, got {type(model).__name__}")
        self.model = model
        self.decision_s = int(decision_s)
        self.batch_size, self.update_every, self.target_every = int(batch_size), int(update_every), int(target_every)
        self.max_updates, self.learning_starts = int(max_updates), int(learning_starts)
        self.features = features  # the hybrid's advisor, or None
        self.buffer = ReplayBuffer(
            int(buffer_size), model.observation_space, model.action_space, device="cpu", n_envs=1,
            handle_timeout_termination=False,
        )  # fmt: skip
        model.replay_buffer = self.buffer
        model.set_logger(Logger(folder=None, output_formats=[]))
        model.lr_schedule = schedule(float(learning_rate))  # train() reads the rate from here
        self.observation_space, self.action_space = env.observation_space, env.action_space
        self.updates = 0
        self.decisions = 0
        self._pending: tuple[np.ndarray, int] | None = None  # the last decision's (observation, action)
        self._reward = 0.0
        self._age = 0
        self._action: Any = None

    def _model_obs(self, observation: np.ndarray) -> np.ndarray:
        obs = np.asarray(observation, dtype=np.float32)
        return obs if self.features is None else np.concatenate([obs, self.features.features(obs)])

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):  # noqa: ARG002
        """Return (the action, state): the model's greedy choice every ``decision_s`` steps, held in between;
        at each decision the previous one's transition is stored and the learner may update."""
        fresh = episode_start is not None and bool(np.asarray(episode_start).reshape(-1)[0])
        if fresh:
            self._pending, self._reward, self._action = None, 0.0, None
            if self.features is not None:
                self.features.reset()
        obs = self._model_obs(observation)
        if self._action is not None and self._age < self.decision_s:
            self._age += 1
            return self._action, state
        if self._pending is not None:
            prev, action = self._pending
            self.buffer.add(prev, obs, np.array([action]), np.array([self._reward]), np.array([False]), [{}])
            self._learn()
        action, _ = self.model.predict(obs, deterministic=True)
        self._action, self._age, self._reward = action, 1, 0.0
        self._pending = (obs, int(action))
        self.decisions += 1
        return action, state

    def observe(self, env: gym.Env, info: dict[str, Any]) -> None:
        """Add this step's reward (the env's weights) to the decision being held; forget it at the episode end."""
        self._reward += weighted_reward(info["rewards"], env.unwrapped.scenario.reward_weights)
        if "metrics" in info:  # the episode ended: its last decision has no next observation
            self._pending = None

    def _learn(self) -> None:
        if self.updates >= self.max_updates or self.buffer.size() < self.learning_starts:
            return
        if self.decisions % self.update_every:
            return
        self.model.train(gradient_steps=1, batch_size=self.batch_size)
        self.updates += 1
        if self.updates % self.target_every == 0:
            self.model.q_net_target.load_state_dict(self.model.q_net.state_dict())


def online_entry(path: str, **learner: Any) -> Any:
    """Return a controller registry entry whose factory returns one :class:`OnlineLearner` for the model
    saved at ``path`` (built on the first env, then the same learner for every episode, so learning
    carries over); ``learner`` are its keyword arguments."""
    from evcorridor.controllers.registry import ControllerEntry
    from evcorridor.learning.train import _load, model_entry, read_card

    frozen = model_entry(path)  # checks the spaces on every env, as for the frozen model
    model, algo = _load(path)
    decision_s = int(read_card(path).get("decision_s", 1))
    made: list[OnlineLearner] = []

    def factory(env: gym.Env) -> OnlineLearner:
        frozen.make(env)
        if not made:
            features = None
            if algo == "hybrid":
                from evcorridor.learning.hybrid import Advisor

                features = Advisor(env)
            made.append(OnlineLearner(model, env, decision_s=decision_s, features=features, **learner))
        return made[0]

    return ControllerEntry(f"{path} (online)", factory, f"{algo} model {path}, learning online")


ADAPT_FIRST_SEED = 70_000  # demand-shift episodes: seeds no training, tuning or leaderboard run uses
# the documented demand shifts of the Intersection track, applied on top of its medium scenario
SHIFTS: dict[str, dict[str, Any]] = {
    "heavy-left": {"turn_ratios": [0.4, 0.5, 0.1]},  # left turns 15% -> 40% of every approach
    "east-west": {"demand_vph": [500, 1200, 500, 1200]},  # the major road swaps to E-W, 1.3x as heavy
    "ambulance-left": {"ev_turn": "L"},  # the ambulance turns left (trained: straight on)
}
METRICS = ("return", "ev_response_time_s", "mean_delay_s")


@dataclass(frozen=True)
class AdaptationResult:
    """The frozen model against the online learner on the same episodes, before and after a demand shift."""

    model: str
    env_id: str
    shift: dict[str, Any]  # the config override applied after the first ``before`` episodes
    before: int  # episodes at the track's medium demand
    seeds: tuple[int, ...]  # one per episode, in order
    frozen: dict[str, tuple[float, ...]]  # per metric (METRICS), one value per episode
    online: dict[str, tuple[float, ...]]
    updates: int  # gradient steps the learner took in all

    def windows(self) -> dict[str, slice]:
        """Return the episode windows compared: before the shift, then each half of the shifted episodes."""
        after = len(self.seeds) - self.before
        mid = self.before + after // 2
        return {
            "before": slice(0, self.before),
            "after, 1st half": slice(self.before, mid),
            "after, 2nd half": slice(mid, None),
        }

    def difference(self, metric: str, window: str) -> Estimate:
        """Return online minus frozen of ``metric`` over a window's episodes (paired, 95% bootstrap CI)."""
        sl = self.windows()[window]
        return paired_difference(np.array(self.online[metric][sl]), np.array(self.frozen[metric][sl]))


def demand_shift(
    model_path: str | Path,
    shift: dict[str, Any],
    *,
    before: int = 40,
    after: int = 160,
    first_seed: int = ADAPT_FIRST_SEED,
    **learner: Any,
) -> AdaptationResult:
    """Return the frozen model at ``model_path`` and an :class:`OnlineLearner` of it (``learner`` its keyword
    arguments) over the same ``before + after`` seeded episodes of the model's env: ``before`` at its track's
    medium scenario, then ``after`` with ``shift`` applied on top. The learner carries its learning across
    all of them; the frozen model never changes. Returns, delays and response times per episode."""
    from evcorridor.evaluation.runner import run_episode
    from evcorridor.evaluation.suite import SuiteError, suite_for_env
    from evcorridor.learning.train import model_entry, read_card

    env_id = read_card(model_path).get("env_id")
    try:
        suite = suite_for_env(str(env_id))
    except SuiteError as exc:
        raise ValueError(f"model {model_path} has no track (its card names env {env_id!r})") from exc
    medium = suite.config("medium")
    envs = [gym.make(env_id, config=medium), gym.make(env_id, config={**medium, **shift})]
    frozen = model_entry(model_path).make(envs[0])
    online = online_entry(str(model_path), **learner).make(envs[0])
    seeds = tuple(range(first_seed, first_seed + before + after))
    rows: dict[str, dict[str, list[float]]] = {"frozen": {m: [] for m in METRICS}, "online": {m: [] for m in METRICS}}
    for i, seed in enumerate(seeds):
        env = envs[int(i >= before)]
        for name, controller in (("frozen", frozen), ("online", online)):
            total = [0.0]

            def add(e: gym.Env, info: dict[str, Any], total: list[float] = total) -> None:
                total[0] += weighted_reward(info["rewards"], e.unwrapped.scenario.reward_weights)

            metrics = run_episode(env, controller, seed, observe=add)
            for metric, value in zip(
                METRICS, (total[0], metrics["ev_response_time_s"], metrics["mean_delay_s"]), strict=True
            ):
                rows[name][metric].append(float(value))
    return AdaptationResult(
        str(model_path), env_id, dict(shift), before, seeds,
        {m: tuple(v) for m, v in rows["frozen"].items()}, {m: tuple(v) for m, v in rows["online"].items()},
        online.updates,
    )  # fmt: skip


def adaptation_table(results: dict[str, AdaptationResult]) -> str:
    """Return a markdown table: per shift and window, the frozen model's means and online minus frozen (95% CI)."""
    head = "| shift | episodes | frozen: return / ambulance s / delay s | online - frozen: return | ambulance s | delay s |"
    lines = [head, "|---|---|---|---|---|---|"]
    for name, res in results.items():
        for window, sl in res.windows().items():
            means = " / ".join(f"{np.mean(res.frozen[m][sl]):.1f}" for m in METRICS)
            diffs = []
            for m in METRICS:
                d = res.difference(m, window)
                diffs.append(f"{d.value:+.1f} [{d.low:+.1f}, {d.high:+.1f}]")
            n = len(res.seeds[sl])
            lines.append(f"| {name} | {window} ({n}) | {means} | " + " | ".join(diffs) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    """Print the adaptation table of a model (default: the shipped Intersection DQN of a source checkout)
    under every documented shift: ``python -m evcorridor.learning.online [MODEL.zip]``."""
    import sys

    import torch

    torch.set_num_threads(1)  # one episode at a time: more threads only contend
    args = sys.argv[1:] if argv is None else argv
    shipped = Path(__file__).resolve().parents[2] / "leaderboards" / "models" / "dqn-intersection" / "best_model.zip"
    path = Path(args[0]) if args else shipped
    print(adaptation_table({name: demand_shift(path, shift) for name, shift in SHIFTS.items()}))


if __name__ == "__main__":
    main()
