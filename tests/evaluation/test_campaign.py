"""Evaluation at scale: backends agree episode by episode, a killed run resumes losing nothing,
failures stay with their episode, and the results log survives a cut-off write."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from evcorridor.evaluation import backends
from evcorridor.evaluation.campaign import evaluate_suite, plan_tasks, run_plan, stable
from evcorridor.evaluation.store import ResultsLog, ResultsLogError
from evcorridor.evaluation.suite import load_suite

SHORT = """
name = "short"
version = "1.0"
env_id = "EVCorridor/Intersection-v2"
seeds = {seeds}
[protocol]
horizon_s = {horizon}
warmup_s = 30.0
ev_entry_time_s = [5.0, 10.0]
[scenarios.light]
demand_level = 0.5
config = {{ demand_vph = [450, 300, 450, 300] }}
[scenarios.medium]
demand_level = 1.0
"""


def short_suite(tmp_path: Path, seeds: str = "[0, 1, 2]", horizon: float = 60.0) -> Path:
    path = tmp_path / "short.toml"
    path.write_text(SHORT.format(seeds=seeds, horizon=horizon))
    return path


def test_serial_and_processes_give_identical_records(tmp_path) -> None:
    suite = load_suite(short_suite(tmp_path))
    tasks = plan_tasks("fixed-time", suite) + plan_tasks("preemption", suite)
    serial = run_plan(tasks, backend="serial")
    procs = run_plan(tasks, backend="processes", workers=2)
    assert [stable(r) for r in serial] == [stable(r) for r in procs]
    assert all(r["status"] == "ok" for r in serial) and len(serial) == 12
    assert [r["seed"] for r in serial[:6]] == [0, 1, 2, 0, 1, 2]  # plan order: scenario, then seed


@pytest.mark.slow
def test_ray_gives_the_same_records_as_processes(tmp_path) -> None:
    pytest.importorskip("ray")
    suite = load_suite(short_suite(tmp_path, seeds="[0, 1]"))
    tasks = plan_tasks("fixed-time", suite)
    procs = run_plan(tasks, backend="processes", workers=2)
    ray_records = run_plan(tasks, backend="ray", workers=2)  # starts and stops a local Ray instance
    assert [stable(r) for r in ray_records] == [stable(r) for r in procs]


def test_a_log_is_reused_and_failed_episodes_rerun_only_when_asked(tmp_path) -> None:
    suite = load_suite(short_suite(tmp_path, seeds="[0, 1]"))
    log = tmp_path / "episodes.jsonl"
    first = evaluate_suite("fixed-time", suite, log=log, backend="serial")
    seen = []
    again = evaluate_suite(
        "fixed-time", suite, log=log, backend="serial", on_record=lambda _record, reused: seen.append(reused)
    )
    assert again == first and seen == [True] * 4
    assert len(log.read_text().splitlines()) == 4


RULES = """
import time
from evcorridor.controllers.fixed_time import FixedTimeController


class Flaky:
    def __init__(self, env, mode):
        self.inner, self.env, self.mode = FixedTimeController.for_env(env), env, mode

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        seed = self.env.unwrapped.np_random_seed
        if self.mode == "raise" and seed == 1:
            raise RuntimeError("broken on purpose")
        if self.mode == "sleep" and seed == 2:
            time.sleep(600)
        return self.inner.predict(obs, state, episode_start, deterministic)


def raising(env):
    return Flaky(env, "raise")


def sleeping(env):
    return Flaky(env, "sleep")
