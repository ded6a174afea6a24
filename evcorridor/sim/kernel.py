"""The vectorized traffic core: every vehicle is a column of two arrays.

One call of :func:`advance` runs ``n_sub`` substeps for all vehicles in compiled code
(numba); Python never loops over vehicles. A substep:

1. sort vehicles by (lane, position) with an insertion sort on last substep's order
   (nearly sorted, so O(n)), find each lane's segment, count junction-box occupancy,
   detect collisions;
2. advance the signal state machines (yellow and all-red inserted on every change; a movement a
   phase only permits gives way, and a protected turn about to go permitted clears first); let
   the ambulance claim its path at a red, and cars in an open emergency lane ahead of it pull
   aside (the corridor: they stop at the lane's edge and it passes them);
3. lane changes: mandatory (route, emergency lane), yielding to the ambulance,
   discretionary MOBIL; at most one vehicle enters each lane per substep, so two
   changes can never claim the same gap;
4. IDM accelerations against the nearest obstacle ahead: the next vehicle in the
   lane, the stop line when the vehicle may not enter the junction, or the last
   vehicle on the lane it will enter next; then Euler integration as highway-env
   does it (position with the old speed, then speed);
5. count the substep as lost for every vehicle waiting in an entry backlog, then insert the
   arrivals due by the end of the substep where the entry has room (at the entry then; an entry
   on a road between two junctions, where trips of an imported network may begin, only where
   whoever may drive onto it next could still stop behind the newcomer).

Time loss (delay) is accounted during the integration, as SUMO's ``timeLoss``: in a substep a
vehicle loses the time it drove minus the free-flow time of the way it drove, ``dt - sum(d_i /
v_ref_i)`` over the lanes it was on (d_i metres at its clear-weather desired speed v_ref_i),
so over a trip the losses add up exactly to travel time minus the free-flow time of the lanes
driven. The moment a vehicle reaches its exit (or the incident site, or where a trip ending inside
the network ends: ``I_DEST``, ``F_DEST_M``) is interpolated within
the substep (its front moves at the substep's speed). With trip records on, every vehicle
leaving writes a record (``TR_*``) to a buffer that the core drains after each call.

Layouts of the state arrays are given by the ``F_*``/``I_*``/``S*_*`` constants.

>>> (GS_GREEN, GS_YELLOW, GS_ALL_RED), (EV_PENDING, EV_WAITING, EV_IN_NETWORK, EV_DONE)
((0, 1, 2), (0, 1, 2, 3))

The car-following stage, :func:`idm`, for one vehicle at 10 m/s wanting 13.9 m/s:

>>> from evcorridor.sim.params import URBAN
>>> p = URBAN.as_array()
>>> round(idm(10.0, 13.9, 1e9, 0.0, False, p), 2)  # free road: accelerating [m/s2]
1.46
>>> round(idm(10.0, 13.9, 20.0, 0.0, True, p), 2)  # a standing vehicle 20 m ahead: braking
-3.79
"""

from __future__ import annotations

import numpy as np
from numba import njit

from evcorridor.network.lane_graph import (
    KIND_APPROACH,
    KIND_CONNECTOR,
    PERM_NORMAL,
    PERM_SHARED,
    SIG_GREEN,
    SIG_RED,
    SIG_YELLOW,
)
from evcorridor.sim.params import (
    P_A,
    P_ACC_MAX,
    P_ANTICIPATE,
    P_B,
    P_DELTA,
    P_LC_BRAKE,
    P_LC_DELAY,
    P_LC_GAIN,
    P_LEN_IN_GAP,
    P_POLITE,
    P_S0,
    P_T,
)

# Vehicle float fields vf[F_*, slot]
F_POS, F_SPEED, F_ACC, F_LEN, F_V0F, F_LOSS, F_ARRIVE, F_LC_TIMER = range(8)
F_DEPART, F_WAIT = 8, 9  # insertion time [s]; time below the halt speed (trip records) [s]
F_DEST_M = 10  # a trip ending inside the network: how far along its I_DEST approach it ends [m]
NF = F_DEST_M + 1  # (tests/sim/test_kernel_layout.py checks every record is 0..N-1, no gap)
# Vehicle int fields vi[I_*, slot]
I_ALIVE, I_LANE, I_CLASS, I_TURN, I_COMMIT, I_ORIGIN, I_LASTCONN, I_RIDX, I_WIDE, I_HOLD, I_RESERVED = range(11)
I_TRIP, I_STOPS, I_NJ = 11, 12, 13  # index in its entry's schedule (-1 ambulance); stops; stop lines crossed
I_ASIDE = 14  # 1: pulled aside in an emergency lane, the ambulance passing it (see _pull_aside)
I_DEST = 15  # a trip ending inside the network: 1 + the approach it ends on (F_DEST_M along it); 0: at an exit
NI = I_DEST + 1
CLASS_CAR, CLASS_EV, CLASS_PARKED = 0, 1, 2
COMMIT_NONE, COMMIT_YELLOW, COMMIT_RED_CRAWL, COMMIT_MAKE_WAY = 0, 1, 2, 3

# Scalar float state sf[SF_*]
SF_TIME, SF_EV_SPAWN, SF_EV_EXIT, SF_EV_LOSS, SF_DT, SF_MIN_GREEN, SF_YELLOW, SF_ALL_RED = range(8)
SF_CRAWL, SF_YIELD_DIST, SF_HALT, SF_LOSS_STEP, SF_EV_LOSS_STEP, SF_VLEN = range(8, 14)
SF_EV_DEST_POS, SF_PED_BLOCK, SF_FUEL, SF_CO2 = range(14, 18)
SF_CRITICAL_GAP = 18  # give-way junctions: the lag an entering driver needs to the next priority vehicle [s]
SF_PED_EXCLUSIVE = 19  # 1: during a walk interval every movement of the junction has red (0: turning traffic only)
SF_PERMITTED_GAP = 20  # signals: the lag a permitted turn needs to the next vehicle of a protected movement [s]
SF_GIVE_WAY_HEAD_START = 21  # 1: a give-way driver's start-up from where it stands to its line counts in its lag
SF_LAG_BY_SEGMENTS = 22  # 1: a priority vehicle speeds up to each road's own limit on its way (0: to its path's)
NSF = SF_LAG_BY_SEGMENTS + 1
# _gap_accepted's rules (one argument, bits)
RULE_BY_SEGMENTS = 1  # a priority vehicle speeds up to each road's own limit on its way (SF_LAG_BY_SEGMENTS)
RULE_BEHIND_WAITING = 2  # vehicles behind a first driver waiting at its line for another path are no threat
RULE_EV = 4  # the one giving way is the ambulance: a driver held for its claim is no threat to it
# Scalar int state si[SI_*]
SI_N, SI_EV_SLOT, SI_EV_STATE, SI_EV_APPROACH, SI_EV_TURN, SI_EXITED, SI_COLLISIONS = range(7)
SI_RED_VIOLATIONS, SI_EV_STOPS, SI_SWITCHES, SI_HARD_STOPS, SI_ENTERED, SI_EXITED_STEP = range(7, 13)
SI_EV_DEST_APPROACH, SI_EV_PATH_N, SI_MAKE_WAY = range(13, 16)
SI_TRIPS_N = 16  # trip records written since the core last drained the buffer
NSI = SI_TRIPS_N + 1
EV_PENDING, EV_WAITING, EV_IN_NETWORK, EV_DONE = 0, 1, 2, 3
# Signal int state sig_i[j, G_*] and float state sig_f[j, G_T]
G_STATE, G_PHASE, G_NEXT, G_REQ = range(4)
# Per-junction statistics jf[j, JF_*]
JF_LOSS, JF_EV_LOSS, JF_EV_STOPS, JF_SPILL_S, JF_SPILL_EVENTS, JF_SPILL_NOW, JF_SPILL_PREV, JF_CROSS = range(8)
NJF = JF_CROSS + 1
# Completed trips of ordinary vehicles per entry, cumulative: trip_sum[entry, TS_*]
TS_N, TS_DELAY = 0, 1
# Trip record rows trip_f[TR_*, k]; trip_r[:, k]: the approaches whose stop lines it crossed, -1 padded
TR_ORIGIN, TR_INDEX, TR_CLASS, TR_ARRIVE, TR_DEPART, TR_EXIT, TR_LOSS, TR_STOPS, TR_WAIT, TR_LANE, TR_NJ = range(11)
NTR = TR_NJ + 1
# Emission model rows emis[E_*, :]: rate = c0 + c1 v a + c2 v a^2 + c3 v + c4 v^2 + c5 v^3
E_FUEL, E_CO2 = 0, 1
GS_GREEN, GS_YELLOW, GS_ALL_RED = 0, 1, 2

BIG = 1e9
LINE_MARGIN = 1.0  # vehicles stop this far before the stop line; covers the IDM overshoot (< 0.9 m) [m]
MIN_LC_GAP = 1.0  # bumper gap both sides needed for any lane change [m]
MANDATORY_BRAKE = 4.0  # braking a mandatory/yield change may impose [m/s2]
LOOKAHEAD = 200.0  # leaders further than this are ignored [m]
JAM_SPEED = 1.0  # an exit-lane tail slower than this blocks entry to the box [m/s]
CLAIM_DISTANCE = 60.0  # an ambulance this close to a red stop line claims the junction [m]
WIDE_LOCK_M = 40.0  # a car fixes its path into the next road this far before the line [m]
MISSED_TURN_M = 10.0  # a car halted this close to the line in a wrong lane gives up its turn [m]
LC_STRIDE = 2  # ordinary drivers decide on lane changes every 2nd substep (0.4 s by default)
LC_ENTRY_GUARD = 40.0  # no change into a lane this close to its start while the box feeds it [m]
PARKED_LOOKAHEAD = 80.0  # a parked car this close ahead makes a driver leave the lane [m]
EV_CLEAR_BONUS_M = 50.0  # ambulance lane choice: a lane with nobody standing ahead counts this much extra [m]
EV_PREFER_M = 5.0  # ... its preferred lanes (open emergency lane, else serving its turn) this much [m]
EV_LANE_HYST_M = 10.0  # ... another lane must be this much better to change [m]
EV_PATH_LOOK_M = 15.0  # ... this close to the line it also looks at whether each lane's path is clear [m]
EV_BLOCKED_PATH_M = 100.0  # ... a lane whose path is blocked counts this much less [m]
EV_ROOM_AFTER_M = 8.0  # ... as is one whose next lane has standing traffic this close to its start [m]
EV_LANE_STEP_M = 5.0  # ... a lane further away counts this much less per lane in between [m]
EV_DISCHARGE_M = 30.0  # ... a queue discharging at green: this much less per vehicle ahead of it [m] (2 s at ~15 m/s)
LC_NONE, LC_CLOSED = -1, -2  # lc_into per lane and substep: no entrant yet / no more; else the entrant's slot
EV_DISCHARGE_HEADWAY_S = 2.0  # ... of which one vehicle per this many seconds will have crossed before it arrives [s]
SIGNAL_LOOK_M = 10.0  # a follower heeds its signal within its braking reach plus this much [m]
COMMIT_MARGIN = 0.5  # margin on the comfortable stopping distance that fixes a vehicle's lane and path [m]
SHARED_PROMISE_M = 30.0  # a car this close to the line keeps a shared turn even as its lane stops sharing [m]
STUCK_SPEED = 1.0  # a car slower than this is stuck (gives up its turn, skips discretionary changes) [m/s]
ANTICIPATE_MARGIN_M = 1.0  # a slower turn ahead is anticipated within braking reach v^2/b plus this [m]
BRAKE_CURVE_SHARE = 0.5  # braking to a slower turn starts once it needs this share of b [-]
BRAKE_CURVE_MIN_M = 0.5  # ... its distance to the line counted as at least this [m]
YIELD_MOVING_SPEED = 0.5  # a yielding vehicle gives way to a crossing one faster than this ... [m/s]
YIELD_MARGIN_M = 1.0  # ... that could not stop (v^2/2b plus this) before its line [m]
WAITING_AT_LINE_M = 2.0  # ... and one slow at the front of its lane this close to its line waits to go first [m]
PERMITTED_APPROACH_MPS = 7.0  # a permitted turn reaches its line at most this fast: first in its lane once the
# vehicle ahead has crossed (a time gap and a jam gap behind it), it can still stop there comfortably [m/s]
SPEED_UP_ALLOWANCE_S = 1.0  # a gap judged at the priority vehicle's speed is taken only if, speeding up as hard as
# it can, it would still leave the critical headway less this [s]
INSERT_ROOM_M = 0.5  # an entrant needs s0 plus this behind the lane's last vehicle [m]
TIME_EPS = 1e-9  # clock comparisons tolerate this rounding [s]
LINE_EPS_M = 1e-3  # a vehicle held at its line stands this far before it [m]


def compiled(**options):
    """Return numba's ``njit`` for the kernel's functions (cached, numpy's error model, and ``options``).

    Compiled without numba's reference counting (its private ``_nrt=False``): the kernel allocates nothing and
    keeps no array beyond a call, so counting every array passed to a function or taken from a tuple up and
    down (a call each time, most of them on arrays bound without an owner) only cost time, about a third of
    the simulation's. Allocating an array in here is then a compile error."""
    return njit(cache=True, error_model="numpy", _nrt=False, **options)


@compiled()
def idm(v: float, v0: float, gap: float, v_lead: float, has_lead: bool, p: np.ndarray) -> float:
    """Return the IDM acceleration (highway-env's formula) for speed v, desired v0, gap."""
    a = p[P_A]
    r = max(v, 0.0) / max(v0, 1e-2)
    if p[P_DELTA] == 4.0:
        r2 = r * r
        acc = a * (1.0 - r2 * r2)  # the usual exponent, without a pow() call
    else:
        acc = a * (1.0 - r ** p[P_DELTA])
    if has_lead:
        dv = v - v_lead
        s_star = p[P_S0] + v * p[P_T] + v * dv / (2.0 * np.sqrt(a * p[P_B]))
        g = gap if abs(gap) > 1e-2 else 1e-2
        q = s_star / g
        acc -= a * q * q
    return acc


@compiled()
def _eff_gap(front_lead: float, len_lead: float, front_self: float, p: np.ndarray) -> float:
    # Gap as the IDM of the preset measures it (bumper or front-to-front).
    return front_lead - front_self - (len_lead if p[P_LEN_IN_GAP] > 0.5 else 0.0)


