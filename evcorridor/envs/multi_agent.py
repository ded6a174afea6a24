"""PettingZoo ``ParallelEnv`` views of the multi-junction envs (and RESCO's scenarios): every signal is an agent.

An imported network's priority junctions are no agents unless they have emergency lanes to open: as in
RESCO, cologne8 has eight agents (its traffic lights) among its 43 junctions.

The view wraps the single-agent env built with ``action_mode="raw"`` and splits its
``MultiDiscrete`` action, its flat observation and its reward between the junctions.

>>> from evcorridor.envs.multi_agent import CorridorParallelEnv
>>> env = CorridorParallelEnv(config={"horizon_s": 20, "warmup_s": 10, "ev_entry_time_s": (0.0, 5.0)})
>>> observations, infos = env.reset(seed=0)
>>> actions = {agent: env.action_space(agent).sample() for agent in env.agents}
>>> observations, rewards, terminations, truncations, infos = env.step(actions)
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from pettingzoo import ParallelEnv

import evcorridor  # noqa: F401  (registers the gymnasium ids)
from evcorridor.envs.actions import check_discrete_action
from evcorridor.envs.metrics import weighted_reward, zero_rewards
from evcorridor.envs.network_env import KEEP_PLAN, NetworkEnv
from evcorridor.sim import kernel as K

# per-agent observation blocks, in order, and their size given (lanes n, phases P)
_AGENT_BLOCKS: tuple[str, ...] = (
    "lane_count",  # 4 n: rows of the junction's approaches (arm-major, lane 0 first)
    "lane_queue",  # 4 n
    "lane_occupancy",  # 4 n
    "phase",  # P: one-hot of the current phase
    "signal_state",  # 3: one-hot green / yellow / all-red
    "time_in_state",  # 1: seconds in the signal state / 60
    "emergency_lane",  # 4: emergency lane open, per approach
    "ev_detected",  # 4: ambulance detected, per approach
    "ev_distance",  # 4: its reported distance to the stop line / distance scale, per approach
    "ev_dispatched",  # 1: the ambulance is dispatched (waiting to enter or in the network)
    "ev_route",  # 4: approach still on its planned path
)


class SignalsParallelEnv(ParallelEnv):
    """Every signalized junction of a network env as one agent (PettingZoo Parallel API).

    ## Agents
    ``"junction_{j}"`` for every signalized junction ``j`` or one with emergency-lane sites
    (``agent_junctions``), junction ids as in the wrapped env (approach ``a`` ends at junction
    ``graph.approach_junction[a]``): an imported network's priority junctions keep their right of
    way and are no agents (cologne8: 8 agents, junctions 0, 11, 19, ...). A network without
    signals (the roundabout) has one agent per junction, each with nothing to command. All agents
    live for the whole episode; they are truncated together after ``horizon_s`` decisions, then
    ``agents`` is emptied.

    ## Action Space
    ``Discrete(P * 2)`` for a junction with emergency-lane sites, else ``Discrete(P)``, ``P`` the
    junction's own phase count (``junction_phases[j]``): ``action = phase + P * open``, where ``phase`` (0..P-1) is the phase the junction
    switches to (after its minimum green, through yellow and all-red) and ``open`` (0
    closed, 1 open) sets the emergency lanes of all the junction's own em-capable
    approaches (Corridor-v2: its E and W arterial approaches; Grid-v2: its four). The
    actuated default timing is off: every junction does what its agent requests. On the
    grid the ambulance's route is not an agent's business: its turn at the next junction
    stays the planned one and the traffic ahead of it is not rerouted.

    ## Observation Space
    ``Box(0, 1, float32)``: the agent's own slice of the wrapped env's observation, blocks
    in this order (sizes for ``n`` lanes per approach and ``P`` phases): lane count,
    queue and occupancy of the ``4 n`` lanes of its approaches (``4 n`` each), its phase
    one-hot (``P``), signal state one-hot (3), time in state (1), emergency lane state of
    its approaches (4), ambulance detected and distance on its approaches (4 + 4), the
    dispatch flag (1) and whether its approaches are on the ambulance's planned path (4).
    ``agent_obs_index[agent]`` holds the indices into the global observation;
    ``state()`` returns the global observation (``state_space``).

    ## Rewards
    With the wrapped env's weights ``w`` and its step components (``info["rewards"]``)::

        reward_j = -(w.ev_delay * ev_delay            # shared: the ambulance is everybody's business
                     + w.others_delay * others_delay / A   # A agents
                     + w.queue * queue_j              # halted vehicles on junction j's approaches
                     + w.switch * switch_j)           # 1 if junction j started a phase change

    Where every junction is an agent, ``queue_j`` and ``switch_j`` add up over the agents to the
    global ``queue`` and ``switch`` components, so ``sum_j reward_j = reward - (A - 1) * w.ev_delay
    * ev_delay``: the single-agent reward, except that the ambulance's delay is counted once per
    agent. Queues at junctions without an agent (an imported network's priority junctions) count in
    no agent's reward. The components of each agent are in ``infos[agent]["rewards"]``.

    ## Infos
    Every step ``infos[agent]`` holds ``rewards`` (the agent's components above),
    ``global_rewards`` and ``truth`` (the wrapped env's ``info["rewards"]`` and
    ``info["truth"]``); on the last step also ``metrics`` (the episode metrics, the same
    dict for every agent) and, with ``trip_records``, ``trips`` (the trip records).

    ## Reset options
    ``options={"config": {...}}`` changes the wrapped env's config for that episode only
    (``action_mode`` stays ``"raw"``); a change that would alter the agents' spaces (more
    junctions, lanes or phases) raises ``ConfigError``: make a new env for that. Other
    option keys are ignored with a warning (PettingZoo's API test passes arbitrary options).
    """

    metadata = {
        "render_modes": ["human", "rgb_array"],
        "render_fps": 10,
        "name": "evcorridor_signals_v0",
        "is_parallelizable": True,
    }

    def __init__(self, env_id: str, config: dict | None = None, render_mode: str | None = None) -> None:
        config = dict(config or {})
        _check_action_mode(config)
        self.env_id = env_id
        self.render_mode = render_mode
        self.env = gym.make(env_id, config={**config, "action_mode": "raw"}, render_mode=render_mode)
        self.network_env: NetworkEnv = self.env.unwrapped
        name = env_id.split("/")[-1].replace("-", "_").lower()
        self.metadata = {**self.metadata, "name": name, "render_fps": self.network_env.metadata["render_fps"]}
        self._setup()
        self.agents: list[str] = []
        self._global_obs: np.ndarray | None = None

    # ------------------------------------------------------------ layout
    def _setup(self) -> None:
        """(Re)build agents, spaces and index arrays from the wrapped env's layout."""
        base = self.network_env
        nj, g = base.n_junctions, base.network.graph
        self.n_junctions, self.n_phases = nj, base.n_phases
        self.junction_phases = base.junction_phases.copy()  # phases of each junction (its action's phase part)
        # raw action layout: J phases, one flag per em site, then (grid) turn and reroute
        self._raw_nvec = base.raw_action_nvec
        sites = base.emergency_lane_sites
        self._em_slots = [nj + np.flatnonzero(g.approach_junction[sites] == j) for j in range(nj)]
        commanded = [j for j in range(nj) if not g.junction_give_way[j] or self._em_slots[j].size]
        self.agent_junctions: tuple[int, ...] = tuple(commanded) if commanded else tuple(range(nj))
        self.possible_agents = [f"junction_{j}" for j in self.agent_junctions]
        self._agent_index = dict(zip(self.possible_agents, self.agent_junctions, strict=True))
        self._routable = base.routable
        # each agent sees its junction's entries of the global observation
        layout = base.layout
        if layout.size != base.observation_space.shape[0]:
            raise RuntimeError("observation layout of the wrapped env does not match its observation space")
        self.agent_obs_index: dict[str, np.ndarray] = {}
        # block widths of each agent's observation (junctions with fewer approaches or lanes see fewer rows)
        self.agent_obs_sizes: dict[str, dict[str, int]] = {}
        for agent, j in self._agent_index.items():
            parts = layout.junction_index(j)
            self.agent_obs_index[agent] = np.concatenate([parts[b] for b in _AGENT_BLOCKS])
            self.agent_obs_sizes[agent] = {b: len(parts[b]) for b in _AGENT_BLOCKS}
        self.observation_spaces = {
            agent: gym.spaces.Box(0.0, 1.0, shape=(len(self.agent_obs_index[agent]),), dtype=np.float32)
            for agent in self.possible_agents
        }
        self.action_spaces = {
            agent: gym.spaces.Discrete(int(self.junction_phases[j]) * (2 if self._em_slots[j].size else 1))
            for agent, j in self._agent_index.items()
        }
        self.state_space = base.observation_space
        self._own_approaches = [g.junction_approaches(j) for j in range(nj)]

    def junction_of(self, agent: str) -> int:
        """Return the id of ``agent``'s junction in the wrapped env (``"junction_11"`` -> 11)."""
        if agent not in self._agent_index:
            raise ValueError(f"unknown agent {agent!r}; the agents: {self.possible_agents}")
        return self._agent_index[agent]

    def observation_space(self, agent: str) -> gym.spaces.Box:
        """Return the agent's observation space (the same object on every call)."""
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> gym.spaces.Discrete:
        """Return the agent's action space (the same object on every call)."""
        return self.action_spaces[agent]

    # ------------------------------------------------------------ episode
    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        """Start a new episode; return (observations, infos) keyed by agent."""
        env_options = None
        if options:
            unknown = sorted(set(options) - {"config"})
            if unknown:
                gym.logger.warn(f"SignalsParallelEnv.reset: option(s) {unknown} ignored; valid: ['config']")
            if "config" in options:
                cfg = dict(options["config"] or {})
                _check_action_mode(cfg)
                env_options = {"config": {**cfg, "action_mode": "raw"}}
        obs, _info = self.env.reset(seed=seed, options=env_options)
        self.agents = list(self.possible_agents)
        self._global_obs = obs
        infos = {agent: {"rewards": zero_rewards()} for agent in self.agents}
        return self._split(obs), infos

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """Apply every live agent's action for one simulated second."""
        if not self.agents:
            raise RuntimeError("step() called after the episode ended; call reset()")
        raw = self.raw_action(actions)
        base = self.network_env
        state_before = base.core.signal_states()
        obs, _reward, terminated, truncated, info = self.env.step(raw)
        state_after = base.core.signal_states()
        # yellow lasts >= 2 s, so a junction starts at most one change per second
        switched = (state_before == K.GS_GREEN) & (state_after != K.GS_GREEN)
        self._global_obs = obs
        comps = info["rewards"]
        w = base.scenario.reward_weights
        n_agents = len(self.possible_agents)
        queues = base.approach_queues()
        rewards, infos = {}, {}
        for agent in self.agents:
            j = self._agent_index[agent]
            own = {
                "ev_delay": comps["ev_delay"],
                "others_delay": comps["others_delay"] / n_agents,
                "queue": float(queues[self._own_approaches[j]].sum()),
                "switch": float(switched[j]),
            }
            rewards[agent] = weighted_reward(own, w)
            agent_info = {"rewards": own, "global_rewards": comps, "truth": info["truth"]}
            for key in ("metrics", "trips"):
                if key in info:
                    agent_info[key] = info[key]
            infos[agent] = agent_info
        observations = self._split(obs)
        terminations = dict.fromkeys(self.agents, bool(terminated))
        truncations = dict.fromkeys(self.agents, bool(truncated))
        if terminated or truncated:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def raw_action(self, actions: dict[str, Any]) -> np.ndarray:
        """Return the base env's raw action for ``actions`` (one per live agent, checked), the plan kept."""
        if not isinstance(actions, dict):
            raise ValueError(f"actions must be a dict keyed by agent, got {type(actions).__name__}")
        unknown = sorted(set(actions) - set(self.agents), key=str)
        if unknown:
            raise ValueError(f"actions for unknown or finished agent(s) {unknown}; live agents: {self.agents}")
        missing = [agent for agent in self.agents if agent not in actions]
        if missing:
            raise ValueError(f"missing actions for agent(s) {missing}")
        raw = np.zeros(self._raw_nvec.shape[0], dtype=np.int64)
        for agent in self.agents:
            j = self._agent_index[agent]
            p = int(self.junction_phases[j])
            try:
                a = check_discrete_action(actions[agent], self.action_spaces[agent].n)
            except ValueError as err:
                raise ValueError(f"agent {agent!r}: {err}") from None
            raw[j] = a % p
            raw[self._em_slots[j]] = a // p
        if self._routable:
            raw[-2] = KEEP_PLAN  # no agent reroutes
            raw[-1] = 0
        return raw

    def _split(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        """Return each live agent's slice of the global observation (fresh arrays)."""
        return {agent: obs[self.agent_obs_index[agent]] for agent in self.agents}

    def state(self) -> np.ndarray:
        """Return the global observation (the wrapped env's, ``state_space``)."""
        if self._global_obs is None:
            raise RuntimeError("state() called before reset()")
        return self._global_obs.copy()

    # ------------------------------------------------------------ render
    def render(self) -> np.ndarray | None:
        """Return an RGB frame (``rgb_array``) or draw to a window (``human``)."""
        return self.env.render()

    def close(self) -> None:
        """Close the wrapped env (and its viewer)."""
        self.env.close()


def _check_action_mode(config: dict) -> None:
    mode = config.get("action_mode", "raw")
    if mode != "raw":
        raise ValueError(f"config field 'action_mode' = {mode!r}: the multi-agent view always uses 'raw'")


class CorridorParallelEnv(SignalsParallelEnv):
    """``EVCorridor/Corridor-v2`` with one agent per signal; see :class:`SignalsParallelEnv`."""

    def __init__(self, config: dict | None = None, render_mode: str | None = None) -> None:
        super().__init__("EVCorridor/Corridor-v2", config=config, render_mode=render_mode)


class GridParallelEnv(SignalsParallelEnv):
    """``EVCorridor/Grid-v2`` with one agent per signal; see :class:`SignalsParallelEnv`."""

    def __init__(self, config: dict | None = None, render_mode: str | None = None) -> None:
        super().__init__("EVCorridor/Grid-v2", config=config, render_mode=render_mode)


class ArterialParallelEnv(SignalsParallelEnv):
    """``EVCorridor/Arterial-v2`` with one agent per signal (T-junctions see their three approaches); see
    :class:`SignalsParallelEnv`."""

    def __init__(self, config: dict | None = None, render_mode: str | None = None) -> None:
        super().__init__("EVCorridor/Arterial-v2", config=config, render_mode=render_mode)


class RoundaboutParallelEnv(SignalsParallelEnv):
    """``EVCorridor/Roundabout-v3`` with one agent per give-way junction (where an arm meets the ring), each
    with ``Discrete(1)``: nothing to command, so that a multi-agent benchmark runs it beside the signals; see
    :class:`SignalsParallelEnv`."""

    def __init__(self, config: dict | None = None, render_mode: str | None = None) -> None:
        super().__init__("EVCorridor/Roundabout-v3", config=config, render_mode=render_mode)


class RescoParallelEnv(SignalsParallelEnv):
    """A RESCO scenario (``EVCorridor/RESCO-<scenario>-v0``, e.g. ``scenario="grid4x4"``) with one agent per traffic
    light (RESCO's agents) and per priority junction with emergency lanes to open (cologne3: five); see
    :class:`SignalsParallelEnv`."""

    def __init__(self, scenario: str, config: dict | None = None, render_mode: str | None = None) -> None:
        env_id = f"EVCorridor/RESCO-{scenario}-v0"
        if env_id not in evcorridor.RESCO_IDS:
            names = [i.split("-")[1] for i in evcorridor.RESCO_IDS]
            raise ValueError(f"unknown RESCO scenario {scenario!r}; the ones that import: {', '.join(names)}")
        super().__init__(env_id, config=config, render_mode=render_mode)


__all__ = [
    "ArterialParallelEnv",
    "CorridorParallelEnv",
    "GridParallelEnv",
    "RescoParallelEnv",
    "RoundaboutParallelEnv",
    "SignalsParallelEnv",
]
