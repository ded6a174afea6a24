"""The recommendation report: its measured effects are the paired differences of independent runs."""

from __future__ import annotations

import json

import numpy as np
from typer.testing import CliRunner

from evcorridor.cli import app
from evcorridor.controllers.fixed_time import FixedTimeController
from evcorridor.evaluation.runner import evaluate
from evcorridor.recommend import RecommendationController
from evcorridor.recommend.report import EFFECT_METRICS, recommendation_report

ENV = "EVCorridor/Intersection-v2"
CONFIG = {"horizon_s": 150.0, "ev_entry_time_s": (10.0, 40.0)}


def test_the_reported_effect_is_the_paired_difference_of_the_two_controllers() -> None:
    seeds = [0, 1]
    report = recommendation_report(ENV, seeds, config=CONFIG)
    base = evaluate(ENV, FixedTimeController.for_env, seeds, config=CONFIG)
    follow = evaluate(ENV, RecommendationController.for_env, seeds, config=CONFIG)
    for key in EFFECT_METRICS:
        expected = np.mean([f[key] - b[key] for f, b in zip(follow, base, strict=True)])
        assert report["effects"][key]["paired_difference"] == expected, key
    assert report["rules"] and all(r["steps"] > 0 and r["example"] for r in report["rules"].values())


def test_the_cli_prints_json_and_names_a_bad_config_file(tmp_path) -> None:
    runner = CliRunner()
    out = runner.invoke(app, ["recommend", "--seeds", "1", "--json"])
    assert out.exit_code == 0, out.output
    data = json.loads(out.stdout)["operational"]
    assert set(data["effects"]) == set(EFFECT_METRICS) and data["effects"]["mean_delay_s"]["ci_low"] is None
    bad = tmp_path / "bad.toml"
    bad.write_text("min_green_s = 'long'\n")
    refused = runner.invoke(app, ["recommend", "--config", str(bad)])
    assert refused.exit_code == 2 and "min_green_s" in refused.output
