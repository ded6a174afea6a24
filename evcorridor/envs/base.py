"""``TrafficEnv``: what every evcorridor env shares on top of highway-env's ``AbstractEnv``.

highway-env's config style (``default_config()`` as data, ``configure()``), but typed and
strict; the agent is the infrastructure, so there is no ego vehicle; sensing through
:mod:`evcorridor.sensing` (the observation holds sensor readings, ``info["truth"]`` the
ground truth); rendering through :mod:`evcorridor.envs.viewer`.

>>> import gymnasium as gym, evcorridor
>>> env = gym.make("EVCorridor/Corridor-v2", config={"horizon_s": 60})
>>> obs, info = env.reset(seed=0)  # the warm-up is done: the first decision
>>> sorted(info["rewards"])  # the reward's components, all zero before the first step
['ev_delay', 'others_delay', 'queue', 'switch']
>>> obs, reward, terminated, truncated, info = env.step(0)  # one simulated second
>>> env.unwrapped.time, sorted(info)
(1.0, ['rewards', 'truth'])
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Any, ClassVar, NamedTuple

import gymnasium as gym
import numpy as np
from highway_env.envs.common.abstract import AbstractEnv

from evcorridor.envs.metrics import (
    EpisodeAccumulator,
    episode_metrics,
    step_rewards,
    trip_records,
    weighted_reward,
    zero_rewards,
)
from evcorridor.envs.network_observation import SENSE_LANES_SCALARS, lane_truth, sense_lanes
from evcorridor.network.build import Network
from evcorridor.network.lane_graph import KIND_APPROACH
from evcorridor.scenario.config import ConfigError, TrafficConfig
from evcorridor.sensing import (
    DetectorConfig,
    DetectorReading,
    EVDetectionConfig,
    EVDetectionCounts,
    EVDetections,
    EVDetector,
    LaneDetectors,
    sensing_configs,
)
from evcorridor.sim import kernel as K
from evcorridor.sim.binding import Bound, bind
from evcorridor.sim.params import PRESETS
from evcorridor.sim.weather import WEATHER_PRESETS


class DetectorRows(NamedTuple):
    """The lane detectors' rows: every approach lane, approach by approach (lane 0 first), then any extra lanes
    (the exits of Intersection-v0/-v1)."""

    lane: np.ndarray  # int64 [R] the graph lane of each row
    length_m: np.ndarray  # float64 [R] its length [m]
    capacity: np.ndarray  # float64 [R] vehicles it holds standing (at least 1) [veh]


class RowTruth(NamedTuple):
    """Ground truth per detector row as of the last observation (what the detectors measure, before their
    errors)."""

    count: np.ndarray  # float64 [R] vehicles on the lane [veh]
    halted: np.ndarray  # float64 [R] of them halted [veh]
    occupied_m: np.ndarray  # float64 [R] lane length they occupy [m]
    in_zone: np.ndarray  # float64 [R] vehicles in the actuated detection zone [veh]


class TrafficEnv(AbstractEnv):
    """Base of the evcorridor envs.

    One episode loop over any network: an env is its network generator and episode draw, an
    observation adapter and an action adapter. Subclasses set ``config_class`` and implement
    ``_build`` (network, core and spaces from ``self.scenario``; sensing with ``_build_sensing``),
    ``_start_episode`` (this episode's arrivals and ambulance in the core, ``_reset_sensors`` once
    the observation buffers exist, the warm-up), ``_bind_observation`` / ``_observe`` / ``decode``
    (what the controller sees) and ``_act`` (what it commands). ``reset`` and ``step`` here add the
    reset options, the API-order checks, the second simulated per step, the rewards, ``info`` and
    the metrics once for every env. ``self.config`` is the env's own configuration (data);
    ``self.scenario`` is the typed config of the running episode.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}
    config_class: ClassVar[type[TrafficConfig]] = TrafficConfig
    # config fields that shape the spaces (named when a reset option would change one)
    space_fields: ClassVar[tuple[str, ...]] = (
        "lanes",
        "phases",
        "action_mode",
        "junctions",
        "rows",
        "cols",
        "side_streets",
        "arterial_lanes",
        "side_lanes",
        "junction_phases",
    )

    def __init__(self, config: dict | None = None, render_mode: str | None = None) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode
        self.viewer = None
        self._record_video_wrapper = None
        self.enable_auto_render = False
        self._own = self.config_class()
        self.config = self.default_config()
        self.configure(config)
        self._build_for(self._own)
        self.time = 0.0
        self.steps = 0
        self.done = False
        self._needs_reset = True
        self.road = None  # no highway-env Road: vehicles live in the core's arrays
        self.controlled_vehicles = []

    def _build(self) -> None:
        raise NotImplementedError

    @classmethod
    def default_config(cls) -> dict:
        """Return the default configuration as data (the typed config's fields)."""
        return cls.config_class().to_dict()

    def configure(self, config: dict | None) -> None:
        """Apply ``config`` strictly to this env and its later episodes (from the next reset);
        unknown keys and bad values raise ``ConfigError``."""
        if config:
            self._own = self._merged(config)
            self.config = self._own.to_dict()
            self._own_spaces = None  # known again once built

    def _merged(self, config: Any) -> TrafficConfig:
        """Return the env's own config updated by ``config`` (keys the user set stay set)."""
        if not isinstance(config, Mapping):
            raise ConfigError(f"config must be a dict, got {type(config).__name__}")
        return self._own.replace(**{str(k): v for k, v in config.items()})

    # ------------------------------------------------------------ episode API
    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        """Return the first observation and info of a new episode (warm-up done).

        ``options={"config": {...}}`` changes the config of this episode only; it may not
        change the observation or action space.
        """
        self._needs_reset = True  # until this reset succeeds
        gym.Env.reset(self, seed=seed)
        self._apply_reset_options(options)
        obs, info = self._new_episode()
        self._needs_reset = False
        return obs, info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        """Apply ``action`` for one simulated second; return obs, reward, terminated, truncated, info."""
        if self._needs_reset:
            raise RuntimeError(f"call reset() before step() ({type(self).__name__} has no episode running)")
        if self.done:
            raise RuntimeError("step() called after the episode ended; call reset()")
        return self._step(action)

    def _new_episode(self) -> tuple[np.ndarray, dict]:
        """Return the first observation and info of a new episode (warm-up done)."""
        self._start_episode()
        self._acc = EpisodeAccumulator.start(self.core)
        self.time = 0.0
        self.steps = 0
        self.done = False
        obs = self._observe()
        if self.render_mode == "human":
            self.render()
        return obs, {"rewards": zero_rewards(), "truth": self._truth_info()}

    def _step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        """Apply ``action`` for one simulated second; return obs, reward, terminated, truncated, info."""
        self._act(action)
        core = self.core
        switches = int(core.si[K.SI_SWITCHES])
        core.advance_second(self.metadata["render_fps"], self._frame_hook())
        obs = self._observe()
        total_q, max_q = float(self._queue_stats[0]), float(self._queue_stats[1])
        self._record_step()
        rewards = step_rewards(core, switches, total_q)
        reward = weighted_reward(rewards, self._weights)
        self._acc.add_step(total_q, max_q)
        self.steps += 1
        self.time = float(self.steps)
        truncated = self.steps >= self._horizon_steps
        info: dict[str, Any] = {"rewards": rewards, "truth": self._truth_info()}
        if truncated:
            self.done = True
            info["metrics"] = self.metrics()
            if self.scenario.trip_records:
                info["trips"] = self.trip_records()
        if self.render_mode == "human":
            self.render()
        return obs, reward, False, truncated, info

    # ------------------------------------------------------------ what an env says
    def _start_episode(self) -> None:
        """Put this episode's arrivals and ambulance in the core (from ``self.np_random``), reset the sensors
        and run the warm-up."""
        raise NotImplementedError

    def _act(self, action: Any) -> None:
        """Check ``action`` (a ValueError naming what is wrong) and command it for the coming second."""
        raise NotImplementedError

    def _observe(self) -> np.ndarray:
        """Return this step's observation (a fresh array): sensed, then assembled."""
        raise NotImplementedError

    def _record_step(self) -> None:
        """Account for the step just observed beyond the shared metrics (nothing by default)."""

    def _extra_metrics(self) -> dict[str, Any]:
        """Return the env's metrics beyond the shared ones (none by default)."""
        return {}

    def metrics(self) -> dict[str, Any]:
        """Return the episode metrics so far (keys documented in :mod:`evcorridor.envs.metrics`), the env's own,
        and the measured ambulance detection precision and recall."""
        m = episode_metrics(self.core, self._acc, self._ev_free_flow_s)
        return {**m, **self._extra_metrics(), **self._detection_metrics()}

    def _apply_reset_options(self, options: dict | None) -> None:
        """Use the env's own config, or ``options["config"]`` on top of it for this episode only.

        Other option keys are errors, as is an episode config that would change a space.
        """
        episode = self._own
        if options:
            if not isinstance(options, Mapping):
                raise ValueError(f"reset options must be a dict, got {type(options).__name__}")
            unknown = set(options) - {"config"}
            if unknown:
                raise ValueError(f"unknown reset option(s) {sorted(unknown)}; valid: ['config']")
            if options.get("config"):
                episode = self._merged(options["config"])
        if episode == self.scenario:
            return
        if episode != self._own and self._own_spaces is None:
            self._build_for(self._own)  # configure() changed the env: its spaces are the reference
        self._build_for(episode)
        if (self.observation_space, self.action_space) != self._own_spaces:
            changed = [k for k in episode.field_names() if getattr(episode, k) != getattr(self._own, k)]
            named = [k for k in changed if k in self.space_fields] or changed
            self._build_for(self._own)
            raise ConfigError(
                f"config field(s) {', '.join(repr(k) for k in named)}: reset(options={{'config': ...}}) would change "
                "the observation or action space, which must not change under a running agent; make a new env "
                "with gym.make(..., config=...) instead"
            )

    def _build_for(self, scenario: TrafficConfig) -> None:
        """Build network, core and spaces for ``scenario``; remember the spaces of the env's own config."""
        self.scenario = scenario
        # a video plays in real time: as many frames per second as a simulated second draws
        frames = min(scenario.video_frames_per_s, scenario.simulation_frequency_hz)
        self.metadata = {**type(self).metadata, "render_fps": frames}
        self._build()
        if scenario == self._own:
            self._own_spaces = (self.observation_space, self.action_space)

    def _build_in_weather(self, build: Callable[[float], Network]) -> Network:
        """Return the network ``build(speed_limit_mps)`` makes at this weather's speed limit; set ``params``
        (the weather's headways) and ``_ref_graph``, the graph with clear-weather speeds that delay is
        measured against, so weather scenarios compare with clear ones."""
        cfg = self.scenario
        weather = WEATHER_PRESETS[cfg.weather]
        network = build(cfg.speed_limit_mps * weather.speed_factor)
        self._ref_graph = network.graph
        if weather.speed_factor != 1.0:
            clear = build(cfg.speed_limit_mps).graph
            self._ref_graph = dataclasses.replace(network.graph, speed=clear.speed, speed_ev=clear.speed_ev)
        self.params = weather.apply(PRESETS[cfg.idm_preset])
        return network

    # ------------------------------------------------------------ sensing
    # A lane detector per approach lane (rows approach-major, lane 0 first; then any extra
    # lanes) and ambulance detectors at every approach (site = approach id j * 4 + arm). The
    # truth they measure stays in _truth / _ev_truth: observations hold readings only.
    def _build_sensing(self, extra_lanes: np.ndarray | None = None, zone_m: float = 0.0) -> None:
        """Set the sensor models, truth buffers and observation scales (``zone_m``: actuated detection zone [m])."""
        g = self.network.graph
        lanes = g.approach_lane_ids()
        if extra_lanes is not None:
            extra = np.asarray(extra_lanes, dtype=np.int64).reshape(-1)
            lanes = np.concatenate([lanes, extra[extra >= 0]])
        self._n_rows = int(lanes.shape[0])
        self._lane_row = np.full(g.n_lanes, -1, dtype=np.int64)
        self._lane_row[lanes] = np.arange(self._n_rows)
        self._lane_site = np.where(g.kind == KIND_APPROACH, g.approach, -1).astype(np.int64)  # ambulance site
        self._row_len = g.length[lanes]
        self._row_cap = np.maximum(self._row_len / self.params.jam_spacing_m(self.scenario.vehicle_length_m), 1.0)
        self._zone_m = zone_m
        self._truth = np.zeros((4, self._n_rows))  # per row: count, halted, occupied length [m], in zone
        self._ev_truth = np.zeros(2)  # ambulance site (-1: not on an approach), distance to its stop line [m]
        # true halted vehicles per approach, entry backlogs included, and [their sum, maximum]: last sensed
        self._queues = np.zeros(g.n_approaches)
        self._approach_rows = g.approach_row_start()  # approach a's lanes are rows [a] .. [a + 1] - 1
        self._queue_stats = np.zeros(2)
        self._det_cfg, self._ev_cfg = sensing_configs(self.scenario)
        # no true distance exceeds the longest approach: a finer scale, exact under perfect sensing
        self._ev_scale_m = min(self._ev_cfg.range_m, float(g.length[g.approach_lane_ids()].max()))

    def _reset_sensors(self) -> None:
        """Start the episode's detectors on the env's seeded generator."""
        rng = self.np_random
        self._detectors = LaneDetectors(self._n_rows, self._det_cfg, rng)
        self._ev_detector = EVDetector(self.network.graph.n_approaches, self._ev_cfg, rng)
        # the detectors' own buffers, rewritten in place at every step
        self._last_reading, self._last_det = self._detectors.last, self._ev_detector.last
        self._bind_sensing()

    def _bind_sensing(self) -> None:
        """Bind the arrays of the per-step sensing call (``sense_lanes``), for this episode's detectors and the
        core's current arrays; ``_sense`` binds again when the core has."""
        c, det, g = self.core, self._detectors, self.network.graph
        arrays = (
            c.vf,
            c.vi,
            c.order,
            c.sf,
            c.si,
            self._lane_row,
            self._lane_site,
            g.length,
            self._truth,
            self._ev_truth,
            self._row_len,
            det.block,
            det.params,
            det.kept,
            det.dropped,
            c.arrivals.time,
            c.arrivals.count,
            c.arr_ptr,
            g.entry_approach,
            self._approach_rows,
            self._queues,
            self._queue_stats,
        )
        self._sense_call = bind(sense_lanes, SENSE_LANES_SCALARS, arrays)
        self._observe_call = self._bind_observation()
        self._sensed_core_args = c.bound_arrays  # the core binds anew on reset and unpickling

    def _bind_observation(self) -> Bound:
        """Return the env's compiled observation assembly bound to its arrays (this episode's buffers)."""
        raise NotImplementedError

    def _truth_pass(self) -> None:
        """Refresh ``_truth`` and ``_ev_truth`` from the core (compiled, one pass over the vehicles)."""
        c = self.core
        lane_truth(
            c.vf,
            c.vi,
            c.order,
            c.sf,
            c.si,
            self._lane_row,
            self._lane_site,
            self.network.graph.length,
            self._zone_m,
            self._truth,
            self._ev_truth,
        )

    def _sense(self) -> tuple[DetectorReading, EVDetections]:
        """Return this step's lane reading and ambulance detections, the detectors' buffers (rewritten at every
        step): truth, readings and approach queues in one compiled call, then the ambulance detectors."""
        if self._sensed_core_args is not self.core.bound_arrays:
            self._bind_sensing()
        row, first = self._detectors.next_draws()
        self._sense_call.call(row, first, self._zone_m)
        ev = self._ev_truth
        self._ev_detector.advance(int(ev[0]), float(ev[1]))
        return self._last_reading, self._last_det

    def _truth_info(self) -> dict[str, Any]:
        """Return ``info["truth"]``: the ambulance's approach (-1: not on one) and distance to its stop line [m]."""
        return {"ev_approach": int(self._ev_truth[0]), "ev_distance_m": float(self._ev_truth[1])}

    def ev_served(self) -> bool | None:
        """Return whether the signal ahead of the ambulance shows green for its movement, as of the last
        step; None when it is not on an approach (not yet entered, in a junction box, gone) or that
        junction has no signal (a give-way entry). The decision-quality view reads this."""
        a = int(self._ev_truth[0])
        g = self.network.graph
        if a < 0 or g.junction_give_way[int(g.approach_junction[a])]:
            return None
        j = int(g.approach_junction[a])
        green = self.core.signal_states()[j] == K.GS_GREEN
        return bool(green and self.core.current_phase(j) in g.serving_phases(a, self.core.ev_turn_ahead()))

    def _detection_metrics(self) -> dict[str, float]:
        """Return this episode's measured ambulance detection precision and recall (NaN when undefined)."""
        counts = self._ev_detector.counts
        return {"ev_detection_precision": counts.precision, "ev_detection_recall": counts.recall}

    def approach_queues(self) -> np.ndarray:
        """Return [4J] true halted vehicles per approach, entry backlogs included (the reward's queue), as of the
        last observation (a copy)."""
        return self._queues.copy()

    @property
    def detector_rows(self) -> DetectorRows:
        """Return the lane detectors' rows, in the order of the observation's lane blocks (copies)."""
        lanes = np.flatnonzero(self._lane_row >= 0)
        lanes = lanes[np.argsort(self._lane_row[lanes])]
        return DetectorRows(lanes, self._row_len.copy(), self._row_cap.copy())

    def row_truth(self) -> RowTruth:
        """Return the ground truth per detector row as of the last observation (copies)."""
        return RowTruth(*(row.copy() for row in self._truth))

    @property
    def ev_distance_scale_m(self) -> float:
        """Return the distance that 1.0 encodes in the observation's ambulance distances [m]: the ambulance
        detectors' range, or the longest approach if shorter (exact under perfect sensing)."""
        return self._ev_scale_m

    @property
    def sensor_configs(self) -> tuple[DetectorConfig, EVDetectionConfig]:
        """Return the running episode's (lane detector, ambulance detector) configurations."""
        return self._det_cfg, self._ev_cfg

    @property
    def ev_detection_counts(self) -> EVDetectionCounts:
        """Return this episode's ambulance detection counts so far (hits, misses, false alarms)."""
        return self._ev_detector.counts

    def trip_records(self) -> list[dict[str, Any]]:
        """Return this episode's trip records so far: trips completed since the first decision, then
        the unfinished ones (fields in :mod:`evcorridor.envs.metrics`); needs ``trip_records=True``."""
        if self._needs_reset:
            raise RuntimeError(f"call reset() before trip_records() ({type(self).__name__} has no episode running)")
        if not self.scenario.trip_records:
            raise RuntimeError("trip records are off: make the env with config={'trip_records': True}")
        return trip_records(self.core, self._acc)

    def render(self) -> np.ndarray | None:
        """Return an RGB frame (``rgb_array``) or draw to a window (``human``)."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' to gym.make")
            return None
        from evcorridor.envs.viewer import NetworkViewer

        camera = (self.scenario.camera, self.scenario.camera_radius_m)
        if self.viewer is None or (self.viewer.camera, self.viewer.camera_radius_m) != camera:
            self.viewer = NetworkViewer(self, *camera)
        return self.viewer.render()

    def set_record_video_wrapper(self, wrapper: Any) -> None:
        """Let ``wrapper`` (gymnasium's ``RecordVideo`` around this env) capture the frames inside each step,
        ``video_frames_per_s`` per simulated second, played in real time (highway-env's convention; :func:`evcorridor.envs.viewer.record_video` does it)."""
        # (highway-env's own version also calls its update_metadata, which reads config keys these envs do not have)
        self._record_video_wrapper = wrapper

    def _frame_hook(self) -> Callable[[], None] | None:
        """Return what draws a frame inside a step (a recording video's capture, or the window), if anything."""
        wrapper = self._record_video_wrapper
        if wrapper is not None and getattr(wrapper, "recording", False):
            return wrapper._capture_frame  # gymnasium's RecordVideo has no public per-frame call
        if self.render_mode == "human":
            return self.render
        return None

    def close(self) -> None:
        """Close the viewer, if any."""
        if self.viewer is not None:
            self.viewer.close()
        self.viewer = None

    # ------------------------------------------------- highway-env's vehicle API
    # highway-env's AbstractEnv offers these on its Road of Vehicle objects; here vehicles live
    # in the core's arrays, so each says so (and what to use) instead of failing deep inside
    def _no_road(self, name: str, instead: str) -> NotImplementedError:
        return NotImplementedError(
            f"{type(self).__name__}.{name}() is highway-env's vehicle-object API; evcorridor simulates "
            f"vehicles in its own kernel (no highway-env Road). {instead}"
        )

    def _simulate(self, action: Any = None) -> None:  # noqa: ARG002
        raise self._no_road("_simulate", "Use step(action): it advances the kernel one simulated second.")

    def simplify(self) -> AbstractEnv:
        raise self._no_road("simplify", "Observations already cover the whole network.")

    def change_vehicles(self, vehicle_class_path: str) -> AbstractEnv:  # noqa: ARG002
        raise self._no_road("change_vehicles", "Choose the car-following model with config['idm_preset'].")

    def set_preferred_lane(self, preferred_lane: int | None = None) -> AbstractEnv:  # noqa: ARG002
        raise self._no_road("set_preferred_lane", "Lane choice belongs to the kernel's lane-change model.")

    def set_route_at_intersection(self, _to: str) -> AbstractEnv:
        raise self._no_road(
            "set_route_at_intersection",
            "Turns come from the scenario's demand (the turn_ratios field where the env has one).",
        )

    def set_vehicle_field(self, args: tuple[str, object]) -> AbstractEnv:  # noqa: ARG002
        raise self._no_road("set_vehicle_field", "Vehicle state is the core's arrays, read through env.unwrapped.core.")

    def call_vehicle_method(self, args: tuple[str, tuple[object]]) -> AbstractEnv:  # noqa: ARG002
        raise self._no_road(
            "call_vehicle_method", "Vehicle state is the core's arrays, read through env.unwrapped.core."
        )

    def randomize_behavior(self) -> AbstractEnv:
        raise self._no_road("randomize_behavior", "Driver variation comes from the seed passed to reset().")

    def to_finite_mdp(self) -> Any:
        raise self._no_road("to_finite_mdp", "There is no finite-MDP view of a traffic network.")

    def get_available_actions(self) -> list[int]:
        """Return every action of a Discrete action space (all are valid; the env masks none)."""
        if not isinstance(self.action_space, gym.spaces.Discrete):
            raise NotImplementedError(
                f"get_available_actions() lists Discrete actions; this action space is {self.action_space}"
            )
        return list(range(int(self.action_space.start), int(self.action_space.start + self.action_space.n)))

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state["viewer"] = None  # pygame surfaces do not pickle; a new one is made on render
        state["_record_video_wrapper"] = None  # a copy records nothing
        if "_sense_call" in state:  # addresses in this process: bound again at the next step
            state.update(_sense_call=None, _observe_call=None, _sensed_core_args=None)
        return state
