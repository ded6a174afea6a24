"""Episode metrics: accumulated from the core's counters, reported in ``info["metrics"]``.

Keys are stable and carry their unit in the name (``_s``, ``_veh``, ``_vph``). The measured
window is the episode: from the first decision (``warmup_s`` after reset) to the last,
``horizon_s`` later. Times are on the simulation clock (seconds since reset, warm-up included);
scheduled times are on the substep clock (rounded up to a multiple of ``1 / simulation_frequency_hz``).

**Trip delay** (HCM control delay measured as SUMO's tripinfo does). A trip runs from a vehicle's
scheduled arrival at its network entry to its arrival at its destination (a network exit; for
the ambulance, possibly an incident site):

    delay = depart delay + time loss = arrival - scheduled arrival - free-flow time

- depart delay = depart - scheduled arrival: time waiting in the entry backlog until the entry
  has room (SUMO's ``departDelay``; counted as delay, as RESCO counts vehicles that could not enter);
- time loss = (arrival - depart) - free-flow time (SUMO's ``timeLoss``);
- free-flow time = the sum over the lanes driven of length / reference speed, where the reference
  speed on a lane is the vehicle's desired speed there in clear weather: speed limit x its
  desired-speed factor for cars; for the ambulance ``ev_speed_factor`` x speed limit on straight
  lanes and the turn speed ``sqrt(turn_lateral_accel_mps2 * radius)`` on turn paths, as the core
  drives it. The reference has no acceleration: braking to a turn speed and accelerating after
  it count as delay (in an empty network, default geometry, an ambulance loses 4.4 s on a left
  and 6.9 s on a right turn, 0 going straight), as they do in SUMO. In rain or snow vehicles
  drive slower than the clear-weather reference, so the weather shows as delay.

The arrival at the destination is the moment the front bumper crosses the end point,
interpolated within the substep; per substep the core counts ``dt - sum(d_i / v_ref_i)`` over
the lanes driven, so the counted losses add up to the definition exactly. A substep's term is
negative where a vehicle drives faster than its reference (entering a turn above the turn speed
with the ``highway-env`` preset, which does not brake for turns); the step rewards ``ev_delay``
and ``others_delay`` are these terms summed over the step (backlog waiting included).

**Which trips.** The trips of the window are those of every ordinary vehicle present at some
time during it: the trips completed in the window (arrived at their destination during it; the
whole trip counts, also a part before the window) and the trips still under way at its end (in
the network, or waiting in an entry backlog), which count with the delay they have so far. This
is SUMO's fair comparison of runs with a fixed end (tripinfo with unfinished trips written, and
the depart delay of vehicles not yet inserted): a controller cannot lower it by holding vehicles
back until after the end, as it could lower a mean over completed trips only.

- ``mean_delay_s``: mean trip delay over the trips of the window; ``los`` is graded from it.
- ``approach_delay_s``: per network entry (in entry order; Intersection-v2: N, E, S, W),
  ``mean_delay_s`` over the trips that entered there (0 where there were none);
  ``approach_trips_veh``: their numbers (their sum is ``vehicles_served``).
- ``completed_veh`` / ``completed_delay_s``: the trips completed in the window and their mean
  delay (SUMO's default tripinfo statistics).
- ``unfinished_veh`` / ``unfinished_delay_s``: the trips under way at the end and their mean
  delay so far (depart delay so far plus time loss so far).
- ``vehicles_served``: ordinary vehicles present at the start (network and backlogs) plus arrivals
  during the window: the number of trips of the window.
- ``throughput_vph``: ``completed_veh`` per hour of the window.
- ``los``: HCM level of service from ``mean_delay_s``.
- ``ev_response_time_s``: ambulance arrival at its destination minus its scheduled entry (waiting at
  a blocked entry included); censored at the end of the window if it is still on its way.
- ``ev_delay_s``: its trip delay, as above (``ev_response_time_s - ev_free_flow_s``); censored: the
  time it lost so far.
- ``ev_free_flow_s``: the free-flow time of the lanes it drove (completed), else of its planned path.
- ``ev_stops``: times its speed fell below the halt speed.
- ``ev_completed``: whether it reached its destination before the end of the window.
- ``mean_queue_veh``: halted vehicles (below the halt speed) on all approaches plus all entry
  backlogs, summed, at the end of each step, mean over the steps.
- ``mean_queue_per_approach_veh``: ``mean_queue_veh`` divided by the number of approaches (4 per
  junction): the same count per approach, comparable with ``max_queue_veh``.
- ``max_queue_veh``: the largest single-approach queue (with its entry backlog) at the end of any step.
- ``collisions``: overlaps between vehicles of a lane (0 by construction; asserted).
- ``red_violations``: ordinary vehicles crossing a stop line on red (0; asserted).

Corridor-v2 and Grid-v2 add, per junction (lists in junction order, over the window):
``junction_delay_s`` (time loss on its approaches and in its box per vehicle crossing it),
``junction_mean_queue_veh`` (halted vehicles on its approaches, backlogs included, mean over
decisions), ``junction_spillback_events`` / ``junction_spillback_s`` (a vehicle with green
held because its exit link is full: onsets / seconds), ``ev_junction_stops`` and
``ev_junction_time_lost_s``; and ``spillback_events`` (total), ``ev_path`` (junctions the
ambulance crossed, in order), ``fuel_l`` and ``co2_kg`` (ordinary traffic, HBEFA3),
``ev_detection_precision`` / ``ev_detection_recall`` (this episode's sensor counts; pool the
counts across episodes rather than averaging these ratios).

**Trip records.** With ``trip_records=True`` in the config, ``env.unwrapped.trip_records()`` (and
``info["trips"]`` on the last step) lists one dict per trip, as SUMO's tripinfo with unfinished
trips written: the trips of the window, completed ones first, then those under way at the time
of the call.
Fields: ``trip_id`` (the vehicle's place in the episode's demand: cars numbered by entry, then
by scheduled arrival; the ambulance after them; the same vehicle on every controller for a
seed), ``vclass`` (``"car"``, ``"ambulance"``), ``origin`` (entry), ``destination`` (network exit,
-1 an incident site, None unfinished), ``entry_time_s`` (scheduled arrival at the entry),
``depart_s`` (insertion; None still in the backlog), ``arrival_s`` (at the destination; None
unfinished), ``duration_s``, ``depart_delay_s``, ``time_loss_s``, ``free_flow_s``, ``delay_s``
(as defined above; so far for unfinished trips), ``stops`` (speed falling below the halt
speed), ``waiting_time_s`` (time below the halt speed, in the network), ``route`` (approaches
whose stop lines it crossed, in order; its junction is ``graph.approach_junction[approach]``), ``completed``. The
metrics above can be recomputed from them exactly.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from evcorridor.network.lane_graph import KIND_EXIT
from evcorridor.scenario.config import RewardWeights
from evcorridor.sim import kernel as K
from evcorridor.sim.core import TrafficCore

HCM_LOS = ((10.0, "A"), (20.0, "B"), (35.0, "C"), (55.0, "D"), (80.0, "E"))


def level_of_service(delay_s: float) -> str:
    """Return the HCM signalized-intersection level of service for a control delay [s/veh].

    >>> level_of_service(8.0), level_of_service(27.0), level_of_service(95.0)
    ('A', 'C', 'F')
    """
    for bound, letter in HCM_LOS:
        if delay_s <= bound:
            return letter
    return "F"


@dataclass
class EpisodeAccumulator:
    """What the metrics need from the start of the window, and running sums over its decisions."""

    t0: float = 0.0  # start of the window [s]
    served_at_start: int = 0  # ordinary vehicles present (network + backlogs) at the start
    arrived_before: int = 0  # arrivals up to the start
    trips0: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # core.trip_sum at the start
    jf0: np.ndarray = field(default_factory=lambda: np.zeros((0, K.NJF)))  # core.jf at the start
    records0: int = 0  # trip records collected before the start
    queue_sum: float = 0.0
    max_queue: float = 0.0
    steps: int = 0

    @classmethod
    def start(cls, core: TrafficCore) -> EpisodeAccumulator:
        """Return an accumulator for an episode starting at the core's current time."""
        cars = (core.vi[K.I_ALIVE] == 1) & (core.vi[K.I_CLASS] == K.CLASS_CAR)
        t = core.time + 1e-9
        return cls(
            t0=core.time,
            served_at_start=int(cars.sum()) + int(core.backlog().sum()),
            arrived_before=int((core.arrivals.time <= t).sum()),
            trips0=core.trip_sum.copy(),
            jf0=core.jf.copy(),
            records0=core.trip_table()[0].shape[1] if core.trip_records else 0,
        )

    def add_step(self, total_queue: float, max_queue: float) -> None:
        """Record one decision step's queues (summed over approaches, largest approach)."""
        self.queue_sum += total_queue
        if max_queue > self.max_queue:
            self.max_queue = max_queue
        self.steps += 1

    def junction_stats(self, core: TrafficCore) -> np.ndarray:
        """Return the per-junction counters ``jf`` accumulated over the window."""
        return core.jf - self.jf0


