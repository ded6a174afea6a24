"""Train a stable-baselines3 agent on a benchmark env, reproducibly, and leave a model card.

An output directory holds the whole run:

- ``run.json``: what was asked (algorithm, env id and config, seed, budget, evaluation set-up),
  written first, so ``resume`` needs nothing else;
- ``logs/``: SB3's CSV log (``progress.csv``; TensorBoard too when ``tensorboard`` is installed)
  and ``evaluations.csv``, one row per held-out evaluation;
- ``checkpoints/``: the model and (off-policy) its replay buffer every ``checkpoint_every`` steps;
- ``best_model.zip``: the best model by the held-out evaluations (below), ``model.zip`` the last;
- ``model_card.json`` and ``MODEL_CARD.md``: the command, package version, env spec, seed, budget,
  wall time, steps per second, hyperparameters and the evaluation results.

Held-out evaluation: every ``eval_every`` steps the agent drives one episode per seed of
``EVAL_SEEDS`` (deterministic actions), never the seeds a leaderboard or a tuning study uses. The
leaderboard's reference (fixed-time, in its own action mode; the env's baseline where fixed-time
cannot drive it) runs once on the same seeds. *Best* is the lowest mean ``ev_response_time_s`` among evaluations whose mean
``mean_delay_s`` is at most ``DELAY_TOLERANCE`` times the baseline's (the benchmark's bar: a faster
ambulance without raising everyone's delay by more than 10%); until one qualifies, the lowest mean
delay.

Same seed, same run: the env's episodes and the agent's initialization and exploration follow
``seed`` (CPU torch is deterministic for these networks). A resumed run continues the same run
(its step count, exploration schedule, replay buffer and evaluations) from its last checkpoint;
the episodes after it differ from an uninterrupted run's, as the env's generator is not saved.

A run is asked for with a :class:`RunSpec` (checked before anything trains; ``train(spec, out_dir)``
runs it); a decision held ``decision_s`` seconds is :class:`HoldAction`:

>>> import gymnasium as gym
>>> spec = RunSpec("dqn", "EVCorridor/Intersection-v2", timesteps=20_000, seed=0)
>>> spec.eval_seeds == EVAL_SEEDS, spec.eval_every
(True, 10000)
>>> RunSpec("a2c", "EVCorridor/Intersection-v2", timesteps=20_000, seed=0)
Traceback (most recent call last):
...
ValueError: unknown algorithm 'a2c'; available: dqn, hybrid, qlearning, ppo
>>> env = HoldAction(gym.make("EVCorridor/Intersection-v2", config={"horizon_s": 60}), seconds=5)
>>> obs, info = env.reset(seed=0)
>>> start = env.unwrapped.core.time
>>> obs, reward, terminated, truncated, info = env.step(0)  # one decision, five env steps
>>> env.unwrapped.core.time - start
5.0
"""

from __future__ import annotations

import csv
import io
import json
import shlex
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import evcorridor
from evcorridor.files import write_json_atomic, write_text_atomic
from evcorridor.learning import hyperparams

EVAL_SEEDS: tuple[int, ...] = tuple(range(50_000, 50_010))  # held out: not the evaluation, tuning or leaderboard seeds
DELAY_TOLERANCE = 1.10  # a best model may raise the baseline's mean delay by at most this factor
EVAL_KEYS: tuple[str, ...] = ("ev_response_time_s", "mean_delay_s", "mean_queue_veh")


