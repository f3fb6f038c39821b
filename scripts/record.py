"""``tailsitter-record``: fly a policy on an env, write a Rerun recording and/or an MP4 video.

Examples::

    tailsitter-record TailSitter/Transition-v0 --policy pucci --rrd out/transition.rrd --mp4 out/transition.mp4
    tailsitter-record TailSitter/Hover-v0 --policy casau --episodes 3 --wind casau_gust --rrd out/hover.rrd
    tailsitter-record TailSitter/PathFollowing-v0 --policy consolini --env-kwarg path=cassini --mp4 out/path.mp4
    tailsitter-record TailSitter/Recovery-v0 --policy runs/recovery/model.zip --spawn

Open a recording with ``rerun out/transition.rrd``. With no output option the recording goes to
``out/record/<env>_<policy>.rrd``.
"""

from __future__ import annotations

import argparse
import ast
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import tailsitter  # noqa: F401  (registers the ids, selects EGL when headless)


@dataclass
class EpisodeSummary:
    """What one episode did (SI; pitch in degrees where the name says so)."""

    episode: int
    seed: int | None
    steps: int
    time: float
    episode_return: float
    terminated: bool
    truncated: bool
    reason: str
    is_success: bool
    final_speed: float
    final_pitch_deg: float
    altitude_change: float
    distance: float
    max_thrust_to_weight: float
    mean_tracking_error: float

    def line(self) -> str:
        return (f"episode {self.episode} (seed {self.seed}): {self.steps} steps, {self.time:.2f} s, {self.reason}, "
                f"success={self.is_success}, return={self.episode_return:.1f}, final speed {self.final_speed:.2f} m/s, "
                f"pitch {self.final_pitch_deg:.1f} deg, altitude change {self.altitude_change:+.2f} m, "
                f"distance {self.distance:.1f} m, max T/W {self.max_thrust_to_weight:.2f}, "
                f"mean tracking error {self.mean_tracking_error:.3f}")


def parse_value(text: str) -> Any:
    """A Python literal (number, tuple, True, None, ...) or, failing that, the string itself."""
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


def parse_env_kwargs(items: list[str]) -> dict[str, Any]:
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"--env-kwarg expects key=value, got {item!r}")
        out[key.strip()] = parse_value(value.strip())
    return out


def fly(env, policy, episodes: int, seed: int | None = 0, progress: bool = True) -> list[EpisodeSummary]:
    """Run ``episodes`` episodes (reset seeds ``seed + i``) and summarise each."""
    from tqdm import tqdm

    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    base = env.unwrapped
    weight = base.airframe.mass * base.airframe.gravity
    max_steps = int(math.ceil(base.task.duration / base.dt - 1e-9))
    summaries = []
    with tqdm(total=episodes * max_steps, disable=not progress, unit="step", dynamic_ncols=True) as bar:
        for i in range(episodes):
            ep_seed = None if seed is None else seed + i
            obs, info = env.reset(seed=ep_seed)
            policy.reset()
            start = base.state
            total, steps, max_thrust, errors = 0.0, 0, 0.0, []
            terminated = truncated = False
            while not (terminated or truncated):
                action, _ = policy.predict(obs, deterministic=True)
                obs, reward, terminated, truncated, info = env.step(action)
                total += float(reward)
                steps += 1
                max_thrust = max(max_thrust, float(info.get("thrust", 0.0)))
                if "tracking_error" in info:
                    errors.append(float(info["tracking_error"]))
                bar.update(1)
            bar.update(max_steps - steps)
            end = base.state
            reasons = [k for k in ("crashed", "out_of_envelope", "diverged") if info.get(k)]
            reason = ("terminated (" + ", ".join(reasons or ["failure"]) + ")") if terminated else "time limit"
            summaries.append(EpisodeSummary(
                episode=i, seed=ep_seed, steps=steps, time=float(info.get("time", math.nan)), episode_return=total,
                terminated=terminated, truncated=truncated, reason=reason, is_success=bool(info.get("is_success", False)),
                final_speed=math.hypot(end["vx"], end["vz"]), final_pitch_deg=math.degrees(end["theta"]),
                altitude_change=end["z"] - start["z"], distance=math.hypot(end["x"] - start["x"], end["z"] - start["z"]),
                max_thrust_to_weight=max_thrust / weight,
                mean_tracking_error=float(sum(errors) / len(errors)) if errors else math.nan))
    return summaries


