"""The main job: every available controller on every track, scored and written to ``leaderboards/``.

All episodes of all tracks go to one backend run, so the workers stay busy; every finished
episode is appended to ``<out>/.runs/episodes.jsonl`` and reused by the next run of the same
evcorridor version (its key holds the suite's content hash), so an interrupted run resumes
and an unchanged one costs nothing. ``quick`` runs the medium and high scenarios on the
first 5 seeds and writes under ``<out>/quick/``, never over the full tables. Submissions in
``<out>/submissions/`` join the full tables once verified; a rejected file leaves every other
entry as it is.

>>> plans = plan_leaderboard(["intersection"], quick=True, controllers=["preemption"])
>>> [(p.suite.name, p.reference, list(p.tasks), len(p.tasks["preemption"])) for p in plans]
[('intersection', 'fixed-time', ['fixed-time', 'preemption'], 10)]
>>> sorted({(t.scenario, t.seed) for t in plans[0].tasks["preemption"]})[:2]  # quick: 5 seeds of medium and high
[('high', 10000), ('high', 10001)]
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from evcorridor.controllers import registry
from evcorridor.evaluation.backends import Backend
from evcorridor.evaluation.campaign import DEFAULT_TIME_LIMIT_S, plan_tasks, run_plan
from evcorridor.evaluation.suite import Suite, load_suite, suite_names
from evcorridor.evaluation.tasks import EpisodeTask
from evcorridor.leaderboard.board import baselines_for, reference_for, score_track
from evcorridor.leaderboard.report import write_track
from evcorridor.leaderboard.submission import Submission, SubmissionError, submission_records, verify

MODELS_DIR = "models"  # under the output folder: the shipped learned controllers, one folder per model
QUICK_SCENARIOS = ("medium", "high")
QUICK_SEEDS = 5
RUNS_DIR = ".runs"  # under the output folder: the episode log (not part of the published tables)


@dataclass(frozen=True)
class TrackPlan:
    """One track's suite, reference and controllers, and the tasks of each controller."""

    suite: Suite
    reference: str
    tasks: dict[str, list[EpisodeTask]]
    descriptions: dict[str, str] = field(default_factory=dict)  # rows the registry does not describe


def shipped_models(models_dir: str | Path, env_id: str) -> dict[str, Path]:
    """Return the shipped models for ``env_id`` in ``models_dir`` (``*/best_model.zip`` with a model card
    naming the env) by leaderboard name, the card's algorithm (``dqn``, ``hybrid``, ...); {} when the
    ``rl`` extra (stable-baselines3) is missing, as they cannot run without it."""
    import importlib.util
    import json

    if importlib.util.find_spec("stable_baselines3") is None:
        return {}
    found = {}
    for card_path in sorted(Path(models_dir).glob("*/model_card.json")):
        card = json.loads(card_path.read_text())
        model = card_path.parent / "best_model.zip"
        if card.get("env_id") == env_id and model.is_file():
            found[str(card["algo"])] = model
    return found


def plan_leaderboard(
    tracks: Sequence[str] | None = None,
    *,
    quick: bool = False,
    controllers: Sequence[str] | None = None,
    models_dir: str | Path | None = None,
) -> list[TrackPlan]:
    """Return the plan of every track (default: every shipped suite): its reference, every controller
    that drives its env and the shipped models for it in ``models_dir`` (or those of ``controllers``;
    the reference always runs)."""
    plans = []
    for name in tracks or suite_names():
        suite = load_suite(name)
        if quick:
            suite = suite.restricted([s for s in QUICK_SCENARIOS if s in suite.scenarios], n_seeds=QUICK_SEEDS)
        reference = reference_for(suite.env_id)
        names = baselines_for(suite.env_id)
        if controllers is not None:
            names = [n for n in names if n in controllers or n == reference]
        if reference not in names:
            names.insert(0, reference)
        tasks = {n: plan_tasks(n, suite, registry.resolve(n)) for n in names}
        descriptions = {}
        models = shipped_models(models_dir, suite.env_id) if models_dir is not None else {}
        for name, path in models.items():
            if controllers is None or name in controllers:
                entry = registry.resolve(str(path))
                tasks[name] = plan_tasks(str(path), suite, entry)
                descriptions[name] = f"shipped {name} model ({path.parent.name}/{path.name}; its MODEL_CARD.md)"
        plans.append(TrackPlan(suite, reference, tasks, descriptions))
    return plans


def run_leaderboard(
    plans: Sequence[TrackPlan],
    *,
    out_dir: str | Path = "leaderboards",
    quick: bool = False,
    backend: Backend = "processes",
    workers: int | None = None,
    time_limit_s: float | None = DEFAULT_TIME_LIMIT_S,
    on_record: Callable[[dict[str, Any], bool], None] | None = None,
    address: str | None = None,
    submissions: Sequence[Submission] = (),
) -> dict[str, dict[str, Path]]:
    """Run every planned episode not yet logged, score each track with the baselines and the (verified)
    ``submissions`` that cover it, and write its JSON, Markdown and figures; return the paths by track."""
    out = Path(out_dir)
    tasks = [t for p in plans for ts in p.tasks.values() for t in ts]
    records = run_plan(
        tasks,
        log=out / RUNS_DIR / "episodes.jsonl",
        backend=backend,
        workers=workers,
        time_limit_s=time_limit_s,
        on_record=on_record,
        address=address,
    )
    by_key = {r["key"]: r for r in records}
    written = {}
    for plan in plans:
        results = {name: [by_key[t.key] for t in ts] for name, ts in plan.tasks.items()}
        descriptions = dict(plan.descriptions)
        for sub in submissions:
            records = None if quick else submission_records(sub, plan.suite, sub.name)
            if records is not None:
                results[sub.name] = records
                paper = f" ({sub.paper})" if sub.paper else ""
                descriptions[sub.name] = f"submission by {', '.join(sub.authors)}{paper}, verified"
        table = score_track(plan.suite, results, plan.reference, descriptions)
        written[plan.suite.name] = write_track(table, out / "quick" if quick else out)
    return written


def verified_submissions(
    folder: str | Path, *, workers: int | None = None, taken: Sequence[str] = (), suites: dict[str, Suite] | None = None
) -> tuple[list[Submission], dict[str, str]]:
    """Return the submissions in ``folder/*.json`` that pass :func:`verify` (a sample of episodes re-run)
    and the error of each rejected file by name; a name in ``taken`` (a baseline's) is rejected too."""
    accepted, rejected = [], {}
    for path in sorted(Path(folder).glob("*.json")):
        try:
            sub, _notes = verify(path, workers=workers, suites=suites)
            if sub.name in taken or sub.name in {s.name for s in accepted}:
                raise SubmissionError(f"{path}: name {sub.name!r} is already on the leaderboard")
        except SubmissionError as exc:
            rejected[path.name] = str(exc)
            continue
        accepted.append(sub)
    return accepted, rejected
