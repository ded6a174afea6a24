"""Ambulance preemption as signal controllers deploy it.

On the networks, :class:`CorridorPreemptionController` (raw action mode: a green wave timed to the
ambulance's detected speed over max-pressure) and :class:`OperatorPreemptionController` (the
operator's levers, with rerouting on a grid) apply the timing below junction by junction.

On Intersection-v2, normal operation is the Webster fixed-time plan (:class:`FixedTimeController`). When the
ambulance is detected on the approach its dispatch data name, the controller computes when
its phase must turn green to flush the queue ahead of it by the time it arrives:

    flush_s = STARTUP_LOST_S + queue * HEADWAY_S      (queue: the most halted vehicles on a
                                                        lane of its approach serving its turn)
    lead_s  = flush_s + clearance_s                   (clearance_s: the rest of the minimum
                                                        green, yellow and all-red, if its phase
                                                        is not the one shown)
    arrival_s = distance / speed                      (detected distance, desired speed)

and preempts (requests its phase) once ``arrival_s <= lead_s + MARGIN_S``; it opens the
emergency lane of that approach when the queue cannot be flushed in time
(``lead_s > arrival_s``), so the cars in it pull aside. Recovery is *short way*: once the
ambulance is no longer detected the lane closes and the plan resumes at the phase its clock
shows (the clock never stopped), so the cycle stays where coordination expects it.

Every decision can be recorded with the rule that made it and a reason naming the quantities
(``record=True``; :attr:`PreemptionController.decisions`).

>>> import gymnasium as gym, evcorridor
>>> env = gym.make("EVCorridor/Intersection-v2", config={"horizon_s": 60})
>>> obs, info = env.reset(seed=0)
>>> controller = PreemptionController.for_env(env, record=True)
>>> done = False
>>> while not done:
...     action, _ = controller.predict(obs)
...     obs, reward, terminated, truncated, info = env.step(action)
...     done = terminated or truncated
>>> [d.rule for d in controller.decisions if d.rule != "plan"]
['preempt', 'preempt', 'preempt+lane', 'preempt+lane', 'recover']
>>> print(next(d.reason for d in controller.decisions if d.rule == "preempt"))
ambulance 66 m out on E (3.7 s at 18.1 m/s); 0 queued need 2.0 s to flush: ET green
>>> lead_time(queue=5, clearance_s=5.0)  # 2 s start-up + 5 x 2 s headways + 5 s clearance
17.0
"""

from __future__ import annotations

import numpy as np

from evcorridor.controllers.base import Decision, as_batch, lanes_serving, per_env_state
from evcorridor.controllers.fixed_time import FixedTimeController
from evcorridor.envs.operator import KEEP_PLAN
from evcorridor.network.spec import ARMS, movement_name
from evcorridor.sim.routing import next_link_costs

STARTUP_LOST_S = 2.0  # start-up lost time of a queue discharging at green (HCM's default) [s]
HEADWAY_S = 2.0  # saturation headway per lane: 1800 veh/h, the core's measured discharge [s/veh]
MARGIN_S = 2.0  # preempt this much earlier than the computed lead [s]
SPEED_SMOOTHING = 0.3  # weight of each new detected speed in its running (exponential) mean
SPEED_BOUNDS = (0.5, 1.1)  # the detected speed, kept within these fractions of its desired speed


