"""Submissions: a controller's per-episode results on the tracks, as a file anyone can verify.

:func:`make_submission` evaluates a controller on every track's suite and returns the file's
content; :func:`verify` checks a file against the published JSON Schema (:class:`Submission`,
``leaderboards/submission.schema.json``), against the shipped suites (version, content hash,
every planned episode present once) and against the numbers it gets by re-running a sample of
its episodes (all with ``full``). A model file is code (an SB3 zip holds pickles): verification
says so, checks its SHA-256 and runs it only in worker processes with a time and memory limit.

>>> import tempfile
>>> from evcorridor.evaluation.suite import load_suite
>>> quick = load_suite("roundabout").restricted(["light"], n_seeds=2)
>>> data = make_submission("give-way", "my-rule", ["A. Author"], tracks=[quick], backend="serial", time_limit_s=None)
>>> [(e["seed"], e["status"]) for e in data["tracks"][0]["episodes"]]
[(10000, 'ok'), (10001, 'ok')]
>>> with tempfile.TemporaryDirectory() as tmp:
...     path = write_submission(data, tmp)
...     print(load_submission(path).name)
...     try:
...         verify(path)  # a cut suite is not the shipped one: refused before any episode runs
...     except SubmissionError as exc:
...         print("is not the shipped suite's" in str(exc))
my-rule
True
"""

from __future__ import annotations

import json
import os
import platform
import random
from collections.abc import Mapping, Sequence
from datetime import date
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

import evcorridor
from evcorridor.controllers.registry import ControllerEntry
from evcorridor.evaluation.campaign import plan_tasks, run_plan, stable
from evcorridor.evaluation.suite import Suite, SuiteError, load_suite
from evcorridor.files import sha256_file, write_json_atomic

SCHEMA_VERSION = 1
DEFAULT_SAMPLE = 8  # episodes re-run per file by default (all with full=True)
MODEL_MEMORY_LIMIT_MB = 4096  # address space of a worker running a submitted model


class SubmissionError(ValueError):
    """A submission file is malformed, tampered or irreproducible; the message names what and where."""


Metric = float | int | bool | str | list[float | int] | None


class EpisodeResult(BaseModel):
    """One episode of the submitted controller."""

    model_config = ConfigDict(extra="forbid")

    scenario: str
    seed: int = Field(ge=0)
    status: Literal["ok", "failed"]
    error: str | None = None
    metrics: dict[str, Metric] | None = Field(description="info['metrics'] of the episode's last step; null if failed")
    decisions: dict[Literal["tp", "fp", "tn", "fn"], int] | None = Field(
        description="decision-quality confusion counts (evcorridor.evaluation.decisions); null if failed"
    )


class TrackResult(BaseModel):
    """The submitted controller on one track."""

    model_config = ConfigDict(extra="forbid")

    suite: str = Field(description="suite (track) name, e.g. 'corridor'")
    suite_version: str
    suite_hash: str = Field(pattern=r"^[0-9a-f]{64}$", description="the suite's content hash (SHA-256)")
    env_id: str
    configs: dict[str, dict[str, Any]] = Field(description="the env config of each scenario, action mode included")
    seeds: list[int] = Field(min_length=2)
    episodes: list[EpisodeResult] = Field(min_length=1)


class Machine(BaseModel):
    """Where the submission was evaluated (informative: results do not depend on it)."""

    model_config = ConfigDict(extra="forbid")

    python: str
    platform: str
    cpus: int = Field(ge=1)


class Submission(BaseModel):
    """A leaderboard submission file."""

    model_config = ConfigDict(extra="forbid")

    schema_version: Literal[1]
    name: str = Field(pattern=r"^[a-z0-9][a-z0-9_.-]*$", max_length=64, description="leaderboard row name")
    authors: list[str] = Field(min_length=1)
    paper: str | None = Field(None, pattern=r"^https?://\S+$")
    controller: str = Field(description="registered name, module:factory, or a model file beside this file")
    model_sha256: str | None = Field(None, pattern=r"^[0-9a-f]{64}$", description="SHA-256 of the model file")
    evcorridor_version: str
    created: str = Field(pattern=r"^\d{4}-\d{2}-\d{2}$")
    machine: Machine
    tracks: list[TrackResult] = Field(min_length=1)


def json_schema() -> dict[str, Any]:
    """Return the JSON Schema of a submission file (published as ``leaderboards/submission.schema.json``)."""
    schema = Submission.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["$id"] = "https://github.com/evcorridor/evcorridor/leaderboards/submission.schema.json"
    return schema


def _is_model(controller: str) -> bool:
    return controller.endswith(".zip")


