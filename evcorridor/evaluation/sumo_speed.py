"""Speed on RESCO's scenarios: this core and its envs against SUMO driven through libsumo, in one run.

Four ways through each scenario's hour, timed one after the other and repeated (alternating, so a
slower moment of the machine hits all four alike), each as simulated seconds per wall second:

- ``sumo``: SUMO through libsumo (as sumo-rl drives it) on the scenario's files, a controller
  reading every light's phase each simulated second, nothing else;
- ``sumo_rl``: sumo-rl's own ``SumoEnvironment`` on the same files and libsumo, every light an agent
  acting each second (``delta_time=1``, ``yellow_time=0``: sumo-rl allows no shorter step), random
  actions, its default observation and reward;
- ``core``: this core replaying the same vehicles under the same programs
  (:func:`evcorridor.evaluation.sumo_replay.replay`);
- ``env``: the scenario's env (``EVCorridor/RESCO-<scenario>-v0``, operator actions at random, every
  second: sensing, observation, reward), its warm-up included, over the same hour.

SUMO and sumo-rl need ``pip install "evcorridor[sumo-compare]"`` (eclipse-sumo and libsumo; the
``[sumo]`` extra alone reads the files). ``python -m evcorridor.evaluation.sumo_speed [scenario ...]``
prints the docs' table (sumo-rl is measured in a fresh interpreter: it drives SUMO through libsumo only if
``traci`` is first imported with ``LIBSUMO_AS_TRACI`` set).

>>> row = SpeedRow("grid4x4", {"sumo": (2000.0, 1800.0), "sumo_rl": (600.0, 500.0), "core": (10000.0, 9900.0),
...                            "env": (6000.0, 6100.0)})
>>> row.ratio("core", "sumo")  # paired by repeat: the lowest and the highest
(5.0, 5.5)
>>> print(table([row]).splitlines()[2])
| grid4x4 | 1,800-2,000 | 500-600 | 9,900-10,000 | 6,000-6,100 | 5.0-5.5x | 10.0-12.2x |
"""

from __future__ import annotations

import os
import sys
import time
import warnings
from dataclasses import dataclass

import gymnasium as gym

from evcorridor.evaluation.sumo_replay import replay
from evcorridor.network.resco import RESCO, resco_dir

WAYS = ("sumo", "sumo_rl", "core", "env")


def _sumo_home() -> None:
    """Point ``SUMO_HOME`` at the eclipse-sumo package unless it is set (sumo-rl refuses to import without it)."""
    if "SUMO_HOME" not in os.environ:
        import sumo

        os.environ["SUMO_HOME"] = sumo.SUMO_HOME


def sumo_speed(name: str) -> float:
    """Return SUMO's simulated s per wall s on scenario ``name`` through libsumo, reading every light each second."""
    import libsumo

    scenario, folder = RESCO[name], resco_dir(name)
    args = ["sumo", "-n", str(folder / scenario.net), "-r", str(folder / scenario.routes)]
    args += ["--begin", str(scenario.begin_s), "--end", str(scenario.end_s), "--seed", "0"]
    libsumo.start([*args, "--no-step-log", "--no-warnings"])
    lights = libsumo.trafficlight.getIDList()
    start, steps = time.perf_counter(), 0
    while libsumo.simulation.getTime() < scenario.end_s:
        for light in lights:
            libsumo.trafficlight.getPhase(light)
        libsumo.simulationStep()
        steps += 1
    wall = time.perf_counter() - start
    libsumo.close()
    return steps / wall


def sumo_rl_speed(name: str) -> float:
    """Return sumo-rl's simulated s per wall s on scenario ``name`` (libsumo, every light acting each second),
    measured in a fresh interpreter: sumo-rl drives SUMO through libsumo only if ``traci`` is first imported
    with ``LIBSUMO_AS_TRACI`` set, which a process that has imported sumolib or libsumo is past."""
    import subprocess

    code = f"from evcorridor.evaluation.sumo_speed import _sumo_rl_here; print(_sumo_rl_here({name!r}))"
    env = {**os.environ, "LIBSUMO_AS_TRACI": "1"}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return float(done.stdout.strip().splitlines()[-1])