@dataclass(frozen=True)
class RunSpec:
    """What a training run is asked to do (``run.json``)."""

    algo: str  # "dqn" or "ppo"
    env_id: str
    timesteps: int  # agent steps: decisions, each held ``decision_s`` simulated seconds (hyperparameters)
    seed: int
    config: dict[str, Any] = field(default_factory=dict)  # env config overrides
    eval_every: int = 10_000  # agent steps between held-out evaluations
    eval_seeds: tuple[int, ...] = EVAL_SEEDS
    checkpoint_every: int = 10_000  # agent steps between checkpoints
    command: str = ""  # the command line that started the run (model card)

    def __post_init__(self) -> None:
        if self.env_id not in evcorridor.ENV_IDS:
            raise ValueError(f"unknown env {self.env_id!r}; registered: {', '.join(evcorridor.ENV_IDS)}")
        hyperparams.load(self.algo, self.env_id)  # refuses an unknown algorithm
        for name in ("timesteps", "eval_every", "checkpoint_every"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be at least 1, got {getattr(self, name)!r}")
        if not self.eval_seeds:
            raise ValueError("eval_seeds must name at least one seed")

    @classmethod
    def read(cls, out_dir: Path) -> RunSpec:
        """Return the spec saved in ``out_dir/run.json``."""
        data = json.loads((Path(out_dir) / "run.json").read_text())
        data["eval_seeds"] = tuple(data["eval_seeds"])
        return cls(**data)


def algo_class(algo: str) -> type:
    """Return the learner class of ``algo``: SB3's DQN or PPO, :class:`~evcorridor.learning.hybrid.AdvisedDQN`
    or :class:`~evcorridor.learning.qlearning.QLearning`."""
    if algo == "hybrid":
        from evcorridor.learning.hybrid import AdvisedDQN

        return AdvisedDQN
    if algo == "qlearning":
        from evcorridor.learning.qlearning import QLearning

        return QLearning
    from stable_baselines3 import DQN, PPO

    return {"dqn": DQN, "ppo": PPO}[algo]


class ScenarioMix(gym.Wrapper):
    """Each episode runs one of ``configs`` (episode configs through ``reset(options=...)``), drawn by a
    generator seeded with ``seed``: training across the demand levels a track is scored on."""

    def __init__(self, env: gym.Env, configs: list[dict[str, Any]], seed: int) -> None:
        super().__init__(env)
        self.configs = configs
        self._rng = np.random.default_rng(seed)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        config = self.configs[int(self._rng.integers(len(self.configs)))]
        return self.env.reset(seed=seed, options={**(options or {}), "config": config})


def training_env(spec: RunSpec, params: dict[str, Any]) -> gym.Env:
    """Return the env ``spec`` trains on: the env with the run's config, its episodes drawn from the track
    scenarios named by ``train_scenarios`` (if any), the advice features for the hybrid, and each decision
    held ``decision_s`` seconds."""
    from evcorridor.evaluation.suite import suite_for_env

    env = gym.make(spec.env_id, config={**params.get("env_config", {}), **spec.config})
    if params.get("train_scenarios"):
        suite = suite_for_env(spec.env_id)
        protocol = set(suite.spec.protocol)
        configs = [
            {k: v for k, v in suite.config(name).items() if k not in protocol} for name in params["train_scenarios"]
        ]
        env = ScenarioMix(env, configs, spec.seed)
    if spec.algo == "hybrid":
        from evcorridor.learning.hybrid import AdvisedObservation

        env = AdvisedObservation(env)
    decision_s = int(params.get("decision_s", 1))
    return HoldAction(env, decision_s) if decision_s > 1 else env


def acting(model: Any, algo: str, decision_s: int, env: gym.Env) -> Any:
    """Return the controller a trained ``model`` is on ``env``: with the hybrid's advice features, deciding
    every ``decision_s`` steps."""
    agent = HeldController(model, decision_s) if decision_s > 1 else model
    if algo == "hybrid":
        from evcorridor.learning.hybrid import HybridController

        return HybridController(agent, env)
    return agent


class HoldAction(gym.Wrapper):
    """Hold each action for ``seconds`` env steps (the rewards summed): the agent decides every ``seconds``."""

    def __init__(self, env: gym.Env, seconds: int) -> None:
        super().__init__(env)
        self.seconds = int(seconds)

    def step(self, action):
        total = 0.0
        for _ in range(self.seconds):
            obs, reward, terminated, truncated, info = self.env.step(action)
            total += float(reward)
            if terminated or truncated:
                break
        return obs, total, terminated, truncated, info


class HeldController:
    """A model deciding every ``seconds`` steps and holding its action in between; SB3's ``predict``
    (one env at a time: the held action is per episode, restarted by ``episode_start``)."""

    def __init__(self, model: Any, seconds: int) -> None:
        self.model, self.seconds = model, int(seconds)
        self.observation_space, self.action_space = model.observation_space, model.action_space
        self._action: Any = None
        self._age = 0

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """Return (the action, state): the model's every ``seconds`` steps, the held one in between."""
        fresh = episode_start is not None and bool(np.asarray(episode_start).reshape(-1)[0])
        if self._action is None or fresh or self._age >= self.seconds:
            self._action, state = self.model.predict(observation, state, episode_start, deterministic)
            self._age = 0
        self._age += 1
        return self._action, state


def read_card(path: str | Path) -> dict[str, Any]:
    """Return the model card beside the model saved at ``path`` ({} without one)."""
    card_path = Path(path).parent / "model_card.json"
    return json.loads(card_path.read_text()) if card_path.exists() else {}


def load_model(path: str | Path) -> Any:
    """Return the learner saved at ``path`` (a ``.zip`` written by ``train``), on the CPU. The algorithm is
    its model card's (without one: each algorithm tried in turn). To act on an env as in training (the
    decision interval, the hybrid's advice), use :func:`model_entry`."""
    return _load(path)[0]


def _load(path: str | Path) -> tuple[Any, str]:
    """Return (the learner saved at ``path``, its algorithm)."""
    card = read_card(path)
    algos = [card["algo"]] if "algo" in card else list(hyperparams.ALGOS)
    errors = []
    for algo in algos:
        try:
            return algo_class(algo).load(path, device="cpu"), algo
        except Exception as exc:  # noqa: BLE001 (the wrong class fails in many ways; all are reported)
            errors.append(f"{algo}: {exc}")
    raise ValueError(f"cannot load a model from {path}: {'; '.join(errors)}")


def model_entry(path: str | Path) -> Any:
    """Return a controller registry entry driving the model saved at ``path`` (its decision interval and, for
    the hybrid, the advice features from its model card); building it for an env whose spaces differ from
    the model's raises ControllerSupportError naming both."""
    from evcorridor.controllers.registry import ControllerEntry, ControllerSupportError

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"no model file {path}")
    model, algo = _load(path)
    decision_s = int(read_card(path).get("decision_s", 1))

    def factory(env: gym.Env) -> Any:
        agent = acting(model, algo, decision_s, env)
        obs_space = env.observation_space
        if algo == "hybrid":
            from evcorridor.learning.hybrid import Advisor

            n = env.observation_space.shape[0] + Advisor(env).size
            obs_space = gym.spaces.Box(0.0, 1.0, (n,), np.float32)
        if obs_space != model.observation_space or env.action_space != model.action_space:
            raise ControllerSupportError(
                f"model {path} was trained on observation {model.observation_space} and action "
                f"{model.action_space}; this env has {obs_space} and {env.action_space}"
            )
        return agent

    return ControllerEntry(str(path), factory, f"{algo} model {path}")


