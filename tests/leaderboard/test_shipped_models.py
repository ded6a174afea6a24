"""Shipped models join the leaderboard under their algorithm's name, keyed by their file's digest."""

from __future__ import annotations

import importlib.util
import shutil
from pathlib import Path

import pytest

import evcorridor

pytest.importorskip("stable_baselines3")

from evcorridor.files import sha256_file  # noqa: E402
from evcorridor.leaderboard import run  # noqa: E402
from evcorridor.learning.train import RunSpec, train  # noqa: E402

ENV = "EVCorridor/Intersection-v2"


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    out = tmp_path_factory.mktemp("models")
    spec = RunSpec("dqn", ENV, 300, 0, {"horizon_s": 60.0}, eval_every=300, eval_seeds=(50_000,), checkpoint_every=300)
    train(spec, out / "dqn-intersection")
    shutil.rmtree(out / "dqn-intersection" / "checkpoints")
    return out


def test_a_shipped_model_is_planned_with_its_digest(models) -> None:
    assert run.shipped_models(models, ENV) == {"dqn": models / "dqn-intersection" / "best_model.zip"}
    assert run.shipped_models(models, "EVCorridor/Corridor-v2") == {}
    (plan,) = run.plan_leaderboard(["intersection"], quick=True, models_dir=models)
    tasks = plan.tasks["dqn"]
    path = models / "dqn-intersection" / "best_model.zip"
    assert {t.controller for t in tasks} == {str(path)}
    assert {t.controller_digest for t in tasks} == {sha256_file(path)}
    assert tasks[0].key.startswith(f"{path}#{sha256_file(path)[:16]}|intersection@")
    assert "shipped dqn model" in plan.descriptions["dqn"]
    assert "fixed-time" in plan.tasks and "dqn" not in run.plan_leaderboard(["intersection"], quick=True)[0].tasks


def test_without_the_rl_extra_no_model_is_planned(models, monkeypatch) -> None:
    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "stable_baselines3" else real(name, *a)
    )
    assert run.shipped_models(models, ENV) == {}


SHIPPED = sorted((Path(__file__).resolve().parents[2] / "leaderboards" / "models").glob("*/model_card.json"))


@pytest.mark.parametrize("card_path", SHIPPED, ids=[p.parent.name for p in SHIPPED])
def test_every_shipped_model_loads_and_acts_on_its_env(card_path: Path) -> None:
    import json

    import gymnasium as gym

    from evcorridor.learning.train import model_entry

    card = json.loads(card_path.read_text())
    assert card["env_id"] in evcorridor.ENV_IDS and card["algo"] in ("dqn", "hybrid")
    assert card["evaluation"]["best"]["qualifies"] in (0.0, 1.0) and card["command"].startswith("evcorridor train")
    env = gym.make(card["env_id"], config={"horizon_s": 30.0})
    controller = model_entry(card_path.parent / "best_model.zip").make(env)
    obs, _ = env.reset(seed=0)
    for _ in range(30):
        action, _ = controller.predict(obs, deterministic=True)
        assert env.action_space.contains(action)
        obs, *_ = env.step(action)


@pytest.mark.slow  # a quick leaderboard run
def test_the_leaderboard_says_when_the_models_cannot_run(models, tmp_path, monkeypatch) -> None:
    from typer.testing import CliRunner

    from evcorridor.cli import app

    out = tmp_path / "board"
    shutil.copytree(models, out / "models")
    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "stable_baselines3" else real(name, *a)
    )
    result = CliRunner().invoke(
        app, ["leaderboard", "--quick", "--track", "roundabout", "--backend", "serial", "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    assert "need the rl extra (pip install -e '.[rl]')" in " ".join(result.output.split())
