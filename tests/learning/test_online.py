"""Online learning: a bounded buffer, an update budget, learning carried across episodes, off the frozen model."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from evcorridor.evaluation.runner import evaluate  # noqa: E402
from evcorridor.learning.online import SHIFTS, OnlineLearner, adaptation_table, demand_shift, online_entry  # noqa: E402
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
    learner = OnlineLearner(
        model, env, decision_s=5, buffer_size=15, batch_size=4, learning_starts=4, update_every=1, max_updates=7
    )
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


SHIPPED = Path(__file__).resolve().parents[2] / "leaderboards" / "models" / "dqn-intersection" / "best_model.zip"


@pytest.mark.slow  # 30 s: 2 x 140 episodes
def test_the_online_model_adapts_to_a_demand_shift_the_frozen_one_does_not() -> None:
    # seeds apart from the documented table's (70000 and up), so the test is not the table re-run; 60
    # episodes in the compared window, as the returns vary too much for a 25-episode window to resolve
    # the documented gain (+36.5 of return in the second half)
    res = demand_shift(SHIPPED, SHIFTS["heavy-left"], before=20, after=120, first_seed=71_000)
    assert len(res.seeds) == 140 and res.updates > 0
    assert np.mean(res.frozen["mean_delay_s"][20:]) > 1.5 * np.mean(res.frozen["mean_delay_s"][:20])  # it shifted
    gain = res.difference("return", "after, 2nd half")
    delay = res.difference("mean_delay_s", "after, 2nd half")
    assert gain.low > 0.0 and delay.high < 0.0, (gain, delay)
    ambulance = res.difference("ev_response_time_s", "after, 2nd half")
    assert ambulance.value < 2.0  # the others' delay was not bought with the ambulance's
    table = adaptation_table({"heavy-left": res})
    assert table.count("| heavy-left |") == 3
