"""A signalized junction against a roundabout of one and of two lanes, on the same demand and seeds.

The source paper's rule "use a roundabout instead of signals where appropriate", measured: Intersection-v2 with
2 lanes per approach under its ``actuated`` and ``fixed-time`` controllers (no preemption), and
``EVCorridor/Roundabout-v3`` of one and of two lanes (``give-way``), fed the same demand (N/S and E/W in the
ratio 1.4 : 1, turns 15/70/15 %, the ambulance from a random arm with a random turn). With one seed both envs
draw the same arrivals and the same ambulance, so the differences are paired by seed. Per cell
``mean_delay_s`` (mean trip delay over every trip of the window, unfinished ones with their delay so far) and
``ev_response_time_s`` (the ambulance's arrival minus its scheduled entry, censored at the window's end), means
over seeds; differences against actuated signals with 95% bootstrap intervals. ``python -m
evcorridor.evaluation.roundabout_vs_signals`` prints the table of the README.

>>> row = compare(1000.0, seeds=range(2), horizon_s=120.0)
>>> sorted(row.runs), len(row.runs["actuated"]["mean_delay_s"])
(['actuated', 'fixed-time', 'roundabout-1', 'roundabout-2'], 2)
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from evcorridor.controllers.registry import get
from evcorridor.evaluation.runner import evaluate
from evcorridor.evaluation.statistics import summarize

INTERSECTION, ROUNDABOUT = "EVCorridor/Intersection-v2", "EVCorridor/Roundabout-v3"
DEMANDS_VPH = (1000.0, 1700.0, 2400.0)  # the junction's total [veh/h]
SPLIT = (1.4, 1.0, 1.4, 1.0)  # N, E, S, W
METRICS = ("mean_delay_s", "ev_response_time_s")
# (name, env id, controller, the env's own config)
RUNS = (
    ("actuated", INTERSECTION, "actuated", {"lanes": 2}),
    ("fixed-time", INTERSECTION, "fixed-time", {"lanes": 2}),
    ("roundabout-1", ROUNDABOUT, "give-way", {"lanes": 1}),
    ("roundabout-2", ROUNDABOUT, "give-way", {"lanes": 2}),
)


@dataclass(frozen=True)
class Comparison:
    """One demand level: per run, each metric's values per seed (in seed order), and how many ambulances got
    through."""

    demand_vph: float
    runs: dict[str, dict[str, np.ndarray]]
    through: dict[str, int]


def compare(demand_vph: float, seeds: Iterable[int] = range(20), horizon_s: float = 600.0) -> Comparison:
    """Return every run of ``RUNS`` at ``demand_vph`` in total over ``seeds`` (``horizon_s`` after a 300 s warm-up)."""
    seeds = list(seeds)
    demand = tuple(demand_vph * s / sum(SPLIT) for s in SPLIT)
    shared = {
        "demand_vph": demand,
        "turn_ratios": (0.15, 0.70, 0.15),
        "ev_turn": "random",
        "horizon_s": horizon_s,
        "warmup_s": 300.0,
    }
    runs, through = {}, {}
    for name, env_id, controller, own in RUNS:
        entry = get(controller)
        episodes = evaluate(env_id, entry.make, seeds, config={**shared, **own})
        runs[name] = {m: np.array([e[m] for e in episodes], dtype=np.float64) for m in METRICS}
        through[name] = sum(bool(e["ev_completed"]) for e in episodes)
    return Comparison(demand_vph, runs, through)


def _paired(row: Comparison, name: str, metric: str) -> str:
    s = summarize(row.runs[name][metric] - row.runs["actuated"][metric])
    return f"{s.mean:+.1f} [{s.low:+.1f}, {s.high:+.1f}]"


def comparison_table(rows: Iterable[Comparison]) -> str:
    """Return the Markdown table of ``rows``: each run's mean delay / ambulance response time, and each
    roundabout's paired difference to actuated signals with its 95% interval."""
    out = [
        "| demand | signals, actuated | signals, fixed-time | roundabout, 1 lane | roundabout - actuated | "
        "roundabout, 2 lanes | roundabout - actuated |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        n = len(r.runs["actuated"][METRICS[0]])
        cells = []
        for name, *_ in RUNS:
            cell = " / ".join(f"{r.runs[name][m].mean():.1f}" for m in METRICS)
            if r.through[name] < n:
                cell += f" ({n - r.through[name]} of {n} not through)"
            cells.append(cell)
            if name.startswith("roundabout"):
                cells.append(" / ".join(_paired(r, name, m) for m in METRICS))
        out.append(f"| {r.demand_vph:,.0f} veh/h | " + " | ".join(cells) + " |")
    return "\n".join(out)


if __name__ == "__main__":
    print(comparison_table(compare(d) for d in DEMANDS_VPH))
