"""Roundabout-v3: the ring of give-way junctions, its routes, its entries' capacity, and the arrivals it shares
with Intersection-v2."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import evcorridor  # noqa: F401 (registers the ids)
from evcorridor.errors import ConfigError
from evcorridor.evaluation.entry_capacity import LAYOUTS, entry_check, entry_table
from evcorridor.network.build import build_network
from evcorridor.network.lane_graph import PERM_NORMAL
from evcorridor.network.roundabout import roundabout_routes, roundabout_spec
from evcorridor.safety.checker import SafetyMonitor
from evcorridor.scenario.config import APPROACHES, RoundaboutConfig
from evcorridor.sim import kernel as K

ROUNDABOUT = "EVCorridor/Roundabout-v3"


def _graph(**cfg):
    return build_network(roundabout_spec(RoundaboutConfig(**cfg), 13.9)).graph


def test_ring_of_give_way_nodes():
    g = _graph()
    assert g.junction_give_way.all() and g.n_junctions == 4
    # every node: the entry gives way to the ring's through path, where the two meet inside the box
    for j in range(4):
        entry = g.approach_at(j, j)
        c = int(g.conn[g.approach_lanes[entry, 0], 2])
        assert g.give_way[c]
        ring = g.approach_at(j, (j + 1) % 4)
        through = int(g.conn[g.approach_lanes[ring, 0], 1])
        assert not g.give_way[through]
        assert g.yield_idx[g.yield_ptr[c] : g.yield_ptr[c + 1]].tolist() == [through]
        assert 0 < g.yield_at_m[g.yield_ptr[c]] < g.length[through]
        assert g.next[c] == g.next[through]  # a merge: car following orders it (both ways)
        assert through in g.merge_idx[g.merge_ptr[c] : g.merge_ptr[c + 1]]
    # (only once on its path: the roundabout's rule, unlike a priority junction's merge_ahead)
    assert not g.merge_ahead.any()


@pytest.mark.parametrize("turn, quarters", [(0, 3), (1, 2), (2, 1)])
def test_routes_leave_where_the_intersection_turn_would(turn, quarters):
    g = _graph()
    table = roundabout_routes(g)
    for e, a in enumerate(g.entry_approach):
        arm = int(g.approach_arm[a])
        nodes = 0
        for t in table[e, turn]:
            nodes += 1
            if g.next_approach[a, t] < 0:
                break
            a = int(g.next_approach[a, t])
        assert nodes == quarters + 1  # entered at one node, left at the node ``quarters`` quarter arcs on
        exit_arm = int(g.exit_junction_arm[g.exit_index[a, t], 1])
        assert exit_arm == (arm + (1, 2, 3)[turn]) % 4  # left leaves by the arm to the driver's left, ...


def test_same_seed_same_arrivals_and_ambulance_as_intersection():
    demand = {"demand_vph": (700.0, 500.0, 800.0, 400.0), "horizon_s": 60, "ev_turn": "random"}
    inter = gym.make("EVCorridor/Intersection-v2", config=demand).unwrapped
    rb = gym.make(ROUNDABOUT, config=demand).unwrapped
    for seed in (0, 7):
        inter.reset(seed=seed)
        rb.reset(seed=seed)
        a, b = inter.core.arrivals, rb.core.arrivals
        g = rb.network.graph
        arms = g.approach_arm[g.entry_approach]  # roundabout entry e is the intersection's approach arms[e]
        np.testing.assert_array_equal(b.count, a.count[arms])
        np.testing.assert_array_equal(b.time, a.time[arms])
        np.testing.assert_array_equal(b.v0_factor, a.v0_factor[arms])
        table = roundabout_routes(g)
        for e, arm in enumerate(arms):
            k = a.count[arm]
            np.testing.assert_array_equal(b.route[e, :k], table[e, a.turn[arm, :k]])
        assert inter.core.sf[K.SF_EV_SPAWN] == rb.core.sf[K.SF_EV_SPAWN]
        entry = int(g.approach_arm[g.entry_approach[rb.core.si[K.SI_EV_APPROACH]]])
        assert APPROACHES[entry] == APPROACHES[int(inter.core.si[K.SI_EV_APPROACH])]


def test_two_lanes_spiral_and_lane_choice_by_route():
    g = _graph(lanes=2)
    for j in range(4):
        ring = g.approach_at(j, (j + 1) % 4)
        inner, outer = g.approach_lanes[ring, :2]
        assert g.perm[g.conn[inner, 1]] == PERM_NORMAL and g.perm[g.conn[outer, 1]] != PERM_NORMAL  # outer leaves
        assert g.perm[g.conn[outer, 2]] == PERM_NORMAL and g.perm[g.conn[inner, 2]] == PERM_NORMAL
        entry = g.approach_at(j, j)
        inner_in, outer_in = (int(g.conn[ln, 2]) for ln in g.approach_lanes[entry, :2])
        assert g.next_serves[inner_in, 1] and not g.next_serves[outer_in, 1]  # going on round: the inner lane
    env = gym.make(ROUNDABOUT, config={"lanes": 2, "horizon_s": 300, "demand_vph": (800.0, 600.0, 800.0, 600.0)})
    env.reset(seed=3)
    core = env.unwrapped.core
    outer_ring = [int(g.approach_lanes[g.approach_at(j, (j + 1) % 4), 1]) for j in range(4)]
    outer_round = [int(g.conn[ln, 1]) for ln in outer_ring]  # the ambulance's own path
    entered = leaving = 0
    prev = core.vi[K.I_LANE].copy()
    for _ in range(300):
        env.step(0)
        cars = (core.vi[K.I_ALIVE] == 1) & (core.vi[K.I_CLASS] == K.CLASS_CAR)
        assert not (cars & np.isin(core.vi[K.I_LANE], outer_round)).any()  # no car goes on round from the outer lane
        came = np.flatnonzero(cars & np.isin(core.vi[K.I_LANE], outer_ring) & ~np.isin(prev, outer_ring))
        entered += came.size
        leaving += int((core.vi[K.I_TURN, came] == 2).sum())
        prev = core.vi[K.I_LANE].copy()
    # the cars coming into the outer lane leave at the next arm, but for the odd one that made way for the
    # ambulance into the outer entry lane and found no gap back (it changes lanes on the ring, or leaves there)
    assert entered > 50 and leaving >= 0.95 * entered, (leaving, entered)
    check_env(gym.make(ROUNDABOUT, config={"lanes": 2, "horizon_s": 30}).unwrapped, skip_render_check=True)


def test_lane_change_on_the_ring_keeps_the_share_of_the_way():
    # the ring's two lanes are arcs of different lengths: a lane change keeps the share of the arc driven (it
    # once kept the metres, which put a car from the outer lane past the shorter inner lane's line)
    env = gym.make(ROUNDABOUT, config={"lanes": 2, "horizon_s": 300, "demand_vph": (900.0, 700.0, 900.0, 700.0)})
    env.reset(seed=53)
    g, core = env.unwrapped.network.graph, env.unwrapped.core
    ring = [g.approach_lanes[g.approach_at(j, (j + 1) % 4), :2] for j in range(4)]
    pairs = {(int(a), int(b)) for a, b in ring} | {(int(b), int(a)) for a, b in ring}
    assert all(g.length[a] != g.length[b] for a, b in pairs)

    class Changes:
        n = 0

        def before_substep(self, c):
            self.lane, self.pos = c.vi[K.I_LANE].copy(), c.vf[K.F_POS].copy()

        def after_substep(self, c):
            alive = c.vi[K.I_ALIVE] == 1
            for s in np.flatnonzero(alive & (c.vi[K.I_LANE] != self.lane)):
                a, b = int(self.lane[s]), int(c.vi[K.I_LANE, s])
                if (a, b) in pairs:
                    self.n += 1
                    moved = c.vf[K.F_SPEED, s] * env.unwrapped.core.settings.dt + 1e-9
                    assert abs(c.vf[K.F_POS, s] - self.pos[s] * g.length[b] / g.length[a]) <= moved
                    assert c.vf[K.F_POS, s] < g.length[b]

        def after_second(self, c):
            pass

    changes = Changes()
    core.attach_monitor(changes)
    for _ in range(300):
        env.step(0)
    assert changes.n > 5


def test_nothing_to_command():
    env = gym.make(ROUNDABOUT, config={"horizon_s": 30})
    assert env.action_space == gym.spaces.Discrete(1)
    raw = gym.make(ROUNDABOUT, config={"horizon_s": 30, "action_mode": "raw"})
    assert raw.action_space == gym.spaces.MultiDiscrete([1, 1, 1, 1])
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(1)
    with pytest.raises(ConfigError, match="phases"):
        gym.make(ROUNDABOUT, config={"phases": [["NT"]]})


def test_checker_catches_an_entry_inside_the_critical_headway():
    # drivers accepting 2 s lags, judged against the 4.98 s the checker is told: it must find them
    env = gym.make(ROUNDABOUT, config={"critical_headway_s": 2.0, "horizon_s": 120, "demand_vph": (1500.0,) * 4})
    env.reset(seed=0)
    monitor = SafetyMonitor.for_env(env)
    monitor.critical_gap_s = 4.98
    monitor.start(env.unwrapped.core)
    for _ in range(120):
        env.step(0)
    report = monitor.finish(env.unwrapped.core)
    assert report.counts["failed_to_give_way"] > 0, report.summary()


# HCM 6th ed.'s roundabout entry capacity, measured as evcorridor.evaluation.entry_capacity describes. The
# tolerance, 25%: HCM's curves are fits to field data that scatter about this much around them (HCM asks for local
# calibration of A and B; its 2010 edition's one-lane A was 1,130 against the 6th's 1,380, 18% less), and the
# model's follow-up headway comes out of the car-following model (2.8-2.9 s against HCM's 2.54-2.61 s: 0.90 of
# HCM's capacity at no circulating flow by itself).
HCM_TOLERANCE = 0.25


def _check_against_hcm(lanes: int) -> None:
    """Assert the entry capacity of a ``lanes``-lane ring against HCM (3 seeds of 1,200 s per point): on its curve
    with the circulating traffic from unsaturated entries (E, S and W at 0-450 veh/h), on the gaps it assumes
    at every circulating flow (also with E alone at 300-1,200 veh/h, up to its capacity); falling as the
    circulating flow grows."""
    curve = [entry_check(lanes, "all", q) for q in LAYOUTS["all"]]
    gaps = curve + [entry_check(lanes, "one", q) for q in LAYOUTS["one"]]
    table = entry_table(gaps)
    assert all(abs(r.entry_vph / r.hcm_curve_vph - 1.0) < HCM_TOLERANCE for r in curve), table
    assert all(abs(r.entry_vph / r.hcm_gaps_vph - 1.0) < HCM_TOLERANCE for r in gaps), table
    for rows in (curve, gaps[len(curve) :]):
        assert all(np.diff([r.circulating_vph for r in rows]) > 0) and all(np.diff([r.entry_vph for r in rows]) < 0)
    assert gaps[-1].circulating_vph > 1000.0, table


@pytest.mark.slow
def test_entry_capacity_against_hcm():
    # measured (README): on the curve 0.90 / 0.88 / 0.85 / 0.82 at v_c 2 / 133 / 268 / 405 veh/h; on the gaps
    # 0.80-0.90 up to v_c 1,134 (where the curve, 434 veh/h, no longer applies: HCM's own drivers get 79)
    _check_against_hcm(1)


@pytest.mark.slow
def test_two_lane_entry_capacity_against_hcm():
    # the inner entry lane against HCM's two-lane entry, one circulating lane (the spiral: the outer ring lane
    # leaves before the entry); measured: on the curve 0.90 / 0.88 / 0.86 / 0.79 at v_c 2 / 132 / 268 / 397
    # veh/h; on the gaps 0.75-0.90 up to v_c 1,138
    _check_against_hcm(2)
