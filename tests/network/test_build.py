"""The network as data: a spec's consistency rules, and what the one builder makes of T-junctions, lane
counts that differ by road and per-junction phase plans."""

from __future__ import annotations

import numpy as np
import pytest

from evcorridor.errors import ConfigError
from evcorridor.network.arterial import arterial_spec
from evcorridor.network.build import build_network, default_phases, lane_shift, permitted_lanes
from evcorridor.network.lane_graph import KIND_CONNECTOR, PERM_EV, PERM_NORMAL
from evcorridor.network.spec import ArmSpec, JunctionSpec, NetworkSpec, movement_code, movement_name
from evcorridor.scenario.config import ArterialConfig

N, E, S, W = range(4)


def _boundary(lanes_in: int, lanes_out: int | None = None) -> ArmSpec:
    return ArmSpec(lanes_in, lanes_in if lanes_out is None else lanes_out, -1, 150.0, 100.0)


def _spec(*junctions: JunctionSpec) -> NetworkSpec:
    return NetworkSpec(junctions, 13.9, 3.0, 1.3, len(junctions) + 2)


def _tee(lanes: int = 3, stem: int = 2, phases: tuple = ()) -> NetworkSpec:
    # a T: the major road W-E, the stem to the S
    arms = (None, _boundary(lanes), _boundary(stem), _boundary(lanes))
    return _spec(JunctionSpec(0.0, 0.0, arms, phases))


def test_spec_rules_name_the_inconsistency() -> None:
    two_arms = (None, _boundary(3), None, _boundary(3))
    with pytest.raises(ConfigError, match="junction 0 has 2 arms"):
        build_network(_spec(JunctionSpec(0.0, 0.0, two_arms)))
    a = JunctionSpec(0.0, 0.0, (_boundary(2), ArmSpec(3, 3, 1), _boundary(2), _boundary(3)))
    b = JunctionSpec(300.0, 0.0, (_boundary(2), _boundary(3), _boundary(2), ArmSpec(2, 3, 0)))
    with pytest.raises(ConfigError, match="junction 0 arm E: lane counts disagree with junction 1"):
        build_network(_spec(a, b))
    crooked = JunctionSpec(300.0, 40.0, (_boundary(2), _boundary(3), _boundary(2), ArmSpec(3, 3, 0)))
    with pytest.raises(ConfigError, match="does not lie along that arm .between compass arms a road is straight"):
        build_network(_spec(a, crooked))
    with pytest.raises(ConfigError, match="needs positive entry and exit lengths"):
        build_network(_spec(JunctionSpec(0.0, 0.0, (ArmSpec(2, 2), _boundary(2), _boundary(2), _boundary(2)))))
    with pytest.raises(ConfigError, match="unknown movement 'NX'"):
        movement_code("NX")


def test_a_t_junction_has_its_six_movements_and_no_others() -> None:
    net = build_network(_tee())
    g = net.graph
    assert g.n_approaches == 3 and list(g.approach_arm) == [E, S, W]
    assert int(g.movement_start[-1]) == 6  # E: L (into S), T; S: L, R; W: T, R (into S)
    east, stem, west = range(3)
    assert g.approach_movement[east].tolist()[2] == -1  # E has no right turn (it would enter N)
    assert g.approach_movement[stem].tolist()[1] == -1  # the stem has no through movement
    assert g.approach_movement[west].tolist()[0] == -1
    for a, missing in ((east, 2), (stem, 1), (west, 0)):
        lanes = g.approach_lanes[a, : g.approach_n[a]]
        assert (g.conn[lanes, missing] == -1).all()
        assert g.next_approach[a, missing] == -1 and g.exit_index[a, missing] == -1
    assert net.phase_plans[0] == (("ET", "WT", "WR"), ("EL",), ("SL", "SR"))


def test_permitted_lanes_follow_the_turns_an_approach_has() -> None:
    assert permitted_lanes(3, 1) == (1, 2) and permitted_lanes(2, 1) == (0, 1)  # a four-arm approach, as ever
    assert permitted_lanes(2, 0, (0, 2)) == (0,) and permitted_lanes(2, 2, (0, 2)) == (1,)  # a stem splits
    assert permitted_lanes(3, 0, (0, 2)) == (0,) and permitted_lanes(3, 2, (0, 2)) == (1, 2)  # every lane serves
    assert permitted_lanes(3, 1, (1, 2)) == (0, 1, 2)  # no left turn: every lane carries through traffic
    assert permitted_lanes(3, 0, (1, 2)) == ()


