"""Where episodes run: in this process, in local worker processes, or on a Ray cluster.

Every backend takes the same tasks and returns the same records (``wall_s`` aside): each
episode depends only on its task (controller spec, env config, seed), never on which worker
ran it or in which order. Each record reaches ``on_record`` as soon as its episode finishes,
so the caller can log it before the next one ends. An episode past its time limit is
recorded as failed: in a worker process it is stopped by a timer, and a worker that does not
come back within a grace period (a hang in compiled code) is killed and replaced.

>>> import json
>>> config = json.dumps({"horizon_s": 60})
>>> tasks = [EpisodeTask("give-way", "EVCorridor/Roundabout-v3", config, seed) for seed in (0, 1)]
>>> finished = []
>>> records = run_tasks(tasks, backend="serial", on_record=lambda r: finished.append(r["seed"]))
>>> [r["status"] for r in records], finished
(['ok', 'ok'], [0, 1])
>>> BACKENDS
('serial', 'processes', 'ray')
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import Any, Literal

from evcorridor.evaluation.tasks import EpisodeTask, WorkerCache, failed_record, run_task

Backend = Literal["serial", "processes", "ray"]
BACKENDS: tuple[str, ...] = ("serial", "processes", "ray")
OnRecord = Callable[[dict[str, Any]], None]
KILL_GRACE_S = 10.0  # a worker this long past the limit is killed: its own timer did not stop the episode


def default_workers() -> int:
    """Return the number of CPU cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover (not Linux)
        return os.cpu_count() or 1


