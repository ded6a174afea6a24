"""Rendering is silent: the first rgb_array frame prints nothing on stderr and is not black."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import evcorridor

ROOT = Path(__file__).resolve().parents[2]
RENDER = """
import gymnasium as gym, numpy as np, evcorridor
for env_id in evcorridor.ENV_IDS:
    env = gym.make(env_id, config={"horizon_s": 40, "warmup_s": 30, "ev_entry_time_s": (0.0, 10.0)},
                   render_mode="rgb_array")
    env.reset(seed=0)
    env.step(0)
    frame = env.render()
    env.close()
    print(env_id, frame.shape, float(frame.std()))
"""


def test_first_render_is_silent_and_drawn() -> None:
    # as on a headless machine without a session: no runtime dir, no audio or video driver chosen
    env = {k: v for k, v in os.environ.items() if k not in ("XDG_RUNTIME_DIR", "SDL_AUDIODRIVER", "SDL_VIDEODRIVER")}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])  # this checkout, not an installed one
    proc = subprocess.run(
        [sys.executable, "-c", RENDER], cwd=ROOT, env=env, capture_output=True, text=True, timeout=300, check=False
    )
    assert proc.returncode == 0, proc.stderr
    assert "ALSA" not in proc.stderr and "XDG_RUNTIME_DIR" not in proc.stderr, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == len(evcorridor.ENV_IDS)
    for line in lines:
        assert float(line.rsplit(" ", 1)[1]) > 5, line  # drawn, not a black or blank frame