def test_an_arm_may_state_its_lanes_turns_and_its_speed_limit() -> None:
    from dataclasses import replace

    # W: a left-only median lane and a through+right curb lane (the rule would give the median lane through too),
    # at 60% of the network's limit
    west = replace(_boundary(2), lane_turns=((0,), (1, 2)), speed_in_share=0.6)
    g = build_network(_spec(JunctionSpec(0.0, 0.0, (_boundary(2), _boundary(2), _boundary(2), west)))).graph
    lanes = g.approach_lanes[g.approach_at(0, W), :2]
    ordinary = [{t for t in range(3) if g.perm[g.conn[ln, t]] == PERM_NORMAL} for ln in lanes]
    assert ordinary == [{0}, {1, 2}]
    np.testing.assert_allclose(g.speed[lanes], 0.6 * 13.9)
    assert not g.junction_room_by_length.any()  # (room behind a standing last car: the built-in rule)
    assert g.speed[g.conn[lanes[1], 1]] == pytest.approx(0.6 * 13.9)  # its through path: the lower of the two
    east = g.approach_lanes[g.approach_at(0, E), :2]
    assert [{t for t in range(3) if g.perm[g.conn[ln, t]] == PERM_NORMAL} for ln in east] == [{0, 1}, {1, 2}]
    bad = {
        "lane_turns lists 1 lanes; the arm has 2": ((0, 1, 2),),
        "lane 1 serves turns \\(\\)": ((0, 1, 2), ()),
        "no lane serves \\['right'\\]": ((0,), (1,)),
    }
    for message, lane_turns in bad.items():
        arm = replace(_boundary(2), lane_turns=lane_turns)
        with pytest.raises(ConfigError, match=f"junction 0 arm W: {message}"):
            build_network(_spec(JunctionSpec(0.0, 0.0, (_boundary(2), _boundary(2), _boundary(2), arm))))
    with pytest.raises(ConfigError, match="junction 0 arm W: speed shares must be in"):
        build_network(
            _spec(JunctionSpec(0.0, 0.0, (_boundary(2), _boundary(2), _boundary(2), replace(west, speed_in_share=1.5))))
        )


def test_a_turn_an_arm_does_not_have_has_no_path() -> None:
    from dataclasses import replace

    # W without its left turn (an imported junction whose file has no way for it): no movement, no path
    west = replace(_boundary(2), no_turns=(0,))
    jn = JunctionSpec(0.0, 0.0, (_boundary(2), _boundary(2), _boundary(2), west))
    assert jn.turns(W) == (1, 2) and (W, 0) not in jn.movements()
    g = build_network(_spec(jn)).graph
    lanes = g.approach_lanes[g.approach_at(0, W), :2]
    assert (g.conn[lanes, 0] == -1).all() and (g.conn[lanes, 1:] >= 0).all()
    assert g.approach_movement[g.approach_at(0, W)].tolist()[0] == -1
    for no_turns, message in (
        ((3,), "no_turns \\(3,\\) must be turns"),
        ((0, 1, 2), "its 2 arriving lanes lead nowhere"),
    ):
        arms = (_boundary(2), _boundary(2), _boundary(2), replace(west, no_turns=no_turns))
        with pytest.raises(ConfigError, match=f"junction 0 arm W: {message}"):
            build_network(_spec(JunctionSpec(0.0, 0.0, arms)))


