"""The Corridor-v2 / Grid-v2 observation, its decoder, and the ground truth every env's sensors measure.

The observation is one flat ``Box`` in [0, 1] of sensor readings (``J`` junctions, ``A``
approaches numbered as in the network's lane graph, ``R`` approach lanes in all, approach by
approach, lane 0 the median lane; ``P`` the most phases a junction has), in order:

==============  =======  =====================================================================
feature         size     value in obs (physical / scale, clipped to [0, 1])
==============  =======  =====================================================================
lane_count      R        detector count [veh] / lane capacity
lane_queue      R        detector count of halted vehicles [veh] / lane capacity
lane_occupancy  R        detector occupancy [fraction of time]
phase           J P      one-hot per junction: phase shown (or being cleared); unused past its phases
signal_state    3 J      one-hot per junction: green, yellow, all-red
time_in_state   J        seconds in the current signal state / ``TIME_SCALE_S``
emergency_lane  A        1 where the approach's emergency lane is open
ev_detected     A        1 where the ambulance detectors report an ambulance
ev_distance     A        reported distance to the stop line [m] / distance scale; 0 if none
ev_dispatched   1        1 while the ambulance is dispatched (waiting to enter or in the network)
ev_route        A        1 on approaches still on its planned path, from its last detected position
==============  =======  =====================================================================

Lane capacity is lane length / jam spacing (vehicle length plus jam gap), at least 1;
the distance scale is the detection range, or the longest approach if shorter. So
counts saturate at the capacity, time in state at ``TIME_SCALE_S`` = 60 s and distances
at the distance scale. ``env.unwrapped.decode(obs)`` returns a
:class:`NetworkObservation`: every field in physical units (vehicles, metres, seconds;
phases as ints, signal states as names, flags as bools); under ``sensing="perfect"`` it
equals the ground truth below saturation, up to float32 rounding.

The ground truth comes from ``lane_truth`` (compiled, used by every env): one pass over
the vehicles fills per-lane counts, halted counts, occupied length and vehicles in the
actuated detection zone, and finds the ambulance. :mod:`evcorridor.sensing` turns it
into the readings above; the truth itself only goes to ``info["truth"]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, types

from evcorridor.sensing import detectors
from evcorridor.sensing.detectors import noisy_lane
from evcorridor.sim import binding, core
from evcorridor.sim import kernel as K
from evcorridor.sim.core import entry_backlog

TIME_SCALE_S = 60.0  # time in signal state: observed value 1 from this many seconds on [s]
SIGNAL_STATES: tuple[str, ...] = ("green", "yellow", "all-red")
"""Names of the signal states, in the order of the ``signal_state`` one-hots."""


BLOCKS: tuple[str, ...] = (
    "lane_count",
    "lane_queue",
    "lane_occupancy",
    "phase",
    "signal_state",
    "time_in_state",
    "emergency_lane",
    "ev_detected",
    "ev_distance",
    "ev_dispatched",
    "ev_route",
)
"""The network observation's blocks, in vector order (``B_*`` index them)."""
(
    B_LANE_COUNT,
    B_LANE_QUEUE,
    B_LANE_OCCUPANCY,
    B_PHASE,
    B_SIGNAL_STATE,
    B_TIME_IN_STATE,
    B_EMERGENCY_LANE,
    B_EV_DETECTED,
    B_EV_DISTANCE,
    B_EV_DISPATCHED,
    B_EV_ROUTE,
) = range(len(BLOCKS))


