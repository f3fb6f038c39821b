"""``tailsitter-record``: fly a policy on an env, write a Rerun recording and/or an MP4 video.

Examples::

    tailsitter-record TailSitter/Transition-v0 --policy pucci --rrd out/transition.rrd --mp4 out/transition.mp4
    tailsitter-record TailSitter/Hover-v0 --policy casau --episodes 3 --wind casau_gust --rrd out/hover.rrd
    tailsitter-record TailSitter/PathFollowing-v0 --policy consolini --env-kwarg path=cassini --mp4 out/path.mp4
    tailsitter-record hover --policy hover_ppo --rrd out/hover_ppo.rrd      # a shipped agent, by name
    tailsitter-record TailSitter/Recovery-v0 --policy runs/recovery/final --spawn

Open a recording with ``rerun out/transition.rrd`` (on a machine without a display:
``rerun --serve-web out/transition.rrd`` and open the printed address in a browser). With no
output option the recording goes to ``out/record/<env>_<policy>.rrd``. Existing files are
replaced only with ``--overwrite``. Everything is checked before the flight: the env id or alias,
the numbers, the policy or agent, that the outputs can be written, that ``--spawn`` has a
display and that a ``--connect`` server listens; a rejected argument leaves no file or folder
behind. Outputs are written as ``<name>.incomplete-<pid>.rrd|mp4`` and renamed when complete;
after Ctrl-C (SIGINT) or SIGTERM the recording and the video are finalised with what was flown
and named ``<name>.partial.rrd|mp4``. Agents saved as SB3 pickles load only with
``--trust-agent-code`` (unpickling runs their code). Exit status: 0 flown, 2 bad arguments,
130 interrupted (SIGINT), 143 terminated (SIGTERM).
"""

from __future__ import annotations

import argparse
import ast
import math
import os
import socket
import sys
import time
import urllib.parse
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import tailsitter  # noqa: F401  (registers the ids, selects EGL when headless)
from tailsitter.controllers.rollout import EpisodeOutcome, Observer
from tailsitter.controllers.rollout import fly as fly_episodes
from tailsitter.scripts import cli

DEFAULT_ENV_ID = "TailSitter/Transition-v0"
DEFAULT_VIEWER_URL = "rerun+http://127.0.0.1:9876/proxy"  # what RerunRecorder's connect=True streams to


@dataclass
class EpisodeSummary:
    """What one episode did: SI (``units="SI"``) or Hauser's normalised units (``"normalised"``,
    the ``pvtol`` airframe: lengths, speeds, times are not m, m/s, s); pitch in degrees."""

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
    units: str = "SI"

    def line(self) -> str:
        u = cli.UNIT_LABELS[self.units]
        note = " (normalised units: pvtol, g = 1)" if self.units == "normalised" else ""
        return (f"episode {self.episode} (seed {self.seed}): {self.steps} steps, {self.time:.2f} {u['time']}, "
                f"{self.reason}, success={self.is_success}, return={self.episode_return:.1f}, final speed "
                f"{self.final_speed:.2f} {u['speed']}, pitch {self.final_pitch_deg:.1f} deg, altitude change "
                f"{self.altitude_change:+.2f} {u['length']}, distance {self.distance:.1f} {u['length']}, "
                f"max T/W {self.max_thrust_to_weight:.2f}, mean tracking error {self.mean_tracking_error:.3f}{note}")


def parse_value(text: str) -> Any:
    """A Python literal (number, tuple, True, None, ...) or, failing that, the string itself."""
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError):  # too deeply nested: a string
        return text


def parse_env_kwargs(items: list[str]) -> dict[str, Any]:
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"--env-kwarg expects key=value, got {item!r}")
        out[key.strip()] = parse_value(value.strip())
    return out


class _StepBar(Observer):
    """A tqdm bar over the steps of every episode (an episode ended early fills its remainder)."""

    def __init__(self, bar, max_steps: int):
        self.bar, self.max_steps = bar, max_steps
        self.steps = 0

    def start(self, venv, observations, info) -> None:
        self.steps = 0

    def step(self, venv, step) -> None:
        self.steps += 1
        self.bar.update(1)

    def end(self, venv, i: int) -> None:
        self.bar.update(max(0, self.max_steps - self.steps))


