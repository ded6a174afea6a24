"""Tuning: a 3-trial study with pruning runs, resumes from its SQLite file and writes hyperparameters."""

from __future__ import annotations

import shutil
import sys

import pytest

optuna = pytest.importorskip("optuna")

from evcorridor.learning.tune import TUNE_SEEDS, hyperparams_file, incumbent, tune, write_best  # noqa: E402

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ENV = "EVCorridor/Intersection-v2"
SHORT = {"horizon_s": 60.0}


def _study(tmp_path, trials: int):
    return tune(
        "dqn", ENV, trials=trials, storage=f"sqlite:///{tmp_path / 'study.db'}", timesteps=400, eval_every=200,
        config=SHORT, seeds=TUNE_SEEDS[:2],
    )  # fmt: skip


@pytest.mark.slow  # 40 s: five short training runs
def test_a_study_runs_prunes_resumes_and_writes(tmp_path) -> None:
    study = _study(tmp_path, 2)
    assert len(study.trials) == 2
    # every trial reported each held-out evaluation to the pruner (the median pruner judges on them)
    assert all(sorted(t.intermediate_values) == [200, 400] for t in study.trials)
    assert isinstance(study.pruner, optuna.pruners.MedianPruner)
    first = [t.params for t in study.trials]
    assert first[0] == pytest.approx(incumbent("dqn", ENV))  # the file's current values go first
    # ... and they are the file's values in the search space's terms: drawn back, they are what the file says
    from evcorridor.learning import hyperparams
    from evcorridor.learning.tune import search_space

    drawn = search_space(optuna.trial.FixedTrial(incumbent("dqn", ENV)))
    assert drawn == {k: hyperparams.load("dqn", ENV)[0][k] for k in drawn}
    resumed = _study(tmp_path, 3)  # the same storage: one more trial, the first two kept
    assert [t.number for t in resumed.trials] == [0, 1, 2]
    assert [t.params for t in resumed.trials[:2]] == first
    assert resumed.trials[2].params not in first  # the resumed sampler draws anew
    states = {t.state for t in resumed.trials}
    assert states <= {optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED}

    target = tmp_path / "dqn.toml"
    shutil.copy(hyperparams_file("dqn"), target)
    before = tomllib.loads(target.read_text())
    write_best(resumed, target)
    after = tomllib.loads(target.read_text())
    assert after["version"] == before["version"] + 1
    table = after[ENV]
    assert table["learning_rate"] == pytest.approx(resumed.best_trial.params["learning_rate"])
    assert table["policy_kwargs"]["net_arch"] == [resumed.best_trial.params["net_width"]] * 2
    assert table["decision_s"] == before[ENV]["decision_s"]  # the table's own keys stay
    assert after["default"] == before["default"]
    assert {k: v for k, v in after.items() if k not in (ENV, "version")} == {
        k: v for k, v in before.items() if k not in (ENV, "version")
    }
    assert f"seeds {TUNE_SEEDS[0]}-{TUNE_SEEDS[1]}" in target.read_text()
    write_best(resumed, target)  # writing again replaces the table, it does not add one
    assert target.read_text().count(f'["{ENV}"]') == 1


def test_unknown_algorithm_is_refused(tmp_path) -> None:
    with pytest.raises(ValueError, match="tuning covers dqn, hybrid"):
        tune("ppo", ENV, trials=1, storage=f"sqlite:///{tmp_path / 's.db'}")
