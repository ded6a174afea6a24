"""Speed measurements for ``evcorridor bench``: core vehicle updates/s, env steps/s,
and stock highway-env's intersection-v0 measured in the same process for the ratio.

Figures are wall-clock rates on this machine; quote the ratios, which are measured
side by side in one run.

>>> result = bench_env("EVCorridor/Roundabout-v3", seconds=0.05)  # a short measurement
>>> result.env_id, result.sim_seconds_per_step, result.steps_per_s > 0
('EVCorridor/Roundabout-v3', 1.0, True)
>>> CORE_SIZES  # the traffic sizes ``evcorridor bench`` measures the core at [vehicles]
(50, 200, 500, 1000, 2000)
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from evcorridor.network.intersection import build_intersection
from evcorridor.scenario.config import IntersectionConfig
from evcorridor.sim import kernel as K
from evcorridor.sim.core import CoreSettings, TrafficCore
from evcorridor.sim.demand import poisson_arrivals
from evcorridor.sim.params import PRESETS

CORE_SIZES: tuple[int, ...] = (50, 200, 500, 1000, 2000)


@dataclass(frozen=True)
class CoreResult:
    """Core throughput at one traffic size."""

    target_vehicles: int
    mean_vehicles: float
    vehicle_updates_per_s: float


@dataclass(frozen=True)
class EnvResult:
    """Env speed with a controller acting every step."""

    env_id: str
    steps_per_s: float
    mean_vehicles: float
    sim_seconds_per_step: float


def _loaded_core(target: int, seed: int) -> TrafficCore:
    # Two lanes per road for small sizes, four for large ones; approach length and
    # oversaturating demand chosen so that queues hold about ``target`` vehicles.
    lanes = 2 if target <= 100 else 4
    length = float(np.clip(target * 9.0 / (4 * lanes), 50.0, 2000.0))
    cfg = IntersectionConfig(
        lanes=lanes, approach_length_m=length, exit_length_m=min(length, 1000.0), demand_vph=(2400.0,) * 4
    )
    net = build_intersection(cfg)
    core = TrafficCore(net.graph, PRESETS["urban"], CoreSettings(dt=cfg.dt))
    arrivals = poisson_arrivals(
        np.random.default_rng(seed), np.array(cfg.demand_vph), np.array(cfg.turn_ratios), 100000.0
    )
    core.reset(arrivals, ev_time=np.inf, ev_approach=0, ev_turn=1)
    return core


def bench_core(target: int, *, seconds: float = 1.0, seed: int = 0) -> CoreResult:
    """Return vehicle updates per second of the core near ``target`` vehicles."""
    core = _loaded_core(target, seed)
    phase_s = 20
    t = 0
    while core.n_vehicles < target and t < 3000:
        core.request_phase(0, (t // phase_s) % 4)
        core.advance(1.0)
        t += 1
    updates, counted, wall = 0.0, 0, 0.0
    while wall < seconds:
        core.request_phase(0, (t // phase_s) % 4)
        n = core.si[K.SI_N]
        t0 = time.perf_counter()
        core.advance(1.0)
        wall += time.perf_counter() - t0
        updates += n * round(1.0 / core.settings.dt)
        counted += 1
        t += 1
    return CoreResult(target, updates / counted / round(1.0 / core.settings.dt), updates / wall)


def bench_env(env_id: str, *, seconds: float = 2.0, seed: int = 0) -> EnvResult:
    """Return steps per second of ``env_id`` (default config) under its baseline controller."""
    from evcorridor.controllers import baseline_for

    env = gym.make(env_id)
    controller = baseline_for(env)
    obs, _ = env.reset(seed=seed)
    base = env.unwrapped
    steps, vehicles, wall = 0, 0.0, 0.0
    state = None
    while wall < seconds:
        t0 = time.perf_counter()
        action, state = controller.predict(obs, state=state)
        obs, _, term, trunc, _ = env.step(action)
        wall += time.perf_counter() - t0
        vehicles += base.core.si[K.SI_N]
        steps += 1
        if term or trunc:
            obs, _ = env.reset()
            state = None
    return EnvResult(env_id, steps / wall, vehicles / steps, 1.0)


def bench_highway_env_intersection(*, seconds: float = 3.0, seed: int = 0) -> EnvResult:
    """Return steps per second of stock highway-env ``intersection-v0`` (random actions)."""
    import warnings

    import highway_env  # noqa: F401  (registers highway-env's ids)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # "intersection-v0 is out of date": measured as asked
        env = gym.make("intersection-v0")
    obs, _ = env.reset(seed=seed)
    base = env.unwrapped
    sim_s = 1.0 / base.config["policy_frequency"]
    steps, vehicles, wall = 0, 0.0, 0.0
    while wall < seconds:
        t0 = time.perf_counter()
        obs, _, term, trunc, _ = env.step(env.action_space.sample())
        wall += time.perf_counter() - t0
        vehicles += len(base.road.vehicles)
        steps += 1
        if term or trunc:
            obs, _ = env.reset()
    return EnvResult("intersection-v0 (highway-env)", steps / wall, vehicles / steps, sim_s)
