"""Multi-junction envs (corridor, grid, arterial): sensing, actuated default timing, the step.

Subclasses (``corridor.py``, ``grid.py``, ``arterial.py``) say which network (a generator), where
demand enters and where the ambulance goes; the operator's levers are in ``operator.py``;
everything else is here.

In the raw action mode an action sets every junction's phase and every emergency lane:

>>> import gymnasium as gym, evcorridor
>>> env = gym.make("EVCorridor/Corridor-v2", config={"horizon_s": 60, "junctions": 2, "action_mode": "raw"})
>>> env.unwrapped.raw_action_names[:3]
('phase[j0]', 'phase[j1]', 'emergency_lane[approach 1]')
>>> env.action_space
MultiDiscrete([4 4 2 2 2 2])
>>> obs, info = env.reset(seed=0)
>>> obs, reward, terminated, truncated, info = env.step([0, 0, 0, 0, 0, 0])  # phase 0 at both, lanes closed
>>> d = env.unwrapped.decode(obs)
>>> d.phase.tolist(), d.signal_state  # junction 0 still in its minimum green, junction 1 clearing to phase 0
([1, 2], ('green', 'yellow'))
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from evcorridor.envs.actions import check_discrete_action, check_multidiscrete_action
from evcorridor.envs.base import TrafficEnv
from evcorridor.envs.network_observation import (
    ASSEMBLE_SCALARS,
    NetworkObservation,
    NetworkObservationLayout,
    assemble,
    decode_network,
)
from evcorridor.envs.operator import KEEP_PLAN, OPERATOR_ACTIONS, Operator
from evcorridor.network.build import LANE_WIDTH, Network, build_network
from evcorridor.network.lane_graph import PERM_NORMAL
from evcorridor.network.lattice import GridSpec, lattice_spec
from evcorridor.network.spec import NetworkSpec
from evcorridor.scenario.config import NetworkConfig
from evcorridor.sim import kernel as K
from evcorridor.sim.actuated import serving_rows
from evcorridor.sim.binding import Bound, bind
from evcorridor.sim.core import CoreSettings, TrafficCore
from evcorridor.sim.demand import ArrivalSchedule, demand_profile, poisson_arrivals
from evcorridor.sim.emissions import HBEFA3_PC_G_EU4, PETROL_DENSITY_G_PER_L
from evcorridor.sim.routing import AmbulancePlan
from evcorridor.sim.signal_timing import approach_flows

CURB_CLEAR_M = 25.0  # no parking this close to a stop line


class NetworkEnv(TrafficEnv):
    """Base of the multi-junction envs; see the subclasses' docstrings."""

    config_class: ClassVar[type[NetworkConfig]] = NetworkConfig

    # ------------------------------------------------------------ subclass hooks
    def _network_spec(self, speed_limit_mps: float) -> NetworkSpec:
        """Return the network (the layout's generator applied to the config) at ``speed_limit_mps``."""
        raise NotImplementedError

    def _lattice(
        self,
        rows: int,
        cols: int,
        spacing_x_m: tuple[float, ...],
        spacing_y_m: tuple[float, ...],
        entry_length_m: tuple[float, float, float, float],
        speed_limit_mps: float,
    ) -> NetworkSpec:
        """Return a lattice network (``network/lattice.py``) with the shared config fields."""
        cfg = self.scenario
        return lattice_spec(
            GridSpec(
                rows=rows,
                cols=cols,
                lanes=cfg.lanes,
                spacing_x_m=tuple(spacing_x_m),
                spacing_y_m=tuple(spacing_y_m),
                entry_length_m=entry_length_m,
                exit_length_m=(cfg.exit_length_m,) * 4,
                speed_limit_mps=speed_limit_mps,
                turn_lateral_accel_mps2=cfg.turn_lateral_accel_mps2,
                ev_speed_factor=cfg.ev_speed_factor,
                phases=cfg.phases,
            )
        )

    def _demand(self) -> tuple[np.ndarray, np.ndarray]:
        """Return (veh/h per entry, turn ratios [A, 3]; 0 for a turn an approach does not have)."""
        raise NotImplementedError

    def _ev_trip(self) -> tuple[int, int, int, float]:
        """Return (entry, destination exit, incident approach or -1, position along it [m])."""
        raise NotImplementedError

    def _em_sites(self) -> np.ndarray:
        """Return the approach ids whose emergency lane the controller may open."""
        raise NotImplementedError

    def _arrivals(self, rng: np.random.Generator, duration_s: float, profile: tuple) -> ArrivalSchedule:
        """Return the episode's arrivals: Poisson per entry, routes by the turn ratios of every approach reached."""
        g = self.network.graph
        return poisson_arrivals(
            rng,
            self._demand_vph,
            self._ratios,
            duration_s,
            entry_approach=g.entry_approach,
            next_approach=g.next_approach,
            route_len=self.core.route_len,
            profile=profile,
        )

    def _draw_ev_trip(self, rng: np.random.Generator) -> tuple[int, int, int, float]:  # noqa: ARG002 (a hook)
        """Return this episode's ambulance trip (as ``_ev_trip``; a layout may draw it with ``rng``)."""
        return self._ev_trip()

    def _settings(self) -> dict[str, float | bool]:
        """Return the layout's own core settings (:class:`~evcorridor.sim.core.CoreSettings` fields)."""
        return {}

    def arterial_approaches(self) -> np.ndarray:
        """Return the approach ids of the arterial (reserved lane, curb parking)."""
        return self._em_sites()

    # ------------------------------------------------------------ construction
    def _network_at(self, speed_limit_mps: float) -> Network:
        """Return the network built from this layout's spec at ``speed_limit_mps``."""
        return build_network(self._network_spec(speed_limit_mps))

    def _build(self) -> None:
        cfg = self.scenario
        self.network: Network = self._build_in_weather(self._network_at)
        g = self.network.graph
        self.n_junctions = self.network.n_junctions
        self.junction_phases = g.n_phases.copy()  # phases of each junction
        self.n_phases = int(g.n_phases.max())  # the most any junction has (the observation's one-hot width)
        widest = max(jn.max_lanes for jn in self.network.spec.junctions)
        crossing_m = 2 * widest * LANE_WIDTH  # both directions of the widest crossed road
        min_green = cfg.min_green_s
        ped_block = 0.0
        exclusive = cfg.pedestrian_phases and cfg.pedestrian_interval == "exclusive"
        if exclusive:
            # the whole crossing (HCM's 3.2 s start-up + crossing / 1.2 m/s) with every movement
            # red, then the vehicles' own minimum green
            ped_block = 3.2 + crossing_m / 1.2
            min_green = ped_block + min_green
        elif cfg.pedestrian_phases:
            # HCM pedestrian minimum green 3.2 s + crossing / 1.2 m/s; turning traffic
            # yields while pedestrians occupy the first half of the crosswalk
            min_green = max(min_green, 3.2 + crossing_m / 1.2)
            ped_block = 3.2 + 0.5 * crossing_m / 1.2
        self._min_green = min_green
        settings = CoreSettings.from_config(
            cfg, min_green_s=min_green, ped_block_s=ped_block, ped_exclusive=exclusive, **self._settings()
        )
        route_len = self.network.spec.max_route_junctions
        emis = HBEFA3_PC_G_EU4 if cfg.emissions else None
        self.core = TrafficCore(
            g,
            self.params,
            settings,
            route_len=route_len,
            emissions=emis,
            reference_speeds=(self._ref_graph.speed, self._ref_graph.speed_ev),
            trip_records=cfg.trip_records,
        )
        n_app = g.n_approaches
        self._build_sensing(zone_m=cfg.detection_zone_m)
        # phase p of junction j serves rows whose lanes carry one of its movements (ordinary paths)
        serve = np.zeros((self.n_junctions, self.n_phases, self._n_rows), dtype=bool)
        row_start = g.approach_row_start()
        for a in range(n_app):
            j = int(g.approach_junction[a])
            for i in range(int(g.approach_n[a])):
                for turn in range(3):
                    c = int(g.conn[g.approach_lanes[a, i], turn])
                    if c >= 0 and g.perm[c] == PERM_NORMAL:
                        serve[j, g.serving_phases(a, turn), row_start[a] + i] = True
        self._serve_ptr, self._serve_idx = serving_rows(serve)
        self._em_site_ids = np.asarray(self._em_sites(), dtype=np.int64)
        self._reserved = np.zeros(n_app, dtype=bool)
        if cfg.reserved_lane:
            self._reserved[self.arterial_approaches()] = True
        self._weights = cfg.reward_weights
        self._horizon_steps = int(round(cfg.horizon_s))
        demand, ratios = self._demand()
        self._demand_vph, self._ratios = demand, ratios
        self._operator = Operator(
            self.core,
            g,
            self._em_site_ids,
            self._reserved,
            np.cumsum(ratios, axis=1),
            self._routable,
            cfg.green_wave_junctions,
        )
        self.define_spaces()

    def define_spaces(self) -> None:
        """Set the action space (operator Discrete or raw MultiDiscrete) and the observation Box."""
        cfg = self.scenario
        names = [f"phase[j{j}]" for j in range(self.n_junctions)]
        names += [f"emergency_lane[approach {a}]" for a in self._em_site_ids]
        nvec = [int(p) for p in self.junction_phases] + [2] * len(self._em_site_ids)
        if self._routable:
            names += ["ev_next_turn", "reroute_traffic"]
            nvec += [KEEP_PLAN + 1, 2]
        self._raw_nvec = np.array(nvec, dtype=np.int64)
        self._raw_names = names
        if cfg.action_mode == "raw":
            self.action_space = gym.spaces.MultiDiscrete(self._raw_nvec)
        else:
            self.action_space = gym.spaces.Discrete(len(OPERATOR_ACTIONS))
        g = self.network.graph
        self.layout = NetworkObservationLayout(
            approach_n=g.approach_n,
            approach_junction=g.approach_junction,
            n_junctions=self.n_junctions,
            n_phases=self.n_phases,
            lane_capacity=self._row_cap,
            ev_distance_scale_m=self._ev_scale_m,
        )
        self.observation_space = gym.spaces.Box(0.0, 1.0, shape=(self.layout.size,), dtype=np.float32)
        self._obs_starts = self.layout.starts()

    _routable: ClassVar[bool] = False  # grid: the ambulance's path can be chosen

    @property
    def raw_action_nvec(self) -> np.ndarray:
        """Return the raw action layout (a copy): J phases, one flag per emergency-lane site, then
        (grid) the ambulance's next turn (``KEEP_PLAN``: its plan stands) and a reroute flag; the
        action space itself when ``action_mode="raw"``."""
        return self._raw_nvec.copy()

    @property
    def raw_action_names(self) -> tuple[str, ...]:
        """Return the name of every raw action entry, in order (``phase[j0]``, ...,
        ``emergency_lane[approach 5]``, ..., on a grid ``ev_next_turn`` and ``reroute_traffic``)."""
        return tuple(self._raw_names)

    @property
    def emergency_lane_sites(self) -> np.ndarray:
        """Return the approaches (ids of ``network.graph``; ``approach_junction``, ``approach_arm`` say where they
        are) with an emergency lane to open, in raw-action order."""
        return self._em_site_ids.copy()

    @property
    def routable(self) -> bool:
        """Whether the ambulance's path can be chosen (the raw action ends with its next turn and a reroute flag)."""
        return self._routable

    # ------------------------------------------------------------ episode
    def _start_episode(self) -> None:
        """Draw this episode's arrivals and ambulance trip, park the curb, start the operator and the sensors,
        and warm up under the actuated timing."""
        cfg, g, core = self.scenario, self.network.graph, self.core
        rng = self.np_random
        total = cfg.warmup_s + cfg.horizon_s
        arrivals = self._arrivals(rng, total, demand_profile(cfg.demand_profile, cfg.warmup_s, cfg.horizon_s))
        ev_time = cfg.warmup_s + float(rng.uniform(*cfg.ev_entry_time_s))
        entry, dest_exit, dest_approach, dest_pos = self._draw_ev_trip(rng)
        self._route = AmbulancePlan.from_entry(g, entry, dest_exit, (dest_approach, dest_pos))
        core.reset(
            arrivals,
            ev_time=ev_time,
            ev_approach=entry,
            ev_route=self._route.turns(),
            ev_dest_approach=dest_approach,
            ev_dest_pos_m=dest_pos,
        )
        self._ev_free_flow_s = self._route.free_flow_s(self._ref_graph)
        if cfg.parking_zone_m > 0:
            for a in self.arterial_approaches():
                lane = int(g.approach_lanes[a, -1])
                end = g.length[lane] - CURB_CLEAR_M
                start = max(g.length[lane] - cfg.parking_zone_m, cfg.vehicle_length_m)
                core.park(lane, np.arange(end, start, -(cfg.vehicle_length_m + 1.0)))
        self._operator.start(self._route)
        self._em_open = self._operator.em_open  # the buffer the observation reads
        self._on_route = np.zeros(g.n_approaches)
        self._obs_buf = np.zeros(self.observation_space.shape[0], dtype=np.float32)  # steps return copies
        self._reset_sensors()
        self._on_route_version = -1  # the plan version _on_route shows
        self._timed = np.ones(self.n_junctions, dtype=bool)  # junctions on actuated timing this step
        for _ in range(int(round(cfg.warmup_s))):
            self._truth_pass()
            self.request_actuated_timing(self._timed)
            core.advance_second()
        self._approach_queue_sum = np.zeros(g.n_approaches)  # per junction at the end (integers: exact)

    # ------------------------------------------------------------ per step
    def request_actuated_timing(self, mask: np.ndarray) -> None:
        """Request the actuated default timing's phases (:mod:`evcorridor.sim.actuated`) at the junctions in
        ``mask``, from the detection zones' ground truth as of the last observation."""
        self.core.request_actuated(
            self._truth[3], self._serve_ptr, self._serve_idx, mask, self._min_green, self.scenario.max_green_s
        )

    def _sensed(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return what the operator senses: the ambulance detections (flags, distances) and the halted vehicles
        per detector row (the detectors' last reading; buffers, not copies)."""
        det = self._last_det
        return det.detected, det.distance_m, self._last_reading.queue

    def _replanned(self) -> None:
        """The ambulance's plan changed: its free-flow time follows."""
        self._ev_free_flow_s = self._route.free_flow_s(self._ref_graph)

    def expected_flows_vph(self) -> np.ndarray:
        """Return [A, 3] the expected hourly flow per approach and turn (0 L, 1 T, 2 R): the configured
        entry demand carried downstream by the turn ratios (what a fixed-time plan is timed for)."""
        g = self.network.graph
        return approach_flows(g.next_approach, g.entry_approach, self._demand_vph, self._ratios)

    def ev_planned_turn(self) -> int:
        """Return the ambulance's planned turn (0 L, 1 T, 2 R) at the junction it heads for (1 when none
        is left)."""
        return self._operator.planned_turn()

    def ev_next_hops(self, k: int) -> list[tuple[int, int]]:
        """Return the next ``k`` (approach, turn) of the ambulance's plan from its last detected position:
        where operator actions act."""
        return self._route.next_hops(k)

    @property
    def ev_plan(self) -> tuple[tuple[int, int], ...]:
        """The ambulance's planned path: (approach id, turn) per junction, from its entry on."""
        return tuple(self._route.hops)

    @property
    def min_green_s(self) -> float:
        """Return the minimum green the signals keep: the config's, raised for pedestrian phases [s]."""
        return self._min_green

    def ev_route_ahead(self) -> list[int]:
        """Return the approaches the ambulance's plan still leads through, from the one it is known to be on
        (the observation's ``ev_route`` flags)."""
        return self._route.remaining_approaches()

    @property
    def ev_destination_exit(self) -> int:
        """The network exit the ambulance's plan leads to (its incident lies on the way when it has one);
        before the first reset, the configured one."""
        route = getattr(self, "_route", None)
        return route.dest_exit if route is not None else self._ev_trip()[1]

    def _act(self, action: Any) -> None:
        """Command ``action`` through the operator (raw or operator action mode) for the coming second; the
        junctions it does not command run the actuated timing."""
        op = self._operator
        if self.scenario.action_mode == "raw":
            changed = op.apply_raw(
                check_multidiscrete_action(action, self._raw_nvec, self._raw_names), *self._sensed(), self.np_random
            )
        else:
            n = int(self.action_space.n)  # type: ignore[attr-defined]
            changed = op.apply(check_discrete_action(action, n), *self._sensed(), self.np_random)
        if changed:
            self._replanned()
        np.logical_not(op.commanded, out=self._timed)
        self.request_actuated_timing(self._timed)

    def _record_step(self) -> None:
        """Add this step's true halted vehicles per approach (the per-junction mean queue)."""
        self._approach_queue_sum += self._queues

    def _bind_observation(self) -> Bound:
        """Return ``network_observation.assemble`` bound to this episode's buffers (scalars: phases, scale)."""
        c, det = self.core, self._ev_detector.last
        arrays = (
            self._obs_buf,
            self._obs_starts,
            self._detectors.kept,
            self._row_cap,
            c.sig_i,
            c.sig_f,
            c.si,
            self._em_open,
            det.detected,
            det.distance_m,
            self._on_route,
        )
        return bind(assemble, ASSEMBLE_SCALARS, arrays)

    def _observe(self) -> np.ndarray:
        """Return this step's observation (a fresh array), sensed and assembled in ``_obs_buf``."""
        _reading, det = self._sense()
        done = self.core.si[K.SI_EV_STATE] == K.EV_DONE
        self._route.note_detections(det.detected, self._ev_detector.reporting, done)
        if self._route.version != self._on_route_version:
            self._on_route[:] = 0.0
            self._on_route[self._route.remaining_approaches()] = 1.0
            self._on_route_version = self._route.version
        self._observe_call.call(self.n_phases, self._ev_scale_m)
        return self._obs_buf.copy()

    def decode(self, obs: np.ndarray) -> NetworkObservation:
        """Return the named view of an observation of this env in physical units (fields and saturation in
        :class:`~evcorridor.envs.network_observation.NetworkObservation`)."""
        return decode_network(obs, self.layout)

    # ------------------------------------------------------------ results
    def _extra_metrics(self) -> dict[str, Any]:
        """Return the per-junction and emission figures."""
        core = self.core
        junction_queue_sum = np.bincount(
            self.network.graph.approach_junction, self._approach_queue_sum, minlength=self.n_junctions
        )
        jf = self._acc.junction_stats(core)
        cross = np.maximum(jf[:, K.JF_CROSS], 1.0)
        return {
            "junction_delay_s": (jf[:, K.JF_LOSS] / cross).round(3).tolist(),
            "junction_mean_queue_veh": (junction_queue_sum / max(self._acc.steps, 1)).round(3).tolist(),
            "junction_spillback_events": jf[:, K.JF_SPILL_EVENTS].astype(int).tolist(),
            "junction_spillback_s": jf[:, K.JF_SPILL_S].round(3).tolist(),
            "spillback_events": int(jf[:, K.JF_SPILL_EVENTS].sum()),
            "ev_junction_stops": jf[:, K.JF_EV_STOPS].astype(int).tolist(),
            "ev_junction_time_lost_s": jf[:, K.JF_EV_LOSS].round(3).tolist(),
            "ev_path": [int(j) for j in core.ev_path[: core.si[K.SI_EV_PATH_N]]],
            "fuel_l": float(core.sf[K.SF_FUEL]) / 1e3 / PETROL_DENSITY_G_PER_L,  # mg -> g -> litres
            "co2_kg": float(core.sf[K.SF_CO2]) / 1e6,
        }

    # ------------------------------------------------------------ render


__all__ = ["KEEP_PLAN", "OPERATOR_ACTIONS", "NetworkEnv"]
