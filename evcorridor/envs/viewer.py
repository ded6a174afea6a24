"""Rendering: highway-env's lane graphics, drawn once; vehicles and signals drawn over it each frame.

The road layer (asphalt, and lane markings by highway-env's own ``LaneGraphics``) is static, so it is
drawn once per viewer and every frame starts as a copy of it. Vehicle poses come from the
core's arrays through pre-sampled lane centre lines, all vehicles at once (no highway-env
``Vehicle`` objects). What a frame shows:

- ordinary vehicles in blue, halted ones (below the env's halt speed) in purple, parked ones grey;
- the ambulance in red, outlined in white, never smaller than ``EV_MIN_PX`` and ringed by a siren
  marker that flashes red and blue every half second of simulated time;
- at each stop line a bar per lane, split into the turns the lane serves (left turn on the left),
  each part in its movement's signal colour; white bars at give-way lines;
- an open emergency lane as an amber band;
- the time and the ambulance's state in the corner.

The camera (config ``camera``) fits the whole network or follows the ambulance
(``camera_radius_m`` around it).

>>> import gymnasium as gym, evcorridor
>>> env = gym.make("EVCorridor/Intersection-v2", render_mode="rgb_array")
>>> _ = env.reset(seed=0)
>>> frame = env.render()
>>> frame.shape, frame.dtype.name
((600, 600, 3), 'uint8')
>>> env.close()
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pygame
from highway_env.road.graphics import LaneGraphics, WorldSurface
from highway_env.road.lane import StraightLane

from evcorridor.network.lane_graph import PERM_NORMAL, SIG_GREEN, SIG_RED, SIG_YELLOW
from evcorridor.sim import kernel as K

if TYPE_CHECKING:
    from collections.abc import Sequence

    from gymnasium import Env
    from highway_env.road.lane import AbstractLane

MAX_WIDTH_PX, MAX_HEIGHT_PX, MIN_HEIGHT_PX = 1200, 900, 240  # a fitted frame's bounds
SMALL_NETWORK_M, SMALL_NETWORK_PX = 600.0, 600  # a network smaller than this each way: a square frame
FOLLOW_PX = 600  # a following camera's square frame [px]
MARGIN_M = 8.0  # drawn beyond the outermost lane ends [m]
SAMPLE_M = 2.0  # spacing of the lane centre-line samples vehicles are placed on [m]
CAR_WIDTH_M, EV_WIDTH_M = 2.0, 2.3
CAR_MIN_PX = (6, 4)  # length, width: a car stays a visible box when the whole network is shown
EV_MIN_PX = (16, 9)
SIREN_MIN_PX = 13  # radius of the ring around the ambulance
SIREN_PERIOD_S = 0.5  # the marker alternates red and blue at this period of simulated time
BAR_M = 1.6  # thickness of a signal bar [m], at least BAR_MIN_PX
BAR_MIN_PX = 3
MARKINGS_MIN_PX_PER_M = 2.0  # lane markings are drawn from this zoom up [px/m]

ROAD_GREY = (100, 100, 100)  # highway-env's background
ASPHALT = (65, 65, 70)
CAR_COLOUR = (90, 170, 255)
HALTED_COLOUR = (170, 80, 230)
PARKED_COLOUR = (60, 60, 60)
OUTLINE = (20, 20, 20)
EV_COLOUR = (230, 30, 30)
EV_OUTLINE = (255, 255, 255)
SIREN_COLOURS = ((255, 40, 40), (40, 110, 255))
SIGNAL_COLOURS = {SIG_RED: (220, 0, 0), SIG_YELLOW: (240, 200, 0), SIG_GREEN: (40, 220, 40)}
GIVE_WAY_COLOUR = (245, 245, 245)
EM_LANE_COLOUR = (255, 170, 0, 110)
TEXT_COLOUR, TEXT_BACKGROUND = (255, 255, 255), (30, 30, 30)


def stations_m(lane: AbstractLane) -> np.ndarray:
    """Return the distances along ``lane`` it is sampled at [m]: its ends if straight, else every ``SAMPLE_M`` or closer."""
    k = 2 if isinstance(lane, StraightLane) else max(2, int(np.ceil(lane.length / SAMPLE_M)) + 1)
    return np.linspace(0.0, lane.length, k)


def outline(lane: AbstractLane) -> np.ndarray:
    """Return the polygon [P, 2] of ``lane``'s edges [m]: its left edge forwards, then its right edge back."""
    s = stations_m(lane)
    half = lane.width_at(0.0) / 2
    return np.array([lane.position(x, -half) for x in s] + [lane.position(x, half) for x in s[::-1]])