@compiled()
def _line_gap(dist_to_line: float, p: np.ndarray) -> float:
    # A stop line acts as a standing leader whose equilibrium gap puts the front
    # bumper LINE_MARGIN before the line.
    return dist_to_line - LINE_MARGIN + p[P_S0]


@compiled(inline="always")
def _cuts_in(
    ct,
    dt,
    p,
    vf,
    vi,
    order,
    lane_start,
    lane_n,
    occ,
    yielded_ptr,
    yielded_idx,
    g_give_way,
    mov_yield,
    g_movement,
    g_source,
    g_conn,
    g_conn_wide,
    g_length,
):
    """Return whether a vehicle taking connector ``ct`` would cut in on a driver giving way to it who has already
    gone: one on a connector that yields to ``ct`` (always, or while permitted), or first on its way there from
    its lane and past its stopping point (it decided on the traffic it saw; it cannot stop for a new arrival)."""
    for ci in range(yielded_ptr[ct], yielded_ptr[ct + 1]):
        q = yielded_idx[ci]  # (it gives way to ct where their movements cross or merge)
        if not (g_give_way[q] or mov_yield[g_movement[q]]):
            continue
        if occ[q] > 0:
            return True
        src = g_source[q]
        if lane_n[src] == 0:
            continue
        o = order[lane_start[src] + lane_n[src] - 1]  # the first at its line
        t = vi[I_TURN, o]
        if (g_conn[src, t] == q or g_conn_wide[src, t] == q) and _past_stop_point(
            vf[F_SPEED, o], g_length[src] - vf[F_POS, o], dt, p
        ):
            return True
    return False


@compiled()
def _past_stop_point(v: float, dist: float, dt: float, p: np.ndarray) -> bool:
    # After this substep it could no longer stop comfortably (at b) before the line.
    return _stop_distance(v, dt, p) + COMMIT_MARGIN > dist


@compiled()
def _stop_distance(v: float, dt: float, p: np.ndarray) -> float:
    # Distance to stop braking at b, as the integration moves it: positions advance on the old speed,
    # so the discrete stop takes about one substep's travel more than v^2 / 2b.
    return v * v / (2.0 * p[P_B]) + v * dt


@compiled()
def _sort(order: np.ndarray, n: int, vi: np.ndarray, vf: np.ndarray, free_slots: np.ndarray) -> int:
    """Drop dead slots from ``order`` (freeing them only now, so a slot is never listed
    twice) and insertion-sort it by (lane, position)."""
    m = 0
    for k in range(n):
        s = order[k]
        if vi[I_ALIVE, s] == 1:
            order[m] = s
            m += 1
        else:
            free_slots[0] += 1
            free_slots[free_slots[0]] = s
    for k in range(1, m):
        s = order[k]
        ls, ps = vi[I_LANE, s], vf[F_POS, s]
        j = k - 1
        while j >= 0:
            t = order[j]
            lt = vi[I_LANE, t]
            if lt > ls or (lt == ls and vf[F_POS, t] > ps):
                order[j + 1] = t
                j -= 1
            else:
                break
        order[j + 1] = s
    return m


@compiled()
def _segments(order, n, vi, lane_start, lane_n, rank):
    lane_n[:] = 0
    lane_start[:] = 0
    for k in range(n):
        s = order[k]
        ln = vi[I_LANE, s]
        if lane_n[ln] == 0:
            lane_start[ln] = k
        lane_n[ln] += 1
        rank[s] = k


@compiled(inline="always")
def _turn_allowed(lane, turn, vclass, conn, perm, em_lane, lane_approach, em_approach_open):
    """May this vehicle reach its turn from ``lane``?"""
    c = conn[lane, turn]
    if c < 0:
        return False
    if vclass == CLASS_EV:
        # its open emergency lane, otherwise the lanes ordinary traffic uses for the turn
        if em_approach_open[lane_approach[lane]]:
            return em_lane[lane]
        return perm[c] == PERM_NORMAL
    if em_lane[lane]:
        return False
    pm = perm[c]
    if pm == PERM_NORMAL:
        return True
    if pm == PERM_SHARED:
        return em_approach_open[lane_approach[lane]]
    return False


@compiled(inline="always")
def _lane_serves(lane, turn, next_turn, vclass, conn, perm, em_lane, lane_approach, em_approach_open, next_serves):
    """``_turn_allowed``, and where its path leads to a lane limiting the turns at the next junction (a give-way
    junction's spiral lanes), that lane serves ``next_turn`` there (-1: no next turn)."""
    if not _turn_allowed(lane, turn, vclass, conn, perm, em_lane, lane_approach, em_approach_open):
        return False
    return next_turn < 0 or next_serves[conn[lane, turn], next_turn]


@compiled()
def _conn_for(ln, turn, vclass, conn, conn_wide, nxt, em_lane, wide_choice):
    """Return the connector a vehicle takes from approach lane ``ln`` for ``turn``: a car
    whose regular path ends in an emergency lane takes the wider one into the next lane.
    ``wide_choice`` (I_WIDE) is that choice once locked near the line (-1: not yet)."""
    c = conn[ln, turn]
    if conn_wide[ln, turn] < 0:
        return c
    if wide_choice == 1 or (wide_choice < 0 and vclass == CLASS_CAR and em_lane[nxt[c]]):
        return conn_wide[ln, turn]
    return c


@compiled()
def _may_proceed(c, vclass, dist, perm, approach, em_approach_open):
    """May this vehicle cross the stop line into connector c at all (signal aside)?

    The emergency lane only governs lane choice: a car still in it drives on through
    its own green rather than block the lane.
    """
    if vclass == CLASS_EV:
        return True
    pm = perm[c]
    if pm == PERM_NORMAL:
        return True
    if pm == PERM_SHARED:
        # within the last metres a car keeps a shared turn it was promised
        return em_approach_open[approach[c]] or dist < SHARED_PROMISE_M
    return False


@compiled()
def _neighbours_at(lane, x, order, lane_start, lane_n, vf):
    """Return (leader slot, follower slot) in ``lane`` around front position x (-1: none)."""
    lo = lane_start[lane]
    cnt = lane_n[lane]
    # binary search: first index with pos > x
    a, b = 0, cnt
    while a < b:
        mid = (a + b) // 2
        if vf[F_POS, order[lo + mid]] > x:
            b = mid
        else:
            a = mid + 1
    lead = order[lo + a] if a < cnt else -1
    foll = order[lo + a - 1] if a > 0 else -1
    return lead, foll


@compiled()
def _passes(a, b, vi):
    """Do slots a and b pass each other in one lane (the ambulance and a car pulled aside for it)?"""
    return (vi[I_CLASS, a] == CLASS_EV and vi[I_ASIDE, b] == 1) or (vi[I_ASIDE, a] == 1 and vi[I_CLASS, b] == CLASS_EV)


@compiled()
def _in_pass(o, vi):
    """Is slot o the ambulance or a car pulled aside for it (two that may overlap in a lane)?"""
    return vi[I_CLASS, o] == CLASS_EV or vi[I_ASIDE, o] == 1


@compiled()
def _leader_index(k, n, order, vi):
    """Index in ``order`` of the vehicle ahead of order[k] in its lane that it keeps behind (-1: none)."""
    s = order[k]
    ln = vi[I_LANE, s]
    q = k + 1
    while q < n and vi[I_LANE, order[q]] == ln:
        if not _passes(s, order[q], vi):
            return q
        q += 1
    return -1


@compiled()
def _group_gap(q, n, order, vi, vf, x, p):
    """Return (gap, speed) of the binding leader for a vehicle at x behind order[q] when that is the
    ambulance passing cars pulled aside (the run of them, which overlap): the nearest rear and the
    lowest speed among them, so that it keeps behind each."""
    ln = vi[I_LANE, order[q]]
    gap = BIG
    v_lead = BIG
    r = q
    while r < n and vi[I_LANE, order[r]] == ln and _in_pass(order[r], vi):
        o = order[r]
        gap = min(gap, _eff_gap(vf[F_POS, o], vf[F_LEN, o], x, p))
        v_lead = min(v_lead, vf[F_SPEED, o])
        r += 1
    return gap, v_lead


@compiled()
def _near_pass(lane, lead, foll, order, lane_start, lane_n, vi, rank):
    """Is a lane-change gap (lead, follower in ``lane``) next to the ambulance passing cars pulled
    aside there? Nobody changes into that."""
    end = lane_start[lane] + lane_n[lane]
    for o in (lead, foll):
        if o < 0 or not _in_pass(o, vi):
            continue
        q = rank[o]
        while q < end and _in_pass(order[q], vi):
            if vi[I_ASIDE, order[q]] == 1:
                return True
            q += 1
        q = rank[o]
        while q >= lane_start[lane] and _in_pass(order[q], vi):
            if vi[I_ASIDE, order[q]] == 1:
                return True
            q -= 1
    return False


@compiled()
def _ev_neighbours_at(lane, x, order, lane_start, lane_n, vf, vi, rank):
    """Return the ambulance's (leader, follower) in ``lane`` around x, passing cars pulled aside."""
    lead, foll = _neighbours_at(lane, x, order, lane_start, lane_n, vf)
    end = lane_start[lane] + lane_n[lane]
    while lead >= 0 and vi[I_ASIDE, lead] == 1:
        q = rank[lead] + 1
        lead = order[q] if q < end else -1
    while foll >= 0 and vi[I_ASIDE, foll] == 1:
        q = rank[foll] - 1
        foll = order[q] if q >= lane_start[lane] else -1
    return lead, foll


@compiled()
def _ev_lane_score(
    lane, x, preferred, order, lane_start, lane_n, vf, vi, rank, g_length, g_speed_ev, g_conn, g_movement, mov_state
):
    """How good ``lane`` is for the ambulance at x [m]: its free run ahead, plus
    EV_PREFER_M if it is one of its preferred lanes (its open emergency lane, else the lanes serving
    its turn).

    The free run is to the stop line, plus EV_CLEAR_BONUS_M if nobody is ahead; to the line less
    EV_DISCHARGE_M per vehicle ahead if the lane's front vehicle has green (the queue discharges,
    each vehicle ahead crossing first; those that will have crossed, one per
    EV_DISCHARGE_HEADWAY_S, by the time it could reach the line at its desired speed do not count: the
    ones that take longer delay it); else to the nearest vehicle ahead, moving or not: behind a
    front vehicle facing red, everybody ahead is a queue in the making. Cars pulled aside for it
    are no obstacle."""
    bonus = EV_PREFER_M if preferred else 0.0
    lead, _ = _ev_neighbours_at(lane, x, order, lane_start, lane_n, vf, vi, rank)
    if lead < 0:
        return g_length[lane] - x + EV_CLEAR_BONUS_M + bonus
    q = lane_start[lane] + lane_n[lane] - 1
    while vi[I_ASIDE, order[q]] == 1:
        q -= 1  # (stops at lead at the latest)
    front = order[q]
    if mov_state[g_movement[g_conn[lane, vi[I_TURN, front]]]] == SIG_GREEN:
        ahead = 0
        for i in range(rank[lead], lane_start[lane] + lane_n[lane]):
            ahead += 1 - vi[I_ASIDE, order[i]]
        gone = (g_length[lane] - x) / g_speed_ev[lane] / EV_DISCHARGE_HEADWAY_S
        return g_length[lane] - x - max(ahead - gone, 0.0) * EV_DISCHARGE_M + bonus
    return vf[F_POS, lead] - vf[F_LEN, lead] - x + bonus


@compiled()
def _path_blocked(c, occ, conf_ptr, conf_idx):
    """Is a path crossing or merging with connector c occupied (or reserved)?"""
    for ci in range(conf_ptr[c], conf_ptr[c + 1]):
        if occ[conf_idx[ci]] > 0:
            return True
    return False


@compiled()
def _ev_path_blocked(c, nxt, occ, conf_ptr, conf_idx, order, lane_start, lane_n, vf):
    """Is the ambulance's path c into the box blocked now: a crossing or merging path in use, or
    standing traffic on it (a vehicle stopped on c, or the next lane nxt full to its start)?"""
    if _path_blocked(c, occ, conf_ptr, conf_idx):
        return True
    if lane_n[c] > 0:
        t = order[lane_start[c]]
        return vf[F_SPEED, t] < STUCK_SPEED and vf[F_ACC, t] <= 0.0
    if lane_n[nxt] > 0:
        t = order[lane_start[nxt]]
        return vf[F_SPEED, t] < STUCK_SPEED and vf[F_ACC, t] <= 0.0 and vf[F_POS, t] - vf[F_LEN, t] < EV_ROOM_AFTER_M
    return False


@compiled()
def _signal_stop(s, ms, dist, v, acc, v_end, t_left, dt, vi, p):
    """Must ordinary vehicle s stop at its line for signal state ``ms``? On yellow it goes only if it
    cannot stop comfortably and will clear the line a substep before the yellow ends, slowing from v
    to ``v_end`` at most on the way (a slower turn ahead); it then keeps its speed but for that
    (I_COMMIT = COMMIT_YELLOW, holding until the signal changes again), unless a slower vehicle ahead
    holds it back (``acc``, its last acceleration) so that it would no longer clear in time."""
    stop = False
    if ms == SIG_RED:
        stop = True
    elif ms == SIG_YELLOW and vi[I_COMMIT, s] != COMMIT_YELLOW:
        if _stop_distance(v, dt, p) < dist or dist > 0.5 * (v + min(v, v_end)) * (t_left - dt):
            stop = True
        else:
            vi[I_COMMIT, s] = COMMIT_YELLOW
    elif ms == SIG_YELLOW:
        # committed, but slowing (behind a slower vehicle): if at its present deceleration it no
        # longer clears before the yellow ends, it stops after all where it still can (up to acc_max)
        tt = t_left - dt
        reach = v * tt
        if acc < 0.0:
            reach = v * v / (-2.0 * acc) if v + acc * tt <= 0.0 else v * tt + 0.5 * acc * tt * tt
        if reach < dist and v * v / (2.0 * p[P_ACC_MAX]) + v * dt < dist:
            stop = True
            vi[I_COMMIT, s] = COMMIT_NONE
    if ms != SIG_YELLOW and vi[I_COMMIT, s] == COMMIT_YELLOW:
        vi[I_COMMIT, s] = COMMIT_NONE
    return stop