def test_a_dropped_lane_ends_at_the_median() -> None:
    # the W approach has 4 lanes (a left-turn bay), the road it enters E 3: its through lanes 1-3 go on
    # into lanes 0-2; left from lane 0 into the N road's median lane, right from the curb into the S road's curb
    arms = (_boundary(2), _boundary(3, 3), _boundary(2), _boundary(4, 4))
    net = build_network(_spec(JunctionSpec(0.0, 0.0, arms)))
    g = net.graph
    west = g.approach_at(0, W)
    lanes = g.approach_lanes[west, : g.approach_n[west]]
    east_exit = g.exit_lanes[g.exit_at(0, E)]
    north_exit = g.exit_lanes[g.exit_at(0, N)]
    south_exit = g.exit_lanes[g.exit_at(0, S)]
    assert [int(np.flatnonzero(east_exit == g.next[g.conn[ln, 1]])[0]) for ln in lanes] == [0, 0, 1, 2]
    assert g.perm[g.conn[lanes[0], 1]] == PERM_EV  # the bay's through path: ambulance only
    assert g.next[g.conn[lanes[0], 0]] == north_exit[0] and g.next[g.conn[lanes[3], 2]] == south_exit[1]
    # the two paths merging into lane 0 conflict (different lanes)
    assert g.conflict[g.conn[lanes[0], 1], g.conn[lanes[1], 1]]
    assert net.phase_plans[0] == (("NL", "NT", "NR"), ("EL", "ET", "ER"), ("SL", "ST", "SR"), ("WL", "WT", "WR"))


def test_through_lanes_beside_the_median_keep_apart_into_a_narrower_road() -> None:
    from dataclasses import replace

    # W: 4 lanes, through from the two beside the median, right from the two at the curb (ingolstadt7's road
    # into its light from the west); E, the road they enter, has 2: the median lanes line up with its two lanes
    # (dropping lanes at the median, both through lanes would share its lane 0 and leave lane 1 to the ambulance)
    west = replace(_boundary(4, 4), lane_turns=((1,), (1,), (2,), (2,)), no_turns=(0,))
    arms = (_boundary(2), _boundary(2, 2), _boundary(2), west)
    g = build_network(_spec(JunctionSpec(0.0, 0.0, arms))).graph
    lanes = g.approach_lanes[g.approach_at(0, W), :4]
    east_exit = g.exit_lanes[g.exit_at(0, E)]
    assert [int(np.flatnonzero(east_exit == g.next[g.conn[ln, 1]])[0]) for ln in lanes[:2]] == [0, 1]
    assert all(g.perm[g.conn[ln, 1]] == PERM_NORMAL for ln in lanes[:2])
    south_exit = g.exit_lanes[g.exit_at(0, S)]
    assert [int(np.flatnonzero(south_exit == g.next[g.conn[ln, 2]])[0]) for ln in lanes[2:]] == [0, 1]
    assert lane_shift(4, 2, 1, (1, 2)) == 1 and lane_shift(4, 2, 1, (0, 1)) == 0  # the nearest shift that does
    assert lane_shift(4, 3, 1, (1, 2, 3)) == 1 and lane_shift(3, 2, 1, (0, 1, 2)) == 1  # (the rule where it holds)


def test_an_offset_through_path_follows_its_lanes_where_the_network_asks() -> None:
    from dataclasses import replace

    from highway_env.road.lane import StraightLane

    # the E road leaves at a bearing of 70 deg, the W road arrives along 90 deg: with curved_through_paths (an
    # imported network) the through paths leave and join their lanes along the lanes' headings, as SUMO's
    # internal lanes do; without, a straight line between the two ends (the built-in networks' released shape)
    arms = (_boundary(1), replace(_boundary(2), heading_deg=70.0), _boundary(1), _boundary(2))
    spec = _spec(JunctionSpec(0.0, 0.0, arms))

    def kinks(net) -> list[tuple[float, float]]:  # (at the start, at the end) of each through path from W [deg]
        g = net.graph
        out = []
        for ln in g.approach_lanes[g.approach_at(0, W), :2]:
            path, into = net.lanes[int(g.conn[ln, 1])], net.lanes[int(g.next[g.conn[ln, 1]])]
            arrive = net.lanes[int(ln)].heading_at(net.lanes[int(ln)].length)
            ends = (path.heading_at(0.0) - arrive, path.heading_at(path.length) - into.heading_at(0.0))
            out.append(tuple(float(np.degrees(abs(np.angle(np.exp(1j * k))))) for k in ends))
        return out

    straight, curved = build_network(spec), build_network(replace(spec, curved_through_paths=True))
    assert all(isinstance(straight.lanes[int(c)], StraightLane) for c in straight.graph.conn[:, 1] if c >= 0)
    assert all(start > 2.0 or end > 2.0 for start, end in kinks(straight))
    assert all(start < 1.0 and end < 1.0 for start, end in kinks(curved))  # (its polyline's first and last segment)
    # a through path running straight on stays a line (N's one lane into S's)
    g = curved.graph
    assert isinstance(curved.lanes[int(g.conn[g.approach_lanes[g.approach_at(0, N), 0], 1])], StraightLane)


