"""The live window of ``render_mode="human"``: MuJoCo's own viewer following the aircraft.

:class:`LiveViewer` opens MuJoCo's passive viewer (``mujoco.viewer.launch_passive``, as
Gymnasium's MuJoCo envs do) on the env's model and data, and shows every reset and control step:
a tracking camera on the aircraft from the video's chase direction (:class:`.render.ChaseCamera`),
the same arrows, trail and reference as the video (:class:`.flight_overlay.FlightOverlay`, drawn
into the viewer's user scene), the video's status line at the top left and the colour legend at
the bottom left. The window's own controls work as usual (drag to orbit, scroll to zoom,
double-click to select; the camera keeps tracking). With ``real_time=True`` (default) each frame
is held until the wall clock has caught up with the simulation, so that the flight plays at real
time, as ``metadata["render_fps"]`` (the control rate) says; a slower simulation plays slower. The
window is updated at every reset and control step, at most ``max_fps`` (60) times per second of
wall time: a 250 Hz controller's steps in between are flown, not drawn.

It needs a display (an X server; ``DISPLAY`` set, e.g. Xvfb on a headless machine) and
``MUJOCO_GL`` unset or ``glfw``: ``import tailsitter`` selects EGL only when there is no display.
Closing the window ends the showing, not the env: stepping goes on without a window.
"""

from __future__ import annotations

import math
import os
import threading
import time
from collections.abc import Callable

from tailsitter.envs.viewers.flight_overlay import FlightOverlay
from tailsitter.envs.viewers.flight_scene import COLOR_NAMES, LEGEND, line_radius
from tailsitter.envs.viewers.render import ChaseCamera, add_overlay_geoms, aircraft_radius


def display_problem() -> str | None:
    """Why a window cannot be opened here (no ``DISPLAY``, ``MUJOCO_GL`` set to an off-screen
    backend, GLFW failing to start), or None when it can."""
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        return "no display: DISPLAY is not set (on a headless machine, run an X server such as Xvfb)"
    gl = os.environ.get("MUJOCO_GL", "glfw").lower()
    if gl not in ("glfw", ""):
        return f"MUJOCO_GL={gl!r} selects off-screen rendering; the window needs MUJOCO_GL unset or 'glfw'"
    try:
        import glfw
    except ImportError as e:  # pragma: no cover - mujoco depends on glfw
        return f"the glfw package is missing ({e})"
    if not glfw.init():
        return f"GLFW could not start on display {os.environ.get('DISPLAY')!r}"
    return None


TEXT_PERIOD = 0.1
"""Wall-clock seconds between updates of the status line and legend."""


class _TextPoster:
    """Hands the window's texts to ``handle.set_texts`` from a thread of its own: the call waits
    for the window's next frame (~16 ms on a GPU, up to ~0.5 s in software GL under load), which
    must not hold up the flight. Only the latest texts are posted."""

    def __init__(self, handle):
        self._handle = handle
        self._pending = None
        self._wake = threading.Condition()
        self._stopped = False
        self._thread = threading.Thread(target=self._run, name="tailsitter-live-texts", daemon=True)
        self._thread.start()

    def post(self, texts) -> None:
        with self._wake:
            self._pending = texts
            self._wake.notify()

    def _run(self) -> None:
        while True:
            with self._wake:
                while self._pending is None and not self._stopped:
                    self._wake.wait()
                if self._stopped:
                    return
                texts, self._pending = self._pending, None
            if self._handle.is_running():
                self._handle.set_texts(texts)

    def stop(self) -> None:
        with self._wake:
            self._stopped = True
            self._wake.notify()
        self._thread.join(timeout=5.0)


