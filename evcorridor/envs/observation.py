"""The intersection observation: one flat ``Box`` in [0, 1], and its decoder.

A DQN reads the flat vector; hand-written controllers call :func:`decode` and read
named fields in physical units, so both see exactly the same information.

The junction is observed through :mod:`evcorridor.sensing`, as Corridor-v2 and Grid-v2
are: lane detectors on every approach and exit lane (count, queue and occupancy noise,
dropout) and ambulance detectors on the four approaches (range, latency, precision,
recall, distance noise), set by ``sensing`` (default ``"default"``, noisy; ``"perfect"``
is the ground truth) and the ``detector_noise_std_veh`` / ``ev_detection_*`` overrides.
Only dispatch data is exact: whether the ambulance is dispatched and its route (approach
and turn), as the operator of Corridor-v2 / Grid-v2 knows its planned path. The ground
truth the sensors measure goes to ``info["truth"]`` (``ev_approach``, ``ev_distance_m``).

Layout (``n`` lanes per road, ``P`` phases), in order:

=================  ==========  ====================================================================
feature            size        value in obs (physical / scale, clipped to [0, 1])
=================  ==========  ====================================================================
lane_count         4 * n       detector count on each approach lane [veh] / lane capacity
lane_queue         4 * n       detector count of halted vehicles (< halt speed) [veh] / lane capacity
lane_occupancy     4 * n       detector occupancy of each approach lane [fraction of time]
exit_count         4 * n       detector count on each exit lane [veh] / exit lane capacity
phase              P           one-hot: phase shown (or being cleared)
signal_state       3           one-hot: green, yellow, all-red
time_in_state      1           seconds in the current signal state / TIME_SCALE_S
emergency_lane     5           one-hot: closed, open on N, E, S, W
ev_dispatched      1           dispatch: the ambulance is waiting to enter or in the network
ev_approach        4           dispatch: one-hot of the approach it comes by (0 when not dispatched)
ev_turn            3           dispatch: one-hot of its turn, left, through, right (0 when not dispatched)
ev_detected        4           per approach: the ambulance detectors report an ambulance
ev_distance        4           per approach: reported distance to the stop line [m] / distance scale; 0 if none
=================  ==========  ====================================================================

Lane order is approach-major (N, E, S, W), lane 0 (median) first; exits likewise by
the arm they leave by. Lane capacity is lane length / jam spacing (vehicle length plus
jam gap), at least 1; the distance scale is the detection range, or the approach length
if shorter. So counts saturate at the capacity, time in state at ``TIME_SCALE_S`` = 60 s
and distances at the distance scale. Under ``sensing="perfect"`` the observation is the
ground truth: exact counts, the ambulance detected on its approach at every step with
its exact distance, never elsewhere.

What became of the ground truth this env observed before it had sensors: lane counts,
queues and exit counts are detector readings and ``lane_occupancy`` is new; the entry ``backlog``
(vehicles held before the network, seen by no detector) is gone, as in Corridor-v2 and
Grid-v2 (it still counts in the reward and metrics); ``ev_present`` is ``ev_dispatched``;
the ambulance's position (``ev_waiting``, ``ev_on_approach``, ``ev_in_box``, one
``ev_distance`` / approach length, ``ev_speed``) is replaced by the detections per
approach (``ev_detected``, ``ev_distance``), as in Corridor-v2 and Grid-v2.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, types

from evcorridor.envs.network_observation import SIGNAL_STATES, TIME_SCALE_S, BlockLayout
from evcorridor.sim import kernel as K

EM_CHOICES = 5  # emergency lane one-hot: closed, open on N, E, S, W
ASSEMBLE_SCALARS = (types.int64, types.int64, types.float64)  # assemble's n_phases, em_state, distance_scale_m


@dataclass(frozen=True)
class ObservationLayout(BlockLayout):
    """Slices of each feature in the flat vector, and the scales to undo."""

    n: int  # lanes per road
    n_phases: int
    lane_capacity: np.ndarray  # [4, n] approach lane capacity [veh]
    exit_capacity: np.ndarray  # [4, n] exit lane capacity [veh]
    ev_distance_scale_m: float  # [m]

    @property
    def sizes(self) -> dict[str, int]:
        """Return feature name -> width, in vector order."""
        n4 = 4 * self.n
        return {
            "lane_count": n4,
            "lane_queue": n4,
            "lane_occupancy": n4,
            "exit_count": n4,
            "phase": self.n_phases,
            "signal_state": 3,
            "time_in_state": 1,
            "emergency_lane": EM_CHOICES,
            "ev_dispatched": 1,
            "ev_approach": 4,
            "ev_turn": 3,
            "ev_detected": 4,
            "ev_distance": 4,
        }


@dataclass(frozen=True)
class IntersectionObservation:
    """A decoded observation in physical units (vehicles, metres, seconds); approaches N, E, S, W = 0 .. 3."""

    lane_count: np.ndarray  # float [4, n]: vehicles the detectors report per approach lane [veh]; max: capacity
    lane_queue: np.ndarray  # float [4, n]: halted vehicles reported per approach lane [veh]; max: capacity
    lane_occupancy: np.ndarray  # float [4, n]: fraction of time each approach detector is covered, 0 .. 1
    exit_count: np.ndarray  # float [4, n]: vehicles reported per exit lane [veh]; max: capacity
    phase: int  # phase shown, or being cleared during yellow / all-red
    signal_state: str  # "green", "yellow" or "all-red"
    time_in_state_s: float  # seconds in the current signal state [s]; saturates at TIME_SCALE_S
    emergency_lane: int  # approach whose emergency lane is open, -1 if none
    ev_dispatched: bool  # the ambulance is waiting to enter or in the network (dispatch data)
    ev_approach: int  # approach it comes by (dispatch data); -1 when not dispatched
    ev_turn: int  # 0 left, 1 through, 2 right (dispatch data); -1 when not dispatched
    ev_detected: np.ndarray  # bool [4]: the ambulance detectors report an ambulance on the approach
    ev_distance_m: np.ndarray  # float [4]: its reported distance to the stop line [m], 0 if none; max: the scale


def decode(obs: np.ndarray, layout: ObservationLayout) -> IntersectionObservation:
    """Return the named, physical-unit view of a flat observation (``env.unwrapped.decode(obs)``).

    >>> import gymnasium as gym, evcorridor
    >>> env = gym.make("EVCorridor/Intersection-v2", config={"horizon_s": 60})
    >>> obs, info = env.reset(seed=0)
    >>> d = decode(obs, env.unwrapped.layout)
    >>> d.phase, d.signal_state, d.emergency_lane, d.ev_dispatched
    (1, 'green', -1, False)
    >>> d.lane_queue.shape  # approaches N, E, S, W x lanes (median first)
    (4, 3)
    """
    b = layout.blocks(obs)
    n = layout.n

    def one_hot(name: str) -> int:
        part = b[name]
        return int(np.argmax(part)) if part.max() > 0.5 else -1

    return IntersectionObservation(
        lane_count=b["lane_count"].reshape(4, n) * layout.lane_capacity,
        lane_queue=b["lane_queue"].reshape(4, n) * layout.lane_capacity,
        lane_occupancy=b["lane_occupancy"].reshape(4, n),
        exit_count=b["exit_count"].reshape(4, n) * layout.exit_capacity,
        phase=one_hot("phase"),
        signal_state=SIGNAL_STATES[one_hot("signal_state")],
        time_in_state_s=float(b["time_in_state"][0] * TIME_SCALE_S),
        emergency_lane=one_hot("emergency_lane") - 1,
        ev_dispatched=bool(b["ev_dispatched"][0] > 0.5),
        ev_approach=one_hot("ev_approach"),
        ev_turn=one_hot("ev_turn"),
        ev_detected=b["ev_detected"] > 0.5,
        ev_distance_m=b["ev_distance"] * layout.ev_distance_scale_m,
    )


@njit(cache=True)
def assemble(n_phases, em_state, distance_scale_m, out, reading, row_cap, sig_i, sig_f, si, detected, distance_m):
    """Write the flat observation (layout in the module docstring) into ``out`` from the detector ``reading``
    [3, rows] (count, queue, occupancy; rows: the 4 n approach lanes, then the 4 n exit lanes), the ambulance
    detections and the core's signal and ambulance state. Returns None."""
    out[:] = 0.0
    n4 = row_cap.shape[0] // 2
    for x in range(n4):
        out[x] = min(reading[0, x] / row_cap[x], 1.0)
        out[n4 + x] = min(reading[1, x] / row_cap[x], 1.0)
        out[2 * n4 + x] = reading[2, x]
        out[3 * n4 + x] = min(reading[0, n4 + x] / row_cap[n4 + x], 1.0)
    o = 4 * n4
    out[o + sig_i[0, K.G_PHASE]] = 1.0
    o += n_phases
    out[o + sig_i[0, K.G_STATE]] = 1.0
    o += 3
    out[o] = min(sig_f[0, 0] / TIME_SCALE_S, 1.0)
    o += 1
    out[o + em_state] = 1.0
    o += EM_CHOICES
    ev_state = si[K.SI_EV_STATE]
    if ev_state == K.EV_WAITING or ev_state == K.EV_IN_NETWORK:
        out[o] = 1.0
        out[o + 1 + si[K.SI_EV_APPROACH]] = 1.0
        out[o + 5 + si[K.SI_EV_TURN]] = 1.0
    o += 8
    for a in range(4):
        out[o + a] = 1.0 if detected[a] else 0.0
        out[o + 4 + a] = min(distance_m[a] / distance_scale_m, 1.0)
