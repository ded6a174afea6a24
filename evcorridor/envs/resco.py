"""``EVCorridor/RESCO-<scenario>-v0``: RESCO's benchmark scenarios (Ault & Sharon 2021) with an ambulance.

Each env reads its scenario's ``.net.xml`` and ``.rou.xml`` from the installed ``sumo-rl`` package (the
``[sumo]`` extra; nothing is copied here) through :mod:`evcorridor.network.sumo`: the junctions, roads
and traffic-light programs of the network file (permissive greens as permitted turns), and the route
file's vehicles at their departure times in RESCO's window (Cologne 7:00-8:00, Ingolstadt 16:00-17:00,
the synthetic grids their first hour; ``demand_scale`` plays it faster, for more flow). An episode starts
``window_offset_s`` into that window, warms up
under the actuated timing and then runs ``horizon_s`` decisions. The ambulance enters by the config's
``ev_from_edge`` at a seeded time and leaves by ``ev_to_edge`` on the fastest free-flow route. Trips may begin and end on a road between two junctions, as
SUMO's do (a trip begins there from standstill); vehicles this model cannot carry (U-turns, a start on
a road leaving the network) are left out, counted in ``env.unwrapped.import_notes``. Every scenario runs on the same kernel, sensing and actions as the
built-in networks (``NetworkEnv``); the replay of the same files against SUMO is
:mod:`evcorridor.evaluation.sumo_replay`.

All eight of RESCO's scenarios are envs (``RESCO_IDS``; in cologne3, ingolstadt7 and ingolstadt21 nodes too close
for two junction boxes are joined into one junction, cologne3's light with the priority nodes 5-18 m around it).
ingolstadt21's import takes about 16 s, once per process.

>>> import gymnasium as gym, evcorridor
>>> env = gym.make("EVCorridor/RESCO-grid4x4-v0", config={"warmup_s": 60, "horizon_s": 60})
>>> obs, info = env.reset(seed=0)
>>> env.unwrapped.n_junctions, len(env.unwrapped.ev_plan)  # 16 lights; the ambulance crosses 7 of them
(16, 7)
>>> obs, reward, terminated, truncated, info = env.step(2)  # preempt the ambulance's next junction
"""

from __future__ import annotations

import dataclasses
import inspect
from functools import cache, lru_cache
from typing import ClassVar, NamedTuple

import numpy as np

from evcorridor.envs.network_env import NetworkEnv
from evcorridor.network.build import Network, build_network
from evcorridor.network.lane_graph import LaneGraph
from evcorridor.network.resco import RESCO, resco_dir
from evcorridor.network.spec import NetworkSpec
from evcorridor.network.sumo import SumoDemand, SumoNetwork, read_net, read_routes, trip_ends
from evcorridor.scenario.config import (
    Arterial4x4Config,
    Cologne1Config,
    Cologne3Config,
    Cologne8Config,
    Grid4x4Config,
    Ingolstadt1Config,
    Ingolstadt7Config,
    Ingolstadt21Config,
    RescoConfig,
)
from evcorridor.sim.demand import ArrivalSchedule
from evcorridor.sim.routing import AmbulancePlan


class ImportedScenario(NamedTuple):
    """A RESCO scenario as read: its network, its route file's vehicles, and what the import approximated."""

    net: SumoNetwork
    graph: LaneGraph  # the network built (its topology: speeds come from the env's config)
    demand: SumoDemand
    begin_s: float  # RESCO's window starts here in the route file's clock [s]
    notes: tuple[str, ...]
    network: Network  # the network built, at the file's own fastest speed limit


@cache
def imported_scenario(name: str) -> ImportedScenario:
    """Return RESCO scenario ``name`` read from the installed sumo-rl package (once per process); raises ImportError
    without the ``[sumo]`` extra, ConfigError if its files cannot be imported (naming what)."""

    folder, scenario = resco_dir(name), RESCO[name]
    net = read_net(folder / scenario.net, permissive="yield", name=name)
    network = build_network(net.spec)
    demand = read_routes(folder / scenario.routes, net, network.graph)
    return ImportedScenario(net, network.graph, demand, scenario.begin_s, net.notes + demand.notes, network)


@lru_cache(maxsize=16)
def _built(name: str, speed_limit_mps: float) -> Network:
    """Return RESCO scenario ``name``'s network built at ``speed_limit_mps`` (once per process: ingolstadt21's takes
    seconds; the envs only read it)."""
    imported = imported_scenario(name)
    if speed_limit_mps == imported.net.spec.speed_limit_mps:
        return imported.network
    return build_network(dataclasses.replace(imported.net.spec, speed_limit_mps=speed_limit_mps))


