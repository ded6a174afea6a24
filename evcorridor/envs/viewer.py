"""Rendering with highway-env's own road and vehicle graphics.

Vehicles exist as highway-env objects only while a frame is drawn. Signal heads are
drawn at each stop line (one lamp per movement of the lane, in its colour), the
ambulance in red, an open emergency lane as an amber band.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pygame
from highway_env.road.graphics import RoadGraphics, WorldSurface
from highway_env.road.road import Road
from highway_env.vehicle.graphics import VehicleGraphics
from highway_env.vehicle.kinematics import Vehicle

from evcorridor.network.lane_graph import PERM_NORMAL, SIG_GREEN, SIG_YELLOW
from evcorridor.sim import kernel as K

if TYPE_CHECKING:
    from gymnasium import Env

SCREEN_PX = 600  # a single junction is drawn on a square of this size
MAX_WIDTH_PX, MAX_HEIGHT_PX, MIN_HEIGHT_PX = 1200, 900, 240
MIN_RADIUS_M = 90.0  # never zoom in further than a 180 m square on SCREEN_PX
MARGIN_M = 80.0  # shown beyond the outermost junction centres [m]
CAR_COLOUR = VehicleGraphics.BLUE
QUEUED_COLOUR = (60, 120, 170)
EV_COLOUR = (230, 30, 30)
LAMP_COLOURS = {SIG_GREEN: (40, 220, 40), SIG_YELLOW: (240, 200, 0)}
RED_LAMP = (220, 0, 0)
EM_LANE_COLOUR = (255, 170, 0, 90)


class NetworkViewer:
    """Draws an evcorridor env (its ``network`` and ``core``) on an offscreen (or window) surface."""

    def __init__(self, env: Env, view_radius_m: float | None = None) -> None:
        self.env = env
        centres = env.network.centres
        self.centre = (centres.min(axis=0) + centres.max(axis=0)) / 2
        if view_radius_m is None:
            # the whole network plus a margin, the frame shaped like it (a corridor is wide)
            half = (centres.max(axis=0) - centres.min(axis=0)) / 2 + MARGIN_M
        else:
            half = np.array([view_radius_m, view_radius_m])
        scaling = min(MAX_WIDTH_PX / (2 * half[0]), MAX_HEIGHT_PX / (2 * half[1]), SCREEN_PX / (2 * MIN_RADIUS_M))
        size = (int(2 * half[0] * scaling), max(int(2 * half[1] * scaling), MIN_HEIGHT_PX))
        # Only a window needs an initialised pygame module (the display). Offscreen frames are
        # drawn on plain Surfaces: pygame.init() would also start audio (ALSA errors on stderr)
        # and the display (SDL's XDG_RUNTIME_DIR complaint) for nothing.
        self.window = None
        if env.render_mode == "human":
            pygame.display.init()
            self.window = pygame.display.set_mode(size)
            pygame.display.set_caption("evcorridor")
        self.surface = WorldSurface(size, 0, pygame.Surface(size))
        self.surface.scaling = scaling
        self.surface.centering_position = [0.5, 0.5]
        self.road = Road(network=env.network.road_network, vehicles=[], np_random=np.random.default_rng(0))

    def render(self) -> np.ndarray | None:
        """Draw the current state; return an RGB array (H, W, 3) in rgb_array mode."""
        env = self.env
        surf = self.surface
        surf.move_display_window_to(self.centre)
        RoadGraphics.display(self.road, surf)
        self._draw_emergency_lane()
        core = env.core
        lanes = env.network.lanes
        vf, vi = core.vf, core.vi
        for s in core.alive():
            lane = lanes[vi[K.I_LANE, s]]
            centre = vf[K.F_POS, s] - vf[K.F_LEN, s] / 2
            v = Vehicle(self.road, lane.position(centre, 0), lane.heading_at(centre), vf[K.F_SPEED, s])
            v.LENGTH = float(vf[K.F_LEN, s])  # instance attribute: never touch the class
            if vi[K.I_CLASS, s] == K.CLASS_EV:
                v.color = EV_COLOUR
            else:
                v.color = QUEUED_COLOUR if vf[K.F_SPEED, s] < env.scenario.halt_speed_mps else CAR_COLOUR
            VehicleGraphics.display(v, surf, offscreen=True)
        self._draw_signals()
        if self.window is not None:
            self.window.blit(surf, (0, 0))
            pygame.display.flip()
            return None
        return np.transpose(pygame.surfarray.array3d(surf), axes=(1, 0, 2)).copy()

    def _draw_emergency_lane(self) -> None:
        core, net = self.env.core, self.env.network
        overlay = pygame.Surface(self.surface.get_size(), pygame.SRCALPHA)
        for a in np.flatnonzero(core.em_approach_open):
            lane = net.lanes[net.graph.approach_lanes[a, 0]]
            pts = [lane.position(s, lat) for s, lat in ((0, -2), (lane.length, -2), (lane.length, 2), (0, 2))]
            pygame.draw.polygon(overlay, EM_LANE_COLOUR, [self.surface.vec2pix(p) for p in pts])
        self.surface.blit(overlay, (0, 0))

    def _draw_signals(self) -> None:
        core, net = self.env.core, self.env.network
        g = net.graph
        radius = max(self.surface.pix(0.7), 2)
        for ln in g.approach_lane_ids():
            lane = net.lanes[ln]
            for turn in range(3):
                c = g.conn[ln, turn]
                if c < 0 or g.perm[c] != PERM_NORMAL:
                    continue
                state = core.mov_state[g.movement[c]]
                # lamps side by side across the lane, left turn on the left
                pos = lane.position(lane.length + 1.0, (turn - 1) * 1.2)
                pygame.draw.circle(
                    self.surface, LAMP_COLOURS.get(int(state), RED_LAMP), self.surface.vec2pix(pos), radius
                )

    def close(self) -> None:
        """Release the window, if any."""
        if self.window is not None:
            pygame.display.quit()
            self.window = None
