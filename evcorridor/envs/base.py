"""``TrafficEnv``: what every evcorridor env shares on top of highway-env's ``AbstractEnv``.

highway-env's config style (``default_config()`` as data, ``configure()``), but typed and
strict; the agent is the infrastructure, so there is no ego vehicle; rendering through
:mod:`evcorridor.envs.viewer`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from highway_env.envs.common.abstract import AbstractEnv

from evcorridor.envs.metrics import trip_records
from evcorridor.scenario.config import ConfigError, TrafficConfig


class TrafficEnv(AbstractEnv):
    """Base of the evcorridor envs.

    Subclasses set ``config_class`` and implement ``_build`` (network, core and spaces from
    ``self.scenario``), ``_new_episode`` and ``_step``; ``reset`` and ``step`` here add the
    reset options and the API-order checks once for every env. ``self.config`` is the env's
    own configuration (data); ``self.scenario`` is the typed config of the running episode.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}
    config_class: ClassVar[type[TrafficConfig]] = TrafficConfig
    view_radius_m: ClassVar[float | None] = None  # None: fit the whole network
    # config fields that shape the spaces (named when a reset option would change one)
    space_fields: ClassVar[tuple[str, ...]] = ("lanes", "phases", "action_mode", "junctions", "rows", "cols")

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
        raise NotImplementedError

    def _step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        raise NotImplementedError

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
        self._build()
        if scenario == self._own:
            self._own_spaces = (self.observation_space, self.action_space)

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

        if self.viewer is None:
            self.viewer = NetworkViewer(self, view_radius_m=self.view_radius_m)
        return self.viewer.render()

    def close(self) -> None:
        """Close the viewer, if any."""
        if self.viewer is not None:
            self.viewer.close()
        self.viewer = None

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state["viewer"] = None  # pygame surfaces do not pickle; a new one is made on render
        return state
