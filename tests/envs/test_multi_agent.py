"""PettingZoo Parallel view of the multi-junction envs: API, action and observation split, rewards."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
with warnings.catch_warnings():  # pettingzoo.test imports its own deprecated env-creation API
    warnings.simplefilter("ignore", DeprecationWarning)
    from pettingzoo.test import parallel_api_test

import evcorridor  # noqa: E402
from evcorridor.envs.multi_agent import (  # noqa: E402
    ArterialParallelEnv,
    CorridorParallelEnv,
    GridParallelEnv,
    RescoParallelEnv,
    RoundaboutParallelEnv,
)
from evcorridor.envs.network_env import KEEP_PLAN  # noqa: E402
from evcorridor.scenario.config import ConfigError  # noqa: E402
from evcorridor.sim import kernel as K  # noqa: E402

SHORT = {"horizon_s": 40, "warmup_s": 20, "ev_entry_time_s": (0.0, 10.0)}
SMALL_GRID = {**SHORT, "rows": 2, "cols": 2}


def _corridor(**extra):
    return CorridorParallelEnv(config={**SHORT, **extra})


def _grid(**extra):
    return GridParallelEnv(config={**SMALL_GRID, **extra})


def _arterial(**extra):
    return ArterialParallelEnv(config={**SHORT, **extra})


def _roundabout(**extra):
    return RoundaboutParallelEnv(config={**SHORT, "lanes": 2, **extra})


def _resco(scenario: str):
    return lambda **extra: RescoParallelEnv(scenario, config={**SHORT, **extra})


MAKERS = {
    "corridor": _corridor,
    "grid": _grid,
    "arterial": _arterial,
    "roundabout": _roundabout,
    "resco-cologne1": _resco("cologne1"),
    "resco-grid4x4": _resco("grid4x4"),
    "resco-cologne8": _resco("cologne8"),  # (43 junctions, 8 of them signals: the agents)
}


def _api_test(env, num_cycles: int) -> None:
    # any warning of the API test is a failure; only our note on its dummy reset option is expected
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=r".*option\(s\) \['options'\] ignored")
        parallel_api_test(env, num_cycles=num_cycles)


@pytest.mark.parametrize("kind", MAKERS)
def test_parallel_api(kind: str) -> None:
    env = MAKERS[kind]()
    _api_test(env, num_cycles=SHORT["horizon_s"] + 5)  # reaches the truncation
    assert env.agents == []
    env.close()


@pytest.mark.slow  # (every imported network: about 12 s)
@pytest.mark.parametrize("env_id", evcorridor.RESCO_IDS)
def test_parallel_api_on_every_resco_scenario(env_id: str) -> None:
    env = RescoParallelEnv(env_id.split("-")[1], config=SHORT)
    g = env.network_env.network.graph
    # its agents: every light, and every priority junction with an emergency lane to open
    sites = g.approach_junction[env.network_env.emergency_lane_sites]
    assert set(env.agent_junctions) == {j for j in range(env.n_junctions) if not g.junction_give_way[j]} | set(sites)
    _api_test(env, num_cycles=SHORT["horizon_s"] + 5)
    env.close()


def test_parallel_api_default_corridor() -> None:
    env = CorridorParallelEnv()
    assert env.possible_agents == [f"junction_{j}" for j in range(env.network_env.n_junctions)]
    _api_test(env, num_cycles=int(env.network_env.scenario.horizon_s) + 5)


def test_spaces_and_layout() -> None:
    env = _corridor()
    base = env.network_env
    n, p = base.network.n, base.n_phases
    for agent in env.possible_agents:
        assert env.action_space(agent).n == 2 * p
        assert env.observation_space(agent).shape == (12 * n + p + 21,)
        assert env.observation_space(agent).dtype == np.float32
    assert env.state_space is base.observation_space
    with pytest.raises(ValueError, match="action_mode"):
        CorridorParallelEnv(config={**SHORT, "action_mode": "operator"})


def _global_blocks(env, obs: np.ndarray) -> dict[str, np.ndarray]:
    out, i = {}, 0
    for name, size in env.network_env.layout.sizes.items():
        out[name] = obs[i : i + size]
        i += size
    return out


def _expected_slice(env, obs: np.ndarray, j: int) -> np.ndarray:
    b = _global_blocks(env, obs)
    g, p = env.network_env.network.graph, env.network_env.n_phases
    own = np.flatnonzero(g.approach_junction == j)  # its approaches: consecutive ids
    rows = g.approach_row_start()
    lanes = slice(rows[own[0]], rows[own[-1] + 1])
    apps = slice(own[0], own[-1] + 1)
    return np.concatenate(
        [
            b["lane_count"][lanes],
            b["lane_queue"][lanes],
            b["lane_occupancy"][lanes],
            b["phase"][j * p : (j + 1) * p],
            b["signal_state"][3 * j : 3 * j + 3],
            b["time_in_state"][j : j + 1],
            b["emergency_lane"][apps],
            b["ev_detected"][apps],
            b["ev_distance"][apps],
            b["ev_dispatched"],
            b["ev_route"][apps],
        ]
    )


@pytest.mark.parametrize("kind", MAKERS)
def test_observation_is_the_agents_slice(kind: str) -> None:
    env = MAKERS[kind]()
    obs, infos = env.reset(seed=1)
    assert set(infos) == set(env.agents)
    rng = np.random.default_rng(0)
    for _ in range(25):
        state = env.state()
        assert env.state_space.contains(state)
        for j, agent in zip(env.agent_junctions, env.possible_agents, strict=True):
            np.testing.assert_array_equal(obs[agent], _expected_slice(env, state, j))
            assert env.observation_space(agent).contains(obs[agent])
        actions = {a: int(rng.integers(env.action_space(a).n)) for a in env.agents}
        obs, *_ = env.step(actions)
    # the slices see something: the signal one-hots are set, lanes are not all empty
    rows = {agent: env.agent_obs_sizes[agent]["lane_count"] for agent in obs}
    assert all(o[rows[a] * 3 :].sum() >= 2 for a, o in obs.items())
    assert sum(o[: rows[a]].sum() for a, o in obs.items()) > 0


def test_agent_action_sets_only_its_junction() -> None:
    env = _corridor()
    env.reset(seed=2)
    core = env.network_env.core
    p = env.n_phases
    target = np.zeros(env.n_junctions, dtype=np.int64)
    target[1] = 2
    actions = {agent: int(target[j]) for j, agent in enumerate(env.agents)}
    actions["junction_1"] = 2 + p  # phase 2, open its emergency lanes
    for _ in range(20):  # min green + yellow + all-red, with margin
        env.step(actions)
        np.testing.assert_array_equal(core.sig_i[:, K.G_REQ], target)
    np.testing.assert_array_equal(core.sig_i[:, K.G_PHASE], target)
    assert (core.sig_i[:, K.G_STATE] == K.GS_GREEN).all()
    open_ = env.network_env.core.em_approach_open
    assert set(np.flatnonzero(open_).tolist()) == {4 + 1, 4 + 3}  # junction 1's E and W approaches
    # and closing them again
    actions["junction_1"] = 2
    env.step(actions)
    assert not env.network_env.core.em_approach_open.any()


def test_grid_agents_leave_the_ambulance_route_alone() -> None:
    env = _grid()
    env.reset(seed=3)
    base = env.network_env
    plan = base.ev_plan
    rng = np.random.default_rng(3)
    done = False
    while not done:
        actions = {a: int(rng.integers(env.action_space(a).n)) for a in env.agents}
        raw = env.raw_action(actions)
        assert raw[-2] == KEEP_PLAN and raw[-1] == 0  # the plan stands, no rerouting
        _, _, _, trunc, _ = env.step(actions)
        done = all(trunc.values())
    assert base.ev_plan == plan


@pytest.mark.parametrize("kind", MAKERS)
def test_rewards_add_up(kind: str) -> None:
    env = MAKERS[kind]()
    env.reset(seed=4)
    base = env.network_env
    w = base.scenario.reward_weights
    n_agents = len(env.possible_agents)
    everyone = n_agents == env.n_junctions
    own = np.isin(base.network.graph.approach_junction, env.agent_junctions)  # the agents' approaches
    rng = np.random.default_rng(4)
    switches = 0.0
    done = False
    while not done:
        actions = {a: int(rng.integers(env.action_space(a).n)) for a in env.agents}
        _, rewards, terms, truncs, infos = env.step(actions)
        g = infos["junction_0"]["global_rewards"]
        queue = sum(i["rewards"]["queue"] for i in infos.values())
        assert queue == pytest.approx(float(base.approach_queues()[own].sum()))
        assert sum(i["rewards"]["switch"] for i in infos.values()) == pytest.approx(g["switch"])
        if everyone:
            assert queue == pytest.approx(g["queue"])
        single = -(
            w.ev_delay * g["ev_delay"] + w.others_delay * g["others_delay"] + w.queue * queue + w.switch * g["switch"]
        )
        assert sum(rewards.values()) == pytest.approx(single - (n_agents - 1) * w.ev_delay * g["ev_delay"])
        switches += g["switch"]
        done = all(truncs.values())
        assert not any(terms.values())
    assert switches > 0 or kind == "roundabout"  # random phases do switch (a roundabout has none)
    assert all("metrics" in i for i in infos.values())
    assert infos["junction_0"]["metrics"]["collisions"] == 0


def _rollout(env, seed: int) -> tuple[list[dict], list[dict], dict]:
    obs, _ = env.reset(seed=seed)
    for agent in env.possible_agents:
        env.action_space(agent).seed(seed + int(agent.split("_")[1]))
    trace, rewards, infos = [obs], [], {}
    while env.agents:
        actions = {a: env.action_space(a).sample() for a in env.agents}
        obs, rew, _, _, infos = env.step(actions)
        trace.append(obs)
        rewards.append(rew)
    return trace, rewards, infos


@pytest.mark.parametrize("kind", MAKERS)
def test_seeded_determinism(kind: str) -> None:
    trace_a, rew_a, info_a = _rollout(MAKERS[kind](), seed=5)
    trace_b, rew_b, info_b = _rollout(MAKERS[kind](), seed=5)
    assert len(trace_a) == len(trace_b) == SHORT["horizon_s"] + 1
    for oa, ob in zip(trace_a, trace_b, strict=True):
        assert oa.keys() == ob.keys()
        for agent in oa:
            np.testing.assert_array_equal(oa[agent], ob[agent])
    assert rew_a == rew_b
    assert info_a["junction_0"]["metrics"] == info_b["junction_0"]["metrics"]
    trace_c, _, _ = _rollout(MAKERS[kind](), seed=6)
    assert any(not np.array_equal(trace_a[k]["junction_0"], trace_c[k]["junction_0"]) for k in range(5))


@pytest.mark.parametrize("kind", MAKERS)
def test_bad_action_names_the_agent(kind: str) -> None:
    env = MAKERS[kind]()
    env.reset(seed=0)
    good = {a: 0 for a in env.agents}
    last = env.agents[-1]  # (a one-light scenario has junction_0 only)
    n = env.action_space(last).n
    for bad in (n, -1, 1.5, None):
        with pytest.raises(ValueError, match=rf"agent '{last}': invalid action"):
            env.step({**good, last: bad})
    with pytest.raises(ValueError, match=rf"missing actions for agent\(s\) \['{last}'\]"):
        env.step({a: 0 for a in env.agents if a != last})
    with pytest.raises(ValueError, match="unknown or finished agent"):
        env.step({**good, "junction_99": 0})
    env.step(good)  # the env is still usable


def test_agents_are_the_junctions_with_something_to_command() -> None:
    env = RescoParallelEnv("cologne8", config=SHORT)
    g = env.network_env.network.graph
    signals = [j for j in range(env.n_junctions) if not g.junction_give_way[j]]
    assert env.n_junctions == 43 and len(signals) == 8  # RESCO's cologne8: eight agents
    assert env.agent_junctions == tuple(signals)
    assert env.possible_agents == [f"junction_{j}" for j in signals]
    env.reset(seed=0)
    raw = env.raw_action({a: env.action_space(a).n - 1 for a in env.agents})
    assert (raw[: env.n_junctions][g.junction_give_way] == 0).all()  # (a priority junction's one "phase")
    # a network without signals keeps one agent per junction, nothing to command
    roundabout = _roundabout()
    assert roundabout.agent_junctions == tuple(range(roundabout.n_junctions))
    assert {roundabout.action_space(a).n for a in roundabout.possible_agents} == {1}


def test_step_after_end_raises() -> None:
    env = _corridor()
    _rollout(env, seed=0)
    assert env.agents == []
    with pytest.raises(RuntimeError, match="reset"):
        env.step({})


def test_reset_config_option_is_for_one_episode_and_keeps_the_spaces() -> None:
    env = _corridor()
    env.reset(seed=0, options={"config": {"side_demand_vph": [0.0]}})
    assert env.network_env.scenario.side_demand_vph == (0.0,)
    assert env.network_env.scenario.action_mode == "raw"
    env.reset(seed=0)
    assert env.network_env.scenario.side_demand_vph == (250.0,)
    with pytest.raises(ConfigError, match="'junctions'"):
        env.reset(seed=0, options={"config": {"junctions": 3}})
    assert env.possible_agents == [f"junction_{j}" for j in range(4)]
    with pytest.raises(ValueError, match="action_mode"):
        env.reset(options={"config": {"action_mode": "operator"}})


def test_render_rgb_array() -> None:
    env = CorridorParallelEnv(config=SHORT, render_mode="rgb_array")
    env.reset(seed=0)
    env.step({a: 0 for a in env.agents})
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
    env.close()
