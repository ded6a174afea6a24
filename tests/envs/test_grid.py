"""Grid-v2: rerouting the ambulance around a block, rerouting traffic off its path, safety.

Default grid: 3 x 3 junctions (``j = row * 3 + col``), approach ``j * 4 + arm`` (arms
N, E, S, W = 0..3), turns 0 L, 1 T, 2 R. The ambulance enters at junction 0's W arm
(approach 3) and leaves by junction 8's E arm; its first plan is 0 T -> 1 R -> 4 T -> 7 L
-> 8 T, and turning right at junction 0 instead (0 R -> 3 -> 6 -> 7 -> 8) is just as
short at free flow.
"""

from __future__ import annotations

import itertools

import gymnasium as gym
import numpy as np
import pytest

import evcorridor  # noqa: F401  (registers the env ids)
from evcorridor.envs.network_env import KEEP_PLAN
from evcorridor.network.lane_graph import KIND_APPROACH
from evcorridor.scenario.config import APPROACHES, ConfigError, GridConfig
from evcorridor.sim import kernel as K
from evcorridor.sim.routing import cost_to_go

ENV_ID = "EVCorridor/Grid-v2"
ENTRY = 0 * 4 + 3  # junction 0, arm W: where the ambulance enters
BLOCKED = 1 * 4 + 3  # junction 1, arm W: the link 0 -> 1 on its first plan
NS_THROUGH = 0
RIGHT = 2
PREEMPT, REROUTE_EV, REROUTE_TRAFFIC = 2, 6, 7


def make(**config):
    return gym.make(ENV_ID, config=config)


def actuated_phases(u) -> np.ndarray:
    """What the default actuated timing would request now at every junction."""
    u.request_actuated_timing(np.ones(u.n_junctions, dtype=bool))
    return u.core.sig_i[:, K.G_REQ].copy()


# ----------------------------------------------------------------------------- rerouting the ambulance

BLOCK_CONFIG = {"warmup_s": 0.0, "ev_entry_time_s": (20.0, 40.0), "horizon_s": 240.0}
BLOCK_SEEDS = range(4)


def block_link(u) -> None:
    """A standing queue of 8 vehicles in every lane of the link 0 -> 1, up to its stop line.

    The vehicles never move (a held red cannot discharge them: parked cars), so the
    ambulance cannot get through on that link whatever it does. Placed on the empty
    network right after reset (warm-up 0) so they overlap nobody.
    """
    g = u.network.graph
    for ln in g.approach_lanes[BLOCKED]:
        u.core.park(int(ln), g.length[ln] - 1.5 - 7.0 * np.arange(8))


TURN_OVERSPEED_CREDIT_S = 0.1  # measured 2026-12-15: at most 0.05 s in a step (seed 2, a right turn at 5.7 vs 5.2 m/s)


def run_raw(seed: int, divert: bool) -> dict:
    """Raw mode: actuated timing, the ambulance's next junction preempted for it, and
    junction 1 held red for its W arm."""
    env = make(action_mode="raw", **BLOCK_CONFIG)
    u = env.unwrapped
    env.reset(seed=seed)
    block_link(u)
    em = np.zeros(len(u.emergency_lane_sites), dtype=np.int64)
    while True:
        phases = actuated_phases(u)
        turn = u.ev_planned_turn()  # what "stay" sends
        idx = u.core.ev_junctions_passed()
        if divert and idx < len(u.ev_plan) and u.ev_plan[idx][0] == ENTRY:
            turn = RIGHT  # at junction 0: away from the blocked link
        if idx < len(u.ev_plan):
            approach = u.ev_plan[idx][0]
            phases[u.network.graph.approach_junction[approach]] = u.network.graph.serving_phase(approach, turn)
        phases[1] = NS_THROUGH
        _, _, _, truncated, info = env.step(np.concatenate([phases, em, [turn, 0]]))
        # time lost this step; slightly negative only where it enters a turn a little above the turn's
        # speed (its braking curve starts once it needs b / 2), which the accounting credits exactly
        assert info["rewards"]["ev_delay"] >= -TURN_OVERSPEED_CREDIT_S
        if truncated:
            return info["metrics"]


def run_operator(seed: int, divert: bool) -> dict:
    """Operator mode: preempt (2) every step; reroute (6) once, when the ambulance is first detected."""
    env = make(**BLOCK_CONFIG)
    u = env.unwrapped
    obs, _ = env.reset(seed=seed)
    block_link(u)
    rerouted = False
    while True:
        action = PREEMPT
        if divert and not rerouted and u.decode(obs)["ev_detected"][ENTRY] > 0.5:
            action, rerouted = REROUTE_EV, True
        obs, _, _, truncated, info = env.step(action)
        if truncated:
            assert rerouted or not divert, "the ambulance was never detected on its entry approach"
            return info["metrics"]


