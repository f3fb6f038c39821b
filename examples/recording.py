"""A recording: Pucci's transition flight to Rerun (.rrd) and to video (.mp4).

    python examples/recording.py [--duration 20] [--out out/example]
    rerun out/example/transition.rrd        # or: rerun --serve-web out/example/transition.rrd

A recording of every env works the same way: wrap it in RerunRecorder and/or VideoRecorder.
"""

import argparse
from pathlib import Path

import gymnasium as gym

import tailsitter  # noqa: F401  (first: off-screen rendering on a machine without display)
from tailsitter.controllers.registry import make_policy
from tailsitter.controllers.recorded_flights import record_rerun, record_video

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--duration", type=float, default=20.0, help="flight time [s]")
parser.add_argument("--out", type=Path, default=Path("out/example"))
parser.add_argument("--no-video", action="store_true")
args = parser.parse_args()

env = gym.make("TailSitter/Transition-v0", control_dt=0.004, duration=args.duration)  # Pucci's law needs <= 5 ms
policy = make_policy("pucci", env)
episodes = record_rerun(env, policy, args.out / "transition.rrd", episodes=1, seed=0)
print(f"{args.out / 'transition.rrd'}: {episodes[0]['steps']} steps, success {episodes[0]['is_success']}")
if not args.no_video:
    video = record_video(env, policy, args.out / "transition.mp4", episodes=1, seed=0, width=640, height=360)
    print(f"{video['path']}: {video['frames']} frames at {video['fps']:.0f} fps")
