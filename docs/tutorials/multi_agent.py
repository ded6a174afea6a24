"""Tutorial: the multi-agent view of Corridor-v2, one agent per signal (PettingZoo's Parallel API).

Run it from a source checkout: ``python docs/tutorials/multi_agent.py``. It needs PettingZoo (a
dependency of the package) and nothing else. ``EVCORRIDOR_TUTORIAL_SEEDS=3`` runs 3 seeds instead
of 20 (CI does that).
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable

import numpy as np

from evcorridor.controllers.fixed_time import FixedTimeController
from evcorridor.controllers.max_pressure import pressure_weights
from evcorridor.envs.multi_agent import CorridorParallelEnv
from evcorridor.envs.network_observation import TIME_SCALE_S
from evcorridor.evaluation.suite import load_suite
from evcorridor.leaderboard import stats

with warnings.catch_warnings():  # pettingzoo.test imports PettingZoo's own deprecated env-creation API
    warnings.simplefilter("ignore", DeprecationWarning)
    from pettingzoo.test import parallel_api_test
from pettingzoo.utils.conversions import parallel_to_aec

MIN_GREEN_S = 10.0  # keep a green at least this long before choosing again [s] (10, 15, 20, 30 tried on seeds 100-105)
THROUGH = 1  # turns: 0 left, 1 through, 2 right

Policy = Callable[[dict[str, np.ndarray]], dict[str, int]]  # observations by agent -> actions by agent


def blocks(env: CorridorParallelEnv, agent: str, obs: np.ndarray) -> dict[str, np.ndarray]:
    """Return ``agent``'s observation cut into its named blocks (lane_queue, phase, ev_detected, ...)."""
    sizes = env.agent_obs_sizes[agent]  # in observation order
    ends = np.cumsum(list(sizes.values()))
    return dict(zip(sizes, np.split(obs, ends[:-1]), strict=True))


class JunctionRule:
    """One agent: the ambulance's phase when its own detectors see the ambulance on an approach of its
    path, else (after a minimum green) the phase whose lanes hold the most halted vehicles. It reads
    nothing but its own observation; what it knows besides is its junction's fixed layout."""

    def __init__(self, env: CorridorParallelEnv, agent: str) -> None:
        self.env, self.agent = env, agent
        j = env.junction_of(agent)  # (an imported network's priority junctions have no agent)
        g = env.network_env.network.graph
        approaches = g.junction_approaches(j)  # in arm order N, E, S, W, as the observation's blocks
        self.n_phases = int(env.junction_phases[j])
        self.has_lanes = env.action_space(agent).n > self.n_phases  # emergency lanes it can open
        # which of its lanes each phase serves: max-pressure's W_in, cut to this junction's own rows
        w_in, _ = pressure_weights(g, g.approach_lanes)
        n_max = g.approach_lanes.shape[1]
        rows = [a * n_max + i for a in approaches for i in range(int(g.approach_n[a]))]
        self.serves = w_in[j, : self.n_phases][:, rows]  # [phases, own lanes]
        # the ambulance crosses the corridor straight on: its phase on an approach is the through one
        self.ev_phase = np.array([g.serving_phase(a, THROUGH) for a in approaches])

    def act(self, obs: np.ndarray) -> int:
        o = blocks(self.env, self.agent, obs)
        seen = (o["ev_detected"] > 0.5) & (o["ev_route"] > 0.5)  # a detection on its path, not elsewhere
        if o["ev_dispatched"][0] > 0.5 and seen.any():
            nearest = int(np.argmin(np.where(seen, o["ev_distance"], np.inf)))
            return int(self.ev_phase[nearest]) + self.n_phases * self.has_lanes  # and open its lanes
        phase = int(np.argmax(o["phase"][: self.n_phases]))
        if o["signal_state"][0] < 0.5 or o["time_in_state"][0] * TIME_SCALE_S < MIN_GREEN_S:
            return phase  # let the green run; during yellow and all-red the next phase is already set
        return int(np.argmax(self.serves @ o["lane_queue"]))


def independent_rules(env: CorridorParallelEnv) -> Policy:
    """Every agent on its own rule: no communication, no shared state."""
    agents = {agent: JunctionRule(env, agent) for agent in env.possible_agents}
    return lambda observations: {a: agents[a].act(obs) for a, obs in observations.items()}


def all_fixed_time(env: CorridorParallelEnv) -> Policy:
    """The coordinated Webster plan (the leaderboard's reference) as one action per agent. It is a
    centralized controller: it reads ``state()``, the global observation, and its ``raw`` action starts
    with every junction's phase; no emergency lane is opened (agent action = phase)."""
    plan = FixedTimeController.for_env(env.network_env)

    def policy(observations: dict[str, np.ndarray]) -> dict[str, int]:
        raw, _ = plan.predict(env.state())  # once per step: each call advances the plan's clock 1 s
        return {a: int(raw[env.junction_of(a)]) for a in observations}

    return policy