def _mean_metrics(env_id: str, controller_factory, seeds, config) -> dict[str, float]:
    from evcorridor.evaluation.runner import evaluate

    runs = evaluate(env_id, controller_factory, seeds, config=config)
    out = {k: float(np.mean([r[k] for r in runs])) for k in (*EVAL_KEYS, "ev_delay_s")}
    out["ev_completed"] = float(np.mean([bool(r["ev_completed"]) for r in runs]))
    return out


def _steps_of(path: Path) -> int:
    """Return the step count in a checkpoint's name (``model_<n>_steps.zip``, ``model_replay_buffer_<n>_steps.pkl``)."""
    return int(path.stem.split("_")[-2])


def _latest_checkpoint(out_dir: Path) -> tuple[Path, int] | None:
    """Return (the newest model checkpoint in ``out_dir``, its step count), or None."""
    found = [(_steps_of(p), p) for p in (out_dir / "checkpoints").glob("model_*_steps.zip")]
    if not found:
        return None
    steps, path = max(found)
    return path, steps


def train(
    spec: RunSpec,
    out_dir: str | Path,
    *,
    resume: bool = False,
    on_progress: Callable[[int], None] | None = None,
    params: dict[str, Any] | None = None,
    on_evaluation: Callable[[dict[str, float], dict[str, float]], None] | None = None,
) -> dict[str, Any]:
    """Train ``spec`` into ``out_dir`` (``resume``: continue the run found there from its last checkpoint);
    return the model card (also written as ``model_card.json`` and ``MODEL_CARD.md``). ``on_progress``
    is called with the step count as training goes; ``params`` replace keys of the packaged hyperparameters
    (a tuning trial's); ``on_evaluation(row, baseline)`` sees every held-out evaluation and may raise to
    stop the run (a pruned trial)."""
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList, CheckpointCallback
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.monitor import Monitor

    from evcorridor.controllers import registry

    out = Path(out_dir)
    if resume:
        spec = RunSpec.read(out)
    elif (out / "run.json").exists():
        raise FileExistsError(f"{out} already holds a run (run.json); resume it or choose another directory")
    out.mkdir(parents=True, exist_ok=True)
    (out / "logs").mkdir(exist_ok=True)
    if not resume:
        write_json_atomic(out / "run.json", asdict(spec))
    import torch

    torch.set_num_threads(1)  # these small networks train faster on one thread, and deterministically
    overrides = dict(params or {})
    params, version = hyperparams.load(spec.algo, spec.env_id)
    params = {**params, **overrides}
    sb3_params = {k: v for k, v in params.items() if k not in hyperparams.RUN_KEYS}
    decision_s = int(params.get("decision_s", 1))
    env = Monitor(training_env(spec, params), str(out / "logs" / "monitor"), override_existing=not resume)
    formats = ["csv"]
    try:
        import tensorboard  # noqa: F401

        formats.append("tensorboard")
    except ImportError:
        pass
    logger = configure(str(out / "logs"), formats)
    cls = algo_class(spec.algo)
    done_steps = 0
    if resume and (found := _latest_checkpoint(out)) is not None:
        path, done_steps = found
        model = cls.load(path, env=env, device="cpu")
        buffer = out / "checkpoints" / f"model_replay_buffer_{done_steps}_steps.pkl"
        if buffer.exists() and hasattr(model, "load_replay_buffer"):
            model.load_replay_buffer(buffer)
    else:
        if spec.algo == "qlearning":  # the table's discretization reads the env's structure
            sb3_params = {**sb3_params, "env_id": spec.env_id, "env_config": spec.config}
        model = cls("MlpPolicy", env, seed=spec.seed, device="cpu", verbose=0, **sb3_params)
    model.set_logger(logger)

    from evcorridor.leaderboard.board import reference_for

    baseline_name = reference_for(spec.env_id)  # the leaderboard's reference, in its own action mode
    entry = registry.get(baseline_name)
    baseline = _mean_metrics(
        spec.env_id, entry.make, spec.eval_seeds, registry.config_for(entry, spec.env_id, spec.config)
    )
    evaluations_csv = out / "logs" / "evaluations.csv"
    history: list[dict[str, float]] = []
    if resume and evaluations_csv.exists():
        with evaluations_csv.open() as f:  # (evaluations after the checkpoint are made again)
            history = [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]
        history = [h for h in history if h["timesteps"] <= done_steps]

    def better(row: dict[str, float], than: dict[str, float] | None) -> bool:
        if than is None:
            return True
        if row["qualifies"] != than["qualifies"]:
            return row["qualifies"] > than["qualifies"]
        key = "ev_response_time_s" if row["qualifies"] else "mean_delay_s"
        return row[key] < than[key]

    class HeldOut(BaseCallback):
        """Held-out evaluation every ``eval_every`` steps; keeps the best model and reports progress."""

        def _on_step(self) -> bool:
            n = self.num_timesteps
            if on_progress is not None:
                on_progress(n)
            if n % spec.eval_every == 0 or n == spec.timesteps:
                self.evaluate_now()
            return True

        def evaluate_now(self) -> None:
            n = int(model.num_timesteps)
            if history and int(history[-1]["timesteps"]) == n:
                return
            row = {
                "timesteps": float(n),
                **_mean_metrics(
                    spec.env_id, lambda e: acting(model, spec.algo, decision_s, e), spec.eval_seeds, spec.config
                ),
            }
            row["wall_s"] = round(time.perf_counter() - start, 1)  # since the run (or its resumption) started
            row["qualifies"] = float(row["mean_delay_s"] <= DELAY_TOLERANCE * baseline["mean_delay_s"])
            best = next((h for h in reversed(history) if h.get("best") == 1.0), None)
            row["best"] = float(better(row, best))
            if row["best"]:
                for h in history:
                    h["best"] = 0.0
                model.save(out / "best_model.zip")
            history.append(row)
            _write_csv(evaluations_csv, history)
            for k in EVAL_KEYS:
                self.logger.record(f"eval/{k}", row[k])
            if on_evaluation is not None:
                on_evaluation(row, baseline)

    class KeepLastBuffer(BaseCallback):
        """Delete all replay-buffer checkpoints but the newest (each is the whole buffer)."""

        def _on_step(self) -> bool:
            if self.num_timesteps % spec.checkpoint_every == 0:
                buffers = sorted((out / "checkpoints").glob("model_replay_buffer_*_steps.pkl"), key=_steps_of)
                for old in buffers[:-1]:
                    old.unlink()
            return True

    held_out = HeldOut()
    checkpoints = CheckpointCallback(
        save_freq=spec.checkpoint_every,
        save_path=str(out / "checkpoints"),
        name_prefix="model",
        save_replay_buffer=hasattr(model, "replay_buffer"),
    )
    start = time.perf_counter()
    remaining = spec.timesteps - done_steps
    if remaining > 0:
        callbacks = CallbackList([checkpoints, KeepLastBuffer(), held_out])
        model.learn(remaining, callback=callbacks, reset_num_timesteps=not resume)
    held_out.evaluate_now()  # the final model is always evaluated
    wall_s = time.perf_counter() - start
    model.save(out / "model.zip")
    env.close()
    best = next(h for h in history if h["best"] == 1.0)
    card = {
        "algo": spec.algo,
        "env_id": spec.env_id,
        "config": spec.config,
        "observation_space": repr(env.observation_space),
        "action_space": repr(env.action_space),
        "seed": spec.seed,
        "timesteps": spec.timesteps,
        "resumed_at": done_steps if resume else None,
        "wall_time_s": round(wall_s, 1),
        "steps_per_s": round(remaining / wall_s, 1) if remaining > 0 and wall_s > 0 else None,
        "command": spec.command,
        "evcorridor_version": evcorridor.__version__,
        "decision_s": decision_s,
        "hyperparameters": {"file": f"{spec.algo}.toml", "version": version, **params, "overrides": overrides},
        "evaluation": {
            "seeds": list(spec.eval_seeds),
            "rule": f"best: lowest mean ev_response_time_s with mean_delay_s <= {DELAY_TOLERANCE} x the baseline's",
            "baseline": {"controller": baseline_name, **baseline},
            "best": best,
            "final": history[-1],
        },
    }
    write_json_atomic(out / "model_card.json", card)
    (out / "MODEL_CARD.md").write_text(model_card_markdown(card))
    return card


