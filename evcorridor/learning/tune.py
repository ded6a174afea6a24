"""Hyperparameter search with Optuna: ``evcorridor tune ALGO --env ID --trials N --storage sqlite:///FILE``.

Each trial trains ``algo`` on ``env_id`` for ``timesteps`` decisions with hyperparameters drawn
from :func:`search_space` (the same space for DQN and the hybrid, so their comparison is fair),
evaluating it every ``eval_every`` steps on ``TUNE_SEEDS``, seeds no leaderboard, evaluation or
training run uses. The first trial of a new study is the hyperparameter file's current values
(:func:`incumbent`), so the study shows what tuning gains over them. The objective is the leaderboard's normalized score on those seeds against
the reference controller: ``1 - ev_delay / ref - max(0, delay / ref - 1)``, maximized; every
evaluation is reported to Optuna, and from the second half of a trial's budget on the median
pruner stops a trial whose score trails the median of earlier trials at the same step (earlier
evaluations do not predict a trial's end: in the first Intersection study the incumbent went from
-1.76 at 10,000 steps to 0.59 at 30,000, and values pruned for the hybrid at 10,000 were DQN's
best). The study lives in its storage (SQLite), so an
interrupted study resumes where it stopped: trials left running by a killed process are marked
failed and the study runs until ``trials`` trials have finished (completed or pruned).

:func:`write_best` writes the best trial's hyperparameters into the versioned hyperparameter file
(the ``[env_id]`` table of ``<algo>.toml``) and bumps its version.

>>> from evcorridor.learning.tune import toml_value
>>> toml_value({"net_arch": [64, 64]}), toml_value(0.0005), toml_value(True)
('{ net_arch = [64, 64] }', '0.0005', 'true')
"""

from __future__ import annotations

import re
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from evcorridor.files import write_text_atomic

TUNE_SEEDS: tuple[int, ...] = tuple(range(60_000, 60_010))  # held out from training, evaluation and leaderboards
TUNABLE = ("dqn", "hybrid")


def search_space(trial: Any) -> dict[str, Any]:
    """Return the hyperparameters of one trial (DQN's keyword arguments; the hybrid's too)."""
    width = trial.suggest_categorical("net_width", [64, 128, 256])
    return {
        "learning_rate": trial.suggest_float("learning_rate", 1e-4, 3e-3, log=True),
        "gamma": trial.suggest_categorical("gamma", [0.9, 0.95, 0.98, 0.99]),
        "batch_size": trial.suggest_categorical("batch_size", [32, 64, 128]),
        "train_freq": trial.suggest_categorical("train_freq", [1, 4]),
        "target_update_interval": trial.suggest_categorical("target_update_interval", [250, 500, 1000, 2000]),
        "exploration_fraction": trial.suggest_float("exploration_fraction", 0.05, 0.5),
        "exploration_final_eps": trial.suggest_float("exploration_final_eps", 0.01, 0.1),
        "policy_kwargs": {"net_arch": [width, width]},
    }


def incumbent(algo: str, env_id: str) -> dict[str, Any]:
    """Return the hyperparameter file's current values for ``env_id`` as one trial's parameters (Optuna's
    names, as :func:`search_space` draws them): a new study tries them first, so tuning is measured
    against what it would replace."""
    from evcorridor.learning import hyperparams

    params, _version = hyperparams.load(algo, env_id)
    names = ("learning_rate", "gamma", "batch_size", "train_freq", "target_update_interval")
    names += ("exploration_fraction", "exploration_final_eps")
    return {"net_width": params["policy_kwargs"]["net_arch"][0], **{k: params[k] for k in names}}


def score(row: dict[str, float], reference: dict[str, float]) -> float:
    """Return the normalized score of one held-out evaluation against the reference's on the same seeds."""
    from evcorridor.leaderboard.stats import normalized_score

    return normalized_score(row["ev_delay_s"], reference["ev_delay_s"], row["mean_delay_s"], reference["mean_delay_s"])


