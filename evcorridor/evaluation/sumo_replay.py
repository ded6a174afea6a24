"""RESCO's SUMO scenarios replayed in this core: the same network, the same vehicles, SUMO's own fixed-time programs.

:func:`replay` imports a scenario's ``.net.xml`` and ``.rou.xml`` (:mod:`evcorridor.network.sumo`), loads every
vehicle departing in the scenario's window at its departure time on its route (a trip on the route SUMO drove,
given :func:`sumo_run`'s record, else the shortest by free-flow time), runs each traffic light's
program (its green phases for their durations, then the core's 3 s yellow; SUMO's programs here have no
all-red) and measures what SUMO's ``--duration-log.statistics`` reports for the window: the trips finished by
its end, their mean travel time (arrival minus insertion) and mean time loss, and each road's mean speed
(:func:`road_speeds`). :data:`SUMO_REFERENCE` holds
SUMO's own figures for the same files (SUMO 1.29, ``sumo -n NET -r ROUTES --begin B --end E --seed 0
--duration-log.statistics``). The files are read from the installed ``sumo-rl`` package (the ``[sumo]`` extra),
not copied here. ``python -m evcorridor.evaluation.sumo_replay`` prints the docs' table.

>>> result = replay("grid4x4")
>>> result.finished, SUMO_REFERENCE["grid4x4"].finished
(1439, 1439)
>>> bool(abs(result.mean_travel_time_s / SUMO_REFERENCE["grid4x4"].mean_travel_time_s - 1) < 0.05)
True
"""

from __future__ import annotations

import functools
import importlib.util
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from evcorridor.network.build import build_network
from evcorridor.network.resco import RESCO, resco_dir
from evcorridor.network.sumo import read_net, read_routes
from evcorridor.sim import kernel as K
from evcorridor.sim.core import CoreSettings, TrafficCore
from evcorridor.sim.params import PRESETS

YELLOW_S = 3.0  # every RESCO program's yellow [s]
DRAIN_S = 3600.0  # after the window, how long the replay may run on for its last vehicles [s]


@dataclass(frozen=True)
class WindowFigures:
    """What one run of a scenario's window gives: trips finished within it, their mean travel time and time
    loss [s]."""

    finished: int
    mean_travel_time_s: float
    mean_time_loss_s: float


# SUMO 1.29 on the same files, seed 0 (the figures its --duration-log.statistics prints for the window)
SUMO_REFERENCE: dict[str, WindowFigures] = {
    "cologne1": WindowFigures(1998, 60.63, 37.79),
    "cologne3": WindowFigures(2813, 71.25, 33.61),
    "cologne8": WindowFigures(2001, 114.94, 49.36),
    "ingolstadt1": WindowFigures(1696, 48.61, 27.63),
    "ingolstadt7": WindowFigures(2868, 139.34, 95.06),
    "ingolstadt21": WindowFigures(4005, 284.04, 138.69),
    "arterial4x4": WindowFigures(1138, 822.74, 734.77),  # oversaturated: 898 of 2,484 never inserted
    "grid4x4": WindowFigures(1439, 204.04, 91.96),
}


@dataclass(frozen=True)
class ReplayResult(WindowFigures):
    """A replay in this core: the window's figures, how many vehicles it loaded, and its speed."""

    loaded: int = 0
    sim_s_per_wall_s: float = 0.0
    notes: tuple[str, ...] = ()  # the importer's approximations and the vehicles it left out
    trips: int = 0  # trips of the route file (``from`` and ``to`` only): routed as SUMO drove them, or here
    findings: int | None = None  # the safety checker's, when asked for (every substep checked)
    safety: str = ""  # ... and what they were (``SafetyReport.summary``)
    finished_ids: tuple[str, ...] = ()  # SUMO ids of the vehicles whose trips finished in the window
    # per approach (a road arriving at a junction): its SUMO edges, and over the window the vehicle-seconds on its
    # lanes and their mean speed [m/s] (sampled every simulated second; nan where nobody drove)
    road_edges: tuple[tuple[str, ...], ...] = ()
    road_vehicle_s: tuple[float, ...] = ()
    road_speed_mps: tuple[float, ...] = ()


SUMO_REFERENCE_VERSION = "1.29.0"  # the SUMO release SUMO_REFERENCE was measured with


