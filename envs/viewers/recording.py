"""Rerun recordings of tailsitter flights: the Gymnasium wrapper and a function for scripts.

:class:`RerunRecorder` wraps any tailsitter env and logs every reset and step through a
:class:`FlightLogger` (one recording: an ``.rrd`` file, a spawned viewer, a running viewer, or
several); :func:`tailsitter.controllers.recorded_flights.record_rerun` flies a policy with it. Open it with
``rerun out/flight.rrd``; it is written as ``flight.incomplete-<pid>.rrd`` and renamed when the
recorder is closed (:func:`mark_interrupted` first: renamed ``flight.partial.rrd``). It carries its blueprint (:mod:`.rerun_blueprint`: a chase and a
side-on 3D view framed on the aircraft, the events, the controller's mode, the plots).

Timelines: one per episode, ``episode 000``, ``episode 001``, ... (simulation time since that
episode's reset [s]; each holds its own episode only, so every plot starts at t = 0) and ``step``
(frame counter over the whole recording: one frame per ``reset`` and one per ``step``, every
episode one after the other; in the first episode ``step`` is the number of env steps taken).
Frames are recorded at most ``max_rate`` (50) times per simulated second: the reset, every
``stride``-th step and each episode's last step.
The entities are listed in :mod:`.rerun_entities`.

The parts: :mod:`.rerun_logger` (the logger), :mod:`.rerun_buffers` (column-wise sending),
:mod:`.rerun_blueprint` (layout), :mod:`.rerun_geometry` (aircraft shape and quaternions);
what is drawn comes from :mod:`.flight_scene`, :mod:`.reference_geometry` and :mod:`.units`,
shared with the video. With ``enabled=False`` the wrapper is a pass-through and ``rerun`` is not
imported. A recorder that is never closed still writes every step (at garbage collection or
interpreter exit).
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym

from tailsitter.envs.viewers.episode_sink import EpisodeSinkWrapper
from tailsitter.envs.viewers.rerun_geometry import mujoco_to_rerun_quaternion, pitch_quaternion_wxyz
from tailsitter.envs.viewers.rerun_logger import FlightLogger
from tailsitter.envs.viewers.policy_modes import has_modes

__all__ = ["FlightLogger", "RerunRecorder", "has_modes", "mark_interrupted", "maybe_record_rerun",
           "mujoco_to_rerun_quaternion", "pitch_quaternion_wxyz", "written_outputs"]


def _sinks(env) -> list:
    sinks = []
    while env is not None:
        sink = getattr(env, "sink", None)
        if sink is not None and hasattr(sink, "mark_interrupted"):
            sinks.append(sink)
        env = getattr(env, "env", None)
    return sinks


def mark_interrupted(env: gym.Env) -> None:
    """Tell every recorder in ``env``'s wrappers (Rerun, video) that the run was interrupted: when
    the env is closed, each finalises its file under its partial name (``flight.partial.rrd``,
    ``flight.partial.mp4``; :func:`tailsitter.envs.viewers.output_files.partial_path`)."""
    for sink in _sinks(env):
        sink.mark_interrupted()


def written_outputs(env: gym.Env) -> list[Path]:
    """The files the recorders in ``env``'s wrappers wrote, where they are once closed."""
    return [sink.written for sink in _sinks(env) if getattr(sink, "written", None) is not None]


class RerunRecorder(EpisodeSinkWrapper):
    """Gymnasium wrapper logging every reset and step of a tailsitter env to Rerun.

    ``RerunRecorder(env, "out/flight.rrd")`` writes a file; ``spawn=True`` / ``connect=True|URL``
    stream to a viewer. Other keyword arguments go to :class:`FlightLogger` (e.g. ``policy`` or
    ``mode_fn`` to log a hybrid controller's mode). ``enabled=False`` makes it a pass-through
    (no Rerun import, no sink). The recording is complete after ``close()``.
    """

    def __init__(self, env: gym.Env, path: str | Path | None = None, *, enabled: bool = True, **logger_kwargs):
        super().__init__(env, FlightLogger(env, path, **logger_kwargs) if enabled else None)

    @property
    def logger(self) -> FlightLogger | None:
        """The Rerun logger (None when disabled)."""
        return self.sink


def maybe_record_rerun(env: gym.Env, path: str | Path | None = None, **kwargs) -> gym.Env:
    """``env`` wrapped in a :class:`RerunRecorder` when a sink is given, else ``env`` itself."""
    if path is None and not kwargs.get("spawn") and not kwargs.get("connect"):
        return env
    return RerunRecorder(env, path, **kwargs)