def tune(
    algo: str,
    env_id: str,
    *,
    trials: int,
    storage: str,
    study_name: str | None = None,
    timesteps: int = 50_000,
    eval_every: int = 10_000,
    seed: int = 0,
    config: dict[str, Any] | None = None,
    seeds: tuple[int, ...] = TUNE_SEEDS,
    on_trial: Callable[[Any], None] | None = None,
) -> Any:
    """Run (or resume) the study ``study_name`` (default ``<algo>-<env id>``) in ``storage`` until ``trials``
    trials have finished, each evaluated on ``seeds``; return the Optuna study. ``on_trial(trial)`` is
    called after each trial."""
    import optuna

    from evcorridor.learning.train import RunSpec, train

    if algo not in TUNABLE:
        raise ValueError(f"tuning covers {', '.join(TUNABLE)}; got {algo!r}")
    if trials < 1:
        raise ValueError(f"trials must be at least 1, got {trials}")
    RunSpec(algo, env_id, timesteps, seed, dict(config or {}), eval_every=eval_every)  # checks the arguments
    name = study_name or f"{algo}-{env_id.replace('/', '-')}"
    study = optuna.create_study(
        study_name=name,
        storage=storage,
        load_if_exists=True,
        direction="maximize",
        pruner=optuna.pruners.MedianPruner(n_startup_trials=2, n_warmup_steps=timesteps // 2),
    )
    # a resumed study must not replay the first run's draws: the sampler's seed moves on with the trials
    study.sampler = optuna.samplers.TPESampler(seed=seed + len(study.trials))
    for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
        study.tell(t.number, state=optuna.trial.TrialState.FAIL)  # left by an interrupted run
    if not study.trials:
        study.enqueue_trial(incumbent(algo, env_id), skip_if_exists=True)
    study.set_user_attr("algo", algo)
    study.set_user_attr("env_id", env_id)
    study.set_user_attr("seeds", [int(x) for x in seeds])

    def objective(trial: optuna.Trial) -> float:
        params = search_space(trial)
        spec = RunSpec(
            algo, env_id, timesteps, seed, dict(config or {}), eval_every=eval_every, eval_seeds=tuple(seeds),
            checkpoint_every=timesteps, command=f"tune trial {trial.number}",
        )  # fmt: skip
        scores: list[float] = []

        def report(row: dict[str, float], reference: dict[str, float]) -> None:
            scores.append(score(row, reference))
            step = int(row["timesteps"])
            trial.report(scores[-1], step)
            if step < timesteps and trial.should_prune():
                raise optuna.TrialPruned(f"score {scores[-1]:.3f} at {step} steps")

        with tempfile.TemporaryDirectory(prefix="evcorridor-tune-") as out:
            train(spec, out, params=params, on_evaluation=report)
        return max(scores)

    def done() -> int:
        finished = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED)
        return len(study.get_trials(deepcopy=False, states=finished))

    callbacks = [lambda _study, trial: on_trial(trial)] if on_trial is not None else []
    while done() < trials:
        study.optimize(objective, n_trials=trials - done(), callbacks=callbacks, catch=())
    return study


def best_params(study: Any) -> dict[str, Any]:
    """Return the best trial's hyperparameters as the learner's keyword arguments."""
    import optuna

    trial = optuna.trial.FixedTrial(study.best_trial.params)
    return search_space(trial)


def toml_value(value: Any) -> str:
    """Return ``value`` (bool, int, float, str, list or dict of those) as a TOML value."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {toml_value(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"cannot write {value!r} ({type(value).__name__}) as TOML")


def hyperparams_file(algo: str) -> Path:
    """Return the path of the packaged hyperparameter file of ``algo``."""
    from importlib import resources

    return Path(str(resources.files("evcorridor.learning.hyperparams").joinpath(f"{algo}.toml")))


def write_best(study: Any, path: str | Path | None = None) -> Path:
    """Write the best trial's hyperparameters into the ``[env_id]`` table of the study's algorithm's file
    (default: the packaged one), keeping that table's other keys (``decision_s``, ...) and every comment
    outside it, and bump the file's version; return the path. The table records the study and trial."""
    import sys

    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover
        import tomli as tomllib

    algo, env_id = study.user_attrs["algo"], study.user_attrs["env_id"]
    path = Path(path) if path is not None else hyperparams_file(algo)
    text = path.read_text()
    data = tomllib.loads(text)
    table = {**data.get(env_id, {}), **best_params(study)}
    best = study.best_trial
    seeds = study.user_attrs.get("seeds", list(TUNE_SEEDS))
    header = f'["{env_id}"]'
    block = [
        f"# tuned: study {study.study_name!r}, trial {best.number}, score {best.value:.3f} on seeds "
        f"{seeds[0]}-{seeds[-1]}",
        header,
        *(f"{k} = {toml_value(v)}" for k, v in table.items()),
    ]
    # the old table (and a "# tuned:" line above it) runs to the next table header, comment or the end
    pattern = re.compile(r"(?:^# tuned:[^\n]*\n)?^" + re.escape(header) + r"[^\n]*\n(?:(?![\[#])[^\n]*\n?)*", re.M)
    new_block = "\n".join(block) + "\n"
    text = pattern.sub(lambda _m: new_block + "\n", text, count=1) if pattern.search(text) else (
        text.rstrip("\n") + "\n\n" + new_block
    )  # fmt: skip
    version = int(data["version"]) + 1
    text = re.sub(r"^version = \d+", f"version = {version}", text, count=1, flags=re.M)
    tomllib.loads(text)  # still valid TOML
    write_text_atomic(path, text)
    return path