def sumo_figures(name: str) -> tuple[WindowFigures, str]:
    """Return SUMO's own figures for RESCO scenario ``name``'s window (the command :data:`SUMO_REFERENCE` was
    measured with) and SUMO's version; needs SUMO (``pip install "evcorridor[sumo-compare]"``), raises
    RuntimeError if SUMO fails or prints no statistics."""
    import re
    import subprocess

    import sumo

    folder, scenario = resco_dir(name), RESCO[name]
    command = [str(Path(sumo.SUMO_HOME) / "bin" / "sumo"), "-n", str(folder / scenario.net)]
    command += ["-r", str(folder / scenario.routes), "--begin", str(scenario.begin_s), "--end", str(scenario.end_s)]
    command += ["--seed", "0", "--duration-log.statistics", "--no-step-log"]
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    out = done.stdout + done.stderr
    stats = re.search(r"Statistics \(avg of (\d+)\):.*?Duration: ([\d.]+).*?TimeLoss: ([\d.]+)", out, re.S)
    version = re.search(r"Simulation version (\S+) started", out)
    if done.returncode != 0 or stats is None or version is None:
        raise RuntimeError(f"SUMO on {name} gave no statistics (exit code {done.returncode}): {out[-500:]}")
    figures = WindowFigures(int(stats.group(1)), float(stats.group(2)), float(stats.group(3)))
    return figures, version.group(1)


@dataclass(frozen=True)
class SumoRun:
    """SUMO's run of a scenario's window (seed 0): each vehicle's trip and each edge's traffic."""

    trips: dict[str, tuple[float, float, float]]  # vehicle id -> (travel time [s], time loss [s], arrival [s])
    edges: dict[str, tuple[float, float]]  # edge id -> (vehicle-seconds on it, their mean speed [m/s])
    routes: dict[str, tuple[str, ...]]  # vehicle id -> the edges it drove (or, still driving at the end, would drive)


@functools.cache
def sumo_run(name: str) -> SumoRun:
    """Return SUMO's run of RESCO scenario ``name``'s window: its ``--tripinfo-output``, ``--edgedata-output``
    (one interval, the window) and ``--vehroute-output`` (each inserted vehicle's route as driven, its last if
    rerouted); needs SUMO (``pip install "evcorridor[sumo-compare]"``). One run per scenario and process: the
    result is shared, not to be changed."""
    import subprocess
    import tempfile

    import sumo
    import sumolib

    folder, scenario = resco_dir(name), RESCO[name]
    with tempfile.TemporaryDirectory() as tmp:
        trips_xml, edges_xml, routes_xml = (Path(tmp) / f for f in ("tripinfo.xml", "edgedata.xml", "routes.xml"))
        command = [str(Path(sumo.SUMO_HOME) / "bin" / "sumo"), "-n", str(folder / scenario.net)]
        command += ["-r", str(folder / scenario.routes), "--begin", str(scenario.begin_s)]
        command += ["--end", str(scenario.end_s), "--seed", "0", "--no-step-log", "--tripinfo-output", str(trips_xml)]
        command += ["--edgedata-output", str(edges_xml), "--vehroute-output", str(routes_xml)]
        command += ["--vehroute-output.last-route", "--vehroute-output.write-unfinished"]
        subprocess.run(command, capture_output=True, check=True)
        trips = {
            t.id: (float(t.duration), float(t.timeLoss), float(t.arrival))
            for t in sumolib.xml.parse(str(trips_xml), "tripinfo")
        }
        edges = {
            e.id: (float(e.sampledSeconds), float(e.speed))
            for e in sumolib.xml.parse(str(edges_xml), "edge")
            if e.speed is not None and float(e.sampledSeconds) > 0
        }
        routes = {
            v.id: tuple(v.route[0].edges.split())
            for v in sumolib.xml.parse(str(routes_xml), "vehicle")
            if v.hasChild("route")
        }
    return SumoRun(trips, edges, routes)


def sumo_same_vehicles(name: str, ids: tuple[str, ...], run: SumoRun | None = None) -> WindowFigures:
    """Return SUMO's figures for the vehicles ``ids`` of RESCO scenario ``name`` (those a replay finished): how many
    of them finish in SUMO's run of the window too (``run``, else :func:`sumo_run`'s), and their mean travel time
    and time loss there [s]; needs SUMO (``pip install "evcorridor[sumo-compare]"``)."""
    run = run or sumo_run(name)
    end = RESCO[name].end_s
    trips = [run.trips[i][:2] for i in ids if i in run.trips and run.trips[i][2] <= end]
    values = np.array(trips).reshape(-1, 2)
    return WindowFigures(len(trips), float(values[:, 0].mean()), float(values[:, 1].mean()))


@dataclass(frozen=True)
class RoadSpeeds:
    """Each road's mean speed here against SUMO's, over the roads both drove on for at least ``MIN_ROAD_VEHICLE_S``.

    A road is an approach: the lanes arriving at a junction along one arm, in SUMO the edges of that road (a
    boundary road's feeding branches too); its mean speed is the mean of its vehicles' speeds over the
    vehicle-seconds on it in the window (SUMO: each edge's ``speed``, weighted by its ``sampledSeconds``)."""

    roads: int  # roads compared
    median_ratio: float  # median over them of (mean speed here / SUMO's)
    within_20pct: float  # share of them within 20% of SUMO's
    weighted_error: float  # mean of |here / SUMO's - 1|, each road weighted by its vehicle-seconds in SUMO
    ratios: tuple[float, ...] = ()  # (here / SUMO's, per road compared)
    sumo_vehicle_s: tuple[float, ...] = ()  # (... and SUMO's vehicle-seconds on it)


