"""Training: same seed, same run; a saved model acts in a fresh process; an interrupted run resumes."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import pytest

import evcorridor  # noqa: F401  (registers the ids)
from evcorridor.learning.train import RunSpec, load_model, train

ENV = "EVCorridor/Intersection-v2"
SHORT = {"horizon_s": 120.0, "ev_entry_time_s": (5.0, 20.0)}


def _spec(**kw) -> RunSpec:
    base = {"eval_every": 700, "eval_seeds": (50_000, 50_001), "checkpoint_every": 500}
    return RunSpec("dqn", ENV, 1400, 7, SHORT, **{**base, **kw})


def _actions(model, seed: int = 11, steps: int = 60) -> list[int]:
    env = gym.make(ENV, config=SHORT)
    obs, _ = env.reset(seed=seed)
    out = []
    for _ in range(steps):
        action, _ = model.predict(obs, deterministic=True)
        out.append(int(action))
        obs, *_ = env.step(action)
    return out


def _evaluations(out: Path) -> list[dict[str, str]]:
    with (out / "logs" / "evaluations.csv").open() as f:
        return list(csv.DictReader(f))


@pytest.mark.slow  # two training runs, about 30 s (the default suite keeps under 5 minutes)
def test_same_seed_same_run(tmp_path) -> None:
    cards = [train(_spec(), tmp_path / name) for name in ("a", "b")]

    def untimed(rows: list[dict]) -> list[dict]:  # the wall time of an evaluation is not a result
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]

    ev = [c["evaluation"] for c in cards]
    assert ev[0]["baseline"] == ev[1]["baseline"] and untimed([ev[0]["best"]]) == untimed([ev[1]["best"]])
    assert untimed(_evaluations(tmp_path / "a")) == untimed(_evaluations(tmp_path / "b"))
    assert len(_evaluations(tmp_path / "a")) == 2
    assert _actions(load_model(tmp_path / "a" / "model.zip")) == _actions(load_model(tmp_path / "b" / "model.zip"))
    card = json.loads((tmp_path / "a" / "model_card.json").read_text())
    assert card["timesteps"] == 1400 and card["hyperparameters"]["version"] >= 1 and card["steps_per_s"] > 0
    assert "best model" in (tmp_path / "a" / "MODEL_CARD.md").read_text()


@pytest.mark.slow
def test_a_saved_model_acts_in_a_fresh_process_and_is_refused_on_another_env(tmp_path) -> None:
    train(_spec(), tmp_path / "a")
    root = Path(__file__).resolve().parents[2]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")])}
    cli = [sys.executable, "-m", "evcorridor.cli", "evaluate", "--controller", str(tmp_path / "a" / "best_model.zip")]
    ok = subprocess.run([*cli, "--seeds", "1"], env=env, capture_output=True, text=True, timeout=300)
    assert ok.returncode == 0 and "ev_response_time_s" in ok.stdout, ok.stdout + ok.stderr
    wrong = subprocess.run([*cli, "--env", "EVCorridor/Corridor-v2"], env=env, capture_output=True, text=True)
    assert wrong.returncode == 2 and "was trained on observation" in wrong.stderr, wrong.stderr


@pytest.mark.slow  # two training runs, about 25 s
def test_an_interrupted_run_resumes_from_its_last_checkpoint(tmp_path) -> None:
    out = tmp_path / "run"
    first = train(_spec(), out)
    for name in ("model_1000_steps.zip", "model_replay_buffer_1000_steps.pkl"):  # interrupted after step 500
        (out / "checkpoints" / name).unlink(missing_ok=True)
    with pytest.raises(FileExistsError, match="already holds a run"):
        train(_spec(), out)
    card = train(_spec(), out, resume=True)
    assert card["resumed_at"] == 500 and card["timesteps"] == 1400 and card["seed"] == first["seed"]
    assert [int(float(r["timesteps"])) for r in _evaluations(out)] == [700, 1400]


def test_the_cli_refuses_an_unknown_algorithm_and_a_bad_config(tmp_path) -> None:
    from typer.testing import CliRunner

    from evcorridor.cli import app

    runner = CliRunner()
    unknown = runner.invoke(app, ["train", "a2c", "--out", str(tmp_path / "x")])
    assert unknown.exit_code == 2 and "unknown algorithm 'a2c'" in unknown.output
    bad = tmp_path / "bad.toml"
    bad.write_text("horizon_s = 'long'\n")
    refused = runner.invoke(app, ["train", "dqn", "--config", str(bad), "--out", str(tmp_path / "y")])
    assert refused.exit_code == 2 and "horizon_s" in refused.output and not (tmp_path / "y").exists()


def test_a_held_decision_lasts_its_seconds_in_training_and_in_evaluation() -> None:
    import numpy as np

    from evcorridor.learning.train import HeldController, HoldAction

    class Counter:
        observation_space = action_space = None
        calls = 0

        def predict(self, observation, state=None, episode_start=None, deterministic=True):  # noqa: ARG002
            self.calls += 1
            return self.calls, state

    held = HeldController(Counter(), 5)
    actions = [held.predict(None, episode_start=np.array([t == 0]))[0] for t in range(12)]
    assert actions == [1] * 5 + [2] * 5 + [3] * 2
    assert held.predict(None, episode_start=np.array([True]))[0] == 4  # a new episode decides at once
    env = HoldAction(gym.make(ENV, config=SHORT), 5)
    env.reset(seed=0)
    rewards = []
    inner = gym.make(ENV, config=SHORT)
    inner.reset(seed=0)
    for _ in range(5):
        rewards.append(inner.step(0)[1])
    assert env.step(0)[1] == pytest.approx(sum(rewards)) and env.unwrapped.steps == 5


@pytest.mark.parametrize(
    ("algo", "env_id"),
    [("hybrid", "EVCorridor/Corridor-v2"), pytest.param("qlearning", ENV, marks=pytest.mark.slow)],
)
def test_every_learner_trains_and_acts_alike_in_a_fresh_process(tmp_path, algo: str, env_id: str) -> None:
    from evcorridor.evaluation.runner import evaluate
    from evcorridor.learning.train import model_entry

    spec = RunSpec(algo, env_id, 300, 2, SHORT, eval_every=300, eval_seeds=(50_000,), checkpoint_every=300)
    card = train(spec, tmp_path / "run")
    assert card["algo"] == algo and card["decision_s"] == 5
    path = tmp_path / "run" / "best_model.zip"
    here = evaluate(env_id, model_entry(path).make, [7], config=SHORT)[0]
    (tmp_path / "short.json").write_text(json.dumps(SHORT))
    root = Path(__file__).resolve().parents[2]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")])}
    code = (
        "import json, sys; from evcorridor.evaluation.runner import evaluate; "
        "from evcorridor.learning.train import model_entry; "
        f"r = evaluate({env_id!r}, model_entry(sys.argv[1]).make, [7], config=json.load(open(sys.argv[2])))[0]; "
        "print(json.dumps(r))"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code, str(path), str(tmp_path / "short.json")],
        env=env, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout.strip().splitlines()[-1]) == json.loads(json.dumps(here))
