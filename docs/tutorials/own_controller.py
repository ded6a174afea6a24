"""Tutorial: write your own controller, evaluate it against the baselines, and submit it.

Run it from a source checkout: ``python docs/tutorials/own_controller.py``. It takes about two
minutes on two cores; ``EVCORRIDOR_TUTORIAL_SEEDS=3`` evaluates on 3 seeds instead of 20 (CI
does that), and ``EVCORRIDOR_TUTORIAL_OUT=DIR`` keeps the submission file (default: a
temporary folder).
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

import numpy as np

import evcorridor  # noqa: F401 (registers the EVCorridor/* ids)
from evcorridor.controllers.base import as_batch
from evcorridor.evaluation.campaign import evaluate_suite
from evcorridor.evaluation.suite import load_suite
from evcorridor.leaderboard import stats
from evcorridor.leaderboard.submission import make_submission, verify, write_submission
from evcorridor.network.spec import movement_name

MIN_GREEN_S = 15.0  # keep a green at least this long before choosing again [s]


# 1. The controller. Anything with stable-baselines3's predict() is a controller. This one serves
#    the phase with the longest queues, and the ambulance's phase as soon as a detector sees it.
#    It reads only the observation (what the sensors report), decoded into named fields.
class QueueFirstAmbulanceFirst:
    def __init__(self, env) -> None:
        base = env.unwrapped
        self.decode, self.n_phases = base.decode, base.n_phases
        self.obs_size = env.observation_space.shape[0]
        # which approaches (N, E, S, W = 0..3) and turns (left, through, right = 0..2) each phase serves
        self.serves = [
            [(a, t) for a in range(4) for t in range(3) if movement_name(a, t) in phase]
            for phase in base.network.phases
        ]

    def _phase(self, o) -> int:
        if o.ev_dispatched and o.ev_detected[o.ev_approach]:
            return next(p for p, moves in enumerate(self.serves) if (o.ev_approach, o.ev_turn) in moves)
        if o.signal_state != "green" or o.time_in_state_s < MIN_GREEN_S:
            return o.phase  # let the green run (a request during yellow is for the phase being cleared)
        queues = [sum(o.lane_queue[a].sum() for a in {a for a, _ in moves}) for moves in self.serves]
        return int(np.argmax(queues))

    def predict(self, observation, state=None, episode_start=None, deterministic=True):  # noqa: ARG002 (SB3's)
        batch, single = as_batch(observation, self.obs_size)
        actions = np.array([self._phase(self.decode(obs)) for obs in batch])  # + n_phases * 0: lane closed
        return (actions[0] if single else actions), state


def make(env) -> QueueFirstAmbulanceFirst:
    """The factory the CLI and the leaderboard call: ``own_controller:make``."""
    return QueueFirstAmbulanceFirst(env)


def main() -> None:
    # the controller is named by module and factory, so evaluation workers (other processes) find it
    here = str(Path(__file__).resolve().parent)
    sys.path.insert(0, here)
    os.environ["PYTHONPATH"] = os.pathsep.join([here, os.environ.get("PYTHONPATH", "")])
    mine = "own_controller:make"

    # 2. Evaluate it against the baselines on the intersection track's medium and high demand: every
    #    controller on the same seeds, so the differences are paired seed by seed.
    n_seeds = int(os.environ.get("EVCORRIDOR_TUTORIAL_SEEDS", "20"))
    suite = load_suite("intersection").restricted(["medium", "high"], n_seeds=n_seeds)
    results = {c: evaluate_suite(c, suite) for c in (mine, "fixed-time", "actuated", "preemption")}

    def metric(controller: str, scenario: str, key: str) -> np.ndarray:
        return np.array([r["metrics"][key] for r in results[controller] if r["scenario"] == scenario])

    for scenario in ("medium", "high"):
        print(f"\n{scenario} demand, {n_seeds} seeds: ambulance response time and mean delay vs fixed-time")
        for c in results:
            ev = stats.paired_difference(
                metric(c, scenario, "ev_response_time_s"), metric("fixed-time", scenario, "ev_response_time_s")
            )
            delay = stats.paired_difference(
                metric(c, scenario, "mean_delay_s"), metric("fixed-time", scenario, "mean_delay_s")
            )
            print(
                f"  {c:22s} ambulance {metric(c, scenario, 'ev_response_time_s').mean():5.1f} s "
                f"({ev.value:+5.1f} [{ev.low:+.1f}, {ev.high:+.1f}])   delay {metric(c, scenario, 'mean_delay_s').mean():5.1f} s/veh "
                f"({delay.value:+5.1f} [{delay.low:+.1f}, {delay.high:+.1f}])"
            )  # fmt: skip

    # 3. Submit: every scenario of the track on its public seeds (a submission is always complete),
    #    written as one JSON file; verify() checks it as the leaderboard's maintainers will, re-running
    #    a sample of its episodes. Then open a pull request adding it to leaderboards/submissions/.
    out = Path(os.environ.get("EVCORRIDOR_TUTORIAL_OUT") or tempfile.mkdtemp())
    data = make_submission(mine, "queue-first", ["A. Tutorial"], tracks=["intersection"])
    path = write_submission(data, out)
    _submission, notes = verify(path, sample=3)
    print(f"\nsubmission {path} verified: " + "; ".join(notes))


if __name__ == "__main__":
    main()
