"""Decision quality: ambulance priority scored as classification, the view the source paper reports.

At every decision (env step) while the ambulance is on an approach of a signalized junction, the
step is *positive* if it is within ``DECISION_DISTANCE_M`` of that junction's stop line (its
approach should be served) and *negative* otherwise; the controller *predicted positive* if the
signal shows green for the ambulance's movement there at the end of the step. Steps with the
ambulance not yet in the network, inside a junction box, gone, or at a give-way entry are not
counted. Accuracy, precision, recall and F1 follow from the pooled counts.

>>> round(decision_quality({"tp": 8, "fp": 2, "tn": 6, "fn": 4})["f1"], 4)
0.7273
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import gymnasium as gym

DECISION_DISTANCE_M = 150.0  # the ambulance this close to the stop line should have green [m]


@dataclass
class DecisionCounts:
    """Confusion counts of one or more episodes' decisions."""

    tp: int = 0
    fp: int = 0
    tn: int = 0
    fn: int = 0

    def observe(self, env: gym.Env, info: dict[str, Any]) -> None:
        """Count the step just taken (``info`` is its info dict)."""
        served = env.unwrapped.ev_served()
        if served is None:
            return
        positive = info["truth"]["ev_distance_m"] <= DECISION_DISTANCE_M
        if positive:
            self.tp += served
            self.fn += not served
        else:
            self.fp += served
            self.tn += not served

    def as_dict(self) -> dict[str, int]:
        """Return the counts as JSON data."""
        return asdict(self)


def _ratio(a: int, b: int) -> float | None:
    return a / b if b else None


def decision_quality(counts: dict[str, int]) -> dict[str, float | int | None]:
    """Return accuracy, precision, recall and F1 of pooled counts (None where a denominator is 0), and ``n``."""
    tp, fp, tn, fn = (int(counts[k]) for k in ("tp", "fp", "tn", "fn"))
    precision, recall = _ratio(tp, tp + fp), _ratio(tp, tp + fn)
    f1 = 2 * precision * recall / (precision + recall) if precision and recall else None
    return {
        "accuracy": _ratio(tp + tn, tp + fp + tn + fn),
        "precision": precision,
        "recall": recall,
        "f1": f1,
        "n": tp + fp + tn + fn,
    }
