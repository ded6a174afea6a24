"""``TrafficCore``: owns the state arrays and calls the compiled kernel.

The env layer talks to the core only through this class: set the requested phase,
the emergency lanes, advance a number of seconds, and read counters and per-lane
state as arrays.

Scheduled times (arrivals, the ambulance's entry) are put on the substep clock at reset,
rounded up to a multiple of ``dt``: a vehicle scheduled at such a time enters at that
moment when its entry has room (the kernel places it there at the end of the substep).
With ``trip_records`` the kernel writes one record per vehicle leaving the network and the
core collects them after every kernel call (:meth:`TrafficCore.trip_table`).

>>> from evcorridor.network.intersection import build_intersection
>>> from evcorridor.scenario.config import IntersectionConfig
>>> from evcorridor.sim.demand import poisson_arrivals
>>> from evcorridor.sim.params import PRESETS
>>> cfg = IntersectionConfig(lanes=2)
>>> core = TrafficCore(build_intersection(cfg).graph, PRESETS["urban"], CoreSettings.from_config(cfg))
>>> arrivals = poisson_arrivals(np.random.default_rng(0), np.array(cfg.demand_vph), np.array(cfg.turn_ratios), 600.0)
>>> core.reset(arrivals, ev_time=np.inf, ev_approach=0)  # no ambulance
>>> core.request_phase(0, 1)  # phase 0 is green since the reset
>>> states = []
>>> for _ in range(11):
...     core.advance(1.0)
...     states.append(int(core.signal_states()[0]))
>>> states  # K.GS_GREEN 0 to its minimum green (5 s), K.GS_YELLOW 1 for 3 s, K.GS_ALL_RED 2 for 2 s
[0, 0, 0, 0, 1, 1, 1, 2, 2, 0, 0]
>>> core.current_phase(0), core.time
(1, 11.0)
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numba import njit, types

from evcorridor.network.lane_graph import KIND_APPROACH, LaneGraph
from evcorridor.scenario.config import TrafficConfig
from evcorridor.sim import binding as B
from evcorridor.sim import kernel as K
from evcorridor.sim.actuated import actuated_requests
from evcorridor.sim.demand import ArrivalSchedule
from evcorridor.sim.params import DriverParams
from evcorridor.sim.routing import reroute_away


@dataclass(frozen=True)
class CoreSettings:
    """Scalars the kernel needs besides the lane graph and the driver model."""

    dt: float = 0.2  # [s]
    min_green_s: float = 5.0
    yellow_s: float = 3.0
    all_red_s: float = 2.0
    ev_crawl_speed_mps: float = 5.0
    ev_yield_distance_m: float = 100.0
    halt_speed_mps: float = 0.1
    vehicle_length_m: float = 5.0
    ped_block_s: float = 0.0  # turning traffic yields to a walk interval this long at green start; 0: off
    critical_gap_s: float = 4.98  # give-way junctions: lag an entering driver needs to the next priority vehicle [s]
    # signals: lag a permitted turn needs to the next vehicle of a movement it crosses (HCM 6th ed.'s permitted
    # left turn, Ch. 31: 4.5 s) [s]
    permitted_gap_s: float = 4.5
    ped_exclusive: bool = False  # the walk interval holds every movement of the junction (not only turning traffic)
    # give-way junctions: a driver standing where it gives way (just before its line) needs the critical headway
    # exactly, its start-up to the line counted in (Roundabout-v3); False: on top of it (Roundabout-v2, and imported
    # priority junctions, where it let a driver in too close on cologne8: the checker found one entry in front of a
    # priority vehicle and one merge out of order in 40 random-phase episodes)
    give_way_head_start: bool = False
    # give-way and permitted entries: a priority driver may speed up to each road's own limit on its way to the
    # meeting point (False: to the limit of the path it takes there, the roundabout's rule; a driver on a faster road
    # before a slow turn got there sooner than that: cologne8's soak, seeds 21 and 37)
    lag_by_segments: bool = True

    @classmethod
    def from_config(cls, cfg: TrafficConfig, **overrides: float | bool) -> CoreSettings:
        """Return the settings an env config implies (``overrides`` win)."""
        values = {
            "dt": cfg.dt,
            "min_green_s": cfg.min_green_s,
            "yellow_s": cfg.yellow_s,
            "all_red_s": cfg.all_red_s,
            "ev_crawl_speed_mps": cfg.ev_red_crawl_speed_mps,
            "ev_yield_distance_m": cfg.ev_yield_distance_m,
            "halt_speed_mps": cfg.halt_speed_mps,
            "vehicle_length_m": cfg.vehicle_length_m,
        }
        values.update(overrides)
        return cls(**values)


@njit(cache=True, error_model="numpy")
def entry_backlog(arr_t, arr_n, arr_ptr, entry, t):
    """Return how many vehicles have arrived at ``entry`` by time ``t`` [s] but not entered yet (arrival
    times are sorted and every vehicle entered has arrived: the scan starts at the next one to enter)."""
    k = arr_ptr[entry]
    while k < arr_n[entry] and arr_t[entry, k] <= t:
        k += 1
    return k - arr_ptr[entry]


@njit(cache=True, error_model="numpy")
def _entry_backlogs(arr_t, arr_n, arr_ptr, t, out):
    """Write every entry's ``entry_backlog`` at time ``t`` into ``out``. Returns None."""
    for e in range(out.shape[0]):
        out[e] = entry_backlog(arr_t, arr_n, arr_ptr, e, t)