@pytest.mark.parametrize("runner", [run_raw, run_operator], ids=["raw_ev_next_turn", "operator_action_6"])
def test_rerouting_around_a_blocked_link_is_faster(runner):
    stay = [runner(s, divert=False) for s in BLOCK_SEEDS]
    divert = [runner(s, divert=True) for s in BLOCK_SEEDS]
    t_stay = np.array([m["ev_response_time_s"] for m in stay])
    t_divert = np.array([m["ev_response_time_s"] for m in divert])
    print(f"{runner.__name__}: reroute {t_divert.mean():.1f} s, stay {t_stay.mean():.1f} s (censored at the horizon)")
    for m in stay:
        # it never gets past the block: stuck on the link 0 -> 1
        assert not m["ev_completed"] and m["ev_path"] == [0], m["ev_path"]
    for m in divert:
        assert m["ev_completed"], m
        assert 1 not in m["ev_path"] and m["ev_path"][0] == 0 and m["ev_path"][-1] == 8, m["ev_path"]
        assert m["collisions"] == 0 and m["red_violations"] == 0
    assert np.all(t_divert < t_stay - 10.0), (t_divert, t_stay)
    assert t_divert.mean() < t_stay.mean() - 40.0


def test_reroute_ev_replans_the_route_the_core_follows():
    env = make(**BLOCK_CONFIG)
    u = env.unwrapped
    env.reset(seed=0)
    assert u.ev_plan[0] == (ENTRY, 1)
    env.step(REROUTE_EV)  # before dispatch: re-plans from the entry
    assert u.ev_plan[0] == (ENTRY, RIGHT)
    turns = [t for _, t in u.ev_plan]
    assert u.core.ev_route[: len(turns)].tolist() == turns
    assert u.core.si[K.SI_EV_TURN] == RIGHT
    # the new plan is a path: each hop leads to the next approach, the last to the destination
    g = u.network.graph
    for (a, t), (b, _) in zip(u.ev_plan[:-1], u.ev_plan[1:], strict=True):
        assert g.next_approach[a, t] == b
    a, t = u.ev_plan[-1]
    assert g.exit_index[a, t] == u.ev_destination_exit


# ----------------------------------------------------------------------------- rerouting traffic


def _path_vehicles(u, approaches) -> dict[int, tuple[int, int, int, float]]:
    """Ordinary vehicles on ``approaches``: slot -> (approach, route index, turn, distance to the line)."""
    core, g = u.core, u.network.graph
    vi, vf = core.vi, core.vf
    out = {}
    for s in np.flatnonzero((vi[K.I_ALIVE] == 1) & (vi[K.I_CLASS] == K.CLASS_CAR)):
        ln = vi[K.I_LANE, s]
        if g.kind[ln] == KIND_APPROACH and g.approach[ln] in approaches:
            out[int(s)] = (
                int(g.approach[ln]),
                int(vi[K.I_RIDX, s]),
                int(vi[K.I_TURN, s]),
                g.length[ln] - vf[K.F_POS, s],
            )
    return out


def test_reroute_traffic_turns_vehicles_ahead_off_the_path():
    # perfect sensing: the operator knows exactly where the ambulance is, so "ahead of it" is exact
    min_dist = 50.0
    checked = n_rerouted = n_kept = 0
    for seed in range(15):
        env = make(sensing="perfect", demand_vph=(450.0,), ev_entry_time_s=(5.0, 10.0), horizon_s=120.0)
        u = env.unwrapped
        _, info = env.reset(seed=seed)
        for _ in range(120):
            truth_site, truth_dist = info["truth"]["ev_approach"], info["truth"]["ev_distance_m"]
            hops = u.ev_next_hops(2)
            if truth_site < 0 or not hops or hops[0][0] != truth_site:
                *_, info = env.step(0)
                continue
            avoid = dict(hops)
            before = _path_vehicles(u, avoid)

            def eligible(a, d, turn, avoid=avoid, own=truth_site, ev_dist=truth_dist):
                return turn == avoid[a] and d >= min_dist and (a != own or d < ev_dist)

            want = {s for s, (a, _, t, d) in before.items() if eligible(a, d, t)}
            near = {s for s, (a, _, t, d) in before.items() if t == avoid[a] and d < min_dist}
            if not want or not near:
                *_, info = env.step(0)
                continue
            route_before = {s: u.core.vr[:, s].copy() for s in before}
            n_rerouted += len(want)
            n_kept += len(near)
            env.step(REROUTE_TRAFFIC)
            vi = u.core.vi
            for s, (a, r, t, d) in before.items():
                if vi[K.I_ALIVE, s] == 0 or vi[K.I_RIDX, s] != r:
                    assert s not in want, "a rerouted vehicle cannot have crossed its line within a second"
                    continue  # crossed its stop line during the step (close to it: never rerouted)
                if s in want:
                    assert vi[K.I_TURN, s] != avoid[a], f"vehicle {s} still takes the ambulance's turn at {a}"
                    assert u.core.vr[r, s] == vi[K.I_TURN, s]
                    b = u.network.graph.next_approach[a, vi[K.I_TURN, s]]
                    if b >= 0:  # the rest of its route is redrawn from b on: turns are valid codes
                        assert set(u.core.vr[r + 1 :, s].tolist()) <= {0, 1, 2}
                else:
                    assert vi[K.I_TURN, s] == t, f"vehicle {s} ({d:.0f} m from its line) was rerouted"
                    np.testing.assert_array_equal(u.core.vr[:, s], route_before[s])
            after = _path_vehicles(u, avoid)
            still = [s for s, (a, r, t, d) in after.items() if s in want and t == avoid[a] and r == before[s][1]]
            assert not still
            checked += 1
            break
        if checked >= 4 and n_rerouted >= 6:
            break
    print(
        f"reroute traffic: {n_rerouted} vehicles turned off the path, {n_kept} within {min_dist:.0f} m kept their turn"
    )
    assert checked >= 3 and n_rerouted >= 5, (
        "too few situations with vehicles ahead of the ambulance near and far from the line"
    )