@compiled()
def _sibling_gap(own, src, x_along, order, lane_start, lane_n, vf, g_conn, g_conn_wide, g_shared, p):
    """Return (gap, leader speed) to the nearest vehicle ahead on another path from approach lane
    ``src`` whose rear is still where the paths share the road; ``x_along`` is the front position
    measured along the paths (negative before the stop line). (BIG, 0) if none."""
    best, v_best = BIG, 0.0
    for t in range(3):
        for cc in (g_conn[src, t], g_conn_wide[src, t]):
            if cc < 0 or cc == own or lane_n[cc] == 0:
                continue
            # the nearest vehicle ahead on that path (one that entered after it may be behind us)
            for k in range(lane_start[cc], lane_start[cc] + lane_n[cc]):
                o = order[k]
                if vf[F_POS, o] > x_along:
                    if vf[F_POS, o] - vf[F_LEN, o] < g_shared[cc]:
                        gap = _eff_gap(vf[F_POS, o], vf[F_LEN, o], x_along, p)
                        if gap < best:
                            best, v_best = gap, vf[F_SPEED, o]
                    break
    return best, v_best


@compiled()
def _v0(s, lane, vi, vf, g_speed, g_speed_ev):
    if vi[I_CLASS, s] == CLASS_EV:
        return g_speed_ev[lane]
    return g_speed[lane] * vf[F_V0F, s]


@compiled()
def _acc_behind(s, lead, vf, p, v0):
    """IDM acceleration of slot s following slot lead in the same lane (lead -1: free road)."""
    if lead < 0:
        return idm(vf[F_SPEED, s], v0, BIG, 0.0, False, p)
    gap = _eff_gap(vf[F_POS, lead], vf[F_LEN, lead], vf[F_POS, s], p)
    return idm(vf[F_SPEED, s], v0, gap, vf[F_SPEED, lead], True, p)


@compiled()
def advance(
    n_sub,
    vf,
    vi,
    order,
    free_slots,
    sf,
    si,
    p,
    g_length,
    g_speed,
    g_speed_ev,
    g_kind,
    g_left,
    g_right,
    g_approach,
    g_junction,
    g_next,
    g_conn,
    g_conn_wide,
    g_perm,
    g_movement,
    g_source,
    g_conflict,
    g_shared,
    g_give_way,
    g_look_back,
    g_merge_ahead,
    g_junction_give_way,
    g_room_by_length,
    yield_ptr,
    yield_idx,
    yield_at_m,
    merge_ptr,
    merge_idx,
    feed_ptr,
    feed_idx,
    g_next_serves,
    g_looks_ahead,
    conf_ptr,
    conf_idx,
    g_entry,
    g_lane_entry,
    phase_mov,
    phase_permitted,
    g_mov_start,
    g_ped_guard,
    g_phase_walk,
    sig_i,
    sig_f,
    mov_state,
    mov_yield,
    em_lane,
    em_approach_open,
    arr_t,
    arr_route,
    arr_v0f,
    arr_n,
    arr_dest,
    arr_dest_m,
    arr_ptr,
    lane_start,
    lane_n,
    rank,
    occ,
    pend,
    last_entrant,
    lc_into,
    vr,
    ev_route,
    jf,
    ev_path,
    emis,
    g_speed_ref,
    g_speed_ev_ref,
    trip_sum,
    trip_f,
    trip_r,
    vh,
    claim,
    mov_held,
    yielded_ptr,
    yielded_idx,
):
    """Run ``n_sub`` substeps of the traffic simulation in place (see module docstring)."""
    dt = sf[SF_DT]
    rec_on = trip_f.shape[1] > 0
    n_junc = sig_i.shape[0]
    n_app = g_entry.shape[0]
    emis_on = np.any(emis)  # (any nonzero coefficient; a reduction allocates nothing)
    any_permitted = np.any(phase_permitted)  # (else no vehicle needs its path's permitted state looked up)
    si[SI_EXITED_STEP] = 0
    sf[SF_LOSS_STEP] = 0.0
    sf[SF_EV_LOSS_STEP] = 0.0
    # The stages taking more than 30 arguments get their arrays as one tuple, built here once per call. Python
    # passes a longer call as a tuple, which numba would build at every substep, and only a call of at most 30
    # arguments can be inlined (numba's inline="always"); every stage is inlined, as in the unstaged kernel.
    accelerations_arrays = (
        claim,
        vf,
        vi,
        order,
        sf,
        p,
        g_length,
        g_speed,
        g_speed_ev,
        g_kind,
        g_approach,
        g_junction,
        g_next,
        g_conn,
        g_conn_wide,
        g_perm,
        g_movement,
        g_source,
        g_conflict,
        g_shared,
        g_give_way,
        g_look_back,
        g_merge_ahead,
        g_junction_give_way,
        g_room_by_length,
        yield_ptr,
        yield_idx,
        yield_at_m,
        merge_ptr,
        merge_idx,
        feed_ptr,
        feed_idx,
        conf_ptr,
        conf_idx,
        sig_f,
        mov_state,
        mov_yield,
        em_lane,
        em_approach_open,
        lane_start,
        lane_n,
        occ,
        pend,
        last_entrant,
        vr,
        jf,
        g_lane_entry,
        arr_t,
        arr_route,
        arr_v0f,
        arr_n,
        arr_ptr,
        mov_held,
    )
    arrivals_arrays = (
        vf,
        vi,
        order,
        free_slots,
        sf,
        si,
        p,
        g_speed,
        g_speed_ev,
        g_approach,
        g_conn,
        g_perm,
        g_next_serves,
        g_looks_ahead,
        g_entry,
        em_lane,
        em_approach_open,
        arr_t,
        arr_route,
        arr_v0f,
        arr_n,
        arr_ptr,
        lane_start,
        lane_n,
        lc_into,
        vr,
        ev_route,
        feed_ptr,
        feed_idx,
        g_length,
        g_source,
        arr_dest,
        arr_dest_m,
    )
    integrate_arrays = (
        vf,
        vi,
        order,
        sf,
        si,
        p,
        g_length,
        g_kind,
        g_approach,
        g_junction,
        g_next,
        g_conn,
        g_conn_wide,
        g_movement,
        mov_state,
        em_lane,
        last_entrant,
        vr,
        jf,
        ev_path,
        emis,
        g_speed_ref,
        g_speed_ev_ref,
        trip_sum,
        trip_f,
        trip_r,
        vh,
    )
    lane_changes_arrays = (
        vf,
        vi,
        order,
        free_slots,
        sf,
        p,
        g_length,
        g_speed,
        g_speed_ev,
        g_kind,
        g_left,
        g_right,
        g_approach,
        g_next,
        g_conn,
        g_conn_wide,
        g_next_serves,
        g_looks_ahead,
        g_perm,
        g_movement,
        conf_ptr,
        conf_idx,
        mov_state,
        em_lane,
        em_approach_open,
        lane_start,
        lane_n,
        rank,
        occ,
        pend,
        last_entrant,
        lc_into,
        vr,
        g_give_way,
        mov_yield,
        g_source,
        yielded_ptr,
        yielded_idx,
    )
    any_aside = True  # (unknown at the first substep)
    for _sub in range(n_sub):
        t = sf[SF_TIME]
        # ---- 1. sort, segments, occupancy, collisions
        n = _occupancy(
            vf,
            vi,
            order,
            free_slots,
            si,
            g_kind,
            g_next,
            lane_start,
            lane_n,
            rank,
            occ,
            pend,
        )
        # ---- 2. signals
        _signals(
            dt,
            n_junc,
            sf,
            si,
            phase_mov,
            phase_permitted,
            g_mov_start,
            g_ped_guard,
            g_phase_walk,
            sig_i,
            sig_f,
            mov_state,
            mov_yield,
            mov_held,
        )
        # ---- ambulance claim on its junction
        ev, ev_lane = _ev_claim(
            n_junc,
            claim,
            vf,
            vi,
            si,
            g_length,
            g_kind,
            g_junction,
            g_conn,
            g_perm,
            g_movement,
            mov_state,
        )
        # ---- the corridor: cars in an open emergency lane ahead of the ambulance pull aside
        any_aside = _pull_aside(
            n, dt, ev, any_aside, vf, vi, order, sf, p, g_length, g_kind, g_approach, g_source, em_lane
        )
        # ---- 3. lane changes
        n = _lane_changes(t, dt, n, ev, ev_lane, lane_changes_arrays)
        # ---- 4. accelerations (positions are read before any is moved)
        _accelerations(dt, n, n_junc, ev, t, any_permitted, accelerations_arrays)
        # ---- integration, lane transitions, time loss, emissions
        loss = _integrate(t, dt, n, rec_on, emis_on, integrate_arrays)
        # ---- 5. arrivals from the backlogs (the ambulance first), placed at the entry at the end of
        # the substep (t + dt); whoever waited since its start lost all of it, getting in now or not
        loss = _arrivals(t, dt, n_app, loss, arrivals_arrays)
        sf[SF_LOSS_STEP] += loss
        sf[SF_TIME] = (np.floor(t / dt + 0.5) + 1.0) * dt  # on the substep clock, without drift


@compiled(inline="always")
def _occupancy(
    vf,
    vi,
    order,
    free_slots,
    si,
    g_kind,
    g_next,
    lane_start,
    lane_n,
    rank,
    occ,
    pend,
):
    """Sort the vehicles by (lane, position), find each lane's segment, count junction-box occupancy
    (connectors, reservations, rears still in the box) and the vehicles bound for each lane, count
    collisions (overlaps in a lane); return the number of vehicles."""
    n = _sort(order, si[SI_N], vi, vf, free_slots)
    si[SI_N] = n
    _segments(order, n, vi, lane_start, lane_n, rank)
    occ[:] = 0
    pend[:] = 0
    for k in range(n):
        s = order[k]
        ln = vi[I_LANE, s]
        if g_kind[ln] == KIND_CONNECTOR:
            occ[ln] += 1
            pend[g_next[ln]] += 1
        else:
            if vi[I_RESERVED, s] >= 0:
                # a yielding vehicle past its last point to stop has its path reserved
                occ[vi[I_RESERVED, s]] += 1
            if vi[I_LASTCONN, s] >= 0:
                # rear still inside the box
                if vf[F_POS, s] < vf[F_LEN, s]:
                    occ[vi[I_LASTCONN, s]] += 1
                else:
                    vi[I_LASTCONN, s] = -1
        if k + 1 < n:
            o = order[k + 1]
            if vi[I_LANE, o] == ln and vf[F_POS, o] - vf[F_LEN, o] < vf[F_POS, s] - 1e-6 and not _passes(s, o, vi):
                si[SI_COLLISIONS] += 1
    return n


@compiled(inline="always")
def _signals(
    dt,
    n_junc,
    sf,
    si,
    phase_mov,
    phase_permitted,
    g_mov_start,
    g_ped_guard,
    g_phase_walk,
    sig_i,
    sig_f,
    mov_state,
    mov_yield,
    mov_held,
):
    """Advance every junction's signal state machine by dt and set the state of each of its own
    movements (``g_mov_start[j]`` on; ``phase_mov[j, phase, m]`` for its local movement m), whether it
    goes permitted (``mov_yield``: the current phase only permits it), and whether its red holds its traffic back
    from anyone giving way to it (``mov_held``: red, and not green in the phase a change under way leads to)."""
    for j in range(n_junc):
        sig_f[j, 0] += dt
        st = sig_i[j, G_STATE]
        if st == GS_GREEN:
            if sig_i[j, G_REQ] != sig_i[j, G_PHASE] and sig_f[j, 0] >= sf[SF_MIN_GREEN] - TIME_EPS:
                sig_i[j, G_NEXT] = sig_i[j, G_REQ]
                sig_i[j, G_STATE] = GS_YELLOW
                sig_f[j, 0] = 0.0
                si[SI_SWITCHES] += 1
        elif st == GS_YELLOW:
            if sig_f[j, 0] >= sf[SF_YELLOW] - TIME_EPS:
                sig_i[j, G_STATE] = GS_ALL_RED
                sig_f[j, 0] = 0.0
        if sig_i[j, G_STATE] == GS_ALL_RED and sig_f[j, 0] >= sf[SF_ALL_RED] - TIME_EPS:
            sig_i[j, G_STATE] = GS_GREEN
            sig_i[j, G_PHASE] = sig_i[j, G_NEXT]
            sig_f[j, 0] = 0.0
        st = sig_i[j, G_STATE]
        cur, nxt = sig_i[j, G_PHASE], sig_i[j, G_NEXT]
        walk = st == GS_GREEN and sig_f[j, 0] < sf[SF_PED_BLOCK]
        for g in range(g_mov_start[j], g_mov_start[j + 1]):
            m = g - g_mov_start[j]
            a_cur = phase_mov[j, cur, m]
            # (through a change of phase a permitted movement still gives way to the current phase's
            # movements, whose last vehicles may be crossing; the next phase's have red until it starts)
            mov_yield[g] = phase_permitted[j, cur, m]
            if st == GS_GREEN:
                mov_state[g] = SIG_GREEN if a_cur else SIG_RED
                b = g_ped_guard[g]
                if walk and a_cur and g_phase_walk[j, cur]:
                    if sf[SF_PED_EXCLUSIVE] > 0.5:
                        mov_state[g] = SIG_RED  # an exclusive walk interval: every movement waits
                    elif b >= 0 and not phase_mov[j, cur, b]:
                        # pedestrians walk across the arm this turn enters while that arm's
                        # traffic has red (in a phase with crossings); the turning traffic waits
                        mov_state[g] = SIG_RED
            else:
                # green through the change; but a protected turn about to go permitted clears like a movement
                # ending (yellow, then red), lest the next phase's movements start against its last vehicles
                both = a_cur and phase_mov[j, nxt, m] and (phase_permitted[j, cur, m] or not phase_permitted[j, nxt, m])
                if both:
                    mov_state[g] = SIG_GREEN
                elif a_cur and st == GS_YELLOW:
                    mov_state[g] = SIG_YELLOW
                else:
                    mov_state[g] = SIG_RED
            # (through a change, a movement green in the next phase is about to go: its drivers waiting at the
            # line count as priority traffic to a movement green across the change that gives way to it)
            mov_held[g] = mov_state[g] == SIG_RED and (st == GS_GREEN or not phase_mov[j, nxt, m])


