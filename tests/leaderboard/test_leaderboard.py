"""The leaderboard end to end on a quick track: tables and figures exist, hold every baseline, and
their numbers are the JSON's; a controller with failed episodes is listed, never averaged."""

from __future__ import annotations

import json
import re

import pytest

from evcorridor.leaderboard import board
from evcorridor.leaderboard.report import FIGURES
from evcorridor.leaderboard.run import plan_leaderboard, run_leaderboard


@pytest.fixture(scope="module")
def quick_intersection(tmp_path_factory):
    out = tmp_path_factory.mktemp("lb")
    plans = plan_leaderboard(["intersection"], quick=True)
    paths = run_leaderboard(plans, out_dir=out, quick=True, workers=2)["intersection"]
    return plans[0], paths


def test_every_baseline_is_in_the_table_and_the_figures_exist(quick_intersection) -> None:
    plan, paths = quick_intersection
    table = json.loads(paths["json"].read_text())
    names = {c["name"] for c in table["controllers"]}
    assert names == set(board.baselines_for("EVCorridor/Intersection-v2")) == set(plan.tasks)
    assert {"fixed-time", "actuated", "max-pressure", "preemption", "recommendations"} <= names
    assert table["suite"]["hash"] == plan.suite.hash and table["reference"] == "fixed-time"
    assert [c["rank"] for c in table["controllers"]] == list(range(1, len(names) + 1))
    ref = next(c for c in table["controllers"] if c["name"] == "fixed-time")
    assert ref["score"]["value"] == 0.0
    for kind in FIGURES:
        data = paths[kind].read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, kind


def test_markdown_numbers_are_the_json_numbers(quick_intersection) -> None:
    _, paths = quick_intersection
    table = json.loads(paths["json"].read_text())
    md = paths["md"].read_text()
    for c in table["controllers"]:
        s = c["score"]
        assert f"| {c['rank']} | `{c['name']}` | {s['value']:.3f} [{s['low']:.3f}, {s['high']:.3f}]" in md
        for scen, cell in c["scenarios"].items():
            row = next(
                line for line in md.split(f"## Scenario `{scen}`")[1].splitlines() if f"| `{c['name']}` |" in line
            )
            e = cell["ev_response_time_s"]
            assert f"{e['value']:.1f} [{e['low']:.1f}, {e['high']:.1f}]" in row
            assert re.search(rf"\| {cell['ev_completed']}/{cell['n']} \|", row)
    assert "## Definitions" in md and "ev_response_time_s" in md


def test_a_rerun_reuses_every_episode(quick_intersection) -> None:
    plan, paths = quick_intersection
    out = paths["json"].parent.parent
    reused = []
    run_leaderboard([plan], out_dir=out, quick=True, workers=2, on_record=lambda _record, again: reused.append(again))
    assert reused and all(reused)


def test_failed_episodes_mark_a_controller_incomplete(quick_intersection) -> None:
    plan, _ = quick_intersection
    ok = {"status": "ok", "error": None}
    ref = [
        {**ok, "scenario": t.scenario, "seed": t.seed, "metrics": _metrics(t.seed)} for t in plan.tasks["fixed-time"]
    ]
    broken = [dict(r) for r in ref]
    broken[1] = {**broken[1], "status": "failed", "error": "boom", "metrics": None}
    table = board.score_track(plan.suite, {"fixed-time": ref, "broken": broken}, "fixed-time")
    row = next(c for c in table["controllers"] if c["name"] == "broken")
    assert not row["complete"] and "rank" not in row and "score" not in row
    assert row["failures"] == [{"scenario": broken[1]["scenario"], "seed": broken[1]["seed"], "error": "boom"}]


def _metrics(seed: int) -> dict:
    keys = [*board.TABLE_METRICS, "ev_delay_s", *board.SAFETY_COUNTERS]
    return {**{k: float(seed % 7 + 10) for k in keys}, "ev_completed": True, "collisions": 0, "red_violations": 0}