def run_tasks(
    tasks: Sequence[EpisodeTask],
    *,
    backend: Backend = "processes",
    workers: int | None = None,
    time_limit_s: float | None = None,
    on_record: OnRecord | None = None,
    address: str | None = None,
    memory_limit_mb: int | None = None,
) -> list[dict[str, Any]]:
    """Return one record per task, in the order of ``tasks``, run on ``backend`` with ``workers``
    workers (default: every core); ``address`` is an existing Ray cluster's (default: a local one).
    ``memory_limit_mb`` caps each worker process's address space (processes backend only: a
    controller that is untrusted code runs nowhere else)."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; one of {', '.join(BACKENDS)}")
    workers = workers or default_workers()
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    done: dict[int, dict[str, Any]] = {}

    def finished(index: int, record: dict[str, Any]) -> None:
        done[index] = record
        if on_record is not None:
            on_record(record)

    if not tasks:
        return []
    if memory_limit_mb is not None and backend != "processes":
        raise ValueError("memory_limit_mb needs the processes backend")
    if backend == "serial" or (
        backend == "processes" and workers == 1 and time_limit_s is None and memory_limit_mb is None
    ):
        cache = WorkerCache()
        if time_limit_s is not None:
            cache.warm_up()
        try:
            for i, task in enumerate(tasks):
                finished(i, run_task(task, time_limit_s, cache))
        finally:
            cache.close()
    elif backend == "processes":
        _run_processes(tasks, min(workers, len(tasks)), time_limit_s, finished, memory_limit_mb)
    else:
        _run_ray(tasks, workers, time_limit_s, finished, address)
    return [done[i] for i in range(len(tasks))]


# ---------------------------------------------------------------- local processes
# Workers are fresh interpreters running evcorridor.evaluation.worker, not multiprocessing
# children: spawn would re-run the caller's main module (a script without a __main__ guard
# would start workers recursively) and fork would copy torch's and numba's threads mid-state.
# They talk over a pair of pipes of their own, so a controller printing to stdout is harmless.
@dataclass
class _Worker:
    process: subprocess.Popen
    conn: Connection
    ready: bool = False
    index: int | None = None  # the task it runs
    started: float = 0.0


def _start_worker(memory_limit_mb: int | None = None) -> _Worker:
    to_child_r, to_child_w = os.pipe()
    from_child_r, from_child_w = os.pipe()

    def limit_memory() -> None:  # runs in the child before it executes Python
        import resource

        cap = memory_limit_mb * 1024 * 1024
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))

    process = subprocess.Popen(
        [sys.executable, "-m", "evcorridor.evaluation.worker", str(to_child_r), str(from_child_w)],
        pass_fds=(to_child_r, from_child_w),
        stdin=subprocess.DEVNULL,
        preexec_fn=limit_memory if memory_limit_mb is not None else None,  # noqa: PLW1509
    )
    os.close(to_child_r)
    os.close(from_child_w)
    return _Worker(process, _Duplex(from_child_r, to_child_w))


class _Duplex(Connection):
    """A Connection reading one pipe and writing another (the parent's side of a worker)."""

    def __init__(self, read_fd: int, write_fd: int) -> None:
        super().__init__(read_fd, readable=True, writable=False)
        self._out = Connection(write_fd, readable=False, writable=True)

    def send(self, obj: Any) -> None:
        self._out.send(obj)

    def close(self) -> None:
        self._out.close()
        super().close()


def _stop(worker: _Worker) -> None:
    worker.process.kill()
    worker.process.wait(5.0)
    worker.conn.close()


def _run_processes(
    tasks: Sequence[EpisodeTask],
    n_workers: int,
    time_limit_s: float | None,
    finished: Callable[[int, dict[str, Any]], None],
    memory_limit_mb: int | None = None,
) -> None:
    queue = deque(range(len(tasks)))
    workers = [_start_worker(memory_limit_mb) for _ in range(n_workers)]
    remaining = len(tasks)
    try:
        while remaining:
            for w in workers:
                if w.ready and w.index is None and queue:
                    w.index = queue.popleft()
                    w.started = time.monotonic()
                    w.conn.send((tasks[w.index], time_limit_s))
            timeout = 1.0
            if time_limit_s is not None:
                busy = [w.started + time_limit_s + KILL_GRACE_S for w in workers if w.index is not None]
                timeout = max(0.05, min([*busy, time.monotonic() + 1.0]) - time.monotonic())
            ready = set(wait([w.conn for w in workers], timeout=timeout))
            for k, w in enumerate(workers):
                if w.conn in ready:
                    try:
                        message = w.conn.recv()
                    except (EOFError, ConnectionResetError):
                        message = None
                    if message == "ready":
                        w.ready = True
                        continue
                    if message is None:  # the worker died (a crash in compiled code, killed, out of memory)
                        code = w.process.wait(5.0)
                        if w.index is not None:
                            finished(w.index, failed_record(tasks[w.index], f"worker process died (exit code {code})"))
                            remaining -= 1
                        _stop(w)
                        workers[k] = _start_worker(memory_limit_mb)
                        continue
                    finished(w.index, message)
                    remaining -= 1
                    w.index = None
                elif (
                    w.index is not None
                    and time_limit_s is not None
                    and time.monotonic() > w.started + time_limit_s + KILL_GRACE_S
                ):
                    elapsed = time.monotonic() - w.started
                    error = (
                        f"episode ran past its time limit of {time_limit_s:g} s (worker killed after {elapsed:.0f} s)"
                    )
                    finished(w.index, failed_record(tasks[w.index], error, elapsed))
                    remaining -= 1
                    _stop(w)
                    workers[k] = _start_worker(memory_limit_mb)
    finally:
        for w in workers:
            try:
                w.conn.send(None)
            except (BrokenPipeError, OSError):
                pass
        for w in workers:
            try:
                w.process.wait(5.0)
                w.conn.close()
            except subprocess.TimeoutExpired:
                _stop(w)


# ---------------------------------------------------------------- Ray
_RAY_CACHE: WorkerCache | None = None


def _ray_run_task(task: EpisodeTask, time_limit_s: float | None) -> dict[str, Any]:
    """Run ``task`` in a Ray worker, reusing that worker's envs across its tasks."""
    global _RAY_CACHE
    if _RAY_CACHE is None:
        _RAY_CACHE = WorkerCache()
        _RAY_CACHE.warm_up()
    return run_task(task, time_limit_s, _RAY_CACHE)


def _run_ray(
    tasks: Sequence[EpisodeTask],
    n_workers: int,
    time_limit_s: float | None,
    finished: Callable[[int, dict[str, Any]], None],
    address: str | None,
) -> None:
    try:
        import ray
    except ImportError as exc:
        raise RuntimeError(f"the ray backend needs Ray: pip install 'evcorridor[ray]' ({exc})") from exc
    started_here = not ray.is_initialized()
    if started_here:
        if address is None:
            ray.init(num_cpus=n_workers, include_dashboard=False, log_to_driver=False, configure_logging=False)
        else:
            ray.init(address=address, log_to_driver=False, configure_logging=False)
    remote = ray.remote(num_cpus=1, max_retries=0)(_ray_run_task)
    queue = deque(range(len(tasks)))
    running: dict[Any, tuple[int, float]] = {}
    try:
        while queue or running:
            while queue and len(running) < n_workers:
                i = queue.popleft()
                running[remote.remote(tasks[i], time_limit_s)] = (i, time.monotonic())
            ready, _ = ray.wait(list(running), num_returns=1, timeout=1.0)
            for ref in ready:
                i, _started = running.pop(ref)
                try:
                    finished(i, ray.get(ref))
                except Exception as exc:  # noqa: BLE001 (a worker lost or killed by Ray)
                    finished(i, failed_record(tasks[i], f"Ray task failed: {type(exc).__name__}: {exc}"))
            if time_limit_s is not None:
                now = time.monotonic()
                for ref, (i, started) in list(running.items()):
                    if now > started + time_limit_s + KILL_GRACE_S:
                        ray.cancel(ref, force=True)
                        del running[ref]
                        error = f"episode ran past its time limit of {time_limit_s:g} s (Ray task cancelled)"
                        finished(i, failed_record(tasks[i], error, now - started))
    finally:
        if started_here:
            ray.shutdown()
