"""Routes on the approach graph: the ambulance's plan, cost-to-go, rerouting traffic.

Nodes are approaches, the links into junctions (numbered as the network builder lists them:
``graph.approach_junction``, ``approach_arm``); a turn at an approach leads to the next approach
(``graph.next_approach``) or out of the network (``graph.exit_index``). A route is a sequence of
links ending at an exit (:func:`turns_along`, :meth:`AmbulancePlan.from_links`); the kernel stores
it as the turn taken at each junction, its compact form.

On a 2 x 2 lattice, from the west entry of junction 0 to the east exit of junction 1:

>>> from evcorridor.network.lattice import GridSpec, build_grid
>>> grid = GridSpec(rows=2, cols=2, lanes=2, spacing_x_m=(200.0,), spacing_y_m=(200.0,),
...                 entry_length_m=(100.0,) * 4, exit_length_m=(100.0,) * 4, speed_limit_mps=13.9,
...                 turn_lateral_accel_mps2=2.0, ev_speed_factor=1.3, phases=())
>>> g = build_grid(grid).graph
>>> entry = list(g.entry_approach).index(g.approach_at(0, 3))
>>> plan = AmbulancePlan.from_entry(g, entry, dest_exit=g.exit_at(1, 1), dest=(-1, 0.0))
>>> plan.hops, round(plan.free_flow_s(g), 1)  # (approach, turn): through, through
([(3, 1), (7, 1)], 23.4)
>>> plan.replan(0, 2), plan.hops, round(plan.free_flow_s(g), 1)  # turn right at junction 0 instead: round the block
(True, [(3, 2), (8, 0), (15, 0), (6, 2)], 53.6)
>>> plan.replan(0, 0)  # a left turn there leaves the network away from the destination
False
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from evcorridor.network.lane_graph import KIND_APPROACH, LaneGraph
from evcorridor.sim import kernel as K

HALT_PENALTY_S = 2.0  # rerouting the ambulance: estimated seconds lost per halted vehicle on a next link [s]


def hop_time(graph: LaneGraph, approach: int, turn: int) -> float:
    """Return the ambulance's free-flow time [s] over ``approach`` and its ``turn`` connector,
    on the fastest lane (it may turn from any lane); inf where the approach has no such turn."""
    best = np.inf
    for ln in graph.approach_lanes[approach, : graph.approach_n[approach]]:
        c = graph.conn[ln, turn]
        if c < 0:
            continue
        best = min(best, graph.length[ln] / graph.speed_ev[ln] + graph.length[c] / graph.speed_ev[c])
    return float(best)


def ev_free_flow_time(graph: LaneGraph, entry: int, turns: list[int] | np.ndarray) -> float:
    """Return the ambulance's free-flow time [s] from network entry ``entry`` along ``turns``
    to the network exit they lead to."""
    total = 0.0
    a = int(graph.entry_approach[entry])
    for turn in turns:
        total += hop_time(graph, a, int(turn))
        nxt = int(graph.next_approach[a, turn])
        if nxt < 0:
            ex = graph.exit_lanes[graph.exit_index[a, turn], 0]
            return total + float(graph.length[ex] / graph.speed_ev[ex])
        a = nxt
    return total


def turns_along(graph: LaneGraph, links: list[int] | np.ndarray, exit_index: int) -> np.ndarray:
    """Return the turns (0 L, 1 T, 2 R) that drive approach ``links[0]`` through ``links[1:]`` and out by
    network exit ``exit_index``; ValueError naming the first link that does not lead to the next."""
    links = [int(a) for a in links]
    if not links:
        raise ValueError("a route needs at least one link")
    turns = []
    for here, there in zip(links, [*links[1:], None], strict=True):
        if not 0 <= here < graph.n_approaches:
            raise ValueError(f"route link {here} is not an approach of this network (0..{graph.n_approaches - 1})")
        if there is None:
            ok = [t for t in range(3) if graph.next_approach[here, t] < 0 and graph.exit_index[here, t] == exit_index]
            what = f"exit {exit_index}"
        else:
            ok = [t for t in range(3) if graph.next_approach[here, t] == there]
            what = f"link {there}"
        if not ok:
            raise ValueError(f"route link {here} does not lead to {what}")
        turns.append(ok[0])
    return np.array(turns, dtype=np.int64)


def hop_table(graph: LaneGraph) -> np.ndarray:
    """Return [A, 3] ``hop_time`` of every approach and turn (the same sums, all at once)."""
    lanes = graph.approach_lanes
    ln = np.maximum(lanes, 0)
    conn = graph.conn[ln]  # [A, n_max, 3]
    c = np.maximum(conn, 0)
    total = (graph.length[ln] / graph.speed_ev[ln])[..., None] + graph.length[c] / graph.speed_ev[c]
    column = np.arange(lanes.shape[1])[None, :, None]
    total[(conn < 0) | (column >= graph.approach_n[:, None, None])] = np.inf
    return total.min(axis=1, initial=np.inf)


def next_link_costs(
    next_approach: np.ndarray, hop_s: np.ndarray, ctg: np.ndarray, approach: int, halted_per_approach: np.ndarray
) -> np.ndarray:
    """Return [3] the ambulance's estimated time to its destination [s] by each turn at ``approach``:
    free-flow over the hop, cost-to-go from the next approach, ``HALT_PENALTY_S`` per halted vehicle
    there (inf for a turn leaving the network)."""
    costs = np.full(3, np.inf)
    for t in range(3):
        b = next_approach[approach, t]
        if b >= 0:
            costs[t] = hop_s[approach, t] + ctg[b] + HALT_PENALTY_S * halted_per_approach[b]
    return costs


def cost_to_go(graph: LaneGraph, destination_exit: int) -> np.ndarray:
    """Return [A] the ambulance's free-flow time from each approach's start to leaving
    by ``destination_exit`` (inf where it cannot), by Bellman-Ford on the approach graph."""
    exit_s = float(
        graph.length[graph.exit_lanes[destination_exit, 0]] / graph.speed_ev[graph.exit_lanes[destination_exit, 0]]
    )
    return _bellman_ford(graph, np.where(graph.exit_index == destination_exit, exit_s, np.inf))


def cost_to_approach(graph: LaneGraph, destination: int) -> np.ndarray:
    """Return [A] the free-flow time from each approach's start to the start of approach ``destination`` (0 there,
    inf where it cannot be reached), by Bellman-Ford on the approach graph: a trip ending inside the network."""
    return _bellman_ford(graph, np.full(graph.next_approach.shape, np.inf), destination)


def _bellman_ford(graph: LaneGraph, leaving_s: np.ndarray, destination: int = -1) -> np.ndarray:
    """Return [A] the free-flow cost-to-go of every approach: over its hop (``hop_table``) and on from the next
    approach, or ``leaving_s`` [A, 3] for a turn out of the network; ``destination`` >= 0: 0 at that approach."""
    n_app = graph.approach_lanes.shape[0]
    hop = hop_table(graph)
    nxt = graph.next_approach
    ctg = np.full(n_app, np.inf)
    if destination >= 0:
        ctg[destination] = 0.0
    for _ in range(n_app + 1):
        new = np.min(hop + np.where(nxt >= 0, ctg[np.maximum(nxt, 0)], leaving_s), axis=1)
        if destination >= 0:
            new[destination] = 0.0
        if np.allclose(new, ctg, equal_nan=True) and np.isfinite(new).sum() == np.isfinite(ctg).sum():
            break
        ctg = np.minimum(ctg, new)
    return ctg


def plan_to_approach(graph: LaneGraph, approach: int, ctg: np.ndarray, destination: int) -> list[tuple[int, int]]:
    """Return [(approach, turn), ...] from ``approach`` up to approach ``destination`` (not included), greedy on
    ``ctg`` (:func:`cost_to_approach`); [] when it starts there."""
    plan: list[tuple[int, int]] = []
    a = approach
    for _ in range(graph.approach_lanes.shape[0] + 1):
        if a == destination:
            return plan
        costs = [
            hop_time(graph, a, t) + (ctg[b] if (b := graph.next_approach[a, t]) >= 0 else np.inf) for t in range(3)
        ]
        turn = int(np.argmin(costs))
        plan.append((a, turn))
        a = int(graph.next_approach[a, turn])
    raise RuntimeError("route planning did not reach the destination")


def plan_from(
    graph: LaneGraph, approach: int, ctg: np.ndarray, destination_exit: int, first_turn: int = -1
) -> list[tuple[int, int]]:
    """Return [(approach, turn), ...] from ``approach`` to the destination, greedy on ``ctg``
    (``first_turn`` >= 0 forces the first turn)."""
    plan = []
    a = approach
    for _ in range(graph.approach_lanes.shape[0] + 1):
        if first_turn >= 0 and not plan:
            turn = first_turn
        else:
            costs = []
            for t in range(3):
                b = graph.next_approach[a, t]
                tail = ctg[b] if b >= 0 else (0.0 if graph.exit_index[a, t] == destination_exit else np.inf)
                costs.append(hop_time(graph, a, t) + tail)
            turn = int(np.argmin(costs))
        plan.append((a, turn))
        b = int(graph.next_approach[a, turn])
        if b < 0:
            return plan
        a = b
    raise RuntimeError("route planning did not reach an exit")


@njit(cache=True, error_model="numpy")
def reroute_away(
    vf,
    vi,
    vr,
    order,
    si,
    g_kind,
    g_length,
    g_approach,
    next_approach,
    turn_exists,
    cdf,
    avoid_turn,
    min_dist_m,
    ahead_of_m,
    uniforms,
):
    """Give ordinary vehicles that would follow the ambulance's path a different turn.

    For every ordinary vehicle on an approach ``a`` with ``avoid_turn[a] >= 0`` (the
    ambulance's turn there), more than ``min_dist_m`` before the stop line and closer to
    it than ``ahead_of_m[a]`` (ahead of the ambulance), that plans the same turn: take
    the likelier other turn that exists (``turn_exists`` [A, 3]) and redraw the rest of its route from the turning ratios
    ``cdf``. Returns how many vehicles were rerouted.
    """
    changed = 0
    u = 0
    n_u = uniforms.shape[0]
    route_len = vr.shape[0]
    for k in range(si[K.SI_N]):
        s = order[k]
        if vi[K.I_ALIVE, s] == 0 or vi[K.I_CLASS, s] != K.CLASS_CAR:
            continue
        ln = vi[K.I_LANE, s]
        if g_kind[ln] != KIND_APPROACH:
            continue
        a = g_approach[ln]
        t_avoid = avoid_turn[a]
        dist = g_length[ln] - vf[K.F_POS, s]
        if t_avoid < 0 or vi[K.I_TURN, s] != t_avoid or dist < min_dist_m or dist > ahead_of_m[a]:
            continue
        p_left = cdf[a, 0]
        p_right = 1.0 - cdf[a, 1]
        if t_avoid == 1:
            new = 0 if p_left >= p_right else 2
        else:
            new = 1
        if not turn_exists[a, new]:
            new = 3 - t_avoid - new  # the third turn (a T-junction lacks one)
            if not turn_exists[a, new]:
                continue
        r = vi[K.I_RIDX, s]
        vi[K.I_TURN, s] = new
        vr[r, s] = new
        vi[K.I_WIDE, s] = -1  # a new turn is a new path: its connector is chosen afresh
        b = next_approach[a, new]
        q = r + 1
        while b >= 0 and q < route_len:
            x = uniforms[u % n_u]
            u += 1
            t = 0 if x < cdf[b, 0] else (1 if x < cdf[b, 1] else 2)
            vr[q, s] = t
            b = next_approach[b, t]
            q += 1
        changed += 1
    return changed


@dataclass
class AmbulancePlan:
    """The ambulance's planned path, (approach, turn) per junction from its entry on, and how far the
    operator knows it got (``known``, from the detections; ``version`` counts changes of either).

    Plans are greedy on the free-flow cost-to-go to ``dest_exit``; ``dest`` is the incident's
    (approach, position [m]) when the trip ends inside the network, else (-1, 0)."""

    graph: LaneGraph
    dest_exit: int
    dest: tuple[int, float]
    ctg: np.ndarray
    hops: list[tuple[int, int]]
    hop_s: np.ndarray  # [4J, 3] hop_time of every approach and turn
    known: int = 0
    version: int = 0

    @classmethod
    def from_entry(cls, graph: LaneGraph, entry: int, dest_exit: int, dest: tuple[int, float]) -> AmbulancePlan:
        """Return the fastest free-flow plan from network entry ``entry`` to ``dest_exit``."""
        ctg = cost_to_go(graph, dest_exit)
        hops = plan_from(graph, int(graph.entry_approach[entry]), ctg, dest_exit)
        return cls(graph, dest_exit, dest, ctg, hops, hop_table(graph))

    @classmethod
    def from_links(
        cls, graph: LaneGraph, links: list[int] | np.ndarray, dest_exit: int, dest: tuple[int, float] = (-1, 0.0)
    ) -> AmbulancePlan:
        """Return the plan along ``links`` (approach ids, from the network entry's approach on) out by
        ``dest_exit``; ValueError when the links do not form such a route (see :func:`turns_along`)."""
        turns = turns_along(graph, links, dest_exit)
        hops = [(int(a), int(t)) for a, t in zip(links, turns, strict=True)]
        return cls(graph, dest_exit, dest, cost_to_go(graph, dest_exit), hops, hop_table(graph))

    def links(self) -> list[int]:
        """Return the planned route as links: the approach ids it drives through, in order."""
        return [a for a, _ in self.hops]

    def turns(self, start: int = 0) -> np.ndarray:
        """Return the planned turns from plan index ``start`` on."""
        return np.array([t for _, t in self.hops[start:]], dtype=np.int64)

    def next_hops(self, k: int) -> list[tuple[int, int]]:
        """Return the next ``k`` (approach, turn) from the ambulance's last known approach on."""
        return self.hops[self.known : self.known + k]

    def free_flow_s(self, ref: LaneGraph) -> float:
        """Return the ambulance's free-flow time [s] along the plan on graph ``ref`` (clear weather)."""
        dest_approach, dest_pos = self.dest
        total = 0.0
        for a, t in self.hops:
            if a == dest_approach:
                lane = ref.approach_lanes[a, 0]
                return total + dest_pos / float(ref.speed_ev[lane])
            total += hop_time(ref, a, t)
        ex = ref.exit_lanes[self.dest_exit, 0]
        return total + float(ref.length[ex] / ref.speed_ev[ex])

    def note_detections(self, detected: np.ndarray, reporting: bool, done: bool) -> None:
        """Move ``known`` to the furthest planned approach the ambulance detectors report (or to the
        end once the ambulance is done): the operator knows the plan, detections tell how far it got."""
        if reporting:  # no report anywhere: nothing learnt
            for idx in range(self.known, len(self.hops)):
                if detected[self.hops[idx][0]] and idx != self.known:
                    self.known = idx
                    self.version += 1
        if done and self.known != len(self.hops) - 1:
            self.known = len(self.hops) - 1
            self.version += 1

    def remaining_approaches(self) -> list[int]:
        """Return the planned approaches from the known one on."""
        return [a for a, _ in self.hops[self.known :]]

    def best_alternative(self, idx: int, halted_per_approach: np.ndarray) -> int:
        """Return the best turn other than the planned one at plan index ``idx`` by free-flow time
        plus cost-to-go plus ``HALT_PENALTY_S`` per halted vehicle on the next link (-1: none)."""
        approach, current = self.hops[idx]
        costs = next_link_costs(self.graph.next_approach, self.hop_s, self.ctg, approach, halted_per_approach)
        costs[current] = np.inf
        return int(np.argmin(costs)) if np.isfinite(costs).any() else -1

    def replan(self, idx: int, turn: int) -> bool:
        """Take ``turn`` at plan index ``idx`` and plan greedily from there; refused (False) when the
        turn leaves the network away from the destination."""
        g = self.graph
        approach = self.hops[idx][0]
        if g.next_approach[approach, turn] < 0 and g.exit_index[approach, turn] != self.dest_exit:
            return False
        self.hops = self.hops[:idx] + plan_from(g, approach, self.ctg, self.dest_exit, first_turn=turn)
        self.version += 1
        return True
