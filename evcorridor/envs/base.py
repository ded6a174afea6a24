"""``TrafficEnv``: what every evcorridor env shares on top of highway-env's ``AbstractEnv``.

highway-env's config style (``default_config()`` as data, ``configure()``), but typed and
strict; the agent is the infrastructure, so there is no ego vehicle; rendering through
:mod:`evcorridor.envs.viewer`.
"""

from __future__ import annotations

from typing import ClassVar

import gymnasium as gym
import numpy as np
from highway_env.envs.common.abstract import AbstractEnv

from evcorridor.scenario.config import ConfigError, TrafficConfig


class TrafficEnv(AbstractEnv):
    """Base of the evcorridor envs; subclasses set ``config_class`` and implement ``_build``."""

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}
    config_class: ClassVar[type[TrafficConfig]] = TrafficConfig
    view_radius_m: ClassVar[float | None] = None  # None: fit the whole network

    def __init__(self, config: dict | None = None, render_mode: str | None = None) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode
        self.viewer = None
        self._record_video_wrapper = None
        self.enable_auto_render = False
        self.scenario = self.config_class()
        self.config = self.default_config()
        self.configure(config)
        self._build()
        self.time = 0.0
        self.steps = 0
        self.done = False
        self.road = None  # no highway-env Road: vehicles live in the core's arrays
        self.controlled_vehicles = []

    def _build(self) -> None:
        raise NotImplementedError

    @classmethod
    def default_config(cls) -> dict:
        """Return the default configuration as data (the typed config's fields)."""
        return cls.config_class().to_dict()

    def configure(self, config: dict | None) -> None:
        """Apply ``config`` strictly: unknown keys and bad values raise ``ConfigError``."""
        if config:
            if not isinstance(config, dict):
                raise ConfigError(f"config must be a dict, got {type(config).__name__}")
            self.scenario = self.scenario.replace(**config)  # keys the user set stay set; derived ones follow
            self.config = self.scenario.to_dict()

    def _apply_reset_options(self, options: dict | None) -> None:
        """Apply ``reset(options={"config": {...}})``; other keys are errors."""
        if options:
            unknown = set(options) - {"config"}
            if unknown:
                raise ValueError(f"unknown reset option(s) {sorted(unknown)}; valid: ['config']")
            self.configure(options["config"])
            self._build()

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
