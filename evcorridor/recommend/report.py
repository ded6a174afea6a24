"""A scenario's operational recommendations and their measured effect, as ``evcorridor recommend`` prints it.

For every seed, fixed-time (Webster; coordinated on the networks) runs one episode and the
follower of the recommendations (:class:`RecommendationController`) another from the same seed,
both in the raw action mode on the networks; the report
counts the steps each rule fired, keeps an example reason per rule, and gives the paired
difference (follower minus baseline) of ambulance response time, mean delay and mean queue
with its 95% bootstrap CI: the measured effect of following them.

>>> report = recommendation_report("EVCorridor/Intersection-v2", [0, 1], config={"horizon_s": 60})
>>> sorted(report["rules"])
['emergency-lane', 'green-split', 'preemption']
>>> effect = report["effects"]["ev_response_time_s"]
>>> round(effect["baseline"], 1), round(effect["follower"], 1), round(effect["paired_difference"], 1)
(33.1, 26.5, -6.7)
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

import gymnasium as gym
import numpy as np

from evcorridor.controllers import registry
from evcorridor.controllers.fixed_time import FixedTimeController
from evcorridor.evaluation.runner import duplicate_seeds, run_episode
from evcorridor.evaluation.statistics import METRIC_DEFINITIONS, summarize
from evcorridor.recommend.operational import RecommendationController

EFFECT_METRICS: tuple[str, ...] = ("ev_response_time_s", "mean_delay_s", "mean_queue_veh")


def has_operational(env_id: str) -> bool:
    """Return whether ``env_id`` has operational recommendations (every env with signals to command;
    not the roundabout, where drivers give way and nothing is commanded)."""
    from evcorridor.envs.intersection import IntersectionEnv
    from evcorridor.envs.network_env import NetworkEnv
    from evcorridor.envs.registration import env_class
    from evcorridor.envs.roundabout import RoundaboutEnv

    cls = env_class(env_id)
    return issubclass(cls, (IntersectionEnv, NetworkEnv)) and not issubclass(cls, RoundaboutEnv)


def recommendation_report(
    env_id: str,
    seeds: Iterable[int],
    *,
    config: dict | None = None,
    on_episode: Callable[[], None] | None = None,
) -> dict[str, Any]:
    """Return the report as plain data (JSON-ready): ``rules`` (per rule: the steps it fired in over all
    seeds, the recommendations it made (one per junction it fired at), an example reason and its expected effect) and ``effects`` (per metric: definition, baseline and
    follower means, the paired difference's mean and 95% CI, and the per-seed values)."""
    seeds = [int(s) for s in seeds]
    if duplicate_seeds(seeds):
        raise ValueError(f"seeds repeat {duplicate_seeds(seeds)}: each seed must be a distinct episode")
    config = dict(config or {})
    if has_operational(env_id):
        if config.get("action_mode", "raw") != "raw":
            raise ValueError(f"operational recommendations set raw actions; {env_id} was given "
                             f"action_mode={config['action_mode']!r}")  # fmt: skip
        if registry.action_mode(env_id) is not None:
            config["action_mode"] = "raw"
    env = gym.make(env_id, config=config)
    rules: dict[str, dict[str, Any]] = {}
    base_runs, follow_runs = [], []
    try:
        for seed in seeds:
            base_runs.append(run_episode(env, FixedTimeController.for_env(env), seed))
            if on_episode is not None:
                on_episode()
            follower = RecommendationController.for_env(env, record=True)
            follow_runs.append(run_episode(env, follower, seed))
            if on_episode is not None:
                on_episode()
            for step in follower.log:
                for rec in step:  # a rule may fire at several junctions in one step: one step, several recommendations
                    entry = rules.setdefault(
                        rec.rule, {"steps": 0, "recommendations": 0, "example": rec.reason, "effect": rec.effect}
                    )
                    entry["recommendations"] += 1
                for rule in {rec.rule for rec in step}:
                    rules[rule]["steps"] += 1
    finally:
        env.close()
    effects = {}
    for key in EFFECT_METRICS:
        b = np.array([float(r[key]) for r in base_runs])
        f = np.array([float(r[key]) for r in follow_runs])
        diff = summarize(f - b)
        effects[key] = {
            "definition": METRIC_DEFINITIONS[key],
            "baseline": float(b.mean()),
            "follower": float(f.mean()),
            "paired_difference": diff.mean,
            "ci_low": diff.low if diff.has_ci else None,
            "ci_high": diff.high if diff.has_ci else None,
            "per_seed": {"seeds": seeds, "baseline": b.tolist(), "follower": f.tolist()},
        }
    return {"env": env_id, "seeds": seeds, "baseline": "fixed-time", "rules": rules, "effects": effects}
