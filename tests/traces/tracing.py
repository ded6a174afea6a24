"""Black-box traces of the registered envs: what a controller sees, per step, bit for bit.

A trace is one seeded random-action episode of one env configuration. Per step it keeps the
reward exactly and a digest of everything the step returned (observation, reward, reward
components, ``info["truth"]``, the end flags); at the end ``info["metrics"]`` exactly. The
recorded traces in ``data/`` pin today's dynamics: a refactor that changes any bit of any
of them changes what the benchmark measures. Re-record (``python tests/traces/record.py``)
only with a CHANGELOG entry saying why, and together with an env version bump once results of
that version are published. They run the -v1 ids (v2 changed only the default reward weights), and
Roundabout-v3 itself (its entry rule is v3's own).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import evcorridor  # noqa: F401  (registers the ids)

DATA = Path(__file__).parent / "data"

# (name, env id, config, seeds): every registered id, both action modes, sensing on (the
# default noisy sensors; one perfect case each), a non-default network size, pedestrian phases
# and the what-if options
CASES: list[tuple[str, str, dict[str, Any], tuple[int, ...]]] = [
    ("intersection", "EVCorridor/Intersection-v1", {}, (0, 1, 2)),
    ("intersection-perfect", "EVCorridor/Intersection-v1", {"sensing": "perfect"}, (3,)),
    ("intersection-busy-4lanes", "EVCorridor/Intersection-v1", {"lanes": 4, "demand_vph": (1200.0,) * 4}, (4,)),
    ("corridor-operator", "EVCorridor/Corridor-v1", {}, (0, 1, 2)),
    ("corridor-raw", "EVCorridor/Corridor-v1", {"action_mode": "raw"}, (0, 1, 2)),
    ("corridor-perfect", "EVCorridor/Corridor-v1", {"sensing": "perfect"}, (3,)),
    (
        "corridor-2lanes-uneven",
        "EVCorridor/Corridor-v1",
        {"lanes": 2, "junctions": 4, "spacing_m": (180.0, 260.0, 320.0)},
        (4,),
    ),
    ("grid-operator", "EVCorridor/Grid-v1", {}, (0, 1, 2)),
    ("grid-raw", "EVCorridor/Grid-v1", {"action_mode": "raw"}, (0, 1, 2)),
    ("grid-perfect", "EVCorridor/Grid-v1", {"sensing": "perfect"}, (3,)),
    ("grid-2x3-4lanes-raw", "EVCorridor/Grid-v1", {"rows": 2, "cols": 3, "lanes": 4, "action_mode": "raw"}, (4,)),
    ("corridor-pedestrians", "EVCorridor/Corridor-v1", {"pedestrian_phases": True}, (5,)),
    ("grid-pedestrians-raw", "EVCorridor/Grid-v1", {"pedestrian_phases": True, "action_mode": "raw"}, (5,)),
    (
        "corridor-what-if",
        "EVCorridor/Corridor-v1",
        {"reserved_lane": True, "parking_zone_m": 60.0, "weather": "rain", "demand_profile": "am_peak"},
        (6,),
    ),
    ("grid-snow-reserved", "EVCorridor/Grid-v1", {"weather": "snow", "reserved_lane": True}, (6,)),
    ("arterial-operator", "EVCorridor/Arterial-v1", {}, (0, 1)),
    ("arterial-raw", "EVCorridor/Arterial-v1", {"action_mode": "raw"}, (0, 1)),
    ("arterial-pedestrians-raw", "EVCorridor/Arterial-v1", {"pedestrian_phases": True, "action_mode": "raw"}, (5,)),
    ("roundabout", "EVCorridor/Roundabout-v1", {}, (0, 1)),
    ("roundabout-busy-raw", "EVCorridor/Roundabout-v1", {"demand_vph": (1200.0,) * 4, "action_mode": "raw"}, (2,)),
    ("roundabout-2lanes", "EVCorridor/Roundabout-v1", {"lanes": 2, "demand_vph": (1000.0, 700.0, 1000.0, 700.0)}, (3,)),
    # Roundabout-v3's entry rule (its -v1 keeps v2's)
    ("roundabout-v3", "EVCorridor/Roundabout-v3", {}, (0,)),
    ("roundabout-v3-busy-raw", "EVCorridor/Roundabout-v3", {"demand_vph": (1200.0,) * 4, "action_mode": "raw"}, (2,)),
    (
        "roundabout-v3-2lanes",
        "EVCorridor/Roundabout-v3",
        {"lanes": 2, "demand_vph": (1000.0, 700.0, 1000.0, 700.0)},
        (3,),
    ),
]


def _feed(h: Any, value: Any) -> None:
    # a canonical byte stream of a step's return values (keys sorted, arrays with dtype and shape)
    if isinstance(value, dict):
        for k in sorted(value):
            h.update(str(k).encode())
            _feed(h, value[k])
    elif isinstance(value, (list, tuple)):
        h.update(b"[%d" % len(value))
        for v in value:
            _feed(h, v)
    elif isinstance(value, np.ndarray):
        h.update(f"{value.dtype.str}{value.shape}".encode())
        h.update(np.ascontiguousarray(value).tobytes())
    elif isinstance(value, (bool, np.bool_)):
        h.update(b"T" if value else b"F")
    elif isinstance(value, (int, float, np.integer, np.floating)):
        h.update(repr(float(value)).encode() if isinstance(value, (float, np.floating)) else repr(int(value)).encode())
    else:
        h.update(repr(value).encode())


def _plain(value: Any) -> Any:
    # metrics as JSON keeps floats exactly (repr round-trips)
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_plain(v) for v in value]
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value


def record(env_id: str, config: dict[str, Any], seed: int) -> dict[str, Any]:
    """Return the trace of one episode: random actions from ``action_space.seed(seed)``, ``reset(seed=seed)``."""
    env = gym.make(env_id, config=dict(config))
    try:
        obs, info = env.reset(seed=seed)
        env.action_space.seed(seed)
        h = hashlib.sha256()
        _feed(h, obs)
        _feed(h, info)
        digests, rewards = [h.hexdigest()[:16]], []
        actions = hashlib.sha256()
        done = False
        while not done:
            action = env.action_space.sample()
            obs, reward, terminated, truncated, info = env.step(action)
            done = terminated or truncated
            h = hashlib.sha256()
            for part in (obs, reward, terminated, truncated, {k: v for k, v in info.items() if k != "metrics"}):
                _feed(h, part)
            digests.append(h.hexdigest()[:16])
            rewards.append(float(reward))
            _feed(actions, action)
        return {
            "env_id": env_id,
            "config": _plain(config),
            "seed": seed,
            "steps": len(rewards),
            "actions": actions.hexdigest()[:16],
            "rewards": rewards,
            "digests": digests,
            "metrics": _plain(info["metrics"]),
        }
    finally:
        env.close()


def path(name: str, seed: int) -> Path:
    """Return the file of a recorded trace."""
    return DATA / f"{name}-seed{seed}.json"


def compare(recorded: dict[str, Any], now: dict[str, Any]) -> str:
    """Return where ``now`` first departs from ``recorded`` ("" if bit-identical)."""
    if recorded["actions"] != now["actions"]:
        return "the random actions differ (the action space changed)"
    for step, (a, b) in enumerate(zip(recorded["digests"], now["digests"], strict=False)):
        if a != b:
            where = "reset" if step == 0 else f"step {step}"
            r = ""
            if step > 0 and recorded["rewards"][step - 1] != now["rewards"][step - 1]:
                r = f" (reward {recorded['rewards'][step - 1]!r} -> {now['rewards'][step - 1]!r})"
            return f"first difference at {where}{r}"
    if recorded["steps"] != now["steps"]:
        return f"episode length {recorded['steps']} -> {now['steps']} steps"
    if recorded["metrics"] != now["metrics"]:
        keys = sorted(k for k in recorded["metrics"] if recorded["metrics"][k] != now["metrics"].get(k))
        return f"info['metrics'] differ in {keys}"
    return ""


def dump(trace: dict[str, Any], file: Path) -> None:
    """Write a trace atomically."""
    file.parent.mkdir(parents=True, exist_ok=True)
    tmp = file.with_suffix(".tmp")
    tmp.write_text(json.dumps(trace, separators=(",", ":"), allow_nan=True) + "\n")
    tmp.replace(file)