class RescoEnv(NetworkEnv):
    """A RESCO scenario: a real (or RESCO's synthetic) network, its signal programs and its hour of demand.

    ## Description
    The network, the traffic lights' phase plans and the demand are the scenario's files in
    sumo-rl (see the module docstring); ``imported_scenario(name).notes`` lists every
    approximation the import made (lanes per turn where SUMO's leave a turn without a lane, vehicles left out). Every
    episode replays the same vehicles at the same times; the seed draws each driver's desired
    speed (0.85-1.0 of the limit, as in the built-in envs), the ambulance's entry time and the
    sensors' errors. Junctions run a gap-out/max-out actuated timing over the file's phases
    unless the controller commands them.

    ## Action Space
    ``action_mode="operator"`` (default): ``Discrete(8)`` as in Corridor-v2. ``action_mode="raw"``:
    ``MultiDiscrete([P_0, ..., P_{J-1}] + [2] * E)``: each light's next phase, then the emergency lane of
    each approach on the ambulance's route with two or more lanes (``emergency_lane_sites``).

    ## Observation Space
    As Arterial-v2: every approach the junctions have, as many lane rows as each has lanes;
    ``env.unwrapped.decode(obs)`` names them.

    ## Rewards
    As Intersection-v2: ``info["rewards"]`` holds ``ev_delay``, ``others_delay``, ``queue``,
    ``switch``; ``reward = -sum(w_k * r_k)``.

    ## Starting State
    ``window_offset_s`` into RESCO's window, ``warmup_s`` under the actuated timing.

    ## Episode End
    Truncated after ``horizon_s`` decisions (the episode must end inside the window); metrics as Corridor-v2.

    ## Arguments
    ``config`` keys: :class:`evcorridor.scenario.config.RescoConfig` (each scenario's subclass sets its speed
    limit and ambulance trip).

    ## Version History
    - v0: initial release (Unreleased).
    """

    config_class: ClassVar[type[RescoConfig]] = RescoConfig
    scenario: RescoConfig
    resco_name: ClassVar[str] = ""

    @property
    def import_notes(self) -> tuple[str, ...]:
        """Return what the import of this scenario approximated or left out, each naming what it concerns."""
        return imported_scenario(self.resco_name).notes

    def _network_spec(self, speed_limit_mps: float) -> NetworkSpec:
        spec = imported_scenario(self.resco_name).net.spec
        return dataclasses.replace(spec, speed_limit_mps=speed_limit_mps)

    def _network_at(self, speed_limit_mps: float) -> Network:
        return _built(self.resco_name, speed_limit_mps)

    def _window(self, duration_s: float) -> tuple[float, float]:
        """Return the route file's clock [s] at the episode's start and ``duration_s`` later (``demand_scale`` times
        as fast)."""
        cfg = self.scenario
        start = imported_scenario(self.resco_name).begin_s + cfg.window_offset_s * cfg.demand_scale
        return start, start + duration_s * cfg.demand_scale

    def _arrivals(self, rng: np.random.Generator, duration_s: float, profile: tuple) -> ArrivalSchedule:  # noqa: ARG002
        """Return the route file's vehicles departing in this episode, drivers' desired speeds drawn with ``rng``."""
        start, end = self._window(duration_s)
        demand = imported_scenario(self.resco_name).demand
        schedule = demand.schedule(start, end, len(self.network.graph.entry_approach), rng)
        schedule.time /= self.scenario.demand_scale
        return schedule

    def _demand(self) -> tuple[np.ndarray, np.ndarray]:
        """Return (veh/h per entry, turn shares per approach) of the episode's vehicles: what fixed-time plans are
        timed for and rerouted traffic follows (an approach no vehicle uses: its turns shared evenly)."""
        cfg, g = self.scenario, self.network.graph
        demand = imported_scenario(self.resco_name).demand
        duration = cfg.warmup_s + cfg.horizon_s
        start, end = self._window(duration)
        keep = (demand.depart_s >= start) & (demand.depart_s < end)
        entries, routes, dests = demand.entry[keep], demand.route[keep], demand.dest_approach[keep]
        vph = np.bincount(entries, minlength=len(g.entry_approach)) / (duration / 3600.0)
        counts = np.zeros((g.n_approaches, 3))
        for e, route, dest in zip(entries, routes, dests, strict=True):
            a = int(g.entry_approach[e])
            for t in route:
                if a == dest:
                    break  # (a trip ending on this road, inside the network)
                counts[a, t] += 1.0
                a = int(g.next_approach[a, t])
                if a < 0:
                    break
        exists = (g.approach_movement >= 0).astype(np.float64)
        ratios = np.where(counts.sum(axis=1, keepdims=True) > 0, counts, exists)
        total = ratios.sum(axis=1, keepdims=True)
        return vph.astype(np.float64), np.divide(ratios, total, out=np.zeros_like(ratios), where=total > 0)

    def _ev_trip(self) -> tuple[int, int, int, float]:
        cfg = self.scenario
        entry, exit_ = trip_ends(
            imported_scenario(self.resco_name).net,
            self.network.graph,
            cfg.ev_from_edge,
            cfg.ev_to_edge,
        )
        return entry, exit_, -1, 0.0

    def _em_sites(self) -> np.ndarray:
        g = self.network.graph
        entry, exit_, *_ = self._ev_trip()
        route = AmbulancePlan.from_entry(g, entry, exit_, (-1, 0.0)).links()
        return np.array([a for a in route if g.approach_n[a] >= 2], dtype=np.int64)


