"""An independent per-substep safety checker for any network the core runs on.

It reads only raw vehicle state (lane, position, length, speed, class) and the lane
graph, never the kernel's own counters or decisions, so a bug in the kernel's rules
cannot hide from it. Attached to a core (:meth:`TrafficCore.attach_monitor`), it is
called around every substep and records, as readable strings:

- ``overlaps``: two vehicles of a lane overlap; also across a lane boundary (the rear of
  a vehicle that has just entered a connector still covers the end of its approach
  lane, the rear of one that has just left a connector covers the connector's end),
  and between vehicles on connectors leaving the same lane while their paths still
  share the road (the first metres, ``LaneGraph.shared_m``); the ambulance passing a car in an
  open emergency lane is the corridor, not an overlap (counted as ``corridor_passes``; also once
  the lane has closed, while the ambulance is still in it);
- ``red_entries``: an ordinary vehicle moved from an approach lane onto a connector
  whose movement was red before or after that substep's signal update, unless it was
  making way for the ambulance (the ambulance came within its yield distance behind it
  on that approach while it was there; counted as ``make_way`` instead);
- ``skipped_box``: a vehicle left an approach lane other than onto a connector;
- ``ev_only_connector``: an ordinary vehicle on a connector only the ambulance may use;
- ``emergency_lane_entries``: an ordinary vehicle entered an open emergency lane, unless it
  was already committed to that path when the lane opened (inside the junction box, or
  within ``WIDE_LOCK_M`` of its stop line, where drivers keep the path they chose);
- ``box_conflicts``: two vehicles inside one junction box on paths that cross or merge
  (the onset of each such pair is recorded once); a path that gives way to another running into
  the same lane (a roundabout's entry, a minor road, a permitted turn) is ordered by car following instead: measured back from the lane both paths run
  into, one vehicle's front must stay behind the other's rear where the paths share the road (their
  last metres, ``LaneGraph.merge_m``; an ``overlaps`` finding otherwise);
- ``failed_to_give_way``: a vehicle crossed a give-way line although a priority vehicle bound
  for a path it yields to (on that path, or on its lane since before the substep: one changing
  into the lane in that very substep could not be seen) could reach the point where the paths meet sooner than
  ``GIVE_WAY_MARGIN_S`` less than the critical headway (accelerating as hard as its driver
  would, to its speed on that path): the margin allows for a driver who committed while still
  rolling up to the line; where the critical headway counts from where a driver stands to give
  way (``CoreSettings.give_way_head_start``, Roundabout-v3), less the start-up from there to the
  line, which has gone by the time it crosses (1 s at the urban preset's 2 m/s2); a permitted
  turn at a signal likewise, against the permitted turn's
  lag, and of a movement facing red only vehicles that could not stop before their line count;
- ``conservation``: vehicles entered != vehicles in the network + exited, or != vehicles
  taken from the backlogs + the ambulance;
- ``bad_state``: a non-finite or negative speed, a position off its lane;
- ``ev_stranded``: the ambulance has stood still on an approach lane for ``EV_STRANDED_S``,
  for the last ``WAY_ON_S`` of them while it could go on: the lane beside it is free (nobody
  within ``FREE_BEHIND_M`` behind it to a car length ahead, counting a vehicle whose rear is
  still over that lane's stop line, nobody standing ahead of it there, no vehicle in the box
  on, still leaving, or about to enter (a vehicle that can no longer stop before its line) a path
  crossing that lane's path for its turn, room after the box), or it is first at the
  line, the junction box is empty (no rear still in it either), nobody moves within ``FREE_BEHIND_M`` of the junction's
  other stop lines and its exit lane has room.

>>> import gymnasium as gym, evcorridor
>>> from evcorridor.controllers.preemption import PreemptionController
>>> env = gym.make("EVCorridor/Intersection-v2", config={"horizon_s": 60})
>>> obs, info = env.reset(seed=0)
>>> monitor = SafetyMonitor.for_env(env)
>>> monitor.start(env.unwrapped.core)
>>> controller = PreemptionController.for_env(env)
>>> done = False
>>> while not done:
...     action, _ = controller.predict(obs)
...     obs, reward, terminated, truncated, info = env.step(action)
...     done = terminated or truncated
>>> report = monitor.finish(env.unwrapped.core)
>>> report.findings, report.substeps, report.crossings, report.ev_crossings
(0, 300, 57, 1)
>>> report.summary()  # the non-zero counts with examples; nothing here
''
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from evcorridor.network.lane_graph import KIND_APPROACH, KIND_CONNECTOR, PERM_EV, SIG_GREEN, SIG_RED, LaneGraph
from evcorridor.sim import kernel as K
from evcorridor.sim.params import P_A, P_B

TOL_M = 1e-6  # positions closer than this are not an overlap [m]
MAX_EXAMPLES = 5  # violations quoted per category
CHECKS: tuple[str, ...] = (
    "overlaps",
    "red_entries",
    "skipped_box",
    "ev_only_connector",
    "emergency_lane_entries",
    "box_conflicts",
    "failed_to_give_way",
    "conservation",
    "bad_state",
    "ev_stranded",
)
EV_STRANDED_S = 5  # the ambulance standing this long, the last WAY_ON_S with a way on, is stranded [s]
WAY_ON_S = 2  # seconds a way on must have been open for the ambulance to have missed it [s]
YIELD_MOVING_MPS = 0.5  # a vehicle faster than this that cannot stop before its line is about to enter [m/s]
FREE_BEHIND_M = 30.0  # a lane is free this far behind a position (and nobody moves this close to a line) [m]
GIVE_WAY_MARGIN_S = 1.5  # a give-way entry may leave the critical headway minus this to a priority vehicle [s]
KERNEL_COUNTERS: dict[str, int] = {
    "collisions": K.SI_COLLISIONS,
    "red_violations": K.SI_RED_VIOLATIONS,
    "hard_stops": K.SI_HARD_STOPS,
}


@dataclass
class SafetyReport:
    """Findings of one or more monitored episodes: counts per check and a few examples."""

    counts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(CHECKS, 0))
    examples: dict[str, list[str]] = field(default_factory=lambda: {c: [] for c in CHECKS})
    kernel: dict[str, int] = field(default_factory=lambda: dict.fromkeys(KERNEL_COUNTERS, 0))
    substeps: int = 0
    crossings: int = 0  # ordinary vehicles entering a junction box
    ev_crossings: int = 0
    make_way: int = 0  # ordinary vehicles crossing on red to make way for the ambulance
    corridor_passes: int = 0  # cars the ambulance passed in an open emergency lane (pulled aside)

    def add(self, check: str, message: str) -> None:
        """Record one finding of ``check``."""
        self.counts[check] += 1
        if len(self.examples[check]) < MAX_EXAMPLES:
            self.examples[check].append(message)

    def merge(self, other: SafetyReport) -> None:
        """Add ``other``'s findings and counters to this report."""
        for c in CHECKS:
            self.counts[c] += other.counts[c]
            room = MAX_EXAMPLES - len(self.examples[c])
            self.examples[c] += other.examples[c][: max(room, 0)]
        for k in KERNEL_COUNTERS:
            self.kernel[k] += other.kernel[k]
        self.substeps += other.substeps
        self.crossings += other.crossings
        self.ev_crossings += other.ev_crossings
        self.make_way += other.make_way
        self.corridor_passes += other.corridor_passes

    @property
    def findings(self) -> int:
        """Return the number of findings of the independent checks plus the kernel's counters."""
        return sum(self.counts.values()) + sum(self.kernel.values())

    def summary(self) -> str:
        """Return the non-zero counts with their examples, one category a line ("" if clean)."""
        lines = [f"{c}: {self.counts[c]}, e.g. " + " | ".join(self.examples[c]) for c in CHECKS if self.counts[c]]
        lines += [f"kernel {k}: {v}" for k, v in self.kernel.items() if v]
        return "\n".join(lines)


