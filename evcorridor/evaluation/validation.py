"""The simulated delay at a fixed-time junction against Webster's and HCM's delay formulas.

One junction (Intersection-v2 with 2 lanes per approach, through traffic only, two phases), the
same demand on every approach, driven by its Webster plan; the simulated mean delay per trip
(``mean_delay_s``, HCM control delay measured as SUMO's tripinfo does) over seeds, against
:func:`~evcorridor.sim.signal_timing.webster_delay_s` and
:func:`~evcorridor.sim.signal_timing.hcm_delay_s` of the plan the controller runs, with the
core's measured saturation flow. Arrivals are Poisson, as both formulas assume; the ambulance
enters in the last two seconds, so it delays nobody. ``python -m evcorridor.evaluation.validation``
prints the table of the docs' traffic-model page.

>>> row = delay_check(600.0, seeds=range(2), horizon_s=300.0)
>>> round(row.degree_of_saturation, 2), row.simulated_s.size
(0.5, 2)
>>> bool(abs(row.simulated_s.mean() / row.webster_s - 1) < 0.15)
True
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
from scipy import stats

from evcorridor.controllers.fixed_time import FixedTimeController
from evcorridor.sim.signal_timing import hcm_delay_s, webster_delay_s

ENV_ID = "EVCorridor/Intersection-v2"
PHASES = (("NT", "NR", "ST", "SR"), ("ET", "ER", "WT", "WR"))
LANES = 2
MEASURED_SATURATION_VPH = 1795.0  # per lane, the urban preset's queue discharge (tests/sim/test_traffic_sanity.py)
WARMUP_S = 300.0
DEMANDS_VPH = (300.0, 500.0, 700.0, 900.0, 1100.0, 1250.0, 1350.0)  # per approach


@dataclass(frozen=True)
class DelayCheck:
    """One demand level: the plan, the simulated delay per seed and both formulas' delay [s/veh]."""

    demand_vph: float  # per approach (both lanes)
    cycle_s: float
    green_s: float  # effective green of each phase
    degree_of_saturation: float  # x = q / (s g / C) per lane
    simulated_s: np.ndarray  # mean_delay_s of each seed
    webster_s: float
    hcm_s: float

    def interval(self, confidence: float = 0.95) -> tuple[float, float]:
        """Return the t interval of the simulated mean delay over the seeds [s/veh]."""
        d = self.simulated_s
        half = stats.t.ppf((1 + confidence) / 2, d.size - 1) * d.std(ddof=1) / np.sqrt(d.size)
        return float(d.mean() - half), float(d.mean() + half)


def delay_check(demand_vph: float, seeds: Iterable[int] = range(20), horizon_s: float = 1800.0) -> DelayCheck:
    """Return the simulated and predicted delay at ``demand_vph`` per approach over ``seeds`` (``horizon_s`` after
    a ``WARMUP_S`` warm-up each)."""
    config = {
        "lanes": LANES,
        "demand_vph": (demand_vph,) * 4,
        "turn_ratios": (0.0, 1.0, 0.0),
        "phases": PHASES,
        "horizon_s": horizon_s,
        "warmup_s": WARMUP_S,
        "ev_entry_time_s": (horizon_s - 2.0, horizon_s - 1.0),
        "sensing": "perfect",
    }
    env = gym.make(ENV_ID, config=config)
    delays = []
    for seed in seeds:
        controller = FixedTimeController.for_env(env)
        obs, _ = env.reset(seed=seed)
        truncated = False
        while not truncated:
            obs, _, _, truncated, info = env.step(controller.predict(obs)[0])
        delays.append(info["metrics"]["mean_delay_s"])
    env.close()
    plan = controller.plan
    cycle, green, lane_flow = plan.cycle_s, plan.green_s[0], demand_vph / LANES
    x = lane_flow / (MEASURED_SATURATION_VPH * green / cycle)
    return DelayCheck(
        demand_vph,
        cycle,
        green,
        x,
        np.array(delays),
        webster_delay_s(cycle, green, lane_flow, MEASURED_SATURATION_VPH),
        hcm_delay_s(cycle, green, lane_flow, MEASURED_SATURATION_VPH),
    )


def delay_table(rows: Iterable[DelayCheck]) -> str:
    """Return the Markdown table of ``rows``: plan, degree of saturation, simulated delay with its interval, and
    each formula with the simulated delay's difference to it."""
    out = [
        "| demand [veh/h per approach] | cycle / green [s] | x | simulated [s/veh], 95% CI | Webster [s/veh] | "
        "simulated / Webster | HCM [s/veh] | simulated / HCM |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        lo, hi = r.interval()
        sim = r.simulated_s.mean()
        out.append(
            f"| {r.demand_vph:,.0f} | {r.cycle_s:.1f} / {r.green_s:.1f} | {r.degree_of_saturation:.2f} | "
            f"{sim:.2f} [{lo:.2f}, {hi:.2f}] | {r.webster_s:.2f} | {sim / r.webster_s:.3f} | {r.hcm_s:.2f} | "
            f"{sim / r.hcm_s:.3f} |"
        )
    return "\n".join(out)


if __name__ == "__main__":
    print(delay_table(delay_check(d) for d in DEMANDS_VPH))