class PreemptionController:
    """Fixed-time with ambulance preemption and short-way recovery; SB3's ``predict`` signature.

    The fixed-time clock is the recurrent ``state`` (as :class:`FixedTimeController`)."""

    def __init__(self, fixed: FixedTimeController, env_info: dict, record: bool = False) -> None:
        self.fixed = fixed
        self.obs_size = fixed.obs_size
        self._info = env_info
        self.record = record
        self.decisions: list[Decision] = []
        self._preempting: np.ndarray | None = None

    @classmethod
    def for_env(cls, env, record: bool = False) -> PreemptionController:
        """Return the controller for ``env`` (Intersection-v2); ``record`` keeps every step's :class:`Decision`."""
        fixed = FixedTimeController.for_env(env)  # refuses other envs
        base = env.unwrapped
        cfg = base.scenario
        graph = base.network.graph
        served = {}
        for a in range(4):
            for turn in range(3):
                name = movement_name(a, turn)  # the single junction's approach ids are its arms
                phase = next((i for i, ph in enumerate(base.network.phases) if name in ph), -1)
                lanes = lanes_serving(graph, a, turn)
                served[a, turn] = (phase, lanes)
        info = {
            "decode": base.decode,
            "n_phases": base.n_phases,
            "served": served,
            "speed_mps": cfg.speed_limit_mps * cfg.ev_speed_factor,
            "clearance_s": cfg.yellow_s + cfg.all_red_s,
            "min_green_s": cfg.min_green_s,
        }
        return cls(fixed, info, record)

    def decide(self, observation: np.ndarray, plan_phase: int, mode: int) -> tuple[Decision, int]:
        """Return (the decision for one observation, the mode afterwards): ``mode`` is 0 on the plan,
        1 preempting, 2 preempting with the emergency lane open (kept open until recovery)."""
        info = self._info
        d = info["decode"](observation)
        a, turn = d.ev_approach, d.ev_turn
        if a < 0 or not d.ev_detected[a]:
            if mode:
                why = f"ambulance no longer detected: back to the plan, phase {plan_phase}"
                return Decision(plan_phase, "recover", why), 0
            return Decision(plan_phase, "plan", f"fixed-time plan, phase {plan_phase}"), 0
        phase, lanes = info["served"][a, turn]
        queue = float(max((d.lane_queue[a, i] for i in lanes), default=0.0))
        flush = STARTUP_LOST_S + queue * HEADWAY_S
        shown_serves = d.phase == phase and d.signal_state == "green"
        clearance = 0.0 if shown_serves else info["clearance_s"] + max(info["min_green_s"] - d.time_in_state_s, 0.0)
        lead = flush + clearance
        arrival = float(d.ev_distance_m[a]) / info["speed_mps"]
        where = (
            f"ambulance {d.ev_distance_m[a]:.0f} m out on {ARMS[a]} ({arrival:.1f} s at {info['speed_mps']:.1f} m/s)"
        )
        if not mode and arrival > lead + MARGIN_S:
            return Decision(plan_phase, "plan", f"{where}; {queue:.0f} queued flush in {lead:.1f} s: not yet"), 0
        lane = mode == 2 or lead > arrival
        action = phase + info["n_phases"] * ((a + 1) if lane else 0)
        why = (
            f"{where}; {queue:.0f} queued need {flush:.1f} s to flush"
            + (f" after {clearance:.1f} s clearance" if clearance else "")
            + f": {movement_name(a, turn)} green"
            + (" and its emergency lane open (the queue cannot clear in time)" if lane else "")
        )
        return Decision(int(action), "preempt+lane" if lane else "preempt", why), 2 if lane else 1

    def predict(
        self,
        observation: np.ndarray,
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """Return (actions, (clock,)): the plan's phase, or the ambulance's phase (and lane) while preempting."""
        obs, single = as_batch(observation, self.obs_size)
        n = obs.shape[0]
        plan, fixed_state = self.fixed.predict(obs, state, episode_start, deterministic)
        plan = np.atleast_1d(plan)
        self._preempting = per_env_state(None, self._preempting, episode_start, (n,), 0, np.int64)
        actions = np.empty(n, dtype=np.int64)
        for e in range(n):
            decision, self._preempting[e] = self.decide(obs[e], int(plan[e]), int(self._preempting[e]))
            actions[e] = decision.action
            if self.record:
                self.decisions.append(decision)
        return (actions[0] if single else actions), fixed_state

    def reset(self) -> None:
        """Forget the clock, the preemption state and the recorded decisions."""
        self.fixed.reset()
        self._preempting = None
        self.decisions = []


def lead_time(queue: float, clearance_s: float) -> float:
    """Return the seconds of green-plus-clearance needed before an ambulance arrives behind ``queue``
    halted vehicles per lane: start-up lost time, one saturation headway per vehicle, and the
    clearance of the phase shown if its own phase is not green."""
    return STARTUP_LOST_S + queue * HEADWAY_S + clearance_s


class CorridorPreemptionController:
    """Max-pressure at every junction, with timed preemption along the ambulance's path; SB3's ``predict``.

    For Corridor-v2, Grid-v2 and Arterial-v2 with ``action_mode="raw"`` (on a grid the ambulance's
    plan stands: rerouting is the operator controller's and the recommendations'). The path is the observation's ``ev_route``
    (approaches still on its plan, chained by the lane graph); the ambulance's position is its
    detection on the first of them (kept while it crosses a box undetected), its speed the running
    mean of the change of the detected distance (its desired speed until two detections; within
    SPEED_BOUNDS of it, as detections are noisy). A junction on the path is preempted (its phase
    serving the ambulance's movement requested) once the ambulance's arrival there, at that
    speed, is within ``lead_time + MARGIN_S``, and stays preempted until the ambulance has passed
    it: a green wave timed to its speed.
    The emergency lane of an approach on the path opens when its queue cannot be flushed in time
    and stays open until the ambulance has passed. Junctions off its path, and each junction once
    passed, run max-pressure (a recovery without a cycle to return to). At the last junction of
    the path the turn is not observed: the phase serving its through movement is requested.
    """

    def __init__(self, env, record: bool = False) -> None:
        from evcorridor.controllers.max_pressure import MaxPressureController

        # refuses what it cannot drive; on the corridor's short links a 10 s minimum green served
        # better than the 20 s default (tuning seeds 100-109: +5.5 vs +8.1 s delay against actuated)
        self.max_pressure = MaxPressureController.for_env(env, min_green_s=10.0)
        base = env.unwrapped
        g, cfg = base.network.graph, base.scenario
        self._decode = base.decode
        self.obs_size = self.max_pressure.obs_size
        self.record = record
        self.decisions: list[Decision] = []
        self._graph = g
        self._sites = {int(a): k for k, a in enumerate(base.emergency_lane_sites)}
        self._speed = cfg.speed_limit_mps * cfg.ev_speed_factor
        self._clearance = cfg.yellow_s + cfg.all_red_s
        self._min_green = cfg.min_green_s
        # the phase serving each (approach, turn), -1 where none does
        self._serving = np.array([[g.serving_phase(a, t) for t in range(3)] for a in range(g.n_approaches)])
        # metres from one stop line to the next along each (approach, turn): box, exit road, approach
        self._hop_m = np.zeros(g.next_approach.shape)
        for a in range(g.next_approach.shape[0]):
            for turn in range(3):
                nxt = int(g.next_approach[a, turn])
                c = int(g.conn[g.approach_lanes[a, 0], turn])
                lane, metres = c, 0.0
                while lane >= 0 and nxt >= 0 and lane != g.approach_lanes[nxt, 0]:
                    metres += float(g.length[lane])
                    lane = int(g.next[lane])
                self._hop_m[a, turn] = metres + (float(g.length[g.approach_lanes[nxt, 0]]) if nxt >= 0 else 0.0)
        # on a grid the ambulance's plan stands and nobody is rerouted
        self._tail = np.array([KEEP_PLAN, 0] if base.routable else [], dtype=np.int64)
        self._memory: dict[str, object] = {}

    @classmethod
    def for_env(cls, env, record: bool = False) -> CorridorPreemptionController:
        """Return the controller for ``env`` (Corridor-v2, Grid-v2 or Arterial-v2, ``action_mode="raw"``)."""
        return cls(env, record)

    def path(self, on_route: np.ndarray) -> list[tuple[int, int]]:
        """Return the ambulance's path as (approach, turn) in driving order from the observation's ``ev_route``
        flags (``on_route``); the last turn is through (not observed)."""
        g = self._graph
        nodes = set(np.flatnonzero(on_route).tolist())
        fed = {int(g.next_approach[a, t]) for a in nodes for t in range(3)}
        start = [a for a in nodes if a not in fed]
        path, a = [], (start[0] if start else -1)
        while a >= 0 and len(path) <= len(nodes):
            nxt = [t for t in range(3) if int(g.next_approach[a, t]) in nodes]
            path.append((a, nxt[0] if nxt else 1))
            a = int(g.next_approach[a, nxt[0]]) if nxt else -1
        return path

    def decide(self, observation: np.ndarray, phases: np.ndarray, memory: dict) -> tuple[np.ndarray, list[Decision]]:
        """Return (the raw action, the decisions behind it) for one observation; ``phases`` are the
        max-pressure phases, ``memory`` carries the ambulance's last detection and the open lanes."""
        d = self._decode(observation)
        path = self.path(d.ev_route)
        phases = phases.copy()
        em = np.zeros(len(self._sites), dtype=np.int64)
        decisions: list[Decision] = []
        if not d.ev_dispatched or not path:
            memory.clear()
            return np.concatenate([phases, em, self._tail]), decisions
        a0 = path[0][0]
        if d.ev_detected[a0]:
            dist = float(d.ev_distance_m[a0])
            last = memory.get("seen")
            if last is not None and last[0] == a0:
                lo, hi = SPEED_BOUNDS
                measured = min(max(last[1] - dist, lo * self._speed), hi * self._speed)  # metres per 1 s step
                old = float(memory.get("speed", self._speed))
                memory["speed"] = old + SPEED_SMOOTHING * (measured - old)
            memory["seen"] = (a0, dist)
        seen = memory.get("seen")
        if seen is None or seen[0] != a0:
            return np.concatenate([phases, em, self._tail]), decisions  # not seen on its path yet
        speed = float(memory.get("speed", self._speed))
        ahead = seen[1]
        on_path = {a for a, _ in path}
        opened: set = memory.setdefault("open", set())
        opened &= on_path  # passed approaches close
        preempted: set = memory.setdefault("preempted", set())
        preempted &= on_path  # passed junctions recover
        queue = 0.0
        for a, turn in path:
            j = int(self._graph.approach_junction[a])
            phase = int(self._serving[a, turn])
            arrival = ahead / speed
            # everybody between the ambulance and this line must cross it first: the vehicles on
            # this approach and on the approaches before it on the path (released towards it)
            queue += float(d.lane_count[a].max())  # lanes an approach lacks read 0
            shown = d.phase[j] == phase and d.signal_state[j] == "green"
            clearance = 0.0 if shown else self._clearance + max(self._min_green - float(d.time_in_state_s[j]), 0.0)
            lead = lead_time(queue, clearance)
            where = f"junction {j}: ambulance {ahead:.0f} m out ({arrival:.1f} s at {speed:.1f} m/s)"
            queued = f"{queue:.0f} vehicles ahead of it per lane"
            if phase >= 0 and (a in preempted or arrival <= lead + MARGIN_S):
                preempted.add(a)
                phases[j] = phase
                lane = a in opened or (lead > arrival and a in self._sites)
                if lane:
                    opened.add(a)
                why = f"{where}; {queued} need {lead:.1f} s: phase {phase}" + (", lane open" if lane else "")
                decisions.append(Decision(phase, "preempt+lane" if lane else "preempt", why, j))
            ahead += self._hop_m[a, turn]
        for a in opened:
            em[self._sites[a]] = 1
        return np.concatenate([phases, em, self._tail]), decisions

    def predict(
        self,
        observation: np.ndarray,
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """Return (raw actions, max-pressure's state): max-pressure phases, overridden along the ambulance's path."""
        obs, single = as_batch(observation, self.obs_size)
        n = obs.shape[0]
        _, mp_state = self.max_pressure.predict(obs, state, episode_start, deterministic)
        targets = mp_state[0]
        memories = self._memory.setdefault("envs", [])
        if len(memories) != n:
            memories[:] = [{} for _ in range(n)]
        if episode_start is not None:
            for e in np.flatnonzero(np.asarray(episode_start, dtype=bool).reshape(n)):
                memories[e].clear()
        actions = []
        for e in range(n):
            action, decisions = self.decide(obs[e], targets[e], memories[e])
            actions.append(action)
            if self.record:
                self.decisions.extend(decisions)
        out = np.asarray(actions, dtype=np.int64)
        return (out[0] if single else out), mp_state

    def reset(self) -> None:
        """Forget the episode: max-pressure's phases, the ambulance's last detection, open lanes, decisions."""
        self.max_pressure.reset()
        self._memory = {}
        self.decisions = []


def for_env(env, record: bool = False) -> PreemptionController | CorridorPreemptionController:
    """Return the preemption controller for ``env``: fixed-time based on Intersection-v2, max-pressure
    based on Corridor-v2, Grid-v2 and Arterial-v2 (``action_mode="raw"``)."""
    from evcorridor.envs.intersection import IntersectionEnv

    if isinstance(env.unwrapped, IntersectionEnv):
        return PreemptionController.for_env(env, record)
    return CorridorPreemptionController.for_env(env, record)


LANE_QUEUE_VEH = 3.0  # operator preemption: open the emergency lanes ahead when a lane on its path has this many halted
REROUTE_MARGIN_S = 10.0  # ... reroute (grid) when an alternative next link is estimated this much faster [s]
TURN_LOCK_M = 40.0  # ... not within this of its line: its turn there is fixed (the kernel's WIDE_LOCK_M) [m]


def better_next_turn(d, route_costs: tuple[np.ndarray, np.ndarray, np.ndarray]) -> tuple[int, str]:
    """Return (a turn at the ambulance's next junction clearly faster than its plan's, why), or (-1, "").

    ``d`` is a decoded network observation, ``route_costs`` (next_approach [A, 3], hop_s [A, 3],
    cost_to_go_s [A]). With the ambulance detected on one approach of its path more than
    ``TURN_LOCK_M`` before the line, each next link's estimate is its free-flow time plus
    ``HALT_PENALTY_S`` per halted vehicle sensed on it; an alternative must beat the planned link
    by ``REROUTE_MARGIN_S``."""
    nxt, hop, ctg = route_costs
    here = np.flatnonzero(d.ev_detected & d.ev_route)
    if here.size != 1 or d.ev_distance_m[here[0]] < TURN_LOCK_M:
        return -1, ""
    a = int(here[0])
    halted = d.lane_queue.sum(axis=1)
    cost = next_link_costs(nxt, hop, ctg, a, halted)
    planned = [t for t in range(3) if nxt[a, t] >= 0 and d.ev_route[nxt[a, t]]]
    if len(planned) != 1 or not np.isfinite(cost[planned[0]]):
        return -1, ""
    p = planned[0]
    alt = min((t for t in range(3) if t != p), key=lambda t: cost[t])
    if cost[alt] + REROUTE_MARGIN_S >= cost[p]:
        return -1, ""
    b, b_alt = int(nxt[a, p]), int(nxt[a, alt])
    why = (
        f"its next link (approach {b}): {halted[b]:.0f} halted, est. {cost[p]:.0f} s to go; "
        f"via approach {b_alt}: {halted[b_alt]:.0f} halted, est. {cost[alt]:.0f} s"
    )
    return alt, why


class OperatorPreemptionController:
    """Ambulance preemption with the operator interventions of Corridor-v2 / Grid-v2 / Arterial-v2; SB3's ``predict``.

    No intervention (the junctions' actuated timing) until the ambulance is first detected on its
    path; from then until it has left it (no approach of its path left in the observation's
    ``ev_route``), each step: ``open_lane`` when an approach on its path ahead has
    ``LANE_QUEUE_VEH`` or more halted on a lane and no emergency lane there is open (the operator
    opens them on its current and next links), else ``green_wave`` (the junctions ahead switch to
    the phases serving it); then ``close_lanes`` once, and none.

    On a grid, with ``reroute=True`` (registered as ``operator-preemption-reroute``; off by
    default because it did not help: on tuning seeds 100-119 it changed the response time by
    -0.04 s [-0.11, 0] at the default demand and +1.0 s [-0.4, +2.9] at 450 veh/h per entry,
    and with a 4 s margin it cost +3.7 s and +5.7 s), it first checks the route: with the ambulance detected on an
    approach more than ``TURN_LOCK_M`` before its line, the estimated time to the destination via
    each next link is the free-flow time plus ``HALT_PENALTY_S`` per halted vehicle sensed on that
    link (the env's own estimate for ``reroute_ev``); when an alternative beats the planned link by
    ``REROUTE_MARGIN_S``, it sends ``reroute_ev``.
    """

    def __init__(
        self,
        decode,
        obs_size: int,
        actions: dict[str, int],
        approach_junction: np.ndarray,
        record: bool = False,
        route_costs=None,
    ) -> None:
        self._decode = decode
        self._approach_junction = approach_junction  # junction of each approach (for the reasons given)
        self.obs_size = obs_size
        self._actions = actions
        self._route_costs = route_costs  # (next_approach [A, 3], hop_s [A, 3], cost_to_go_s [A]) or None
        self.record = record
        self.decisions: list[Decision] = []
        self._active: np.ndarray | None = None

    @classmethod
    def for_env(cls, env, record: bool = False, reroute: bool = False) -> OperatorPreemptionController:
        """Return the controller for ``env`` (Corridor-v2 / Grid-v2 / Arterial-v2 in the operator action mode;
        ``reroute``: on a grid, reroute the ambulance when another next link is clearly faster)."""
        from evcorridor.envs.network_env import OPERATOR_ACTIONS, NetworkEnv
        from evcorridor.sim.routing import cost_to_go, hop_table

        base = env.unwrapped
        if not isinstance(base, NetworkEnv) or base.scenario.action_mode != "operator":
            raise ValueError(
                "operator preemption drives the operator action space of Corridor-v2 / Grid-v2 / Arterial-v2"
            )
        names = ("none", "green_wave", "open_lane", "close_lanes", "reroute_ev")
        actions = {name: OPERATOR_ACTIONS.index(name) for name in names}
        costs = None
        if reroute and base.routable:
            g = base.network.graph
            costs = (g.next_approach, hop_table(g), cost_to_go(g, base.ev_destination_exit))
        junction = base.network.graph.approach_junction
        return cls(base.decode, base.observation_space.shape[0], actions, junction, record, costs)

    def decide(self, observation: np.ndarray, active: bool) -> tuple[Decision, bool]:
        """Return (the decision for one observation, whether preemption is on afterwards)."""
        d = self._decode(observation)
        act = self._actions
        on_path = d.ev_route if d.ev_dispatched else np.zeros_like(d.ev_route)
        active = (active or bool((d.ev_detected & on_path).any())) and bool(on_path.any())
        if not active:
            if d.emergency_lane.any():
                return Decision(act["close_lanes"], "recover", "the ambulance has left its path: lanes close"), False
            return Decision(act["none"], "none", "no ambulance on its path: actuated timing"), False
        if self._route_costs is not None:
            _, why = better_next_turn(d, self._route_costs)
            if why:
                return Decision(act["reroute_ev"], "reroute", why), True
        worst = float(d.lane_queue[on_path].max(initial=0.0))
        if worst >= LANE_QUEUE_VEH and not d.emergency_lane[on_path].any():
            why = f"{worst:.0f} halted on a lane of its path ahead: emergency lanes open ahead of it"
            return Decision(act["open_lane"], "open-lane", why), True
        junctions = sorted({int(self._approach_junction[a]) for a in np.flatnonzero(on_path)})
        return Decision(act["green_wave"], "green-wave", f"green wave over junctions {junctions} of its path"), True

    def predict(
        self,
        observation: np.ndarray,
        state: tuple[np.ndarray, ...] | None = None,  # noqa: ARG002
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,  # noqa: ARG002
    ) -> tuple[np.ndarray, None]:
        """Return the operator action per observation."""
        obs, single = as_batch(observation, self.obs_size)
        n = obs.shape[0]
        self._active = per_env_state(None, self._active, episode_start, (n,), False, bool)
        actions = np.empty(n, dtype=np.int64)
        for e in range(n):
            decision, self._active[e] = self.decide(obs[e], bool(self._active[e]))
            actions[e] = decision.action
            if self.record:
                self.decisions.append(decision)
        return (actions[0] if single else actions), None

    def reset(self) -> None:
        """Forget the preemption state and the recorded decisions."""
        self._active = None
        self.decisions = []