REWARD_COMPONENTS = ("ev_delay", "others_delay", "queue", "switch")  # the keys of info["rewards"]


def zero_rewards() -> dict[str, float]:
    """Return the reward components of a step in which nothing happened (a fresh dict; reset's info)."""
    return dict.fromkeys(REWARD_COMPONENTS, 0.0)


def step_rewards(core: TrafficCore, switches_before: int, total_queue: float) -> dict[str, float]:
    """Return this step's reward components (documented in the env docstrings)."""
    return {
        "ev_delay": float(core.sf[K.SF_EV_LOSS_STEP]),
        "others_delay": float(core.sf[K.SF_LOSS_STEP]),
        "queue": float(total_queue),
        "switch": float(core.si[K.SI_SWITCHES] - switches_before),
    }


def weighted_reward(rewards: dict[str, float], w: RewardWeights) -> float:
    """Return -sum(weight * component).

    >>> from evcorridor.scenario.config import RewardWeights
    >>> step = {"ev_delay": 1.0, "others_delay": 30.0, "queue": 12.0, "switch": 1.0}
    >>> round(weighted_reward(step, RewardWeights()), 2)  # -(20 x 1 + 0.02 x 30 + 0 x 12 + 0.1 x 1)
    -20.7
    """
    return -(
        w.ev_delay * rewards["ev_delay"]
        + w.others_delay * rewards["others_delay"]
        + w.queue * rewards["queue"]
        + w.switch * rewards["switch"]
    )


