"""Webster timing and the fixed-time controller's SB3 predict() contract."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import evcorridor  # noqa: F401
from evcorridor.controllers.fixed_time import FixedTimeController
from evcorridor.network.intersection import build_intersection
from evcorridor.scenario.config import IntersectionConfig
from evcorridor.sim.signal_timing import SATURATION_FLOW_VPH, approach_flows, webster_plan

ENV = "EVCorridor/Intersection-v2"
SHORT = {"horizon_s": 60, "warmup_s": 30, "ev_entry_time_s": (0.0, 20.0)}
PHASES_3 = build_intersection(IntersectionConfig(lanes=3)).phases  # the default plan with three lanes


def test_webster_formula_by_hand() -> None:
    cfg = IntersectionConfig(demand_vph=(900, 600, 900, 600), turn_ratios=(0.15, 0.7, 0.15))
    plan = webster_plan(cfg, PHASES_3)
    # NS through+right: lane 2 carries 900*0.7/2 through + 900*0.15 right = 450 veh/h
    y = [450 / SATURATION_FLOW_VPH, 135 / SATURATION_FLOW_VPH, 300 / SATURATION_FLOW_VPH, 90 / SATURATION_FLOW_VPH]
    np.testing.assert_allclose(plan.flow_ratios, y)
    lost = 4 * (cfg.yellow_s + cfg.all_red_s)
    c0 = (1.5 * lost + 5) / (1 - sum(y))
    assert plan.cycle_s == pytest.approx(c0)
    np.testing.assert_allclose(plan.green_s, (c0 - lost) * np.array(y) / sum(y))
    assert [plan.phase_at(t) for t in (0, plan.slot_s[0] - 0.01, plan.slot_s[0], plan.cycle_s)] == [0, 0, 1, 0]


def test_more_demand_longer_cycle() -> None:
    low = webster_plan(IntersectionConfig(demand_vph=(400, 300, 400, 300)), PHASES_3)
    high = webster_plan(IntersectionConfig(demand_vph=(1200, 900, 1200, 900)), PHASES_3)
    assert high.cycle_s > low.cycle_s


def test_predict_single_and_batch_shapes() -> None:
    env = gym.make(ENV, config=SHORT)
    ctrl = FixedTimeController.for_env(env)
    obs, _ = env.reset(seed=0)
    action, state = ctrl.predict(obs)
    assert np.ndim(action) == 0 and env.action_space.contains(int(action))
    batch = np.stack([obs, obs, obs])
    actions, state = ctrl.predict(batch, state=None, episode_start=np.array([True, True, True]))
    assert actions.shape == (3,) and state[0].shape == (3,)
    with pytest.raises(ValueError, match="expected"):
        ctrl.predict(obs[:-1])


def test_follows_the_plan_and_episode_start_resets_clock() -> None:
    env = gym.make(ENV, config=SHORT)
    ctrl = FixedTimeController.for_env(env)
    obs, _ = env.reset(seed=0)
    state = None
    start = np.array([True])
    seen = []
    for t in range(40):
        action, state = ctrl.predict(obs[None], state=state, episode_start=start)
        start = np.array([False])
        seen.append(int(action[0]))
        assert seen[-1] == ctrl.plan.phase_at(ctrl.offset_s + t)
    action, state = ctrl.predict(obs[None], state=state, episode_start=np.array([True]))
    assert int(action[0]) == ctrl.plan.phase_at(ctrl.offset_s)


def test_works_with_sb3_evaluate_policy() -> None:
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.vec_env import DummyVecEnv

    venv = DummyVecEnv([lambda: gym.make(ENV, config=SHORT)] * 2)
    ctrl = FixedTimeController.for_env(venv.envs[0])
    mean, std = evaluate_policy(ctrl, venv, n_eval_episodes=2, deterministic=True)
    assert np.isfinite(mean) and mean < 0


def test_approach_flows_carry_the_entry_demand_downstream_by_hand() -> None:
    # two approaches in a row: entry 0 feeds approach 1 with its through share; 1 leaves the network
    next_approach = np.array([[-1, 1, -1], [-1, -1, -1]])
    ratios = np.array([[0.2, 0.7, 0.1], [0.1, 0.8, 0.1]])
    flows = approach_flows(next_approach, np.array([0]), np.array([1000.0]), ratios)
    np.testing.assert_allclose(flows, [[200.0, 700.0, 100.0], [70.0, 560.0, 70.0]])


@pytest.mark.parametrize("env_id", ["EVCorridor/Corridor-v2", "EVCorridor/Grid-v2"])
def test_network_plan_is_coordinated_and_conserves_the_demand(env_id: str) -> None:
    env = gym.make(env_id, config={"action_mode": "raw"})
    obs, _ = env.reset(seed=0)
    u = env.unwrapped
    g, net = u.network.graph, u.network
    flows = u.expected_flows_vph()
    leaving = sum(flows[a, t] for a in range(flows.shape[0]) for t in range(3) if g.next_approach[a, t] < 0)
    entering = sum(flows[a].sum() for a in g.entry_approach)
    assert leaving == pytest.approx(entering)  # whatever enters leaves by some exit
    ctrl = FixedTimeController.for_env(env, record=True)
    assert len({round(p.cycle_s, 9) for p in ctrl.plans}) == 1  # one common cycle
    x = net.centres[:, 0]
    west = x == x.min()
    np.testing.assert_allclose(ctrl.offsets_s[west], 0.0)
    assert (ctrl.offsets_s[~west] < 0).all()  # downstream junctions run behind by the travel time
    for _ in range(30):
        action, _ = ctrl.predict(obs)
        assert env.action_space.contains(action)
        obs, *_ = env.step(action)
    assert {d.rule for d in ctrl.decisions} == {"plan"}


def test_network_fixed_time_refuses_the_operator_mode() -> None:
    env = gym.make("EVCorridor/Corridor-v2")
    with pytest.raises(ValueError, match="action_mode='raw'"):
        FixedTimeController.for_env(env)
