"""Ambulance detection at junction approaches (camera, siren microphone or V2I).

A *site* is one (junction, approach) pair, indexed ``0 .. n_sites - 1``. The detector is
stepped once per decision step (``step_s``, 1 s by default) with the ground truth: the
site whose approach the ambulance is on (``-1`` if none) and its distance to that
site's stop line. It returns what a controller may see: per site, a detected flag and
a noisy distance. Ground truth belongs in ``info``, never in observations.

Semantics:

* An *approach event* is one continuous stay of the ambulance at one site with
  ``0 <= distance <= range_m``. It ends when the ambulance leaves range or the site
  changes (negative distances are treated as 0: the ambulance is at the stop line).
* Each event is detected with probability ``recall``, decided once when it enters
  range. A detected event is reported from ``latency_s`` after entering range (rounded
  up to whole steps) until it leaves range, with distance
  ``true + N(0, distance_noise_std_m)`` clipped to ``[0, range_m]``. An event shorter
  than the latency is never reported, so the measured recall is ``recall`` only for
  events that stay in range longer than the latency.
* False alarms: when a true event is first reported, ``floor(m)`` false events plus one
  more with probability ``frac(m)`` are scheduled, with ``m = (1 - precision) /
  precision`` (for precision >= 0.5: one false event with probability m). So in the long
  run false / (true detected + false) = 1 - precision. Each false event starts after a
  uniform delay in ``[0, false_alarm_delay_max_s]`` (so it is not synchronous with the
  true one), lasts a uniform ``false_alarm_duration_s`` and sits at a random site,
  avoiding the ambulance's current site, then the triggering site, then sites already
  showing a false alarm (an exclusion is dropped if it would leave no site). Its distance starts
  uniform in ``[0, min(range_m, FALSE_ALARM_MAX_START_M)]`` and decreases at an
  ambulance-like speed, with the same noise, so it looks like a real approach.
* A true report wins over a false alarm at the same site.
* Counters (per episode, reset by :meth:`EVDetector.reset`): ``true_events`` (events
  that entered range), ``detected_true_events`` (events reported at least once) and
  ``false_events`` (false events that started; each is reported at least once). Then
  precision = detected_true / (detected_true + false), recall = detected_true / true.
  False events still pending at reset are dropped and not counted.

* Random numbers (from the generator given, in this order within a step): one uniform when
  an event enters range (recall), one normal per true report, on the first report of an
  event one uniform plus two integers per false event scheduled, per false event starting
  a site choice and two uniforms, one normal per false report. A step with no ambulance in
  range and no false event pending or active draws nothing (and allocates nothing).

With precision = recall = 1, latency 0, no noise and a range covering the approaches,
the detections equal the ground truth exactly.

An ambulance closing in on site 1, seen from 300 m with a latency of 2 s:

>>> cfg = EVDetectionConfig(latency_s=2.0, distance_noise_std_m=0.0, precision=1.0, recall=1.0)
>>> detector = EVDetector(4, cfg, np.random.default_rng(0))
>>> for distance_m in (350.0, 290.0, 270.0, 250.0):
...     seen = detector.step(1, distance_m)
...     print(distance_m, seen.detected.tolist(), seen.distance_m[1])
350.0 [False, False, False, False] 0.0
290.0 [False, False, False, False] 0.0
270.0 [False, False, False, False] 0.0
250.0 [False, True, False, False] 250.0
>>> detector.counts
EVDetectionCounts(true_events=1, detected_true_events=1, false_events=0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated

import numpy as np
from pydantic import Field, model_validator

from evcorridor.errors import ConfigError
from evcorridor.scenario.config import ConfigBase

FALSE_ALARM_MAX_START_M = 400.0  # cap on a false alarm's first distance: a plausible approach length [m]
FALSE_ALARM_SPEED_MPS = (5.0, 15.0)  # speed range of a false alarm's apparent approach [m/s]


FalseAlarmDuration = Annotated[float, Field(ge=1.0, le=600.0)]


class EVDetectionConfig(ConfigBase):
    """Ambulance detector model (units in the field names)."""

    range_m: float = Field(300.0, ge=1.0, le=1e7, description="detection range upstream of the stop line [m]")
    latency_s: float = Field(
        1.0, ge=0.0, le=60.0, description="from entering range to the first report, rounded up to steps [s]"
    )
    # Below 0.1 there would be more than 9 false events per true one.
    precision: float = Field(0.98, ge=0.1, le=1.0, description="expected true detected events / all reported events")
    recall: float = Field(0.98, ge=0.0, le=1.0, description="probability that an approach event is detected")
    distance_noise_std_m: float = Field(5.0, ge=0.0, le=1000.0, description="Gaussian std on the reported distance [m]")
    false_alarm_duration_s: tuple[FalseAlarmDuration, FalseAlarmDuration] = Field(
        (3.0, 10.0), description="uniform (min, max) length of a false event [s]"
    )
    false_alarm_delay_max_s: float = Field(
        30.0, ge=0.0, le=3600.0, description="false event starts up to this long after its trigger [s]"
    )

    @model_validator(mode="after")
    def _ordered_duration(self) -> EVDetectionConfig:
        d = self.false_alarm_duration_s
        if d[0] > d[1]:
            raise ConfigError(f"config field 'false_alarm_duration_s' must be (min, max) with min <= max, got {d!r}")
        return self


@dataclass(frozen=True)
class EVDetections:
    """What the ambulance detectors report for one step; arrays over sites."""

    detected: np.ndarray  # bool [n_sites]
    distance_m: np.ndarray  # float64 [n_sites]: reported distance to the stop line [m], 0 if not detected


@dataclass(frozen=True)
class EVDetectionCounts:
    """Per-episode event counters, for measuring precision and recall."""

    true_events: int
    detected_true_events: int
    false_events: int

    @property
    def precision(self) -> float:
        """Return detected_true / (detected_true + false), NaN when nothing was reported."""
        reported = self.detected_true_events + self.false_events
        return self.detected_true_events / reported if reported else math.nan

    @property
    def recall(self) -> float:
        """Return detected_true / true, NaN when there was no true event."""
        return self.detected_true_events / self.true_events if self.true_events else math.nan


@dataclass
class _FalseAlarm:
    start_step: int
    duration_steps: int
    trigger_site: int
    site: int = -1  # chosen when it starts
    start_distance_m: float = 0.0
    speed_mps: float = 0.0


class EVDetector:
    """Ambulance detectors at ``n_sites`` (junction, approach) sites; see the module docstring.

    ``last`` holds the latest detections, rewritten in place at every step (``step`` returns copies), and
    ``reporting`` whether any site reported then.
    """

    def __init__(self, n_sites: int, config: EVDetectionConfig, rng: np.random.Generator, step_s: float = 1.0) -> None:
        if isinstance(n_sites, bool) or not isinstance(n_sites, (int, np.integer)) or n_sites < 1:
            raise ValueError(f"n_sites must be a positive integer, got {n_sites!r}")
        if not isinstance(config, EVDetectionConfig):
            raise TypeError(f"config must be an EVDetectionConfig, got {type(config).__name__}")
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
        if not (step_s > 0.0 and math.isfinite(step_s)):
            raise ValueError(f"step_s must be a positive number of seconds, got {step_s!r}")
        self.n_sites = int(n_sites)
        self.config = config
        self.rng = rng
        self.step_s = float(step_s)
        # Rounded up: a report can never come earlier than the configured latency. The
        # small slack keeps 1.0 / 1.0 from becoming 2 steps through float error.
        self.latency_steps = max(0, math.ceil(config.latency_s / self.step_s - 1e-9))
        lo, hi = config.false_alarm_duration_s
        self._fa_duration_steps = (max(1, round(lo / self.step_s)), max(1, round(hi / self.step_s)))
        self._fa_delay_max_steps = round(config.false_alarm_delay_max_s / self.step_s)
        # Expected false events per detected true event, so that D / (D + m D) = precision.
        self._fa_per_detection = (1.0 - config.precision) / config.precision
        self._fa_max_start_m = min(config.range_m, FALSE_ALARM_MAX_START_M)
        # this step's reports, rewritten in place every step: ``last`` views them (the env reads them without
        # copies), ``step`` returns copies
        self._detected = np.zeros(self.n_sites, dtype=bool)
        self._reported_m = np.zeros(self.n_sites, dtype=np.float64)
        self._false_mask = np.zeros(self.n_sites, dtype=bool)
        self.last = EVDetections(detected=self._detected, distance_m=self._reported_m)
        self.reset()

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Start a new episode: clear events, pending false alarms and counters; returns None."""
        if rng is not None:
            if not isinstance(rng, np.random.Generator):
                raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
            self.rng = rng
        self._step = 0
        self._event_site = -1  # site of the ongoing approach event, -1 if none
        self._event_start = 0
        self._event_detected = False
        self._event_reported = False
        self._pending: list[_FalseAlarm] = []
        self._active: list[_FalseAlarm] = []
        self._true_events = 0
        self._detected_true_events = 0
        self._false_events = 0
        self._detected[:] = False
        self._reported_m[:] = 0.0
        self._false_mask[:] = False
        self.reporting = False  # some site reported at the last step (else ``last`` is all zero)

    @property
    def counts(self) -> EVDetectionCounts:
        """Return the event counters of the current episode."""
        return EVDetectionCounts(self._true_events, self._detected_true_events, self._false_events)

    @property
    def false_alarm_mask(self) -> np.ndarray:
        """Return a bool [n_sites] copy: sites whose report at the last step was a false alarm (for ``info`` only)."""
        return self._false_mask.copy()

    def step(self, true_site: int, true_distance_m: float) -> EVDetections:
        """Return the detections of this step, given the ambulance's true site (-1: none) and distance [m]."""
        site = int(true_site)
        if not -1 <= site < self.n_sites:
            raise ValueError(f"true_site must be in [-1, {self.n_sites - 1}], got {true_site!r}")
        if site >= 0 and math.isnan(true_distance_m):
            raise ValueError(f"true_distance_m must be a number when true_site >= 0, got {true_distance_m!r}")
        self.advance(site, float(true_distance_m))
        return EVDetections(detected=self._detected.copy(), distance_m=self._reported_m.copy())

    def advance(self, site: int, true_distance_m: float) -> None:
        """Step with a valid true site (-1: none) and distance [m], unchecked (``step`` checks and copies);
        this step's detections are in ``last`` (rewritten in place: copy to keep). Returns None."""
        cfg = self.config
        distance_m = max(true_distance_m, 0.0) if site >= 0 else math.inf
        in_range = distance_m <= cfg.range_m  # inf when there is no site
        if not in_range and not self._pending and not self._active:
            # the usual step: nothing to report and nothing to draw
            self._event_site = -1
            if self.reporting:
                self._detected[:] = False
                self._reported_m[:] = 0.0
                self._false_mask[:] = False
                self.reporting = False
            self._step += 1
            return
        rng = self.rng
        t = self._step
        if not in_range:
            self._event_site = -1
        elif site != self._event_site:
            # A new approach event: recall is decided once, here.
            self._event_site = site
            self._event_start = t
            self._event_detected = bool(rng.random() < cfg.recall)
            self._event_reported = False
            self._true_events += 1

        detected, reported_m, false_mask = self._detected, self._reported_m, self._false_mask
        detected[:] = False
        reported_m[:] = 0.0
        false_mask[:] = False
        reporting = False
        if self._event_site >= 0 and self._event_detected and t - self._event_start >= self.latency_steps:
            noisy = distance_m + cfg.distance_noise_std_m * rng.standard_normal()
            reporting = True
            detected[site] = True
            reported_m[site] = min(max(noisy, 0.0), cfg.range_m)
            if not self._event_reported:
                self._event_reported = True
                self._detected_true_events += 1
                self._schedule_false_alarms(t, site)

        self._start_false_alarms(t)
        still_active: list[_FalseAlarm] = []
        for fa in self._active:  # a handful at most
            age = t - fa.start_step
            if not detected[fa.site]:
                apparent = max(fa.start_distance_m - fa.speed_mps * age * self.step_s, 0.0)
                noisy = apparent + cfg.distance_noise_std_m * rng.standard_normal()
                reporting = True
                detected[fa.site] = True
                false_mask[fa.site] = True
                reported_m[fa.site] = min(max(noisy, 0.0), cfg.range_m)
            if age + 1 < fa.duration_steps:
                still_active.append(fa)
        self._active = still_active
        self.reporting = reporting
        self._step += 1

    def _schedule_false_alarms(self, t: int, trigger_site: int) -> None:
        m = self._fa_per_detection
        # floor(m) plus a Bernoulli on the remainder: mean m with the least variance.
        n = math.floor(m) + int(self.rng.random() < m - math.floor(m))
        lo, hi = self._fa_duration_steps
        for _ in range(n):
            delay = int(self.rng.integers(0, self._fa_delay_max_steps + 1))
            duration = int(self.rng.integers(lo, hi + 1))
            self._pending.append(_FalseAlarm(start_step=t + delay, duration_steps=duration, trigger_site=trigger_site))

    def _start_false_alarms(self, t: int) -> None:
        waiting: list[_FalseAlarm] = []
        for fa in self._pending:
            if fa.start_step > t:
                waiting.append(fa)
                continue
            fa.site = self._pick_false_site(fa.trigger_site)
            fa.start_distance_m = float(self.rng.uniform(0.0, self._fa_max_start_m))
            fa.speed_mps = float(self.rng.uniform(*FALSE_ALARM_SPEED_MPS))
            self._active.append(fa)
            self._false_events += 1
        self._pending = waiting

    def _pick_false_site(self, trigger_site: int) -> int:
        """Return a random site for a false alarm, avoiding the true ones where possible."""
        allowed = np.ones(self.n_sites, dtype=bool)
        if self._event_site >= 0:
            allowed[self._event_site] = False
        if not allowed.any():  # one site only, and the ambulance is there
            allowed[:] = True
        # Further exclusions, dropped when they would leave no site.
        for exclude in ([trigger_site], [fa.site for fa in self._active]):
            trial = allowed.copy()
            trial[exclude] = False
            if trial.any():
                allowed = trial
        return int(self.rng.choice(np.flatnonzero(allowed)))