@compiled(inline="always")
def _ev_claim(
    n_junc,
    claim,
    vf,
    vi,
    si,
    g_length,
    g_kind,
    g_junction,
    g_conn,
    g_perm,
    g_movement,
    mov_state,
):
    """Let the ambulance, close to a stop line it may not pass or on an ambulance-only path (one that
    crosses its own approach's flows, e.g. left from the right lane), claim its path through that
    junction; return its slot and lane (-1 when it is not in the network)."""
    ev = si[SI_EV_SLOT]
    for j in range(n_junc):
        claim[j] = -1
    ev_lane = -1
    if ev >= 0:
        ev_lane = vi[I_LANE, ev]
        if g_kind[ev_lane] == KIND_APPROACH:
            c = g_conn[ev_lane, vi[I_TURN, ev]]
            usual = mov_state[g_movement[c]] == SIG_GREEN and g_perm[c] == PERM_NORMAL
            if not usual and g_length[ev_lane] - vf[F_POS, ev] < CLAIM_DISTANCE:
                claim[g_junction[ev_lane]] = c
    return ev, ev_lane


@compiled(inline="always")
def _pull_aside(n, dt, ev, any_aside, vf, vi, order, sf, p, g_length, g_kind, g_approach, g_source, em_lane):
    """The emergency lane as a corridor: a car in an open emergency lane with the ambulance coming up
    behind it on its approach (within the yield distance) pulls aside, if it can still stop before its
    line and its rear is out of the junction box: it brakes to a stand at the lane's edge and lets the
    ambulance pass in the lane. It stays aside while the ambulance is passing it or could not stop
    behind it any more, even if the lane closes meanwhile. Returns whether any car is aside now
    (``any_aside``: whether any may have been before)."""
    if ev < 0 and not any_aside:
        return False  # no ambulance, nobody aside: nothing to do (the pass over every vehicle is skipped)
    now_aside = False
    for k in range(n):
        s = order[k]
        was = vi[I_ASIDE, s] == 1
        vi[I_ASIDE, s] = 0
        if ev < 0 or vi[I_CLASS, s] != CLASS_CAR:
            continue
        ln = vi[I_LANE, s]
        el = vi[I_LANE, ev]
        if g_kind[ln] != KIND_APPROACH:
            continue
        # the ambulance's front along this lane: in it, on a path from it, or beside it on the approach
        along = True
        if el == ln:
            ev_front = vf[F_POS, ev]
        elif g_kind[el] == KIND_CONNECTOR and g_source[el] == ln:
            ev_front = g_length[ln] + vf[F_POS, ev]
        elif g_kind[el] == KIND_APPROACH and g_approach[el] == g_approach[ln]:
            ev_front, along = vf[F_POS, ev], False
        else:
            continue
        x = vf[F_POS, s]
        if ev_front - vf[F_LEN, ev] >= x + p[P_S0]:
            continue  # the ambulance is past it
        gap = x - vf[F_LEN, s] - ev_front  # from the ambulance's front to its rear (< 0: side by side)
        if was and along and gap < _stop_distance(vf[F_SPEED, ev], dt, p) + p[P_S0]:
            vi[I_ASIDE, s] = 1  # being passed, or too close to stop behind it: it stays aside
            now_aside = True
        elif (
            em_lane[ln]
            and x - ev_front < sf[SF_YIELD_DIST]
            and (was or (x >= vf[F_LEN, s] and _stop_distance(vf[F_SPEED, s], dt, p) < g_length[ln] - x))
        ):
            vi[I_ASIDE, s] = 1
            now_aside = True
    return now_aside


@compiled(inline="always")
def _lane_changes(
    t,
    dt,
    n,
    ev,
    ev_lane,
    arrays,
):
    """Change lanes (mandatory, yielding to the ambulance, MOBIL; at most one entrant per lane);
    return the number of vehicles."""
    (
        vf,
        vi,
        order,
        free_slots,
        sf,
        p,
        g_length,
        g_speed,
        g_speed_ev,
        g_kind,
        g_left,
        g_right,
        g_approach,
        g_next,
        g_conn,
        g_conn_wide,
        g_next_serves,
        g_looks_ahead,
        g_perm,
        g_movement,
        conf_ptr,
        conf_idx,
        mov_state,
        em_lane,
        em_approach_open,
        lane_start,
        lane_n,
        rank,
        occ,
        pend,
        last_entrant,
        lc_into,
        vr,
        g_give_way,
        mov_yield,
        g_source,
        yielded_ptr,
        yielded_idx,
    ) = arrays
    lc_into[:] = LC_NONE
    any_change = False
    tick = int(t / dt + 0.5)
    for k in range(n):
        s = order[k]
        ln = vi[I_LANE, s]
        if g_kind[ln] != KIND_APPROACH:
            continue
        lft, rgt = g_left[ln], g_right[ln]
        if lft < 0 and rgt < 0:
            continue
        cls = vi[I_CLASS, s]
        if cls == CLASS_PARKED or vi[I_ASIDE, s] == 1:
            continue  # (a car pulled aside waits at its lane's edge for the ambulance to pass)
        # drivers reconsider their lane every LC_STRIDE substeps (staggered by slot);
        # the ambulance every substep
        if cls == CLASS_CAR and (tick + s) % LC_STRIDE != 0:
            continue
        vf[F_LC_TIMER, s] += dt * (LC_STRIDE if cls == CLASS_CAR else 1)
        turn = vi[I_TURN, s]
        nxt_turn = -1  # its turn at the junction after, where a lane there limits the turns (read only then)
        if g_looks_ahead[ln] and vi[I_RIDX, s] + 1 < vr.shape[0]:
            nxt_turn = vr[vi[I_RIDX, s] + 1, s]
        x = vf[F_POS, s]
        v = vf[F_SPEED, s]
        if vi[I_LASTCONN, s] >= 0 and x < vf[F_LEN, s]:
            continue  # its rear is still in the junction box: no lane change before it is out
        # what this vehicle wants
        target_dir = 0  # -1 towards median (left), +1 towards curb (right)
        mandatory = False
        nxt_k = rank[s] + 1
        parked_ahead = (
            nxt_k < n
            and vi[I_LANE, order[nxt_k]] == ln
            and vi[I_CLASS, order[nxt_k]] == CLASS_PARKED
            and vf[F_POS, order[nxt_k]] - x < PARKED_LOOKAHEAD
        )
        # a car already in a lane when it became an emergency lane keeps it, on its usual path (it
        # pulls aside when the ambulance comes, see _pull_aside); nobody enters it
        keeps_em_lane = cls == CLASS_CAR and em_lane[ln] and g_perm[g_conn[ln, turn]] == PERM_NORMAL
        if cls == CLASS_EV:
            # the ambulance takes the lane with the longest free run ahead (it may take any path from
            # any lane, yielding where it is not the usual one), never kept behind a standing vehicle
            # while another lane is free
            # near the line, a lane whose path into the box is blocked now counts as blocked
            near = g_length[ln] - x < EV_PATH_LOOK_M
            em_open = em_approach_open[g_approach[ln]]
            best = -BIG
            for dirn in (0, -1, 1):  # its own lane first: another must beat it by EV_LANE_HYST_M
                q = ln if dirn == 0 else (lft if dirn < 0 else rgt)
                steps = 0
                while q >= 0:
                    pref = em_lane[q] if em_open else g_perm[g_conn[q, turn]] == PERM_NORMAL
                    sc = _ev_lane_score(
                        q,
                        x,
                        pref,
                        order,
                        lane_start,
                        lane_n,
                        vf,
                        vi,
                        rank,
                        g_length,
                        g_speed_ev,
                        g_conn,
                        g_movement,
                        mov_state,
                    )
                    sc -= steps * EV_LANE_STEP_M
                    if dirn == 0:
                        sc = EV_LANE_HYST_M + sc
                    c = g_conn[q, turn]
                    if near and _ev_path_blocked(c, g_next[c], occ, conf_ptr, conf_idx, order, lane_start, lane_n, vf):
                        sc -= EV_BLOCKED_PATH_M
                    if dirn == 0:
                        best = sc
                        break
                    if sc > best:
                        best, target_dir, mandatory = sc, dirn, True
                    q = g_left[q] if dirn < 0 else g_right[q]
                    steps += 1
            if not mandatory:
                continue
        elif parked_ahead:
            target_dir, mandatory = (-1 if lft >= 0 else 1), True
        elif not keeps_em_lane and not _lane_serves(
            ln, turn, nxt_turn, cls, g_conn, g_perm, em_lane, g_approach, em_approach_open, g_next_serves
        ):
            if cls == CLASS_CAR and v < STUCK_SPEED and g_length[ln] - x < MISSED_TURN_M:
                # stuck at the line in a lane that does not serve its turn (no gap
                # came): the driver takes a turn this lane serves and drives on, once
                # no one giving way is in a path that turn crosses or on its way there past
                # its stopping point (who gave way to the old turn must not find a new priority
                # vehicle in front: _cuts_in)
                for alt in (1, 0, 2):
                    if _turn_allowed(ln, alt, cls, g_conn, g_perm, em_lane, g_approach, em_approach_open):
                        c_alt = g_conn[ln, alt]
                        if _cuts_in(
                            c_alt, dt, p, vf, vi, order, lane_start, lane_n, occ, yielded_ptr, yielded_idx,
                            g_give_way, mov_yield, g_movement, g_source, g_conn, g_conn_wide, g_length,
                        ):  # fmt: skip
                            break
                        vi[I_TURN, s] = alt
                        vr[vi[I_RIDX, s], s] = alt
                        vi[I_WIDE, s] = -1  # a new turn is a new path: choose it afresh
                        break
                continue
            # move towards the nearest lane that serves the turn
            dl, dr = 99, 99
            q, d = lft, 1
            while q >= 0:
                if _lane_serves(
                    q, turn, nxt_turn, cls, g_conn, g_perm, em_lane, g_approach, em_approach_open, g_next_serves
                ):
                    dl = d
                    break
                q, d = g_left[q], d + 1
            q, d = rgt, 1
            while q >= 0:
                if _lane_serves(
                    q, turn, nxt_turn, cls, g_conn, g_perm, em_lane, g_approach, em_approach_open, g_next_serves
                ):
                    dr = d
                    break
                q, d = g_right[q], d + 1
            if dl < 99 or dr < 99:
                target_dir, mandatory = (-1 if dl <= dr else 1), True
        elif cls == CLASS_CAR:
            if ev >= 0 and ev_lane == ln and vf[F_POS, ev] < x and x - vf[F_POS, ev] < sf[SF_YIELD_DIST]:
                # yield to the ambulance behind: prefer a side that still serves the turn
                ok_l = lft >= 0 and not em_lane[lft]
                ok_r = rgt >= 0 and not em_lane[rgt]
                if ok_r and _lane_serves(
                    rgt, turn, nxt_turn, cls, g_conn, g_perm, em_lane, g_approach, em_approach_open, g_next_serves
                ):
                    target_dir = 1
                elif ok_l and _lane_serves(
                    lft, turn, nxt_turn, cls, g_conn, g_perm, em_lane, g_approach, em_approach_open, g_next_serves
                ):
                    target_dir = -1
                elif ok_r:
                    target_dir = 1
                elif ok_l:
                    target_dir = -1
                mandatory = target_dir != 0
        if _past_stop_point(v, g_length[ln] - x, dt, p):
            continue  # too late to stop in another lane should its path be held: keep the lane
        n_cand = 1 if mandatory else 2
        if not mandatory:
            if vf[F_LC_TIMER, s] < p[P_LC_DELAY] or (v < STUCK_SPEED and cls != CLASS_EV):
                continue
            vf[F_LC_TIMER, s] = 0.0
            # MOBIL cannot pay off for a driver already accelerating almost as on a
            # free road: no leader elsewhere can give more (politeness terms aside)
            if vf[F_ACC, s] > idm(v, _v0(s, ln, vi, vf, g_speed, g_speed_ev), BIG, 0.0, False, p) - p[P_LC_GAIN]:
                continue
        best_gain = -BIG
        best_lane = -1
        best_x = x
        for ci in range(n_cand):
            dirn = target_dir if mandatory else (2 * ci - 1)
            tl = lft if dirn < 0 else rgt
            if tl < 0 or lc_into[tl] == LC_CLOSED:
                continue
            xt = x  # its position in lane tl
            if g_length[tl] != g_length[ln]:
                # side by side but of other lengths (a ring's arcs): as far along in share of the way
                xt = x * g_length[tl] / g_length[ln]
                if _past_stop_point(v, g_length[tl] - xt, dt, p):
                    continue
            if not mandatory and not _lane_serves(
                tl, turn, nxt_turn, cls, g_conn, g_perm, em_lane, g_approach, em_approach_open, g_next_serves
            ):
                continue  # discretionary changes only between lanes serving the turn
            if cls == CLASS_CAR:
                if em_lane[tl]:
                    continue
                # never cut in ahead of the ambulance
                if ev >= 0 and ev_lane == tl and vf[F_POS, ev] < xt and xt - vf[F_POS, ev] < sf[SF_YIELD_DIST]:
                    continue
            if pend[tl] > 0 and xt < LC_ENTRY_GUARD:
                continue  # a vehicle in the junction box is about to enter that lane behind us
            ct = _conn_for(tl, turn, cls, g_conn, g_conn_wide, g_next, em_lane, -1)
            reach = max(v, g_speed[tl]) * max(sf[SF_CRITICAL_GAP], sf[SF_PERMITTED_GAP])
            if ct >= 0 and g_length[tl] - xt < reach:
                cut = _cuts_in(
                    ct, dt, p, vf, vi, order, lane_start, lane_n, occ, yielded_ptr, yielded_idx, g_give_way,
                    mov_yield, g_movement, g_source, g_conn, g_conn_wide, g_length,
                )  # fmt: skip
                if cut:
                    continue  # it would become priority traffic to a driver giving way who can no longer stop
            if cls == CLASS_EV:
                lead, foll = _ev_neighbours_at(tl, xt, order, lane_start, lane_n, vf, vi, rank)
            else:
                lead, foll = _neighbours_at(tl, xt, order, lane_start, lane_n, vf)
                if _near_pass(tl, lead, foll, order, lane_start, lane_n, vi, rank):
                    continue
            e = lc_into[tl]
            if e >= 0:
                # a vehicle changed into this lane this substep: in the same gap it is now a neighbour
                ex = vf[F_POS, e]
                if (foll < 0 or vf[F_POS, foll] < ex) and (lead < 0 or ex < vf[F_POS, lead]):
                    if ex >= xt:
                        lead = e
                    else:
                        foll = e
            length = vf[F_LEN, s]
            v0t = _v0(s, tl, vi, vf, g_speed, g_speed_ev)
            if lead >= 0:
                lead_x, lead_len, lead_v = vf[F_POS, lead], vf[F_LEN, lead], vf[F_SPEED, lead]
            else:
                # nobody ahead in the lane: look along the path it would take from
                # there (its connector, then the lane after it) and at the vehicle
                # that last left the lane, which may be only metres past the line
                lead_x, lead_len, lead_v = BIG, 0.0, 0.0
                le = last_entrant[tl]
                if le >= 0 and vi[I_ALIVE, le] == 1 and g_kind[vi[I_LANE, le]] == KIND_CONNECTOR:
                    lead_x, lead_len, lead_v = g_length[tl] + vf[F_POS, le], vf[F_LEN, le], vf[F_SPEED, le]
                ct = _conn_for(tl, turn, cls, g_conn, g_conn_wide, g_next, em_lane, -1)
                if lane_n[ct] > 0:
                    o = order[lane_start[ct]]
                    if g_length[tl] + vf[F_POS, o] < lead_x:
                        lead_x, lead_len, lead_v = g_length[tl] + vf[F_POS, o], vf[F_LEN, o], vf[F_SPEED, o]
                elif lane_n[g_next[ct]] > 0:
                    o = order[lane_start[g_next[ct]]]
                    xo = g_length[tl] + g_length[ct] + vf[F_POS, o]
                    if xo < lead_x:
                        lead_x, lead_len, lead_v = xo, vf[F_LEN, o], vf[F_SPEED, o]
            if lead_x - lead_len - xt < MIN_LC_GAP:
                continue
            if foll >= 0 and xt - length - vf[F_POS, foll] < MIN_LC_GAP:
                continue
            if lead_x < BIG:
                a_new = idm(v, v0t, _eff_gap(lead_x, lead_len, xt, p), lead_v, True, p)
            else:
                a_new = idm(v, v0t, BIG, 0.0, False, p)
            # MOBIL's own advantage against the acceleration it has now; the polite
            # terms can add at most politeness * a, so below that nothing can pay off
            a_old = vf[F_ACC, s]
            if not mandatory and a_new - a_old + p[P_POLITE] * p[P_A] <= p[P_LC_GAIN]:
                continue
            a_foll_new = 0.0
            a_foll_old = 0.0
            if foll >= 0:
                v0f = _v0(foll, tl, vi, vf, g_speed, g_speed_ev)
                gap = _eff_gap(xt, length, vf[F_POS, foll], p)
                a_foll_new = idm(vf[F_SPEED, foll], v0f, gap, v, True, p)
                a_foll_old = _acc_behind(foll, lead, vf, p, v0f)
            limit = MANDATORY_BRAKE if mandatory else p[P_LC_BRAKE]
            if a_foll_new < -limit or a_new < -limit:
                continue
            if mandatory:
                best_lane, best_x = tl, xt
                break
            # MOBIL incentive
            own_lead = order[rank[s] + 1] if rank[s] + 1 < n and vi[I_LANE, order[rank[s] + 1]] == ln else -1
            own_foll = order[rank[s] - 1] if rank[s] >= 1 and vi[I_LANE, order[rank[s] - 1]] == ln else -1
            gain = a_new - a_old + p[P_POLITE] * (a_foll_new - a_foll_old)
            if own_foll >= 0:
                v0o = _v0(own_foll, ln, vi, vf, g_speed, g_speed_ev)
                a_of_old = _acc_behind(own_foll, s, vf, p, v0o)
                a_of_new = _acc_behind(own_foll, own_lead, vf, p, v0o)
                gain += p[P_POLITE] * (a_of_new - a_of_old)
            if gain > p[P_LC_GAIN] and gain > best_gain:
                best_gain, best_lane, best_x = gain, tl, xt
        if best_lane >= 0:
            vi[I_LANE, s] = best_lane
            vf[F_POS, s] = best_x
            vi[I_WIDE, s] = -1  # the path from the new lane is chosen afresh (locked again near the line)
            # at most two entrants per lane and substep: the second is checked against the first
            lc_into[best_lane] = s if lc_into[best_lane] == LC_NONE else LC_CLOSED
            lc_into[ln] = LC_CLOSED  # the freed lane takes no entrant this substep either
            vi[I_COMMIT, s] = COMMIT_NONE
            vi[I_RESERVED, s] = -1
            any_change = True
    if any_change:
        n = _sort(order, n, vi, vf, free_slots)
        _segments(order, n, vi, lane_start, lane_n, rank)
    return n