def _unfinished_cars(core: TrafficCore) -> tuple[np.ndarray, np.ndarray]:
    """Return per entry the number of ordinary vehicles under way (in the network or waiting in
    the backlog) and the sum of their delays so far."""
    vf, vi = core.vf, core.vi
    n_entries = core.trip_sum.shape[0]
    cars = np.flatnonzero((vi[K.I_ALIVE] == 1) & (vi[K.I_CLASS] == K.CLASS_CAR))
    origin = vi[K.I_ORIGIN, cars]
    delay = vf[K.F_DEPART, cars] - vf[K.F_ARRIVE, cars] + vf[K.F_LOSS, cars]
    a = core.arrivals
    waiting = (a.time <= core.time + 1e-9) & (np.arange(a.time.shape[1])[None, :] >= core.arr_ptr[:, None])
    count = np.bincount(origin, minlength=n_entries) + waiting.sum(axis=1)
    total = np.bincount(origin, delay, minlength=n_entries) + np.where(waiting, core.time - a.time, 0.0).sum(axis=1)
    return count.astype(np.float64), total


def episode_metrics(core: TrafficCore, acc: EpisodeAccumulator, ev_free_flow_s: float) -> dict[str, Any]:
    """Return the metrics every env reports (keys in the module docstring); ``ev_free_flow_s`` is
    the ambulance's planned free-flow time (used while it has not arrived)."""
    t_now = core.time
    ev_state = int(core.si[K.SI_EV_STATE])
    spawn = float(core.sf[K.SF_EV_SPAWN])
    completed = ev_state == K.EV_DONE
    end = float(core.sf[K.SF_EV_EXIT]) if completed else t_now
    pending = ev_state == K.EV_PENDING
    response = 0.0 if pending else end - spawn
    ev_delay = 0.0 if pending else float(core.sf[K.SF_EV_LOSS])
    ev_free = response - ev_delay if completed else ev_free_flow_s
    arrived = int((core.arrivals.time <= t_now + 1e-9).sum()) - acc.arrived_before
    trips = core.trip_sum - acc.trips0
    done_n, done_delay = trips[:, K.TS_N], trips[:, K.TS_DELAY]
    open_n, open_delay = _unfinished_cars(core)
    all_n, all_delay = done_n + open_n, done_delay + open_delay
    mean_delay = _mean(all_delay.sum(), all_n.sum())
    hours = max(acc.steps, 1) / 3600.0
    mean_queue = float(acc.queue_sum) / max(acc.steps, 1)
    return {
        "ev_response_time_s": response,
        "ev_free_flow_s": ev_free,
        "ev_delay_s": ev_delay,
        "ev_stops": int(core.si[K.SI_EV_STOPS]),
        "ev_completed": bool(completed),
        "mean_delay_s": mean_delay,
        "approach_delay_s": [_mean(d, n) for d, n in zip(all_delay, all_n, strict=True)],
        "approach_trips_veh": all_n.astype(int).tolist(),
        "completed_veh": int(done_n.sum()),
        "completed_delay_s": _mean(done_delay.sum(), done_n.sum()),
        "unfinished_veh": int(open_n.sum()),
        "unfinished_delay_s": _mean(open_delay.sum(), open_n.sum()),
        "mean_queue_veh": mean_queue,
        "mean_queue_per_approach_veh": mean_queue / core.graph.n_approaches,
        "max_queue_veh": float(acc.max_queue),
        "throughput_vph": float(done_n.sum()) / hours,
        "vehicles_served": acc.served_at_start + arrived,
        "collisions": int(core.si[K.SI_COLLISIONS]),
        "red_violations": int(core.si[K.SI_RED_VIOLATIONS]),
        "los": level_of_service(mean_delay),
    }


