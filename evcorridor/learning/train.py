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
env's rule baseline (fixed-time on Intersection-v1, actuated on the networks) runs once on the same
seeds. *Best* is the lowest mean ``ev_response_time_s`` among evaluations whose mean
``mean_delay_s`` is at most ``DELAY_TOLERANCE`` times the baseline's (the benchmark's bar: a faster
ambulance without raising everyone's delay by more than 10%); until one qualifies, the lowest mean
delay.

Same seed, same run: the env's episodes and the agent's initialization and exploration follow
``seed`` (CPU torch is deterministic for these networks). A resumed run continues the same run
(its step count, exploration schedule, replay buffer and evaluations) from its last checkpoint;
the episodes after it differ from an uninterrupted run's, as the env's generator is not saved.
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
    """Return the stable-baselines3 class of ``algo``."""
    from stable_baselines3 import DQN, PPO

    return {"dqn": DQN, "ppo": PPO}[algo]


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


def load_model(path: str | Path) -> Any:
    """Return the controller saved at ``path`` (a ``.zip`` written by ``train``), on the CPU: the SB3 model,
    wrapped in :class:`HeldController` when it decides every few seconds; its ``predict`` is the
    controller interface. The algorithm and the decision interval are read from the model card beside
    it (without one: each algorithm tried in turn, every second)."""
    path = Path(path)
    card_path = path.parent / "model_card.json"
    card = json.loads(card_path.read_text()) if card_path.exists() else {}
    algos = [card["algo"]] if "algo" in card else list(hyperparams.ALGOS)
    errors = []
    for algo in algos:
        try:
            model = algo_class(algo).load(path, device="cpu")
        except Exception as exc:  # noqa: BLE001 (the wrong class fails in many ways; all are reported)
            errors.append(f"{algo}: {exc}")
            continue
        seconds = int(card.get("decision_s", 1))
        return HeldController(model, seconds) if seconds > 1 else model
    raise ValueError(f"cannot load a model from {path}: {'; '.join(errors)}")


def model_entry(path: str | Path) -> Any:
    """Return a controller registry entry driving the model saved at ``path``; building it for an env whose
    spaces differ from the model's raises ControllerSupportError naming both."""
    from evcorridor.controllers.registry import ControllerEntry, ControllerSupportError

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"no model file {path}")
    model = load_model(path)

    def factory(env: gym.Env) -> Any:
        spaces = getattr(model, "model", model)
        if env.observation_space != spaces.observation_space or env.action_space != spaces.action_space:
            raise ControllerSupportError(
                f"model {path} was trained on observation {spaces.observation_space} and action "
                f"{spaces.action_space}; this env has {env.observation_space} and {env.action_space}"
            )
        return model

    return ControllerEntry(str(path), factory, f"SB3 model {path}")


def _mean_metrics(env_id: str, controller_factory, seeds, config) -> dict[str, float]:
    from evcorridor.evaluation.runner import evaluate

    runs = evaluate(env_id, controller_factory, seeds, config=config)
    out = {k: float(np.mean([r[k] for r in runs])) for k in EVAL_KEYS}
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
) -> dict[str, Any]:
    """Train ``spec`` into ``out_dir`` (``resume``: continue the run found there from its last checkpoint);
    return the model card (also written as ``model_card.json`` and ``MODEL_CARD.md``). ``on_progress``
    is called with the step count as training goes."""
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
    params, version = hyperparams.load(spec.algo, spec.env_id)
    sb3_params = {k: v for k, v in params.items() if k not in hyperparams.RUN_KEYS}
    decision_s = int(params.get("decision_s", 1))
    train_config = {**params.get("env_config", {}), **spec.config}
    env = gym.make(spec.env_id, config=train_config)
    if decision_s > 1:
        env = HoldAction(env, decision_s)
    env = Monitor(env, str(out / "logs" / "monitor"), override_existing=not resume)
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
        model = cls("MlpPolicy", env, seed=spec.seed, device="cpu", verbose=0, **sb3_params)
    model.set_logger(logger)

    baseline_name = registry.baseline_name(spec.env_id)
    baseline = _mean_metrics(spec.env_id, registry.get(baseline_name).make, spec.eval_seeds, spec.config)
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
            agent = HeldController(model, decision_s) if decision_s > 1 else model
            row = {
                "timesteps": float(n),
                **_mean_metrics(spec.env_id, lambda _env: agent, spec.eval_seeds, spec.config),
            }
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
        "hyperparameters": {"file": f"{spec.algo}.toml", "version": version, **params},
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
