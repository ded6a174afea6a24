"""The core's car following against highway-env's own ``IDMVehicle``.

A platoon of five vehicles drives on one lane towards a standing obstacle, in the
core and in highway-env, with the same initial state and the same time step
(1/15 s, highway-env's default simulation frequency). The core runs the
``"highway-env"`` preset (IDMVehicle's constants: a = 3, b = 5, DISTANCE_WANTED = 10 m
centre to centre, T = 1.5 s, delta = 4, acceleration clip 6).

* Core: the platoon is on the median lane of the S approach with turn = left; the
  signal stays on phase 0 (NS through + right), so SL is red and the stop line is
  the leader's standing obstacle. A left-turner in the median lane cannot change
  lanes (lane 1 does not serve lefts), so the platoon stays in one lane.
* highway-env: one straight lane starting at x = 0 (so the lane coordinate of a front
  bumper is the core's ``F_POS``), an ``Obstacle`` placed where highway-env's IDM gap
  (centre to centre) equals the kernel's gap to the stop line (``kernel._line_gap``).

What is compared, and why in two parts: highway-env's IDM, approaching a standing
obstacle, undershoots its jam distance (by about 0.73 m in continuous time, 0.78 m
with dt = 1/15) and then *reverses* (speeds down to about -0.33 m/s) back to the
equilibrium gap; ``Vehicle.step`` never clips the speed at zero. The core clips
speeds at zero (vehicles do not back up) and, since the undershoot is larger than
``LINE_MARGIN`` = 0.5 m, the leader reaches the stop line and the kernel's
red-light safety net stops it 1 mm before the line (``SI_HARD_STOPS``). So over
40 s the raw trajectories cannot agree to centimetres, by design. The tests check:

1. raw ``IDMVehicle``: identical trajectories until the first moment highway-env
   reverses or its leader passes the stop line (about 13.5 s);
2. ``IDMVehicle`` plus exactly those two constraints (speed clipped at zero, front
   bumper held before the red stop line): identical trajectories over all 40 s.

"Identical" means max abs error < 1e-6 m in position and < 1e-6 m/s in speed: both
implementations perform the same floating-point operations in the same order, so
only rounding differs (observed < 1e-13). That is far tighter than the 0.05 m /
0.05 m/s that a fidelity check needs.
"""

from __future__ import annotations

import numpy as np
import pytest
from constructed import movement_id
from highway_env.road.road import Road, RoadNetwork
from highway_env.vehicle.behavior import IDMVehicle
from highway_env.vehicle.objects import Obstacle

from evcorridor.network.intersection import build_intersection
from evcorridor.network.lane_graph import PERM_NORMAL, SIG_RED
from evcorridor.scenario.config import APPROACHES, IntersectionConfig
from evcorridor.sim import kernel as K
from evcorridor.sim.core import CoreSettings, TrafficCore
from evcorridor.sim.demand import ArrivalSchedule
from evcorridor.sim.params import PRESETS

DT = 1.0 / 15.0  # highway-env's default simulation frequency (15 Hz)
DURATION_S = 40.0
TOL_POS = 1e-6  # [m]
TOL_SPEED = 1e-6  # [m/s]
TURN_LEFT = 0
APPROACH = APPROACHES.index("S")
# Platoon, leader first: front-bumper positions [m] along the approach lane and speeds
# [m/s]. Centre-to-centre gaps (25-28 m) exceed the jam distance; the second vehicle is
# faster than the leader, so it has to brake before the leader does.
FRONTS = np.array([120.0, 95.0, 68.0, 40.0, 12.0])
SPEEDS = np.array([12.0, 13.9, 11.0, 13.0, 9.0])
# The kernel's red-light safety net puts a vehicle this far before the line (kernel.py,
# integration step: ``x_new = g_length[ln] - 1e-3``).
HARD_STOP_BACKOFF = 1e-3  # [m]


class CoreConstrainedIDMVehicle(IDMVehicle):
    """highway-env's IDMVehicle with the core's two hard constraints added after each step:
    the speed is clipped at zero, and the front bumper never reaches ``stop_line``."""

    stop_line = np.inf  # lane coordinate of the red stop line [m]
    hard_stops = 0

    def step(self, dt: float) -> None:
        super().step(dt)
        if self.speed < 0.0:
            self.speed = 0.0
        if self.position[0] + self.LENGTH / 2 >= self.stop_line:
            self.position[0] = self.stop_line - HARD_STOP_BACKOFF - self.LENGTH / 2
            self.speed = 0.0
            self.hard_stops += 1


