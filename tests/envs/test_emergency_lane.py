"""The emergency lane never strands the ambulance, and opening it does not cost it time.

With the lane open, the cars in it pull aside and the ambulance passes them (the corridor).

Two policies on Intersection-v2 (perfect sensing, so they react when the ambulance really
appears), each with the lane opened on the ambulance's approach and with it closed:

- ``hold-ew``: the reproduction from the trust issue: fixed-time until the ambulance is
  detected, then east-west through green (phase 2) every step, with E's lane open (action
  10) or not (action 2) whichever approach the ambulance is on;
- ``preempt``: fixed-time until it is detected, then the phase serving its movement, with
  the emergency lane of its approach open or not.

The independent checker (``ev_stranded``) must never see the ambulance standing for 5 s
while a free lane beside it or a clear way through the empty junction exists.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from evcorridor.controllers.fixed_time import FixedTimeController
from evcorridor.safety import SafetyMonitor

ENV_ID = "EVCorridor/Intersection-v2"
SEEDS = range(6)


def run(seed: int, policy: str, open_lane: bool) -> tuple[dict, dict[str, int]]:
    """Return (episode metrics, checker findings) of one episode."""
    m, report = run_report(seed, policy, open_lane)
    found = {k: v for k, v in report.counts.items() if v}
    found.update({f"kernel {k}": v for k, v in report.kernel.items() if v})
    return m, found


def run_report(seed: int, policy: str, open_lane: bool):
    """Return (episode metrics, the checker's SafetyReport) of one episode."""
    env = gym.make(ENV_ID, config={"sensing": "perfect"})
    obs, _ = env.reset(seed=seed)
    u = env.unwrapped
    monitor = SafetyMonitor.for_env(env)
    monitor.start(u.core)
    fixed = FixedTimeController.for_env(env)
    p, phases = u.n_phases, u.network.phases
    seen, info = False, {}
    while "metrics" not in info:
        d = u.decode(obs)
        action = int(fixed.predict(obs)[0])
        seen = seen or bool(d.ev_detected.any())
        if seen and policy == "hold-ew":
            action = 2 + p * (2 if open_lane else 0)
        elif seen and policy == "preempt" and d.ev_approach >= 0:
            name = "NESW"[d.ev_approach] + "LTR"[d.ev_turn]
            action = next(i for i, ph in enumerate(phases) if name in ph) + p * (
                (d.ev_approach + 1) if open_lane else 0
            )
        obs, _, _, _, info = env.step(action)
    report = monitor.finish(u.core)
    env.close()
    return info["metrics"], report


def test_the_ambulance_passes_the_cars_pulled_aside_in_an_open_lane() -> None:
    passes = {
        flag: sum(run_report(seed, "preempt", flag)[1].corridor_passes for seed in SEEDS) for flag in (True, False)
    }
    assert passes[True] > 0 and passes[False] == 0, passes


@pytest.mark.parametrize("seed", [1, 4, 9])
def test_the_stranding_reproduction_completes(seed: int) -> None:
    # seed 1 stranded the ambulance for good behind a left-turner held in the opened lane
    m, found = run(seed, "hold-ew", open_lane=True)
    assert m["ev_completed"], m["ev_response_time_s"]
    assert not found, found


@pytest.mark.parametrize("open_lane", [True, False], ids=["lane-open", "lane-closed"])
@pytest.mark.parametrize("policy", ["hold-ew", "preempt"])
def test_never_stranded(policy: str, open_lane: bool) -> None:
    for seed in SEEDS:
        m, found = run(seed, policy, open_lane)
        assert m["ev_completed"], (seed, m["ev_response_time_s"])
        assert not found, (seed, found)


# Opening the lane changes other drivers' choices too (nobody may enter it, nobody changes lanes into
# the ambulance passing cars pulled aside), so the ambulance's run can differ a little even where
# the lane gives it nothing: at most one substep.
ONE_SUBSTEP_S = 0.2


@pytest.mark.slow
@pytest.mark.parametrize("policy", ["hold-ew", "preempt"])
def test_opening_the_lane_over_50_seeds(policy: str) -> None:
    runs = {flag: [run(seed, policy, flag) for seed in range(50)] for flag in (True, False)}
    for flag, results in runs.items():
        for seed, (m, found) in enumerate(results):
            assert m["ev_completed"] and not found, (flag, seed, found)
    opened = np.array([m["ev_response_time_s"] for m, _ in runs[True]])
    closed = np.array([m["ev_response_time_s"] for m, _ in runs[False]])
    diff = opened - closed
    print(
        f"\n{policy}: open {opened.mean():.2f} s, closed {closed.mean():.2f} s, paired difference {diff.mean():+.2f} s"
    )
    print(f"slower with the lane open on {int((diff > 1e-9).sum())} of 50 seeds, worst {diff.max():+.3f} s")
    # Measured (2026-12-15): hold-ew 2.01 s faster on average, slower on 1 of 50 seeds by 0.011 s;
    # preempt 4.92 s faster on average, slower on 3 of 50 by 0.00003, 0.011 and 0.191 s (another
    # driver's lane change a substep later changes whom the ambulance follows).
    assert diff.mean() < 0.0
    assert diff.max() <= ONE_SUBSTEP_S, (int(np.argmax(diff)), diff.max())
