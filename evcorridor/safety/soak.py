"""Soak runs: many random-action episodes at maximum demand, every substep checked.

Episode ``i`` of an env cycles through the lane counts and action modes the env allows,
so a soak of ``n`` episodes covers every combination about equally. The ambulance
enters early in every episode; any exception raised by ``step()`` is a finding too.

>>> [variant("EVCorridor/Intersection-v2", i) for i in range(2)]  # episode i's lanes and actions
[{'lanes': 2, 'actions': 'all'}, {'lanes': 2, 'actions': 'signals'}]
>>> episode_config("EVCorridor/Intersection-v2", 0, horizon_s=60.0)
{'demand_vph': (3000.0, 3000.0, 3000.0, 3000.0), 'lanes': 2, 'horizon_s': 60.0, 'warmup_s': 60.0, 'ev_entry_time_s': (0.0, 30.0)}
>>> result = soak("EVCorridor/Intersection-v2", 1, first_seed=1, horizon_s=30)  # repeats episode 1 alone
>>> result.findings, result.failed
(0, [])
"""

from __future__ import annotations

import itertools
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym

from evcorridor.envs.registration import RESCO_IDS
from evcorridor.safety.checker import SafetyMonitor, SafetyReport
from evcorridor.scenario.config import played_window_s

# The largest demand each env's config allows [veh/h], and the lane counts and action modes it offers.
MAX_DEMAND: dict[str, dict[str, Any]] = {
    "EVCorridor/Intersection-v2": {"demand_vph": (3000.0, 3000.0, 3000.0, 3000.0)},
    "EVCorridor/Corridor-v2": {"arterial_demand_vph": (3000.0, 3000.0), "side_demand_vph": (2000.0,)},
    "EVCorridor/Grid-v2": {"demand_vph": (2000.0,)},
    "EVCorridor/Arterial-v2": {"arterial_demand_vph": (3000.0, 3000.0), "side_demand_vph": (2000.0,)},
    "EVCorridor/Roundabout-v3": {"demand_vph": (3000.0, 3000.0, 3000.0, 3000.0)},
    **{env_id: {"demand_scale": 3.0} for env_id in RESCO_IDS},  # the route file's hour in 20 min
}
LANES = (2, 3, 4)
ACTIONS = ("all", "signals")  # uniform over the whole action space, or over the signal commands only
VARIANTS: dict[str, list[dict[str, Any]]] = {
    # (then weather and the AM-peak profile, which change speeds, headways and arrival rates)
    "EVCorridor/Intersection-v2": [{"lanes": n, "actions": a} for n, a in itertools.product(LANES, ACTIONS)]
    + [
        {"lanes": 3, "actions": "all", "weather": "snow", "demand_profile": "am_peak"},
        {"lanes": 2, "actions": "signals", "weather": "rain"},
        # skewed junctions: the arms at other headings than the compass's
        {"lanes": 4, "actions": "all", "arm_headings_deg": (330.0, 60.0, 160.0, 250.0)},
        {"lanes": 2, "actions": "signals", "arm_headings_deg": (20.0, 90.0, 200.0, 270.0)},
    ],
    **{
        env_id: [
            {"lanes": n, "action_mode": m, "actions": a}
            for n, m, a in itertools.product(LANES, ("operator", "raw"), ACTIONS)
        ]
        for env_id in ("EVCorridor/Corridor-v2", "EVCorridor/Grid-v2")
    },
    # its own lane layout (2-4 lanes, roads differing) and the narrowest one: every road 2 lanes
    "EVCorridor/Arterial-v2": [
        {**lanes, "action_mode": m, "actions": a}
        for lanes, m, a in itertools.product(
            ({}, {"arterial_lanes": (2,) * 6, "side_lanes": (2,)}), ("operator", "raw"), ACTIONS
        )
    ],
    # nothing to command: one and two lanes, the smallest and a large island, both action modes
    "EVCorridor/Roundabout-v3": [
        {"lanes": n, "island_radius_m": r, "action_mode": m, "actions": "all"}
        for n, r, m in itertools.product((1, 2), (0.0, 40.0), ("operator", "raw"))
    ],
    # the file's network and programs: the start of its hour (filling) and later on, both action modes, every
    # kind of action (signal commands only are a subset; `evcorridor soak --env` runs these at length)
    **{
        env_id: [
            {"window_offset_s": 0.0, "action_mode": "operator", "actions": "all"},
            {"window_offset_s": 400.0, "action_mode": "raw", "actions": "all"},
        ]
        for env_id in RESCO_IDS
    },
}
SIGNAL_OPERATOR_ACTIONS = 4  # operator actions 0-3 (none, hold, preempt, green wave) only touch signals


@dataclass
class SoakResult:
    """What a soak of one env found."""

    env_id: str
    episodes: int = 0
    steps: int = 0
    report: SafetyReport = field(default_factory=SafetyReport)
    exceptions: list[str] = field(default_factory=list)
    ev_entered: int = 0  # episodes in which the ambulance entered the network
    failed: list[int] = field(default_factory=list)  # episodes (index = seed) with a finding or an exception

    @property
    def findings(self) -> int:
        """Return safety findings plus exceptions raised by ``step()``."""
        return self.report.findings + len(self.exceptions)