def _place(core: TrafficCore, lane: int, front: float, speed: float, turn: int) -> int:
    """Write one ordinary vehicle into the core's arrays as ``kernel._insert`` does."""
    s = int(core.free_slots[core.free_slots[0]])
    core.free_slots[0] -= 1
    core.vf[:, s] = 0.0
    core.vf[K.F_POS, s] = front
    core.vf[K.F_SPEED, s] = speed
    core.vf[K.F_LEN, s] = core.settings.vehicle_length_m
    core.vf[K.F_V0F, s] = 1.0
    core.vi[:, s] = 0
    core.vi[K.I_ALIVE, s] = 1
    core.vi[K.I_LANE, s] = lane
    core.vi[K.I_CLASS, s] = K.CLASS_CAR
    core.vi[K.I_TURN, s] = turn
    core.vi[K.I_ORIGIN, s] = APPROACH
    core.vi[K.I_LASTCONN, s] = -1
    core.order[core.si[K.SI_N]] = s
    core.si[K.SI_N] += 1
    core.si[K.SI_ENTERED] += 1
    return s


@pytest.fixture(scope="module")
def setup():
    """Return the network, the platoon's lane and the driver parameters (preset "highway-env")."""
    cfg = IntersectionConfig(idm_preset="highway-env")
    net = build_intersection(cfg)
    g = net.graph
    lane = int(g.entry_lanes[APPROACH, 0])  # median lane: serves only the left turn
    # The platoon cannot leave its lane: no lane to the left, the right one serves no left turn.
    assert g.left[lane] < 0
    c_right = g.conn[int(g.right[lane]), TURN_LEFT]
    assert c_right < 0 or g.perm[c_right] != PERM_NORMAL
    assert "SL" not in net.phases[0]
    params = PRESETS[cfg.idm_preset]
    # The preset is IDMVehicle's constants, unchanged.
    assert (params.a, -params.b, params.T, params.delta, params.acc_max) == (
        IDMVehicle.COMFORT_ACC_MAX,
        IDMVehicle.COMFORT_ACC_MIN,
        IDMVehicle.TIME_WANTED,
        IDMVehicle.DELTA,
        IDMVehicle.ACC_MAX,
    )
    assert params.s0 == IDMVehicle.DISTANCE_WANTED and not params.length_in_gap
    assert CoreSettings().vehicle_length_m == IDMVehicle.LENGTH
    return net, lane, params


def _run_core(setup) -> tuple[np.ndarray, np.ndarray, TrafficCore]:
    net, lane, params = setup
    g = net.graph
    core = TrafficCore(g, params, CoreSettings(dt=DT))
    n_app = g.entry_lanes.shape[0]
    no_arrivals = ArrivalSchedule(
        np.full((n_app, 1), np.inf),
        np.zeros((n_app, 1), dtype=np.int64),
        np.ones((n_app, 1)),
        np.zeros(n_app, dtype=np.int64),
    )
    core.reset(no_arrivals, ev_time=np.inf, ev_approach=0, ev_turn=1)
    core.request_phase(0, 0)  # stays on phase 0: SL red throughout
    slots = [_place(core, lane, x, v, TURN_LEFT) for x, v in zip(FRONTS, SPEEDS, strict=True)]
    n = int(round(DURATION_S / DT))
    pos, speed = np.zeros((n, len(slots))), np.zeros((n, len(slots)))
    for k in range(n):
        core.advance(DT)
        assert core.mov_state[movement_id("SL")] == SIG_RED
        pos[k], speed[k] = core.vf[K.F_POS, slots], core.vf[K.F_SPEED, slots]
    assert (core.vi[K.I_LANE, slots] == lane).all(), "the platoon changed lanes"
    assert (core.vi[K.I_ALIVE, slots] == 1).all()
    assert core.si[K.SI_COLLISIONS] == 0
    return pos, speed, core