def fly(env, policy, episodes: int, seed: int | None = 0, progress: bool = True,
        on_episode=None) -> list[EpisodeSummary]:
    """Run ``episodes`` episodes (reset seeds ``seed + i``) on the one rollout loop
    (:func:`tailsitter.controllers.rollout.fly`) and summarise each; ``on_episode(summary)`` is
    called as each one ends."""
    from tqdm import tqdm

    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    base = env.unwrapped
    weight = base.airframe.weight
    units = cli.unit_system(base.airframe)
    max_steps = int(math.ceil(base.task.duration / base.dt - 1e-9))
    summaries: list[EpisodeSummary] = []

    def summarise(e: dict) -> None:
        i = len(summaries)
        start, end = e["start_state"], e["end_state"]  # x, z, theta, vx, vz, q
        summaries.append(EpisodeSummary(
            episode=i, seed=None if seed is None else seed + i, steps=e["steps"], time=e["time"],
            episode_return=e["return"], terminated=e["terminated"], truncated=e["truncated"], reason=e["reason"],
            is_success=e["is_success"], final_speed=math.hypot(end[3], end[4]), final_pitch_deg=math.degrees(end[2]),
            altitude_change=end[1] - start[1], distance=math.hypot(end[0] - start[0], end[1] - start[1]),
            max_thrust_to_weight=e["max_thrust"] / weight, mean_tracking_error=e["mean_tracking_error"], units=units))
        if on_episode is not None:
            on_episode(summaries[-1])

    with tqdm(total=episodes * max_steps, disable=not progress, unit="step", dynamic_ncols=True) as bar:
        fly_episodes(env, policy, episodes, seed, [EpisodeOutcome(on_end=summarise), _StepBar(bar, max_steps)])
    return summaries


def make_recorded_env(env_id: str, policy_name: str, *, seed: int | None = 0, rrd: str | Path | None = None,
                      mp4: str | Path | None = None, spawn: bool = False, connect: bool | str | None = None,
                      env_kwargs: dict | None = None, policy_kwargs: dict | None = None,
                      video_kwargs: dict | None = None, trust_code: bool = False):
    """(env wrapped in its recorders, policy): ``env_id`` made with what the policy needs (e.g.
    Pucci's 4 ms control period) overridden by ``env_kwargs``; nothing flown yet.

    Raises ``ValueError``/``TypeError`` for bad env options, an unknown policy or an agent that
    cannot be loaded for this env (``AgentLoadError``, naming the file). ``trust_code``: an
    agent saved as SB3 pickles may be loaded (its code runs).
    """
    import gymnasium as gym

    from tailsitter.controllers.registry import make_policy, policy_env_kwargs
    from tailsitter.envs.viewers.recording import RerunRecorder, has_modes
    from tailsitter.envs.viewers.video import VideoRecorder

    env = gym.make(env_id, **{**policy_env_kwargs(policy_name), **(env_kwargs or {})})
    try:
        policy = make_policy(policy_name, env, **({"trust_code": True} if trust_code else {}), **(policy_kwargs or {}))
        mode = {"policy": policy} if has_modes(policy) else {}
        if rrd is not None or spawn or connect:
            env = RerunRecorder(env, rrd, spawn=spawn, connect=connect,
                                recording_name=f"{env_id} / {Path(str(policy_name)).name} / seed {seed}", **mode)
        if mp4 is not None:
            env = VideoRecorder(env, mp4, **(video_kwargs or {}), **mode)
    except BaseException:
        env.close()
        raise
    return env, policy


def record(env_id: str, policy_name: str, *, episodes: int = 1, seed: int | None = 0, rrd: str | Path | None = None,
           mp4: str | Path | None = None, spawn: bool = False, connect: bool | str | None = None,
           env_kwargs: dict | None = None, policy_kwargs: dict | None = None, video_kwargs: dict | None = None,
           progress: bool = True) -> list[EpisodeSummary]:
    """Make ``env_id``, the policy, the recorders; fly; close. Returns the episode summaries."""
    env, policy = make_recorded_env(env_id, policy_name, seed=seed, rrd=rrd, mp4=mp4, spawn=spawn, connect=connect,
                                    env_kwargs=env_kwargs, policy_kwargs=policy_kwargs, video_kwargs=video_kwargs)
    try:
        return fly(env, policy, episodes, seed, progress)
    finally:
        env.close()