class SubstepMonitor(Protocol):
    """Anything watching the core substep by substep (e.g. :class:`evcorridor.safety.SafetyMonitor`)."""

    def before_substep(self, core: TrafficCore) -> None: ...
    def after_substep(self, core: TrafficCore) -> None: ...
    def after_second(self, core: TrafficCore) -> None: ...


class TrafficCore:
    """Vehicles as arrays on a :class:`LaneGraph`; see :mod:`evcorridor.sim.kernel`."""

    def __init__(
        self,
        graph: LaneGraph,
        params: DriverParams,
        settings: CoreSettings,
        capacity: int | None = None,
        route_len: int = 1,
        emissions: np.ndarray | None = None,
        reference_speeds: tuple[np.ndarray, np.ndarray] | None = None,
        trip_records: bool = False,
    ):
        """``reference_speeds`` (ordinary, ambulance) per lane are what time loss is measured against
        (default: the graph's own speeds; the envs pass the clear-weather ones)."""
        self.graph = graph
        self.params = params.as_array()
        self.settings = settings
        if capacity is None:
            # Jam density bounds how many vehicles fit; 25% margin.
            spacing = settings.vehicle_length_m + max(
                params.s0 - (0 if params.length_in_gap else settings.vehicle_length_m), 0.5
            )
            capacity = int(1.25 * graph.length.sum() / spacing) + 16
        self.capacity = capacity
        self.route_len = route_len
        self.vr = np.ones((route_len, capacity), dtype=np.int64)
        self.ev_route = np.ones(route_len, dtype=np.int64)
        self.jf = np.zeros((graph.n_junctions, K.NJF))
        self.ev_path = np.full(4 * route_len + 4, -1, dtype=np.int64)
        # fuel and CO2 rates as polynomials of speed and acceleration [mg/s]; zero: off
        self.emis = np.zeros((2, 6)) if emissions is None else np.asarray(emissions, dtype=np.float64)
        n_lanes = graph.n_lanes
        ref = (graph.speed, graph.speed_ev) if reference_speeds is None else reference_speeds
        self.speed_ref = np.ascontiguousarray(ref[0], dtype=np.float64)
        self.speed_ev_ref = np.ascontiguousarray(ref[1], dtype=np.float64)
        if self.speed_ref.shape != (n_lanes,) or self.speed_ev_ref.shape != (n_lanes,):
            raise ValueError(f"reference_speeds must be two arrays of {n_lanes} lane speeds")
        # trip records: a buffer for one kernel call (the core runs at most one second per call
        # while recording; no more vehicles than slots plus one per entry lane and substep leave in it)
        self.trip_records = trip_records
        hist = 4 * route_len + 4 if trip_records else 0
        n_buf = capacity + graph.entry_lanes.size * 64 if trip_records else 0
        self.trip_f = np.zeros((K.NTR, n_buf))
        self.trip_r = np.full((hist, n_buf), -1, dtype=np.int64)
        self.vh = np.full((hist, capacity), -1, dtype=np.int64)
        self._trips: list[tuple[np.ndarray, np.ndarray]] = []
        self.trip_sum = np.zeros((graph.entry_lanes.shape[0], 2))
        self.vf = np.zeros((K.NF, capacity))
        self.vi = np.zeros((K.NI, capacity), dtype=np.int64)
        self.order = np.zeros(capacity, dtype=np.int64)
        self.free_slots = np.zeros(capacity + 1, dtype=np.int64)
        self.sf = np.zeros(K.NSF)
        self.si = np.zeros(K.NSI, dtype=np.int64)
        n_junc = graph.n_junctions
        n_mov = int(graph.movement_start[-1])
        self.sig_i = np.zeros((n_junc, 4), dtype=np.int64)
        self.sig_f = np.zeros((n_junc, 1))
        self.mov_state = np.zeros(n_mov, dtype=np.int64)
        self.mov_yield = np.zeros(n_mov, dtype=np.bool_)  # the movement is permitted now: it gives way
        self.em_lane = np.zeros(n_lanes, dtype=np.bool_)
        n_app = graph.entry_lanes.shape[0]
        self.em_approach_open = np.zeros(graph.approach_lanes.shape[0], dtype=np.bool_)
        self.lane_start = np.zeros(n_lanes, dtype=np.int64)
        self.lane_n = np.zeros(n_lanes, dtype=np.int64)
        self.rank = np.zeros(capacity, dtype=np.int64)
        self.occ = np.zeros(n_lanes, dtype=np.int64)
        self.pend = np.zeros(n_lanes, dtype=np.int64)
        # conflicting connectors of each connector as CSR lists (the kernel scans these)
        counts = graph.conflict.sum(axis=1)
        self.conf_ptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        self.conf_idx = np.nonzero(graph.conflict)[1].astype(np.int64)
        # ... and, the other way round from graph.yield_ptr / yield_idx, the connectors giving way to each
        owner = np.repeat(np.arange(n_lanes, dtype=np.int64), np.diff(graph.yield_ptr))
        by = np.argsort(graph.yield_idx, kind="stable")
        self.yielded_ptr = np.concatenate([[0], np.cumsum(np.bincount(graph.yield_idx, minlength=n_lanes))]).astype(
            np.int64
        )
        self.yielded_idx = owner[by].astype(np.int64)
        self.last_entrant = np.full(n_lanes, -1, dtype=np.int64)
        self.lc_into = np.zeros(n_lanes, dtype=np.int64)  # per substep: gaps taken by lane changes (kernel.LC_*)
        self.arrivals = ArrivalSchedule(
            np.full((n_app, 1), np.inf),
            np.ones((n_app, 1, route_len), dtype=np.int64),
            np.ones((n_app, 1)),
            np.zeros(n_app, dtype=np.int64),
        )
        self.arr_ptr = np.zeros(n_app, dtype=np.int64)
        self._monitor: SubstepMonitor | None = None
        self.reset(self.arrivals, ev_time=np.inf, ev_approach=0, ev_turn=1)

    def reset(
        self,
        arrivals: ArrivalSchedule,
        ev_time: float,
        ev_approach: int,
        ev_turn: int = 1,
        *,
        ev_route: np.ndarray | None = None,
        ev_dest_approach: int = -1,
        ev_dest_pos_m: float = 0.0,
    ) -> None:
        """Empty the network; load the arrival schedule and the ambulance's entry.

        The ambulance enters at entry ``ev_approach`` (a row of ``graph.entry_lanes``)
        at ``ev_time`` and follows ``ev_route`` (default: ``ev_turn`` then through);
        with ``ev_dest_approach`` >= 0 it is done on reaching ``ev_dest_pos_m`` along that approach
        (an incident site) instead of at a network exit.
        """
        s = self.settings
        self.vf[:] = 0.0
        self.vi[:] = 0
        self.free_slots[0] = self.capacity
        self.free_slots[1:] = np.arange(self.capacity - 1, -1, -1)  # pop gives slot 0 first
        self.sf[:] = 0.0
        self.si[:] = 0
        self.sf[K.SF_DT] = s.dt
        self.sf[K.SF_MIN_GREEN] = s.min_green_s
        self.sf[K.SF_YELLOW] = s.yellow_s
        self.sf[K.SF_ALL_RED] = s.all_red_s
        self.sf[K.SF_CRAWL] = s.ev_crawl_speed_mps
        self.sf[K.SF_YIELD_DIST] = s.ev_yield_distance_m
        self.sf[K.SF_HALT] = s.halt_speed_mps
        self.sf[K.SF_VLEN] = s.vehicle_length_m
        self.sf[K.SF_EV_SPAWN] = self._on_clock(ev_time)
        self.sf[K.SF_EV_EXIT] = np.nan
        self.si[K.SI_EV_SLOT] = -1
        self.si[K.SI_EV_STATE] = K.EV_PENDING
        self.si[K.SI_EV_APPROACH] = ev_approach
        self.ev_route[:] = 1
        if ev_route is None:
            self.ev_route[0] = ev_turn
        else:
            self.ev_route[: len(ev_route)] = ev_route
        self.si[K.SI_EV_TURN] = self.ev_route[0]
        self.si[K.SI_EV_DEST_APPROACH] = ev_dest_approach
        self.sf[K.SF_EV_DEST_POS] = ev_dest_pos_m
        self.sf[K.SF_PED_BLOCK] = s.ped_block_s
        self.sf[K.SF_CRITICAL_GAP] = s.critical_gap_s
        self.sf[K.SF_PERMITTED_GAP] = s.permitted_gap_s
        self.sf[K.SF_PED_EXCLUSIVE] = float(s.ped_exclusive)
        self.sf[K.SF_GIVE_WAY_HEAD_START] = float(s.give_way_head_start)
        self.sf[K.SF_LAG_BY_SEGMENTS] = float(s.lag_by_segments)
        self.jf[:] = 0.0
        self.ev_path[:] = -1
        self.vr[:] = 1
        self.sig_i[:] = 0
        self.sig_f[:] = 0.0
        self.mov_state[:] = 0
        self.mov_yield[:] = False
        self.em_lane[:] = False
        self.em_approach_open[:] = False
        self.last_entrant[:] = -1
        self._ev_route_offset = 0
        self.trip_sum[:] = 0.0
        self._trips = []
        self.si[K.SI_TRIPS_N] = 0
        self.arrivals = ArrivalSchedule(
            self._on_clock(arrivals.time),
            arrivals.route,
            arrivals.v0_factor,
            arrivals.count,
            arrivals.dest_approach,
            arrivals.dest_m,
        )
        self.arr_ptr = np.zeros(len(arrivals.count), dtype=np.int64)
        self._bind()

    def _on_clock(self, t: float | np.ndarray) -> float | np.ndarray:
        """Return scheduled time(s) ``t`` rounded up to the substep clock (infinite stays infinite)."""
        dt = self.settings.dt
        k = np.ceil(np.asarray(t, dtype=np.float64) / dt - 1e-6)
        out = np.where(np.isfinite(k), np.maximum(k, 0.0) * dt, t)
        return float(out) if out.ndim == 0 else out

    # ----------------------------------------------------------------- control
    def request_phase(self, junction: int, phase: int) -> None:
        """Ask junction ``junction`` to show ``phase`` next (clearance is inserted)."""
        self.sig_i[junction, K.G_REQ] = phase

    def request_phases(self, phases: np.ndarray) -> None:
        """Ask every junction ``j`` to show ``phases[j]`` next."""
        self.sig_i[:, K.G_REQ] = phases

    def request_actuated(
        self,
        zone: np.ndarray,
        serve_ptr: np.ndarray,
        serve_idx: np.ndarray,
        mask: np.ndarray,
        min_green_s: float,
        max_green_s: float,
    ) -> None:
        """Request gap-out/max-out actuated phases (:func:`evcorridor.sim.actuated.actuated_requests`) at the
        junctions in ``mask``: ``zone`` [rows] vehicles in each detector's zone, ``serve_ptr``/``serve_idx`` the
        rows serving each (junction, phase)."""
        actuated_requests(
            self.sig_i,
            self.sig_f,
            zone,
            serve_ptr,
            serve_idx,
            self.graph.n_phases,
            mask,
            min_green_s,
            max_green_s,
        )

    def current_phase(self, junction: int) -> int:
        """Return the phase junction ``junction`` shows (or clears towards the next, during yellow and all-red)."""
        return int(self.sig_i[junction, K.G_PHASE])

    def signal_states(self) -> np.ndarray:
        """Return each junction's signal state (a copy): ``K.GS_GREEN``, ``K.GS_YELLOW`` or ``K.GS_ALL_RED``."""
        return self.sig_i[:, K.G_STATE].copy()

    def time_in_state_s(self) -> np.ndarray:
        """Return the seconds each junction has been in its signal state (a copy) [s]."""
        return self.sig_f[:, 0].copy()

    def set_emergency_lane(self, approach: int) -> None:
        """Open the emergency lane of ``approach`` only (-1: close all)."""
        mask = np.zeros(self.em_approach_open.shape[0], dtype=bool)
        if approach >= 0:
            mask[approach] = True
        self.set_emergency_lanes(mask)

    def set_emergency_lanes(self, open_approaches: np.ndarray) -> None:
        """Open the emergency lane (lane 0) of every approach where ``open_approaches`` is True."""
        self.em_approach_open[:] = open_approaches
        self.em_lane[:] = False
        self.em_lane[self.graph.approach_lanes[:, 0][open_approaches]] = True

    def set_ev_route(self, turns: np.ndarray) -> None:
        """Replace the ambulance's remaining route: ``turns[0]`` at the next junction it reaches.

        The route buffer is refilled from its start, so re-planning any number of times never
        outgrows it; :meth:`ev_junctions_passed` keeps counting across re-plans.
        """
        turns = np.asarray(turns, dtype=np.int64)
        if not 1 <= turns.size <= self.route_len:
            raise ValueError(f"an ambulance route needs 1 to {self.route_len} turns, got {turns.size}")
        state = self.si[K.SI_EV_STATE]
        if state == K.EV_IN_NETWORK:
            s = self.si[K.SI_EV_SLOT]
            self._ev_route_offset += int(self.vi[K.I_RIDX, s])
            self.vr[:, s] = 1
            self.vr[: turns.size, s] = turns
            self.vi[K.I_RIDX, s] = 0
            self.vi[K.I_TURN, s] = turns[0]
        elif state != K.EV_DONE:
            self.ev_route[:] = 1
            self.ev_route[: turns.size] = turns
            self.si[K.SI_EV_TURN] = turns[0]

    def ev_turn_ahead(self) -> int:
        """Return the ambulance's turn (0 L, 1 T, 2 R) at the next junction it reaches: its current
        path's once in the network, its route's first before it enters."""
        if self.si[K.SI_EV_STATE] == K.EV_IN_NETWORK:
            return int(self.vi[K.I_TURN, self.si[K.SI_EV_SLOT]])
        return int(self.ev_route[0])

    def ev_turn_locked(self) -> bool:
        """Return whether the ambulance's turn at its next junction is fixed: it is on an approach
        lane within ``WIDE_LOCK_M`` of the stop line (drivers keep the path they chose there)."""
        if self.si[K.SI_EV_STATE] != K.EV_IN_NETWORK:
            return False
        s = self.si[K.SI_EV_SLOT]
        lane = self.vi[K.I_LANE, s]
        g = self.graph
        return bool(g.kind[lane] == KIND_APPROACH and g.length[lane] - self.vf[K.F_POS, s] < K.WIDE_LOCK_M)

    def ev_in_network(self) -> bool:
        """Return whether the ambulance is in the network now (entered, not yet through)."""
        return bool(self.si[K.SI_EV_STATE] == K.EV_IN_NETWORK)

    def ev_done(self) -> bool:
        """Return whether the ambulance has finished its trip (left the network or reached its incident)."""
        return bool(self.si[K.SI_EV_STATE] == K.EV_DONE)

    def reroute_traffic(
        self,
        avoid_turn: np.ndarray,
        ahead_of_m: np.ndarray,
        min_dist_m: float,
        turn_cdf: np.ndarray,
        uniforms: np.ndarray,
    ) -> int:
        """Give ordinary vehicles on approach ``a`` planning turn ``avoid_turn[a]`` (>= 0) another turn and a
        redrawn route (:func:`evcorridor.sim.routing.reroute_away`); returns how many were rerouted."""
        g = self.graph
        return int(
            reroute_away(
                self.vf,
                self.vi,
                self.vr,
                self.order,
                self.si,
                g.kind,
                g.length,
                g.approach,
                g.next_approach,
                g.approach_movement >= 0,
                turn_cdf,
                avoid_turn,
                min_dist_m,
                ahead_of_m,
                uniforms,
            )
        )

    def ev_junctions_passed(self) -> int:
        """Return how many junctions the ambulance has entered (its index along its route)."""
        if self.si[K.SI_EV_STATE] != K.EV_IN_NETWORK:
            return int(self.si[K.SI_EV_PATH_N]) if self.si[K.SI_EV_STATE] == K.EV_DONE else 0
        return self._ev_route_offset + int(self.vi[K.I_RIDX, self.si[K.SI_EV_SLOT]])

    def park(self, lane: int, positions_m: np.ndarray) -> None:
        """Place parked cars (standing obstacles) with their fronts at ``positions_m`` on ``lane``."""
        for x in np.sort(np.asarray(positions_m, dtype=np.float64)):
            slot = self.free_slots[self.free_slots[0]]
            self.free_slots[0] -= 1
            self.vf[:, slot] = 0.0
            self.vi[:, slot] = 0
            self.vf[K.F_POS, slot] = x
            self.vf[K.F_LEN, slot] = self.settings.vehicle_length_m
            self.vf[K.F_V0F, slot] = 1.0
            self.vi[K.I_ALIVE, slot] = 1
            self.vi[K.I_LANE, slot] = lane
            self.vi[K.I_CLASS, slot] = K.CLASS_PARKED
            self.vi[K.I_LASTCONN, slot] = -1
            self.vi[K.I_WIDE, slot] = -1
            self.vi[K.I_RESERVED, slot] = -1
            self.order[self.si[K.SI_N]] = slot
            self.si[K.SI_N] += 1

    def _bind(self) -> None:
        # The kernel's arguments, bound once per reset (evcorridor.sim.binding): per-step
        # attribute lookups and the unboxing of 49 arrays per call would cost more than the
        # simulation itself at small sizes.
        g, a = self.graph, self.arrivals
        self._args = {
            "vf": self.vf,
            "vi": self.vi,
            "order": self.order,
            "free_slots": self.free_slots,
            "sf": self.sf,
            "si": self.si,
            "p": self.params,
            "g_length": g.length,
            "g_speed": g.speed,
            "g_speed_ev": g.speed_ev,
            "g_kind": g.kind,
            "g_left": g.left,
            "g_right": g.right,
            "g_approach": g.approach,
            "g_junction": g.junction,
            "g_next": g.next,
            "g_conn": g.conn,
            "g_conn_wide": g.conn_wide,
            "g_perm": g.perm,
            "g_movement": g.movement,
            "g_source": g.source,
            "g_conflict": g.conflict,
            "g_shared": g.shared_m,
            "g_give_way": g.give_way,
            "g_look_back": g.look_back,
            "g_merge_ahead": g.merge_ahead,
            "g_junction_give_way": g.junction_give_way,
            "g_room_by_length": g.junction_room_by_length,
            "yield_ptr": g.yield_ptr,
            "yield_idx": g.yield_idx,
            "yield_at_m": g.yield_at_m,
            "merge_ptr": g.merge_ptr,
            "merge_idx": g.merge_idx,
            "feed_ptr": g.feed_ptr,
            "feed_idx": g.feed_idx,
            "g_next_serves": g.next_serves,
            "g_looks_ahead": g.looks_ahead,
            "conf_ptr": self.conf_ptr,
            "conf_idx": self.conf_idx,
            "g_entry": g.entry_lanes,
            "g_lane_entry": g.lane_entry,
            "phase_mov": g.phase_movements,
            "phase_permitted": g.phase_permitted,
            "g_mov_start": g.movement_start,
            "g_ped_guard": g.ped_guard,
            "g_phase_walk": g.phase_walk,
            "sig_i": self.sig_i,
            "sig_f": self.sig_f,
            "mov_state": self.mov_state,
            "mov_yield": self.mov_yield,
            "em_lane": self.em_lane,
            "em_approach_open": self.em_approach_open,
            "arr_t": a.time,
            "arr_route": a.route,
            "arr_v0f": a.v0_factor,
            "arr_n": a.count,
            "arr_dest": a.dest_approach + 1,  # (the kernel's I_DEST: 0 none)
            "arr_dest_m": a.dest_m,
            "arr_ptr": self.arr_ptr,
            "lane_start": self.lane_start,
            "lane_n": self.lane_n,
            "rank": self.rank,
            "occ": self.occ,
            "pend": self.pend,
            "last_entrant": self.last_entrant,
            "lc_into": self.lc_into,
            "vr": self.vr,
            "ev_route": self.ev_route,
            "jf": self.jf,
            "ev_path": self.ev_path,
            "emis": self.emis,
            "g_speed_ref": self.speed_ref,
            "g_speed_ev_ref": self.speed_ev_ref,
            "trip_sum": self.trip_sum,
            "trip_f": self.trip_f,
            "trip_r": self.trip_r,
            "vh": self.vh,
            "claim": np.full(g.n_junctions, -1, dtype=np.int64),  # (scratch: each junction's claimed path)
            "mov_held": np.zeros_like(self.mov_state, dtype=np.bool_),  # (scratch: red that holds its traffic back)
            "yielded_ptr": self.yielded_ptr,
            "yielded_idx": self.yielded_idx,
        }
        self._kernel_call = B.bind(K.advance, (types.int64,), self._args)
        self.substeps_per_s = int(round(1.0 / self.settings.dt))

    @property
    def bound_arrays(self) -> dict:
        """The arrays the kernel is bound to, a new mapping whenever they are re-created (reset,
        unpickling): a caller binding them too compares identity to know when to bind again."""
        return self._args

    def advance(self, seconds: float) -> None:
        """Simulate ``seconds`` (a whole number of substeps)."""
        self._run(int(round(seconds / self.settings.dt)))

    def advance_second(self, frames: int = 1, on_frame: Callable[[], None] | None = None) -> None:
        """Simulate one second: the env's decision interval.

        With ``on_frame``, pause ``frames - 1`` times inside the second, evenly at whole substeps, and
        call it (a video's intermediate frames). The results are identical.
        """
        n = self.substeps_per_s
        if on_frame is None or frames <= 1:
            self._run(n)
            return
        cuts = set(np.linspace(0, n, min(frames, n) + 1).round().astype(int)[1:-1].tolist())
        self._run(n, lambda done: on_frame() if done in cuts else None)

    def attach_monitor(self, monitor: SubstepMonitor | None) -> None:
        """Call ``monitor`` around every substep from now on (None: detach).

        A monitored core runs one substep per kernel call; the results are identical.
        """
        self._monitor = monitor

    def _run(self, n_sub: int, after_substep: Callable[[int], None] | None = None) -> None:
        """Simulate ``n_sub`` substeps; ``after_substep(k)`` after the k-th (1-based) if given."""
        if self.trip_records and n_sub > self.substeps_per_s:
            # the record buffer holds one second of departures: run longer spans a second at a time
            while n_sub > 0:
                k = min(n_sub, self.substeps_per_s)
                self._run(k)
                n_sub -= k
            return
        m = self._monitor
        if m is None and after_substep is None:
            self._kernel_call.call(n_sub)
            self._drain_trips()
            return
        # one substep per kernel call: summing the per-call step counters in substep order gives
        # bit for bit the sums one call accumulates
        exited = loss = ev_loss = 0.0
        for k in range(1, n_sub + 1):
            if m is not None:
                m.before_substep(self)
            self._kernel_call.call(1)
            exited += self.si[K.SI_EXITED_STEP]
            loss += self.sf[K.SF_LOSS_STEP]
            ev_loss += self.sf[K.SF_EV_LOSS_STEP]
            if m is not None:
                m.after_substep(self)
            if after_substep is not None:
                after_substep(k)
        self.si[K.SI_EXITED_STEP] = int(exited)
        self.sf[K.SF_LOSS_STEP] = loss
        self.sf[K.SF_EV_LOSS_STEP] = ev_loss
        self._drain_trips()
        if m is not None:
            m.after_second(self)

    def _drain_trips(self) -> None:
        n = int(self.si[K.SI_TRIPS_N])
        if n == 0:
            return
        if n > self.trip_f.shape[1]:
            raise RuntimeError(f"trip record buffer overflow: {n} records for {self.trip_f.shape[1]} places")
        self._trips.append((self.trip_f[:, :n].copy(), self.trip_r[:, :n].copy()))
        self.si[K.SI_TRIPS_N] = 0

    def trip_table(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the trip records of vehicles that left since reset: ``(f, route)`` with ``f[K.TR_*, k]``
        and ``route[:, k]`` the approaches whose stop lines trip k crossed (-1 padded). Needs
        ``trip_records=True``."""
        if not self.trip_records:
            raise RuntimeError("trip records are off: build the core with trip_records=True")
        if not self._trips:
            return np.zeros((K.NTR, 0)), np.zeros((self.trip_r.shape[0], 0), dtype=np.int64)
        if len(self._trips) > 1:
            self._trips = [
                (
                    np.concatenate([f for f, _ in self._trips], axis=1),
                    np.concatenate([r for _, r in self._trips], axis=1),
                )
            ]
        return self._trips[0]

    # ----------------------------------------------------------------- reading
    @property
    def time(self) -> float:
        """Simulated time since reset [s]."""
        return float(self.sf[K.SF_TIME])

    @property
    def n_vehicles(self) -> int:
        """Moving vehicles in the network (ambulance included; parked cars and backlogs excluded)."""
        return int(((self.vi[K.I_ALIVE] == 1) & (self.vi[K.I_CLASS] != K.CLASS_PARKED)).sum())

    def backlog(self) -> np.ndarray:
        """Return per entry the number of arrived vehicles still waiting to enter."""
        a = self.arrivals
        out = np.zeros(a.count.shape[0], dtype=np.int64)
        _entry_backlogs(a.time, a.count, self.arr_ptr, self.time + 1e-9, out)
        return out

    def alive(self) -> np.ndarray:
        """Return the slots of vehicles in the network."""
        return np.flatnonzero(self.vi[K.I_ALIVE] == 1)

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state.pop("_args")  # rebuilt from the arrays, keeping them shared
        state.pop("_kernel_call")  # addresses in this process
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._bind()