@dataclass(frozen=True)
class LaneGeometry:
    """Every lane's centre line sampled every ``SAMPLE_M`` or closer, in one array (vectorized poses)."""

    xy: np.ndarray  # float64 [P, 2] sample points of all lanes, lane by lane [m]
    start: np.ndarray  # int64 [L] index of lane l's first sample
    n: np.ndarray  # int64 [L] samples of lane l (at least 2)
    step_m: np.ndarray  # float64 [L] distance between lane l's samples along the lane [m]

    @classmethod
    def of(cls, lanes: Sequence[AbstractLane]) -> LaneGeometry:
        """Return the sampled centre lines of ``lanes`` (a straight lane needs only its two ends)."""
        points, n, step = [], [], []
        for lane in lanes:
            s = stations_m(lane)
            points.append(np.array([lane.position(x, 0.0) for x in s]))
            n.append(len(s))
            step.append(lane.length / (len(s) - 1))
        n_arr = np.array(n, dtype=np.int64)
        start = np.concatenate([[0], np.cumsum(n_arr)[:-1]]).astype(np.int64)
        return cls(np.concatenate(points), start, n_arr, np.array(step))

    def pose(self, lane: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return the positions [N, 2] (m) and headings [N] (rad) at ``s`` metres along ``lane``."""
        k = s / self.step_m[lane]
        i = np.clip(np.floor(k), 0, self.n[lane] - 2).astype(np.int64)  # beyond an end: along its last segment
        a = self.xy[self.start[lane] + i]
        d = self.xy[self.start[lane] + i + 1] - a
        return a + (k - i)[:, None] * d, np.arctan2(d[:, 1], d[:, 0])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the lower and upper corners of the drawn area [m] (every lane plus a margin)."""
        return self.xy.min(axis=0) - MARGIN_M, self.xy.max(axis=0) + MARGIN_M


def _boxes(xy: np.ndarray, heading: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Return the four corners [N, 4, 2] of boxes centred at ``xy`` with ``half`` = (length, width) / 2 [N, 2]."""
    c, s = np.cos(heading), np.sin(heading)
    signs = np.array([[1, 1], [1, -1], [-1, -1], [-1, 1]], dtype=float)
    along = signs[None, :, 0] * half[:, None, 0]
    across = signs[None, :, 1] * half[:, None, 1]
    x = xy[:, None, 0] + along * c[:, None] - across * s[:, None]
    y = xy[:, None, 1] + along * s[:, None] + across * c[:, None]
    return np.stack([x, y], axis=-1)


class NetworkViewer:
    """Draws an evcorridor env (its public ``network``, ``core`` and ``scenario``) offscreen or in a window."""

    def __init__(self, env: Env, camera: str = "fit", camera_radius_m: float = 120.0) -> None:
        self.env = env
        self.camera = camera
        self.camera_radius_m = camera_radius_m
        net = env.network
        self.geometry = LaneGeometry.of(net.lanes)
        lo, hi = self.geometry.bounds()
        if camera == "fit":
            half = (hi - lo) / 2
            if 2 * half.max() <= SMALL_NETWORK_M:  # a single junction or roundabout
                half[:] = half.max()
                scaling = SMALL_NETWORK_PX / (2 * half[0])
            else:
                scaling = min(MAX_WIDTH_PX / (2 * half[0]), MAX_HEIGHT_PX / (2 * half[1]))
            size = (round(2 * half[0] * scaling), max(round(2 * half[1] * scaling), MIN_HEIGHT_PX))
        elif camera == "follow":
            scaling = FOLLOW_PX / (2 * camera_radius_m)
            size = (FOLLOW_PX, FOLLOW_PX)
        else:
            raise ValueError(f"camera must be 'fit' or 'follow', got {camera!r}")
        self.scaling = scaling
        self.centre = (lo + hi) / 2
        # Only a window needs an initialised pygame module (the display). Offscreen frames are
        # drawn on plain Surfaces: pygame.init() would also start audio (ALSA errors on stderr)
        # and the display (SDL's XDG_RUNTIME_DIR complaint) for nothing.
        self.window = None
        if env.render_mode == "human":
            pygame.display.init()
            self.window = pygame.display.set_mode(size)
            pygame.display.set_caption("evcorridor")
            self.clock = pygame.time.Clock()  # a window plays at the env's render_fps
        self.frame = self._world_surface(size, self.centre)
        # the static road, drawn once over the whole network (a following camera shows part of it)
        road_size = (round((hi - lo)[0] * scaling) + 1, round((hi - lo)[1] * scaling) + 1)
        self.road_layer = self._world_surface(road_size, self.centre)
        self.road_layer.fill(ROAD_GREY)
        for lane in net.lanes:  # the carriageway, so the network's shape reads at any zoom
            pygame.draw.polygon(self.road_layer, ASPHALT, self._pixels(outline(lane), self.road_layer).tolist())
        # the lane markings: highway-env's RoadGraphics.display without its fill, which would cover the asphalt;
        # below MARKINGS_MIN_PX_PER_M they would merge into a white band, so the asphalt alone shows the roads
        if scaling >= MARKINGS_MIN_PX_PER_M:
            for lane in net.road_network.lanes_list():
                LaneGraphics.display(lane, self.road_layer)
        self._signal_bars()
        self._emergency_bands()
        if not pygame.font.get_init():
            pygame.font.init()
        self.font = pygame.font.Font(None, 20)

    def _world_surface(self, size: tuple[int, int], centre: np.ndarray) -> WorldSurface:
        surface = WorldSurface(size, 0, pygame.Surface(size))
        surface.scaling = self.scaling
        surface.centering_position = [0.5, 0.5]
        surface.move_display_window_to(centre)
        return surface

    def _signal_bars(self) -> None:
        """Compute once the stop-line bars: each lane's width split among the turns it serves."""
        net, g = self.env.network, self.env.network.graph
        ends, movements, give_way = [], [], []
        for ln in g.approach_lane_ids():
            lane = net.lanes[ln]
            turns = [t for t in range(3) if g.conn[ln, t] >= 0 and g.perm[g.conn[ln, t]] == PERM_NORMAL]
            if not turns:
                continue
            at, width = lane.length + BAR_M / 2, lane.width_at(lane.length)
            for k, turn in enumerate(turns):  # left turn on the left (negative lateral)
                left, right = -width / 2 + k * width / len(turns), -width / 2 + (k + 1) * width / len(turns)
                ends.append((lane.position(at, left + 0.15), lane.position(at, right - 0.15)))
                c = g.conn[ln, turn]
                movements.append(g.movement[c])
                give_way.append(bool(g.give_way[c]) or bool(g.junction_give_way[g.junction[c]]))
        self.bar_ends = np.array(ends, dtype=float).reshape(-1, 2, 2)  # [B, 2, 2] [m]
        self.bar_movement = np.array(movements, dtype=np.int64)
        self.bar_give_way = np.array(give_way, dtype=bool)

    def _emergency_bands(self) -> None:
        """Compute once the outline of each approach's emergency lane (lane 0) [m]."""
        net = self.env.network
        self.bands = [outline(net.lanes[net.graph.approach_lanes[a, 0]]) for a in range(net.graph.n_approaches)]

    # ------------------------------------------------------------ public
    def to_pixel(self, xy: Sequence[float] | np.ndarray) -> tuple[int, int]:
        """Return the (column, row) of world point ``xy`` [m] in the last frame."""
        origin = self.frame.origin
        return int((xy[0] - origin[0]) * self.scaling), int((xy[1] - origin[1]) * self.scaling)

    def ambulance_pose(self) -> tuple[np.ndarray, float] | None:
        """Return the ambulance's centre [m] and heading [rad] if it is in the network, else None."""
        core = self.env.core
        alive = core.alive()
        ev = alive[core.vi[K.I_CLASS, alive] == K.CLASS_EV]
        if ev.size == 0:
            return None
        xy, heading = self._poses(ev)
        return xy[0], float(heading[0])

    def render(self) -> np.ndarray | None:
        """Draw the current state; return an RGB array (H, W, 3) in rgb_array mode."""
        frame = self.frame
        if self.camera == "follow":
            pose = self.ambulance_pose()
            if pose is not None:
                self.centre = pose[0]
            frame.move_display_window_to(self.centre)
        if self.camera == "follow" or frame.get_size() != self.road_layer.get_size():
            frame.fill(ROAD_GREY)  # the road layer does not cover the whole frame
        offset = (self.road_layer.origin - frame.origin) * self.scaling
        frame.blit(self.road_layer, (round(offset[0]), round(offset[1])))
        self._draw_emergency_lanes()
        self._draw_vehicles()
        self._draw_signals()
        self._draw_status()
        if self.window is not None:
            self.window.blit(frame, (0, 0))
            pygame.display.flip()
            pygame.event.pump()  # keep the window responsive
            self.clock.tick(self.env.metadata["render_fps"])
            return None
        return np.transpose(pygame.surfarray.array3d(frame), axes=(1, 0, 2)).copy()

    def close(self) -> None:
        """Release the window, if any."""
        if self.window is not None:
            pygame.display.quit()
            self.window = None

    # ------------------------------------------------------------ drawing
    def _pixels(self, xy: np.ndarray, surface: WorldSurface | None = None) -> np.ndarray:
        origin = (surface or self.frame).origin
        return np.rint((xy - origin) * self.scaling).astype(np.int64)

    def _poses(self, slots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        vf, vi = self.env.core.vf, self.env.core.vi
        return self.geometry.pose(vi[K.I_LANE, slots], vf[K.F_POS, slots] - vf[K.F_LEN, slots] / 2)

    def _draw_vehicles(self) -> None:
        core, frame, px = self.env.core, self.frame, self.scaling
        slots = core.alive()
        if slots.size == 0:
            return
        vf, vi = core.vf, core.vi
        xy, heading = self._poses(slots)
        cls = vi[K.I_CLASS, slots]
        is_ev = cls == K.CLASS_EV
        length = vf[K.F_LEN, slots]
        min_px = np.where(is_ev[:, None], EV_MIN_PX, CAR_MIN_PX)
        half = np.stack([length, np.where(is_ev, EV_WIDTH_M, CAR_WIDTH_M)], axis=1) * px
        half = np.maximum(half, min_px) / (2 * px)
        corners = self._pixels(_boxes(xy, heading, half).reshape(-1, 2)).reshape(-1, 4, 2).tolist()
        halted = vf[K.F_SPEED, slots] < self.env.scenario.halt_speed_mps
        for k in np.flatnonzero(~is_ev):
            colour = PARKED_COLOUR if cls[k] == K.CLASS_PARKED else HALTED_COLOUR if halted[k] else CAR_COLOUR
            pygame.draw.polygon(frame, colour, corners[k])
            pygame.draw.polygon(frame, OUTLINE, corners[k], 1)
        for k in np.flatnonzero(is_ev):  # drawn last: on top of everything it overlaps
            pygame.draw.polygon(frame, EV_COLOUR, corners[k])
            pygame.draw.polygon(frame, EV_OUTLINE, corners[k], 2)
            centre = self._pixels(xy[k])
            flash = int(core.time / SIREN_PERIOD_S) % 2
            radius = max(SIREN_MIN_PX, int(0.8 * max(length[k] * px, EV_MIN_PX[0])))
            pygame.draw.circle(frame, SIREN_COLOURS[flash], centre.tolist(), radius, 3)

    def _draw_signals(self) -> None:
        if not len(self.bar_movement):
            return
        frame = self.frame
        state = self.env.core.mov_state[self.bar_movement]
        ends = self._pixels(self.bar_ends.reshape(-1, 2)).reshape(-1, 2, 2).tolist()
        width = max(round(BAR_M * self.scaling), BAR_MIN_PX)
        for k, (a, b) in enumerate(ends):
            colour = (
                GIVE_WAY_COLOUR if self.bar_give_way[k] else SIGNAL_COLOURS.get(int(state[k]), SIGNAL_COLOURS[SIG_RED])
            )
            pygame.draw.line(frame, OUTLINE, a, b, width + 2)
            pygame.draw.line(frame, colour, a, b, width)

    def _draw_emergency_lanes(self) -> None:
        open_ = np.flatnonzero(self.env.core.em_approach_open)
        for a in open_:
            pts = self._pixels(self.bands[a])
            lo, hi = pts.min(axis=0), pts.max(axis=0) + 1
            band = pygame.Surface((hi - lo).tolist(), pygame.SRCALPHA)
            pygame.draw.polygon(band, EM_LANE_COLOUR, (pts - lo).tolist())
            self.frame.blit(band, lo.tolist())

    def _draw_status(self) -> None:
        core = self.env.core
        ambulance = "through" if core.ev_done() else "on its way" if core.ev_in_network() else "not yet in"
        text = self.font.render(
            f" t = {self.env.time:5.0f} s   ambulance: {ambulance} ", True, TEXT_COLOUR, TEXT_BACKGROUND
        )
        self.frame.blit(text, (4, 4))


def record_video(env: Env, video_folder: str, **kwargs: Any) -> Env:
    """Return ``env`` (made with ``render_mode="rgb_array"``) wrapped in gymnasium's ``RecordVideo``, with the
    frames inside each step captured too: ``video_frames_per_s`` per simulated second (config), played in real
    time (the env's ``metadata["render_fps"]``). ``kwargs`` go to ``RecordVideo`` (``episode_trigger``,
    ``video_length``, ``name_prefix``, ``fps``...). Needs the ``video`` extra (moviepy)."""
    from gymnasium.wrappers import RecordVideo

    video = RecordVideo(env, video_folder, **kwargs)
    env.unwrapped.set_record_video_wrapper(video)
    return video
