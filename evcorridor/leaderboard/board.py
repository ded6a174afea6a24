"""Score controllers on a track: per-scenario metrics with intervals, paired differences to the
reference, and the normalized score aggregated across scenarios; ranked, as JSON data.

:func:`score_track` turns each controller's episode records into the track's table (the
content of ``leaderboards/<track>.json``); :mod:`evcorridor.leaderboard.report` writes it as
Markdown and figures. A controller with a failed episode is listed as incomplete, with its
failures, and is neither averaged nor ranked.

Two controllers' records on a one-scenario, two-seed cut of a track (made up here; normally
the ``run_task`` records of their episodes):

>>> from evcorridor.evaluation.suite import load_suite
>>> suite = load_suite("intersection").restricted(["light"], n_seeds=2)
>>> def record(seed, ev_delay_s):
...     metrics = {"ev_response_time_s": 40.0 + ev_delay_s, "ev_delay_s": ev_delay_s, "mean_delay_s": 20.0,
...                "mean_queue_veh": 3.0, "throughput_vph": 900.0, "ev_completed": True, "collisions": 0,
...                "red_violations": 0}
...     return {"status": "ok", "scenario": "light", "seed": seed, "metrics": metrics, "decisions": None}
>>> results = {"fixed-time": [record(10000, 21.0), record(10001, 22.0)],
...            "preemption": [record(10000, 6.0), record(10001, 7.0)]}
>>> table = score_track(suite, results, reference="fixed-time")
>>> [(row["name"], row["rank"], round(row["score"]["value"], 2)) for row in table["controllers"]]
[('preemption', 1, 0.7), ('fixed-time', 2, 0.0)]
>>> table["controllers"][0]["scenarios"]["light"]["ev_delay_s_vs_reference"]["value"]  # paired by seed [s]
-15.0
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

import evcorridor
from evcorridor.controllers import registry
from evcorridor.evaluation.decisions import DECISION_DISTANCE_M, decision_quality
from evcorridor.evaluation.statistics import METRIC_DEFINITIONS
from evcorridor.evaluation.suite import Suite
from evcorridor.leaderboard import stats

# the metrics of the tables, in column order: key -> (header, lower is better)
TABLE_METRICS: dict[str, tuple[str, bool]] = {
    "ev_response_time_s": ("ambulance response time [s]", True),
    "ev_delay_s": ("ambulance delay [s]", True),
    "mean_delay_s": ("delay to others [s/veh]", True),
    "mean_queue_veh": ("queue [veh]", True),
    "throughput_vph": ("throughput [veh/h]", False),
}
SAFETY_COUNTERS = ("collisions", "red_violations")
REFERENCE = "fixed-time"
SCORE_DEFINITION = (
    "per scenario: 1 - ambulance delay / the reference's - max(0, delay to others / the reference's - 1), "
    "from means over seeds (0 = the reference, 1 = the ambulance at free flow with no delay added to "
    "others); aggregated as the interquartile mean over scenarios, 95% stratified bootstrap interval"
)
DEFINITIONS: dict[str, str] = {
    **{k: METRIC_DEFINITIONS[k] for k in TABLE_METRICS},
    "ev_completed": "ambulance reached its destination before the horizon (episodes)",
    "collisions": METRIC_DEFINITIONS["collisions"],
    "red_violations": "ordinary vehicles crossing a stop line on red (0 by construction)",
    "score": SCORE_DEFINITION,
    "vs_reference": "mean over seeds of (controller - reference) on the same seeds, 95% paired bootstrap interval",
    "decisions": "ambulance priority as classification, pooled over every decision (env step) with the ambulance on "
    f"an approach of a signalized junction: positive within {DECISION_DISTANCE_M:g} m of its stop line, predicted "
    "positive when the signal shows green for its movement; accuracy, precision, recall and F1 of those counts",
    "p_better_ev": "probability that an episode's ambulance response time beats a reference episode's "
    "(Mann-Whitney U / pairs; ties half), 95% bootstrap interval",
}


def reference_for(env_id: str) -> str:
    """Return the reference controller of a track: fixed-time where it drives the env, else the env's baseline."""
    return REFERENCE if registry.get(REFERENCE).supports(env_id, None) else registry.baseline_name(env_id)


def baselines_for(env_id: str) -> list[str]:
    """Return the names of every available controller (built-in and plug-in) that can drive ``env_id``."""
    found, _errors = registry.entries()
    names = []
    for entry in found:
        try:
            registry.config_for(entry, env_id)
        except registry.ControllerSupportError:
            continue
        names.append(entry.name)
    return names


def _values(records: Sequence[dict[str, Any]], scenario: str, key: str) -> np.ndarray:
    return np.array([float(r["metrics"][key]) for r in records if r["scenario"] == scenario])


