"""A traffic operator's levers on a network env, in one place: signals, emergency lanes, routes.

The operator action space (``OPERATOR_ACTIONS``) and the raw action both end here. Every action
acts through the core's public methods (``request_phase``, ``set_emergency_lanes``,
``set_ev_route``, ``reroute_traffic``) and the ambulance's plan (:class:`AmbulancePlan`); the env
only says what the operator senses (the ambulance detections, the queues per approach).

>>> import gymnasium as gym, numpy as np, evcorridor
>>> env = gym.make("EVCorridor/Corridor-v2", config={"horizon_s": 60, "junctions": 2})
>>> obs, info = env.reset(seed=0)
>>> env.action_space, OPERATOR_ACTIONS[4]  # the operator action mode: one lever a step
(Discrete(8), 'open_lane')
>>> env.unwrapped.ev_plan  # the ambulance's path: (approach, turn) at each junction, through twice
((3, 1), (7, 1))
>>> obs, reward, terminated, truncated, info = env.step(OPERATOR_ACTIONS.index("open_lane"))
>>> np.flatnonzero(env.unwrapped.decode(obs).emergency_lane).tolist()  # open on the links of its path
[3, 7]
"""

from __future__ import annotations

import numpy as np

from evcorridor.network.lane_graph import LaneGraph
from evcorridor.sim.core import TrafficCore
from evcorridor.sim.routing import AmbulancePlan

OPERATOR_ACTIONS: tuple[str, ...] = (
    "none",  # every junction runs its actuated default timing
    "hold",  # the ambulance's next junction keeps its current phase
    "preempt",  # the next junction switches to the phase serving the ambulance
    "green_wave",  # the next k junctions on its path switch to the phases serving it
    "open_lane",  # open the emergency lane on its current and next k - 1 links
    "close_lanes",  # close every emergency lane
    "reroute_ev",  # re-plan its path from the next junction (alternative turn, queue-aware)
    "reroute_traffic",  # vehicles ahead of it on its path turn off it
)
REROUTE_MIN_DIST_M = 50.0  # vehicles this close to their stop line keep their turn
KEEP_PLAN = 3
"""Raw-action value of ``ev_next_turn`` (grid) that leaves the ambulance's planned turn as it is
(0 L, 1 T, 2 R choose one)."""
FAR_M = 1e9  # "every vehicle on the approach" for rerouting traffic [m]