def viewer_problem(spawn: bool, connect: bool | str | None) -> str | None:
    """Why the Rerun viewer target cannot work here (or None), checked before flying: ``--spawn``
    needs a display; ``--connect`` needs a server listening at its URL's host and port."""
    if spawn and sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        return ("--spawn needs a display, and DISPLAY and WAYLAND_DISPLAY are unset: write a file with "
                "--rrd out/flight.rrd instead and open it with `rerun out/flight.rrd` where there is a display, "
                "or `rerun --serve-web out/flight.rrd` to view it in a browser")
    if connect:
        url = connect if isinstance(connect, str) else DEFAULT_VIEWER_URL
        parsed = urllib.parse.urlparse(url.removeprefix("rerun+"))
        try:
            host, port = parsed.hostname, parsed.port or (443 if parsed.scheme == "https" else 80)
        except ValueError:
            host = None
        if parsed.scheme not in ("http", "https") or not host:
            return f"--connect {url!r} is not a Rerun gRPC URL (e.g. {DEFAULT_VIEWER_URL})"
        try:
            with socket.create_connection((host, port), timeout=2.0):
                pass
        except OSError as error:
            return (f"--connect: no Rerun viewer or server listening at {host}:{port} ({error.strerror or error}); "
                    "start one first (`rerun`, or `rerun --serve-web` on a machine without a display) or write a "
                    "file with --rrd")
    return None