def test_junctions_keep_their_own_phase_plans() -> None:
    net = build_network(arterial_spec(ArterialConfig(), 13.9))
    g = net.graph
    assert [len(p) for p in net.phase_plans] == g.n_phases.tolist() == [4, 3, 4, 3, 4]
    with pytest.raises(ValueError, match="different phase plans"):
        _ = net.phases
    with pytest.raises(ValueError, match="different lane counts"):
        _ = net.n
    assert sorted(set(g.approach_n.tolist())) == [2, 3, 4]
    for j, plan in enumerate(net.phase_plans):
        served = {m for phase in plan for m in phase}
        movements = net.spec.junctions[j].movements()
        assert len(served) == len(movements)  # every movement has a phase
        for p, phase in enumerate(plan):
            for name in phase:
                assert g.phase_movements[j, p, movements.index(movement_code(name))]
    # ordinary traffic has a normal path for every movement it is sent on
    for a in range(g.n_approaches):
        for t in range(3):
            if g.approach_movement[a, t] >= 0:
                lanes = g.approach_lanes[a, : g.approach_n[a]]
                assert (g.perm[g.conn[lanes, t]] == PERM_NORMAL).any()


def test_a_phase_plan_with_a_movement_the_junction_lacks_is_refused() -> None:
    with pytest.raises(ConfigError, match="junction 0 has no movement ST"):
        build_network(_tee(phases=(("ST",), ("ET", "WT"))))
    with pytest.raises(ConfigError, match="conflicting movements"):
        build_network(_tee(phases=(("EL", "WT"), ("SL", "SR"))))


def test_default_plans_of_the_arterial_differ_by_junction() -> None:
    cfg = ArterialConfig()
    spec = arterial_spec(cfg, 13.9)
    # four-arm junction 2 has 4-lane W and 3-lane E approaches and 3-lane side streets: protected lefts
    assert default_phases(spec.junctions[2]) == (
        ("NT", "NR", "ST", "SR"),
        ("NL", "SL"),
        ("ET", "ER", "WT", "WR"),
        ("EL", "WL"),
    )
    assert default_phases(spec.junctions[0])[0] == ("NL", "NT", "NR")  # two-lane side streets: split phasing
    net = build_network(spec)
    kinds = net.graph.kind
    assert (kinds == KIND_CONNECTOR).sum() > 0 and net.box_half_m.tolist() == [15.0, 19.0, 19.0, 15.0, 15.0]


def test_two_lanes_of_one_movement_merging_take_turns_but_share_a_phase() -> None:
    # a T (stem S): the W approach has through and right only, 3 lanes, into a 2-lane road E; its lanes 0
    # and 1 both go through into lane 0 there (a dropped lane)
    arms = (None, _boundary(2, 2), _boundary(2), _boundary(3, 3))
    net = build_network(_spec(JunctionSpec(0.0, 0.0, arms)))
    g = net.graph
    west = g.approach_at(0, W)
    lanes = g.approach_lanes[west, : g.approach_n[west]]
    assert permitted_lanes(3, 1, (1, 2)) == (0, 1, 2)
    c0, c1 = g.conn[lanes[0], 1], g.conn[lanes[1], 1]
    assert g.next[c0] == g.next[c1] and g.conflict[c0, c1]  # the kernel lets one at a time into the box
    assert any("WT" in phase for phase in net.phase_plans[0])  # not a conflict between movements


SKEWED = (330.0, 60.0, 160.0, 250.0)  # compass bearings of the arms N, E, S, W