def model_card_markdown(card: dict[str, Any]) -> str:
    """Return the model card as Markdown."""
    ev = card["evaluation"]

    def row(name: str, m: dict[str, Any]) -> str:
        return f"| {name} | " + " | ".join(f"{m[k]:.2f}" for k in EVAL_KEYS) + f" | {m['ev_completed']:.0%} |"

    lines = [
        f"# {card['algo'].upper()} on {card['env_id']}",
        "",
        f"- command: `{card['command']}`" if card["command"] else "- command: (called from Python)",
        f"- evcorridor {card['evcorridor_version']}, seed {card['seed']}, {card['timesteps']:,} steps, "
        f"{card['wall_time_s']} s wall time ({card['steps_per_s']} steps/s)",
        f"- env config: `{json.dumps(card['config'])}`; observation {card['observation_space']}, "
        f"action {card['action_space']}",
        f"- hyperparameters: `{card['hyperparameters']['file']}` version {card['hyperparameters']['version']}",
        *(
            [f"- the best model was reached {ev['best']['wall_s']:.0f} s into the run (evaluations included)"]
            if "wall_s" in ev["best"]
            else []
        ),
        "",
        f"Held-out evaluation, seeds {ev['seeds'][0]}..{ev['seeds'][-1]}, means ({ev['rule']}):",
        "",
        "| controller | " + " | ".join(EVAL_KEYS) + " | ambulances through |",
        "| --- |" + " --- |" * (len(EVAL_KEYS) + 1),
        row(f"{ev['baseline']['controller']} (baseline)", ev["baseline"]),
        row(f"best model ({int(ev['best']['timesteps']):,} steps)", ev["best"]),
        row(f"final model ({int(ev['final']['timesteps']):,} steps)", ev["final"]),
        "",
    ]
    return "\n".join(lines)