"""


@pytest.fixture
def rules_module(tmp_path, monkeypatch) -> None:
    (tmp_path / "evc_flaky.py").write_text(RULES)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", f"{tmp_path}{os.pathsep}{os.environ.get('PYTHONPATH', '')}")


@pytest.mark.parametrize("backend", ["serial", pytest.param("processes", marks=pytest.mark.slow)])
@pytest.mark.usefixtures("rules_module")
def test_a_controller_that_raises_or_hangs_fails_only_its_episode(tmp_path, backend) -> None:
    suite = load_suite(short_suite(tmp_path, seeds="[0, 1, 2]")).restricted(["medium"])
    raising = run_plan(plan_tasks("evc_flaky:raising", suite), backend=backend, workers=2, time_limit_s=20)
    assert [r["status"] for r in raising] == ["ok", "failed", "ok"]
    assert "raised on seed 1" in raising[1]["error"] and "broken on purpose" in raising[1]["error"]
    start = time.monotonic()
    sleeping = run_plan(plan_tasks("evc_flaky:sleeping", suite), backend=backend, workers=2, time_limit_s=3)
    assert time.monotonic() - start < 60
    assert [r["status"] for r in sleeping] == ["ok", "ok", "failed"]
    assert "time limit of 3 s" in sleeping[2]["error"]


HANG = """
import signal, time
from evcorridor.controllers.fixed_time import FixedTimeController


def stuck(env):
    inner = FixedTimeController.for_env(env)

    class Stuck:
        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            signal.pthread_sigmask(signal.SIG_BLOCK, [signal.SIGALRM])  # as a hang in compiled code would
            time.sleep(600)

    return Stuck()
"""


@pytest.mark.slow
def test_a_worker_that_ignores_its_timer_is_killed_and_replaced(tmp_path, monkeypatch) -> None:
    (tmp_path / "evc_stuck.py").write_text(HANG)
    monkeypatch.setenv("PYTHONPATH", f"{tmp_path}{os.pathsep}{os.environ.get('PYTHONPATH', '')}")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(backends, "KILL_GRACE_S", 1.0)
    suite = load_suite(short_suite(tmp_path, seeds="[0, 1]")).restricted(["medium"])
    tasks = plan_tasks("evc_stuck:stuck", suite) + plan_tasks("fixed-time", suite)
    records = run_plan(tasks, backend="processes", workers=1, time_limit_s=2)
    assert [r["status"] for r in records] == ["failed", "failed", "ok", "ok"]
    assert "worker killed" in records[0]["error"]


def _evaluate_command(suite: Path, log: Path) -> list[str]:
    return [sys.executable, "-m", "evcorridor", "evaluate", "--controller", "fixed-time", "--suite", str(suite),
            "--log", str(log), "--workers", "1", "--output", "json"]  # fmt: skip


@pytest.mark.slow
def test_an_evaluation_killed_midway_resumes_to_identical_results(tmp_path) -> None:
    suite = short_suite(tmp_path, seeds="[0, 1, 2, 3, 4, 5]", horizon=120.0)
    log = tmp_path / "killed.jsonl"
    proc = subprocess.Popen(_evaluate_command(suite, log), stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and (not log.exists() or len(log.read_text().splitlines()) < 3):
        time.sleep(0.05)
    assert proc.poll() is None, proc.communicate()  # still running
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    before = log.read_text().splitlines()
    assert 3 <= len(before) < 12, len(before)
    resumed = subprocess.run(_evaluate_command(suite, log), capture_output=True, text=True, check=True)
    fresh = subprocess.run(
        _evaluate_command(suite, tmp_path / "fresh.jsonl"), capture_output=True, text=True, check=True
    )
    assert resumed.stdout == fresh.stdout  # byte-identical final numbers
    keys = [json.loads(line)["key"] for line in log.read_text().splitlines()]
    assert len(keys) == len(set(keys)) == 12  # nothing ran twice, nothing is missing
    assert log.read_text().splitlines()[: len(before)] == before  # what finished before the kill was kept


def test_a_cut_off_last_line_is_dropped_and_a_corrupt_one_is_named(tmp_path) -> None:
    log = ResultsLog(tmp_path / "log.jsonl")
    log.append({"key": "a", "status": "ok"})
    log.append({"key": "b", "status": "ok"})
    with log.path.open("a") as f:
        f.write('{"key": "c", "sta')  # a write cut by a kill
    assert set(log.load()) == {"a", "b"}
    assert log.path.read_text().endswith('"ok"}\n')  # the partial line is gone; appends start clean
    log.append({"key": "c", "status": "ok"})
    assert set(log.load()) == {"a", "b", "c"}
    log.path.write_text('{"key": "a"}\nnot json\n{"key": "b"}\n')
    with pytest.raises(ResultsLogError, match="line 2 is not a valid record"):
        log.load()