def build_parser() -> argparse.ArgumentParser:
    """The ``tailsitter-record`` argument parser (every option with its meaning and default)."""
    from tailsitter.controllers.sb3_policy import shipped_agents
    from tailsitter.envs import ENV_ALIASES

    p = argparse.ArgumentParser(prog="tailsitter-record", description=__doc__.split("\n\n")[0],
                                formatter_class=cli.HelpFormatter, epilog=__doc__.split("\n\n", 1)[1])

    cli.add_version(p)
    p.add_argument("env_id", nargs="?", type=cli.env_id, default=None,
                   help="env id or alias (" + ", ".join(ENV_ALIASES) + "); default: the env a saved agent was "
                        f"trained on, else {DEFAULT_ENV_ID}")
    p.add_argument("--policy", default="random",
                   help="random | pucci | casau | consolini | a shipped agent (" + ", ".join(shipped_agents())
                        + ") | the path of a saved agent's folder (./my_agent, runs/hover/final)")
    p.add_argument("--trust-agent-code", action="store_true",
                   help="also load an agent saved as stable-baselines3 pickles (model.zip, vecnormalize.pkl): "
                        "unpickling RUNS ANY CODE it carries, so only for files you trust (default: refused)")
    p.add_argument("--episodes", type=cli.positive_int, default=1, help="episodes to fly")
    p.add_argument("--seed", type=cli.non_negative_int, default=0, help="episode i is reset with seed + i")
    p.add_argument("--airframe", help="pucci | casau | pvtol (default: the task's)")
    p.add_argument("--wind", help="wind preset or spec, a Python literal (e.g. calm, casau_gust; default: the task's)")
    p.add_argument("--env-kwarg", action="append", default=[], metavar="KEY=VALUE",
                   help="more env/task options, Python literals (repeatable), e.g. target_speed=15")
    p.add_argument("--policy-kwarg", action="append", default=[], metavar="KEY=VALUE",
                   help="passed to the policy's from_env (repeatable)")
    p.add_argument("--rrd", help="write a Rerun recording here (default: out/record/<env>_<policy>.rrd when "
                                 "no other output is given)")
    p.add_argument("--mp4", help="write an MP4 video here (default: no video)")
    p.add_argument("--overwrite", action="store_true", help="replace existing --rrd / --mp4 files")
    p.add_argument("--spawn", action="store_true", help="stream to a newly spawned Rerun viewer (needs a display)")
    p.add_argument("--connect", nargs="?", const=True, default=None, metavar="URL",
                   help=f"stream to a running Rerun viewer or server (URL default {DEFAULT_VIEWER_URL})")
    p.add_argument("--width", type=cli.positive_int, default=640, help="video width [px]")
    p.add_argument("--height", type=cli.positive_int, default=360, help="video height [px]")
    p.add_argument("--max-fps", type=cli.positive_float, default=25.0,
                   help="video frame rate bound [1/s]; playback stays real time")
    p.add_argument("--camera", default="chase", help="chase (tracking) or a model camera (side)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def _agent_env_id(policy: str) -> str | None:
    """The env id a saved or shipped agent was trained on, or None (a baseline, or not readable)."""
    from tailsitter.controllers.registry import POLICY_NAMES

    if policy in POLICY_NAMES:
        return None
    try:
        from tailsitter.controllers.sb3_policy import AgentLoadError, _read_meta, agent_directory

        return _read_meta(agent_directory(policy))["env_id"]
    except (AgentLoadError, ImportError):
        return None  # make_policy reports it


def main(argv: list[str] | None = None) -> int:
    """Console entry point: the exit status (0 flown, 2 bad arguments, 130 interrupted, 143 terminated)."""
    with cli.stop_signals():
        try:
            return _main(argv)
        except KeyboardInterrupt as error:  # before the recorders existed
            return cli.report_interrupted("nothing was recorded", error)


def _main(argv: list[str] | None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        env_kwargs = parse_env_kwargs(args.env_kwarg)
        policy_kwargs = parse_env_kwargs(args.policy_kwarg)
    except ValueError as e:
        parser.error(str(e))
    if args.airframe:
        env_kwargs["airframe"] = args.airframe
    if args.wind:
        env_kwargs["wind"] = parse_value(args.wind)
    env_id = args.env_id or _agent_env_id(args.policy) or DEFAULT_ENV_ID
    rrd = args.rrd
    if rrd is None and args.mp4 is None and not args.spawn and not args.connect:
        rrd = f"out/record/{env_id.split('/')[-1]}_{Path(args.policy).stem}.rrd"
    for path, option in ((rrd, "--rrd"), (args.mp4, "--mp4")):
        problem = path is not None and cli.output_file_problem(path, args.overwrite, option)
        if problem:
            parser.error(problem)
    problem = viewer_problem(args.spawn, args.connect)
    if problem:
        parser.error(problem)
    video_kwargs = {"width": args.width, "height": args.height, "max_fps": args.max_fps, "camera": args.camera}
    t0 = time.perf_counter()
    try:
        env, policy = make_recorded_env(env_id, args.policy, seed=args.seed, rrd=rrd, mp4=args.mp4, spawn=args.spawn,
                                        connect=args.connect, env_kwargs=env_kwargs, policy_kwargs=policy_kwargs,
                                        video_kwargs=video_kwargs, trust_code=args.trust_agent_code)
    except (ValueError, TypeError) as e:  # bad env options, unknown policy, an agent that does not fit
        parser.error(str(e))
    from tailsitter.envs.viewers.recording import mark_interrupted, written_outputs

    flown: list[EpisodeSummary] = []
    try:
        fly(env, policy, args.episodes, args.seed, not args.no_progress,
            on_episode=lambda s: (flown.append(s), print(s.line())))
    except KeyboardInterrupt as error:  # SIGINT or SIGTERM: the recorders are finalised as partial
        mark_interrupted(env)
        env.close()
        kept = ", ".join(str(p) for p in written_outputs(env)) or "nothing"
        return cli.report_interrupted(f"{len(flown)} of {args.episodes} episodes flown; recorded so far: {kept}", error)
    except BaseException:
        mark_interrupted(env)  # a failed flight: what was recorded is kept, named partial
        env.close()
        raise
    env.close()
    for label, path in (("rerun recording", rrd), ("video", args.mp4)):
        if path is not None:
            print(f"{label}: {path} ({Path(path).stat().st_size / 1e6:.2f} MB)")
    if rrd is not None:
        print(f"open it with: rerun {rrd}   (no display: rerun --serve-web {rrd})")
    print(f"wall time {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
