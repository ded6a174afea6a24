"""Planning recommendations: the source paper's design rules as what-if changes, each measured.

A what-if is a config change to a scenario (Corridor-v1, Grid-v1). For each one that applies,
the env's baseline controller (actuated timing) runs every seed with and without the change;
the effect is the paired difference (with - without) of ambulance response time, mean delay and
mean queue, with its 95% bootstrap CI. A change is *recommended* only when the interval of its
primary metric lies below zero (it helps) and no other metric's interval lies above zero (it
costs nobody measurably); otherwise the report says why not.

- ``reserved-lane`` (rule 2): lane 0 of the arterial reserved for buses and emergency vehicles;
  primary metric: ambulance response time.
- ``no-parking-zone`` (rule 4), when the scenario has curb parking: no parking near the stop
  lines (``parking_zone_m`` = 0); primary metric: mean delay.

Not measured here: a roundabout instead of signals (rule 3; there is no roundabout layout yet)
and pedestrian intervals synchronized with the vehicle phases (rule 5; walk intervals are
always concurrent with their vehicle phase, so there is no unsynchronized variant to compare).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from evcorridor.controllers import registry
from evcorridor.evaluation.runner import evaluate
from evcorridor.evaluation.statistics import summarize
from evcorridor.scenario.config import NetworkConfig

EFFECT_METRICS: tuple[str, ...] = ("ev_response_time_s", "mean_delay_s", "mean_queue_veh")


@dataclass(frozen=True)
class WhatIf:
    """A design change: its name, the source rule, the config change and the metric it is for."""

    name: str
    rule: str
    description: str
    change: dict[str, Any]
    primary: str

    def applies(self, config: NetworkConfig) -> bool:
        """Return whether the change changes anything in ``config``."""
        return any(getattr(config, k) != v for k, v in self.change.items()) and (
            self.name != "no-parking-zone" or config.parking_zone_m > 0.0
        )


WHAT_IFS: tuple[WhatIf, ...] = (
    WhatIf(
        "reserved-lane", "rule 2", "reserve the arterial's median lane for buses and emergency vehicles",
        {"reserved_lane": True}, "ev_response_time_s",
    ),
    WhatIf(
        "no-parking-zone", "rule 4", "no curb parking near the stop lines",
        {"parking_zone_m": 0.0}, "mean_delay_s",
    ),
)  # fmt: skip


def planning_report(
    env_id: str,
    seeds: Iterable[int],
    *,
    config: dict | None = None,
    on_episode: Callable[[], None] | None = None,
) -> list[dict[str, Any]]:
    """Return one entry per what-if that applies to the scenario (JSON-ready): name, rule, description,
    change, primary metric, per metric the paired difference's mean and 95% CI and the means with
    and without, and ``recommended`` with the ``verdict`` saying why (not)."""
    from evcorridor.envs.registration import env_class

    config = dict(config or {})
    config_class = getattr(env_class(env_id), "config_class", None)
    if config_class is None or not issubclass(config_class, NetworkConfig):
        return []
    scenario = config_class.from_dict(config)
    seeds = [int(s) for s in seeds]
    entry = registry.get(registry.baseline_name(env_id))

    def tick(_: dict) -> None:
        if on_episode is not None:
            on_episode()

    out = []
    for what in WHAT_IFS:
        if not what.applies(scenario):
            continue
        without = evaluate(env_id, entry.make, seeds, config=config, on_episode=tick)
        with_ = evaluate(env_id, entry.make, seeds, config={**config, **what.change}, on_episode=tick)
        effects = {}
        for key in EFFECT_METRICS:
            a = np.array([float(r[key]) for r in with_])
            b = np.array([float(r[key]) for r in without])
            s = summarize(a - b)
            effects[key] = {
                "with": float(a.mean()),
                "without": float(b.mean()),
                "paired_difference": s.mean,
                "ci_low": s.low if s.has_ci else None,
                "ci_high": s.high if s.has_ci else None,
            }
        out.append({**_verdict(what, effects), "name": what.name, "rule": what.rule,
                    "description": what.description, "change": what.change, "primary": what.primary,
                    "effects": effects})  # fmt: skip
    return out


def _verdict(what: WhatIf, effects: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """Return {"recommended": bool, "verdict": why}: the primary metric's CI below zero, no CI above."""
    p = effects[what.primary]
    if p["ci_high"] is None:
        return {"recommended": False, "verdict": "one seed gives no interval: run more seeds"}
    costs = [k for k, e in effects.items() if e["ci_low"] is not None and e["ci_low"] > 0.0]
    if p["ci_high"] >= 0.0:
        why = (
            f"{what.primary} {p['paired_difference']:+.2f} [{p['ci_low']:+.2f}, {p['ci_high']:+.2f}]: no measured gain"
        )
        return {"recommended": False, "verdict": why}
    if costs:
        return {"recommended": False, "verdict": f"it helps {what.primary} but costs {', '.join(costs)} measurably"}
    why = f"{what.primary} {p['paired_difference']:+.2f} [{p['ci_low']:+.2f}, {p['ci_high']:+.2f}], no measured cost"
    return {"recommended": True, "verdict": why}