def _seeds(records: Sequence[dict[str, Any]], scenario: str) -> list[int]:
    return [int(r["seed"]) for r in records if r["scenario"] == scenario]


def score_track(
    suite: Suite,
    results: Mapping[str, Sequence[dict[str, Any]]],
    reference: str,
    descriptions: Mapping[str, str] | None = None,
) -> dict[str, Any]:
    """Return the track's table as JSON data from each controller's records (``results[name]``, plan
    order); ``reference`` must be among them and complete. ``descriptions`` name what a row is where
    the registry does not (a submission)."""
    ref_records = results[reference]
    if any(r["status"] != "ok" for r in ref_records):
        raise ValueError(f"the reference {reference!r} has failed episodes: the track cannot be scored")
    scenarios = list(suite.scenarios)
    rows = []
    for name, records in results.items():
        failed = [r for r in records if r["status"] != "ok"]
        row: dict[str, Any] = {
            "name": name,
            "description": (descriptions or {}).get(name) or _description(name),
            "episodes": len(records),
            "failed_episodes": len(failed),
            "complete": not failed,
            "failures": [{"scenario": r["scenario"], "seed": r["seed"], "error": r["error"]} for r in failed[:20]],
        }
        if failed:
            rows.append(row)
            continue
        per_scenario = {}
        score_inputs = []
        for scen in scenarios:
            stats.check_paired_seeds(_seeds(records, scen), _seeds(ref_records, scen))
            cell: dict[str, Any] = {"n": len(_seeds(records, scen))}
            for key in TABLE_METRICS:
                x, ref = _values(records, scen, key), _values(ref_records, scen, key)
                cell[key] = stats.mean_ci(x).as_dict()
                cell[f"{key}_vs_reference"] = stats.paired_difference(x, ref).as_dict()
            ev, ev_ref = _values(records, scen, "ev_response_time_s"), _values(ref_records, scen, "ev_response_time_s")
            cell["p_better_ev"] = stats.probability_of_improvement_ci(ev, ev_ref).as_dict()
            cell["ev_completed"] = int(
                sum(bool(r["metrics"]["ev_completed"]) for r in records if r["scenario"] == scen)
            )
            for key in SAFETY_COUNTERS:
                cell[key] = int(_values(records, scen, key).sum())
            inputs = np.stack(
                [
                    _values(records, scen, "ev_delay_s"),
                    _values(ref_records, scen, "ev_delay_s"),
                    _values(records, scen, "mean_delay_s"),
                    _values(ref_records, scen, "mean_delay_s"),
                ]
            )
            cell["decisions"] = _decisions([r for r in records if r["scenario"] == scen])
            cell["score"] = stats.normalized_score(*inputs.mean(axis=1))
            score_inputs.append(inputs)
            per_scenario[scen] = cell
        row["scenarios"] = per_scenario
        row["score"] = stats.aggregate_score(score_inputs).as_dict()
        row["decisions"] = _decisions(records)
        row["mean_ev_response_time_s"] = float(
            np.mean([c["ev_response_time_s"]["value"] for c in per_scenario.values()])
        )
        rows.append(row)
    ranked = sorted(
        (r for r in rows if r["complete"]),
        key=lambda r: (-r["score"]["value"], r["mean_ev_response_time_s"], r["name"]),
    )
    for rank, row in enumerate(ranked, start=1):
        row["rank"] = rank
    rows = ranked + sorted((r for r in rows if not r["complete"]), key=lambda r: r["name"])
    return {
        "track": suite.name,
        "suite": {
            "name": suite.name,
            "version": suite.version,
            "hash": suite.hash,
            "env_id": suite.env_id,
            "description": suite.spec.description,
            "seeds": list(suite.seeds),
            "public_seeds": suite.public_seeds,
            "scenarios": {k: v.model_dump() for k, v in suite.scenarios.items()},
        },
        "evcorridor_version": evcorridor.__version__,
        "reference": reference,
        "definitions": DEFINITIONS,
        "tie_break": "score IQM (higher first), then the mean ambulance response time over scenarios, then the name",
        "controllers": rows,
    }


def _decisions(records: Sequence[dict[str, Any]]) -> dict[str, Any] | None:
    """Return the decision quality of ``records`` pooled (their counts summed), None if any lacks counts."""
    counts = [r.get("decisions") for r in records]
    if any(c is None for c in counts):
        return None
    total = {k: sum(int(c[k]) for c in counts) for k in ("tp", "fp", "tn", "fn")}
    return {**decision_quality(total), **total}


def _description(name: str) -> str:
    try:
        return registry.resolve(name).description
    except registry.ControllerLookupError:
        return ""