class Operator:
    """The operator of one network env: what it commands this step and the emergency lanes it holds open.

    ``em_open`` and ``commanded`` are buffers rewritten in place (the observation reads ``em_open``);
    ``reserved`` lanes (a bus lane) stay open whatever the operator does.
    """

    def __init__(
        self,
        core: TrafficCore,
        graph: LaneGraph,
        em_sites: np.ndarray,
        reserved: np.ndarray,
        turn_cdf: np.ndarray,
        routable: bool,
        green_wave_junctions: int,
    ) -> None:
        self.core, self.graph = core, graph
        rows = graph.approach_row_start()
        self._row_start, self._n_rows = rows[:-1], int(rows[-1])  # each approach's first detector row; all of them
        self.em_sites = np.asarray(em_sites, dtype=np.int64)
        self.reserved = reserved
        self.turn_cdf = turn_cdf
        self.routable = routable
        self.green_wave_junctions = green_wave_junctions
        # the phase serving each (approach, turn) at its junction, -1 where none does
        self.serving_phase = np.array(
            [[graph.serving_phase(a, t) for t in range(3)] for a in range(graph.n_approaches)]
        )
        self.em_open = np.zeros(graph.n_approaches, dtype=bool)
        self.commanded = np.zeros(graph.n_junctions, dtype=bool)
        self.plan: AmbulancePlan | None = None

    def start(self, plan: AmbulancePlan) -> None:
        """Begin an episode with the ambulance's ``plan``: every emergency lane closed (reserved ones open)."""
        self.plan = plan
        self.em_open[:] = False
        self.commanded[:] = False
        self.core.set_emergency_lanes(self.em_open | self.reserved)

    # ------------------------------------------------------------ the two action spaces
    def apply(self, a: int, detected: np.ndarray, distance_m: np.ndarray, halted_rows: np.ndarray, rng) -> bool:
        """Apply operator action ``a`` (an index of ``OPERATOR_ACTIONS``) relative to the ambulance's plan as far
        as the detections put it; ``halted_rows`` are the sensed halted vehicles per detector row (approach lanes
        first). Returns whether the ambulance's plan changed."""
        name = OPERATOR_ACTIONS[a]
        core, plan = self.core, self.plan
        assert plan is not None, "start() the operator first"
        self.commanded[:] = False
        hops = plan.next_hops(self.green_wave_junctions)
        if name in ("hold", "preempt", "green_wave") and hops:
            targets = hops[:1] if name != "green_wave" else hops
            for approach, turn in targets:
                j = int(self.graph.approach_junction[approach])
                self.commanded[j] = True
                p = self.serving_phase[approach, turn] if name != "hold" else -1
                core.request_phase(j, p if p >= 0 else core.current_phase(j))
        elif name == "open_lane":
            sites = [ap for ap, _ in hops if ap in self.em_sites]
            self.set_emergency_lanes(self.em_open | np.isin(np.arange(self.em_open.size), sites))
        elif name == "close_lanes":
            self.set_emergency_lanes(np.zeros_like(self.em_open))
        elif name == "reroute_ev":
            return self.reroute_ev(-1, halted_rows)
        elif name == "reroute_traffic":
            self.reroute_traffic(detected, distance_m, rng)
        return False

    def apply_raw(
        self, action: np.ndarray, detected: np.ndarray, distance_m: np.ndarray, halted_rows: np.ndarray, rng
    ) -> bool:
        """Apply a checked raw action: every junction's phase, every emergency-lane site, then (routable) the
        ambulance's next turn (``KEEP_PLAN``: as planned) and a reroute-traffic flag. Returns whether the
        ambulance's plan changed."""
        nj = self.graph.n_junctions
        self.core.request_phases(action[:nj])
        self.commanded[:] = True
        em = np.zeros_like(self.em_open)
        em[self.em_sites] = action[nj : nj + len(self.em_sites)] == 1
        self.set_emergency_lanes(em)
        changed = False
        if self.routable:
            turn, reroute = int(action[-2]), int(action[-1])
            if turn != KEEP_PLAN and turn != self.planned_turn():
                changed = self.reroute_ev(turn, halted_rows)
            if reroute:
                self.reroute_traffic(detected, distance_m, rng)
        return changed

    # ------------------------------------------------------------ levers
    def set_emergency_lanes(self, mask: np.ndarray) -> None:
        """Open the emergency lanes of the approaches in ``mask`` (bool [A]) and close the others."""
        if not np.array_equal(mask, self.em_open):
            self.em_open[:] = mask  # in place: a buffer the observation reads
            self.core.set_emergency_lanes(mask | self.reserved)

    def route_index(self) -> int:
        """Return the plan index of the junction the ambulance heads for: its navigation re-plans from where it
        really is, whatever the detectors last saw."""
        assert self.plan is not None
        return len(self.plan.hops) if self.core.ev_done() else self.core.ev_junctions_passed()

    def planned_turn(self) -> int:
        """Return the ambulance's planned turn (0 L, 1 T, 2 R) at the junction it heads for (1 when none is left)."""
        assert self.plan is not None
        idx, hops = self.route_index(), self.plan.hops
        return hops[idx][1] if idx < len(hops) else 1

    def reroute_ev(self, turn: int, halted_rows: np.ndarray) -> bool:
        """Re-plan the ambulance from its next junction: ``turn`` there (-1: the best alternative by free-flow
        cost-to-go plus the sensed halted vehicles on the next link, ``halted_rows`` per detector row). Returns
        whether the plan changed."""
        core, plan = self.core, self.plan
        if not self.routable or plan is None or core.ev_done():
            return False
        here = self.route_index()
        locked = core.ev_turn_locked()  # in its last metres before a junction its turn there is fixed
        if turn >= 0 and locked:
            return False  # an explicit turn is for the junction it heads for: too late for that one
        idx = here + int(locked)  # the best alternative: at the first junction still open to choice
        if idx >= len(plan.hops):
            return False
        if turn < 0:
            halted = np.add.reduceat(halted_rows[: self._n_rows], self._row_start)
            turn = plan.best_alternative(idx, halted)
            if turn < 0:
                return False
        if plan.replan(idx, turn):  # refused when it would leave the network away from its destination
            core.set_ev_route(plan.turns(here))
            return True
        return False

    def reroute_traffic(self, detected: np.ndarray, distance_m: np.ndarray, rng) -> int:
        """Turn the ordinary vehicles ahead of the ambulance on its next two links off its path (on its own link
        only those ahead of its detected position); returns how many were rerouted."""
        assert self.plan is not None
        n_app = self.graph.n_approaches
        avoid = np.full(n_app, -1, dtype=np.int64)
        ahead = np.full(n_app, 0.0)
        for k, (approach, turn) in enumerate(self.plan.next_hops(2)):
            avoid[approach] = turn
            ahead[approach] = distance_m[approach] if (k == 0 and detected[approach]) else FAR_M
        return self.core.reroute_traffic(avoid, ahead, REROUTE_MIN_DIST_M, self.turn_cdf, rng.random(256))
