"""One episode as a unit of work: what to run (:class:`EpisodeTask`) and what it gave (a record).

A task names its controller by spec (a registered name, ``module:factory`` or a model path),
so any process can rebuild it; :func:`run_task` never raises: a controller that raises, gives
an invalid action or runs past the time limit yields a record with ``status`` "failed" and the
error, and the evaluation goes on. Records are plain JSON data; the same task gives the same
record (``wall_s`` aside) in any process.

>>> import json
>>> task = EpisodeTask("give-way", "EVCorridor/Roundabout-v3", json.dumps({"horizon_s": 60}), seed=0)
>>> record = run_task(task)
>>> record["status"], record["seed"], record["metrics"]["collisions"]
('ok', 0, 0)
>>> failed = run_task(EpisodeTask("evcorridor.no_such:factory", "EVCorridor/Roundabout-v3", "{}", seed=0))
>>> failed["status"], failed["metrics"]
('failed', None)
>>> print(failed["error"])
cannot load 'evcorridor.no_such:factory': ModuleNotFoundError: No module named 'evcorridor.no_such'
"""

from __future__ import annotations

import json
import math
import signal
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from typing import Any

import gymnasium as gym
import numpy as np

import evcorridor
from evcorridor.controllers import registry
from evcorridor.evaluation.decisions import DecisionCounts
from evcorridor.evaluation.runner import ControllerError, run_episode

# the keys of a record that vary between runs of the same task; everything else is reproducible
RUN_KEYS = ("wall_s",)


class EpisodeTimeout(BaseException):
    """The episode ran past its time limit (a BaseException, so a controller's own ``except Exception``
    and the runner's error wrapping cannot swallow it)."""


@dataclass(frozen=True)
class EpisodeTask:
    """One seeded episode of one controller on one scenario's env config."""

    controller: str  # registered name, module:factory, or model path
    env_id: str
    config_json: str  # the env config as canonical JSON (hashable; the action mode already set)
    seed: int
    suite: str = ""
    suite_hash: str = ""
    scenario: str = ""
    controller_digest: str = ""  # a model file's SHA-256: a retrained model at the same path is another controller

    @property
    def key(self) -> str:
        """Return the task's identity in a results log: controller (and its model's digest), suite hash,
        scenario and seed."""
        controller = f"{self.controller}#{self.controller_digest[:16]}" if self.controller_digest else self.controller
        return f"{controller}|{self.suite}@{self.suite_hash[:16]}|{self.scenario}|{self.seed}"

    @property
    def config(self) -> dict[str, Any]:
        """Return the env config."""
        return json.loads(self.config_json)


def _plain(value: Any) -> Any:
    """Return ``value`` with numpy scalars and arrays as Python numbers and lists; NaN and inf as None."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple | np.ndarray):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


@contextmanager
def time_limit(seconds: float | None) -> Iterator[None]:
    """Raise EpisodeTimeout in this block after ``seconds`` of wall time (a real-time timer signal, so
    only in the main thread; elsewhere, and with None, no limit: a process backend also kills its worker)."""
    if seconds is None or threading.current_thread() is not threading.main_thread():
        yield
        return

    def expire(signum: int, frame: Any) -> None:  # noqa: ARG001
        raise EpisodeTimeout(f"episode ran past its time limit of {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


class WorkerCache:
    """The envs and controller entries a worker has built, reused across its tasks."""

    def __init__(self) -> None:
        self.envs: dict[tuple[str, str], gym.Env] = {}
        self.entries: dict[str, registry.ControllerEntry] = {}

    def env(self, task: EpisodeTask) -> gym.Env:
        """Return the env of ``task``'s id and config, built once."""
        key = (task.env_id, task.config_json)
        if key not in self.envs:
            self.envs[key] = gym.make(task.env_id, config=task.config)
        return self.envs[key]

    def entry(self, spec: str) -> registry.ControllerEntry:
        """Return the registry entry of a controller spec, resolved once."""
        if spec not in self.entries:
            self.entries[spec] = registry.resolve(spec)
        return self.entries[spec]

    def warm_up(self) -> None:
        """Load the compiled traffic core (a few seconds in a fresh process) so no episode's time limit pays it."""
        env = gym.make("EVCorridor/Intersection-v2", config={"horizon_s": 10.0, "warmup_s": 0.0})
        env.reset(seed=0)
        env.step(env.action_space.sample())
        env.close()

    def close(self) -> None:
        """Close every env."""
        for env in self.envs.values():
            env.close()
        self.envs.clear()


def failed_record(task: EpisodeTask, error: str, wall_s: float = 0.0) -> dict[str, Any]:
    """Return the record of a failed episode of ``task`` with its error message."""
    return {
        **_task_fields(task),
        "status": "failed",
        "error": error,
        "metrics": None,
        "decisions": None,
        "wall_s": round(wall_s, 3),
    }


def _task_fields(task: EpisodeTask) -> dict[str, Any]:
    fields = asdict(task)
    fields["config"] = json.loads(fields.pop("config_json"))
    return {"key": task.key, **fields, "evcorridor_version": evcorridor.__version__}


def run_task(task: EpisodeTask, time_limit_s: float | None = None, cache: WorkerCache | None = None) -> dict[str, Any]:
    """Return the record of one episode of ``task``: ``status`` "ok" with ``metrics`` (the episode's
    ``info["metrics"]``), or "failed" with ``error`` (the controller raised, gave an invalid action,
    could not be built, or the episode ran past ``time_limit_s``). Never raises for a bad controller."""
    cache = cache or WorkerCache()
    start = time.perf_counter()
    try:
        with time_limit(time_limit_s):
            env = cache.env(task)
            controller = cache.entry(task.controller).make(env)
            decisions = DecisionCounts()
            metrics = run_episode(env, controller, task.seed, decisions.observe)
    except EpisodeTimeout as exc:
        return failed_record(task, str(exc), time.perf_counter() - start)
    except (ControllerError, registry.ControllerLookupError, registry.ControllerSupportError) as exc:
        return failed_record(task, str(exc), time.perf_counter() - start)
    except Exception as exc:  # noqa: BLE001 (a plug-in can fail in any way: record it, go on)
        return failed_record(task, f"{type(exc).__name__}: {exc}", time.perf_counter() - start)
    metrics.pop("seed", None)
    return {
        **_task_fields(task),
        "status": "ok",
        "error": None,
        "metrics": _plain(metrics),
        "decisions": decisions.as_dict(),
        "wall_s": round(time.perf_counter() - start, 3),
    }