@compiled(inline="always")
def _accelerations(
    dt,
    n,
    n_junc,
    ev,
    t,
    any_permitted,
    arrays,
):
    """Every vehicle's acceleration, and whether the front vehicle of each approach lane may cross."""
    (
        claim,
        vf,
        vi,
        order,
        sf,
        p,
        g_length,
        g_speed,
        g_speed_ev,
        g_kind,
        g_approach,
        g_junction,
        g_next,
        g_conn,
        g_conn_wide,
        g_perm,
        g_movement,
        g_source,
        g_conflict,
        g_shared,
        g_give_way,
        g_look_back,
        g_merge_ahead,
        g_junction_give_way,
        g_room_by_length,
        yield_ptr,
        yield_idx,
        yield_at_m,
        merge_ptr,
        merge_idx,
        feed_ptr,
        feed_idx,
        conf_ptr,
        conf_idx,
        sig_f,
        mov_state,
        mov_yield,
        em_lane,
        em_approach_open,
        lane_start,
        lane_n,
        occ,
        pend,
        last_entrant,
        vr,
        jf,
        g_lane_entry,
        arr_t,
        arr_route,
        arr_v0f,
        arr_n,
        arr_ptr,
        mov_held,
    ) = arrays
    ev_lane = vi[I_LANE, ev] if ev >= 0 else -1
    for j in range(n_junc):
        jf[j, JF_SPILL_NOW] = 0.0
    for k in range(n):
        s = order[k]
        ln = vi[I_LANE, s]
        cls = vi[I_CLASS, s]
        # may it cross its stop line in this substep? only the lane's front vehicle, and
        # only if it was let go below (I_HOLD 0; 2: held for the ambulance's claim); the integration enforces this
        vi[I_HOLD, s] = 1
        if cls == CLASS_PARKED:
            vf[F_ACC, s] = 0.0
            continue
        x = vf[F_POS, s]
        v = vf[F_SPEED, s]
        v0 = _v0(s, ln, vi, vf, g_speed, g_speed_ev)
        if (vi[I_COMMIT, s] == COMMIT_RED_CRAWL or vi[I_COMMIT, s] == COMMIT_MAKE_WAY) and g_kind[ln] == KIND_CONNECTOR:
            v0 = min(v0, sf[SF_CRAWL])  # against the signal: through the box at crawl speed
        # speed to reach by the stop line: a slower turn ahead (anticipated by the
        # urban preset), or the crawl speed of a yielding vehicle (set below)
        v_line = BIG
        # (far from the line no braking curve can bind yet: v^2 / b bounds its reach)
        if (
            g_kind[ln] == KIND_APPROACH
            and p[P_ANTICIPATE] > 0.5
            and g_length[ln] - x < v * v / p[P_B] + ANTICIPATE_MARGIN_M
        ):
            v_line = _v0(
                s,
                _conn_for(ln, vi[I_TURN, s], cls, g_conn, g_conn_wide, g_next, em_lane, vi[I_WIDE, s]),
                vi,
                vf,
                g_speed,
                g_speed_ev,
            )
        if any_permitted and g_kind[ln] == KIND_APPROACH:
            cp = _conn_for(ln, vi[I_TURN, s], cls, g_conn, g_conn_wide, g_next, em_lane, vi[I_WIDE, s])
            if mov_yield[g_movement[cp]] and mov_state[g_movement[cp]] != SIG_RED:
                v_line = min(v_line, PERMITTED_APPROACH_MPS)  # it may have to give way at its line
        gap = BIG
        v_lead = 0.0
        has_lead = False
        stop = True  # only the front vehicle of an approach lane may be let go at its line (below)
        lk = _leader_index(k, n, order, vi)
        if lk >= 0:
            o = order[lk]
            gap = _eff_gap(vf[F_POS, o], vf[F_LEN, o], x, p)
            v_lead, has_lead = vf[F_SPEED, o], True
            if _in_pass(o, vi) and not _in_pass(s, vi):
                gap, v_lead = _group_gap(lk, n, order, vi, vf, x, p)
            vi[I_RESERVED, s] = -1  # not at the line (any more): nothing to reserve
        else:
            dist = g_length[ln] - x  # distance from front bumper to lane end
            stop = False
            nl = -1
            if vi[I_ASIDE, s] == 1:
                # pulled aside: it stays behind its line whatever its signal
                stop = True
                vi[I_COMMIT, s] = COMMIT_NONE
                vi[I_RESERVED, s] = -1
                gap = _line_gap(dist, p)
                v_lead, has_lead = 0.0, True
            elif g_kind[ln] == KIND_APPROACH:
                turn = vi[I_TURN, s]
                c = _conn_for(ln, turn, cls, g_conn, g_conn_wide, g_next, em_lane, vi[I_WIDE, s])
                if vi[I_WIDE, s] < 0 and dist < WIDE_LOCK_M:
                    # the path is chosen for good before the last metres: emergency
                    # lanes switching on and off must not swing it at the line
                    vi[I_WIDE, s] = 1 if c == g_conn_wide[ln, turn] else 0
                nl = c
                j = g_junction[ln]
                if vi[I_RESERVED, s] != c:
                    vi[I_RESERVED, s] = -1  # its path changed: a reservation holds for one path
                # committed: past its last point to stop with its path reserved; only the
                # signal rules (yellow) can still hold it, and it can still stop for those
                committed = vi[I_RESERVED, s] >= 0
                allowed = _may_proceed(c, cls, dist, g_perm, g_approach, em_approach_open)
                ms = mov_state[g_movement[c]]
                # making way: a car held at the line with the ambulance behind it in its lane
                # crosses against the signal, yielding as the ambulance does (a commitment
                # to it, once made, holds)
                make_way = (
                    cls == CLASS_CAR
                    and allowed
                    and ms != SIG_GREEN
                    and (
                        (committed and vi[I_COMMIT, s] == COMMIT_MAKE_WAY)
                        or (ev_lane == ln and vf[F_POS, ev] < x and x - vf[F_POS, ev] < sf[SF_YIELD_DIST])
                    )
                )
                if make_way and not committed:
                    # the quickest way out of the ambulance's path: a movement from this lane
                    # that has green now, if there is one (through first), else its own turn
                    for t2 in (1, 2, 0):
                        w2 = vi[I_WIDE, s] if t2 == turn else -1  # another turn's path is chosen afresh
                        c2 = _conn_for(ln, t2, cls, g_conn, g_conn_wide, g_next, em_lane, w2)
                        if c2 >= 0 and g_perm[c2] == PERM_NORMAL and mov_state[g_movement[c2]] == SIG_GREEN:
                            if t2 != turn and g_conn_wide[ln, t2] >= 0:
                                vi[I_WIDE, s] = 1 if c2 == g_conn_wide[ln, t2] else 0
                            turn, c, nl = t2, c2, c2
                            vi[I_TURN, s] = t2
                            if vi[I_RIDX, s] < vr.shape[0]:
                                vr[vi[I_RIDX, s], s] = t2
                            vi[I_RESERVED, s] = -1
                            ms = SIG_GREEN
                            allowed = _may_proceed(c, cls, dist, g_perm, g_approach, em_approach_open)
                            make_way = False
                            break
                # off the standard paths (a shared turn, the ambulance against the signal
                # or on an ambulance-only path) a vehicle yields: it comes to the line
                # slowly and enters only when no crossing path is occupied and nobody
                # who cannot stop is about to enter one
                yielding = (
                    g_perm[c] != PERM_NORMAL
                    or c == g_conn_wide[ln, turn]
                    or (cls == CLASS_EV and ms != SIG_GREEN)
                    or make_way
                )
                crawl = yielding and (cls == CLASS_CAR or ms != SIG_GREEN)
                if crawl:
                    v_line = min(v_line, sf[SF_CRAWL])
                can_stop = _stop_distance(v, dt, p) < dist
                if cls == CLASS_CAR:
                    if not allowed:
                        stop = True
                    elif make_way:
                        pass
                    else:
                        stop = _signal_stop(
                            s, ms, dist, v, vf[F_ACC, s], v_line, sf[SF_YELLOW] - sig_f[j, 0], dt, vi, p
                        )
                    if not stop and claim[j] >= 0 and g_conflict[c, claim[j]] and can_stop:
                        stop = True  # hold for the ambulance waiting at a red
                        vi[I_HOLD, s] = 2  # (held for the ambulance: no priority to it, _gap_accepted)
                if not stop and yielding and not committed:
                    stop = not _yield_clear(
                        c,
                        j,
                        order,
                        vi,
                        vf,
                        lane_start,
                        lane_n,
                        g_conflict,
                        g_conn,
                        g_conn_wide,
                        g_movement,
                        g_junction,
                        g_kind,
                        occ,
                        mov_state,
                        p,
                        ln,
                        g_length,
                    )
                permitted = mov_yield[g_movement[c]] and ms != SIG_RED
                if not stop and (g_give_way[c] or permitted) and not (committed and not can_stop):
                    # a give-way junction (a roundabout's entry), or a permitted turn at a signal: only into a
                    # gap in the priority stream (looked at again by a committed driver held up so that it
                    # could stop after all)
                    # the lag it will have at its line: its own soonest arrival there added; at a give-way line
                    # (SF_GIVE_WAY_HEAD_START) less the start-up from where a driver stands to give way
                    # (LINE_MARGIN before it), so that one standing there needs the critical headway exactly,
                    # as HCM measures it, and keeps the gap it took while it starts
                    head_start_s = 0.0
                    if not permitted and sf[SF_GIVE_WAY_HEAD_START] > 0.5:
                        head_start_s = earliest_arrival_s(LINE_MARGIN, 0.0, p[P_A], g_speed[c])
                    rules = RULE_BY_SEGMENTS if sf[SF_LAG_BY_SEGMENTS] > 0.5 else 0
                    if g_room_by_length[j]:  # (an imported network: SUMO's rules)
                        rules |= RULE_BEHIND_WAITING
                    if cls == CLASS_EV:
                        rules |= RULE_EV
                    need = sf[SF_PERMITTED_GAP if permitted else SF_CRITICAL_GAP]
                    need += earliest_arrival_s(dist, v, p[P_A], max(g_speed[c], v)) - head_start_s
                    stop = not _gap_accepted(
                        c,
                        need,
                        order,
                        vi,
                        vf,
                        vr,
                        lane_start,
                        lane_n,
                        g_length,
                        g_speed,
                        g_conn,
                        g_source,
                        g_give_way,
                        g_look_back,
                        yield_ptr,
                        yield_idx,
                        yield_at_m,
                        feed_ptr,
                        feed_idx,
                        mov_held,
                        g_movement,
                        t,
                        g_lane_entry,
                        arr_t,
                        arr_route,
                        arr_v0f,
                        arr_n,
                        arr_ptr,
                        p,
                        rules,
                    )
                if cls == CLASS_EV:
                    vi[I_COMMIT, s] = COMMIT_RED_CRAWL if (crawl and not stop) else COMMIT_NONE
                elif make_way:
                    vi[I_COMMIT, s] = COMMIT_MAKE_WAY if not stop else COMMIT_NONE
                elif vi[I_COMMIT, s] == COMMIT_MAKE_WAY:
                    vi[I_COMMIT, s] = COMMIT_NONE
                if not stop and not committed:
                    # box conflicts: wait while a crossing path is occupied (or reserved); at a give-way junction
                    # a path merging into the same lane is no box conflict: the gap taken decides who goes first,
                    # car following keeps the order (below)
                    for ci in range(conf_ptr[c], conf_ptr[c + 1]):
                        q = conf_idx[ci]
                        if occ[q] > 0 and not _merges(c, q, merge_ptr, merge_idx):
                            stop = True
                            break
                if not stop and not committed:
                    # do not block the box: the exit lane must have room
                    el = g_next[c]
                    room = g_length[el]
                    standing = False
                    if lane_n[el] > 0:
                        tail = order[lane_start[el]]
                        # a moving tail makes room as fast as we follow it; only a
                        # standing one can leave us stuck in the box
                        if vf[F_SPEED, tail] < JAM_SPEED:
                            room = vf[F_POS, tail] - vf[F_LEN, tail]
                            standing = True
                    if g_room_by_length[j]:
                        # SUMO's rule (an imported network): the room the vehicles on it leave, moving or not
                        used = 0.0
                        for kk in range(lane_start[el], lane_start[el] + lane_n[el]):
                            used += vf[F_LEN, order[kk]] + p[P_S0]
                        room = min(room, g_length[el] - used)
                    if standing or not g_junction_give_way[j]:
                        # (a roundabout's ring is short and moves: who is in the box follows a moving tail)
                        room -= pend[el] * (vf[F_LEN, s] + p[P_S0])
                    if room < vf[F_LEN, s] + p[P_S0] and not (lane_n[el] == 0 and room >= 0):
                        stop = True
                        if mov_state[g_movement[c]] == SIG_GREEN:
                            jf[j, JF_SPILL_NOW] = 1.0  # green, but the queue downstream reaches back
                if not stop and not committed and _past_stop_point(v, dist, dt, p):
                    # the last substep in which it could still stop comfortably, and the way
                    # is clear: it commits and reserves its path (seen by every vehicle decided
                    # after it now, by all from the next substep on), so a crossing path is
                    # only ever taken by a vehicle that can still stop for it
                    vi[I_RESERVED, s] = c
                    occ[c] += 1
                if not stop and dist < v * dt + LINE_EPS_M:
                    pend[g_next[c]] += 1
                if stop:
                    gap = _line_gap(dist, p)
                    v_lead, has_lead = 0.0, True
                    vi[I_RESERVED, s] = -1  # held at the line after all: it blocks no one's path
                else:
                    vi[I_HOLD, s] = 0
                    # follow the last vehicle entered from this lane (paths share their start)
                    le = last_entrant[ln]
                    if le >= 0 and vi[I_ALIVE, le] == 1 and g_kind[vi[I_LANE, le]] == KIND_CONNECTOR:
                        gap = _eff_gap(dist + vf[F_POS, le], vf[F_LEN, le], 0.0, p)
                        v_lead, has_lead = vf[F_SPEED, le], True
            else:
                nl = g_next[ln]
            if not stop and nl >= 0 and not has_lead:
                # the last vehicle on the next lanes ahead
                acc_dist = dist
                q = nl
                while q >= 0 and acc_dist < LOOKAHEAD:
                    if lane_n[q] > 0:
                        o = order[lane_start[q]]
                        gap = _eff_gap(acc_dist + vf[F_POS, o], vf[F_LEN, o], 0.0, p)
                        v_lead, has_lead = vf[F_SPEED, o], True
                        break
                    acc_dist += g_length[q]
                    q = g_next[q] if g_kind[q] != KIND_APPROACH else -1
        # paths leaving one lane share their first metres: keep behind a vehicle on a sibling path
        # there too (as a second leader: the nearer one need not be the one that binds, e.g. a car
        # moving off ahead of a vehicle held at its line)
        gs = BIG
        vs = 0.0
        if g_kind[ln] == KIND_CONNECTOR and x < g_shared[ln]:
            gs, vs = _sibling_gap(ln, g_source[ln], x, order, lane_start, lane_n, vf, g_conn, g_conn_wide, g_shared, p)
        elif g_kind[ln] == KIND_APPROACH and lk < 0:
            # (held or not: the rear of a vehicle stuck across the line is in the way either way)
            gs, vs = _sibling_gap(
                -1, ln, x - g_length[ln], order, lane_start, lane_n, vf, g_conn, g_conn_wide, g_shared, p
            )
            if nl >= 0 and g_merge_ahead[nl]:
                # its path merges at a priority junction: a vehicle already on a merging path nearer the merge
                # (one that took its gap earlier and now waits inside for room ahead) is ahead of it too
                gm, vm = _merge_gap(
                    nl, x - g_length[ln], order, lane_start, lane_n, vf, g_length, merge_ptr, merge_idx, p
                )
                if gm < gs:
                    gs, vs = gm, vm
        if g_kind[ln] == KIND_CONNECTOR and merge_ptr[ln + 1] > merge_ptr[ln]:
            # merging (one path giving way to the other): keep behind whoever is nearer the merge on the other path
            gm, vm = _merge_gap(ln, x, order, lane_start, lane_n, vf, g_length, merge_ptr, merge_idx, p)
            if gm < gs:
                gs, vs = gm, vm
        acc = idm(v, v0, gap, v_lead, has_lead, p)
        if gs < BIG:
            acc = min(acc, idm(v, v0, gs, vs, True, p))
            has_lead = True
        if vi[I_COMMIT, s] == COMMIT_YELLOW and g_kind[ln] == KIND_APPROACH and not has_lead and acc < 0.0:
            acc = 0.0  # committed on yellow: it keeps its speed to the line (it planned to clear in time)
        if cls == CLASS_CAR and g_kind[ln] == KIND_APPROACH and (k + 1 < n and vi[I_LANE, order[k + 1]] == ln):
            # a follower sees the signal too: it does not trail a vehicle that may still cross
            # into a red it could have stopped for (it decides on yellow as the front vehicle does)
            dl = g_length[ln] - x
            if dl < v * v / p[P_B] + SIGNAL_LOOK_M:
                cf = _conn_for(ln, vi[I_TURN, s], cls, g_conn, g_conn_wide, g_next, em_lane, vi[I_WIDE, s])
                jf_ = g_junction[ln]
                t_left = sf[SF_YELLOW] - sig_f[jf_, 0]
                if _signal_stop(s, mov_state[g_movement[cf]], dl, v, vf[F_ACC, s], v_line, t_left, dt, vi, p):
                    acc = min(acc, idm(v, v0, _line_gap(dl, p), 0.0, True, p))
        if v > v_line:
            # brake along the constant deceleration that reaches v_line at the line,
            # once that needs more than half the comfortable deceleration
            d = max(g_length[ln] - x, BRAKE_CURVE_MIN_M)
            a_need = (v_line * v_line - v * v) / (2.0 * d)
            if a_need < -BRAKE_CURVE_SHARE * p[P_B]:
                acc = min(acc, a_need)
        if vi[I_ASIDE, s] == 1:
            acc = min(acc, -min(p[P_B], v / dt))  # to a stand at the lane's edge, comfortably
        if acc > p[P_ACC_MAX]:
            acc = p[P_ACC_MAX]
        elif acc < -p[P_ACC_MAX]:
            acc = -p[P_ACC_MAX]
        vf[F_ACC, s] = acc
    for j in range(n_junc):
        if jf[j, JF_SPILL_NOW] > 0.0:
            jf[j, JF_SPILL_S] += dt
            if jf[j, JF_SPILL_PREV] == 0.0:
                jf[j, JF_SPILL_EVENTS] += 1.0
        jf[j, JF_SPILL_PREV] = jf[j, JF_SPILL_NOW]