MIN_ROAD_VEHICLE_S = 600.0  # a road is compared where both runs have this much traffic on it [vehicle-s]


def road_speeds(ours: ReplayResult, run: SumoRun) -> RoadSpeeds:
    """Return the replay's road mean speeds against SUMO's run of the same window (see :class:`RoadSpeeds`)."""
    ratios, weights = [], []
    for edges, veh_s, speed in zip(ours.road_edges, ours.road_vehicle_s, ours.road_speed_mps, strict=True):
        theirs = [run.edges[e] for e in edges if e in run.edges]
        their_s = sum(t for t, _ in theirs)
        if veh_s < MIN_ROAD_VEHICLE_S or their_s < MIN_ROAD_VEHICLE_S:
            continue
        their_speed = sum(t * v for t, v in theirs) / their_s
        ratios.append(speed / their_speed)
        weights.append(their_s)
    r, w = np.array(ratios), np.array(weights)
    return RoadSpeeds(
        len(r),
        float(np.median(r)) if r.size else float("nan"),
        float(np.mean(np.abs(r - 1) <= 0.2)) if r.size else float("nan"),
        float(np.average(np.abs(r - 1), weights=w)) if r.size else float("nan"),
        tuple(map(float, r)),
        tuple(map(float, w)),
    )


def replay(
    name: str,
    preset: str = "urban",
    check: bool = False,
    random_phases: int | None = None,
    driven: SumoRun | None = None,
) -> ReplayResult:
    """Return the figures of RESCO scenario ``name``'s window replayed in this core with driver ``preset`` (with
    ``check``, every substep through the safety checker; with ``random_phases``, a seed: instead of its program
    each light is asked for a random phase every 5 to 40 s, a soak for the checker); raises ConfigError if its
    network cannot be imported (naming what). The route file's trips take the routes SUMO drove in ``driven``
    (:func:`sumo_run`; SUMO routes a trip when it departs, by the travel times it measures then), else the
    shortest by free-flow time, as the env routes them."""
    folder = resco_dir(name)
    scenario = RESCO[name]
    net = read_net(folder / scenario.net, permissive="yield")
    graph = build_network(net.spec).graph
    demand = read_routes(folder / scenario.routes, net, graph, driven.routes if driven is not None else None)
    window = scenario.end_s - scenario.begin_s
    schedule = demand.schedule(scenario.begin_s, scenario.end_s, len(graph.entry_approach))
    core = TrafficCore(
        graph,
        PRESETS[preset],
        CoreSettings(yellow_s=YELLOW_S, all_red_s=0.0),
        capacity=int(schedule.count.sum()) + 64,
        route_len=net.spec.max_route_junctions,
        trip_records=True,
    )
    core.reset(schedule, np.inf, 0)
    monitor = None
    if check:
        from evcorridor.safety.checker import SafetyMonitor

        monitor = SafetyMonitor(graph)
        core.attach_monitor(monitor)
        monitor.start(core)
    phase = [0] * graph.n_junctions
    # (a junction without a light, np.inf: never asked)
    change_at = [float(net.green_s[j][0]) if net.green_s[j] else np.inf for j in range(graph.n_junctions)]
    rng = None if random_phases is None else np.random.default_rng(random_phases)
    lane_road = np.full(graph.n_lanes, -1, dtype=np.int64)  # approach of each approach lane, -1 other lanes
    for a, lanes in enumerate(graph.approach_lanes):
        lane_road[lanes[lanes >= 0]] = a
    n_roads = graph.approach_lanes.shape[0]
    road_s, road_v = np.zeros(n_roads), np.zeros(n_roads)
    sampling = 0.0  # wall time spent sampling the roads, not the core's [s]
    t0 = time.perf_counter()
    for second in range(int(window + DRAIN_S)):
        for j in range(graph.n_junctions):
            if second >= change_at[j] and rng is not None:
                core.request_phase(j, int(rng.integers(len(net.green_s[j]))))
                change_at[j] = second + float(rng.uniform(5.0, 40.0))
            elif second >= change_at[j]:  # the program's next green, after the core's yellow
                phase[j] = (phase[j] + 1) % len(net.green_s[j])
                core.request_phase(j, phase[j])
                change_at[j] = second + YELLOW_S + net.green_s[j][phase[j]]
        core.advance(1.0)
        if second < window:
            t1 = time.perf_counter()
            slots = core.alive()
            roads = lane_road[core.vi[K.I_LANE, slots]]
            on = roads >= 0
            road_s += np.bincount(roads[on], minlength=n_roads)
            road_v += np.bincount(roads[on], weights=core.vf[K.F_SPEED, slots[on]], minlength=n_roads)
            sampling += time.perf_counter() - t1
        elif core.alive().size == 0:
            break
    wall = time.perf_counter() - t0 - sampling
    report = None if monitor is None else monitor.finish(core)
    f, _ = core.trip_table()
    done = (f[K.TR_CLASS] == K.CLASS_CAR) & (f[K.TR_EXIT] <= window)
    ids_by_entry = [
        [
            demand.ids[k]
            for k in np.flatnonzero(
                (demand.depart_s >= scenario.begin_s) & (demand.depart_s < scenario.end_s) & (demand.entry == e)
            )
        ]
        for e in range(len(graph.entry_approach))
    ]
    return ReplayResult(
        finished=int(done.sum()),
        mean_travel_time_s=float(np.mean(f[K.TR_EXIT, done] - f[K.TR_DEPART, done])),
        mean_time_loss_s=float(np.mean(f[K.TR_LOSS, done])),
        loaded=int(schedule.count.sum()),
        sim_s_per_wall_s=core.time / wall,
        notes=net.notes + demand.notes,
        trips=demand.trips,
        findings=None if report is None else report.findings,
        safety="" if report is None else report.summary(),
        finished_ids=tuple(ids_by_entry[int(f[K.TR_ORIGIN, k])][int(f[K.TR_INDEX, k])] for k in np.flatnonzero(done)),
        road_edges=tuple(
            net.arm_edges[(int(j), int(arm))].incoming
            for j, arm in zip(graph.approach_junction, graph.approach_arm, strict=True)
        ),
        road_vehicle_s=tuple(map(float, road_s)),
        road_speed_mps=tuple(map(float, np.where(road_s > 0, road_v / np.maximum(road_s, 1.0), np.nan))),
    )


