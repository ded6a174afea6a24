"""``EVCorridor/Roundabout-v3``: a four-arm roundabout (give way at entry) with the intersection's demand."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from evcorridor.envs.network_env import NetworkEnv
from evcorridor.network.build import GIVE_WAY_CURB_M
from evcorridor.network.roundabout import HCM_ENTRY_CAPACITY, hcm_headways_s, roundabout_routes, roundabout_spec
from evcorridor.network.spec import NetworkSpec
from evcorridor.scenario.config import APPROACHES, TURNS, RoundaboutConfig
from evcorridor.sim.demand import ArrivalSchedule, poisson_arrivals

# the default critical headway per lane count: HCM 6th ed.'s, behind its entry capacity model (4.98 s, 4.54 s)
HCM_CRITICAL_HEADWAY_S = {lanes: round(hcm_headways_s(lanes)[0], 2) for lanes in HCM_ENTRY_CAPACITY}


class RoundaboutEnv(NetworkEnv):
    """A roundabout of one or two lanes fed exactly like Intersection-v2: the give-way alternative to signals.

    ## Description
    Four arms N, E, S, W meet a ring that traffic drives anticlockwise. Each arm joins the ring at a
    give-way junction: circulating traffic has priority; an entering driver standing at its line
    waits for a lag of at least ``critical_headway_s`` (HCM 6th ed.'s by default) before the next
    circulating vehicle reaches the point where its path meets the ring (one still rolling up needs
    that lag from the moment it would stand there), judged at that vehicle's speed (and 1 s less
    should it speed up), never goes in front of one that could not stop, and merges in front of it
    (who is behind keeps its distance by car following).
    No one follows a signal; the follow-up headway comes out of the car-following model. With
    ``lanes=2`` entries, ring and exits have two lanes, lane to lane, and the ring's outer lane always
    leaves at the next arm (a spiral: nobody crosses another lane); who goes on round enters in the
    inner lane (lane choice looks one junction ahead), and both entry lanes give way to it.
    The ambulance gives way like everyone else (a roundabout has nothing to preempt). Demand is the
    intersection's: ``demand_vph`` per arm and ``turn_ratios`` (left: three quarters round, through:
    half, right: a quarter), and with the same seed the arrival times, turns and drivers are exactly
    those of Intersection-v2 with the same demand (so is the ambulance: approach, turn, entry time).

    ## Action Space
    ``Discrete(1)`` (``action_mode="raw"``: ``MultiDiscrete([1, 1, 1, 1])``): a roundabout has no
    signal and no emergency lane to command. It is the uncontrolled reference a city compares its
    signalized junction with, controller for controller, on the same seeds.

    ## Observation Space
    As Corridor-v2: per approach lane detector readings (the four entries and the four ring
    segments), the phase one-hot of each node (one "phase"), ambulance detections, dispatch flag,
    planned path.

    ## Rewards
    As Intersection-v2: ``info["rewards"]`` holds ``ev_delay``, ``others_delay``, ``queue``,
    ``switch``; ``reward = -sum(w_k * r_k)``.

    ## Starting State
    ``warmup_s`` of traffic.

    ## Episode End
    Truncated after ``horizon_s`` decisions; metrics as Corridor-v2 (per-node figures, node ``a``
    where arm ``a`` joins the ring).

    ## Arguments
    ``config`` keys: :class:`evcorridor.scenario.config.RoundaboutConfig`.

    ## Version History
    - v1: initial release (0.3.0).
    - v2: default reward weights priced like the leaderboard's score (ambulance delay 20, queue 0);
      dynamics unchanged, the v1 id keeps v1's weights (CHANGELOG 0.4.0).
    - v3: an entrant standing at its line needs the critical headway exactly (v2 added its start-up
      to the line on top, so it needed about 1 s more, and looked again as it started); the
      two-lane default critical headway is HCM's two-lane 4.54 s (v2: 4.98); the nodes' boxes reach
      6 m beyond their lanes (v2: 8 m), so entrants reach the ring sooner. The v2 id keeps v2.

    >>> import gymnasium as gym, evcorridor
    >>> env = gym.make("EVCorridor/Roundabout-v3", config={"horizon_s": 60, "lanes": 2})
    >>> obs, info = env.reset(seed=0)
    >>> obs, reward, terminated, truncated, info = env.step(0)  # nothing to command
    """

    config_class = RoundaboutConfig
    scenario: RoundaboutConfig

    def _network_spec(self, speed_limit_mps: float) -> NetworkSpec:
        return roundabout_spec(self.scenario, speed_limit_mps)

    def _settings(self) -> dict[str, float | bool]:
        tc = self.scenario.critical_headway_s
        tc = HCM_CRITICAL_HEADWAY_S[self.scenario.lanes] if tc is None else tc
        # (a priority driver's speeding up at the limit of the ring path where it meets the entry: judged road by
        # road, the soak found one merge out of order in 300 episodes, seed 140)
        return {"critical_gap_s": tc, "give_way_head_start": True, "lag_by_segments": False}

    def _demand(self) -> tuple[np.ndarray, np.ndarray]:
        cfg, g = self.scenario, self.network.graph
        demand = np.array([cfg.demand_vph[int(g.approach_arm[a])] for a in g.entry_approach], dtype=np.float64)
        # per-approach turn shares implied by the origin-destination routes (what the flows on the ring are)
        ratios = np.zeros((g.n_approaches, 3))
        table = roundabout_routes(g)
        for e, a0 in enumerate(g.entry_approach):
            for turn, share in enumerate(cfg.turn_ratios):
                a = int(a0)
                for t in table[e, turn]:
                    ratios[a, t] += demand[e] * share
                    a = int(g.next_approach[a, t])
                    if a < 0:
                        break
        exists = g.approach_movement >= 0
        ratios = np.where(ratios.sum(axis=1, keepdims=True) > 0, ratios, exists.astype(np.float64))
        return demand, ratios / ratios.sum(axis=1, keepdims=True)

    def _arrivals(self, rng: np.random.Generator, duration_s: float, profile: tuple) -> ArrivalSchedule:
        # the intersection's draws (one turn per arrival, the same random numbers), then each turn's route round
        cfg, g = self.scenario, self.network.graph
        turns = poisson_arrivals(rng, self._demand_vph, np.array(cfg.turn_ratios), duration_s, profile=profile)
        table = roundabout_routes(g)
        route = table[np.arange(len(g.entry_approach))[:, None], turns.turn]
        return ArrivalSchedule(turns.time, route, turns.v0_factor, turns.count)

    def _trip(self, arm: str, turn: int) -> tuple[int, int, int, float]:
        g = self.network.graph
        e = int(np.flatnonzero(g.approach_arm[g.entry_approach] == APPROACHES.index(arm))[0])
        a = int(g.entry_approach[e])
        for t in roundabout_routes(g)[e, turn]:
            if g.next_approach[a, t] < 0:
                return e, int(g.exit_index[a, t]), -1, 0.0
            a = int(g.next_approach[a, t])
        raise AssertionError("a roundabout route always leaves")

    def _ev_trip(self) -> tuple[int, int, int, float]:
        cfg = self.scenario
        return self._trip(cfg.ev_approaches[0], TURNS.index(cfg.ev_turn) if cfg.ev_turn != "random" else 1)

    def _draw_ev_trip(self, rng: np.random.Generator) -> tuple[int, int, int, float]:
        # drawn as Intersection-v2 draws it (approach, then turn), so one seed means one ambulance in both
        cfg = self.scenario
        arm = cfg.ev_approaches[int(rng.integers(len(cfg.ev_approaches)))]
        turn = int(rng.choice(3, p=cfg.turn_ratios)) if cfg.ev_turn == "random" else TURNS.index(cfg.ev_turn)
        return self._trip(arm, turn)

    def _em_sites(self) -> np.ndarray:
        return np.zeros(0, dtype=np.int64)

    def define_spaces(self) -> None:
        super().define_spaces()
        if self.scenario.action_mode != "raw":
            self.action_space = gym.spaces.Discrete(1)  # "none": there is nothing to command


class RoundaboutEnvV2(RoundaboutEnv):
    """``EVCorridor/Roundabout-v2`` as released (0.4.0): an entrant needs the critical headway on top of its start-up
    from where it stands to its line, 4.98 s with either lane count by default, and its nodes' boxes reach 8 m
    beyond their lanes (see ``RoundaboutEnv``)."""

    def _network_spec(self, speed_limit_mps: float) -> NetworkSpec:
        return roundabout_spec(self.scenario, speed_limit_mps, curb_m=GIVE_WAY_CURB_M)

    def _settings(self) -> dict[str, float | bool]:
        tc = self.scenario.critical_headway_s
        return {"critical_gap_s": 4.98 if tc is None else tc, "give_way_head_start": False, "lag_by_segments": False}