def _sumo_rl_here(name: str) -> float:
    """Return sumo-rl's speed on scenario ``name`` measured in this process (see :func:`sumo_rl_speed`)."""
    import traci  # noqa: I001  (first: with LIBSUMO_AS_TRACI set, traci becomes libsumo, as sumo-rl needs)
    import libsumo

    _sumo_home()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from sumo_rl import SumoEnvironment

    if getattr(traci, "start", None) is not libsumo.start:
        raise RuntimeError("sumo-rl would drive SUMO through TraCI sockets: set LIBSUMO_AS_TRACI=1 before traci")

    scenario, folder = RESCO[name], resco_dir(name)
    window = scenario.end_s - scenario.begin_s
    env = SumoEnvironment(
        net_file=str(folder / scenario.net),
        route_file=str(folder / scenario.routes),
        begin_time=int(scenario.begin_s),
        num_seconds=int(window),
        delta_time=1,
        yellow_time=0,
        sumo_seed=0,
        sumo_warnings=False,
        add_system_info=False,
        add_per_agent_info=False,
        additional_sumo_cmd="--no-step-log",
    )
    env.reset()
    start, done = time.perf_counter(), False
    while not done:
        *_, dones, _ = env.step({ts: env.action_spaces(ts).sample() for ts in env.ts_ids})
        done = dones["__all__"]
    wall = time.perf_counter() - start
    env.close()
    return window / wall


def env_speed(name: str, seed: int = 0) -> float:
    """Return the simulated s per wall s of ``EVCorridor/RESCO-<name>-v0`` over RESCO's hour (reset with its
    warm-up, then random operator actions each second)."""
    import evcorridor  # noqa: F401  (registers the ids)

    env = gym.make(f"EVCorridor/RESCO-{name}-v0")
    env.reset(seed=seed)  # (the first reset reads the files: not timed)
    env.action_space.seed(seed)
    cfg = env.unwrapped.scenario
    start, done = time.perf_counter(), False
    env.reset(seed=seed)
    while not done:
        *_, terminated, truncated, _ = env.step(env.action_space.sample())
        done = terminated or truncated
    return (cfg.warmup_s + cfg.horizon_s) / (time.perf_counter() - start)


@dataclass(frozen=True)
class SpeedRow:
    """One scenario's speeds: per way (``WAYS``), the simulated s per wall s of each repeat."""

    scenario: str
    runs: dict[str, tuple[float, ...]]

    def ratio(self, ours: str, theirs: str) -> tuple[float, float]:
        """Return the lowest and highest ratio ``ours / theirs`` over the repeats (paired by repeat)."""
        pairs = [a / b for a, b in zip(self.runs[ours], self.runs[theirs], strict=True)]
        return min(pairs), max(pairs)


def measure(names: list[str], repeats: int = 3) -> list[SpeedRow]:
    """Return the speeds of the four ways through each scenario of ``names``, ``repeats`` alternations each."""
    ways = {"sumo": sumo_speed, "sumo_rl": sumo_rl_speed, "core": lambda n: replay(n).sim_s_per_wall_s}
    ways["env"] = env_speed
    rows = []
    for name in names:
        runs: dict[str, list[float]] = {w: [] for w in WAYS}
        for _ in range(repeats):
            for way in WAYS:
                runs[way].append(ways[way](name))
        rows.append(SpeedRow(name, {w: tuple(v) for w, v in runs.items()}))
    return rows


def table(rows: list[SpeedRow]) -> str:
    """Return the Markdown table of ``rows``: each way's range, and the ratios to SUMO and to sumo-rl."""

    def span(values: tuple[float, ...]) -> str:
        return f"{min(values):,.0f}-{max(values):,.0f}"

    def ratio(row: SpeedRow, ours: str, theirs: str) -> str:
        low, high = row.ratio(ours, theirs)
        return f"{low:.1f}-{high:.1f}x"

    out = [
        "| scenario | SUMO + libsumo | sumo-rl, acting each second | this core | env | core / SUMO | env / sumo-rl |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        cells = [span(r.runs[w]) for w in WAYS] + [ratio(r, "core", "sumo"), ratio(r, "env", "sumo_rl")]
        out.append(f"| {r.scenario} | " + " | ".join(cells) + " |")
    return "\n".join(out)


if __name__ == "__main__":  # pragma: no cover - the docs' table, by hand
    print(table(measure(sys.argv[1:] or list(RESCO))))