class SafetyMonitor:
    """Checks a core substep by substep; attach with ``core.attach_monitor(monitor)``."""

    def __init__(self, graph: LaneGraph) -> None:
        self.graph = graph
        self.critical_gap_s: float | None = None  # give-way entries are judged by this (None: the core's own)
        self.permitted_gap_s: float | None = None  # ... and permitted turns at signals by this
        self.report = SafetyReport()
        self._pairs: set[tuple[int, int]] = set()  # conflicting pairs in the box at the last substep
        self._lane0 = np.zeros(0, dtype=np.int64)
        self._turn0 = np.zeros(0, dtype=np.int64)
        self._alive0 = np.zeros(0, dtype=bool)
        self._ms0 = np.zeros(0, dtype=np.int64)
        self._yield0 = np.zeros(0, dtype=bool)
        self._permitted_go = np.zeros(0, dtype=bool)  # movements going permitted (not red) at the last substep
        # slot -> (movement, lane) it was committed to when that movement went permitted
        self._from_before: dict[int, tuple[int, int]] = {}
        self._x0 = np.zeros(0)
        self._v0 = np.zeros(0)
        self._hold0 = np.zeros(0, dtype=np.int64)
        self._ev0 = -1
        self._counters0 = dict.fromkeys(KERNEL_COUNTERS, 0)
        self._em0 = np.zeros(graph.n_lanes, dtype=bool)
        self._ev_standing_s = 0  # seconds the ambulance has stood still on an approach lane
        self._way_on_s = 0  # of those, the last seconds in a row with a way on open to it
        self._reported = False  # this stop has been reported
        self._rear_in: dict[int, int] = {}  # slot -> path its rear is still in, after it left the box
        self._feeding: dict[int, list[int]] | None = None
        self._to_line: dict[int, np.ndarray] = {}  # junction -> [L] from each lane's end to its stop lines [m] (_lines)
        self._committed: dict[int, set[int]] = {}  # open emergency lane -> slots committed when it opened
        self._made_way: dict[int, int] = {}  # slot -> approach on which the ambulance came within yield distance
        self._passing: set[int] = set()  # cars the ambulance is passing in an emergency-lane corridor
        self._corridor: dict[int, int] = {}  # car -> the open emergency lane it is in (kept while it closes
        # with the ambulance in that lane: a pass under way, or too close to stop for, goes on)

    @classmethod
    def for_env(cls, env) -> SafetyMonitor:
        """Return a monitor attached to the core of ``env`` (a gymnasium env or wrapper of an evcorridor env)."""
        u = env.unwrapped
        monitor = cls(u.network.graph)
        u.core.attach_monitor(monitor)
        return monitor

    def start(self, core) -> None:
        """Take the counters' baseline (call after ``reset``; warm-up findings are excluded)."""
        self._counters0 = {k: int(core.si[i]) for k, i in KERNEL_COUNTERS.items()}
        self._pairs = set()

    def finish(self, core) -> SafetyReport:
        """Return the report with the kernel's counters since ``start`` folded in."""
        for k, i in KERNEL_COUNTERS.items():
            self.report.kernel[k] = int(core.si[i]) - self._counters0[k]
        return self.report

    # -------------------------------------------------------------- per substep
    def before_substep(self, core) -> None:
        """Remember the state the substep starts from."""
        self._alive0 = core.vi[K.I_ALIVE] == 1
        self._lane0 = core.vi[K.I_LANE].copy()
        self._turn0 = core.vi[K.I_TURN].copy()
        self._x0 = core.vf[K.F_POS].copy()
        self._v0 = core.vf[K.F_SPEED].copy()
        self._hold0 = core.vi[K.I_HOLD].copy()
        self._ev0 = int(core.si[K.SI_EV_SLOT])
        self._ms0 = core.mov_state.copy()
        if self._permitted_go.shape != core.mov_yield.shape:
            self._permitted_go = np.zeros_like(core.mov_yield)
        went_permitted = core.mov_yield & (core.mov_state != SIG_RED) & ~self._permitted_go
        self._yield0 = core.mov_yield.copy()
        self._permitted_go = self._yield0 & (self._ms0 != SIG_RED)
        if went_permitted.any():
            self._note_crossing_from_before(core, went_permitted)
        self._note_making_way(core)
        em = core.em_lane
        self._note_corridor(core)
        if not np.array_equal(em, self._em0):
            g = self.graph
            al = np.flatnonzero(self._alive0)
            ln = self._lane0[al]
            dist = g.length[ln] - core.vf[K.F_POS, al]
            committed = al[(g.kind[ln] == KIND_CONNECTOR) | ((g.kind[ln] == KIND_APPROACH) & (dist < K.WIDE_LOCK_M))]
            for lane in np.flatnonzero(em & ~self._em0):
                self._committed[int(lane)] = {int(s) for s in committed}
            for lane in np.flatnonzero(~em & self._em0):
                self._committed.pop(int(lane), None)
            self._em0 = em.copy()

    def _note_crossing_from_before(self, core, went_permitted: np.ndarray) -> None:
        """Remember the vehicles that could no longer stop comfortably before their line when their movement went
        permitted: they cross from the phase before, not into a gap of this one."""
        g, vi, vf = self.graph, core.vi, core.vf
        b = float(core.params[P_B])
        al = np.flatnonzero(self._alive0)
        al = al[g.kind[self._lane0[al]] == KIND_APPROACH]
        for s in al:
            lane = int(self._lane0[s])
            c = int(g.conn[lane, vi[K.I_TURN, s]])
            v = float(vf[K.F_SPEED, s])
            if c >= 0 and went_permitted[g.movement[c]] and v * v / (2.0 * b) > g.length[lane] - vf[K.F_POS, s]:
                self._from_before[int(s)] = (int(g.movement[c]), lane)

    def after_substep(self, core) -> None:
        """Check the substep just simulated."""
        g, rep = self.graph, self.report
        rep.substeps += 1
        t = core.time
        vi, vf = core.vi, core.vf
        alive1 = vi[K.I_ALIVE] == 1
        lane1 = vi[K.I_LANE]
        cls = vi[K.I_CLASS]
        car = cls == K.CLASS_CAR
        lane0, alive0, ms0, ms1 = self._lane0, self._alive0, self._ms0, core.mov_state
        # ---- vehicles leaving a box: their rear stays in the path until it is out
        for s in np.flatnonzero(alive0 & alive1 & (g.kind[lane0] == KIND_CONNECTOR) & (lane1 != lane0)):
            self._rear_in[int(s)] = int(lane0[s])
        # ---- stop-line crossings
        left = alive0 & alive1 & (g.kind[lane0] == KIND_APPROACH) & (lane1 != lane0) & (g.kind[lane1] != KIND_APPROACH)
        for s in np.flatnonzero(left):
            c = lane1[s]
            if g.kind[c] != KIND_CONNECTOR:
                rep.add("skipped_box", f"t={t:.1f} slot {s} went from lane {lane0[s]} to lane {c} without a connector")
                continue
            if not car[s]:
                rep.ev_crossings += 1
                continue
            rep.crossings += 1
            m = g.movement[c]
            if g.give_way[c]:
                self._check_give_way(core, t, int(s), int(c), self._gap_s(core, False))
            elif self._yield0[m] and ms0[m] != SIG_RED and self._from_before.pop(int(s), None) != (m, lane0[s]):
                # (red, or yellow, before or after the substep: the signal the entering driver decided on, or the new
                # one; at yellow a priority driver who can stop comfortably stops, as at red)
                red = (ms0 != SIG_GREEN) | (ms1 != SIG_GREEN)
                self._check_give_way(core, t, int(s), int(c), self._gap_s(core, True), red)
            if ms0[m] == SIG_RED or ms1[m] == SIG_RED:
                if self._making_way(s):
                    rep.make_way += 1
                    continue
                rep.add(
                    "red_entries",
                    f"t={t:.1f} slot {s} entered connector {c} (movement {m}) from lane {lane0[s]}: signal "
                    f"{ms0[m]} before, {ms1[m]} after the substep (0 red, 1 yellow, 2 green)",
                )
        al = np.flatnonzero(alive1)
        ln, x, length = lane1[al], vf[K.F_POS, al], vf[K.F_LEN, al]
        # ---- who may be where
        on_ev = al[car[al] & (g.kind[ln] == KIND_CONNECTOR) & (g.perm[np.maximum(ln, 0)] == PERM_EV)]
        for s in on_ev:
            if not (alive0[s] and lane0[s] == lane1[s]):
                rep.add("ev_only_connector", f"t={t:.1f} slot {s} took ambulance-only connector {lane1[s]}")
        entered_em = alive1 & car & core.em_lane[lane1] & ~(alive0 & (lane0 == lane1))
        for s in np.flatnonzero(entered_em):
            if alive0[s] and g.kind[lane0[s]] == KIND_CONNECTOR and s in self._committed.get(int(lane1[s]), ()):
                continue
            how = "at the entry" if not alive0[s] else f"from lane {lane0[s]}"
            rep.add("emergency_lane_entries", f"t={t:.1f} slot {s} entered open emergency lane {lane1[s]} {how}")
        # ---- overlaps
        self._overlaps(core, t, al, ln, x, length)
        # ---- conflicting paths occupied at once
        on_conn = al[g.kind[ln] == KIND_CONNECTOR]
        pairs: set[tuple[int, int]] = set()
        if on_conn.size > 1:
            cl = lane1[on_conn]
            for i, j in np.argwhere(np.triu(g.conflict[np.ix_(cl, cl)])):
                a, b = int(on_conn[i]), int(on_conn[j])
                shared_m = self._merging(int(cl[i]), int(cl[j]))
                if shared_m is not None:
                    self._merge_order(t, a, b, int(cl[i]), int(cl[j]), vf, shared_m)
                    continue
                pairs.add((a, b))
                if (a, b) not in self._pairs:
                    rep.add(
                        "box_conflicts",
                        f"t={t:.1f} slots {a} (connector {cl[i]}, x={vf[K.F_POS, a]:.2f}) and {b} (connector "
                        f"{cl[j]}, x={vf[K.F_POS, b]:.2f}) on conflicting paths",
                    )
        self._pairs = pairs
        # ---- state sanity
        v = vf[K.F_SPEED, al]
        if not (np.isfinite(x).all() and np.isfinite(v).all() and (v >= 0).all()):
            rep.add("bad_state", f"t={t:.1f} non-finite or negative position/speed")
        if ((x < -TOL_M) | (x > g.length[ln] + TOL_M)).any():
            rep.add("bad_state", f"t={t:.1f} a vehicle is off its lane")

    def _merging(self, c: int, q: int) -> float | None:
        """Return the last metres connectors c and q share the road, if they merge (ordered by car following, not
        the box), else None."""
        g = self.graph
        hits = np.flatnonzero(g.merge_idx[g.merge_ptr[c] : g.merge_ptr[c + 1]] == q)
        return float(g.merge_m[g.merge_ptr[c] + hits[0]]) if hits.size else None

    def _merge_order(self, t: float, a: int, b: int, ca: int, cb: int, vf: np.ndarray, shared_m: float) -> None:
        """Record an overlap of vehicles a (on ca) and b (on cb) merging into one lane: measured back from the
        paths' common end, on the last ``shared_m`` metres where they share the road, neither front may be past
        the other's rear."""
        g = self.graph
        pa, pb = vf[K.F_POS, a] - g.length[ca], vf[K.F_POS, b] - g.length[cb]
        lead, foll, p_lead, p_foll = (a, b, pa, pb) if pa >= pb else (b, a, pb, pa)
        if p_foll > p_lead - vf[K.F_LEN, lead] + TOL_M and p_foll > -shared_m:
            self.report.add(
                "overlaps",
                f"t={t:.1f} slots {foll} and {lead} merging: front {p_foll:.2f} past rear {p_lead - vf[K.F_LEN, lead]:.2f} "
                f"(metres before the end of connectors {ca if foll == a else cb} / {cb if foll == a else ca})",
            )

    def _gap_s(self, core, permitted: bool) -> float:
        """Return the lag an entry must leave as it crosses its line [s]: a permitted turn's at signals, else the
        critical headway (each the checker's own if set, else the core's), less a give-way driver's start-up from
        where it stands (``LINE_MARGIN`` before its line, at the driver model's acceleration) where the core
        counts the headway from there."""
        own, core_s = (
            (self.permitted_gap_s, K.SF_PERMITTED_GAP) if permitted else (self.critical_gap_s, K.SF_CRITICAL_GAP)
        )
        gap = own if own is not None else float(core.sf[core_s])
        if not permitted and core.settings.give_way_head_start:
            gap -= float(np.sqrt(2.0 * K.LINE_MARGIN / core.params[P_A]))  # (from standstill, no speed limit)
        return gap

    def _check_give_way(self, core, t: float, s: int, c: int, gap: float, red: np.ndarray | None = None) -> None:
        """Record ``failed_to_give_way`` if vehicle s took give-way (or permitted) connector c in front of a priority
        vehicle that could reach the meeting point within ``gap`` less ``GIVE_WAY_MARGIN_S``; with ``red`` (per
        movement, red before or after the substep), on an approach facing red only one that could not stop
        comfortably before its line counts (a queue that starts at green starts behind whoever is in the box)."""
        g = self.graph
        vi, vf = core.vi, core.vf
        need = gap - GIVE_WAY_MARGIN_S
        a_max = float(core.params[P_A])  # the driver model's acceleration [m/s2]
        b = float(core.params[P_B])
        alive = np.flatnonzero(vi[K.I_ALIVE] == 1)
        for k in range(g.yield_ptr[c], g.yield_ptr[c + 1]):
            cm, at = int(g.yield_idx[k]), float(g.yield_at_m[k])
            src = int(g.source[cm])
            v_max = float(g.speed[cm])
            on_path = alive[(vi[K.I_LANE, alive] == cm) & (vf[K.F_POS, alive] < at)]
            # on src and bound for cm as they were when s decided to enter: one changing into src in this very
            # substep could not be seen (it is judged by the lane change's own checks); one stuck at its line in a
            # lane that does not serve its turn may take another there: it then waits for the box s is in
            on_src = alive[(vi[K.I_LANE, alive] == src) & (self._lane0[alive] == src)]
            if self._held_back(core, src, cm):
                on_src = on_src[:0]
            on_src = on_src[g.conn[src, self._turn0[on_src]] == cm]
            if red is not None and red[g.movement[cm]]:
                v = vf[K.F_SPEED, on_src]
                on_src = on_src[v * v / (2.0 * b) > g.length[src] - vf[K.F_POS, on_src]]
            dist = np.concatenate([at - vf[K.F_POS, on_path], g.length[src] - vf[K.F_POS, on_src] + at])
            who = np.concatenate([on_path, on_src])
            for o, d in zip(who, dist, strict=True):
                v = float(vf[K.F_SPEED, o])
                t_arr = float(K.earliest_arrival_s(float(d), v, a_max, max(v_max, v)))  # (kinematics, no kernel rule)
                if t_arr < need:
                    self.report.add(
                        "failed_to_give_way",
                        f"t={t:.1f} slot {s} entered connector {c} with slot {o} (bound for connector {cm}, {d:.1f} m "
                        f"from where they meet at {v:.1f} m/s) able to get there in {t_arr:.1f} s",
                    )
                    return

    def _held_back(self, core, src: int, cm: int) -> bool:
        """Return whether lane ``src``'s vehicles are no priority to a driver giving way to its path ``cm``: its first
        driver stands waiting at its line (``kernel.WAITING_AT_LINE_M``), held (not let go) and, on an imported
        network (SUMO's rule), bound for another path; those behind it cannot come before it goes."""
        g, vi = self.graph, core.vi
        on = np.flatnonzero(self._alive0 & (self._lane0 == src))  # (as the substep began, when drivers decided)
        if on.size == 0:
            return False
        f = int(on[np.argmax(self._x0[on])])
        if not (g.length[src] - self._x0[f] < K.WAITING_AT_LINE_M and self._v0[f] < K.STUCK_SPEED):
            return False
        # (held as the substep began or after it: the kernel saw one of the two, as it decided before or after f)
        holds = {int(self._hold0[f]), int(vi[K.I_HOLD, f])}
        if holds == {0}:
            return False  # (let go: it and those behind it come)
        sumo = bool(g.junction_room_by_length[g.junction[src]])
        return sumo and g.conn[src, self._turn0[f]] != cm  # (the ambulance's crossings are not judged here)

    def _check_stranded(self, core) -> None:
        ev = int(core.si[K.SI_EV_SLOT])
        if ev < 0 or self.graph.kind[core.vi[K.I_LANE, ev]] != KIND_APPROACH:
            self._ev_standing_s = self._way_on_s = 0
            self._reported = False
            return
        if core.vf[K.F_SPEED, ev] >= core.settings.halt_speed_mps:
            self._ev_standing_s = self._way_on_s = 0
            self._reported = False
            return
        self._ev_standing_s += 1
        why = self._way_on(core, ev)
        self._way_on_s = self._way_on_s + 1 if why else 0
        # stranded: standing EV_STRANDED_S, the last WAY_ON_S of them with a way on (a way that opens
        # for an instant, as a gap in crossing traffic does, is not yet one it failed to take)
        if self._ev_standing_s >= EV_STRANDED_S and self._way_on_s >= WAY_ON_S and not self._reported:
            self._reported = True  # once per stop
            self.report.add(
                "ev_stranded",
                f"t={core.time:.0f} the ambulance stood {self._ev_standing_s} s on lane {int(core.vi[K.I_LANE, ev])} "
                f"at x={float(core.vf[K.F_POS, ev]):.1f}: {why} for {WAY_ON_S} s",
            )

    def _way_on(self, core, ev: int) -> str:
        # how the standing ambulance could go on now ("" if it cannot)
        g, vi, vf = self.graph, core.vi, core.vf
        lane, x, length = int(vi[K.I_LANE, ev]), float(vf[K.F_POS, ev]), float(vf[K.F_LEN, ev])
        al = core.alive()
        al = al[al != ev]
        ln, pos, v = vi[K.I_LANE, al], vf[K.F_POS, al], vf[K.F_SPEED, al]
        standing = v < core.settings.halt_speed_mps
        on_conn = g.kind[ln] == KIND_CONNECTOR
        # a vehicle whose rear is still over its stop line occupies the end of the lane it left
        src = np.where(on_conn, g.source[np.maximum(ln, 0)], -1)
        over = on_conn & (pos < vf[K.F_LEN, al])

        # paths in use: occupied, left by a vehicle whose rear is still in them, or about to be
        # entered by a vehicle that can no longer stop before its line (v^2 / 2b + 1 m)
        for s in list(self._rear_in):
            if vi[K.I_ALIVE, s] != 1 or vf[K.F_POS, s] >= vf[K.F_LEN, s] or g.kind[vi[K.I_LANE, s]] == KIND_CONNECTOR:
                del self._rear_in[s]
        rear_in = list(self._rear_in.values())
        app = g.kind[ln] == KIND_APPROACH
        dist = np.where(app, g.length[np.maximum(ln, 0)] - pos, np.inf)
        b = float(core.params[P_B])
        unstoppable = app & (v > YIELD_MOVING_MPS) & (v * v / (2.0 * b) + 1.0 > dist)
        coming = [g.conn[ln[k], vi[K.I_TURN, al[k]]] for k in np.flatnonzero(unstoppable)]
        busy = np.unique(
            np.concatenate([ln[on_conn], np.asarray(rear_in, dtype=np.int64), np.asarray(coming, dtype=np.int64)])
        )
        busy = busy[busy >= 0]

        def room(exit_lane: int) -> bool:  # room for it at the start of the lane after the box
            tail = pos[ln == exit_lane] - vf[K.F_LEN, al][ln == exit_lane]
            return tail.size == 0 or bool(tail.min() > 2 * length)

        for adj in (g.left[lane], g.right[lane]):
            if adj < 0:
                continue
            on = ln == adj
            beside = on & (pos > x - FREE_BEHIND_M) & (pos - vf[K.F_LEN, al] < x + length)
            beside |= over & (src == adj) & (g.length[adj] + pos - vf[K.F_LEN, al] < x + length)
            path = g.conn[adj, vi[K.I_TURN, ev]]
            blocked = g.conflict[path, busy].any() or not room(g.next[path])
            if not beside.any() and not (on & standing & (pos > x)).any() and not blocked:
                return f"lane {adj} beside it is free, and its path through the junction too"
        j = g.junction[lane]
        if ((ln == lane) & (pos > x)).any():
            return ""
        box = g.junction[busy] == j  # paths in use in this junction, rears still in them too
        # moving within FREE_BEHIND_M of its other stop lines, along the road (over a short road, from the box
        # before it, where a priority driver for those lines may be now)
        to_line = self._lines(int(j), lane)[np.maximum(ln, 0)]
        moving_near = ~standing & (g.length[np.maximum(ln, 0)] - pos + to_line < FREE_BEHIND_M)
        if not box.any() and not moving_near.any() and room(g.next[g.conn[lane, vi[K.I_TURN, ev]]]):
            return "its way through the empty junction is clear"
        return ""

    def _lines(self, j: int, own: int) -> np.ndarray:
        """Return [L] how far each lane's end lies before a stop line of junction ``j`` but that of lane ``own`` [m]
        (0 for its approaches; through the box and the lanes before them while under ``FREE_BEHIND_M``; inf
        elsewhere)."""
        key = j * self.graph.n_lanes + own
        if key not in self._to_line:
            g = self.graph
            dist = np.full(g.n_lanes, np.inf)
            todo = [int(x) for x in np.flatnonzero((g.kind == KIND_APPROACH) & (g.junction == j)) if x != own]
            dist[todo] = 0.0
            if self._feeding is None:  # (lane -> the paths into it, once)
                self._feeding = {}
                for c in np.flatnonzero(g.kind == KIND_CONNECTOR):
                    self._feeding.setdefault(int(g.next[c]), []).append(int(c))
            feeding = self._feeding
            while todo:
                lane = todo.pop()
                for c in feeding.get(lane, []):  # the paths into it, and the lanes they leave
                    for up, d in ((c, dist[lane] + g.length[lane]), (int(g.source[c]), 0.0)):
                        d = d if up == c else dist[c] + g.length[c]
                        if d < FREE_BEHIND_M and d < dist[up]:
                            dist[up] = d
                            todo.append(up)
            self._to_line[key] = dist
        return self._to_line[key]

    def _note_corridor(self, core) -> None:
        # the cars the ambulance may pass: those in an open emergency lane, and those that were when
        # it closed, as long as the ambulance is in that lane
        ev, lane0, alive0 = self._ev0, self._lane0, self._alive0
        em = core.em_lane
        for s, lane in list(self._corridor.items()):
            if not alive0[s] or lane0[s] != lane or (not em[lane] and (ev < 0 or lane0[ev] != lane)):
                del self._corridor[s]
        cars = np.flatnonzero(alive0 & (core.vi[K.I_CLASS] == K.CLASS_CAR) & em[np.maximum(lane0, 0)] & (lane0 >= 0))
        for s in cars:
            self._corridor[int(s)] = int(lane0[s])

    def _note_making_way(self, core) -> None:
        # a car the ambulance came within yield distance of, behind it on its approach, may make
        # way against the signal on that approach (a driver who starts to make way finishes,
        # even once the ambulance has dropped back or changed lanes)
        g, ev = self.graph, self._ev0
        for s, a in list(self._made_way.items()):
            if not self._alive0[s] or g.kind[self._lane0[s]] != KIND_APPROACH or g.approach[self._lane0[s]] != a:
                del self._made_way[s]
        if ev < 0 or g.kind[self._lane0[ev]] != KIND_APPROACH:
            return
        a = g.approach[self._lane0[ev]]
        al = np.flatnonzero(self._alive0)
        on = al[(g.kind[self._lane0[al]] == KIND_APPROACH) & (g.approach[self._lane0[al]] == a)]
        behind = self._x0[on] - self._x0[ev]
        for s in on[(behind > 0.0) & (behind < core.settings.ev_yield_distance_m)]:
            self._made_way[int(s)] = int(a)

    def _making_way(self, s: int) -> bool:
        # the ambulance came within yield distance behind slot s on the approach it is leaving
        return self._made_way.get(int(s)) == int(self.graph.approach[self._lane0[s]])

    def after_second(self, core) -> None:
        """Check conservation and that the ambulance is not stranded (once per simulated second)."""
        self._check_stranded(core)
        si = core.si
        entered, exited, moving = int(si[K.SI_ENTERED]), int(si[K.SI_EXITED]), core.n_vehicles
        if entered != moving + exited:
            self.report.add("conservation", f"t={core.time:.1f} entered {entered} != in {moving} + exited {exited}")
        ev_in = int(si[K.SI_EV_STATE] in (K.EV_IN_NETWORK, K.EV_DONE))
        taken = int(core.arr_ptr.sum())
        if entered != taken + ev_in:
            self.report.add(
                "conservation", f"t={core.time:.1f} entered {entered} != from backlogs {taken} + ambulance {ev_in}"
            )

    def _overlaps(self, core, t: float, al: np.ndarray, ln: np.ndarray, x: np.ndarray, length: np.ndarray) -> None:
        g, rep = self.graph, self.report
        if al.size == 0:
            return
        # same lane: the rear of each vehicle stays behind the front of the one behind it
        idx = np.lexsort((x, ln))
        ls, xs, lens, ss = ln[idx], x[idx], length[idx], al[idx]
        bad = (ls[1:] == ls[:-1]) & (xs[1:] - lens[1:] < xs[:-1] - TOL_M)
        ev = int(core.si[K.SI_EV_SLOT])
        passing: set[int] = set()

        def corridor(lane: int, other: int) -> bool:
            # the ambulance may pass a car in an open emergency lane (see _note_corridor)
            if core.vi[K.I_CLASS, other] != K.CLASS_CAR or not (
                self._corridor.get(other) == lane or other in self._passing
            ):
                return False
            passing.add(other)
            return True

        for k in np.flatnonzero(bad):
            a, b = int(ss[k]), int(ss[k + 1])
            if ev in (a, b) and corridor(int(ls[k]), b if a == ev else a):
                continue
            rep.add(
                "overlaps",
                f"t={t:.1f} lane {ls[k]}: slot {ss[k]} front {xs[k]:.2f} overlaps slot {ss[k + 1]} rear "
                f"{xs[k + 1] - lens[k + 1]:.2f}",
            )
        # across a lane boundary: a vehicle whose rear still covers the previous lane
        front = np.full(g.n_lanes, -np.inf)
        np.maximum.at(front, ln, x)
        for k in np.flatnonzero(x < length):
            s, lane = al[k], ln[k]
            prev = g.source[lane] if g.kind[lane] == KIND_CONNECTOR else core.vi[K.I_LASTCONN, s]
            if prev < 0:
                continue
            rear_on_prev = g.length[prev] - (length[k] - x[k])
            if front[prev] > rear_on_prev + TOL_M and s == ev and g.kind[lane] == KIND_CONNECTOR:
                # the ambulance leaving a corridor: its rear may still be beside the cars it passed
                covered = al[(ln == prev) & (x > rear_on_prev + TOL_M)]
                if all(corridor(int(prev), int(o)) for o in covered):
                    continue
            if front[prev] > rear_on_prev + TOL_M:
                rep.add(
                    "overlaps",
                    f"t={t:.1f} slot {s} on lane {lane} (front {x[k]:.2f}) still covers lane {prev} back to "
                    f"{rear_on_prev:.2f}, where a vehicle's front is at {front[prev]:.2f}",
                )
        rep.corridor_passes += len(passing - self._passing)
        self._passing = passing
        # connectors leaving the same lane share their first metres
        conn = g.kind[ln] == KIND_CONNECTOR
        if conn.sum() > 1:
            ci = np.flatnonzero(conn)
            src = g.source[ln[ci]]
            order = np.lexsort((x[ci], src))
            ci, src = ci[order], src[order]
            for a, b in zip(ci[:-1], ci[1:], strict=True):  # b ahead of a on the same source
                if g.source[ln[a]] != g.source[ln[b]] or ln[a] == ln[b]:
                    continue
                rear_b = x[b] - length[b]
                if rear_b < min(g.shared_m[ln[a]], g.shared_m[ln[b]]) and x[a] > rear_b + TOL_M:
                    rep.add(
                        "overlaps",
                        f"t={t:.1f} slots {al[a]} (connector {ln[a]}, front {x[a]:.2f}) and {al[b]} (connector "
                        f"{ln[b]}, rear {rear_b:.2f}) overlap where their paths share the road",
                    )
