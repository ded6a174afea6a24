"""Tutorial: build your own corridor and demand, register it, check it, and run the baselines on it.

Run it from a source checkout: ``python docs/tutorials/custom_scenario.py``. It evaluates on 20
seeds per scenario (``EVCORRIDOR_TUTORIAL_SEEDS=3`` uses 3, as CI does) and writes one rendered
frame to ``EVCORRIDOR_TUTORIAL_OUT=DIR`` (default: a temporary folder).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Literal

import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np
from gymnasium.utils.env_checker import check_env
from pydantic import Field

import evcorridor  # noqa: F401 (registers the EVCorridor/* ids)
from evcorridor.controllers import registry
from evcorridor.envs.arterial import ArterialEnv
from evcorridor.errors import ConfigError
from evcorridor.evaluation.runner import evaluate
from evcorridor.leaderboard import stats
from evcorridor.network.spec import ARM_E, ARM_N, ARM_S, ARM_W
from evcorridor.safety.soak import checked_episode
from evcorridor.scenario.config import (
    ArterialConfig,
    LaneCount,
    Movement,
    Ratio,
    SideStreets,
    Spacing,
    Vph2000,
    Vph3000,
)

MY_ID = "MyCity/HarbourStreet-v0"
ARM_NAMES = {ARM_N: "N", ARM_E: "E", ARM_S: "S", ARM_W: "W"}


# 1. The scenario: the Arterial-v2 generator (network/arterial.py: config -> NetworkSpec) with our own
#    defaults. Harbour Street runs W-E through four signals: a four-arm junction, a T with its stem
#    to the S, a four-arm junction with wide side streets, a T with its stem to the N. A subclass of
#    the config keeps every field's validation; only the defaults are ours.
class HarbourStreetConfig(ArterialConfig):
    """Configuration of ``MyCity/HarbourStreet-v0``: Harbour Street, four signals W to E."""

    side_streets: tuple[SideStreets, ...] = Field(
        ("NS", "S", "NS", "N"), min_length=2, max_length=8, description="per junction W to E: 'NS', 'N' or 'S'"
    )
    spacing_m: tuple[Spacing, ...] = Field((300.0, 180.0, 260.0), min_length=1, description="per link [m]")
    # lanes per direction: the W entry, the three links, the E exit; a through lane drops at junction 2
    arterial_lanes: tuple[LaneCount, ...] = Field((3, 3, 3, 2, 2), min_length=3, description="W to E")
    side_lanes: tuple[LaneCount, ...] = Field((2, 2, 3, 2), min_length=1, description="per junction")
    # our own phase plans where the default would not do what the city does (an empty plan: the default)
    junction_phases: tuple[tuple[tuple[Movement, ...], ...], ...] = Field(
        (
            # j0: the arterial's lefts protected, then the narrow side streets one at a time
            (("ET", "ER", "WT", "WR"), ("EL", "WL"), ("NL", "NT", "NR"), ("SL", "ST", "SR")),
            # j1: the westbound left lags, its through runs on; then the stem
            (("WT", "WR", "ET"), ("EL", "ET"), ("SL", "SR")),
            # j2: the arterial one way at a time (the E approach's left shares a lane), wide side streets
            (("EL", "ET", "ER"), ("WL", "WT", "WR"), ("NT", "NR", "ST", "SR"), ("NL", "SL")),
            (),  # j3: the default (split phasing: its lefts share a lane)
        ),
        description="phase plan of every junction",
    )
    arterial_demand_vph: tuple[Vph3000, Vph3000] = Field((1100.0, 900.0), description="W and E entries [veh/h]")
    # every side entry W to E, N before S: j0 N, j0 S, j1 S, j2 N, j2 S, j3 N [veh/h]
    side_demand_vph: tuple[Vph2000, ...] = Field((300.0, 200.0, 350.0, 250.0, 250.0, 150.0), min_length=1)
    arterial_turn_ratios: tuple[Ratio, Ratio, Ratio] = Field((0.1, 0.8, 0.1), description="left, through, right")
    side_turn_ratios: tuple[Ratio, Ratio, Ratio] = Field((0.3, 0.4, 0.3), description="left, through, right")
    # the ambulance station is at the E end: it crosses the whole street westbound
    ev_origin: Literal["W", "E"] = Field("E", description="arterial end the ambulance enters")


class HarbourStreetEnv(ArterialEnv):
    """Harbour Street: Arterial-v2's generator, demand and ambulance trip, with our config's defaults."""

    config_class = HarbourStreetConfig


def describe(env: gym.Env) -> None:
    """Print the network the generator built: the spec is data (junctions, arms, lanes, phases)."""
    base = env.unwrapped
    spec = base.network.spec
    print(f"{MY_ID}: an {spec.name}, speed limit {spec.speed_limit_mps * 3.6:.0f} km/h")
    for j, jn in enumerate(spec.junctions):
        arms = ", ".join(
            f"{ARM_NAMES[a]} {jn.arms[a].lanes_in} in/{jn.arms[a].lanes_out} out"
            + (f" to j{jn.arms[a].to}" if jn.arms[a].to >= 0 else "")
            for a in jn.arm_ids
        )
        plan = " | ".join(" ".join(phase) for phase in base.network.phase_plans[j])
        print(f"  j{j} at x = {jn.x_m:5.0f} m: {arms}\n       phases: {plan}")
    flows = base.expected_flows_vph()  # veh/h per approach and turn, entry demand carried downstream
    print(f"  expected flow into the junctions: {flows.sum():.0f} veh/h over {len(flows)} approaches")


def safety_check(episodes: int) -> None:
    """Random actions at the largest demand the config allows, every substep checked (as tests/safety does)."""
    # both action modes, the whole action space and the signal commands only; the ambulance comes early
    variants = [("operator", False), ("raw", False), ("operator", True), ("raw", True)]
    config = {"arterial_demand_vph": (3000.0, 3000.0), "side_demand_vph": (2000.0,), "horizon_s": 120.0,
              "warmup_s": 60.0, "ev_entry_time_s": (0.0, 30.0)}  # fmt: skip
    crossings = 0
    for seed in range(episodes):
        mode, signals_only = variants[seed % len(variants)]
        env = gym.make(MY_ID, config={**config, "action_mode": mode})
        episode = checked_episode(env, seed, signals_only)  # every substep through the SafetyMonitor
        env.close()
        report = episode.report
        assert episode.exception is None, episode.exception
        assert report.findings == 0, report.summary()
        crossings += report.crossings
        print(f"  seed {seed} ({mode}, {'signals only' if signals_only else 'every action'}): no findings in "
              f"{report.crossings} junction crossings, {report.ev_crossings} of them the ambulance's")  # fmt: skip
    print(f"  {episodes} episodes, {crossings} crossings checked substep by substep: nothing found")


def compare(config: dict, seeds: list[int], label: str) -> None:
    """Run fixed-time, preemption and green-wave on the same seeds; print means and paired differences."""
    # fixed-time and preemption set every signal (raw actions), green-wave is an operator intervention;
    # the traffic of a seed is the same in both action modes, so the differences stay paired
    runs = {
        name: evaluate(MY_ID, registry.get(name).make, seeds, config={**config, "action_mode": mode})
        for name, mode in (("fixed-time", "raw"), ("preemption", "raw"), ("green-wave", "operator"))
    }

    def metric(name: str, key: str) -> np.ndarray:
        return np.array([r[key] for r in runs[name]])

    print(f"\n{label}, {len(seeds)} seeds: mean, and paired difference to fixed-time with its 95% interval")
    print(f"  {'fixed-time':11s} ambulance {metric('fixed-time', 'ev_response_time_s').mean():5.1f} s"
          f"{'':25s}everyone's delay {metric('fixed-time', 'mean_delay_s').mean():5.1f} s/veh")  # fmt: skip
    for name in ("preemption", "green-wave"):
        ev = stats.paired_difference(metric(name, "ev_response_time_s"), metric("fixed-time", "ev_response_time_s"))
        delay = stats.paired_difference(metric(name, "mean_delay_s"), metric("fixed-time", "mean_delay_s"))
        print(
            f"  {name:11s} ambulance {metric(name, 'ev_response_time_s').mean():5.1f} s "
            f"({ev.value:+5.1f} [{ev.low:+.1f}, {ev.high:+.1f}])   everyone's delay "
            f"{metric(name, 'mean_delay_s').mean():5.1f} s/veh ({delay.value:+5.1f} [{delay.low:+.1f}, {delay.high:+.1f}])"
        )  # fmt: skip


def main() -> None:
    # 2. Register it under our own id; gym.make(MY_ID, config={...}) then merges onto our defaults.
    gym.register(id=MY_ID, entry_point=HarbourStreetEnv)
    env = gym.make(MY_ID)
    describe(env)

    # 3. Check it: gymnasium's checker (spaces, seeding, determinism) on a short episode (its render
    #    check would open a window; step 4 renders offscreen) ...
    short = gym.make(MY_ID, config={"horizon_s": 40.0, "warmup_s": 30.0})
    check_env(short.unwrapped, skip_render_check=True)
    print("\ngymnasium check_env: passed")
    # ... and the safety checker on random actions at maximum demand
    safety_check(episodes=4)

    # 4. One frame, a minute after the warm-up: queues and signals as the viewer draws them.
    frame_env = gym.make(MY_ID, render_mode="rgb_array")
    frame_env.reset(seed=0)
    for _ in range(60):
        frame_env.step(0)  # operator action 0: no intervention, the actuated timing runs
    out = Path(os.environ.get("EVCORRIDOR_TUTORIAL_OUT") or tempfile.mkdtemp())
    out.mkdir(parents=True, exist_ok=True)
    frame = frame_env.render()
    plt.imsave(out / "harbour_street.png", frame)
    print(f"\nframe {frame.shape[1]}x{frame.shape[0]} written to {out / 'harbour_street.png'}")
    frame_env.close()

    # 5. The baselines on our street, as designed and with heavier side streets (a suite-like
    #    variation: the same id, other demand, made with gym.make(MY_ID, config={...})).
    n_seeds = int(os.environ.get("EVCORRIDOR_TUTORIAL_SEEDS", "20"))
    seeds = list(range(n_seeds))
    heavier = {"side_demand_vph": tuple(1.6 * v for v in HarbourStreetConfig().side_demand_vph)}
    varied = gym.make(MY_ID, config=heavier).unwrapped.scenario  # the given keys, our defaults for the rest
    print(f"\nheavier side streets: side_demand_vph {varied.side_demand_vph}, still {varied.side_streets}")
    compare({}, seeds, "as designed")
    compare(heavier, seeds, f"side streets x1.6 ({', '.join(f'{v:.0f}' for v in heavier['side_demand_vph'])} veh/h)")

    # 6. A wrong key or value is refused, naming the field (and the closest valid key).
    for bad in ({"side_demand": (500.0,)}, {"side_demand_vph": (500.0, 500.0)}):
        try:
            gym.make(MY_ID, config=bad)
        except ConfigError as exc:
            message = str(exc)
            print(f"\nConfigError: {message if len(message) < 160 else message[:160] + ' ...'}")


if __name__ == "__main__":
    main()