def _skewed_net():
    from evcorridor.network.intersection import build_intersection
    from evcorridor.scenario.config import IntersectionConfig

    return build_intersection(IntersectionConfig(arm_headings_deg=SKEWED))


def _heading(lane) -> np.ndarray:
    d = lane.position(lane.length, 0) - lane.position(0, 0)
    return d / np.linalg.norm(d)


def test_a_skewed_junction_lays_its_roads_along_the_arm_headings() -> None:
    from evcorridor.network.spec import bearing_direction

    net = _skewed_net()
    g, lanes = net.graph, net.lanes
    outward = {arm: np.array(bearing_direction(b)) for arm, b in enumerate(SKEWED)}
    for a in range(g.n_approaches):
        arm = int(g.approach_arm[a])
        for lane in g.approach_lanes[a, : g.approach_n[a]]:
            assert np.allclose(_heading(lanes[lane]), -outward[arm])  # driving in, towards the centre
    for e, (_, arm) in enumerate(g.exit_junction_arm.tolist()):
        for lane in g.exit_lanes[e][g.exit_lanes[e] >= 0]:
            assert np.allclose(_heading(lanes[lane]), outward[arm])
    # roads of different arms keep clear of each other outside the box (the box grows where arms meet acutely)
    samples = {
        i: np.array([lanes[i].position(s, 0) for s in np.linspace(0, lanes[i].length, 40)])
        for i in range(g.n_lanes)
        if g.kind[i] != KIND_CONNECTOR
    }
    arm_of = {
        int(x): int(g.approach_arm[a]) for a in range(g.n_approaches) for x in g.approach_lanes[a, : g.approach_n[a]]
    }
    exits = enumerate(g.exit_junction_arm.tolist())
    arm_of.update({int(x): arm for e, (_, arm) in exits for x in g.exit_lanes[e] if x >= 0})
    for x in samples:
        for y in samples:
            if arm_of[x] < arm_of[y]:
                gap = np.linalg.norm(samples[x][:, None] - samples[y][None], axis=-1).min()
                assert gap > 3.0, (x, y, gap)  # a lane width (3.5 m) less the sampling


def test_a_skewed_junctions_conflicts_come_from_its_geometry() -> None:
    net = _skewed_net()
    g = net.graph

    def conflict(a: str, b: str) -> bool:
        ma, mb = net.movement_id(0, a), net.movement_id(0, b)
        ca = np.flatnonzero((g.kind == KIND_CONNECTOR) & (g.movement == ma) & (g.perm == PERM_NORMAL))
        cb = np.flatnonzero((g.kind == KIND_CONNECTOR) & (g.movement == mb) & (g.perm == PERM_NORMAL))
        return bool(g.conflict[np.ix_(ca, cb)].any())

    assert conflict("NT", "ET") and conflict("NT", "WT") and conflict("NL", "ST")
    assert not conflict("NR", "SR") and not conflict("NT", "ST") and not conflict("ER", "WR")
    # the default plan still lets no two crossing or merging movements go together
    for phase in net.phases:
        assert not any(conflict(a, b) for a in phase for b in phase if a[0] != b[0]), phase


def test_skewed_headings_are_checked_and_the_error_names_the_problem() -> None:
    from evcorridor.scenario.config import IntersectionConfig

    field = r"config field 'arm_headings_deg' = \(0.0, "
    with pytest.raises(
        ConfigError, match=field + r".*: arm headings N 0, E 270, S 180, W 90 \[deg\] are not clockwise"
    ):
        IntersectionConfig(arm_headings_deg=(0.0, 270.0, 180.0, 90.0))
    with pytest.raises(
        ConfigError, match=field + ".*: movement NL bends by 160 deg; a left movement must bend by 10-150"
    ):
        IntersectionConfig(arm_headings_deg=(0.0, 20.0, 180.0, 270.0))
    with pytest.raises(
        ConfigError, match=field + ".*: movement NT bends by 70 deg; a through movement must bend by 0-60"
    ):
        IntersectionConfig(arm_headings_deg=(0.0, 90.0, 110.0, 270.0))
    # the spec checks a skewed junction of any generator the same way
    from dataclasses import replace

    arms = tuple(replace(_boundary(2), heading_deg=b) for b in (0.0, 270.0, 180.0, 90.0))
    with pytest.raises(ConfigError, match="junction 0: arm headings N 0, E 270, S 180, W 90"):
        build_network(_spec(JunctionSpec(0.0, 0.0, arms)))


