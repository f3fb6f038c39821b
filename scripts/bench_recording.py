"""Per-step cost of Rerun logging and of video recording, side by side with the bare env.

Runs the same open-loop flight (hover thrust, a slow torque sine) on ``TailSitter/Transition-v0``
with: the bare env; both recorders constructed with ``enabled=False``; Rerun logging to a
temporary ``.rrd``; video recording to a temporary ``.mp4``; both. The configurations are
interleaved over ``--repeats`` rounds and the median wall time per env step is reported with
its ratio to the bare env. Video cost depends on the frame size and rate (a frame every
``frame_skip`` steps) and is dominated by Mesa's software GL on a machine without GPU.

    python -m tailsitter.scripts.bench_recording [--steps 1000] [--video-steps 200] [--repeats 3]
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import tailsitter  # noqa: F401
from tailsitter.scripts import cli


def _run(env, steps: int, seed: int = 0) -> float:
    """Seconds per env.step over ``steps`` steps (an episode end inside the run resets, timed)."""
    base = env.unwrapped
    weight = base.airframe.weight
    env.reset(seed=seed)
    actions = [np.array([weight, 2.0 * math.sin(0.05 * k)]) for k in range(steps)]
    t0 = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset(seed=seed)
    return (time.perf_counter() - t0) / steps


RUN_TIME = "takes about 1 min at the defaults (3 repeats; measured on this 2-core machine under load, Dec 2026)"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tailsitter.scripts.bench_recording", description=__doc__.split("\n\n")[0],
                                formatter_class=cli.HelpFormatter)
    cli.add_version(p)
    p.add_argument("--steps", type=cli.positive_int, default=1000, help="env steps per run without video")
    p.add_argument("--video-steps", type=cli.positive_int, default=200, help="env steps per run with video")
    p.add_argument("--repeats", type=cli.positive_int, default=3, help="interleaved runs of every configuration "
                   "(the median is reported)")
    p.add_argument("--width", type=cli.positive_int, default=640, help="video frame width [pixels]")
    p.add_argument("--height", type=cli.positive_int, default=360, help="video frame height [pixels]")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = p.parse_args(argv)
    cli.announce_run_time(p.prog, RUN_TIME)

    import gymnasium as gym

    from tailsitter.envs.viewers.recording import RerunRecorder
    from tailsitter.envs.viewers.video import VideoRecorder

    tmp = Path(tempfile.mkdtemp(prefix="bench_recording_"))
    vkw = {"width": args.width, "height": args.height}

    def bare():
        return gym.make("TailSitter/Transition-v0")

    configs = {
        "bare env": (lambda: bare(), args.steps),
        "both recorders, enabled=False": (
            lambda: VideoRecorder(RerunRecorder(bare(), None, enabled=False), None, enabled=False), args.steps),
        "rerun on": (lambda: RerunRecorder(bare(), tmp / "b.rrd"), args.steps),
        f"video on ({args.width}x{args.height}, 25 fps)": (lambda: VideoRecorder(bare(), tmp / "b.mp4", **vkw), args.video_steps),
        "video on, antialias=False": (lambda: VideoRecorder(bare(), tmp / "d.mp4", antialias=False, **vkw),
                                      args.video_steps),
        "rerun + video on": (lambda: VideoRecorder(RerunRecorder(bare(), tmp / "c.rrd"), tmp / "c.mp4", **vkw),
                             args.video_steps),
        "bare env (again)": (lambda: bare(), args.steps),
    }
    from tqdm import tqdm

    results: dict[str, list[float]] = {k: [] for k in configs}
    runs = [(name, make, steps) for _ in range(args.repeats) for name, (make, steps) in configs.items()]
    for name, make, steps in tqdm(runs, desc="runs", disable=args.no_progress, leave=False):
        env = make()
        results[name].append(_run(env, steps))
        env.close()
    base = statistics.median(results["bare env"] + results["bare env (again)"])
    print(f"{'configuration':<40} {'us/step':>10} {'x bare':>8} {'ms/frame':>9}")
    for name, values in results.items():
        m = statistics.median(values)
        per_frame = f"{2 * (m - base) * 1e3:>9.1f}" if "video" in name else ""
        print(f"{name:<40} {m * 1e6:>10.1f} {m / base:>8.2f} {per_frame}")
    print(f"(median of {args.repeats} interleaved runs; {args.steps} steps, {args.video_steps} with video; "
          "the video renders one frame every 2 steps of 20 ms)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
