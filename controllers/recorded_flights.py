"""A policy flown while the viewers record: Rerun recordings and videos of whole episodes.

The viewers (:mod:`tailsitter.envs.viewers`) know no policy; this module, above both, flies a
policy through the one rollout loop (:func:`tailsitter.controllers.rollout.fly`) with a recorder
wrapped around the env. Episode ``i`` is reset with seed ``seed + i`` (``None``: unseeded). An
interrupted or failed flight keeps what was recorded under the partial name
(:meth:`~tailsitter.envs.viewers.rerun_logger.FlightLogger.mark_interrupted`).
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym

from tailsitter.controllers.rollout import EpisodeOutcome, fly
from tailsitter.envs.viewers.policy_modes import has_modes
from tailsitter.envs.viewers.recording import RerunRecorder
from tailsitter.envs.viewers.video import VideoRecorder


def check_episodes(episodes) -> int:
    """``episodes`` if it is an integer >= 1, else ``ValueError``."""
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes must be an integer >= 1, got {episodes!r}")
    return episodes


def fly_episodes(env, policy, episodes: int, seed: int | None) -> list[dict]:
    """Fly ``policy`` (``predict``, optional ``reset``) on ``env`` for ``episodes`` episodes; one
    dict per episode: ``steps``, ``return``, ``terminated``, ``truncated``, ``is_success``, ``time`` [s]."""
    check_episodes(episodes)
    outcome = EpisodeOutcome()
    fly(env, policy, episodes, seed, [outcome])
    keys = ("steps", "return", "terminated", "truncated", "is_success", "time")
    return [{k: e[k] for k in keys} for e in outcome.episodes]


def _fly_into(recorder: gym.Env, output, policy, episodes: int, seed: int | None) -> list[dict]:
    """Fly through ``recorder`` and close its ``output`` (a Rerun logger or a video): under its final
    name when done, under the partial name when interrupted or failed (then the error goes on)."""
    try:
        episodes_flown = fly_episodes(recorder, policy, episodes, seed)
    except BaseException:
        output.mark_interrupted()
        output.close()
        raise
    output.close()
    return episodes_flown


def record_rerun(env: gym.Env, policy, path: str | Path | None = None, *, episodes: int = 1,
                 seed: int | None = 0, **logger_kwargs) -> list[dict]:
    """Fly ``policy`` (``predict``/``reset``) on ``env`` for ``episodes`` episodes, logging to Rerun
    (:class:`~tailsitter.envs.viewers.recording.RerunRecorder`; a hybrid controller's mode too).
    Returns one dict per episode (:func:`fly_episodes`)."""
    check_episodes(episodes)
    if "mode_fn" not in logger_kwargs and has_modes(policy):
        logger_kwargs["policy"] = policy
    recorder = RerunRecorder(env, path, **logger_kwargs)
    return _fly_into(recorder, recorder.logger, policy, episodes, seed)


def record_video(env: gym.Env, policy, path: str | Path, *, episodes: int = 1, seed: int | None = 0,
                 **video_kwargs) -> dict:
    """Fly ``policy`` for ``episodes`` episodes and write one MP4
    (:class:`~tailsitter.envs.viewers.video.VideoRecorder`). Returns ``{"path", "frames", "fps", "steps"}``."""
    check_episodes(episodes)
    if "mode_fn" not in video_kwargs and has_modes(policy):
        video_kwargs["policy"] = policy
    recorder = VideoRecorder(env, path, **video_kwargs)
    episodes_flown = _fly_into(recorder, recorder.video, policy, episodes, seed)
    return {"path": str(path), "frames": recorder.video.frames, "fps": recorder.video.fps,
            "steps": sum(e["steps"] for e in episodes_flown)}
