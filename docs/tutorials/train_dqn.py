"""Tutorial: train DQN with stable-baselines3 on Intersection, then Corridor, and compare it with the rules.

Needs the ``rl`` extra (stable-baselines3 and torch): ``pip install -e ".[rl]"``. Run it from a source
checkout: ``python docs/tutorials/train_dqn.py``. Three environment variables set its budget:

- ``EVCORRIDOR_TUTORIAL_STEPS``: training steps (decisions) per env; default the shipped models'
  budgets, 100,000 on Intersection and 150,000 on Corridor (CI: 2000, which learns nothing);
- ``EVCORRIDOR_TUTORIAL_SEEDS``: evaluation seeds per scenario (default 20, CI 3);
- ``EVCORRIDOR_TUTORIAL_OUT``: where the runs go (default: a temporary folder). A run found there
  with the same budget is reused if finished and resumed from its last checkpoint if interrupted;
  for another budget, choose another folder.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

# small networks run fastest on one thread per process; the evaluation workers inherit this
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

import evcorridor  # noqa: F401 (registers the EVCorridor/* ids)
from evcorridor.evaluation.campaign import plan_tasks, run_plan
from evcorridor.evaluation.suite import Suite, suite_for_env
from evcorridor.leaderboard import stats
from evcorridor.leaderboard.board import baselines_for, reference_for
from evcorridor.leaderboard.run import shipped_models
from evcorridor.learning.train import RunSpec, train

ROOT = Path(__file__).resolve().parents[2]  # the source checkout: leaderboards/models is there
ENVS = ("EVCorridor/Intersection-v2", "EVCorridor/Corridor-v2")
DEFAULT_STEPS = {"EVCorridor/Intersection-v2": 100_000, "EVCorridor/Corridor-v2": 150_000}  # the shipped cards'
RULES = ("fixed-time", "actuated", "preemption", "green-wave")  # green-wave: only the networks have it
SCENARIOS = ["medium", "high"]
METRICS = {"ev_response_time_s": "ambulance response [s]", "mean_delay_s": "mean delay [s/veh]"}


def train_dqn(env_id: str, steps: int, out: Path) -> Path:
    """Train DQN on ``env_id`` with the package's hyperparameters (``dqn.toml``) and return its best model."""
    run_dir = out / f"dqn-{env_id.split('/')[1].split('-')[0].lower()}"
    card_file = run_dir / "model_card.json"
    if card_file.exists() and json.loads(card_file.read_text())["timesteps"] == steps:
        print(f"{env_id}: reusing the run in {run_dir}")
    else:
        # an interrupted run of the same budget goes on from its last checkpoint (every 10,000 steps)
        resume = (run_dir / "run.json").exists() and RunSpec.read(run_dir).timesteps == steps
        # seed 0 and the default evaluation/checkpoint cadence: the shipped models' own recipe
        card = train(RunSpec("dqn", env_id, timesteps=steps, seed=0), run_dir, resume=resume)
        best = card["evaluation"]["best"]
        print(
            f"{env_id}: trained {steps:,} steps in {card['wall_time_s']:.0f} s; best model at step "
            f"{int(best['timesteps']):,} (held-out seeds: ambulance {best['ev_response_time_s']:.1f} s, "
            f"delay {best['mean_delay_s']:.1f} s/veh; fixed-time {card['evaluation']['baseline']['ev_response_time_s']:.1f} s, "
            f"{card['evaluation']['baseline']['mean_delay_s']:.1f} s/veh)"
        )  # fmt: skip
    # best_model.zip: the held-out evaluations' pick; model.zip beside it is the last one
    return run_dir / "best_model.zip"


def evaluate(controllers: dict[str, str], suite: Suite) -> dict[str, list[dict[str, Any]]]:
    """Run every controller (by name: a registered rule or a model .zip) on every scenario and seed of
    ``suite``, all in one pool of workers, and return each controller's episode records in plan order."""
    tasks = {name: plan_tasks(spec, suite) for name, spec in controllers.items()}
    records = run_plan([t for ts in tasks.values() for t in ts])
    failed = [r for r in records if r["status"] != "ok"]
    if failed:
        raise RuntimeError(f"{len(failed)} episodes failed, the first: {failed[0]['error']}")
    by_key = {r["key"]: r for r in records}
    return {name: [by_key[t.key] for t in ts] for name, ts in tasks.items()}


def print_table(suite: Suite, results: dict[str, list[dict[str, Any]]], reference: str) -> None:
    """Print per scenario every controller's means and its paired difference to ``reference`` [95% interval]."""

    def values(name: str, scenario: str, key: str) -> np.ndarray:
        return np.array([r["metrics"][key] for r in results[name] if r["scenario"] == scenario])

    for scenario in suite.scenarios:
        print(
            f"\n{suite.env_id}, {scenario} demand, {len(suite.seeds)} seeds: "
            f"mean, and the difference to {reference} paired by seed [95% interval]"
        )
        print(f"  {'controller':24s}" + "".join(f"{label:>34s}" for label in METRICS.values()))
        for name in results:
            cells = []
            for key in METRICS:
                x = values(name, scenario, key)
                if name == reference:
                    cells.append(f"{x.mean():8.1f}{'(reference)':>26s}")
                    continue
                d = stats.paired_difference(x, values(reference, scenario, key))
                cells.append(f"{x.mean():8.1f}   {d.value:+6.1f} [{d.low:+6.1f}, {d.high:+6.1f}]")
            print(f"  {name:24s}" + "".join(f"{c:>34s}" for c in cells))


def main() -> None:
    out = Path(os.environ.get("EVCORRIDOR_TUTORIAL_OUT") or tempfile.mkdtemp())
    n_seeds = int(os.environ.get("EVCORRIDOR_TUTORIAL_SEEDS", "20"))
    steps_override = os.environ.get("EVCORRIDOR_TUTORIAL_STEPS")
    for env_id in ENVS:
        # 1. Train. train() writes run.json, logs, checkpoints, the best and last model and a model card.
        steps = int(steps_override) if steps_override else DEFAULT_STEPS[env_id]
        model = train_dqn(env_id, steps, out)

        # 2. The shipped, fully trained model for this env, found as the leaderboard finds it: the
        #    folder in leaderboards/models whose model card names the env.
        shipped = shipped_models(ROOT / "leaderboards" / "models", env_id).get("dqn")

        # 3. Evaluate the models and the rules on the same seeded scenarios of the env's track (the
        #    leaderboard's public seeds), so every difference is paired seed by seed. Each controller
        #    runs in its own action mode: fixed-time and preemption set phases, actuated, green-wave and
        #    the Corridor DQN (trained on the env's default, operator actions) choose interventions.
        suite = suite_for_env(env_id).restricted(SCENARIOS, n_seeds=n_seeds)
        reference = reference_for(env_id)  # fixed-time: the leaderboard's reference
        controllers = {r: r for r in RULES if r in baselines_for(env_id)}
        controllers[f"dqn, {steps:,} steps"] = str(model)
        if shipped is not None:
            controllers["dqn, shipped"] = str(shipped)
        else:
            print(f"{env_id}: no shipped model found under {ROOT / 'leaderboards' / 'models'}")
        print_table(suite, evaluate(controllers, suite), reference)
        print()
    print(f"runs saved under {out}")


if __name__ == "__main__":
    main()