def replay_table(names: tuple[str, ...] = tuple(RESCO)) -> str:
    """Return the Markdown table of every scenario: this core against SUMO's whole window and, with SUMO installed,
    with the trips on the routes SUMO drove, against SUMO on the same vehicles, road by road, and with the trips
    routed here by free-flow time as the env routes them; or why a scenario does not import."""
    from evcorridor.errors import ConfigError

    same = importlib.util.find_spec("sumo") is not None
    rows = [
        "| scenario | trips finished in the window (SUMO) | mean travel time [s] (SUMO) | mean time loss [s] (SUMO) |"
        + (
            " mean travel time, SUMO on the same vehicles [s] | road mean speeds against SUMO's: roads, median ratio,"
            " share within 20%, weighted mean error | trips routed here by free-flow time: trips finished, mean"
            " travel time [s] (SUMO) |"
            if same
            else ""
        ),
        "| --- | --- | --- | --- |" + (" --- | --- | --- |" if same else ""),
    ]
    for name in names:
        run = sumo_run(name) if same else None
        try:
            ours = replay(name, driven=run)
        except ConfigError as err:
            why = str(err).removeprefix(f"{RESCO[name].net}: ")
            rows.append(f"| {name} | not imported: {why} | | |" + (" | | |" if same else ""))
            continue
        ref = SUMO_REFERENCE.get(name)

        def pair(x: float, y: float | None, fmt: str = ".1f") -> str:
            return f"{x:{fmt}}" if y is None else f"{x:{fmt}} ({y:{fmt}}, {x / y - 1:+.1%})"

        row = (
            f"| {name} | {pair(ours.finished, ref.finished if ref else None, '.0f')} | "
            f"{pair(ours.mean_travel_time_s, ref.mean_travel_time_s if ref else None)} | "
            f"{pair(ours.mean_time_loss_s, ref.mean_time_loss_s if ref else None)} |"
        )
        if run is not None:
            theirs = sumo_same_vehicles(name, ours.finished_ids, run)
            row += f" {pair(ours.mean_travel_time_s, theirs.mean_travel_time_s)} ({theirs.finished} trips) |"
            speeds = road_speeds(ours, run)
            row += (
                f" {speeds.roads}, {speeds.median_ratio:.2f}, {speeds.within_20pct:.0%}, {speeds.weighted_error:.0%} |"
            )
            if ours.trips:
                free = replay(name)
                row += (
                    f" {pair(free.finished, ref.finished if ref else None, '.0f')},"
                    f" {pair(free.mean_travel_time_s, ref.mean_travel_time_s if ref else None)} |"
                )
            else:
                row += " (the file's vehicles have their routes) |"
        rows.append(row)
    return "\n".join(rows)


if __name__ == "__main__":  # pragma: no cover - prints the docs' table
    print(replay_table())
