"""Rendering: silent and drawn on a headless machine, the ambulance where it is, fast, and videos that change nothing."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import evcorridor
from evcorridor.envs.viewer import EV_COLOUR, record_video
from evcorridor.sim import kernel as K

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


# ---------------------------------------------------------------- what a frame shows
SHORT = {"horizon_s": 40, "warmup_s": 10, "ev_entry_time_s": (0.0, 5.0)}


def _ambulance_world_xy(env) -> np.ndarray | None:
    """Return the ambulance's centre from the core's arrays and highway-env's own lane geometry (not the viewer's)."""
    core = env.unwrapped.core
    alive = core.alive()
    ev = alive[core.vi[K.I_CLASS, alive] == K.CLASS_EV]
    if ev.size == 0:
        return None
    s = int(ev[0])
    lane = env.unwrapped.network.lanes[core.vi[K.I_LANE, s]]
    return np.asarray(lane.position(core.vf[K.F_POS, s] - core.vf[K.F_LEN, s] / 2, 0.0))


def _ev_pixels(frame: np.ndarray) -> np.ndarray:
    return np.argwhere((frame == np.array(EV_COLOUR, dtype=np.uint8)).all(axis=-1))  # (row, col)


@pytest.mark.parametrize("camera", ["fit", "follow"])
@pytest.mark.parametrize("env_id", evcorridor.ENV_IDS)
def test_the_ambulance_is_drawn_where_it_is_and_nowhere_before_it_enters(env_id: str, camera: str) -> None:
    env = gym.make(env_id, config={**SHORT, "ev_entry_time_s": (8.0, 10.0), "camera": camera}, render_mode="rgb_array")
    env.reset(seed=1)
    frame = env.render()
    assert frame.std() > 5 and frame.mean() > 20  # drawn, not black
    assert _ambulance_world_xy(env) is None and len(_ev_pixels(frame)) == 0  # red is the ambulance's alone
    seen = 0
    for _ in range(30):
        env.step(env.action_space.sample())
        xy = _ambulance_world_xy(env)
        if xy is None:
            continue
        frame = env.render()
        col, row = env.unwrapped.viewer.to_pixel(xy)
        pixels = _ev_pixels(frame)
        assert len(pixels) >= 40, f"{env_id}: {len(pixels)} ambulance pixels"  # at least 16 x 9 px less the outline
        assert np.abs(pixels - [row, col]).max() <= 12, f"{env_id}: drawn away from ({row}, {col})"
        if camera == "follow":  # the camera keeps it in the middle
            assert abs(row - frame.shape[0] / 2) <= 2 and abs(col - frame.shape[1] / 2) <= 2
        seen += 1
    env.close()
    assert seen >= 10


@pytest.mark.parametrize("env_id", evcorridor.ENV_IDS)
def test_a_frame_takes_under_50_ms(env_id: str) -> None:
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    env.render()  # the first frame draws the road layer
    times = []
    for _ in range(10):
        env.step(env.action_space.sample())
        start = time.process_time()  # this process's CPU time: other jobs on the machine do not count
        env.render()
        times.append(time.process_time() - start)
    env.close()
    assert np.median(times) < 0.050, f"{env_id}: {np.median(times) * 1e3:.1f} ms per frame"


@pytest.mark.parametrize("env_id", evcorridor.ENV_IDS)
def test_a_video_has_the_frames_inside_each_step_and_changes_nothing(env_id: str, tmp_path: Path) -> None:
    imageio = pytest.importorskip("imageio")
    config = {**SHORT, "horizon_s": 12, "video_frames_per_s": 4}
    plain = gym.make(env_id, config=config)
    video = record_video(
        gym.make(env_id, config=config, render_mode="rgb_array"),
        str(tmp_path / "video"),
        episode_trigger=lambda _: True,
    )
    obs_a, _ = plain.reset(seed=3)
    obs_b, _ = video.reset(seed=3)
    actions = np.random.default_rng(0)
    done = False
    while not done:
        action = plain.action_space.sample() if actions.random() < 0.5 else 0
        obs_a, rew_a, _, trunc_a, info_a = plain.step(action)
        obs_b, rew_b, _, trunc_b, info_b = video.step(action)
        assert np.array_equal(obs_a, obs_b) and rew_a == rew_b and info_a["rewards"] == info_b["rewards"]
        done = trunc_a
    assert info_a["metrics"] == info_b["metrics"]
    video.close()
    (path,) = (tmp_path / "video").glob("*.mp4")
    reader = imageio.get_reader(path)
    frames = [f for f in reader]
    reader.close()
    assert abs(len(frames) - (1 + 12 * 4)) <= 1  # the reset's frame, then 4 per simulated second
    assert frames[5].std() > 5
    changes = [
        float(np.abs(b.astype(int) - a.astype(int)).mean()) for a, b in zip(frames[1:-1], frames[2:], strict=True)
    ]
    assert min(changes) > 0  # every frame moves on (vehicles drive between them)