@compiled(inline="always")
def _integrate(
    t,
    dt,
    n,
    rec_on,
    emis_on,
    arrays,
):
    """Move every vehicle (highway-env's Euler step), carry it across lanes, account time loss and
    emissions, record trips; return the substep's time loss of ordinary vehicles [s]."""
    (
        vf,
        vi,
        order,
        sf,
        si,
        p,
        g_length,
        g_kind,
        g_approach,
        g_junction,
        g_next,
        g_conn,
        g_conn_wide,
        g_movement,
        mov_state,
        em_lane,
        last_entrant,
        vr,
        jf,
        ev_path,
        emis,
        g_speed_ref,
        g_speed_ev_ref,
        trip_sum,
        trip_f,
        trip_r,
        vh,
    ) = arrays
    loss = 0.0
    for k in range(n):
        s = order[k]
        if vi[I_CLASS, s] == CLASS_PARKED:
            continue
        ln = vi[I_LANE, s]
        v = vf[F_SPEED, s]
        x_new = vf[F_POS, s] + v * dt
        v_new = v + vf[F_ACC, s] * dt
        if v_new < 0.0:
            v_new = 0.0
        cls = vi[I_CLASS, s]
        if x_new >= g_length[ln] and g_kind[ln] == KIND_APPROACH:
            c = _conn_for(ln, vi[I_TURN, s], cls, g_conn, g_conn_wide, g_next, em_lane, vi[I_WIDE, s])
            ms = mov_state[g_movement[c]]
            legal = (
                ms == SIG_GREEN
                or (ms == SIG_YELLOW and vi[I_COMMIT, s] == COMMIT_YELLOW)
                or vi[I_COMMIT, s] == COMMIT_MAKE_WAY
            )
            if cls == CLASS_EV:
                legal = ms == SIG_GREEN or vi[I_COMMIT, s] == COMMIT_RED_CRAWL
            if not legal or vi[I_HOLD, s] != 0:
                # a vehicle told to stop never rolls over the line on its old speed (the
                # box rules decided on it being stopped); the stop is counted as hard
                # when it needs more braking than acc_max, so tests can assert it is rare
                d = max(g_length[ln] - vf[F_POS, s], 1e-6)
                if v * v > 2.0 * p[P_ACC_MAX] * d:
                    si[SI_HARD_STOPS] += 1
                x_new = g_length[ln] - LINE_EPS_M
                v_new = 0.0
        if cls == CLASS_EV:
            if v >= sf[SF_HALT] and v_new < sf[SF_HALT]:
                si[SI_EV_STOPS] += 1
                if g_junction[ln] >= 0:
                    jf[g_junction[ln], JF_EV_STOPS] += 1.0
        elif emis_on:
            # instantaneous fuel and CO2 of ordinary traffic (model in emis)
            acc = vf[F_ACC, s]
            for e in range(2):
                rate = emis[e, 0] + v * (
                    emis[e, 1] * acc + emis[e, 2] * acc * acc + emis[e, 3] + v * (emis[e, 4] + v * emis[e, 5])
                )
                if rate > 0.0:
                    sf[SF_FUEL + e] += rate * dt
        if rec_on:
            if v >= sf[SF_HALT] and v_new < sf[SF_HALT]:
                vi[I_STOPS, s] += 1
            if v_new < sf[SF_HALT]:
                vf[F_WAIT, s] += dt
        vf[F_SPEED, s] = v_new
        # lane transitions; ff: free-flow time of the way driven in this substep, lane by lane
        x_from = vf[F_POS, s]
        ff = 0.0
        driven = 0.0
        last = ln
        while x_new >= g_length[ln]:
            ff += (g_length[ln] - x_from) / _v0(s, ln, vi, vf, g_speed_ref, g_speed_ev_ref)
            driven += g_length[ln] - x_from
            x_from = 0.0
            x_new -= g_length[ln]
            last = ln
            if g_kind[ln] == KIND_APPROACH:
                if vi[I_NJ, s] < vh.shape[0]:
                    vh[vi[I_NJ, s], s] = g_approach[ln]
                vi[I_NJ, s] += 1
                c = _conn_for(ln, vi[I_TURN, s], cls, g_conn, g_conn_wide, g_next, em_lane, vi[I_WIDE, s])
                if cls == CLASS_CAR and mov_state[g_movement[c]] == SIG_RED:
                    if vi[I_COMMIT, s] == COMMIT_MAKE_WAY:
                        si[SI_MAKE_WAY] += 1
                    else:
                        si[SI_RED_VIOLATIONS] += 1
                last_entrant[ln] = s
                if cls == CLASS_CAR:
                    jf[g_junction[ln], JF_CROSS] += 1.0
                if cls == CLASS_EV and si[SI_EV_PATH_N] < ev_path.shape[0]:
                    ev_path[si[SI_EV_PATH_N]] = g_junction[ln]
                    si[SI_EV_PATH_N] += 1
                ln = c
                vi[I_WIDE, s] = -1
                vi[I_RESERVED, s] = -1  # it occupies the path itself now
                # the next turn on the route, for the junction after this one
                r = vi[I_RIDX, s] + 1
                vi[I_RIDX, s] = r
                t_next = vr[r, s] if r < vr.shape[0] else 1
                nl = g_next[c]
                if nl >= 0 and g_kind[nl] == KIND_APPROACH and g_conn[nl, t_next] < 0:
                    # a route drawn for another path (a missed turn) meets an approach without that
                    # turn (a T's stem has no through): through if it has one, else the first it has
                    t_next = 1 if g_conn[nl, 1] >= 0 else (0 if g_conn[nl, 0] >= 0 else 2)
                    if r < vr.shape[0]:
                        vr[r, s] = t_next
                vi[I_TURN, s] = t_next
            elif g_kind[ln] == KIND_CONNECTOR:
                vi[I_LASTCONN, s] = ln
                vi[I_COMMIT, s] = COMMIT_NONE  # a yellow or red commitment holds for one junction
                ln = g_next[ln]
            else:
                ln = g_next[ln]
                if ln < 0:
                    break
        if (
            ln >= 0
            and cls == CLASS_EV
            and g_kind[ln] == KIND_APPROACH
            and g_approach[ln] == si[SI_EV_DEST_APPROACH]
            and x_new >= sf[SF_EV_DEST_POS]
        ):
            # reached the incident: done, leaves the traffic
            d = max(sf[SF_EV_DEST_POS] - x_from, 0.0)
            ff += d / _v0(s, ln, vi, vf, g_speed_ref, g_speed_ev_ref)
            driven += d
            last = ln
            ln = -1
        elif (
            ln >= 0
            and vi[I_DEST, s] > 0
            and g_kind[ln] == KIND_APPROACH
            and g_approach[ln] == vi[I_DEST, s] - 1
            and x_new >= vf[F_DEST_M, s]
        ):
            # a trip ending inside the network reached its end: it leaves the traffic there
            d = max(vf[F_DEST_M, s] - x_from, 0.0)
            ff += d / _v0(s, ln, vi, vf, g_speed_ref, g_speed_ev_ref)
            driven += d
            last = ln
            ln = -1
        if ln >= 0:
            vi[I_LANE, s] = ln
            vf[F_POS, s] = x_new
            ff += (x_new - x_from) / _v0(s, ln, vi, vf, g_speed_ref, g_speed_ev_ref)
            dl = dt - ff  # time loss (see the module docstring)
            vf[F_LOSS, s] += dl
            j = g_junction[ln]
        else:
            # leaves the network: its front reaches the end point (driving at v) within the substep
            t_used = driven / v if v > 0.0 else 0.0
            dl = t_used - ff
            vf[F_LOSS, s] += dl
            j = g_junction[last]
            vi[I_ALIVE, s] = 0
            si[SI_EXITED] += 1
            si[SI_EXITED_STEP] += 1
            if cls == CLASS_EV:
                si[SI_EV_STATE] = EV_DONE
                si[SI_EV_SLOT] = -1
                sf[SF_EV_EXIT] = t + t_used
            else:
                a = vi[I_ORIGIN, s]
                trip_sum[a, TS_N] += 1.0
                trip_sum[a, TS_DELAY] += vf[F_DEPART, s] - vf[F_ARRIVE, s] + vf[F_LOSS, s]
            if rec_on:
                _record_trip(s, last, t + t_used, vf, vi, si, trip_f, trip_r, vh)
        if cls == CLASS_EV:
            sf[SF_EV_LOSS] += dl
            sf[SF_EV_LOSS_STEP] += dl
            if j >= 0:
                jf[j, JF_EV_LOSS] += dl
        else:
            loss += dl
            if j >= 0:
                jf[j, JF_LOSS] += dl
    return loss


