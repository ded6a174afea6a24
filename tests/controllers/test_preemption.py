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
    env = gym.make("EVCorridor/Intersection-v2", config={"sensing": "perfect"})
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
        env = gym.make("EVCorridor/Intersection-v2")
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
            env = gym.make("EVCorridor/Corridor-v2", config={"action_mode": "raw"})
            times[name].append(run_episode(env, make(env), seed)["ev_response_time_s"])
    # measured 2026-12-15: 80.8 -> 67.9 s and 102.8 -> 85.8 s
    assert all(p < b for p, b in zip(times["preempt"], times["base"], strict=True)), times


@pytest.mark.parametrize("env_id", ["EVCorridor/Corridor-v2", "EVCorridor/Grid-v2"])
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


PREEMPTING = {
    "EVCorridor/Intersection-v2": [("preemption", {})],
    "EVCorridor/Corridor-v2": [("preemption", {"action_mode": "raw"}), ("operator-preemption", {})],
    "EVCorridor/Grid-v2": [("preemption", {"action_mode": "raw"}), ("operator-preemption", {})],
    "EVCorridor/Arterial-v2": [("preemption", {"action_mode": "raw"}), ("operator-preemption", {})],
}
BASELINES = [("fixed-time", {"action_mode": "raw"}), ("actuated", {})]


@pytest.mark.slow
@pytest.mark.parametrize("env_id", sorted(PREEMPTING))
def test_preemption_beats_fixed_time_and_actuated_on_the_ambulance_on_every_env(env_id: str) -> None:
    from evcorridor.controllers import registry
    from evcorridor.evaluation.runner import evaluate
    from evcorridor.evaluation.statistics import summarize

    def times(name: str, config: dict) -> np.ndarray:
        if env_id.endswith("Intersection-v2"):
            config = {}  # one action space there
        runs = evaluate(env_id, registry.get(name).make, range(10), config=config)
        return np.array([m["ev_response_time_s"] for m in runs])

    base = {name: times(name, config) for name, config in BASELINES}
    for name, config in PREEMPTING[env_id]:
        mine = times(name, config)
        for against, theirs in base.items():
            paired = summarize(mine - theirs)
            # measured 2026-12-15, seeds 0-9: -8.1 to -26.3 s, every 95% CI upper bound at -4.4 s or below;
            # over seeds 0-19 (2026-12-15): preemption on Grid-v2 -24.7 s vs fixed-time, on Arterial-v2 -39.9 s
            assert paired.high < 0.0, (name, against, paired)


def test_grid_reroute_fires_when_the_planned_link_is_queued_and_stays_silent_otherwise() -> None:
    from evcorridor.controllers.preemption import TURN_LOCK_M, OperatorPreemptionController

    env = gym.make("EVCorridor/Grid-v2")
    obs, _ = env.reset(seed=0)
    u = env.unwrapped
    g = u.network.graph
    ctrl = OperatorPreemptionController.for_env(env, record=True, reroute=True)
    a, turn = u.ev_plan[0]
    b = int(g.next_approach[a, turn])

    def observation(dist_m: float, queued: bool) -> np.ndarray:
        o = np.zeros(obs.shape, dtype=np.float64)  # (blocks() views a float64 observation in place)
        blocks = u.layout.blocks(o)
        blocks["ev_dispatched"][:] = 1.0
        blocks["ev_route"].reshape(-1)[[approach for approach, _ in u.ev_plan]] = 1.0
        blocks["ev_detected"].reshape(-1)[a] = 1.0
        blocks["ev_distance"].reshape(-1)[a] = dist_m / u.layout.ev_distance_scale_m
        if queued:
            blocks["lane_queue"].reshape(-1, u.network.n)[b] = 1.0  # every lane of the next link full, halted
        return o

    d, _ = ctrl.decide(observation(100.0, queued=True), active=True)
    assert d.rule == "reroute" and f"approach {b}" in d.reason
    assert ctrl.decide(observation(100.0, queued=False), active=True)[0].rule != "reroute"  # the plan is shortest
    assert ctrl.decide(observation(TURN_LOCK_M - 5.0, queued=True), active=True)[0].rule != "reroute"  # turn fixed
