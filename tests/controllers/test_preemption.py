"""Ambulance preemption: fires when the queue ahead of the ambulance needs the green now, not before."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from constructed import intersection_observation

import evcorridor  # noqa: F401  (registers the ids)
from evcorridor.controllers import preemption as P
from evcorridor.controllers.preemption import PreemptionController
from evcorridor.evaluation.runner import run_episode


def _env():
    env = gym.make("EVCorridor/Intersection-v1", config={"sensing": "perfect"})
    env.reset(seed=0)
    return env, env.unwrapped


def _obs(u, approach: int, turn: int, distance_m: float, queue: float, phase: int, t_state_s: float = 30.0):
    """The ambulance detected ``distance_m`` before the line of ``approach``, ``queue`` halted on every
    lane there; ``phase`` green for ``t_state_s``."""
    q = np.zeros((4, u.layout.n))
    q[approach] = queue
    return intersection_observation(u, queue=q, phase=phase, t_state_s=t_state_s, ev=(approach, turn, distance_m))


def _phase_of(u, name: str) -> int:
    return next(i for i, ph in enumerate(u.network.phases) if name in ph)


def test_it_preempts_when_the_queue_needs_the_green_now_and_not_before() -> None:
    env, u = _env()
    pc = PreemptionController.for_env(env)
    ew, ns = _phase_of(u, "ET"), _phase_of(u, "NT")
    speed = u.scenario.speed_limit_mps * u.scenario.ev_speed_factor
    queue = 5.0
    lead = P.STARTUP_LOST_S + queue * P.HEADWAY_S + u.scenario.yellow_s + u.scenario.all_red_s
    far = (lead + P.MARGIN_S + 3.0) * speed  # arrives 3 s after the latest moment to switch
    near = (lead + P.MARGIN_S - 1.0) * speed
    d_far, mode = pc.decide(_obs(u, 1, 1, far, queue, phase=ns), plan_phase=ns, mode=0)
    assert (d_far.rule, d_far.action, mode) == ("plan", ns, 0)
    d_near, mode = pc.decide(_obs(u, 1, 1, near, queue, phase=ns), plan_phase=ns, mode=0)
    assert d_near.rule == "preempt" and d_near.action == ew and mode == 1
    assert "5 queued" in d_near.reason and f"{near:.0f} m out on E" in d_near.reason


def test_it_opens_the_lane_when_the_queue_cannot_clear_in_time_and_keeps_it_open() -> None:
    env, u = _env()
    pc = PreemptionController.for_env(env)
    ew, ns = _phase_of(u, "ET"), _phase_of(u, "NT")
    d, mode = pc.decide(_obs(u, 1, 1, 40.0, 12.0, phase=ns), plan_phase=ns, mode=0)
    assert d.rule == "preempt+lane" and d.action == ew + u.n_phases * 2 and mode == 2
    assert "emergency lane open" in d.reason
    # the queue has cleared meanwhile: the lane stays open until the ambulance has passed
    d, mode = pc.decide(_obs(u, 1, 1, 20.0, 0.0, phase=ew), plan_phase=ns, mode=2)
    assert d.action == ew + u.n_phases * 2 and mode == 2


def test_it_recovers_to_the_plan_once_the_ambulance_is_gone() -> None:
    env, u = _env()
    pc = PreemptionController.for_env(env)
    ns = _phase_of(u, "NT")
    obs = _obs(u, 1, 1, 40.0, 0.0, phase=ns)
    u.layout.blocks(obs)["ev_detected"][:] = 0.0
    d, mode = pc.decide(obs, plan_phase=ns, mode=1)
    assert (d.rule, d.action, mode) == ("recover", ns, 0)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_it_beats_fixed_time_on_the_ambulance_and_records_why(seed: int) -> None:
    from evcorridor.controllers.fixed_time import FixedTimeController

    times = {}
    for name, make in (("fixed", FixedTimeController.for_env), ("preempt", PreemptionController.for_env)):
        env = gym.make("EVCorridor/Intersection-v1")
        controller = make(env, record=True) if name == "preempt" else make(env)
        times[name] = run_episode(env, controller, seed)["ev_response_time_s"]
        if name == "preempt":
            rules = {d.rule for d in controller.decisions}
            assert {"plan", "recover"} <= rules and rules & {"preempt", "preempt+lane"}
    assert times["preempt"] <= times["fixed"], times


def test_on_a_corridor_the_timed_green_wave_beats_its_max_pressure_base() -> None:
    from evcorridor.controllers.max_pressure import MaxPressureController
    from evcorridor.controllers.preemption import CorridorPreemptionController

    times: dict[str, list[float]] = {"base": [], "preempt": []}
    for seed in (0, 1):
        for name, make in (("base", MaxPressureController.for_env), ("preempt", CorridorPreemptionController.for_env)):
            env = gym.make("EVCorridor/Corridor-v1", config={"action_mode": "raw"})
            times[name].append(run_episode(env, make(env), seed)["ev_response_time_s"])
    # measured 2026-12-15: 80.8 -> 67.9 s and 102.8 -> 85.8 s
    assert all(p < b for p, b in zip(times["preempt"], times["base"], strict=True)), times


@pytest.mark.parametrize("env_id", ["EVCorridor/Corridor-v1", "EVCorridor/Grid-v1"])
def test_operator_preemption_beats_the_actuated_timing_on_the_ambulance(env_id: str) -> None:
    from evcorridor.controllers.actuated import ActuatedController
    from evcorridor.controllers.preemption import OperatorPreemptionController

    times: dict[str, float] = {}
    for name, make in (("actuated", ActuatedController.for_env), ("preempt", OperatorPreemptionController.for_env)):
        env = gym.make(env_id)
        controller = make(env, record=True) if name == "preempt" else make(env)
        times[name] = run_episode(env, controller, 0)["ev_response_time_s"]
        if name == "preempt":
            assert {"none", "green-wave"} <= {d.rule for d in controller.decisions}
    # measured 2026-12-15, seed 0: Corridor 81.0 -> 69.2 s, Grid 93.9 -> 76.8 s
    assert times["preempt"] < times["actuated"], times