class LiveViewer:
    """MuJoCo's passive viewer window on one tailsitter env (see the module docstring).

    Args:
        env: a tailsitter env (wrapped or not).
        chase: the camera's direction and distance (default :class:`.render.ChaseCamera`, the video's).
        real_time: hold each frame until the wall clock has caught up with the simulation.
        mode_fn: the controller's mode for the status line, or None.
        legend: show the colour legend.
        max_fps: the window is updated at every reset and control step, at most this often per
            second of wall time (a display shows no more; the frames between are skipped).
    """

    def __init__(self, env, *, chase: ChaseCamera | None = None, real_time: bool = True,
                 mode_fn: Callable[[], str | None] | None = None, legend: bool = True, max_fps: float = 60.0):
        import mujoco
        import mujoco.viewer

        problem = display_problem()
        if problem is not None:
            raise RuntimeError(f"render_mode='human' cannot open MuJoCo's viewer window: {problem}. "
                               "Use render_mode='rgb_array' (off-screen frames) or a recording instead.")
        self.base = env.unwrapped
        self.sim = self.base.sim
        self.scene = FlightOverlay(env, legend=False, mode_fn=mode_fn)
        self.real_time = bool(real_time)
        self.legend = bool(legend)
        model = self.sim.model
        self._line_width = line_radius(aircraft_radius(model))
        self.handle = mujoco.viewer.launch_passive(model, self.sim.data, show_left_ui=False, show_right_ui=False)
        chase = chase or ChaseCamera()
        cam = self.handle.cam
        cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        cam.trackbodyid = model.body("aircraft").id
        cam.distance = chase.distance_for(model)
        cam.azimuth = chase.azimuth_deg
        cam.elevation = chase.elevation_deg
        self.max_fps = float(max_fps)
        if not (math.isfinite(self.max_fps) and self.max_fps > 0):
            raise ValueError(f"max_fps must be a positive number, got {max_fps!r}")
        self._drawn_at = -math.inf
        self._texts = _TextPoster(self.handle)
        self.frames = 0
        self._clock: tuple[float, float] | None = None  # (wall, sim) time at the episode's start
        self._texts_at = -math.inf  # wall time [s] of the last text update
        self._steps = 0

    @property
    def is_running(self) -> bool:
        """The window is open (False once the user closed it, or after :meth:`close`)."""
        return self.handle is not None and self.handle.is_running()

    def on_reset(self) -> None:
        """A new episode: its first frame; the real-time clock restarts."""
        self.scene.on_reset()
        self._steps = 0
        self._clock = (time.perf_counter(), self.sim.time)
        self.show()

    def on_step(self) -> None:
        """One control step: its frame."""
        self.scene.on_step()
        self._steps += 1
        self.show(force=False)

    def legend_text(self) -> tuple[str, str]:
        """The legend's two columns: what each colour is, and the colour's name; the arrow scales."""
        entries, footer = self.scene.legend_entries()
        names = {LEGEND[kind]: COLOR_NAMES[kind] for kind in LEGEND}
        left = "\n".join([label for label, _ in entries] + [" ".join(footer)])
        right = "\n".join([names.get(label, "") for label, _ in entries] + [""])
        return left, right

    def show(self, force: bool = True) -> None:
        """Draw the current instant in the window (nothing once the window is closed); with
        ``force=False`` only if the last drawn instant is at least ``1 / max_fps`` of wall time old.
        Then, with ``real_time``, wait until the wall clock has caught up with the simulation."""
        import mujoco

        if not self.is_running:
            return
        if force or time.perf_counter() - self._drawn_at >= 1.0 / self.max_fps:
            self._draw(mujoco)
        if self.real_time and self._clock is not None:
            wall0, sim0 = self._clock
            ahead = (self.sim.time - sim0) - (time.perf_counter() - wall0)
            if ahead > 0:
                time.sleep(min(ahead, 1.0))

    def _draw(self, mujoco) -> None:
        overlay = self.scene.overlay()
        with self.handle.lock():
            scene = self.handle.user_scn
            scene.ngeom = 0
            add_overlay_geoms(scene, overlay, self._line_width)
        if self._steps == 0 or time.perf_counter() - self._texts_at >= TEXT_PERIOD:
            font = mujoco.mjtFontScale.mjFONTSCALE_150
            texts = [(font, mujoco.mjtGridPos.mjGRID_TOPLEFT, overlay.text, "")]
            if self.legend:
                texts.append((mujoco.mjtFontScale.mjFONTSCALE_100, mujoco.mjtGridPos.mjGRID_BOTTOMLEFT,
                              *self.legend_text()))
            self._texts.post(texts)
            self._texts_at = time.perf_counter()
        self.handle.sync()
        self.frames += 1
        self._drawn_at = time.perf_counter()

    def close(self) -> None:
        """Close the window."""
        if self.handle is not None:
            self._texts.stop()
            self.handle.close()
            # the window's thread tears down its GL context; wait for it (its simulate object, held
            # weakly by the handle, is gone then), so that no exit finds it half-way (a crash)
            deadline = time.perf_counter() + 10.0
            while self.handle._sim() is not None and time.perf_counter() < deadline:
                time.sleep(0.01)
            self.handle = None