@compiled(inline="always")
def _arrivals(
    t,
    dt,
    n_app,
    loss,
    arrays,
):
    """Count the backlogs' lost time and insert the arrivals due by the end of the substep (the
    ambulance first); return ``loss`` plus the backlogs' lost time [s]."""
    (
        vf,
        vi,
        order,
        free_slots,
        sf,
        si,
        p,
        g_speed,
        g_speed_ev,
        g_approach,
        g_conn,
        g_perm,
        g_next_serves,
        g_looks_ahead,
        g_entry,
        em_lane,
        em_approach_open,
        arr_t,
        arr_route,
        arr_v0f,
        arr_n,
        arr_ptr,
        lane_start,
        lane_n,
        lc_into,
        vr,
        ev_route,
        feed_ptr,
        feed_idx,
        g_length,
        g_source,
        arr_dest,
        arr_dest_m,
    ) = arrays
    for a in range(n_app):
        q = arr_ptr[a]
        while q < arr_n[a] and arr_t[a, q] <= t + TIME_EPS:
            loss += dt
            q += 1
    if si[SI_EV_STATE] == EV_WAITING:
        sf[SF_EV_LOSS] += dt
        sf[SF_EV_LOSS_STEP] += dt
    t_in = t + dt
    if si[SI_EV_STATE] == EV_PENDING and t_in + TIME_EPS >= sf[SF_EV_SPAWN]:
        si[SI_EV_STATE] = EV_WAITING
    for a in range(n_app):
        ev_tried = False
        while True:
            # the waiting ambulance goes first; if it cannot enter, cars may still
            # take the lanes it does not want
            ev_here = not ev_tried and si[SI_EV_STATE] == EV_WAITING and si[SI_EV_APPROACH] == a
            if ev_here:
                ev_tried = True
                cls, route, v0f, t_arr = CLASS_EV, ev_route, 1.0, sf[SF_EV_SPAWN]
                dest, dest_m = 0, 0.0  # (the ambulance's own destination is SI_EV_DEST_APPROACH's)
            elif arr_ptr[a] < arr_n[a] and arr_t[a, arr_ptr[a]] <= t_in + TIME_EPS:
                q = arr_ptr[a]
                cls, route, v0f, t_arr = CLASS_CAR, arr_route[a, q], arr_v0f[a, q], arr_t[a, q]
                dest, dest_m = arr_dest[a, q], arr_dest_m[a, q]
            else:
                break
            slot = _insert(
                a,
                cls,
                route,
                v0f,
                t_arr,
                sf[SF_VLEN],
                vf,
                vi,
                order,
                free_slots,
                si,
                p,
                g_entry,
                g_speed,
                g_speed_ev,
                g_conn,
                g_perm,
                g_next_serves,
                g_looks_ahead,
                em_lane,
                g_approach,
                em_approach_open,
                lane_start,
                lane_n,
                lc_into,
                vr,
                feed_ptr,
                feed_idx,
                g_length,
                g_source,
                dt,
                dest,
                dest_m,
            )
            if slot >= 0:
                vf[F_DEPART, slot] = t_in
                vi[I_TRIP, slot] = -1 if ev_here else arr_ptr[a]
            if ev_here:
                if slot >= 0:
                    si[SI_EV_STATE] = EV_IN_NETWORK
                    si[SI_EV_SLOT] = slot
                continue
            if slot < 0:
                break
            arr_ptr[a] += 1
    return loss


@compiled()
def _record_trip(s, last_lane, t_end, vf, vi, si, trip_f, trip_r, vh):
    """Write the trip record of slot s, leaving from ``last_lane`` at ``t_end`` (counted even when the
    buffer is full, so the core can tell)."""
    r = si[SI_TRIPS_N]
    si[SI_TRIPS_N] = r + 1
    if r >= trip_f.shape[1]:
        return
    trip_f[TR_ORIGIN, r] = vi[I_ORIGIN, s]
    trip_f[TR_INDEX, r] = vi[I_TRIP, s]
    trip_f[TR_CLASS, r] = vi[I_CLASS, s]
    trip_f[TR_ARRIVE, r] = vf[F_ARRIVE, s]
    trip_f[TR_DEPART, r] = vf[F_DEPART, s]
    trip_f[TR_EXIT, r] = t_end
    trip_f[TR_LOSS, r] = vf[F_LOSS, s]
    trip_f[TR_STOPS, r] = vi[I_STOPS, s]
    trip_f[TR_WAIT, r] = vf[F_WAIT, s]
    trip_f[TR_LANE, r] = last_lane
    trip_f[TR_NJ, r] = vi[I_NJ, s]
    nh = min(vi[I_NJ, s], vh.shape[0])
    for h in range(trip_r.shape[0]):
        trip_r[h, r] = vh[h, s] if h < nh else -1


@compiled()
def _yield_clear(
    c,
    j,
    order,
    vi,
    vf,
    lane_start,
    lane_n,
    g_conflict,
    g_conn,
    g_conn_wide,
    g_movement,
    g_junction,
    g_kind,
    occ,
    mov_state,
    p,
    own_lane,
    g_length,
):
    """May a yielding vehicle (see step 4) enter connector c? Only once no crossing path
    is occupied and no vehicle that cannot stop is about to enter one."""
    n_lanes = occ.shape[0]
    for q in range(n_lanes):
        if occ[q] > 0 and g_conflict[c, q]:
            return False
    for ln in range(n_lanes):
        if g_kind[ln] != KIND_APPROACH or g_junction[ln] != j or ln == own_lane or lane_n[ln] == 0:
            continue
        f = order[lane_start[ln] + lane_n[ln] - 1]
        cf = g_conn[ln, vi[I_TURN, f]]
        cw = g_conn_wide[ln, vi[I_TURN, f]]
        # either of its paths counts (which one it takes depends on emergency lanes)
        if cf < 0 or not (g_conflict[c, cf] or (cw >= 0 and g_conflict[c, cw])):
            continue
        ms = mov_state[g_movement[cf]]
        if ms == SIG_RED and vi[I_COMMIT, f] != COMMIT_YELLOW:
            continue
        v = vf[F_SPEED, f]
        dist = g_length[ln] - vf[F_POS, f]
        # a standing vehicle can always stay put; a moving one may be past stopping
        if _cannot_stop(dist, v, p[P_B]):
            return False
    return True


@compiled(inline="always")
def _merges(c, q, merge_ptr, merge_idx):
    """Do connectors c and q merge, one giving way to the other (the order settled by car following, not the box)?"""
    for mi in range(merge_ptr[c], merge_ptr[c + 1]):
        if merge_idx[mi] == q:
            return True
    return False


@compiled()
def _merge_gap(ln, x, order, lane_start, lane_n, vf, g_length, merge_ptr, merge_idx, p):
    """Return (gap, leader speed) to the nearest vehicle ahead on a path merging with connector ``ln`` into the
    same lane, positions measured back from the two paths' common end; (BIG, 0) if none."""
    best, v_best = BIG, 0.0
    own = x - g_length[ln]
    for mi in range(merge_ptr[ln], merge_ptr[ln + 1]):
        q = merge_idx[mi]
        for k in range(lane_start[q], lane_start[q] + lane_n[q]):
            o = order[k]
            proj = vf[F_POS, o] - g_length[q]
            if proj > own or (proj == own and q < ln):  # (level: the lower lane id goes first)
                gap = _eff_gap(proj, vf[F_LEN, o], own, p)
                if gap < best:
                    best, v_best = gap, vf[F_SPEED, o]
    return best, v_best


@compiled(inline="always")
def _cannot_stop(d, v, b):
    """Could a vehicle at speed ``v`` not stop within ``d`` metres braking at ``b`` (plus a margin)?"""
    return v > YIELD_MOVING_SPEED and v * v / (2.0 * b) + YIELD_MARGIN_M > d


@compiled()
def earliest_arrival_s(d, v, a, v_max):
    """Return the soonest a vehicle at speed ``v`` can cover ``d`` metres, accelerating at ``a`` up to ``v_max`` [s]."""
    if v >= v_max:
        return d / max(v, 1e-9)
    t1 = (v_max - v) / a
    d1 = v * t1 + 0.5 * a * t1 * t1
    if d <= d1:
        return (np.sqrt(v * v + 2.0 * a * d) - v) / a
    return t1 + (d - d1) / v_max


@compiled(inline="always")
def _lag_short(d, v, need, a, v_max, b):
    """Is a priority vehicle ``d`` metres before where the paths meet, at speed ``v``, too close for a lag of ``need``
    seconds? Judged as drivers judge it, at its speed (HCM's critical headway is measured on vehicles passing);
    but also too close if speeding up (at ``a`` to ``v_max``) it would be there ``SPEED_UP_ALLOWANCE_S`` sooner,
    or if it could not stop comfortably (braking at ``b``) before that point."""
    return d < v * need or earliest_arrival_s(d, v, a, v_max) < need - SPEED_UP_ALLOWANCE_S or _cannot_stop(d, v, b)


@compiled(inline="always")
def _lag_by_segments(own_m, ahead_m, ahead_s, v, need, a, v_max, b):
    """``_lag_short`` for a priority vehicle ``own_m`` metres before the end of its lane, then ``ahead_m`` metres
    to where the paths meet that take it at least ``ahead_s`` seconds (at the limits of the roads there): speeding
    up, it reaches its lane's end no sooner than at ``a`` up to ``v_max`` (the lane's limit, or its own speed if
    faster)."""
    d = own_m + ahead_m
    if d < v * need or _cannot_stop(d, v, b):
        return True
    return earliest_arrival_s(own_m, v, a, max(v_max, v)) + ahead_s < need - SPEED_UP_ALLOWANCE_S


