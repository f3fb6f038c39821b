"""``make demo``: the baseline transition flight, as a Rerun recording and a video.

Flies ``TailSitter/Transition-v0`` with Pucci's controller, made through the policy registry on
the env it declares (its requirements: the pucci airframe, a 4 ms control period), from hover to
wing-borne flight, writes ``out/demo/transition.rrd`` and
``out/demo/transition.mp4`` and prints a summary. Open the recording with
``rerun out/demo/transition.rrd``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import tailsitter  # noqa: F401  (registers the ids, selects EGL when headless)
from tailsitter.scripts import cli

ENV_ID = "TailSitter/Transition-v0"
POLICY = "pucci"


def build_parser() -> argparse.ArgumentParser:
    """The ``tailsitter-demo`` argument parser (every option with its meaning and default)."""
    p = argparse.ArgumentParser(prog="tailsitter-demo", description=__doc__.split("\n\n")[0],
                                formatter_class=cli.HelpFormatter,
                                epilog="Writes <out>/transition.rrd and <out>/transition.mp4 (existing ones only with "
                                       "--overwrite; under temporary names until complete; after Ctrl-C or SIGTERM "
                                       "finalised as transition.partial.rrd/.mp4). Exit status: 0 flown, 1 the flight "
                                       "diverged, 2 bad arguments, 130 interrupted, 143 terminated (SIGTERM).")
    cli.add_version(p)
    p.add_argument("--out", default="out/demo", help="output folder")
    p.add_argument("--seed", type=cli.non_negative_int, default=0, help="env seed")
    p.add_argument("--no-video", action="store_true", help="write the Rerun recording only")
    p.add_argument("--overwrite", action="store_true", help="replace an earlier demo's recording and video")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def main(argv: list[str] | None = None) -> int:
    """Console entry point: the exit status (0 flown, 1 diverged, 2 bad arguments, 130 interrupted)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    out = Path(args.out)
    rrd, mp4 = out / "transition.rrd", out / "transition.mp4"
    for path, option in ((rrd, "--out"), (None if args.no_video else mp4, "--out")):
        problem = path is not None and cli.output_file_problem(path, args.overwrite, option)
        if problem:
            parser.error(problem)
    with cli.stop_signals():
        try:
            return _fly_demo(args, rrd, mp4)
        except KeyboardInterrupt as error:
            from tailsitter.envs.viewers.output_files import partial_path

            kept = [str(partial_path(p)) for p in (rrd, mp4) if partial_path(p).exists()]
            return cli.report_interrupted("the demo flight stopped; what was recorded is in "
                                          + (", ".join(kept) or "no file"), error)


def _fly_demo(args, rrd: Path, mp4: Path) -> int:
    """Fly the demo, write ``rrd`` (and ``mp4``), print the summary; the exit status."""
    import gymnasium as gym

    from tailsitter.controllers.registry import make_policy, policy_env_kwargs
    from tailsitter.envs.viewers.recording import RerunRecorder, has_modes, mark_interrupted
    from tailsitter.envs.viewers.video import VideoRecorder
    from tailsitter.scripts.record import fly

    t0 = time.perf_counter()
    env = gym.make(ENV_ID, **policy_env_kwargs(POLICY))  # what the controller needs (airframe, control period)
    airframe, control_dt = env.unwrapped.airframe.name, env.unwrapped.dt
    policy_name = POLICY
    try:
        policy = make_policy(POLICY, env)
    except ImportError as e:
        print(f"NOTE: the Pucci controller is not available ({e}); flying the random policy instead, "
              "so the recording and the video show the pipeline, not the transition.", file=sys.stderr)
        policy_name = "random"
        policy = make_policy("random", env, seed=args.seed)
    mode = {"policy": policy} if has_modes(policy) else {}
    env = RerunRecorder(env, rrd, recording_name=f"demo: {ENV_ID}, {airframe}, {policy_name}", **mode)
    if not args.no_video:
        env = VideoRecorder(env, mp4, **mode)
    try:
        (summary,) = fly(env, policy, episodes=1, seed=args.seed, progress=not args.no_progress)
    except BaseException:  # interrupted (or failed): the recording and the video kept, named partial
        mark_interrupted(env)
        env.close()
        raise
    env.close()
    wall = time.perf_counter() - t0
    print(f"{ENV_ID}, airframe {airframe}, policy {policy_name}, control period {control_dt * 1e3:g} ms, "
          f"seed {args.seed}")
    print(f"  flight time          {summary.time:.2f} s ({summary.steps} steps), {summary.reason}")
    print(f"  success              {summary.is_success}")
    print(f"  final speed          {summary.final_speed:.2f} m/s")
    print(f"  final pitch          {summary.final_pitch_deg:.1f} deg (0 = level, 90 = hover)")
    print(f"  altitude change      {summary.altitude_change:+.2f} m")
    print(f"  distance flown       {summary.distance:.1f} m (start to end)")
    print(f"  max thrust / weight  {summary.max_thrust_to_weight:.2f}")
    print(f"  mean tracking error  {summary.mean_tracking_error:.3f} m/s")
    print(f"  return               {summary.episode_return:.1f}")
    for label, path in (("recording", rrd), ("video", mp4)):
        if path.exists() and not (label == "video" and args.no_video):
            print(f"  {label:<20} {path} ({path.stat().st_size / 1e6:.2f} MB)")
    print(f"  wall time            {wall:.1f} s")
    print(f"open the recording with: rerun {rrd}")
    return 0 if math.isfinite(summary.final_speed) else 1


if __name__ == "__main__":
    sys.exit(main())