class BlockLayout:
    """A flat observation made of named blocks; subclasses define ``sizes`` in vector order."""

    @property
    def sizes(self) -> dict[str, int]:
        """Return block name -> width, in vector order."""
        raise NotImplementedError

    @property
    def slices(self) -> dict[str, slice]:
        """Return block name -> slice of the flat vector."""
        out, i = {}, 0
        for name, w in self.sizes.items():
            out[name] = slice(i, i + w)
            i += w
        return out

    @property
    def size(self) -> int:
        """Return the length of the flat observation."""
        return sum(self.sizes.values())

    def blocks(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        """Return ``obs`` (one flat observation) as float64 blocks by name; raises ValueError on a wrong size."""
        obs = np.asarray(obs, dtype=np.float64).reshape(-1)
        if obs.shape[0] != self.size:
            raise ValueError(f"observation has {obs.shape[0]} values, the layout expects {self.size}")
        return {name: obs[sl] for name, sl in self.slices.items()}


@dataclass(frozen=True)
class NetworkObservationLayout(BlockLayout):
    """Blocks of the network observation, and the scales to undo."""

    approach_n: np.ndarray  # int [A] lanes of each approach (its detector rows, median lane first)
    approach_junction: np.ndarray  # int [A] junction each approach ends at
    n_junctions: int
    n_phases: int  # one-hot width per junction: the most phases any junction has
    lane_capacity: np.ndarray  # [rows] approach lane capacity [veh], rows approach by approach
    ev_distance_scale_m: float  # [m]

    @property
    def n_approaches(self) -> int:
        """Return the number of approaches."""
        return int(self.approach_n.shape[0])

    @property
    def n_max(self) -> int:
        """Return the most lanes any approach has (the width of decoded per-lane arrays)."""
        return int(self.approach_n.max())

    @property
    def sizes(self) -> dict[str, int]:
        """Return block name -> width, in vector order."""
        n_j, n_app = self.n_junctions, self.n_approaches
        n_rows = int(self.approach_n.sum())
        widths = {
            "lane_count": n_rows,
            "lane_queue": n_rows,
            "lane_occupancy": n_rows,
            "phase": n_j * self.n_phases,
            "signal_state": n_j * 3,
            "time_in_state": n_j,
            "emergency_lane": n_app,
            "ev_detected": n_app,
            "ev_distance": n_app,
            "ev_dispatched": 1,
            "ev_route": n_app,
        }
        return {name: widths[name] for name in BLOCKS}

    def starts(self) -> np.ndarray:
        """Return each block's offset in the flat vector, indexed by ``B_*`` (what ``assemble`` writes by)."""
        return np.array([sl.start for sl in self.slices.values()], dtype=np.int64)

    def row_start(self) -> np.ndarray:
        """Return [A + 1]: approach ``a``'s lanes are detector rows ``start[a]`` .. ``start[a + 1] - 1``."""
        return np.concatenate([[0], np.cumsum(self.approach_n)]).astype(np.int64)

    def per_lane(self, rows: np.ndarray, fill: float = 0.0) -> np.ndarray:
        """Return a per-row array as [A, n_max] (approach, lane; median lane first), ``fill`` past an
        approach's lanes."""
        out = np.full((self.n_approaches, self.n_max), fill, dtype=np.float64)
        mask = np.arange(self.n_max)[None, :] < self.approach_n[:, None]
        out[mask] = rows
        return out

    def junction_index(self, j: int) -> dict[str, np.ndarray]:
        """Return block name -> the flat-vector indices of junction ``j``'s entries (its approach lanes,
        phase, signal, its approaches; ``ev_dispatched`` is network-wide and belongs to every junction)."""
        off = {name: sl.start for name, sl in self.slices.items()}
        p = self.n_phases
        apps = np.flatnonzero(self.approach_junction == j)
        start = self.row_start()
        rows = np.concatenate([np.arange(start[a], start[a + 1]) for a in apps])
        own = {
            "lane_count": rows,
            "lane_queue": rows,
            "lane_occupancy": rows,
            "phase": j * p + np.arange(p),
            "signal_state": j * 3 + np.arange(3),
            "time_in_state": np.array([j]),
            "emergency_lane": apps,
            "ev_detected": apps,
            "ev_distance": apps,
            "ev_dispatched": np.array([0]),
            "ev_route": apps,
        }
        return {name: (off[name] + own[name]).astype(np.intp) for name in self.sizes}


@dataclass(frozen=True)
class NetworkObservation:
    """A decoded network observation in physical units; approach ids as in ``env.unwrapped.network.graph``
    (``approach_junction``, ``approach_arm``). Per-lane arrays are [A, n_max], 0 past an approach's lanes."""

    lane_count: np.ndarray  # float [A, n_max]: vehicles the detectors report per approach lane [veh]; max: capacity
    lane_queue: np.ndarray  # float [A, n_max]: halted vehicles reported per approach lane [veh]; max: capacity
    lane_occupancy: np.ndarray  # float [A, n_max]: fraction of time each detector is covered, 0 .. 1
    phase: np.ndarray  # int [J]: phase shown by each junction, or being cleared during yellow / all-red
    signal_state: tuple[str, ...]  # [J]: "green", "yellow" or "all-red"
    time_in_state_s: np.ndarray  # float [J]: seconds in the current signal state [s]; saturates at TIME_SCALE_S
    emergency_lane: np.ndarray  # bool [A]: the approach's emergency lane is open
    ev_detected: np.ndarray  # bool [A]: the ambulance detectors report an ambulance on the approach
    ev_distance_m: np.ndarray  # float [A]: its reported distance to the stop line [m], 0 if none; max: the scale
    ev_dispatched: bool  # the ambulance is waiting to enter or in the network
    ev_route: np.ndarray  # bool [A]: the approach is still on its planned path

    def __getitem__(self, name: str) -> np.ndarray | tuple[str, ...] | bool:
        """Return field ``name`` (``decode`` used to return a dict; ``d["ev_detected"]`` still reads the field)."""
        if name not in self.__dataclass_fields__:
            raise KeyError(
                f"{name!r} is not a field of NetworkObservation; fields: {', '.join(self.__dataclass_fields__)}"
            )
        return getattr(self, name)


def decode_network(obs: np.ndarray, layout: NetworkObservationLayout) -> NetworkObservation:
    """Return the named, physical-unit view of one flat network observation (``env.unwrapped.decode(obs)``).

    A layout of one junction with four two-lane approaches and two phases:

    >>> layout = NetworkObservationLayout(
    ...     approach_n=np.array([2, 2, 2, 2]), approach_junction=np.zeros(4, dtype=np.int64), n_junctions=1,
    ...     n_phases=2, lane_capacity=np.full(8, 20.0), ev_distance_scale_m=300.0)
    >>> layout.size, layout.slices["phase"]
    (47, slice(24, 26, None))
    >>> obs = np.zeros(layout.size)
    >>> obs[layout.slices["lane_queue"]][2] = 0.25  # approach 1, median lane: a quarter of its 20 vehicles
    >>> obs[layout.slices["phase"]][1] = 1.0
    >>> obs[layout.slices["signal_state"]][0] = 1.0
    >>> d = decode_network(obs, layout)
    >>> d.lane_queue[1].tolist(), d.phase.tolist(), d.signal_state
    ([5.0, 0.0], [1], ('green',))
    """
    b = layout.blocks(obs)
    n_j = layout.n_junctions
    states = np.argmax(b["signal_state"].reshape(n_j, 3), axis=1)
    return NetworkObservation(
        lane_count=layout.per_lane(b["lane_count"] * layout.lane_capacity),
        lane_queue=layout.per_lane(b["lane_queue"] * layout.lane_capacity),
        lane_occupancy=layout.per_lane(b["lane_occupancy"]),
        phase=np.argmax(b["phase"].reshape(n_j, layout.n_phases), axis=1),
        signal_state=tuple(SIGNAL_STATES[s] for s in states),
        time_in_state_s=b["time_in_state"] * TIME_SCALE_S,
        emergency_lane=b["emergency_lane"] > 0.5,
        ev_detected=b["ev_detected"] > 0.5,
        ev_distance_m=b["ev_distance"] * layout.ev_distance_scale_m,
        ev_dispatched=bool(b["ev_dispatched"][0] > 0.5),
        ev_route=b["ev_route"] > 0.5,
    )


@njit(cache=True, error_model="numpy")
def lane_truth(vf, vi, order, sf, si, lane_row, lane_site, g_length, zone_m, truth, ev_truth):
    """Fill ``truth`` [4, rows] per detector row (``lane_row[lane]``, -1: none): count, queue, occupied length [m],
    vehicles within ``zone_m`` of the stop line; and ``ev_truth`` = [ambulance site (``lane_site`` of its lane:
    approach id, -1 if not on an approach), its distance to the stop line [m]]. Returns None."""
    truth[:] = 0.0
    for k in range(si[K.SI_N]):
        s = order[k]
        if vi[K.I_ALIVE, s] == 0 or vi[K.I_CLASS, s] == K.CLASS_PARKED:
            continue
        ln = vi[K.I_LANE, s]
        r = lane_row[ln]
        if r < 0:
            continue
        truth[0, r] += 1.0
        truth[2, r] += vf[K.F_LEN, s]
        if vf[K.F_SPEED, s] < sf[K.SF_HALT]:
            truth[1, r] += 1.0
        if g_length[ln] - vf[K.F_POS, s] < zone_m:
            truth[3, r] += 1.0
    ev_truth[0] = -1.0
    ev_truth[1] = 0.0
    ev = si[K.SI_EV_SLOT]
    if ev >= 0:
        ln = vi[K.I_LANE, ev]
        if lane_site[ln] >= 0:
            ev_truth[0] = lane_site[ln]
            ev_truth[1] = g_length[ln] - vf[K.F_POS, ev]


def _compile_sense_lanes():
    """Return the compiled ``sense_lanes``, made in a factory whose closure holds a digest of the modules it
    compiles in: its cache key follows those files (see :mod:`evcorridor.sim.binding`)."""
    sources = binding.source_digest(K, detectors, core)

    @njit(cache=True, error_model="numpy")
    def sense_lanes(
        row,
        first,
        zone_m,
        vf,
        vi,
        order,
        sf,
        si,
        lane_row,
        lane_site,
        g_length,
        truth,
        ev_truth,
        row_len,
        block,
        params,
        kept,
        dropped,
        arr_t,
        arr_n,
        arr_ptr,
        entry_approach,
        approach_rows,
        queues,
        queue_stats,
    ):
        """One step's sensing: ``lane_truth``; every detector row measured (``noisy_lane`` with ``block[row]``,
        occupancy = occupied length / ``row_len``, at most 1); ``queues`` [A] = true halted vehicles per
        approach (rows ``approach_rows[a]`` .. ``approach_rows[a + 1] - 1``), plus the backlog of the entry into it; ``queue_stats`` = [their sum,
        their maximum]. Returns None."""
        sources  # noqa: B018  (referenced: a closure value)
        lane_truth(vf, vi, order, sf, si, lane_row, lane_site, g_length, zone_m, truth, ev_truth)
        for r in range(truth.shape[1]):
            occ = min(truth[2, r] / row_len[r], 1.0)
            noisy_lane(r, truth[0, r], truth[1, r], occ, block, row, first, params, kept, dropped)
        for a in range(queues.shape[0]):
            q = 0.0
            for r in range(approach_rows[a], approach_rows[a + 1]):
                q += truth[1, r]
            queues[a] = q
        t = sf[K.SF_TIME] + 1e-9
        for e in range(entry_approach.shape[0]):
            queues[entry_approach[e]] += entry_backlog(arr_t, arr_n, arr_ptr, e, t)
        total, worst = 0.0, queues[0]
        for a in range(queues.shape[0]):
            total += queues[a]
            worst = max(worst, queues[a])
        queue_stats[0] = total
        queue_stats[1] = worst

    return sense_lanes


sense_lanes = _compile_sense_lanes()
SENSE_LANES_SCALARS = (types.int64, types.boolean, types.float64)  # row, first, zone_m
ASSEMBLE_SCALARS = (types.int64, types.float64)  # assemble's n_phases, distance_scale_m


@njit(cache=True, error_model="numpy")
def assemble(
    n_phases, distance_scale_m, out, start, reading, row_cap, sig_i, sig_f, si, em_open, detected, distance_m, on_route
):
    """Write the flat observation into ``out``, each block from its offset ``start[B_*]`` (the layout's
    own, :meth:`NetworkObservationLayout.starts`), from the detector ``reading`` [3, rows] (count,
    queue, occupancy), the ambulance detections and the core's signal and ambulance state. Returns None."""
    n_rows = reading.shape[1]
    n_j = sig_i.shape[0]
    n_app = em_open.shape[0]
    for r in range(n_rows):
        out[start[B_LANE_COUNT] + r] = min(reading[0, r] / row_cap[r], 1.0)
        out[start[B_LANE_QUEUE] + r] = min(reading[1, r] / row_cap[r], 1.0)
        out[start[B_LANE_OCCUPANCY] + r] = reading[2, r]
    out[start[B_PHASE] : start[B_PHASE] + n_j * n_phases] = 0.0
    out[start[B_SIGNAL_STATE] : start[B_SIGNAL_STATE] + n_j * 3] = 0.0
    for j in range(n_j):
        out[start[B_PHASE] + j * n_phases + sig_i[j, K.G_PHASE]] = 1.0
        out[start[B_SIGNAL_STATE] + j * 3 + sig_i[j, K.G_STATE]] = 1.0
        out[start[B_TIME_IN_STATE] + j] = min(sig_f[j, 0] / TIME_SCALE_S, 1.0)
    for a in range(n_app):
        out[start[B_EMERGENCY_LANE] + a] = 1.0 if em_open[a] else 0.0
        out[start[B_EV_DETECTED] + a] = 1.0 if detected[a] else 0.0
        out[start[B_EV_DISTANCE] + a] = min(distance_m[a] / distance_scale_m, 1.0)
        out[start[B_EV_ROUTE] + a] = on_route[a]
    ev_state = si[K.SI_EV_STATE]
    out[start[B_EV_DISPATCHED]] = 1.0 if ev_state == K.EV_WAITING or ev_state == K.EV_IN_NETWORK else 0.0