@compiled()
def _too_close(
    lane,
    via,
    ahead_m,
    ahead_s,
    need,
    src,
    cm,
    order,
    vi,
    vf,
    vr,
    lane_start,
    lane_n,
    g_length,
    g_conn,
    v_max,
    a,
    b,
    held,
):
    """Could a vehicle on ``lane`` bound for priority connector ``cm`` from lane ``src`` be ``ahead_m`` metres past
    the end of ``lane`` within ``need`` seconds, or not stop before that (braking at ``b``)? Speeding up at ``a``:
    with ``ahead_s`` < 0 up to ``v_max`` all the way (``_lag_short``); else up to ``v_max`` (its lane's limit) on
    its lane and then at least ``ahead_s`` seconds over the ``ahead_m`` (at the limits there, ``_lag_by_segments``).
    ``via`` >= 0: only vehicles taking that connector from ``lane`` (then their turn at cm's junction is the next
    on their route). ``held`` (cm has red): only vehicles committed to cross anyway."""
    for k in range(lane_start[lane], lane_start[lane] + lane_n[lane]):
        o = order[k]
        if held and vi[I_RESERVED, o] < 0 and vi[I_COMMIT, o] == COMMIT_NONE:
            continue
        turn = vi[I_TURN, o]
        if via >= 0:
            r = vi[I_RIDX, o] + 1
            if g_conn[lane, turn] != via or r >= vr.shape[0]:
                continue
            turn = vr[r, o]
        if g_conn[src, turn] != cm:
            continue
        if ahead_s < 0.0:
            if _lag_short(ahead_m + g_length[lane] - vf[F_POS, o], vf[F_SPEED, o], need, a, v_max, b):
                return True
        elif _lag_by_segments(g_length[lane] - vf[F_POS, o], ahead_m, ahead_s, vf[F_SPEED, o], need, a, v_max, b):
            return True
    return False


@compiled()
def _arrival_too_close(
    src,
    cm,
    at,
    need,
    t,
    standing,
    g_lane_entry,
    g_length,
    g_speed,
    g_conn,
    arr_t,
    arr_route,
    arr_v0f,
    arr_n,
    arr_ptr,
    a,
    b,
    by_segments,
):
    """Is a vehicle due at the entry lane ``src`` is of, bound for connector ``cm``'s turn, too close
    (``_lag_short``) to the point ``at`` metres along cm, counted from where it is due at the entry (at its desired
    speed; one waiting for room there counts as at the entry now)? Every arrival due within ``need`` seconds is
    looked at (any lane of the entry may take it). ``standing``: an entry on a road between junctions, where a
    trip begins from standstill, speeding up at ``a`` once due. ``by_segments``: speeding up to the entry lane's
    limit on it, then at the path's limit (``_lag_by_segments``); else to the path's limit all the way. False if
    ``src`` is no entry lane (``g_lane_entry`` -1)."""
    e = g_lane_entry[src]
    if e < 0:
        return False
    for k in range(arr_ptr[e], arr_n[e]):
        if arr_t[e, k] - t > need:
            break
        if g_conn[src, arr_route[e, k, 0]] != cm:
            continue
        wait = max(arr_t[e, k] - t, 0.0)
        if standing:
            if by_segments:
                soonest = earliest_arrival_s(g_length[src], 0.0, a, g_speed[src]) + at / g_speed[cm]
            else:
                soonest = earliest_arrival_s(g_length[src] + at, 0.0, a, g_speed[cm])
            if wait + soonest < need - SPEED_UP_ALLOWANCE_S:
                return True
            continue
        v = g_speed[src] * arr_v0f[e, k]
        if by_segments:
            if _lag_by_segments(g_length[src] + wait * v, at, at / g_speed[cm], v, need, a, g_speed[src], b):
                return True
        elif _lag_short(g_length[src] + at + wait * v, v, need, a, g_speed[cm], b):
            return True
    return False


@compiled()
def _gap_accepted(
    c,
    need,
    order,
    vi,
    vf,
    vr,
    lane_start,
    lane_n,
    g_length,
    g_speed,
    g_conn,
    g_source,
    g_give_way,
    g_look_back,
    yield_ptr,
    yield_idx,
    yield_at_m,
    feed_ptr,
    feed_idx,
    mov_held,
    g_movement,
    t,
    g_lane_entry,
    arr_t,
    arr_route,
    arr_v0f,
    arr_n,
    arr_ptr,
    p,
    rules,
):
    """May a vehicle giving way enter connector c? Only if no priority vehicle bound for a path it yields to
    (``yield_idx``) is too close (``_lag_short``) to the point where the two paths meet (``yield_at_m``) for a
    lag of ``need`` seconds (the critical headway, judged at its speed, with ``SPEED_UP_ALLOWANCE_S`` should it
    speed up at ``a``): looked for on that path, on its lane, on the paths into that lane and on the priority
    lanes before them (who still has to give way before them has no priority yet). Whatever the critical
    headway, never in front of one that could not stop comfortably (braking at ``b``) before that point. A path
    held back by its red (``mov_held``: a permitted turn's opposing traffic at the change of phase, not that of the
    phase the change leads to) counts only vehicles on it
    and those committed to it. Where the priority lane begins at the network's edge, the vehicles due to arrive
    there within the lag (``arr_*``, bound for that path) count too, as if already on their way at their desired
    speed (``_arrival_too_close``). ``by_segments``: a priority vehicle speeds up to each road's own limit on the
    way (``_lag_by_segments``), else to cm's."""
    a, b = p[P_A], p[P_B]  # (a parameter fewer: a call of more than 30 arguments builds a tuple each time)
    by_segments = (rules & RULE_BY_SEGMENTS) != 0
    for ci in range(yield_ptr[c], yield_ptr[c + 1]):
        cm = yield_idx[ci]
        src = g_source[cm]
        at = yield_at_m[ci]  # the lag counts to where the paths meet
        v_max = g_speed[cm]  # (the soonest a priority vehicle could get there: at its top speed on the way)
        # by_segments: each road before cm at its own limit (a priority driver on a faster road than cm itself
        # gets there sooner than cm's limit says); else at cm's limit all the way (Roundabout-v2's rule)
        ahead_s, v_src = (at / g_speed[cm], g_speed[src]) if by_segments else (-1.0, v_max)
        held = mov_held[g_movement[cm]]
        behind = False  # (the priority lane's vehicles wait behind its first, bound elsewhere)
        if lane_n[src] > 0 and not held:
            f = order[lane_start[src] + lane_n[src] - 1]  # waiting at its line for that path: it goes first
            waiting = g_length[src] - vf[F_POS, f] < WAITING_AT_LINE_M and vf[F_SPEED, f] < STUCK_SPEED
            # SUMO's rule (RULE_BEHIND_WAITING): a first driver held at its line for another path holds back those
            # behind it, no threat before it goes (two permitted turns from shared lanes, each waiting for the other's
            # road, would otherwise wait for ever); by the box rule none enters a crossing path in use. A driver held
            # for the ambulance's claim (I_HOLD 2) is no threat to it, nor are those behind (both would wait).
            for_ev = vi[I_HOLD, f] == 2 and (rules & RULE_EV) != 0
            if waiting and g_conn[src, vi[I_TURN, f]] == cm and not for_ev:
                return False
            held_now = vi[I_HOLD, f] != 0  # (held, not just let go)
            behind = waiting and held_now and ((rules & RULE_BEHIND_WAITING) != 0 or for_ev)
        for k in range(lane_start[cm], lane_start[cm] + lane_n[cm]):
            o = order[k]  # already on the path, not yet where they meet
            d = at - vf[F_POS, o]
            if d > 0.0 and _lag_short(d, vf[F_SPEED, o], need, a, v_max, b):
                return False
        if behind:
            continue
        if _too_close(
            src,
            -1,
            at,
            ahead_s,
            need,
            src,
            cm,
            order,
            vi,
            vf,
            vr,
            lane_start,
            lane_n,
            g_length,
            g_conn,
            v_src,
            a,
            b,
            held,
        ):
            return False
        if held:
            continue
        standing = feed_ptr[src + 1] > feed_ptr[src]  # (an entry between junctions: its trips start standing)
        if _arrival_too_close(
            src,
            cm,
            at,
            need,
            t,
            standing,
            g_lane_entry,
            g_length,
            g_speed,
            g_conn,
            arr_t,
            arr_route,
            arr_v0f,
            arr_n,
            arr_ptr,
            a,
            b,
            by_segments,
        ):
            return False
        for fi in range(feed_ptr[src], feed_ptr[src + 1]):
            f = feed_idx[fi]  # on a path into the priority lane, the turn at cm's junction is the current one
            f_ahead_s, v_f = (ahead_s + g_length[src] / g_speed[src], g_speed[f]) if by_segments else (-1.0, v_max)
            if _too_close(
                f,
                -1,
                at + g_length[src],
                f_ahead_s,
                need,
                src,
                cm,
                order,
                vi,
                vf,
                vr,
                lane_start,
                lane_n,
                g_length,
                g_conn,
                v_f,
                a,
                b,
                False,
            ):
                return False
            # (who still gives way before them has no priority yet at a roundabout's entry; after a priority
            # junction it counts, as far as it could be here within the lag: taking its gap there, it need not stop)
            back_s, v_back = (
                (f_ahead_s + g_length[f] / g_speed[f], g_speed[g_source[f]]) if by_segments else (-1.0, v_max)
            )
            if (not g_give_way[f] or g_look_back[f]) and _too_close(
                g_source[f],
                f,
                at + g_length[f] + g_length[src],
                back_s,
                need,
                src,
                cm,
                order,
                vi,
                vf,
                vr,
                lane_start,
                lane_n,
                g_length,
                g_conn,
                v_back,
                a,
                b,
                False,
            ):
                return False
    return True


@compiled()
def _feeders_clear(ln, veh_len, order, lane_start, lane_n, vf, vi, feed_ptr, feed_idx, g_length, g_source, dt, p):
    """Could whoever may drive into lane ``ln`` next (the first on each path into it, else the first on the lane
    before that path, as the substep's sort found them) stop comfortably (at b, s0 short) behind a vehicle of
    ``veh_len`` placed with its front at ln's start? False if one of them has moved onto ln already; True where no
    path leads into ln (at the network's edge)."""
    for fi in range(feed_ptr[ln], feed_ptr[ln + 1]):
        c = feed_idx[fi]
        src = g_source[c]
        lane = c if lane_n[c] > 0 else src
        for k in range(lane_start[lane] + lane_n[lane] - 1, lane_start[lane] - 1, -1):
            f = order[k]
            at = vi[I_LANE, f]  # (where it is now: this substep may have moved it on)
            if at == ln:
                return False
            if at == c:
                room = g_length[c] - vf[F_POS, f] - veh_len
            elif at == src:
                room = g_length[src] - vf[F_POS, f] + g_length[c] - veh_len
            else:
                continue  # (moved onto another path: the one behind it is next)
            if room < _stop_distance(vf[F_SPEED, f], dt, p) + p[P_S0]:
                return False
            break
    return True


@compiled()
def _insert(
    a,
    cls,
    route,
    v0f,
    t_arr,
    veh_len,
    vf,
    vi,
    order,
    free_slots,
    si,
    p,
    g_entry,
    g_speed,
    g_speed_ev,
    g_conn,
    g_perm,
    g_next_serves,
    g_looks_ahead,
    em_lane,
    g_approach,
    em_approach_open,
    lane_start,
    lane_n,
    lc_into,
    vr,
    feed_ptr,
    feed_idx,
    g_length,
    g_source,
    dt,
    dest,
    dest_m,
):
    """Insert a vehicle with ``route`` (its turn at each junction; a trip ending inside the network, ``dest`` as
    I_DEST and ``dest_m``) at entry ``a`` if a lane serving its first turn has room; return its slot or -1."""
    turn = route[0]
    best_lane = -1
    best_room = -BIG
    best_vlead = 0.0
    n_l = g_entry.shape[1]
    for i in range(n_l):
        ln = g_entry[a, i]
        if ln < 0:
            break  # past the entry's lanes (rows are padded to the widest road)
        if lc_into[ln] != LC_NONE:
            continue  # one entrant per lane and substep
        nxt = route[1] if g_looks_ahead[ln] and route.shape[0] > 1 else -1  # (its next turn: read where it matters)
        if not _lane_serves(ln, turn, nxt, cls, g_conn, g_perm, em_lane, g_approach, em_approach_open, g_next_serves):
            continue  # ambulance: its open emergency lane, else a lane serving its turn (and the next one's)
        if not _feeders_clear(
            ln, veh_len, order, lane_start, lane_n, vf, vi, feed_ptr, feed_idx, g_length, g_source, dt, p
        ):
            continue  # (a road between junctions: whoever may drive into it next must be able to stop behind)
        room = BIG
        v_lead = 0.0
        if lane_n[ln] > 0:
            tail = order[lane_start[ln]]
            room = _eff_gap(vf[F_POS, tail], vf[F_LEN, tail], 0.0, p)
            v_lead = vf[F_SPEED, tail]
        if room > best_room:
            best_room, best_lane = room, ln
            best_vlead = v_lead
    if best_lane < 0 or best_room < p[P_S0] + INSERT_ROOM_M or free_slots[0] == 0:
        return -1
    s = free_slots[free_slots[0]]
    free_slots[0] -= 1
    vfree = g_speed_ev[best_lane] if cls == CLASS_EV else g_speed[best_lane] * v0f
    v_ins = vfree
    if feed_ptr[best_lane + 1] > feed_ptr[best_lane]:
        v_ins = 0.0  # a trip beginning on a road between junctions starts from standstill (SUMO's departSpeed 0)
    elif best_room < BIG:
        # fastest speed whose IDM desired gap s*(v, v - v_lead) fits the room
        k = 1.0 / (2.0 * np.sqrt(p[P_A] * p[P_B]))
        lin = p[P_T] - k * best_vlead
        v_ins = min(vfree, (-lin + np.sqrt(lin * lin + 4.0 * k * (best_room - p[P_S0]))) / (2.0 * k))
    vf[:, s] = 0.0
    vf[F_POS, s] = 0.0
    vf[F_SPEED, s] = max(v_ins, 0.0)
    vf[F_LEN, s] = veh_len
    vf[F_V0F, s] = v0f
    vf[F_ARRIVE, s] = t_arr
    vi[:, s] = 0
    vi[I_ALIVE, s] = 1
    vi[I_LANE, s] = best_lane
    vi[I_CLASS, s] = cls
    vi[I_TURN, s] = turn
    for i in range(route.shape[0]):  # (an array assigned to a slice would need an allocation)
        vr[i, s] = route[i]
    vi[I_ORIGIN, s] = a
    vi[I_LASTCONN, s] = -1
    vi[I_WIDE, s] = -1
    vi[I_RESERVED, s] = -1
    vi[I_DEST, s] = dest
    vf[F_DEST_M, s] = dest_m
    lc_into[best_lane] = LC_CLOSED
    order[si[SI_N]] = s
    si[SI_N] += 1
    si[SI_ENTERED] += 1
    return s
