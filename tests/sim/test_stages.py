"""The kernel's substep stages, each called on its own (``advance`` runs them in order)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import evcorridor  # noqa: F401  (registers the ids)
from evcorridor.network.lane_graph import KIND_CONNECTOR, PERM_EV, PERM_NORMAL, SIG_GREEN, SIG_RED, SIG_YELLOW
from evcorridor.sim import kernel as K
from evcorridor.sim.params import P_B


def _busy_core():
    env = gym.make("EVCorridor/Intersection-v2", config={"demand_vph": (1500.0,) * 4, "warmup_s": 90.0})
    env.reset(seed=1)
    return env.unwrapped.core


def test_signals_insert_yellow_and_all_red_then_show_the_requested_phase() -> None:
    core = _busy_core()
    g = core.graph
    dt, yellow, all_red = core.settings.dt, core.sf[K.SF_YELLOW], core.sf[K.SF_ALL_RED]
    sig_i, sig_f, mov_state = core.sig_i.copy(), core.sig_f.copy(), core.mov_state.copy()
    # one junction green on phase 0 for a long time, asked for phase 1
    sig_i[0] = (K.GS_GREEN, 0, 0, 1)
    sig_f[0, 0] = 100.0
    served = g.phase_movements[0, 0] & ~g.phase_movements[0, 1]
    coming = g.phase_movements[0, 1] & ~g.phase_movements[0, 0]
    held = np.zeros(len(mov_state), dtype=bool)
    states, greens, holds = [], [], []
    for _ in range(int(round((yellow + all_red) / dt)) + 2):
        K._signals(
            dt,
            1,
            core.sf,
            core.si,
            g.phase_movements,
            g.phase_permitted,
            g.movement_start,
            g.ped_guard,
            g.phase_walk,
            sig_i,
            sig_f,
            mov_state,
            core.mov_yield.copy(),
            held,
        )
        states.append(int(sig_i[0, K.G_STATE]))
        greens.append(mov_state[:12][served].copy())
        holds.append((held[:12][served].copy(), held[:12][coming].copy()))
    n_yellow, n_red = int(round(yellow / dt)), int(round(all_red / dt))
    assert states[: n_yellow + n_red + 1] == [K.GS_YELLOW] * n_yellow + [K.GS_ALL_RED] * n_red + [K.GS_GREEN]
    assert sig_i[0, K.G_PHASE] == 1
    assert all((s == SIG_YELLOW).all() for s in greens[:n_yellow])  # phase 0's own movements turn yellow
    assert all((s == SIG_RED).all() for s in greens[n_yellow:])  # then red, and stay red on phase 1
    assert (mov_state[:12][g.phase_movements[0, 1]] != SIG_RED).any()
    assert SIG_GREEN in mov_state[:12]
    # a red holds its traffic back from those giving way to it, but not through a change to the phase it goes in
    # (its drivers at the line are about to go): phase 1's movements, red until it starts, are never held
    assert not any(c.any() for _, c in holds) and coming.any()
    assert all(e.all() for e, _ in holds[n_yellow:]) and not any(e.any() for e, _ in holds[:n_yellow])


def test_a_permitted_turn_gives_way_and_a_protected_one_clears_before_it_goes_permitted() -> None:
    from evcorridor.network.build import build_network
    from evcorridor.network.spec import ArmSpec, JunctionSpec, NetworkSpec
    from evcorridor.sim.core import CoreSettings, TrafficCore
    from evcorridor.sim.params import PRESETS

    road = ArmSpec(2, 2, -1, 150.0, 100.0)
    # phase 0: the lefts from N and S protected; phase 1: N-S through, those lefts permitted; phase 2: E-W
    phases = (("NL", "SL"), ("NT", "ST", "NR", "SR"), ("ET", "WT", "ER", "WR"))
    permitted = ((), ("NL", "SL"), ("EL", "WL"))
    jn = JunctionSpec(0.0, 0.0, (road,) * 4, phases, permitted=permitted)  # type: ignore[arg-type]
    g = build_network(NetworkSpec((jn,), 13.9, 3.0, 1.3, 3)).graph
    core = TrafficCore(g, PRESETS["urban"], CoreSettings())
    names = [f"{'NESW'[a]}{'LTR'[t]}" for a, t in jn.movements()]
    nl = names.index("NL")
    dt, yellow, all_red = core.settings.dt, core.sf[K.SF_YELLOW], core.sf[K.SF_ALL_RED]

    def change(frm: int, to: int) -> list[tuple[int, bool]]:
        sig_i, sig_f = np.array([[K.GS_GREEN, frm, frm, to]], dtype=np.int64), np.array([[100.0]])
        mov_state, mov_yield = np.zeros(len(names), dtype=np.int64), np.zeros(len(names), dtype=bool)
        held = np.zeros(len(names), dtype=bool)
        out = []
        for _ in range(int(round((yellow + all_red) / dt)) + 2):
            K._signals(
                dt, 1, core.sf, core.si, g.phase_movements, g.phase_permitted, g.movement_start, g.ped_guard,
                g.phase_walk, sig_i, sig_f, mov_state, mov_yield, held,
            )  # fmt: skip
            out.append((int(mov_state[nl]), bool(mov_yield[nl])))
        return out

    n_yellow, n_red = int(round(yellow / dt)), int(round(all_red / dt))
    # protected -> permitted: NL clears like an ending movement (yellow, red), then goes green, giving way
    assert change(0, 1) == [(SIG_YELLOW, False)] * n_yellow + [(SIG_RED, False)] * n_red + [(SIG_GREEN, True)] * 2
    # permitted -> protected: green through the change, giving way to phase 1's last vehicles, then protected
    assert change(1, 0) == [(SIG_GREEN, True)] * (n_yellow + n_red) + [(SIG_GREEN, False)] * 2


def test_occupancy_counts_the_box_and_the_vehicles_bound_for_each_lane() -> None:
    core = _busy_core()
    g = core.graph
    occ, pend = np.zeros_like(core.occ), np.zeros_like(core.pend)
    n = K._occupancy(
        core.vf, core.vi, core.order, core.free_slots, core.si, g.kind, g.next,
        core.lane_start, core.lane_n, core.rank, occ, pend,
    )  # fmt: skip
    al = core.alive()
    assert n == al.size
    lanes = core.vi[K.I_LANE, al]
    on_conn = lanes[g.kind[lanes] == KIND_CONNECTOR]
    expected_pend = np.bincount(g.next[on_conn], minlength=g.n_lanes)
    np.testing.assert_array_equal(pend, expected_pend)
    # every connector vehicle counts in its box, and so do reservations and rears still in the box
    assert (occ[on_conn] >= 1).all() and occ.sum() >= on_conn.size
    # the order is by (lane, position): each lane's segment is its vehicles, front last
    order = core.order[:n]
    for ln in np.unique(lanes):
        seg = order[core.lane_start[ln] : core.lane_start[ln] + core.lane_n[ln]]
        assert set(seg) == set(al[lanes == ln])
        assert np.all(np.diff(core.vf[K.F_POS, seg]) >= 0)


def test_pull_aside_sets_aside_the_cars_of_an_open_emergency_lane_ahead_of_the_ambulance() -> None:
    core = _busy_core()
    g = core.graph
    al = core.alive()
    lanes = core.vi[K.I_LANE, al]
    # an approach with cars in its median lane; the ambulance put 60 m behind the nearest one there
    approach = next(a for a in range(g.approach_lanes.shape[0]) if (lanes == g.approach_lanes[a, 0]).sum() >= 2)
    em = int(g.approach_lanes[approach, 0])
    in_em = al[lanes == em]
    in_em = in_em[np.argsort(core.vf[K.F_POS, in_em])]
    ev = int(in_em[0])
    core.vi[K.I_CLASS, ev] = K.CLASS_EV
    core.si[K.SI_EV_SLOT] = ev
    core.vf[K.F_POS, ev] = max(core.vf[K.F_POS, ev] - 60.0, 0.0)
    cars = in_em[1:]
    dt = core.settings.dt
    n = K._occupancy(
        core.vf, core.vi, core.order, core.free_slots, core.si, g.kind, g.next,
        core.lane_start, core.lane_n, core.rank, core.occ, core.pend,
    )  # fmt: skip

    def pull(lanes_open: np.ndarray, ambulance: int = ev, any_aside: bool = True) -> np.ndarray:
        now_aside = K._pull_aside(
            n, dt, ambulance, any_aside, core.vf, core.vi, core.order, core.sf, core.params, g.length, g.kind,
            g.approach, g.source, lanes_open,
        )  # fmt: skip
        assert now_aside == bool(core.vi[K.I_ASIDE, core.order[:n]].any())  # (what it returns: anyone aside)
        return core.vi[K.I_ASIDE, cars].copy()

    closed = np.zeros(g.n_lanes, dtype=np.bool_)
    opened = closed.copy()
    opened[em] = True
    assert not pull(closed).any()  # closed: nobody pulls aside
    aside = pull(opened)
    ahead = core.vf[K.F_POS, cars] - core.vf[K.F_POS, ev]
    dist = g.length[em] - core.vf[K.F_POS, cars]
    v = core.vf[K.F_SPEED, cars]
    can_stop = v * v / (2.0 * core.params[P_B]) + v * dt < dist
    expected = (
        (ahead < core.settings.ev_yield_distance_m) & can_stop & (core.vf[K.F_POS, cars] >= core.vf[K.F_LEN, cars])
    )
    np.testing.assert_array_equal(aside.astype(bool), expected)
    assert expected.any()
    assert not pull(opened, ambulance=-1).any()  # the ambulance gone: everybody back
    assert not pull(opened, ambulance=-1, any_aside=False).any()  # (and the pass skipped: nobody was aside)


def test_ev_claim_holds_crossing_traffic_at_a_red_and_on_an_ambulance_only_path() -> None:
    core = _busy_core()
    g = core.graph
    approach_lanes = np.flatnonzero(g.kind == 0)
    # one lane whose through path is the usual one, one whose through path is ambulance-only
    usual = next(int(ln) for ln in approach_lanes if g.perm[g.conn[ln, 1]] == PERM_NORMAL)
    ev_only = next(int(ln) for ln in approach_lanes if g.perm[g.conn[ln, 1]] == PERM_EV)
    ev = int(core.alive()[0])

    def claim_from(lane: int, dist_m: float, state: int) -> int:
        vi, vf, si = core.vi.copy(), core.vf.copy(), core.si.copy()
        vi[K.I_LANE, ev], vi[K.I_TURN, ev], vi[K.I_CLASS, ev] = lane, 1, K.CLASS_EV
        vf[K.F_POS, ev] = g.length[lane] - dist_m
        si[K.SI_EV_SLOT] = ev
        claim = np.zeros(1, dtype=np.int64)
        mov_state = np.full_like(core.mov_state, state)
        K._ev_claim(1, claim, vf, vi, si, g.length, g.kind, g.junction, g.conn, g.perm, g.movement, mov_state)
        return int(claim[0])

    near, far = K.CLAIM_DISTANCE - 5.0, K.CLAIM_DISTANCE + 5.0
    assert claim_from(usual, near, SIG_GREEN) == -1  # its usual path at green: nothing to claim
    assert claim_from(usual, near, SIG_RED) == g.conn[usual, 1]
    # ambulance-only: it crosses its own approach's flows, which hold for it even at green
    assert claim_from(ev_only, near, SIG_GREEN) == g.conn[ev_only, 1]
    assert claim_from(ev_only, far, SIG_GREEN) == -1


def _priority_crossroads():
    """Return the lane graph of a priority crossroads of two-lane roads: N and S have the right of way."""
    from dataclasses import replace

    from evcorridor.network.build import build_network
    from evcorridor.network.spec import ArmSpec, JunctionSpec, NetworkSpec

    road = ArmSpec(2, 2, -1, 150.0, 100.0)
    major = replace(road, priority=True)
    jn = JunctionSpec(0.0, 0.0, (major, road, major, road), control="priority")
    return build_network(NetworkSpec((jn,), 13.9, 3.0, 1.3, 3)).graph


def test_a_driver_does_not_cut_in_on_one_giving_way_who_has_gone() -> None:
    from evcorridor.sim.core import CoreSettings, TrafficCore
    from evcorridor.sim.params import PRESETS

    g = _priority_crossroads()
    core = TrafficCore(g, PRESETS["urban"], CoreSettings())
    # a priority path ct, and one giving way to it, q, from approach lane src (the core's lists of who gives way to
    # whom, the other way round: graph.yield_ptr / yield_idx)
    q = int(next(c for c in np.flatnonzero(g.give_way) if g.yield_ptr[c + 1] > g.yield_ptr[c]))
    ct = int(g.yield_idx[g.yield_ptr[q]])
    yields = {(int(c), int(x)) for c in range(len(g.kind)) for x in g.yield_idx[g.yield_ptr[c] : g.yield_ptr[c + 1]]}
    yielded = {
        (int(x), int(c))
        for c in range(len(g.kind))
        for x in core.yielded_idx[core.yielded_ptr[c] : core.yielded_ptr[c + 1]]
    }
    assert yielded == yields and (q, ct) in yields
    src = int(g.source[q])
    vf, vi = np.zeros((K.NF, 1)), np.zeros((K.NI, 1), dtype=np.int64)
    vi[K.I_TURN, 0] = next(t for t in range(3) if g.conn[src, t] == q)
    order, lane_start, lane_n = np.zeros(1, dtype=np.int64), np.zeros_like(g.kind), np.zeros_like(g.kind)
    occ, mov_yield = np.zeros(len(g.kind), dtype=np.int64), np.zeros(int(g.movement_start[-1]), dtype=bool)

    def cuts_in() -> bool:
        return bool(
            K._cuts_in(
                ct, 0.2, core.params, vf, vi, order, lane_start, lane_n, occ, core.yielded_ptr, core.yielded_idx,
                g.give_way, mov_yield, g.movement, g.source, g.conn, g.conn_wide, g.length,
            )
        )  # fmt: skip

    assert not cuts_in()  # nobody giving way about
    occ[q] = 1
    assert cuts_in()  # one on its way through the path that yields
    occ[q] = 0
    lane_n[src] = 1  # one first at src's line, bound for q
    vf[K.F_SPEED, 0], vf[K.F_POS, 0] = 8.0, g.length[src] - 3.0  # 3 m before it at 8 m/s: it can no longer stop
    assert cuts_in()
    vf[K.F_POS, 0] = g.length[src] - 60.0  # 60 m before it: it can stop for the new priority car
    assert not cuts_in()


def test_priority_junctions_have_wide_paths_for_an_open_emergency_lane_a_roundabout_none() -> None:
    g = _priority_crossroads()
    connectors = g.kind == KIND_CONNECTOR
    assert (g.conn_wide[g.conn[:, 0] >= 0] >= 0).any()  # (into lane 1 of the road after, lane 0 being closed)
    assert connectors.sum() > (g.conn >= 0).sum()
    env = gym.make("EVCorridor/Roundabout-v3")
    assert (env.unwrapped.network.graph.conn_wide < 0).all()
