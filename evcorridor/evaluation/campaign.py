"""Evaluate a controller on a suite: plan its episodes, skip those already logged, run the rest.

The results are the same whatever the backend, the number of workers or how often the run
was interrupted and started again: every episode is a pure function of its task, each
finished one is logged before the next finishes, and the returned records are in plan order
(scenarios in suite order, seeds in suite order).

>>> from evcorridor.evaluation.suite import load_suite
>>> suite = load_suite("intersection").restricted(["light"], n_seeds=2)
>>> [t.seed for t in plan_tasks("fixed-time", suite)]
[10000, 10001]
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import evcorridor
from evcorridor.controllers import registry
from evcorridor.evaluation.backends import Backend, run_tasks
from evcorridor.evaluation.store import ResultsLog
from evcorridor.evaluation.suite import Suite
from evcorridor.evaluation.tasks import RUN_KEYS, EpisodeTask
from evcorridor.files import canonical_json, sha256_file

DEFAULT_TIME_LIMIT_S = 300.0  # per episode; the slowest baseline episode takes well under 2 s


def plan_tasks(controller: str, suite: Suite, entry: registry.ControllerEntry | None = None) -> list[EpisodeTask]:
    """Return the episodes of ``controller`` on ``suite``: every scenario (its config in the controller's
    action mode) on every seed. Raises ControllerLookupError / ControllerSupportError before any runs."""
    entry = entry or registry.resolve(controller)
    digest = sha256_file(controller) if controller.endswith(".zip") else ""
    tasks = []
    for name in suite.scenarios:
        config = registry.config_for(entry, suite.env_id, suite.config(name))
        config_json = canonical_json(config)
        tasks += [
            EpisodeTask(controller, suite.env_id, config_json, seed, suite.name, suite.hash, name, digest)
            for seed in suite.seeds
        ]
    return tasks


def run_plan(
    tasks: Sequence[EpisodeTask],
    *,
    log: str | Path | None = None,
    backend: Backend = "processes",
    workers: int | None = None,
    time_limit_s: float | None = DEFAULT_TIME_LIMIT_S,
    retry_failed: bool = False,
    on_record: Callable[[dict[str, Any], bool], None] | None = None,
    address: str | None = None,
    memory_limit_mb: int | None = None,
) -> list[dict[str, Any]]:
    """Return one record per task (in task order). With ``log`` (a JSONL path), episodes logged by this
    evcorridor version are reused (failed ones rerun with ``retry_failed``) and every new record is
    appended as it finishes. ``on_record(record, reused)`` sees each record as it is known."""
    store = ResultsLog(log) if log is not None else None
    logged = store.load() if store is not None else {}
    records: dict[str, dict[str, Any]] = {}
    todo = []
    for task in tasks:
        old = logged.get(task.key)
        usable = old is not None and old.get("evcorridor_version") == evcorridor.__version__
        if usable and (old["status"] == "ok" or not retry_failed):
            records[task.key] = old
            if on_record is not None:
                on_record(old, True)
        else:
            todo.append(task)

    def finished(record: dict[str, Any]) -> None:
        if store is not None:
            store.append(record)
        if on_record is not None:
            on_record(record, False)

    for record in run_tasks(
        todo,
        backend=backend,
        workers=workers,
        time_limit_s=time_limit_s,
        on_record=finished,
        address=address,
        memory_limit_mb=memory_limit_mb,
    ):
        records[record["key"]] = record
    return [records[t.key] for t in tasks]


def evaluate_suite(controller: str, suite: Suite, **options: Any) -> list[dict[str, Any]]:
    """Return one record per planned episode of ``controller`` on ``suite`` (plan order); ``options``
    are those of :func:`run_plan` (log, backend, workers, time limit, ...)."""
    return run_plan(plan_tasks(controller, suite), **options)


def stable(record: dict[str, Any]) -> dict[str, Any]:
    """Return ``record`` without the keys that vary between runs of the same episode (its wall time)."""
    return {k: v for k, v in record.items() if k not in RUN_KEYS}