def test_a_road_between_skewed_junctions_runs_along_both_arms() -> None:
    from dataclasses import replace

    bearing = 60.0
    dx, dy = np.sin(np.radians(bearing)), -np.cos(np.radians(bearing))
    a = JunctionSpec(
        0.0, 0.0, (_boundary(2), replace(ArmSpec(2, 2, 1), heading_deg=bearing), _boundary(2), _boundary(2))
    )
    b_arms = (_boundary(2), _boundary(2), _boundary(2), replace(ArmSpec(2, 2, 0), heading_deg=bearing + 180.0))
    b = JunctionSpec(300.0 * dx, 300.0 * dy, b_arms)
    net = build_network(_spec(a, b))
    g = net.graph
    link = g.approach_at(1, W)  # arriving at b from a
    lane = net.lanes[int(g.approach_lanes[link, 0])]
    assert np.allclose(_heading(lane), [dx, dy]) and 200.0 < lane.length < 300.0  # from a towards b
    straight_m = lane.length
    # b moved 30 m off a's heading: the road bends, leaving each end along its arm (a curve, longer than the chord)
    bent = JunctionSpec(300.0 * dx, 300.0 * dy + 30.0, b_arms)
    assert _spec(a, bent).link_bend_deg(0, E) == pytest.approx(5.0, abs=0.5)
    net = build_network(_spec(a, bent))
    lane = net.lanes[int(net.graph.approach_lanes[net.graph.approach_at(1, W), 0])]
    start, middle, end = (lane.heading_at(x * lane.length) for x in (0.0, 0.5, 1.0))
    chord = np.hypot(300.0 * dx, 300.0 * dy + 30.0) - (300.0 - straight_m)  # box to box, were it straight
    assert abs(middle - start) > 0.05 and chord < lane.length < chord + 5.0  # an S, a little longer
    assert np.allclose([np.cos(end), np.sin(end)], [dx, dy], atol=0.02)  # arriving along b's arm
    far = JunctionSpec(300.0 * dx, 300.0 * dy + 800.0, b_arms)  # (98 deg off a's arm)
    with pytest.raises(ConfigError, match="junction 0 arm E: junction 1 does not lie along that arm.*at most 90 deg"):
        build_network(_spec(a, far))


def _permitted_cross(lanes: int = 2) -> NetworkSpec:
    # a crossroads of two-lane approaches: each phase lets one road go, its left turns permitted
    arms = (_boundary(lanes),) * 4
    phases = (("NT", "NR", "ST", "SR"), ("ET", "ER", "WT", "WR"))
    return _spec(JunctionSpec(0.0, 0.0, arms, phases, permitted=(("NL", "SL"), ("EL", "WL"))))  # type: ignore[arg-type]