def _episode(record: dict[str, Any]) -> dict[str, Any]:
    return {k: record[k] for k in ("scenario", "seed", "status", "error", "metrics", "decisions")}


def make_submission(
    controller: str,
    name: str,
    authors: Sequence[str],
    *,
    tracks: Sequence[str | Suite],
    paper: str | None = None,
    **run_options: Any,
) -> dict[str, Any]:
    """Return a submission of ``controller`` evaluated on every suite of ``tracks`` (names or suites; their
    public seeds); ``run_options`` are :func:`run_plan`'s (backend, workers, time limit, log)."""
    track_results = []
    for track in tracks:
        suite = track if isinstance(track, Suite) else load_suite(track)
        tasks = plan_tasks(controller, suite)
        records = run_plan(tasks, **run_options)
        track_results.append(
            {
                "suite": suite.name,
                "suite_version": suite.version,
                "suite_hash": suite.hash,
                "env_id": suite.env_id,
                "configs": {t.scenario: t.config for t in tasks[:: len(suite.seeds)]},
                "seeds": list(suite.seeds),
                "episodes": [_episode(r) for r in records],
            }
        )
    data = {
        "schema_version": SCHEMA_VERSION,
        "name": name,
        "authors": list(authors),
        "paper": paper,
        "controller": Path(controller).name if _is_model(controller) else controller,
        "model_sha256": sha256_file(controller) if _is_model(controller) else None,
        "evcorridor_version": evcorridor.__version__,
        "created": date.today().isoformat(),
        "machine": {"python": platform.python_version(), "platform": platform.platform(), "cpus": os.cpu_count() or 1},
        "tracks": track_results,
    }
    _validated(data, "the new submission")  # never write a file verify would refuse
    return data


def write_submission(data: dict[str, Any], out_dir: str | Path) -> Path:
    """Write ``data`` to ``<out_dir>/<name>.json`` atomically; return the path."""
    path = Path(out_dir) / f"{data['name']}.json"
    write_json_atomic(path, data)
    return path


def _validated(data: Any, where: str) -> Submission:
    try:
        return Submission.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        field = ".".join(str(p) for p in err["loc"]) or "(top level)"
        got = "" if err["type"] == "missing" else f", got {json.dumps(err.get('input'), default=str)[:80]}"
        more = f" (and {exc.error_count() - 1} more)" if exc.error_count() > 1 else ""
        raise SubmissionError(f"{where}: field {field!r}: {err['msg']}{got}{more}") from exc


