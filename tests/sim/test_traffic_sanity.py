"""Traffic sanity: queue discharge at a green light (saturation flow).

A standing queue of through vehicles builds on the S approach of the default
intersection (3 lanes; through traffic uses lanes 1 and 2) behind a red held for
60 s; then phase 0 (NS through + right) turns green. The times at which front bumpers
cross the stop line are recorded per lane, interpolated inside the substep (the
kernel moves a vehicle by its old speed, so the crossing time within a substep is
exact). Saturation headway as in the HCM: the mean headway from the 5th queued
vehicle on (the first four carry the start-up lost time), here over 10 headways;
saturation flow = 3600 / headway.

Expected with the default "urban" preset: 1,600-2,000 veh/h/lane (HCM base
saturation flow 1,900 pc/h/ln; params.py calibrates URBAN to about 1,800). The
"highway-env" preset (T = 1.5 s, 10 m jam distance centre to centre) discharges
more slowly.
"""

from __future__ import annotations

import numpy as np
import pytest
from constructed import movement_id

from evcorridor.network.intersection import build_intersection
from evcorridor.network.lane_graph import KIND_CONNECTOR, PERM_NORMAL, SIG_GREEN, SIG_RED
from evcorridor.scenario.config import APPROACHES, IntersectionConfig
from evcorridor.sim import kernel as K
from evcorridor.sim.core import CoreSettings, TrafficCore
from evcorridor.sim.demand import ArrivalSchedule
from evcorridor.sim.params import PRESETS
from evcorridor.sim.weather import WEATHER_PRESETS

DT = 0.2  # default substep [s]
S = APPROACHES.index("S")
TURN_THROUGH = 1
PER_LANE = 30  # queued vehicles per through lane
RED_S = 60.0
SKIP = 4  # HCM: headways from the 5th queued vehicle on
N_HEADWAYS = 10
N_MEASURED = SKIP + N_HEADWAYS  # crossings needed per lane
MAX_GREEN_S = 120.0  # give up after this long (a broken model would stall)
HCM_BAND = (1600.0, 2000.0)  # [veh/h/lane]