def test_a_permitted_turn_is_green_and_gives_way_to_the_phase_it_crosses() -> None:
    net = build_network(_permitted_cross())
    g = net.graph
    jn = net.spec.junctions[0]
    movements = jn.movements()
    index = {movement_name(*mv): k for k, mv in enumerate(movements)}
    assert net.phase_plans == ((("NT", "NR", "ST", "SR", "NL", "SL"), ("ET", "ER", "WT", "WR", "EL", "WL")),)
    for p, permitted in enumerate(jn.permitted):
        assert {movement_name(*movements[m]) for m in np.flatnonzero(g.phase_permitted[0, p])} == set(permitted)
        assert not (g.phase_permitted[0, p] & ~g.phase_movements[0, p]).any()  # permitted ones are green too
    wide = set(g.conn_wide[g.conn_wide >= 0].tolist())  # (paths into the next lane over, for emergency lanes)
    usual = [int(q) for q in np.flatnonzero((g.kind == KIND_CONNECTOR) & (g.perm == PERM_NORMAL)) if q not in wide]
    checked = 0
    for p, name in ((0, "NL"), (0, "SL"), (1, "EL"), (1, "WL")):
        a, t = movement_code(name)
        for lane in g.approach_lanes[g.approach_at(0, a), : g.approach_n[g.approach_at(0, a)]]:
            c = int(g.conn[lane, t])
            if c not in usual:
                continue  # (no path, or one only the ambulance may take)
            yields = set(g.yield_idx[g.yield_ptr[c] : g.yield_ptr[c + 1]].tolist())
            # it gives way to every usual path of the phase's protected movements that crosses or merges with it
            # (and to their wide paths), met some metres along each, and to nothing else
            protected = {index[n] for n in net.spec.junctions[0].phases[p]}
            expected = {q for q in usual if g.conflict[c, q] and g.movement[q] - g.movement_start[0] in protected}
            movements_of = {int(g.movement[q]) for q in expected}
            assert expected and expected <= yields and {int(g.movement[q]) for q in yields} == movements_of, name
            opposing = "NESW"[(a + 2) % 4] + "T"
            assert index[opposing] in movements_of
            assert (g.yield_at_m[g.yield_ptr[c] : g.yield_ptr[c + 1]] > 0).all()
            assert not g.give_way[c]  # (a give-way junction's connectors give way always; this one while permitted)
            checked += 1
    assert checked == 4  # (each left turn from its median lane)


def test_permitted_plans_are_checked() -> None:
    arms = (_boundary(2),) * 4
    phases = (("NT", "ST"), ("ET", "WT"))
    with pytest.raises(ConfigError, match="1 lists of permitted movements for 2 phases"):
        build_network(_spec(JunctionSpec(0.0, 0.0, arms, phases, permitted=(("NL",),))))  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"phase 0: \['NT'\] both protected and permitted"):
        build_network(_spec(JunctionSpec(0.0, 0.0, arms, phases, permitted=(("NT",), ()))))  # type: ignore[arg-type]
    # two permitted movements that cross (NL, EL) take turns; each gives way to the protected ones it crosses
    g = build_network(_spec(JunctionSpec(0.0, 0.0, arms, phases, permitted=(("NL", "EL"), ())))).graph  # type: ignore[arg-type]
    east_left = int(g.conn[g.approach_lanes[g.approach_at(0, E), 0], 0])
    names = {int(g.movement[q]) for q in g.yield_idx[g.yield_ptr[east_left] : g.yield_ptr[east_left + 1]]}
    assert names == {int(g.approach_movement[g.approach_at(0, arm), 1]) for arm in (0, 2)}  # NT and ST


def test_a_one_way_road_arriving_beside_one_leaving_needs_no_wider_box() -> None:
    from dataclasses import replace

    from evcorridor.network.build import PhaseConflict, _box_half

    # a skewed T whose two one-way arms 20 deg apart have no lanes between them (each keeps its lanes on its
    # driver's right): the box is the widest road's; the same two arms both two-way would need 1 / tan(10 deg) more
    arriving = replace(ArmSpec(2, 0, -1, 150.0, 0.0), heading_deg=60.0)
    leaving = replace(ArmSpec(0, 2, -1, 0.0, 100.0), heading_deg=80.0)  # (clockwise of the arriving one)
    south, west = replace(_boundary(2), heading_deg=180.0), replace(_boundary(2), heading_deg=270.0)
    assert _box_half(JunctionSpec(0.0, 0.0, (arriving, leaving, south, west)), 4.0) == pytest.approx(2 * 4.0 + 3.0)
    north, east = replace(_boundary(2), heading_deg=60.0), replace(_boundary(2), heading_deg=80.0)
    two_way = JunctionSpec(0.0, 0.0, (north, east, south, west))
    assert _box_half(two_way, 4.0) == pytest.approx(2 * 4.0 / np.tan(np.radians(10.0)) + 3.0)
    # a plan running two movements whose paths cross names them, the junction and the phase
    with pytest.raises(PhaseConflict, match="conflicting movements") as clash:
        build_network(_spec(JunctionSpec(0.0, 0.0, (_boundary(2),) * 4, (("NT", "ET"), ("ST", "WT")))))
    assert (clash.value.junction, clash.value.phase, set(clash.value.movements)) == (0, 0, {"NT", "ET"})
