"""Tutorial: read the traffic-sense recommendations for a scenario, then measure what following them does.

Run it from a source checkout: ``python docs/tutorials/recommendations.py``. It evaluates on the
corridor track's first 20 public seeds (``EVCORRIDOR_TUTORIAL_SEEDS=3`` uses 3, as CI does); no
torch needed.
"""

from __future__ import annotations

import os
from typing import Any

import gymnasium as gym
import numpy as np

import evcorridor  # noqa: F401 (registers the EVCorridor/* ids)
from evcorridor.controllers import registry
from evcorridor.evaluation.runner import evaluate
from evcorridor.evaluation.suite import load_suite
from evcorridor.leaderboard import stats
from evcorridor.recommend import Recommendation, recommender_for
from evcorridor.recommend.planning import planning_report
from evcorridor.recommend.report import recommendation_report

ENV_ID = "EVCorridor/Corridor-v2"
BASELINES = ("fixed-time", "actuated", "preemption", "operator-preemption", "green-wave")  # none needs torch


def show(t: int, what: str, recs: list[Recommendation]) -> None:
    """Print one moment's recommendations, the highest priority first: rule, raw-action entries, why, effect."""
    print(f"\nt = {t} s: {what}")
    for r in recs:
        print(f"  {r.rule:14s} {dict(r.action)}\n  {'':14s} why: {r.reason}\n  {'':14s} expect: {r.effect}")


def read_recommendations(config: dict[str, Any], seed: int) -> None:
    """Step one episode following the recommendations; print them at the moments that matter."""
    env = gym.make(ENV_ID, config={**config, "action_mode": "raw"})  # they set raw actions
    base = env.unwrapped
    recommender = recommender_for(env)  # built from the env's structure; reads only observations
    obs, _ = env.reset(seed=seed)
    dispatched = preempting = False
    queued: tuple[float, int, list[Recommendation]] = (-1.0, 0, [])
    done, t = False, 0
    while not done:
        d = base.decode(obs)  # what the sensors report, in named fields
        recs = recommender.recommend(obs)
        rules = {r.rule for r in recs}
        if d.ev_dispatched and not dispatched:
            dispatched = True
            show(t, "the ambulance is dispatched (not yet seen by a detector)", recs)
        if "preemption" in rules and not preempting:
            preempting = True
            seen = [int(a) for a in np.flatnonzero(d.ev_detected)]
            show(t, f"the ambulance is detected on approach(es) {seen}: preemption starts", recs)
        total = float(d.lane_queue.sum())
        if "green-split" in rules and total > queued[0]:
            queued = (total, t, recs)  # the longest sensed queue at which a green split was advised
        obs, _, terminated, truncated, info = env.step(recommender.follow(obs, recs))
        done = terminated or truncated
        t += 1
    total, t_queue, recs = queued
    if recs:
        show(t_queue, f"queues have built up: {total:.0f} vehicles halted on the detectors", recs)
    m = info["metrics"]
    print(f"\nfollowing them, seed {seed}: ambulance {m['ev_response_time_s']:.1f} s, "
          f"everyone's delay {m['mean_delay_s']:.1f} s/veh")  # fmt: skip
    env.close()


def measure_effect(config: dict[str, Any], seeds: list[int]) -> None:
    """Following them (the ``recommendations`` controller) against each baseline, paired seed by seed."""
    # the report runs fixed-time and the follower on every seed (as `evcorridor recommend` prints it)
    report = recommendation_report(ENV_ID, seeds, config=config)
    # steps: the decisions a rule fired at; recommendations: one per junction it fired at in them
    print(f"\nover {len(seeds)} episodes, per rule: steps it fired, recommendations made")
    for rule, r in report["rules"].items():
        print(f"  {rule:14s} {r['steps']:5d} {r['recommendations']:5d}   e.g. {r['example']}")
    keys = ("ev_response_time_s", "mean_delay_s")
    follower = {k: np.array(report["effects"][k]["per_seed"]["follower"]) for k in keys}
    runs = {"fixed-time": {k: np.array(report["effects"][k]["per_seed"]["baseline"]) for k in keys}}
    for name in BASELINES[1:]:
        entry = registry.get(name)
        # each controller in the action mode it drives: the traffic of a seed is the same in both
        results = evaluate(ENV_ID, entry.make, seeds, config=registry.config_for(entry, ENV_ID, config))
        stats.check_paired_seeds([r["seed"] for r in results], seeds)
        runs[name] = {k: np.array([r[k] for r in results]) for k in keys}
    print(f"\n{len(seeds)} seeds: each controller's mean, and the follower minus it (paired, 95% interval)")
    print(
        f"  {'controller':20s} {'ambulance s':>11s}  {'follower minus it':22s} {'delay s/veh':>11s}  follower minus it"
    )
    print(f"  {'recommendations':20s} {follower[keys[0]].mean():11.1f}  {'':22s} {follower[keys[1]].mean():11.1f}")
    for name, run in runs.items():
        ev = stats.paired_difference(follower[keys[0]], run[keys[0]])
        delay = stats.paired_difference(follower[keys[1]], run[keys[1]])
        print(
            f"  {name:20s} {run[keys[0]].mean():11.1f}  {f'{ev.value:+.1f} [{ev.low:+.1f}, {ev.high:+.1f}]':22s} "
            f"{run[keys[1]].mean():11.1f}  {delay.value:+.1f} [{delay.low:+.1f}, {delay.high:+.1f}]"
        )


def what_if(env_id: str, config: dict[str, Any], seeds: list[int]) -> None:
    """The planning what-ifs that apply to a scenario: with minus without, each side under its baseline."""
    for w in planning_report(env_id, seeds, config=config):
        print(f"\n{w['name']} ({w['rule']}) on {env_id}: {w['description']}; primary metric {w['primary']}")
        for key, e in w["effects"].items():
            print(f"  {key:20s} without {e['without']:6.1f}  with {e['with']:6.1f}  "
                  f"difference {e['paired_difference']:+6.1f} [{e['ci_low']:+.1f}, {e['ci_high']:+.1f}]")  # fmt: skip
        print(f"  {'recommended' if w['recommended'] else 'not recommended'}: {w['verdict']}")


def main() -> None:
    n_seeds = int(os.environ.get("EVCORRIDOR_TUTORIAL_SEEDS", "20"))
    # 1. The scenario: the corridor track's "high" demand (1.3 x the default) on its public seeds.
    suite = load_suite("corridor").restricted(["high"], n_seeds=n_seeds)
    high, seeds = suite.config("high"), list(suite.seeds)
    print(f"{ENV_ID}, {high}")
    read_recommendations(high, seeds[0])

    # 2. Their effect: the follower against fixed-time and the other rule baselines, same seeds.
    measure_effect(high, seeds)

    # 3. Planning: design changes, measured with and without on the same seeds. On the corridor the
    #    reserved lane (the arterial's median lane for buses and ambulances); on the intersection
    #    track's high demand a roundabout of one or two lanes instead of the signals.
    what_if(ENV_ID, high, seeds)
    intersection = load_suite("intersection").restricted(["high"], n_seeds=n_seeds)
    what_if(intersection.env_id, intersection.config("high"), list(intersection.seeds))


if __name__ == "__main__":
    main()
