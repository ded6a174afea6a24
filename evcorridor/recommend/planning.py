"""Planning recommendations: the source paper's design rules as what-if changes, each measured.

A what-if is a change to a scenario: a config change (Corridor-v2, Grid-v2, Arterial-v2) or another
layout fed the same demand (Intersection-v2). For each one that applies, the env's baseline
controller runs every seed without the change, and the changed scenario's baseline with it; the effect is the
paired difference (with - without) of ambulance response time, mean delay and mean queue, with
its 95% bootstrap CI. A change is *recommended* only when the interval of its primary metric lies
below zero (it helps) and no other metric's interval lies above zero (it costs nobody
measurably); otherwise the report says why not.

- ``reserved-lane`` (rule 2): lane 0 of the arterial reserved for buses and emergency vehicles;
  primary metric: ambulance response time.
- ``no-parking-zone`` (rule 4), when the scenario has curb parking: no parking near the stop
  lines (``parking_zone_m`` = 0); primary metric: mean delay.
- ``synchronized-pedestrian-intervals`` (rule 5), when the scenario's pedestrians cross in an
  exclusive interval (``pedestrian_interval="exclusive"``: every movement red while they cross, at
  the start of each green with crossings): they walk with the parallel vehicle phase instead,
  turning traffic yielding to them (``"concurrent"``); primary metric: mean delay.
- ``roundabout-1-lane`` and ``roundabout-2-lanes`` (rule 3): Roundabout-v3 of one or two lanes in
  place of the signals, with every field the two configs share (demand, turns, ambulance, timing
  of the episode); with the same seed its arrivals and ambulance are the intersection's. Primary
  metric: mean delay.

>>> entries = planning_report("EVCorridor/Intersection-v2", [0, 1, 2], config={"horizon_s": 60})
>>> [(e["name"], e["env_id"], e["recommended"]) for e in entries]
[('roundabout-1-lane', 'EVCorridor/Roundabout-v3', False), ('roundabout-2-lanes', 'EVCorridor/Roundabout-v3', False)]
>>> print(entries[0]["verdict"])  # paired difference, with - without, and its 95% CI
mean_delay_s +3.91 [+2.53, +5.78]: no measured gain
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from evcorridor.controllers import registry
from evcorridor.evaluation.runner import evaluate
from evcorridor.evaluation.statistics import summarize
from evcorridor.scenario.config import TrafficConfig

EFFECT_METRICS: tuple[str, ...] = ("ev_response_time_s", "mean_delay_s", "mean_queue_veh")
INTERSECTION, ROUNDABOUT = "EVCorridor/Intersection-v2", "EVCorridor/Roundabout-v3"
ARTERIALS = ("EVCorridor/Corridor-v2", "EVCorridor/Grid-v2", "EVCorridor/Arterial-v2")  # (with an arterial road)


@dataclass(frozen=True)
class WhatIf:
    """A design change: its name, the source rule, the config change and the metric it is for."""

    name: str
    rule: str
    description: str
    change: dict[str, Any]
    primary: str
    envs: tuple[str, ...]  # the env ids it is a change of
    layout: str | None = None  # the env id of the layout in place of the scenario's (None: the same)
    requires: dict[str, Any] = field(default_factory=dict)  # config values the scenario must have for it to apply

    def applies(self, env_id: str, config: TrafficConfig) -> bool:
        """Return whether the change applies to scenario ``config`` of ``env_id`` and changes anything in it."""
        if env_id not in self.envs:
            return False
        if self.layout is not None:
            return True
        return any(getattr(config, k) != v for k, v in self.change.items()) and all(
            getattr(config, k) == v for k, v in self.requires.items()
        )

    def changed(self, env_id: str, config: dict[str, Any]) -> tuple[str, dict[str, Any]]:
        """Return the env id and config of the scenario ``config`` of ``env_id`` with the change: the config
        changed, or the other layout with the fields its config shares with ``config`` (lanes aside)."""
        if self.layout is None:
            return env_id, {**config, **self.change}
        from evcorridor.envs.registration import env_class

        fields = env_class(self.layout).config_class.model_fields
        shared = {k: v for k, v in config.items() if k in fields and k not in ("lanes", "phases")}
        return self.layout, {**shared, **self.change}


WHAT_IFS: tuple[WhatIf, ...] = (
    WhatIf(
        "reserved-lane", "rule 2", "reserve the arterial's median lane for buses and emergency vehicles",
        {"reserved_lane": True}, "ev_response_time_s", ARTERIALS,
    ),
    WhatIf(
        "no-parking-zone", "rule 4", "no curb parking near the stop lines",
        {"parking_zone_m": 0.0}, "mean_delay_s", ARTERIALS,
    ),
    WhatIf(
        "synchronized-pedestrian-intervals", "rule 5",
        "pedestrians walk with the parallel vehicle phase instead of in an exclusive interval",
        {"pedestrian_interval": "concurrent"}, "mean_delay_s", ARTERIALS, requires={"pedestrian_phases": True},
    ),
    WhatIf(
        "roundabout-1-lane", "rule 3", "a single-lane roundabout instead of the signals",
        {"lanes": 1}, "mean_delay_s", (INTERSECTION,), ROUNDABOUT,
    ),
    WhatIf(
        "roundabout-2-lanes", "rule 3", "a two-lane roundabout instead of the signals",
        {"lanes": 2}, "mean_delay_s", (INTERSECTION,), ROUNDABOUT,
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
    if config_class is None:
        return []
    scenario = config_class.from_dict(config)
    seeds = [int(s) for s in seeds]
    entry = registry.get(registry.baseline_name(env_id))

    def tick(_: dict) -> None:
        if on_episode is not None:
            on_episode()

    out = []
    without: list[dict[str, Any]] | None = None
    for what in WHAT_IFS:
        if not what.applies(env_id, scenario):
            continue
        if without is None:  # (the same runs for every what-if)
            without = evaluate(env_id, entry.make, seeds, config=config, on_episode=tick)
        changed_id, changed = what.changed(env_id, config)
        changed_entry = registry.get(registry.baseline_name(changed_id))
        with_ = evaluate(changed_id, changed_entry.make, seeds, config=changed, on_episode=tick)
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
                    "description": what.description, "env_id": changed_id, "change": what.change,
                    "primary": what.primary, "effects": effects})  # fmt: skip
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