def command_line() -> str:
    """Return the running command line, quoted for a shell (the model card's ``command``)."""
    return " ".join(shlex.quote(a) for a in ["evcorridor", *sys.argv[1:]])


def _write_csv(path: Path, rows: list[dict[str, float]]) -> None:
    """Write ``rows`` as CSV atomically."""
    buf = io.StringIO(newline="")
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    write_text_atomic(path, buf.getvalue())


def cards_table(models_dir: str | Path) -> str:
    """Return a Markdown table of the model cards in ``models_dir/*/model_card.json``: what each model is,
    its training budget and wall time, and its held-out evaluation against the baseline (the shipped
    models' table in docs/learning.md is this, for ``leaderboards/models``)."""
    lines = [
        "| model | env | steps | wall time [min] | steps/s | best at step | best reached [min] "
        "| ambulance response [s]: model / fixed-time | delay [s/veh]: model / fixed-time |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for card_path in sorted(Path(models_dir).glob("*/model_card.json")):
        card = json.loads(card_path.read_text())
        ev = card["evaluation"]
        best, base = ev["best"], ev["baseline"]
        if "wall_s" in best:
            reached = f"{best['wall_s'] / 60:.1f}"
        else:  # cards before evaluations kept their time: in proportion to the steps (~)
            reached = f"~{card['wall_time_s'] * best['timesteps'] / card['timesteps'] / 60:.1f}"
        lines.append(
            f"| `{card_path.parent.name}` | {card['env_id']} | {card['timesteps']:,} | {card['wall_time_s'] / 60:.1f} "
            f"| {card['steps_per_s']} | {int(best['timesteps']):,} | {reached} "
            f"| {best['ev_response_time_s']:.1f} / {base['ev_response_time_s']:.1f} "
            f"| {best['mean_delay_s']:.1f} / {base['mean_delay_s']:.1f} |"
        )
    return "\n".join(lines)
