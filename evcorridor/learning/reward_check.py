"""Does the reward state the benchmark's objective? Rank the rule baselines by episode return and by score.

An agent maximizes its episode return; the leaderboard ranks by the normalized score
(:func:`evcorridor.leaderboard.stats.normalized_score`). If the two orders disagree on the rule
baselines, a perfect learner of the reward would be ranked wrongly by the benchmark. This module
runs every rule baseline that drives a track on one of its scenarios, sums each reward component of
``info["rewards"]`` per episode (so one run prices any weights), and returns both orders and their
Spearman rank correlation, with the ambulance's share of the reference's return.

>>> from evcorridor.learning.reward_check import episode_return
>>> episode_return({"ev_delay": 10.0, "others_delay": 500.0, "queue": 0.0, "switch": 2.0},
...                {"ev_delay": 1.0, "others_delay": 0.02, "queue": 0.01, "switch": 0.1})
-20.2
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from evcorridor.envs.metrics import REWARD_COMPONENTS


@dataclass(frozen=True)
class RewardAgreement:
    """Episode return against score for the rule baselines of one scenario (means over ``seeds``)."""

    track: str
    scenario: str
    seeds: tuple[int, ...]
    weights: dict[str, float]  # the reward weights priced
    controllers: tuple[str, ...]
    returns: dict[str, float]  # mean episode return per controller
    scores: dict[str, float]  # normalized score per controller (reference: fixed-time)
    components: dict[str, dict[str, float]]  # mean episode sum of each reward component per controller
    spearman: float  # rank correlation of returns and scores (1: the same order)
    ev_share: float  # the ambulance's part of the reference's return (weighted ev_delay / |return|)

    def order(self, by: str) -> list[str]:
        """Return the controllers best first by ``"return"`` or ``"score"``."""
        values = self.returns if by == "return" else self.scores
        return sorted(self.controllers, key=lambda c: -values[c])


def episode_return(components: Mapping[str, float], weights: Mapping[str, float]) -> float:
    """Return the episode return ``-sum(weight * component sum)`` of summed reward components."""
    return -float(sum(float(weights[k]) * float(components[k]) for k in REWARD_COMPONENTS))


def _component_sums(env_id: str, controller: str, config: dict[str, Any], seeds: Sequence[int]) -> list[dict]:
    """Return per seed: the episode metrics plus the summed reward components (``reward_<name>``)."""
    import gymnasium as gym

    from evcorridor.controllers import registry
    from evcorridor.evaluation.runner import run_episode

    entry = registry.get(controller)
    env = gym.make(env_id, config=registry.config_for(entry, env_id, config))
    out = []
    try:
        for seed in seeds:
            sums = dict.fromkeys(REWARD_COMPONENTS, 0.0)

            def add(_env, info: dict, sums: dict[str, float] = sums) -> None:
                for k in REWARD_COMPONENTS:
                    sums[k] += info["rewards"][k]

            metrics = run_episode(env, entry.make(env), int(seed), observe=add)
            out.append({**metrics, **{f"reward_{k}": v for k, v in sums.items()}})
    finally:
        env.close()
    return out


def reward_agreement(
    track: str,
    scenario: str = "medium",
    *,
    seeds: Sequence[int] | None = None,
    weights: Mapping[str, float] | None = None,
    controllers: Sequence[str] | None = None,
) -> RewardAgreement:
    """Return how the episode return under ``weights`` (default: the env's default reward weights) ranks the
    rule baselines of ``track``'s ``scenario`` against their normalized score, over ``seeds`` (default: the
    track's first 10 public seeds). ``controllers`` defaults to every registered rule the track's env runs."""
    from evcorridor.evaluation.suite import load_suite
    from evcorridor.leaderboard.board import baselines_for, reference_for
    from evcorridor.leaderboard.stats import normalized_score
    from evcorridor.scenario.config import RewardWeights

    suite = load_suite(track)
    if scenario not in suite.scenarios:
        raise ValueError(f"track {track!r} has no scenario {scenario!r}; it has {', '.join(suite.scenarios)}")
    seeds = tuple(int(s) for s in (seeds if seeds is not None else suite.seeds[:10]))
    w = {**RewardWeights().model_dump(), **dict(weights or {})}
    names = tuple(controllers or baselines_for(suite.env_id))
    reference = reference_for(suite.env_id)
    if reference not in names:
        names = (reference, *names)
    config = suite.config(scenario)
    runs = {c: _component_sums(suite.env_id, c, config, seeds) for c in names}

    def mean(c: str, key: str) -> float:
        return float(np.mean([r[key] for r in runs[c]]))

    components = {c: {k: mean(c, f"reward_{k}") for k in REWARD_COMPONENTS} for c in names}
    returns = {c: episode_return(components[c], w) for c in names}
    scores = {
        c: normalized_score(
            mean(c, "ev_delay_s"),
            mean(reference, "ev_delay_s"),
            mean(c, "mean_delay_s"),
            mean(reference, "mean_delay_s"),
        )
        for c in names
    }
    rho = _spearman([returns[c] for c in names], [scores[c] for c in names])
    ref_return = returns[reference]
    ev_share = w["ev_delay"] * components[reference]["ev_delay"] / abs(ref_return) if ref_return else 0.0
    return RewardAgreement(track, scenario, seeds, w, names, returns, scores, components, rho, float(ev_share))


def agreement_table(tracks: Sequence[str], scenarios: Sequence[str] = ("medium", "high")) -> str:
    """Return the Markdown table of the rank correlation under the v1 and the current default weights, per
    track and scenario (``python -m evcorridor.learning.reward_check`` prints it for the docs)."""
    from evcorridor.scenario.config import V1_REWARD_WEIGHTS, RewardWeights

    v1, v2 = V1_REWARD_WEIGHTS.model_dump(), RewardWeights().model_dump()
    lines = [
        "| track, scenario | v1 weights (1, 0.02, 0.01, 0.1) | v2 weights (20, 0.02, 0, 0.1) |",
        "| --- | --- | --- |",
    ]
    for track in tracks:
        for scenario in scenarios:
            check = reward_agreement(track, scenario)
            cells = []
            for w in (v1, v2):
                returns = [episode_return(check.components[c], w) for c in check.controllers]
                cells.append(_spearman(returns, [check.scores[c] for c in check.controllers]))
            lines.append(f"| {track}, {scenario} | {cells[0]:.2f} | {cells[1]:.2f} |")
    return "\n".join(lines)


def _spearman(a: Sequence[float], b: Sequence[float]) -> float:
    from scipy.stats import spearmanr

    return float(spearmanr(a, b).statistic)


if __name__ == "__main__":
    print(agreement_table(["intersection", "corridor", "grid", "arterial"]))
