"""Off-screen MP4 video of tail-sitter flights (MuJoCo ``Renderer`` + imageio-ffmpeg).

:class:`VideoRecorder` wraps any tailsitter env and writes one MP4 of every episode it sees
(episodes follow each other in the file). Frames are taken at the reset and every ``frame_skip``
control steps, and the file's frame rate is ``1 / (frame_skip · control_dt)``, so playback is
exactly real time; ``frame_skip`` defaults to the smallest that keeps the rate at or below
``max_fps``. The chase camera (:mod:`.render`) keeps the aircraft centred over any distance.
Each frame shows the trail, the arrows of :func:`.flight_scene.flight_vectors` (the same as the
Rerun recording's), the task's reference (:meth:`~tailsitter.envs.env.TailSitterEnv.reference_geometry`), a status line (episode
number, counted from 0 as in the Rerun recording's events; time in the episode, speed, pitch, α, thrust/weight, mode) and a legend of the colours with the arrow scales, in the
airframe's units (:mod:`.units`: normalised for ``pvtol``).

The env's own ``render()`` (``render_mode="rgb_array"``) gives plain frames from the same
camera, which is what Gymnasium's ``RecordVideo`` records (it needs ``moviepy``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym

from tailsitter.envs.viewers.episode_sink import EpisodeSinkWrapper
from tailsitter.envs.viewers.flight_overlay import FlightOverlay
from tailsitter.envs.viewers.render import ChaseCamera, OffscreenRenderer, Overlay
from tailsitter.envs.viewers.policy_modes import mode_reader


def real_time_frame_skip(control_dt: float, max_fps: float) -> int:
    """Smallest k >= 1 with 1 / (k · control_dt) <= max_fps."""
    if not (math.isfinite(control_dt) and control_dt > 0 and math.isfinite(max_fps) and max_fps > 0):
        raise ValueError(f"control_dt [s] and max_fps must be positive, got {control_dt}, {max_fps}")
    return max(1, math.ceil(1.0 / (control_dt * max_fps) - 1e-9))


class FlightVideo:
    """Renders frames of one env and writes them to an MP4 file.

    Args:
        env: a tailsitter env (wrapped or not).
        path: output ``.mp4`` (parent folders are created).
        width, height: frame size [px], even numbers (H.264 with yuv420p).
        max_fps: upper bound of the frame rate; ``frame_skip`` overrides it.
        camera: ``"chase"`` or a model camera name; chase: :class:`ChaseCamera` settings.
        decorations: draw trail, arrows, reference and text; legend: the colour legend with
            the arrow scales (with decorations only).
        mode_fn / policy: the controller's mode for the text line (like the Rerun logger).
        force_scale [m/N], velocity_scale [s]: arrow lengths (default :meth:`.ArrowScales.for_airframe`,
            as the Rerun logger's).
        trail_points: at most this many segments of the trail are drawn.
        quality: imageio-ffmpeg's 0-10 quality; shadows, antialias: see :class:`.render.OffscreenRenderer`.
    """

    def __init__(self, env, path: str | Path, *, width: int = 640, height: int = 360, max_fps: float = 25.0,
                 frame_skip: int | None = None, camera: str = "chase", chase: ChaseCamera | None = None,
                 decorations: bool = True, legend: bool = True, policy: Any = None,
                 mode_fn: Callable[[], str | None] | None = None,
                 force_scale: float | None = None, velocity_scale: float | None = None,
                 trail_points: int = 300, quality: float = 7.0, shadows: bool = False, antialias: bool = True):
        import imageio.v2 as imageio

        if width <= 0 or height <= 0 or width % 2 or height % 2:
            raise ValueError(f"video size must be positive even numbers of pixels, got {width}x{height}")
        self.mode_fn = mode_reader(policy, mode_fn)
        self.base = env.unwrapped
        self.sim = self.base.sim
        dt = self.sim.control_dt
        self.frame_skip = int(frame_skip) if frame_skip is not None else real_time_frame_skip(dt, max_fps)
        if self.frame_skip < 1:
            raise ValueError(f"frame_skip must be >= 1, got {frame_skip}")
        self.fps = 1.0 / (self.frame_skip * dt)
        self.decorations = bool(decorations)
        self.legend = bool(legend)
        self.scene = FlightOverlay(env, force_scale=force_scale, velocity_scale=velocity_scale,
                                   trail_points=trail_points, legend=legend, mode_fn=self.mode_fn)
        self.scales, self.units = self.scene.scales, self.scene.units
        from tailsitter.envs.viewers.output_files import OutputFile

        self.path = Path(path)
        self._output = OutputFile(self.path)  # written as <stem>.incomplete-<pid>.mp4, renamed when closed
        self.written: Path | None = None  # where the file is once closed (the partial name after an interrupt)
        self._interrupted = False
        self.renderer = OffscreenRenderer(self.sim.model, width, height, camera=camera, chase=chase, shadows=shadows,
                                         antialias=antialias)
        self._writer = imageio.get_writer(str(self._output.temporary), fps=self.fps, codec="libx264",
                                          pixelformat="yuv420p", quality=quality, macro_block_size=2,
                                          ffmpeg_log_level="error")
        self.frames = 0
        self._steps = 0
        self._closed = False

    # --- frames -----------------------------------------------------------------------------

    @property
    def episode(self) -> int:
        """The episode being recorded (0 from the first reset on), shown on every frame."""
        return self.scene.episode

    def on_reset(self, seed: int | None = None) -> None:
        """A new episode (``seed`` unused): its first frame."""
        self._steps = 0
        self.scene.on_reset()
        self._capture()

    def on_step(self, reward: float = 0.0, terminated: bool = False, truncated: bool = False,
                info: dict | None = None) -> None:
        """One control step flown: the trail grows; a frame every ``frame_skip`` steps."""
        self._steps += 1
        self.scene.on_step()
        if self._steps % self.frame_skip == 0:
            self._capture()

    def legend_entries(self) -> tuple[list[tuple[str, tuple]], tuple[str, ...]]:
        """The legend's rows and footer (:meth:`.flight_overlay.FlightOverlay.legend_entries`)."""
        return self.scene.legend_entries()

    def overlay(self) -> Overlay:
        """The decorations of the frame at the current instant (what each written frame draws)."""
        return self.scene.overlay()

    def _capture(self) -> None:
        overlay = self.overlay() if self.decorations else None
        self._writer.append_data(self.renderer.render(self.sim.data, overlay))
        self.frames += 1

    def mark_interrupted(self) -> None:
        """The run was interrupted: :meth:`close` finalises the video with the frames recorded and
        names it partial (``flight.partial.mp4``), so it does not pass for the whole flight."""
        self._interrupted = True

    def close(self) -> None:
        """Finalise the MP4 (ffmpeg writes its index) and rename it to its final name, or to its
        partial name after :meth:`mark_interrupted`."""
        if self._closed:
            return
        self._closed = True
        self._writer.close()
        self.renderer.close()
        self.written = self._output.keep_partial() if self._interrupted else self._output.commit()


class VideoRecorder(EpisodeSinkWrapper):
    """Gymnasium wrapper writing an MP4 of every episode (see :class:`FlightVideo` for options).

    ``enabled=False`` makes it a pass-through (no renderer, no file). The file is complete after
    ``close()``.
    """

    def __init__(self, env: gym.Env, path: str | Path | None = None, *, enabled: bool = True, **video_kwargs):
        if enabled and path is None:
            raise ValueError("VideoRecorder needs a path (.mp4) when enabled")
        super().__init__(env, FlightVideo(env, path, **video_kwargs) if enabled else None)

    @property
    def video(self) -> FlightVideo | None:
        """The video writer (None when disabled)."""
        return self.sink