def _scenario_doc(summary: str, name: str) -> str:
    """Return a scenario env's docstring: ``summary``, then :class:`RescoEnv`'s sections."""
    sections = inspect.cleandoc(RescoEnv.__doc__ or "").split("\n\n", 1)[1]
    config = f"{name[0].upper()}{name[1:]}Config"
    return f"{summary}\n\n{sections}".replace(
        "``config`` keys: :class:`evcorridor.scenario.config.RescoConfig` (each scenario's subclass sets its speed\n"
        "limit and ambulance trip).",
        f"``config`` keys: :class:`evcorridor.scenario.config.{config}`.",
    )


class Cologne1Env(RescoEnv):
    __doc__ = _scenario_doc(
        "RESCO's cologne1: one signalized junction of Cologne (TAPASCologne demand), 7:00-8:00.", "cologne1"
    )
    config_class = Cologne1Config
    resco_name = "cologne1"


class Cologne3Env(RescoEnv):
    __doc__ = _scenario_doc(
        "RESCO's cologne3: three signals of a Cologne arterial and the priority junctions between them "
        "(TAPASCologne demand), 7:00-8:00.",
        "cologne3",
    )
    config_class = Cologne3Config
    resco_name = "cologne3"


class Cologne8Env(RescoEnv):
    __doc__ = _scenario_doc(
        "RESCO's cologne8: eight signals of Cologne and the priority and right-before-left junctions between "
        "them (TAPASCologne demand), 7:00-8:00.",
        "cologne8",
    )
    config_class = Cologne8Config
    resco_name = "cologne8"


class Ingolstadt1Env(RescoEnv):
    __doc__ = _scenario_doc(
        "RESCO's ingolstadt1: one signalized junction of Ingolstadt (InTAS demand), 16:00-17:00.", "ingolstadt1"
    )
    config_class = Ingolstadt1Config
    resco_name = "ingolstadt1"


class Ingolstadt7Env(RescoEnv):
    __doc__ = _scenario_doc(
        "RESCO's ingolstadt7: seven signals of an Ingolstadt arterial and the priority junctions between them "
        "(InTAS demand), 16:00-17:00.",
        "ingolstadt7",
    )
    config_class = Ingolstadt7Config
    resco_name = "ingolstadt7"


class Ingolstadt21Env(RescoEnv):
    __doc__ = _scenario_doc(
        "RESCO's ingolstadt21: 21 signals of Ingolstadt, ingolstadt7's arterial among them, and the priority "
        "junctions between them (InTAS demand), 16:00-17:00.",
        "ingolstadt21",
    )
    config_class = Ingolstadt21Config
    resco_name = "ingolstadt21"


class Grid4x4Env(RescoEnv):
    __doc__ = _scenario_doc("RESCO's grid4x4: a synthetic 4 x 4 grid of signals, its first hour.", "grid4x4")
    config_class = Grid4x4Config
    resco_name = "grid4x4"


class Arterial4x4Env(RescoEnv):
    __doc__ = _scenario_doc(
        "RESCO's arterial4x4: a synthetic 4 x 4 grid of arterials, its first hour (oversaturated, in SUMO too).",
        "arterial4x4",
    )
    config_class = Arterial4x4Config
    resco_name = "arterial4x4"