def measure_saturation_flow(preset: str, weather: str = "clear") -> dict[int, float]:
    """Return per S through lane the saturation flow [veh/h/lane] of a discharging queue
    (in ``weather``: its lower speeds and longer headways, as the network envs apply them)."""
    w = WEATHER_PRESETS[weather]
    cfg = IntersectionConfig(idm_preset=preset, speed_limit_mps=IntersectionConfig().speed_limit_mps * w.speed_factor)
    net = build_intersection(cfg)
    g = net.graph
    red_phase, green_phase = 2, 0
    assert "ST" in net.phases[green_phase] and "ST" not in net.phases[red_phase]
    lanes = [
        int(ln)
        for ln in g.entry_lanes[S]
        if g.conn[ln, TURN_THROUGH] >= 0 and g.perm[g.conn[ln, TURN_THROUGH]] == PERM_NORMAL
    ]
    assert len(lanes) == 2  # lanes 1 and 2 of 3

    core = TrafficCore(g, w.apply(PRESETS[preset]), CoreSettings(dt=DT))
    n_app = g.entry_lanes.shape[0]
    n = PER_LANE * len(lanes)
    time = np.full((n_app, n), np.inf)
    time[S] = 0.0  # everybody arrives at once and queues
    count = np.zeros(n_app, dtype=np.int64)
    count[S] = n
    arrivals = ArrivalSchedule(time, np.full((n_app, n), TURN_THROUGH, dtype=np.int64), np.ones((n_app, n)), count)
    core.reset(arrivals, ev_time=np.inf, ev_approach=0, ev_turn=1)

    # Red for S through. Phase 0 is green during the first min-green + clearance (10 s),
    # before any vehicle can have driven the 250 m to the stop line.
    st = movement_id("ST")
    core.request_phase(0, red_phase)
    core.advance(RED_S)
    assert core.mov_state[st] == SIG_RED
    assert core.si[K.SI_EXITED] == 0

    # The queue at the end of the red: the vehicles to be measured all stand still.
    queue: dict[int, list[int]] = {}
    for ln in lanes:
        on = core.alive()[core.vi[K.I_LANE, core.alive()] == ln]
        on = on[np.argsort(-core.vf[K.F_POS, on])]
        assert len(on) >= N_MEASURED, f"lane {ln}: only {len(on)} queued"
        assert (core.vf[K.F_SPEED, on[:N_MEASURED]] < core.settings.halt_speed_mps).all()
        queue[ln] = [int(s) for s in on[:N_MEASURED]]

    core.request_phase(0, green_phase)
    crossings: dict[int, list[tuple[int, float]]] = {ln: [] for ln in lanes}
    green_at = None
    while min(len(c) for c in crossings.values()) < N_MEASURED:
        assert core.time < RED_S + MAX_GREEN_S, f"queue discharge stalled: {crossings}"
        t0 = core.time
        lane0 = core.vi[K.I_LANE].copy()
        alive0 = core.vi[K.I_ALIVE].copy()
        x0 = core.vf[K.F_POS].copy()
        v0 = core.vf[K.F_SPEED].copy()
        core.advance(DT)
        if green_at is None and core.mov_state[st] == SIG_GREEN:
            green_at = core.time
        for ln in lanes:
            crossed = (alive0 == 1) & (lane0 == ln) & (core.vi[K.I_LANE] != ln)
            for s in np.flatnonzero(crossed):
                assert g.kind[core.vi[K.I_LANE, s]] == KIND_CONNECTOR
                # x0 + v0 * tau = lane length, tau in (0, DT]
                crossings[ln].append((int(s), t0 + (g.length[ln] - x0[s]) / v0[s]))
    assert green_at is not None
    assert core.si[K.SI_COLLISIONS] == 0
    assert core.si[K.SI_RED_VIOLATIONS] == 0

    flows = {}
    for ln in lanes:
        slots = [s for s, _ in crossings[ln][:N_MEASURED]]
        assert slots == queue[ln], "vehicles crossed out of queue order"
        t = np.array([tc for _, tc in crossings[ln][:N_MEASURED]])
        assert t[0] >= green_at - DT
        headway = (t[-1] - t[SKIP - 1]) / N_HEADWAYS  # mean of headways 5..14
        flows[ln] = 3600.0 / headway
        print(
            f"\n[{preset}] lane {ln}: first crossing {t[0] - green_at:.2f} s after green, headways "
            f"{np.array2string(np.diff(t), precision=2)} s, saturation headway {headway:.3f} s "
            f"-> {flows[ln]:.0f} veh/h/lane"
        )
    return flows


@pytest.fixture(scope="module")
def flows() -> dict[str, dict[int, float]]:
    return {preset: measure_saturation_flow(preset) for preset in ("urban", "highway-env")}


def test_urban_saturation_flow_in_hcm_band(flows):
    for ln, q in flows["urban"].items():
        assert HCM_BAND[0] <= q <= HCM_BAND[1], f"lane {ln}: saturation flow {q:.0f} veh/h/lane"


def test_highway_env_preset_discharges_slower_than_urban(flows):
    # IDMVehicle's constants (T = 1.5 s, 10 m jam distance centre to centre, i.e. 5 m
    # bumper gap) give a longer discharge headway than the calibrated urban preset.
    # About 1,200 veh/h/lane is expected; only the ordering is asserted.
    urban, hwe = np.mean(list(flows["urban"].values())), np.mean(list(flows["highway-env"].values()))
    print(f"\nsaturation flow: urban {urban:.0f}, highway-env {hwe:.0f} veh/h/lane")
    assert hwe < urban


@pytest.mark.parametrize("weather", ["rain", "snow"])
def test_weather_reduces_saturation_flow_by_the_published_share(flows, weather: str) -> None:
    # evcorridor/sim/weather.py cites the reductions: rain -9.18% (Oyaro & Ben-Edigbe
    # 2020), snow -20% (Perrin, Martin & Hansen 2001); within 3 percentage points.
    clear = np.mean(list(flows["urban"].values()))
    wet = np.mean(list(measure_saturation_flow("urban", weather).values()))
    drop = 1.0 - wet / clear
    target = WEATHER_PRESETS[weather].target_saturation_drop
    print(
        f"\n{weather}: saturation flow {wet:.0f} vs clear {clear:.0f} veh/h/lane, drop {drop:.1%} (target {target:.1%})"
    )
    assert abs(drop - target) < 0.03
