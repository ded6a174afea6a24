"""Webster's fixed-time signal timing from the configured demand.

Webster (1958): optimum cycle C0 = (1.5 L + 5) / (1 - Y), with L the total lost time
per cycle and Y the sum over phases of the critical flow ratio y = q / s of each
phase; effective greens are split in proportion to y. Here the lost time of a phase
is its clearance (yellow + all-red), and s is the core's measured saturation flow. The delay
such a plan gives, by Webster's formula and by HCM's: :func:`webster_delay_s`, :func:`hcm_delay_s`
(the simulated delay is checked against both in :mod:`evcorridor.evaluation.validation`).

>>> cfg = IntersectionConfig()  # 900 / 600 veh/h on N-S / E-W, 3 lanes
>>> plan = webster_plan(cfg, (("NT", "NR", "ST", "SR"), ("NL", "SL"), ("ET", "ER", "WT", "WR"), ("EL", "WL")))
>>> [round(y, 3) for y in plan.flow_ratios]  # critical q / s per phase
[0.25, 0.075, 0.167, 0.05]
>>> round(plan.cycle_s, 1)  # (1.5 x 20 s lost + 5) / (1 - 0.542)
76.4
>>> plan.phase_at(0.0), plan.phase_at(40.0), plan.phase_at(76.4 + 40.0)
(0, 1, 1)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from evcorridor.network.build import permitted_lanes
from evcorridor.network.lane_graph import PERM_NORMAL, LaneGraph
from evcorridor.network.spec import movement_code
from evcorridor.scenario.config import IntersectionConfig

SATURATION_FLOW_VPH = 1800.0  # per lane, the urban preset's measured discharge (tests/sim)
MAX_CYCLE_S = 180.0  # practical upper bound when demand approaches capacity


def webster_delay_s(cycle_s: float, green_s: float, flow_vph: float, saturation_vph: float) -> float:
    """Return Webster's (1958) mean delay per vehicle [s] of a lane with random arrivals under a fixed-time
    signal: ``C (1 - l)^2 / (2 (1 - l x)) + x^2 / (2 q (1 - x)) - 0.65 (C / q^2)^(1/3) x^(2 + 5 l)`` with
    ``l = g / C`` and degree of saturation ``x = q / (s l)`` (inf at or above capacity).

    >>> round(webster_delay_s(60.0, 27.0, 540.0, 1800.0), 2)  # x = 0.67
    15.8
    """
    lam, q, s = green_s / cycle_s, flow_vph / 3600.0, saturation_vph / 3600.0
    x = q / (s * lam)
    if x >= 1.0:
        return float("inf")
    uniform = cycle_s * (1 - lam) ** 2 / (2 * (1 - lam * x))
    return uniform + x**2 / (2 * q * (1 - x)) - 0.65 * (cycle_s / q**2) ** (1 / 3) * x ** (2 + 5 * lam)


HCM_ANALYSIS_PERIOD_H = 0.25  # T of HCM's incremental delay
HCM_PRETIMED_K = 0.5  # its incremental delay factor for pretimed control


def hcm_delay_s(cycle_s: float, green_s: float, flow_vph: float, saturation_vph: float) -> float:
    """Return HCM 6th edition's control delay per vehicle [s] of a lane under pretimed control, random arrivals
    (progression factor 1), no initial queue: uniform ``d1 = 0.5 C (1 - l)^2 / (1 - min(1, x) l)`` plus
    incremental ``d2 = 900 T ((x - 1) + sqrt((x - 1)^2 + 8 k I x / (c T)))`` with ``T`` = 0.25 h, ``k`` = 0.5,
    ``I`` = 1 and capacity ``c = s l``.

    >>> round(hcm_delay_s(60.0, 27.0, 540.0, 1800.0), 2)
    17.28
    """
    lam = green_s / cycle_s
    capacity = saturation_vph * lam
    x = flow_vph / capacity
    t = HCM_ANALYSIS_PERIOD_H
    uniform = 0.5 * cycle_s * (1 - lam) ** 2 / (1 - min(1.0, x) * lam)
    incremental = 900 * t * ((x - 1) + np.sqrt((x - 1) ** 2 + 8 * HCM_PRETIMED_K * x / (capacity * t)))
    return float(uniform + incremental)


@dataclass(frozen=True)
class FixedTimePlan:
    """A cycle: phase ``p`` is requested for ``slot_s[p]`` seconds (green + clearance)."""

    cycle_s: float
    green_s: tuple[float, ...]  # effective green per phase [s]
    slot_s: tuple[float, ...]  # green + yellow + all-red per phase [s]
    flow_ratios: tuple[float, ...]  # critical y = q / s per phase

    def phase_at(self, t: float) -> int:
        """Return the phase requested ``t`` seconds into the plan."""
        u = t % self.cycle_s
        for p, slot in enumerate(self.slot_s):
            if u < slot:
                return p
            u -= slot
        return len(self.slot_s) - 1


def lane_flows(cfg: IntersectionConfig) -> np.ndarray:
    """Return [4, n, 3] hourly flows per approach, lane and turn (movement flow split
    equally over the lanes that serve it)."""
    n = cfg.lanes
    flows = np.zeros((4, n, 3))
    for a in range(4):
        for turn in range(3):
            lanes = permitted_lanes(n, turn)
            flows[a, list(lanes), turn] += cfg.demand_vph[a] * cfg.turn_ratios[turn] / len(lanes)
    return flows


def webster_plan(cfg: IntersectionConfig, phases: tuple[tuple[str, ...], ...]) -> FixedTimePlan:
    """Return Webster's fixed-time plan for ``cfg``'s demand and ``phases``."""
    served = [{movement_code(m) for m in phase} for phase in phases]
    return webster_from_flows(lane_flows(cfg), served, cfg.yellow_s + cfg.all_red_s, cfg.min_green_s)


def webster_from_flows(
    flows: np.ndarray,
    served: list[set[tuple[int, int]]],
    clearance_s: float,
    min_green_s: float,
    cycle_s: float | None = None,
) -> FixedTimePlan:
    """Return Webster's plan for one junction: ``flows`` [k, n, 3] veh/h per approach (row), lane and
    turn; ``served`` the movements (row, turn) of each phase; ``cycle_s`` imposes a cycle (a
    coordinated system's common one) instead of the junction's own optimum."""
    lane_total = flows.sum(axis=2)  # [k, n]
    ratios = []
    for movements in served:
        y = 0.0
        for a in range(flows.shape[0]):
            for i in range(flows.shape[1]):
                if any((a, t) in movements and flows[a, i, t] > 0 for t in range(3)):
                    y = max(y, lane_total[a, i] / SATURATION_FLOW_VPH)
        ratios.append(y)
    n_p = len(served)
    lost = clearance_s * n_p
    big_y = sum(ratios)
    if cycle_s is not None:
        cycle = cycle_s
    elif big_y < 0.95:
        cycle = min((1.5 * lost + 5.0) / (1.0 - big_y), MAX_CYCLE_S)
    else:
        cycle = MAX_CYCLE_S
    cycle = max(cycle, lost + min_green_s * n_p)
    green_total = cycle - lost
    if big_y > 0 and cycle_s is not None:
        greens = _split_with_floor(green_total, ratios, min_green_s)  # the sum stays the imposed cycle
    elif big_y > 0:
        greens = [float(max(green_total * y / big_y, min_green_s)) for y in ratios]
    else:
        greens = [green_total / n_p] * n_p
    slots = tuple(float(g + clearance_s) for g in greens)
    return FixedTimePlan(float(sum(slots)), tuple(greens), slots, tuple(float(y) for y in ratios))


def _split_with_floor(total: float, ratios: list[float], floor: float) -> list[float]:
    """Return greens summing to ``total``, in proportion to ``ratios`` but none below ``floor``."""
    fixed = [False] * len(ratios)
    while True:
        rest = total - floor * sum(fixed)
        weight = sum(y for y, f in zip(ratios, fixed, strict=True) if not f)
        greens = [
            floor if f else (rest * y / weight if weight > 0 else floor) for y, f in zip(ratios, fixed, strict=True)
        ]
        low = [not f and g < floor for g, f in zip(greens, fixed, strict=True)]
        if not any(low):
            return [float(g) for g in greens]
        fixed = [f or lo for f, lo in zip(fixed, low, strict=True)]


def approach_flows(
    next_approach: np.ndarray, entry_approach: np.ndarray, entry_vph: np.ndarray, turn_ratios: np.ndarray
) -> np.ndarray:
    """Return [A, 3] expected veh/h per approach and turn of a network: the entry demand carried
    downstream by each approach's turn ratios (``next_approach[a, turn]``, -1 an exit), the
    solution of f = d + M^T f."""
    n_a = next_approach.shape[0]
    carry = np.zeros((n_a, n_a))  # carry[b, a]: share of b's flow that goes on to a
    for b in range(n_a):
        for t in range(3):
            a = int(next_approach[b, t])
            if a >= 0:
                carry[b, a] += turn_ratios[b, t]
    d = np.zeros(n_a)
    np.add.at(d, entry_approach, entry_vph)
    f = np.linalg.solve(np.eye(n_a) - carry.T, d)
    return f[:, None] * turn_ratios


def junction_lane_flows(graph: LaneGraph, approach_vph: np.ndarray, j: int) -> np.ndarray:
    """Return [k, n_max, 3] veh/h per approach of junction ``j`` (``graph.junction_approaches(j)``, arm order),
    lane and turn: each approach's turn flow (``approach_vph`` [A, 3], from :func:`approach_flows`) split
    equally over the lanes whose usual path serves that turn."""
    approaches = graph.junction_approaches(j)
    flows = np.zeros((len(approaches), graph.approach_lanes.shape[1], 3))
    for row, a in enumerate(approaches):
        for t in range(3):
            lanes = [
                i
                for i in range(int(graph.approach_n[a]))
                if (c := int(graph.conn[graph.approach_lanes[a, i], t])) >= 0 and graph.perm[c] == PERM_NORMAL
            ]
            for i in lanes:
                flows[row, i, t] += approach_vph[a, t] / len(lanes)
    return flows


def junction_served(graph: LaneGraph, j: int) -> list[set[tuple[int, int]]]:
    """Return per phase of junction ``j`` the movements it serves as (row, turn), rows as in
    :func:`junction_lane_flows`."""
    approaches = graph.junction_approaches(j)
    return [
        {
            (row, t)
            for row, a in enumerate(approaches)
            for t in range(3)
            if (m := graph.local_movement(int(a), t)) >= 0 and graph.phase_movements[j, p, m]
        }
        for p in range(int(graph.n_phases[j]))
    ]