# ----------------------------------------------------------------------------- safety


def check_core_invariants(core) -> None:
    vi, vf = core.vi, core.vf
    alive = np.flatnonzero(vi[K.I_ALIVE] == 1)
    lane, pos, length = vi[K.I_LANE, alive], vf[K.F_POS, alive], vf[K.F_LEN, alive]
    assert np.all(np.isfinite(pos)) and np.all(np.isfinite(vf[K.F_SPEED, alive]))
    assert np.all(pos >= 0.0) and np.all(pos <= core.graph.length[lane] + 1e-6)
    order = np.lexsort((pos, lane))
    lane, pos, length = lane[order], pos[order], length[order]
    overlap = (lane[1:] == lane[:-1]) & (pos[1:] - length[1:] < pos[:-1] - 1e-6)
    assert not overlap.any(), f"vehicles overlap on lanes {np.unique(lane[1:][overlap]).tolist()}"
    assert core.si[K.SI_COLLISIONS] == 0
    assert core.si[K.SI_RED_VIOLATIONS] == 0
    assert core.si[K.SI_ENTERED] == core.n_vehicles + core.si[K.SI_EXITED], "a vehicle appeared or vanished"
    ev_entered = int(core.si[K.SI_EV_STATE] in (K.EV_IN_NETWORK, K.EV_DONE))
    assert core.si[K.SI_ENTERED] == core.arr_ptr.sum() + ev_entered


@pytest.mark.parametrize("mode", ["operator", "raw"])
@pytest.mark.parametrize("seed", range(3))
def test_random_actions_are_safe(mode, seed):
    env = make(action_mode=mode, horizon_s=150.0, warmup_s=60.0, ev_entry_time_s=(0.0, 30.0))
    env.action_space.seed(seed)
    env.reset(seed=seed)
    core = env.unwrapped.core
    check_core_invariants(core)
    while True:
        _, reward, _, truncated, info = env.step(env.action_space.sample())
        assert np.isfinite(reward)
        check_core_invariants(core)
        if truncated:
            break
    m = info["metrics"]
    assert m["collisions"] == 0 and m["red_violations"] == 0
    assert m["vehicles_served"] > 100 and m["throughput_vph"] > 0


@pytest.mark.parametrize(("rows", "cols"), [(1, 3), (2, 2)])
def test_config_reachability_agrees_with_routing(rows: int, cols: int) -> None:
    # GridConfig refuses an ambulance trip the network cannot route; check it against the env's own cost-to-go
    env = gym.make("EVCorridor/Grid-v2", config={"rows": rows, "cols": cols}).unwrapped
    g = env.network.graph
    arms = [(j, a) for j in range(rows * cols) for a in range(4) if env.network.neighbour(j, a) < 0]
    for (j0, a0), (j1, a1) in itertools.product(arms, arms):
        entry = g.entry_approach[int(np.flatnonzero(g.entry_approach == j0 * 4 + a0)[0])]
        exit_ = int(np.flatnonzero((g.exit_junction_arm[:, 0] == j1) & (g.exit_junction_arm[:, 1] == a1))[0])
        routable = bool(np.isfinite(cost_to_go(g, exit_)[entry]))
        trip = {"ev_origin": (j0, APPROACHES[a0]), "ev_destination": (j1, APPROACHES[a1])}
        if routable:
            GridConfig.from_dict({"rows": rows, "cols": cols, **trip})
        else:
            with pytest.raises(ConfigError, match="cannot reach that exit"):
                GridConfig.from_dict({"rows": rows, "cols": cols, **trip})


def test_raw_keep_plan_leaves_the_ambulance_path_alone() -> None:
    env = make(action_mode="raw")
    u = env.unwrapped
    env.reset(seed=2)
    env.action_space.seed(2)
    plan = u.ev_plan
    for _ in range(120):
        action = env.action_space.sample()
        action[-2:] = (KEEP_PLAN, 0)
        env.step(action)
    assert u.ev_plan == plan
    assert env.action_space.nvec[-2] == KEEP_PLAN + 1