def load_submission(path: str | Path) -> Submission:
    """Return the validated submission in ``path``; a SubmissionError names the first bad field."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise SubmissionError(f"{path}: cannot read: {exc.strerror or exc}") from exc
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise SubmissionError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno}, column {exc.colno})") from exc
    return _validated(data, str(path))


def controller_spec(sub: Submission, path: Path) -> str:
    """Return the controller spec to re-run ``sub`` with: a model file resolved beside the submission."""
    return str(path.parent / sub.controller) if _is_model(sub.controller) else sub.controller


def verify(
    path: str | Path,
    *,
    full: bool = False,
    sample: int = DEFAULT_SAMPLE,
    seed: int = 0,
    workers: int | None = None,
    time_limit_s: float = 300.0,
    suites: Mapping[str, Suite] | None = None,
) -> tuple[Submission, list[str]]:
    """Return the submission in ``path`` and notes on what was checked, or raise SubmissionError naming the
    first problem: schema, version, unknown suite or hash, episodes missing or repeated, a model whose
    SHA-256 differs, or a re-run episode (``sample`` of them chosen by ``seed``; all with ``full``) whose
    numbers differ from the file's. ``suites`` replaces the shipped suites by name (an organiser's own)."""
    path = Path(path)
    sub = load_submission(path)
    notes = []
    if sub.evcorridor_version != evcorridor.__version__:
        raise SubmissionError(
            f"{path}: made with evcorridor {sub.evcorridor_version}; this is {evcorridor.__version__}: "
            "results are only comparable within one version (re-run the submission with this one)"
        )
    spec = controller_spec(sub, path)
    if _is_model(sub.controller):
        model = Path(spec)
        if not model.is_file():
            raise SubmissionError(f"{path}: its model file {sub.controller!r} is not beside it")
        digest = sha256_file(model)
        if digest != sub.model_sha256:
            raise SubmissionError(
                f"{path}: model {sub.controller} has SHA-256 {digest}, the file says {sub.model_sha256}"
            )
        notes.append(
            f"{sub.controller} is a stable-baselines3 zip: it contains pickles, i.e. code, which runs only in "
            f"worker processes limited to {time_limit_s:g} s per episode and {MODEL_MEMORY_LIMIT_MB} MB"
        )
    tasks, claimed = [], []
    for i, track in enumerate(sub.tracks):
        where = f"{path}: tracks[{i}] ({track.suite})"
        try:
            suite = suites[track.suite] if suites is not None and track.suite in suites else load_suite(track.suite)
        except SuiteError as exc:
            raise SubmissionError(f"{where}: {exc}") from exc
        if track.suite_hash != suite.hash or track.suite_version != suite.version:
            raise SubmissionError(
                f"{where}: suite_hash {track.suite_hash[:16]}... (version {track.suite_version}) is not the shipped "
                f"suite's {suite.hash[:16]}... (version {suite.version})"
            )
        if track.seeds != list(suite.seeds):
            raise SubmissionError(f"{where}: seeds are not the suite's public seeds")
        # a model is never loaded here: its entry only says it drives any env in the config's action mode
        entry = (
            ControllerEntry(spec, "evcorridor.learning.train:model_entry", "submitted model")
            if _is_model(spec)
            else None
        )
        planned = plan_tasks(spec, suite.with_seeds(track.seeds), entry)
        by_key = {}
        for k, e in enumerate(track.episodes):
            key = (e.scenario, e.seed)
            if key in by_key:
                raise SubmissionError(f"{where}: episodes[{k}]: scenario {e.scenario!r} seed {e.seed} appears twice")
            if (e.status == "ok") != (e.metrics is not None):
                raise SubmissionError(f"{where}: episodes[{k}]: status {e.status!r} with metrics {e.metrics!r:.40}")
            by_key[key] = e
        wanted = {(t.scenario, t.seed) for t in planned}
        missing = sorted(wanted - set(by_key))
        extra = sorted(set(by_key) - wanted)
        if missing or extra:
            raise SubmissionError(
                f"{where}: episodes missing {missing[:5]} / not in the suite {extra[:5]}"
                f"{' (and more)' if len(missing) + len(extra) > 5 else ''}"
            )
        for t in planned:
            if json.loads(t.config_json) != track.configs.get(t.scenario):
                raise SubmissionError(f"{where}: configs[{t.scenario!r}] is not the suite's config for this controller")
        tasks += planned
        claimed += [by_key[(t.scenario, t.seed)] for t in planned]
    chosen = (
        list(range(len(tasks)))
        if full
        else sorted(random.Random(seed).sample(range(len(tasks)), min(sample, len(tasks))))
    )
    memory = MODEL_MEMORY_LIMIT_MB if _is_model(sub.controller) else None
    records = run_plan(
        [tasks[i] for i in chosen],
        backend="processes",
        workers=workers,
        time_limit_s=time_limit_s,
        memory_limit_mb=memory,
    )
    for i, record in zip(chosen, records, strict=True):
        mine, theirs = _episode(stable(record)), claimed[i].model_dump()
        if mine != theirs:
            t = tasks[i]
            diff = _first_difference(mine, theirs)
            raise SubmissionError(f"{path}: {t.suite} scenario {t.scenario!r} seed {t.seed}: re-run gives {diff}")
    notes.append(
        f"schema, suite hashes and episode coverage checked; {len(chosen)} of {len(tasks)} episodes re-run, identical"
    )
    return sub, notes


def _first_difference(mine: dict[str, Any], theirs: dict[str, Any]) -> str:
    for key in ("status", "error"):
        if mine[key] != theirs[key]:
            return f"{key} {mine[key]!r}, the file says {theirs[key]!r}"
    for key, value in (mine["metrics"] or {}).items():
        if (theirs["metrics"] or {}).get(key) != value:
            return f"{key} = {value!r}, the file says {(theirs['metrics'] or {}).get(key)!r}"
    extra = sorted(set(theirs["metrics"] or {}) - set(mine["metrics"] or {}))
    return f"no metrics {extra}, which the file has"


def submission_records(sub: Submission, suite: Suite, controller: str) -> list[dict[str, Any]] | None:
    """Return ``sub``'s episodes on ``suite`` as evaluation records (plan order), or None if it has none."""
    for t in sub.tracks:
        if t.suite == suite.name and t.suite_hash == suite.hash:
            order = {(s, seed): k for k, (s, seed) in enumerate((s, seed) for s in suite.scenarios for seed in t.seeds)}
            episodes = sorted(t.episodes, key=lambda e: order[(e.scenario, e.seed)])
            return [{**e.model_dump(), "controller": controller} for e in episodes]
    return None


if __name__ == "__main__":  # python -m evcorridor.leaderboard.submission > leaderboards/submission.schema.json
    print(json.dumps(json_schema(), indent=2))