def _run_highway_env(setup, vehicle_cls: type[IDMVehicle]) -> tuple[np.ndarray, np.ndarray, list[IDMVehicle]]:
    net, lane, params = setup
    g = net.graph
    length, vmax = float(g.length[lane]), float(g.speed[lane])
    half = IDMVehicle.LENGTH / 2
    # The kernel's IDM gap to a red stop line is linear in the front bumper's distance to
    # it, with slope 1: it is the centre-to-centre distance to an obstacle at this x.
    p = params.as_array()
    obstacle_x = -half + K._line_gap(length, p)
    assert obstacle_x == pytest.approx(60.0 - half + K._line_gap(length - 60.0, p), abs=1e-12)
    assert obstacle_x == pytest.approx(length - K.LINE_MARGIN + params.s0 - half)
    network = RoadNetwork.straight_road_network(lanes=1, length=length + 100.0, speed_limit=vmax)
    road = Road(network=network, np_random=np.random.RandomState(0))
    vehicles = []
    for x, v in zip(FRONTS, SPEEDS, strict=True):
        veh = vehicle_cls(road, [x - half, 0.0], heading=0.0, speed=v, target_speed=vmax, enable_lane_change=False)
        veh.stop_line = length
        road.vehicles.append(veh)
        vehicles.append(veh)
    road.objects.append(Obstacle(road, [obstacle_x, 0.0]))
    # Same desired speed on both sides: target speed = highway-env's lane speed limit =
    # the core's lane speed (times v0_factor 1).
    assert vehicles[0].lane.speed_limit == vmax == g.speed[lane]
    n = int(round(DURATION_S / DT))
    pos, speed = np.zeros((n, len(vehicles))), np.zeros((n, len(vehicles)))
    for k in range(n):
        road.act()
        road.step(DT)
        pos[k] = [veh.position[0] + half for veh in vehicles]
        speed[k] = [veh.speed for veh in vehicles]
    assert not any(veh.crashed for veh in vehicles)
    assert all(abs(veh.position[1]) < 1e-9 and abs(veh.heading) < 1e-9 for veh in vehicles)
    return pos, speed, vehicles


def test_core_matches_idmvehicle_until_highway_env_reverses(setup):
    """Raw IDMVehicle: identical until highway-env first has a negative speed or a vehicle
    past the stop line (the two things the core does not allow)."""
    length = float(setup[0].graph.length[setup[1]])
    pos_c, speed_c, _ = _run_core(setup)
    pos_h, speed_h, _ = _run_highway_env(setup, IDMVehicle)
    bad = (speed_h < 0.0).any(axis=1) | (pos_h >= length).any(axis=1)
    k_end = int(np.argmax(bad)) if bad.any() else len(bad)
    t_end = k_end * DT
    err_x = np.abs(pos_c[:k_end] - pos_h[:k_end]).max()
    err_v = np.abs(speed_c[:k_end] - speed_h[:k_end]).max()
    print(
        f"\nraw IDMVehicle: identical for {t_end:.2f} s, max |dx| = {err_x:.2e} m, max |dv| = {err_v:.2e} m/s;"
        f" over {DURATION_S:.0f} s (after reversal): max |dx| = {np.abs(pos_c - pos_h).max():.2f} m,"
        f" max |dv| = {np.abs(speed_c - speed_h).max():.2f} m/s, min highway-env speed = {speed_h.min():.2f} m/s"
    )
    # The window covers the leader's braking from 13 m/s to a crawl and the first
    # follower's braking behind it (the others start braking later).
    assert t_end > 12.0
    braked = speed_c[:k_end].max(axis=0) - speed_c[k_end - 1]
    assert speed_c[k_end - 1, 0] < 1.5 and braked[0] > 12.0
    assert braked[1] > 7.0
    assert err_x < TOL_POS
    assert err_v < TOL_SPEED


def test_core_matches_idmvehicle_with_core_constraints_for_40s(setup):
    """IDMVehicle with speeds clipped at zero and the front bumper held before the red line:
    identical for the full 40 s, down to the same number of stop-line safety-net stops."""
    pos_c, speed_c, core = _run_core(setup)
    pos_h, speed_h, vehicles = _run_highway_env(setup, CoreConstrainedIDMVehicle)
    err_x = np.abs(pos_c - pos_h).max(axis=0)
    err_v = np.abs(speed_c - speed_h).max(axis=0)
    print(
        f"\nconstrained IDMVehicle, {DURATION_S:.0f} s: max |dx| per vehicle = {np.array2string(err_x, precision=2)} m,"
        f" max |dv| = {np.array2string(err_v, precision=2)} m/s"
    )
    assert (err_x < TOL_POS).all()
    assert (err_v < TOL_SPEED).all()
    assert core.si[K.SI_HARD_STOPS] == sum(veh.hard_stops for veh in vehicles)
    # By the end the whole platoon stands in a queue behind the stop line.
    assert (speed_c[-1] == 0.0).all()
    assert (np.diff(pos_c[-1]) < -IDMVehicle.LENGTH).all()
