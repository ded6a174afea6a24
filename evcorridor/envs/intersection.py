"""``EVCorridor/Intersection-v2``: one signalized junction, an ambulance, ordinary traffic."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from evcorridor.envs import observation as O
from evcorridor.envs.actions import check_discrete_action
from evcorridor.envs.base import TrafficEnv
from evcorridor.network.intersection import build_intersection
from evcorridor.scenario.config import APPROACHES, TURNS, IntersectionConfig
from evcorridor.sim.binding import Bound, bind
from evcorridor.sim.core import CoreSettings, TrafficCore
from evcorridor.sim.demand import demand_profile, poisson_arrivals
from evcorridor.sim.routing import ev_free_flow_time
from evcorridor.sim.signal_timing import FixedTimePlan, webster_plan

EM_CHOICES = O.EM_CHOICES  # emergency lane: closed, open on N, E, S, W


class IntersectionEnv(TrafficEnv):
    """A four-arm signalized intersection where the agent is the signal controller.

    ## Description
    Ordinary vehicles arrive at the four entries as Poisson streams (veh/h per
    approach, left/through/right by turning ratios) and follow highway-env's IDM law
    with MOBIL-style lane changes in the vectorized core. One ambulance enters at a
    seeded time and approach. The agent sets the signal phase (yellow and all-red
    are inserted on every change, minimum green enforced) and can open the
    emergency lane (lane 0, the median lane) of one approach: nobody enters it, and
    the cars in it pull aside as the ambulance comes, letting it pass (a corridor).

    ## Action Space
    ``Discrete(P * 5)`` with ``P`` phases: ``action = phase + P * emergency`` where
    ``phase`` is the phase to show next and ``emergency`` is 0 (all emergency
    lanes closed) or 1-4 (open on N, E, S, W). With the default 4-phase plan:
    0 NS through+right, 1 NS left, 2 EW through+right, 3 EW left.

    ## Observation Space
    ``Box(0, 1, (D,), float32)`` of sensor readings, as in Corridor-v2 and Grid-v2:
    noisy lane detectors on every approach and exit lane, ambulance detections per
    approach (with ``sensing``'s range, latency, precision and recall), the signal, the
    emergency lane, and the ambulance's dispatch data (dispatched, approach, turn).
    ``sensing="perfect"`` gives the ground truth. The layout and scaling are in
    :mod:`evcorridor.envs.observation`; ``env.unwrapped.decode(obs)`` returns named
    fields in physical units. Ground truth is in ``info["truth"]``.

    ## Rewards
    ``reward = -sum(w_k * r_k)`` over the components in ``info["rewards"]``:
    ``ev_delay`` (seconds the ambulance lost this step), ``others_delay``
    (vehicle-seconds lost by ordinary traffic, backlogs included), ``queue`` (halted
    vehicles) and ``switch`` (1 when a phase change started), weights in
    ``config["reward_weights"]`` (defaults 20, 0.02, 0 and 0.1: one second of ambulance delay
    weighs as much as 1,000 vehicle-seconds of everybody else's, so the episode return ranks the
    rule baselines as the leaderboard's score does; :mod:`evcorridor.learning.reward_check`).

    ## Starting State
    The network is simulated for ``warmup_s`` under Webster's fixed-time plan, so
    queues have formed; then the first decision is taken.

    ## Episode End
    Truncated after ``horizon_s`` decisions (one per simulated second). The episode
    runs on after the ambulance leaves so the disruption to others is measured.
    ``info["metrics"]`` is set on the last step (see :mod:`evcorridor.envs.metrics`), with
    this episode's measured ``ev_detection_precision`` and ``ev_detection_recall``, and with
    ``trip_records=True`` ``info["trips"]``, one record per trip (also ``env.unwrapped.trip_records()``).

    ## Arguments
    ``gym.make("EVCorridor/Intersection-v2", config={...}, render_mode="rgb_array")``;
    config keys are the fields of :class:`evcorridor.scenario.config.IntersectionConfig`;
    unknown keys and out-of-range values raise ``ConfigError``.

    ## Version History
    - v0: initial release.
    - v1: safe junctions on every network, an emergency lane that no longer strands the ambulance,
      exact delay metrics, strict configs, sensing on every env (CHANGELOG 0.2.0).
    - v2: default reward weights priced like the leaderboard's score (ambulance delay 20, queue 0);
      dynamics unchanged, the v1 id keeps v1's weights (CHANGELOG 0.4.0).

    >>> import gymnasium as gym, evcorridor
    >>> env = gym.make("EVCorridor/Intersection-v2", config={"horizon_s": 60})
    >>> obs, info = env.reset(seed=0)
    >>> obs, reward, terminated, truncated, info = env.step(0)
    """

    config_class = IntersectionConfig

    def _build(self) -> None:
        cfg = self.scenario
        self.network = self._build_in_weather(lambda v: build_intersection(cfg, v))
        ref = self._ref_graph
        self.core = TrafficCore(
            self.network.graph,
            self.params,
            CoreSettings.from_config(cfg),
            reference_speeds=(ref.speed, ref.speed_ev),
            trip_records=cfg.trip_records,
        )
        self.n_phases = len(self.network.phases)
        self.plan: FixedTimePlan = webster_plan(cfg, self.network.phases)
        g = self.network.graph
        self._build_sensing(extra_lanes=g.exit_lanes)  # detector rows: approach lanes, then exit lanes
        n4 = 4 * self.network.n
        self.layout = O.ObservationLayout(
            n=self.network.n,
            n_phases=self.n_phases,
            lane_capacity=self._row_cap[:n4].reshape(4, -1),
            exit_capacity=self._row_cap[n4:].reshape(4, -1),
            ev_distance_scale_m=self._ev_scale_m,
        )
        self.define_spaces()
        self._obs = np.zeros(self.layout.size, dtype=np.float32)  # assembled in place; steps return copies
        self._n_sub = int(round(1.0 / cfg.dt))
        self._weights = cfg.reward_weights
        self._horizon_steps = int(round(cfg.horizon_s))

    def define_spaces(self) -> None:
        """Set the Discrete action space and the Box observation space."""
        self.action_space = gym.spaces.Discrete(self.n_phases * EM_CHOICES)
        self.observation_space = gym.spaces.Box(0.0, 1.0, shape=(self.layout.size,), dtype=np.float32)

    # ----------------------------------------------------------------- episode
    def _start_episode(self) -> None:
        """Draw this episode's arrivals and ambulance, reset the sensors and warm up under the Webster plan."""
        cfg = self.scenario
        rng = self.np_random
        total = cfg.warmup_s + cfg.horizon_s
        profile = demand_profile(cfg.demand_profile, cfg.warmup_s, cfg.horizon_s)
        arrivals = poisson_arrivals(rng, np.array(cfg.demand_vph), np.array(cfg.turn_ratios), total, profile=profile)
        ev_time = cfg.warmup_s + float(rng.uniform(*cfg.ev_entry_time_s))
        ev_approach = APPROACHES.index(cfg.ev_approaches[int(rng.integers(len(cfg.ev_approaches)))])
        ev_turn = int(rng.choice(3, p=cfg.turn_ratios)) if cfg.ev_turn == "random" else TURNS.index(cfg.ev_turn)
        core = self.core
        core.reset(arrivals, ev_time=ev_time, ev_approach=ev_approach, ev_turn=ev_turn)
        self._ev_free_flow_s = ev_free_flow_time(self._ref_graph, ev_approach, [ev_turn])
        self._em = 0
        self._reset_sensors()
        # Warm-up under the fixed-time plan: queues form before the first decision.
        for sec in range(int(round(cfg.warmup_s))):
            core.request_phase(0, self.plan.phase_at(float(sec)))
            core.advance_second()

    def _bind_observation(self) -> Bound:
        """Return ``observation.assemble`` bound to this episode's buffers (scalars: phases, emergency lane, scale)."""
        c, det = self.core, self._ev_detector.last
        arrays = (self._obs, self._detectors.kept, self._row_cap, c.sig_i, c.sig_f, c.si, det.detected, det.distance_m)
        return bind(O.assemble, O.ASSEMBLE_SCALARS, arrays)

    def _observe(self) -> np.ndarray:
        """Return this step's observation (a fresh array), sensed and assembled in ``_obs``."""
        self._sense()
        self._observe_call.call(self.n_phases, self._em, self._ev_scale_m)
        return self._obs.copy()

    def _act(self, action: Any) -> None:
        """Command ``action`` (``phase + P * emergency``) for the coming second."""
        a = check_discrete_action(action, self.action_space.n)
        phase, em = a % self.n_phases, a // self.n_phases
        self.core.request_phase(0, phase)
        if em != self._em:
            self.core.set_emergency_lane(em - 1)
            self._em = em

    # ----------------------------------------------------------------- results
    def decode(self, obs: np.ndarray) -> O.IntersectionObservation:
        """Return the named, physical-unit view of an observation of this env."""
        return O.decode(obs, self.layout)

    # ----------------------------------------------------------------- render
