"""The roundabout's entry capacity against HCM 6th ed.'s model, on its closed-form curve and on the gaps it assumes.

HCM's entry capacity of one entry lane, c = A exp(-B v_c) (:func:`~evcorridor.network.roundabout.
hcm_entry_capacity_vph`), is gap acceptance under random (exponential) circulating headways: drivers enter
into a gap G between two circulating vehicles when G reaches the critical headway t_c, one more per
follow-up headway t_f (:func:`~evcorridor.network.roundabout.hcm_headways_s`). Two checks follow:

- **the curve**: the measured entry flow against c at the measured circulating flow; it holds where the
  circulating headways are random, i.e. where the upstream entries that feed them are not at capacity;
- **the gaps**: the measured entry flow against what HCM's drivers (t_c, t_f) would enter into the gaps of
  the very circulating stream measured, floor((G - t_c) / t_f) + 1 per gap G >= t_c (the run's first and last
  stretches count as gaps): the same model with the
  stream it meets, at any circulating flow (where a saturated upstream entry's discharge makes the stream
  regular, the curve no longer applies; this still does).

The measured entry is arm N's inner entry lane of ``EVCorridor/Roundabout-v3`` with N saturated (3,000 veh/h),
counted as vehicles cross its yield line; the circulating flow is counted where the ring's inner lane meets
its path (``LaneGraph.yield_at_m``), and gaps are measured there, substep by substep. Two layouts of the other
arms' demand ``q`` (veh/h each): ``"all"``, E, S and W at ``q`` with the default turns (circulating traffic
from two unsaturated entries, up to about 500 veh/h past N), and ``"one"``, E alone at ``q``, all through
(circulating traffic from E's entry alone, up to its capacity). ``python -m evcorridor.evaluation.entry_capacity``
prints the table of the docs' traffic-model page.

>>> row = entry_check(1, "one", 600.0, seeds=[0], horizon_s=300.0)
>>> 400 < row.circulating_vph < 700, 0.6 < row.entry_vph / row.hcm_gaps_vph < 1.1
(True, True)
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Literal

import gymnasium as gym
import numpy as np

from evcorridor.network.roundabout import CIRCULATE, ENTER, hcm_entry_capacity_vph, hcm_headways_s
from evcorridor.sim import kernel as K
from evcorridor.sim.core import TrafficCore

ENV_ID = "EVCorridor/Roundabout-v3"
SATURATING_VPH = 3000.0  # arm N's demand: its entry always has a queue
WARMUP_S = 300.0
LAYOUTS = {"all": (0.0, 150.0, 300.0, 450.0), "one": (300.0, 600.0, 900.0, 1200.0)}  # q per layout [veh/h]
Layout = Literal["all", "one"]


@dataclass(frozen=True)
class EntryCheck:
    """One demand point: the measured flows and both HCM predictions, means over seeds [veh/h]."""

    lanes: int
    layout: Layout
    q_vph: float  # demand on each other loaded arm
    entry_vph: float  # crossing the inner entry lane's yield line
    circulating_vph: float  # on the ring's inner lane, past where the entry meets it
    hcm_curve_vph: float  # HCM's c at circulating_vph
    hcm_gaps_vph: float  # what HCM's t_c and t_f admit into the measured gaps


class _Counter:
    """Substep by substep: the circulating vehicles passing the meeting point, the entries crossing the line."""

    def __init__(self, entry_lane: int, ring_path: int, meet_m: float, core: TrafficCore) -> None:
        self.entry_lane, self.ring_path, self.meet_m = entry_lane, ring_path, meet_m
        self.passes: list[float] = []
        self.entries = 0
        self._lane = core.vi[K.I_LANE].copy()
        self._pos = core.vf[K.F_POS].copy()

    def before_substep(self, core: TrafficCore) -> None:
        pass

    def after_substep(self, core: TrafficCore) -> None:
        alive = core.vi[K.I_ALIVE] == 1
        lane, pos = core.vi[K.I_LANE], core.vf[K.F_POS]
        was_past = (self._lane == self.ring_path) & (self._pos >= self.meet_m)
        passed = alive & (lane == self.ring_path) & (pos >= self.meet_m) & ~was_past
        self.passes.extend([core.time] * int(passed.sum()))
        self.entries += int((alive & (self._lane == self.entry_lane) & (lane != self.entry_lane)).sum())
        self._lane, self._pos = lane.copy(), pos.copy()

    def after_second(self, core: TrafficCore) -> None:
        pass


def _measure(lanes: int, layout: Layout, q_vph: float, seed: int, horizon_s: float) -> tuple[float, float, float]:
    """Return (entry, circulating, HCM-on-the-gaps) flows of one seeded run [veh/h]."""
    demand, turns = (
        ((SATURATING_VPH, q_vph, q_vph, q_vph), (0.15, 0.70, 0.15))
        if layout == "all"
        else ((SATURATING_VPH, q_vph, 0.0, 0.0), (0.0, 1.0, 0.0))
    )
    config = {
        "lanes": lanes,
        "demand_vph": demand,
        "turn_ratios": turns,
        "horizon_s": horizon_s,
        "warmup_s": WARMUP_S,
        "sensing": "perfect",
    }
    env = gym.make(ENV_ID, config=config).unwrapped
    env.reset(seed=seed)
    g, core = env.network.graph, env.core
    entry_lane = int(g.approach_lanes[g.approach_at(0, 0), 0])
    ring_path = int(g.conn[int(g.approach_lanes[g.approach_at(0, 1), 0]), CIRCULATE])
    entry_path = int(g.conn[entry_lane, ENTER])
    k = next(i for i in range(g.yield_ptr[entry_path], g.yield_ptr[entry_path + 1]) if g.yield_idx[i] == ring_path)
    counter = _Counter(entry_lane, ring_path, float(g.yield_at_m[k]), core)
    core.attach_monitor(counter)
    start = core.time
    for _ in range(int(horizon_s)):
        env.step(0)
    core.attach_monitor(None)
    critical, follow_up = hcm_headways_s(lanes)
    # (the time before the first pass and after the last is a gap too: with no circulating traffic, all of it)
    gaps = np.diff(np.array([start, *counter.passes, core.time]))
    env.close()
    admitted = np.where(gaps >= critical, np.floor((gaps - critical) / follow_up) + 1.0, 0.0).sum()
    per_hour = 3600.0 / horizon_s
    return counter.entries * per_hour, len(counter.passes) * per_hour, float(admitted) * per_hour


def entry_check(
    lanes: int, layout: Layout, q_vph: float, seeds: Iterable[int] = range(8), horizon_s: float = 1200.0
) -> EntryCheck:
    """Return the entry capacity of a ``lanes``-lane ring with the other arms at ``q_vph`` as ``layout`` loads them,
    measured over ``seeds`` (``horizon_s`` after a ``WARMUP_S`` warm-up each), with both HCM predictions."""
    entry, circulating, gaps = np.mean([_measure(lanes, layout, q_vph, s, horizon_s) for s in seeds], axis=0)
    return EntryCheck(
        lanes, layout, q_vph, float(entry), float(circulating), hcm_entry_capacity_vph(lanes, circulating), float(gaps)
    )


def entry_table(rows: Iterable[EntryCheck]) -> str:
    """Return the Markdown table of ``rows``: the flows measured and the entry flow as a share of each HCM
    prediction."""
    out = [
        "| lanes | other arms | q [veh/h] | circulating v_c [veh/h] | entry [veh/h] | HCM curve [veh/h] | "
        "entry / curve | HCM on the gaps [veh/h] | entry / gaps |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        arms = "E, S, W" if r.layout == "all" else "E only"
        out.append(
            f"| {r.lanes} | {arms} | {r.q_vph:,.0f} | {r.circulating_vph:,.0f} | {r.entry_vph:,.0f} | "
            f"{r.hcm_curve_vph:,.0f} | {r.entry_vph / r.hcm_curve_vph:.2f} | {r.hcm_gaps_vph:,.0f} | "
            f"{r.entry_vph / r.hcm_gaps_vph:.2f} |"
        )
    return "\n".join(out)


if __name__ == "__main__":
    print(entry_table(entry_check(n, lay, q) for n in (1, 2) for lay, qs in LAYOUTS.items() for q in qs))