def record(env_id: str, policy_name: str, *, episodes: int = 1, seed: int | None = 0, rrd: str | Path | None = None,
           mp4: str | Path | None = None, spawn: bool = False, connect: bool | str | None = None,
           env_kwargs: dict | None = None, policy_kwargs: dict | None = None, video_kwargs: dict | None = None,
           progress: bool = True) -> list[EpisodeSummary]:
    """Make ``env_id``, the policy, the recorders; fly; close. Returns the episode summaries."""
    import gymnasium as gym

    from tailsitter.controllers.registry import make_policy, policy_env_kwargs
    from tailsitter.envs.recording import RerunRecorder, has_modes
    from tailsitter.envs.video import VideoRecorder

    # what the policy needs (e.g. Pucci's 4 ms control period), overridden by what the user gave
    env = gym.make(env_id, **{**policy_env_kwargs(policy_name), **(env_kwargs or {})})
    try:
        policy = make_policy(policy_name, env, **(policy_kwargs or {}))
        mode = {"policy": policy} if has_modes(policy) else {}
        if rrd is not None or spawn or connect:
            env = RerunRecorder(env, rrd, spawn=spawn, connect=connect,
                                recording_name=f"{env_id} / {Path(str(policy_name)).name} / seed {seed}", **mode)
        if mp4 is not None:
            env = VideoRecorder(env, mp4, **(video_kwargs or {}), **mode)
        return fly(env, policy, episodes, seed, progress)
    finally:
        env.close()


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="tailsitter-record", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__.split("\n\n", 1)[1])
    p.add_argument("env_id", nargs="?", default="TailSitter/Transition-v0", help="Gymnasium id (default %(default)s)")
    p.add_argument("--policy", default="random", help="random | pucci | casau | consolini | path to a saved SB3 model")
    p.add_argument("--episodes", type=int, default=1)
    p.add_argument("--seed", type=int, default=0, help="episode i is reset with seed + i")
    p.add_argument("--airframe", help="pucci | casau | pvtol (default: the task's)")
    p.add_argument("--wind", help="wind preset or spec (e.g. calm, casau_gust)")
    p.add_argument("--env-kwarg", action="append", default=[], metavar="KEY=VALUE",
                   help="more env/task options, Python literals (repeatable), e.g. target_speed=15")
    p.add_argument("--policy-kwarg", action="append", default=[], metavar="KEY=VALUE", help="passed to the policy's from_env")
    p.add_argument("--rrd", help="write a Rerun recording here")
    p.add_argument("--mp4", help="write an MP4 video here")
    p.add_argument("--spawn", action="store_true", help="stream to a newly spawned Rerun viewer (needs a display)")
    p.add_argument("--connect", nargs="?", const=True, default=None, metavar="URL",
                   help="stream to a running Rerun viewer (default rerun+http://127.0.0.1:9876/proxy)")
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--height", type=int, default=360)
    p.add_argument("--max-fps", type=float, default=25.0, help="video frame rate bound; playback stays real time")
    p.add_argument("--camera", default="chase", help="chase (tracking) or a model camera (side)")
    p.add_argument("--no-progress", action="store_true")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        env_kwargs = parse_env_kwargs(args.env_kwarg)
        policy_kwargs = parse_env_kwargs(args.policy_kwarg)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if args.airframe:
        env_kwargs["airframe"] = args.airframe
    if args.wind:
        env_kwargs["wind"] = parse_value(args.wind)
    rrd = args.rrd
    if rrd is None and args.mp4 is None and not args.spawn and not args.connect:
        rrd = f"out/record/{args.env_id.split('/')[-1]}_{Path(args.policy).stem}.rrd"
    video_kwargs = {"width": args.width, "height": args.height, "max_fps": args.max_fps, "camera": args.camera}
    t0 = time.perf_counter()
    try:
        summaries = record(args.env_id, args.policy, episodes=args.episodes, seed=args.seed, rrd=rrd, mp4=args.mp4,
                           spawn=args.spawn, connect=args.connect, env_kwargs=env_kwargs, policy_kwargs=policy_kwargs,
                           video_kwargs=video_kwargs, progress=not args.no_progress)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    for s in summaries:
        print(s.line())
    for label, path in (("rerun recording", rrd), ("video", args.mp4)):
        if path is not None:
            print(f"{label}: {path} ({Path(path).stat().st_size / 1e6:.2f} MB)")
    if rrd is not None:
        print(f"open it with: rerun {rrd}")
    print(f"wall time {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