def variant(env_id: str, index: int) -> dict[str, Any]:
    """Return the variant (lanes, action mode, which actions) of soak episode ``index`` of ``env_id``."""
    variants = VARIANTS[env_id]
    return variants[index % len(variants)]


def episode_config(env_id: str, index: int, horizon_s: float, warmup_s: float = 60.0) -> dict[str, Any]:
    """Return the env config of soak episode ``index`` of ``env_id``: maximum demand, its variant's
    lanes and action mode, the ambulance entering within the first 30 s (a RESCO scenario's later start no later
    than its hour, played faster, leaves room for the episode)."""
    v = {k: x for k, x in variant(env_id, index).items() if k != "actions"}
    if "window_offset_s" in v:  # (a RESCO scenario: later on, as late as the episode still fits in its hour)
        room = played_window_s(MAX_DEMAND[env_id]["demand_scale"]) - warmup_s - horizon_s
        v["window_offset_s"] = max(0.0, min(v["window_offset_s"], room))
    return {
        **MAX_DEMAND[env_id],
        **v,
        "horizon_s": horizon_s,
        "warmup_s": warmup_s,
        "ev_entry_time_s": (0.0, min(30.0, horizon_s / 2)),
    }


def random_action(env: gym.Env, signals_only: bool) -> Any:
    """Return a uniform random action of ``env`` (seeded by its action space), or one that only
    commands signals: phases without emergency lanes or rerouting."""
    a = env.action_space.sample()
    if not signals_only:
        return a
    u = env.unwrapped
    if isinstance(env.action_space, gym.spaces.MultiDiscrete):
        a = a.copy()
        a[u.n_junctions :] = 0
        if u.routable:
            a[-2] = u.ev_planned_turn()  # keep the plan
        return a
    if hasattr(u, "ev_plan"):
        return int(a) % SIGNAL_OPERATOR_ACTIONS
    return int(a) % u.n_phases


@dataclass
class CheckedEpisode:
    """One random-action episode under the safety monitor: its report, its steps, and what a step raised."""

    report: SafetyReport
    steps: int
    exception: str | None  # the traceback, with the step and the action, if a step raised
    ev_entered: bool


def checked_episode(env: gym.Env, seed: int, signals_only: bool = False) -> CheckedEpisode:
    """Return one episode of ``env`` (any evcorridor env, one of your own too) reset with ``seed``, with
    random actions from its action space seeded by ``seed`` (``signals_only``: see :func:`random_action`),
    every substep checked by a :class:`SafetyMonitor`. A step that raises ends the episode and is reported:
    an agent explores every action."""
    env.reset(seed=seed)
    env.action_space.seed(seed)
    monitor = SafetyMonitor.for_env(env)
    core = env.unwrapped.core
    monitor.start(core)
    steps, exception, done = 0, None, False
    while not done:
        action = random_action(env, signals_only)
        try:
            *_, terminated, truncated, _ = env.step(action)
        except Exception:
            exception = f"step {steps}: action {action!r}\n{traceback.format_exc()}"
            break
        steps += 1
        done = terminated or truncated
    return CheckedEpisode(monitor.finish(core), steps, exception, core.ev_in_network() or core.ev_done())


def soak_episode(
    env_id: str, index: int, seed: int, horizon_s: float, result: SoakResult, overrides: dict[str, Any] | None = None
) -> None:
    """Run soak episode ``index`` (random actions from ``seed``; ``overrides`` on top of its config) and
    add its findings to ``result``."""
    env = gym.make(env_id, config={**episode_config(env_id, index, horizon_s), **(overrides or {})})
    try:
        episode = checked_episode(env, seed, variant(env_id, index)["actions"] == "signals")
    finally:
        env.close()
    if episode.exception is not None:
        result.exceptions.append(f"episode {index} seed {seed} {episode.exception}")
    if episode.report.findings or episode.exception is not None:
        result.failed.append(seed)
    result.steps += episode.steps
    result.report.merge(episode.report)
    result.ev_entered += int(episode.ev_entered)
    result.episodes += 1


def soak(
    env_id: str,
    episodes: int,
    *,
    first_seed: int = 0,
    horizon_s: float = 300.0,
    overrides: dict[str, Any] | None = None,
    on_episode: Callable[[SoakResult], None] | None = None,
) -> SoakResult:
    """Return the findings of ``episodes`` random-action episodes of ``env_id``: episode ``i`` from
    ``first_seed`` on has variant ``i`` and seed ``i``, so ``soak(env_id, 1, first_seed=i)`` repeats it
    (``overrides`` on top of each episode's config)."""
    if env_id not in VARIANTS:
        raise ValueError(f"no soak set-up for {env_id!r}; known: {', '.join(VARIANTS)}")
    result = SoakResult(env_id)
    for i in range(first_seed, first_seed + episodes):
        soak_episode(env_id, i, i, horizon_s, result, overrides)
        if on_episode is not None:
            on_episode(result)
    return result