def _mean(total: float, n: float) -> float:
    return float(total) / float(n) if n else 0.0


def trip_records(core: TrafficCore, acc: EpisodeAccumulator) -> list[dict[str, Any]]:
    """Return the episode's trip records (fields in the module docstring): trips completed in the
    window, then the trips unfinished now (in the network, then in the backlogs)."""
    f, route = core.trip_table()
    f, route = f[:, acc.records0 :], route[:, acc.records0 :]
    g = core.graph
    offset = np.concatenate([[0], np.cumsum(core.arrivals.count)])
    ev_id = int(offset[-1])
    exit_of = np.full(g.n_lanes, -1, dtype=np.int64)
    for x, lanes in enumerate(g.exit_lanes):
        exit_of[lanes[lanes >= 0]] = x
    out: list[dict[str, Any]] = []

    def record(origin, index, vclass, entry, depart, arrival, loss, stops, wait, path, dest) -> dict[str, Any]:
        ev = vclass == K.CLASS_EV
        done = arrival is not None
        until = arrival if done else core.time
        depart_delay = (depart if depart is not None else until) - entry
        duration = None if depart is None or not done else arrival - depart
        return {
            "trip_id": ev_id if ev else int(offset[origin] + index),
            "vclass": "ambulance" if ev else "car",
            "origin": int(origin),
            "destination": dest,
            "entry_time_s": float(entry),
            "depart_s": None if depart is None else float(depart),
            "arrival_s": None if not done else float(arrival),
            "duration_s": None if duration is None else float(duration),
            "depart_delay_s": float(depart_delay),
            "time_loss_s": float(loss),
            "free_flow_s": None if duration is None else float(duration - loss),
            "delay_s": float(depart_delay + loss),
            "stops": int(stops),
            "waiting_time_s": float(wait),
            "route": [int(a) for a in path],
            "completed": done,
        }

    for k in range(f.shape[1]):
        c = f[:, k]
        lane = int(c[K.TR_LANE])
        nj = int(c[K.TR_NJ])
        out.append(
            record(
                int(c[K.TR_ORIGIN]),
                int(c[K.TR_INDEX]),
                int(c[K.TR_CLASS]),
                c[K.TR_ARRIVE],
                c[K.TR_DEPART],
                c[K.TR_EXIT],
                c[K.TR_LOSS],
                c[K.TR_STOPS],
                c[K.TR_WAIT],
                route[: min(nj, route.shape[0]), k],
                int(exit_of[lane]) if g.kind[lane] == KIND_EXIT else -1,
            )
        )
    vf, vi = core.vf, core.vi
    moving = np.flatnonzero((vi[K.I_ALIVE] == 1) & (vi[K.I_CLASS] != K.CLASS_PARKED))
    for s in sorted(moving, key=lambda s: (vf[K.F_ARRIVE, s], vi[K.I_ORIGIN, s])):
        nj = min(int(vi[K.I_NJ, s]), core.vh.shape[0])
        out.append(
            record(
                vi[K.I_ORIGIN, s],
                vi[K.I_TRIP, s],
                vi[K.I_CLASS, s],
                vf[K.F_ARRIVE, s],
                vf[K.F_DEPART, s],
                None,
                vf[K.F_LOSS, s],
                vi[K.I_STOPS, s],
                vf[K.F_WAIT, s],
                core.vh[:nj, s],
                None,
            )
        )
    if core.si[K.SI_EV_STATE] == K.EV_WAITING:
        spawn = float(core.sf[K.SF_EV_SPAWN])
        out.append(record(core.si[K.SI_EV_APPROACH], -1, K.CLASS_EV, spawn, None, None, 0.0, 0, 0.0, [], None))
    a = core.arrivals
    t = core.time + 1e-9
    for e in range(a.time.shape[0]):
        for q in range(int(core.arr_ptr[e]), int(a.count[e])):
            if a.time[e, q] > t:
                break
            out.append(record(e, q, K.CLASS_CAR, a.time[e, q], None, None, 0.0, 0, 0.0, [], None))
    return out
