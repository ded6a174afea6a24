"""Seeded exogenous demand: Poisson arrivals per entry, drawn for the whole episode.

Arrivals are drawn once at reset, independently of what the controller does, so every
controller evaluated on a seed faces exactly the same vehicles (common random numbers).
Each arrival carries its route: the turn it takes at every junction until it leaves,
drawn from the turning ratios of each approach it reaches (as SUMO's jtrrouter does).
A time-of-day profile scales the rate over the episode (non-homogeneous Poisson
arrivals, drawn by thinning).

>>> rng = np.random.default_rng(0)
>>> arrivals = poisson_arrivals(rng, np.array([720.0, 360.0]), np.array([0.2, 0.7, 0.1]), 600.0)
>>> arrivals.count.tolist()  # about 720 and 360 veh/h over 10 minutes
[124, 40]
>>> arrivals.time[0, :3].round(1).tolist(), arrivals.turn[0, :5].tolist()  # sorted times [s]; turns 0 L 1 T 2 R
([1.6, 8.8, 9.6], [1, 1, 1, 2, 1])
>>> demand_profile("am_peak", warmup_s=120.0, horizon_s=600.0)  # (time [s], rate factor)
((0.0, 0.6), (120.0, 0.8), (420.0, 1.5), (720.0, 0.8))
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

V0_FACTOR_RANGE = (0.85, 1.0)  # desired speed / speed limit of ordinary drivers
THROUGH = 1


@dataclass
class ArrivalSchedule:
    """Arrivals per entry ``a``: times [s], routes, desired-speed factors; ``count[a]`` valid."""

    time: np.ndarray  # float64 [A, K], sorted per entry, inf past count
    route: np.ndarray  # int64 [A, K, R] turn at each junction on the way
    v0_factor: np.ndarray  # float64 [A, K]
    count: np.ndarray  # int64 [A]
    # int64 [A, K] the approach a trip ends on, inside the network (its route's last junction is the one before
    # it), -1: it leaves by an exit; None: every trip does
    dest_approach: np.ndarray | None = None
    dest_m: np.ndarray | None = None  # float64 [A, K] ... how far along that approach it ends [m]

    def __post_init__(self) -> None:
        # a [A, K] array of turns is a single-junction route
        self.route = np.asarray(self.route, dtype=np.int64)
        if self.route.ndim == 2:
            self.route = self.route[:, :, None]
        shape = np.shape(self.time)
        self.dest_approach = (
            np.full(shape, -1, dtype=np.int64) if self.dest_approach is None else np.asarray(self.dest_approach)
        )
        self.dest_m = np.zeros(shape) if self.dest_m is None else np.asarray(self.dest_m, dtype=np.float64)

    @property
    def turn(self) -> np.ndarray:
        """First turn of every arrival, [A, K]."""
        return self.route[:, :, 0]


def profile_factor(t: np.ndarray, profile: tuple[tuple[float, float], ...]) -> np.ndarray:
    """Return the demand multiplier at times ``t`` [s]: linear between (time, factor) points."""
    if not profile:
        return np.ones_like(t, dtype=np.float64)
    pts = np.array(profile, dtype=np.float64)
    return np.interp(t, pts[:, 0], pts[:, 1])


def sample_routes(
    rng: np.random.Generator,
    start_approach: np.ndarray,
    next_approach: np.ndarray,
    turn_ratios: np.ndarray,
    route_len: int,
) -> np.ndarray:
    """Return [k, route_len] turns for walks from ``start_approach`` until they leave.

    ``next_approach[a, turn]`` is the approach reached (-1: leaves the network) and
    ``turn_ratios[a]`` the turn probabilities at approach ``a``. Walks longer than
    ``route_len`` junctions are redrawn; entries past a walk's end are through (unused).
    """
    k = len(start_approach)
    routes = np.full((k, route_len), THROUGH, dtype=np.int64)
    todo = np.arange(k)
    cdf = np.cumsum(turn_ratios, axis=1)
    # a turn of ratio 0 is never drawn, rounding aside (a T-junction's missing turn): the first turn with a
    # positive ratio replaces it
    first = np.argmax(turn_ratios > 0, axis=1)
    for _attempt in range(100):
        if todo.size == 0:
            return routes
        cur = start_approach[todo].copy()
        done = np.zeros(todo.size, dtype=bool)
        for r in range(route_len):
            u = rng.random(todo.size)
            turns = (u[:, None] > cdf[cur]).sum(axis=1)
            turns = np.minimum(turns, 2)
            turns = np.where(turn_ratios[cur, turns] > 0, turns, first[cur])
            routes[todo[~done], r] = turns[~done]
            nxt = np.where(done, -1, next_approach[cur, turns])
            done |= nxt < 0
            cur = np.where(nxt < 0, cur, nxt)
        todo = todo[~done]
    raise RuntimeError(f"{todo.size} routes did not leave the network within {route_len} junctions")


def demand_profile(name: str, warmup_s: float, horizon_s: float) -> tuple[tuple[float, float], ...]:
    """Return the rate profile (time [s], factor) of a config's ``demand_profile`` over an episode of
    ``warmup_s`` + ``horizon_s``: () for 'flat'; for 'am_peak' 0.6 at the start, 0.8 when decisions
    begin, 1.5 at mid-horizon and 0.8 at the end (linear in between)."""
    if name == "flat":
        return ()
    if name == "am_peak":
        w, h = warmup_s, horizon_s
        return ((0.0, 0.6), (w, 0.8), (w + 0.5 * h, 1.5), (w + h, 0.8))
    raise ValueError(f"unknown demand profile {name!r}")


def poisson_arrivals(
    rng: np.random.Generator,
    demand_vph: np.ndarray,
    turn_ratios: np.ndarray,
    duration_s: float,
    *,
    entry_approach: np.ndarray | None = None,
    next_approach: np.ndarray | None = None,
    route_len: int = 1,
    profile: tuple[tuple[float, float], ...] = (),
) -> ArrivalSchedule:
    """Return Poisson arrivals over ``[0, duration_s)`` for each entry's hourly demand.

    ``turn_ratios`` is [3] (one junction) or [n_approaches, 3]. With ``next_approach``
    (and ``entry_approach``, the approach id of each entry) routes cross several
    junctions; ``profile`` scales the rate over time.
    """
    demand_vph = np.asarray(demand_vph, dtype=np.float64)
    n_entries = len(demand_vph)
    ratios = np.atleast_2d(np.asarray(turn_ratios, dtype=np.float64))
    if entry_approach is None:
        entry_approach = np.arange(n_entries)
    if next_approach is None:
        next_approach = -np.ones((max(int(entry_approach.max()) + 1, len(ratios)), 3), dtype=np.int64)
    if ratios.shape[0] == 1:
        ratios = np.repeat(ratios, next_approach.shape[0], axis=0)
    peak = max(float(np.max(profile_factor(np.linspace(0, duration_s, 512), profile))), 1e-9) if profile else 1.0
    counts = rng.poisson(demand_vph / 3600.0 * duration_s * peak)
    times, keep = [], []
    for k in counts:
        # Given the count, homogeneous Poisson times are sorted uniforms; thinning by
        # the profile gives the time-varying rate.
        t = np.sort(rng.uniform(0.0, duration_s, size=k))
        if profile:
            t = t[rng.random(k) < profile_factor(t, profile) / peak]
        times.append(t)
        keep.append(len(t))
    width = max(max(keep, default=0), 1)
    time = np.full((n_entries, width), np.inf)
    route = np.full((n_entries, width, route_len), THROUGH, dtype=np.int64)
    v0f = np.ones((n_entries, width))
    for a, t in enumerate(times):
        k = len(t)
        time[a, :k] = t
        start = np.full(k, entry_approach[a], dtype=np.int64)
        route[a, :k] = sample_routes(rng, start, next_approach, ratios, route_len)
        v0f[a, :k] = rng.uniform(*V0_FACTOR_RANGE, size=k)
    return ArrivalSchedule(time, route, v0f, np.array(keep, dtype=np.int64))
