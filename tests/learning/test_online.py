"""Online learning: a bounded buffer, an update budget, learning carried across episodes, off the frozen model."""

from __future__ import annotations

import gymnasium as gym
import pytest

pytest.importorskip("stable_baselines3")

from evcorridor.evaluation.runner import evaluate  # noqa: E402
from evcorridor.learning.online import OnlineLearner, online_entry  # noqa: E402
from evcorridor.learning.train import RunSpec, load_model, train  # noqa: E402

ENV = "EVCorridor/Intersection-v2"
SHORT = {"horizon_s": 60.0}


@pytest.fixture(scope="module")
def model_path(tmp_path_factory):
    out = tmp_path_factory.mktemp("online")
    train(RunSpec("dqn", ENV, 300, 0, SHORT, eval_every=300, eval_seeds=(50_000,), checkpoint_every=300), out)
    return out / "model.zip"


def _weights(model) -> list:
    return [p.detach().clone() for p in model.q_net.parameters()]


def test_the_learner_keeps_a_bounded_buffer_and_spends_its_budget(model_path) -> None:
    model = load_model(model_path)
    before = _weights(model)
    env = gym.make(ENV, config=SHORT)
    learner = OnlineLearner(model, env, decision_s=5, buffer_size=15, batch_size=4, learning_starts=4, max_updates=7)
    runs = evaluate(ENV, lambda _env: learner, [1, 2, 3], config=SHORT)
    assert len(runs) == 3
    assert learner.decisions == 3 * 12  # 60 s episodes, a decision every 5 s
    assert (
        learner.buffer.size() == 15 and learner.buffer.full
    )  # 33 transitions seen (the last of each episode has no next)
    assert learner.updates == 7  # the budget, then no more
    after = _weights(model)
    assert any((a != b).any() for a, b in zip(before, after, strict=True))
    frozen = load_model(model_path)  # the file is untouched
    assert all((a == b).all() for a, b in zip(before, _weights(frozen), strict=True))


def test_the_entry_shares_one_learner_across_episodes(model_path) -> None:
    entry = online_entry(str(model_path), batch_size=4, learning_starts=4)
    env = gym.make(ENV, config=SHORT)
    first = entry.make(env)
    assert entry.make(env) is first
    evaluate(ENV, entry.make, [1, 2], config=SHORT)
    assert first.decisions == 24 and first.updates > 0


def test_the_cli_runs_online_and_refuses_a_rule(model_path) -> None:
    from typer.testing import CliRunner

    from evcorridor.cli import app

    runner = CliRunner()
    ok = runner.invoke(app, ["evaluate", str(model_path), "--online", "--seeds", "2", "--output", "json"])
    assert ok.exit_code == 0, ok.output
    assert "(online)" in ok.output
    refused = runner.invoke(app, ["evaluate", "fixed-time", "--online"])
    assert refused.exit_code == 2 and "--online needs a model .zip" in refused.output
