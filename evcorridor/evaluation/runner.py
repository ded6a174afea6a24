"""Run a controller over seeded episodes and collect ``info["metrics"]`` per episode.

>>> from evcorridor.controllers.give_way import GiveWayController
>>> results = evaluate("EVCorridor/Roundabout-v3", GiveWayController.for_env, [0, 1], config={"horizon_s": 60})
>>> [(r["seed"], r["collisions"], r["los"]) for r in results]
[(0, 0, 'C'), (1, 0, 'C')]
>>> evaluate("EVCorridor/Roundabout-v3", GiveWayController.for_env, [3, 3])
Traceback (most recent call last):
...
ValueError: seeds repeat [3]: each seed must be a distinct episode
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Iterable
from typing import Any

import gymnasium as gym
import numpy as np

from evcorridor.controllers.base import Controller

ControllerFactory = Callable[[gym.Env], Controller]


class ControllerError(RuntimeError):
    """A controller raised or returned an invalid action; the message names the episode."""


def duplicate_seeds(seeds: Iterable[int]) -> list[int]:
    """Return the seeds that occur more than once in ``seeds``, sorted."""
    counts = Counter(int(s) for s in seeds)
    return sorted(s for s, n in counts.items() if n > 1)


def run_episode(
    env: gym.Env,
    controller: Controller,
    seed: int,
    observe: Callable[[gym.Env, dict[str, Any]], None] | None = None,
) -> dict[str, Any]:
    """Return the metrics of one episode of ``env`` driven by ``controller`` from ``seed``; ``observe(env,
    info)`` sees every step (e.g. to count decisions), and so does the controller's own ``observe`` method if
    it has one (a controller learning online takes its rewards there)."""
    hooks = [h for h in (observe, getattr(controller, "observe", None)) if h is not None]
    obs, _ = env.reset(seed=seed)
    state = None
    episode_start = np.ones(1, dtype=bool)
    while True:
        try:
            action, state = controller.predict(obs, state=state, episode_start=episode_start, deterministic=True)
        except Exception as exc:  # a broken controller must not look like a result
            raise ControllerError(f"controller {type(controller).__name__} raised on seed {seed}: {exc!r}") from exc
        episode_start = np.zeros(1, dtype=bool)
        try:
            obs, _, terminated, truncated, info = env.step(action)
        except ValueError as exc:
            raise ControllerError(
                f"controller {type(controller).__name__} gave an invalid action on seed {seed}: {exc}"
            ) from exc
        for hook in hooks:
            hook(env, info)
        if terminated or truncated:
            return {"seed": seed, **info["metrics"]}


def evaluate(
    env_id: str,
    make_controller: ControllerFactory,
    seeds: Iterable[int],
    *,
    config: dict | None = None,
    on_episode: Callable[[dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """Return one metrics dict per seed (with its ``seed``), in the order of ``seeds``.

    A fresh controller is built for each episode from the env, so no state leaks
    between seeds; ``on_episode`` is called after each finished episode. A repeated seed
    raises ValueError: it would replay the same episode and count it as independent.
    """
    seeds = [int(s) for s in seeds]
    repeated = duplicate_seeds(seeds)
    if repeated:
        raise ValueError(f"seeds repeat {repeated}: each seed must be a distinct episode")
    env = gym.make(env_id, config=config or {})
    results = []
    try:
        for seed in seeds:
            controller = make_controller(env)
            result = run_episode(env, controller, seed)
            results.append(result)
            if on_episode is not None:
                on_episode(result)
    finally:
        env.close()
    return results
