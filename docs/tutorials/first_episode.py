"""Tutorial: run an environment with a baseline, and save a video of the ambulance's trip.

Run it from a source checkout: ``python docs/tutorials/first_episode.py``. It needs the ``video``
extra (``pip install -e ".[video]"``: moviepy, which brings its own ffmpeg) and takes about half a
minute on two cores. ``EVCORRIDOR_TUTORIAL_VIDEO_FPS=2`` draws 2 frames per simulated second instead
of 5 (CI does that); ``EVCORRIDOR_TUTORIAL_OUT=DIR`` keeps the video and the frames (default: a
temporary folder).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import gymnasium as gym

import evcorridor  # noqa: F401 (registers the EVCorridor/* ids)
from evcorridor.controllers.registry import config_for, get
from evcorridor.envs.docs import png
from evcorridor.envs.viewer import record_video

ENV_ID = "EVCorridor/Corridor-v2"  # four signals on an arterial; the ambulance drives its length
SEED = 10000  # the corridor track's first public seed
FPS = int(os.environ.get("EVCORRIDOR_TUTORIAL_VIDEO_FPS", "5"))  # frames per simulated second (one per substep)
OUT = Path(os.environ.get("EVCORRIDOR_TUTORIAL_OUT") or tempfile.mkdtemp(prefix="evcorridor-video-"))
OUT.mkdir(parents=True, exist_ok=True)

# 1. One episode with a baseline. A controller is anything with stable-baselines3's predict();
#    the registry builds the built-in ones by name, with the action mode they drive.
entry = get("preemption")  # signals that clear the way for the ambulance, max-pressure otherwise
config = config_for(entry, ENV_ID, {"camera": "follow", "camera_radius_m": 100.0, "video_frames_per_s": FPS})
env = gym.make(ENV_ID, config=config, render_mode="rgb_array")
controller = entry.make(env)

# 2. A video of the ambulance's trip only: gymnasium's RecordVideo, through record_video, which also
#    hands the env the recorder so that it captures the frames inside each one-second step. The
#    recording starts when the ambulance enters and stops once it is through.
env = record_video(env, str(OUT), episode_trigger=lambda _: False, disable_logger=True)  # we say when
core = env.unwrapped.core  # the traffic core's public state: where the ambulance is
obs, info = env.reset(seed=SEED)
truncated = False
while not truncated:
    action, _ = controller.predict(obs, deterministic=True)
    obs, reward, terminated, truncated, info = env.step(action)
    if core.ev_in_network() and not env.recording:
        env.start_recording("ambulance-trip")
        start_s = env.unwrapped.time
    if core.ev_done() and env.recording:
        env.stop_recording()  # writes ambulance-trip.mp4
        trip_s = env.unwrapped.time - start_s
metrics = info["metrics"]  # the last step's info holds the episode's metrics
env.close()

# 3. What happened. ev_response_time_s: from the ambulance's dispatch to the end of its trip, with
#    the seconds it waited to enter; mean_delay_s: the others' mean delay per trip against free flow.
print(f"{ENV_ID}, seed {SEED}, preemption:")
print(f"  ambulance response time {metrics['ev_response_time_s']:.1f} s (free flow {metrics['ev_free_flow_s']:.1f} s)")
print(f"  stops {metrics['ev_stops']}, through {metrics['ev_path']}")
print(f"  others: mean delay {metrics['mean_delay_s']:.1f} s per trip, {metrics['completed_veh']} trips done")

video = OUT / "ambulance-trip.mp4"
print(f"video of the {trip_s:.0f} s trip: {video} ({video.stat().st_size / 1e3:.0f} kB, {FPS} frames per second)")

# 4. A frame on its own: render() returns an RGB array [H, W, 3]. Each env's page shows one of these.
frame_env = gym.make(ENV_ID, config=config_for(entry, ENV_ID, {"camera": "fit"}), render_mode="rgb_array")
frame_controller = entry.make(frame_env)  # a controller may keep per-episode state: one per env
obs, _ = frame_env.reset(seed=SEED)
for _ in range(60):
    obs, *_ = frame_env.step(frame_controller.predict(obs, deterministic=True)[0])
frame = frame_env.render()
frame_env.close()
(OUT / "corridor.png").write_bytes(png(frame))
print(f"frame {frame.shape[1]}x{frame.shape[0]} px, 60 s in: {OUT / 'corridor.png'}")

# 5. The video can be read back with imageio (moviepy brings it).
import imageio.v2 as imageio  # noqa: E402

with imageio.get_reader(video) as reader:
    n_frames = sum(1 for _ in reader)
print(f"the video has {n_frames} frames")