def run_episode(
    env: CorridorParallelEnv, make_policy: Callable[[CorridorParallelEnv], Policy], seed: int
) -> tuple[dict[str, float], dict[str, float], dict[str, float]]:
    """Return (each agent's episode return, each agent's phase changes, the episode metrics) from ``seed``."""
    observations, _infos = env.reset(seed=seed)
    policy = make_policy(env)  # a fresh policy per episode, after reset: nothing carries over
    returns = dict.fromkeys(env.possible_agents, 0.0)
    switches = dict.fromkeys(env.possible_agents, 0.0)
    while env.agents:  # emptied once the episode is truncated
        observations, rewards, _terminations, _truncations, infos = env.step(policy(observations))
        for agent, reward in rewards.items():
            returns[agent] += reward
            switches[agent] += infos[agent]["rewards"]["switch"]  # the agent's own reward component
    return returns, switches, infos[env.possible_agents[0]]["metrics"]  # the same metrics for every agent


def rollout(env: CorridorParallelEnv, policy: Policy, seed: int, steps: int) -> dict[str, np.ndarray]:
    """Collect ``steps`` steps as a centralized-training learner (MAPPO, QMIX, ...) stores them: per step
    every agent's observation with a one-hot of its id (one network shared by all agents), the global
    state for a centralized critic, and every agent's action and reward."""
    ids = np.eye(len(env.possible_agents), dtype=np.float32)
    observations, _ = env.reset(seed=seed)
    batch: dict[str, list] = {"obs": [], "state": [], "actions": [], "rewards": []}
    for _ in range(steps):
        actions = policy(observations)
        batch["obs"].append([np.concatenate([observations[a], ids[j]]) for j, a in enumerate(env.possible_agents)])
        batch["state"].append(env.state())  # before the step: the state the actions were chosen in
        observations, rewards, _, _, _ = env.step(actions)
        batch["actions"].append([actions[a] for a in env.possible_agents])
        batch["rewards"].append([rewards[a] for a in env.possible_agents])
    return {k: np.asarray(v) for k, v in batch.items()}


def main() -> None:
    n_seeds = int(os.environ.get("EVCORRIDOR_TUTORIAL_SEEDS", "20"))
    suite = load_suite("corridor")  # the track's medium demand and public seeds, as on the leaderboard
    config = suite.config("medium")

    # 1. The view: one agent per signal, each with its own slice of the observation and its own action
    #    (phase + n_phases * open: the phase it asks for, and its emergency lanes open or closed).
    env = CorridorParallelEnv(config=config)
    print("agents:", env.possible_agents)
    for agent in env.possible_agents:
        print(f"  {agent}: observation {env.observation_space(agent)}, action {env.action_space(agent)}")
    print("  observation blocks:", env.agent_obs_sizes[env.possible_agents[0]])
    print("state (the global observation):", env.state_space)

    # 2. PettingZoo's own API test (it passes a dummy reset option, which the env warns about and ignores)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r".*option\(s\) \['options'\] ignored")
        parallel_api_test(env, num_cycles=int(config["horizon_s"]) + 5)  # past the episode's end

    # 3. Independent per-junction rules against all-fixed-time, on the same seeds (paired by seed)
    seeds = suite.seeds[:n_seeds]
    policies = {"fixed-time (all agents)": all_fixed_time, "independent rules": independent_rules}
    runs = {name: [run_episode(env, make_policy, seed) for seed in seeds] for name, make_policy in policies.items()}
    metrics = {name: [m for _, _, m in episodes] for name, episodes in runs.items()}

    print(
        f"\nCorridor-v2, medium demand, {len(seeds)} seeds ({seeds[0]}-{seeds[-1]}): "
        "mean episode return / phase changes per agent"
    )
    print(f"  {'policy':26s}" + "".join(f"{a:>18s}" for a in env.possible_agents))
    for name, episodes in runs.items():
        cells = [
            f"{np.mean([r[a] for r, _, _ in episodes]):.1f} / {np.mean([s[a] for _, s, _ in episodes]):.1f}"
            for a in env.possible_agents
        ]
        print(f"  {name:26s}" + "".join(f"{c:>18s}" for c in cells))

    reference = "fixed-time (all agents)"
    print("\nepisode metrics: mean, and the difference to all-fixed-time paired by seed [95% interval]")
    for key, label in (("ev_response_time_s", "ambulance response [s]"), ("mean_delay_s", "mean delay [s/veh]")):
        ref = np.array([m[key] for m in metrics[reference]])
        x = np.array([m[key] for m in metrics["independent rules"]])
        line = f"  {label:24s} fixed-time {ref.mean():6.1f}   independent rules {x.mean():6.1f}"
        if len(seeds) > 1:  # an interval needs two seeds
            d = stats.paired_difference(x, ref)
            line += f"   difference {d.value:+6.1f} [{d.low:+.1f}, {d.high:+.1f}]"
        print(line)

    # 4. For a multi-agent learner: the arrays of centralized training, decentralized execution
    batch = rollout(env, independent_rules(env), seed=0, steps=32)
    print("\nrollout for a centralized critic:", {k: v.shape for k, v in batch.items()})
    env.close()

    # 5. Libraries built on PettingZoo's turn-based (AEC) API take the same env through its converter
    aec = parallel_to_aec(CorridorParallelEnv(config=config))
    aec.reset(seed=0)
    order = []
    for agent in aec.agent_iter(max_iter=len(aec.possible_agents)):  # one cycle: every agent acts once
        order.append(agent)
        aec.step(0)  # phase 0, lanes closed; the simulation steps once every agent has acted
    print("AEC view, one cycle:", order)
    aec.close()


if __name__ == "__main__":
    main()
