"""FlightLogger: one tailsitter env's resets and steps written to one Rerun recording.

What it draws comes from the shared viewer modules, so it knows no task: the arrows of
:func:`.flight_scene.flight_vectors`, the reference of :meth:`~tailsitter.envs.env.TailSitterEnv.reference_geometry`, the unit
labels of :mod:`.units`; the entity paths are those of :mod:`.rerun_entities` and the layout is
:func:`.rerun_blueprint.make_blueprint`, sent at the first reset (it frames the aircraft where
it starts). Buffered frames (:mod:`.rerun_buffers`) are sent every ``flush_every`` recorded
frames, at every episode end, at ``close()``, and, for a logger that is never closed, when it is garbage
collected or the interpreter exits (an ``atexit`` hook holding only a weak reference).
"""

from __future__ import annotations

import atexit
import functools
import math
import uuid
import weakref
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from tailsitter.envs.viewers.flight_scene import ArrowScales, arrow_kinds, flight_vectors, line_radius, rgb8
from tailsitter.envs.viewers.render import ChaseCamera, aircraft_radius
from tailsitter.envs.viewers.rerun_blueprint import WHOLE_FLIGHT_FRAMING, Framing, make_blueprint, whole_flight_framing
from tailsitter.envs.viewers.rerun_buffers import TRAIL_WIDTH, FrameColumns
from tailsitter.envs.viewers.rerun_entities import (
    AIRCRAFT,
    ARROW_ENTITIES,
    EVENTS,
    GEOMETRY,
    MODE,
    MODE_EVENTS,
    OVERVIEW,
    PLOT_GROUPS,
    PLOTS,
    REFERENCE,
    TRAIL,
    WORLD,
)
from tailsitter.envs.viewers.rerun_geometry import (
    aircraft_geometry,
    mujoco_to_rerun_quaternion,
    pitch_quaternion_wxyz,
    snapshot_archetypes,
)
from tailsitter.envs.units import unit_labels
from tailsitter.envs.viewers.policy_modes import default_modes, mode_reader

DEFAULT_GRPC_PORT = 9876
OVERVIEW_PATH_POINTS = 2.0
"""Width of the whole-flight view's path, in UI points (the same on screen at any zoom)."""
OVERVIEW_MAX_POINTS = 2000
"""Most points of one episode's path in the whole-flight view (longer paths are thinned)."""
OVERVIEW_AIRCRAFT_FRACTION = 1.0 / 12.0
"""The whole-flight view's aircraft are enlarged to at least this fraction of the flight's extent."""
POINT_WIDTH = 6.0
"""Reference point radius over :func:`.flight_scene.line_radius` (arrows and reference lines: 1)."""
_STATE_PLOTS = {"theta": ("angles_deg", "pitch_ref_deg"), "vx": ("speed", "vx_ref"), "vz": ("speed", "vz_ref"),
                "z": ("altitude", "z_ref")}
"""Plot group and series name of each reference value (:meth:`~tailsitter.envs.env.TailSitterEnv.reference_values`)."""


def episode_timeline(episode: int) -> str:
    """The name of episode ``episode``'s timeline: its simulation time since its reset [s]."""
    return f"episode {episode:03d}"


def _close_at_exit(ref: weakref.ref) -> None:
    logger = ref()
    if logger is not None:
        logger.close()


LIVE_FLUSH_EVERY = 100
"""Frames buffered between sends when a viewer watches the recording live (2 s at 50 Hz)."""
FILE_FLUSH_EVERY = 500
"""Frames buffered between writes of a file-only recording (10 s of flight at 50 Hz; episodes
flush at their end anyway): a killed process loses at most that. The demo recording (20 s, 1001
frames): 168 chunks and 1.10 MB, against 356 chunks and 1.47 MB with 100 (one flush per episode:
116 chunks, 1.06 MB); in Rerun's web viewer (headless Chromium, software GL, machine load 2-5)
it was whole 39 s after opening against 59 s, a recording of one point 14 s."""


class FlightLogger:
    """Logs frames of one tailsitter env to one Rerun recording.

    Args:
        env: a tailsitter env (wrapped or not); its ``unwrapped`` gives the simulator and task.
        path: ``.rrd`` file to write (parent folders are created), or None.
        spawn: start a Rerun viewer (needs a display) and stream to it.
        connect: stream to a running viewer: ``True`` for ``rerun+http://127.0.0.1:9876/proxy``
            or a gRPC URL.
        mode_fn: returns the controller's current mode (str) or None; ``policy`` (any object with
            a ``mode`` attribute, e.g. :class:`~tailsitter.controllers.casau.CasauController`)
            is the shortcut for ``mode_fn=lambda: policy.mode``. Logged by name.
        modes: the mode names, in the order the mode timeline lists them (default: the policy's
            module ``MODES``; otherwise the order of appearance).
        max_rate: frames per second of simulated time at most [1/s]: the reset, every
            ``stride``-th control step (the smallest stride that keeps the rate at or below
            ``max_rate``) and the episode's last step are recorded, so that a 250 Hz controller's
            recording stays small and opens quickly; mode switches and events are recorded at
            every step. None: every step.
        snapshots: the aircraft is drawn in the whole-flight view at this many instants of an
            episode of the task's full duration (and at its start).
        flush_every: recorded frames buffered before they are sent (and always at an episode's end).
            Each flush is one Rerun chunk per entity, and the web viewer's load time grows with the
            number of chunks, so None (default) is :data:`LIVE_FLUSH_EVERY` when streaming to a
            viewer (``spawn``, ``connect``: the viewer sees the flight as it goes) and
            :data:`FILE_FLUSH_EVERY` for a file alone (an episode of up to that many frames is one
            chunk per entity).
        trail_every: the growing end of the trail is updated every this many steps (its points are
            every step); at each flush the points since the previous flush become one line strip.
        force_scale: arrow length per unit force [m/N]; velocity_scale: per unit speed [s]
            (defaults: :meth:`.ArrowScales.for_airframe`, the video's too).
        chase: the chase view's eye direction, and distance if it has one (default
            :class:`.ChaseCamera`, the video's camera; see :class:`.rerun_blueprint.Framing`).
        recording_name: shown in the viewer.
    """

    def __init__(
        self,
        env,
        path: str | Path | None = None,
        *,
        spawn: bool = False,
        connect: bool | str | None = None,
        policy: Any = None,
        mode_fn: Callable[[], str | None] | None = None,
        modes: Sequence[str] | None = None,
        max_rate: float | None = 50.0,
        snapshots: int = 10,
        flush_every: int | None = None,
        trail_every: int = 2,
        force_scale: float | None = None,
        velocity_scale: float | None = None,
        chase: ChaseCamera | None = None,
        application_id: str = "tailsitter",
        recording_name: str | None = None,
    ):
        import rerun as rr

        self._closed = True  # until the sinks exist
        if path is None and not spawn and not connect:
            raise ValueError("FlightLogger needs a sink: path (.rrd), spawn=True or connect=True/URL")
        if flush_every is None:
            flush_every = LIVE_FLUSH_EVERY if (spawn or connect) else FILE_FLUSH_EVERY
        if int(flush_every) < 1 or int(trail_every) < 1:
            raise ValueError(f"flush_every and trail_every must be >= 1, got {flush_every}, {trail_every}")
        if max_rate is not None and not (isinstance(max_rate, (int, float)) and math.isfinite(max_rate) and max_rate > 0):
            raise ValueError(f"max_rate must be a positive number of frames per second or None, got {max_rate!r}")
        if isinstance(snapshots, bool) or not isinstance(snapshots, int) or snapshots < 0:
            raise ValueError(f"snapshots must be an integer >= 0, got {snapshots!r}")
        self.mode_fn = mode_reader(policy, mode_fn)
        if self.mode_fn is not None and not hasattr(rr, "StateChange"):
            raise ImportError(f"logging a controller's mode needs a rerun-sdk with rr.StateChange (0.41 has it); "
                              f"this one is {rr.__version__}")
        self.base = env.unwrapped
        self.sim = self.base.sim
        airframe = self.base.airframe
        self.weight = airframe.weight
        self.units = unit_labels(airframe)
        self.scales = ArrowScales.for_airframe(airframe, force_scale, velocity_scale)
        self.force_scale, self.velocity_scale = self.scales.force, self.scales.velocity
        self.aircraft_radius = aircraft_radius(self.sim.model)
        self.framing = Framing.for_aircraft(self.aircraft_radius, chase or ChaseCamera())
        self.line_radius = line_radius(self.aircraft_radius)
        self.surface_names = tuple(s.name for s in airframe.surfaces)
        self.arrow_kinds = arrow_kinds(airframe, self.base.reference_values())
        tracking = self.base.task.tracking
        self.tracking_title = f"{tracking.label} [{self.units.of(tracking.quantity)}]"
        dt = self.sim.control_dt
        self.stride = 1 if max_rate is None else max(1, math.ceil(1.0 / (max_rate * dt) - 1e-9))
        duration = self.base.config.max_steps * dt
        self.snapshot_period = duration / snapshots if snapshots else math.inf  # [s] between whole-flight aircraft
        self.episode_duration = duration
        self.modes: list[str] = list(modes) if modes else list(default_modes(policy) or ())
        self.flush_every = int(flush_every)
        self.trail_every = int(trail_every)
        self.path = Path(path) if path is not None else None
        self.written: Path | None = None  # where the file is once closed (the partial name after an interrupt)
        self._interrupted = False

        self.rec = rr.RecordingStream(application_id, recording_id=uuid.uuid4())
        rr.set_log_time_enabled(False, recording=self.rec)  # only the simulation's timelines
        sinks = []
        self._output = None
        if self.path is not None:
            from tailsitter.envs.viewers.output_files import OutputFile

            self._output = OutputFile(self.path)  # written as <stem>.incomplete-<pid>.rrd, renamed when closed
            sinks.append(rr.FileSink(str(self._output.temporary)))
        local = f"rerun+http://127.0.0.1:{DEFAULT_GRPC_PORT}/proxy"
        if spawn:
            self.rec.spawn(port=DEFAULT_GRPC_PORT, connect=False)
            sinks.append(rr.GrpcSink(local))
        if connect:
            url = connect if isinstance(connect, str) else local
            if not spawn or url != local:
                sinks.append(rr.GrpcSink(url))
        self.rec.set_sinks(*sinks)
        self._closed = False
        # flush what is buffered if the program ends without close(); registered after
        # `import rerun`, so it runs before Rerun's own exit hook (atexit is last-in first-out)
        self._exit_hook = functools.partial(_close_at_exit, weakref.ref(self))
        atexit.register(self._exit_hook)
        name = recording_name or f"{self.base.task.name} ({airframe.name})"
        self.rec.send_recording_name(name + (", normalised units" if self.units.normalised else ""))

        self.episode = -1
        self.frame = -1
        self.episode_steps = 0
        self.episode_return = 0.0
        self._last_time = 0.0
        self._previous: tuple[float, int] = (0.0, 0)  # (episode time, frame) of the step before
        self._episode_start: tuple[float, int] | None = None  # (episode time, frame) of the episode's reset
        self._last_mode: str | None = None
        self._overview: list[tuple[float, float]] = []  # the episode's path, every step
        self._snapshots: list[tuple[float, float, float]] = []  # (x, z, θ) of its whole-flight aircraft
        self._next_snapshot = 0.0
        self._reward_terms: tuple[str, ...] | None = None
        self._buffer = FrameColumns(TRAIL_WIDTH * self.line_radius)
        self._log_static()

    @property
    def timeline(self) -> str:
        """The current episode's timeline (see :func:`episode_timeline`)."""
        return episode_timeline(max(self.episode, 0))

    # --- static -------------------------------------------------------------------------

    def _log_static(self) -> None:
        import rerun as rr

        rec = self.rec
        rec.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for name, arch in aircraft_geometry(self.sim.model):
            rec.log(f"{GEOMETRY}/{name}", arch, static=True)
        rec.log(AIRCRAFT, rr.TransformAxes3D(0.25 * self.aircraft_radius), static=True)  # body axes
        for entity, arch in self.framing.archetypes():
            rec.log(entity, arch, static=True)
        for kind in self.arrow_kinds:
            style = rr.Arrows3D.from_fields(colors=[rgb8(kind)], radii=[self.line_radius])
            rec.log(ARROW_ENTITIES[kind], style, static=True)
        for group, names in self.series_names().items():
            rec.log(f"{PLOTS}/{group}", rr.SeriesLines(names=list(names)), static=True)
        if self.modes:
            rec.log(MODE, rr.StateConfiguration(values=self.modes), static=True)

    def series_names(self) -> dict[str, tuple[str, ...]]:
        """Names of the series of each plot group (``reward``'s come with the first step)."""
        names = {
            "angles_deg": ["alpha_deg", "pitch_deg"],
            "speed": ["airspeed", "vx", "vz"],
            "altitude": ["z"],
            "thrust": ["thrust_cmd", "thrust", "weight"],
            "torque": ["torque_cmd", "torque"],
            "aero": [f"lift_{n}" for n in self.surface_names] + [f"drag_{n}" for n in self.surface_names],
            "wind": ["wx", "wz"],
            "tracking_error": ["tracking_error"],
        }
        for key in self.base.reference_values():
            group, series = _STATE_PLOTS[key]
            names[group].append(series)
        return {g: tuple(v) for g, v in names.items() if v}

    # --- capture ------------------------------------------------------------------------

    def _capture_frame(self, reference: dict[str, float]) -> tuple[float, ...]:
        state = self.sim.state_tuple()
        x, z, th = state[0], state[1], state[2]
        t = self.sim.time
        buf = self._buffer
        buf.add_pose(t, self.frame, (x, 0.0, z), mujoco_to_rerun_quaternion(pitch_quaternion_wxyz(th)))
        vectors = flight_vectors(self.sim, self.scales, reference)
        for kind in self.arrow_kinds:
            arrows = vectors.get(kind, [])
            buf.add_arrows(ARROW_ENTITIES[kind], [(o[0], 0.0, o[1]) for o, _ in arrows],
                           [(v[0], 0.0, v[1]) for _, v in arrows])
        self._forces = self.sim.surface_forces() if self.surface_names else []
        buf.add_trail_point((x, 0.0, z))
        return state

    def _capture_scalars(self, state, info: dict, reward: float, reference: dict[str, float]) -> None:
        _, z, th, vx, vz, _ = state
        nan = math.nan
        terms = info.get("reward_terms", {})
        if self._reward_terms is None:
            import rerun as rr

            self._reward_terms = tuple(terms)
            self.rec.log(f"{PLOTS}/reward", rr.SeriesLines(names=["reward", *self._reward_terms]), static=True)
        wind = info.get("wind", (nan, nan))
        forces = self._forces
        rows = {
            "angles_deg": [math.degrees(info.get("alpha", nan)), math.degrees(th)],
            "speed": [info.get("airspeed", nan), vx, vz],
            "altitude": [z],
            "thrust": [info.get("thrust_cmd", nan), info.get("thrust", nan), self.weight],
            "torque": [info.get("torque_cmd", nan), info.get("torque", nan)],
            "aero": [math.hypot(*f.lift) for f in forces] + [math.hypot(*f.drag) for f in forces],
            "wind": [float(wind[0]), float(wind[1])],
            "reward": [reward, *(terms.get(k, nan) for k in self._reward_terms)],
            "tracking_error": [info.get("tracking_error", nan)],
        }
        for key, value in reference.items():
            rows[_STATE_PLOTS[key][0]].append(math.degrees(value) if key == "theta" else value)
        if not forces:
            del rows["aero"]
        self._buffer.add_scalars(self.sim.time, self.frame, rows)

    def _check_mode(self) -> None:
        """Log the controller's mode if it changed: it was chosen by the ``predict`` that made the
        action of the step just flown, so it is logged at the instant before that step."""
        mode = self.mode_fn()
        if mode != self._last_mode:
            self._log_mode(mode, *self._previous)

    def _log_mode(self, mode: str | None, t: float, frame: int) -> None:
        import rerun as rr

        if mode is not None and mode not in self.modes:
            self.modes.append(mode)
        self._set_time(t, frame)
        self.rec.log(MODE, rr.StateChange(state=[mode if mode is not None else ""]))
        text = f"episode {self.episode}: mode -> {mode} at t = {t:.2f} {self.units.time}"
        self.rec.log(MODE_EVENTS, rr.TextLog(text, level="INFO"))
        self._last_mode = mode

    def _set_time(self, t: float, frame: int) -> None:
        """Log what follows at episode time ``t`` [s] on the episode's timeline and at ``frame``."""
        self.rec.reset_time()
        self.rec.set_time(self.timeline, duration=t)
        self.rec.set_time("step", sequence=frame)

    def flush(self) -> None:
        """Send the buffered frames."""
        self._buffer.send(self.rec)
        self._log_overview()

    # --- the whole-flight view --------------------------------------------------------------

    def _overview_point(self, final: bool = False) -> None:
        """Add the aircraft's position to the episode's path, and a whole-flight aircraft when
        its instant has come (or at the episode's end, ``final``)."""
        x, z, th = self.sim.state_tuple()[:3]
        self._overview.append((x, z))
        t = self.sim.time
        if t >= self._next_snapshot - 1e-9 or (final and not self._snapshots):
            self._snapshots.append((x, z, th))
            self._next_snapshot = (math.floor(t / self.snapshot_period + 1e-9) + 1) * self.snapshot_period

    def overview_scale(self) -> float:
        """How many times the whole-flight view's aircraft are enlarged: to at least
        :data:`OVERVIEW_AIRCRAFT_FRACTION` of the episode's extent so far (never shrunk)."""
        if not self._overview:
            return 1.0
        xs, zs = zip(*self._overview)
        extent = math.hypot(max(xs) - min(xs), max(zs) - min(zs))
        return max(1.0, OVERVIEW_AIRCRAFT_FRACTION * extent / (2.0 * self.aircraft_radius))

    def _log_overview(self) -> None:
        """The episode's whole path and its aircraft at intervals, as they are now (one row each)."""
        import rerun as rr

        if not self._overview or self._episode_start is None:
            return
        # at the episode's first instant: its whole flight (so far, while a viewer watches live;
        # a later row at the same instant replaces an earlier one) is there all through the episode
        self._set_time(*self._episode_start)
        root = f"{OVERVIEW}/episode{self.episode:03d}"
        stride = max(1, math.ceil(len(self._overview) / OVERVIEW_MAX_POINTS))
        points = self._overview[::stride] + ([self._overview[-1]] if (len(self._overview) - 1) % stride else [])
        self.rec.log(f"{root}/path", rr.LineStrips3D([[[px, 0.0, pz] for px, pz in points]], colors=[rgb8("trail")],
                                                    radii=[-OVERVIEW_PATH_POINTS]))
        scale = self.overview_scale()
        for kind, arch in snapshot_archetypes(self.sim.model, self._snapshots, scale).items():
            self.rec.log(f"{root}/aircraft/{kind}", arch)
        self.rec.log(WHOLE_FLIGHT_FRAMING, whole_flight_framing(self._overview, scale * self.aircraft_radius))

    # --- episode events -----------------------------------------------------------------

    def on_reset(self, seed: int | None = None) -> None:
        """Log the initial frame of a new episode (call after ``env.reset``)."""
        import rerun as rr

        if self.episode >= 0:
            self.flush()
        self.episode += 1
        self.frame += 1
        self.episode_steps = 0
        self.episode_return = 0.0
        self._last_mode = None  # the policy's mode is read from the first step on (it is reset then)
        self._overview, self._snapshots, self._next_snapshot = [], [], 0.0
        t = self.sim.time
        self._last_time = t
        self._previous = (t, self.frame)
        self._episode_start = (t, self.frame)
        self._set_time(t, self.frame)
        x, z, th = self.sim.state_tuple()[:3]
        if self.episode == 0:
            self._send_blueprint((x, 0.0, z))
        else:
            # on the step timeline (every episode one after the other): a hole in every plotted
            # line between the episodes, and the old trail gone; each episode's own timeline
            # holds that episode only
            self.rec.reset_time()
            self.rec.set_time("step", sequence=self.frame)
            for group in self._plot_entities():
                self.rec.log(group, rr.Clear(recursive=False))
            buf = self._buffer
            for entity in [f"{buf.trail_root}/chunk{k:04d}" for k in range(buf.trail_chunks)] + [f"{buf.trail_root}/head"]:
                self.rec.log(entity, rr.Clear(recursive=False))
            self._set_time(t, self.frame)
        self._buffer.start_trail(f"{TRAIL}/episode{self.episode:03d}", self.timeline)
        trail_style = rr.LineStrips3D.from_fields(colors=[rgb8("trail")], radii=[self._buffer.trail_radius])
        self.rec.log(f"{self._buffer.trail_root}/head", trail_style, static=True)
        self._capture_frame(self.base.reference_values())
        self._buffer.add_trail_row(t, self.frame)
        self._overview_point()
        u = self.units
        self.rec.log(EVENTS, rr.TextLog(
            f"episode {self.episode} starts (seed {seed}) at x = {x:.2f} {u.length}, z = {z:.2f} {u.length}, "
            f"pitch = {math.degrees(th):.1f} deg; {u.describe()}", level="INFO"))
        self._log_reference()

    def _plot_entities(self) -> list[str]:
        """The ``plots/*`` entities this recording writes."""
        groups = set(self.series_names()) | {"reward"}
        if not self.surface_names:
            groups.discard("aero")
        return [f"{PLOTS}/{g}" for g in PLOT_GROUPS if g in groups]

    def _send_blueprint(self, look_at: tuple[float, float, float]) -> None:
        groups = [g for g in PLOT_GROUPS if g in self.series_names() or g == "reward"]
        blueprint = make_blueprint(look_at=look_at, framing=self.framing, aircraft_radius=self.aircraft_radius,
                                   units=self.units, with_mode=self.mode_fn is not None, plot_groups=groups,
                                   timeline=episode_timeline(0), tracking_title=self.tracking_title,
                                   episode_duration=self.episode_duration)
        self.rec.send_blueprint(blueprint, make_active=True, make_default=True)

    def _log_reference(self) -> None:
        import rerun as rr

        color = [rgb8("reference")]
        geometry = self.base.reference_geometry()
        for name, (px, pz) in geometry.points:
            self.rec.log(f"{REFERENCE}/{name}", rr.Points3D([[px, 0.0, pz]], radii=[POINT_WIDTH * self.line_radius],
                                                                  colors=color))
        for name, line in geometry.polylines:
            strip = [[float(px), 0.0, float(pz)] for px, pz in line]
            self.rec.log(f"{REFERENCE}/{name}", rr.LineStrips3D([strip], colors=color, radii=[self.line_radius]))

    def on_step(self, reward: float, terminated: bool, truncated: bool, info: dict) -> None:
        """Log the frame after one ``env.step`` (every ``stride``-th step and the episode's last;
        the mode, the return and the whole-flight path at every step)."""
        import rerun as rr

        self.frame += 1
        self.episode_steps += 1
        self.episode_return += float(reward)
        ended = terminated or truncated
        t = self._last_time = self.sim.time
        if self.mode_fn is not None:
            self._check_mode()
        self._overview_point(final=ended)
        if ended or self.episode_steps % self.stride == 0:
            reference = self.base.reference_values()
            state = self._capture_frame(reference)
            self._capture_scalars(state, info, float(reward), reference)
            if ended or (self.episode_steps // self.stride) % self.trail_every == 0:
                self._buffer.add_trail_row(t, self.frame)
        self._previous = (t, self.frame)
        if ended:
            self._set_time(t, self.frame)
            reasons = [k for k in ("crashed", "out_of_envelope", "diverged") if info.get(k)]
            if info.get("finished") and not reasons:
                outcome = "the task ended it (finished)"
            else:
                outcome = "terminated: " + ", ".join(reasons or ["terminated"]) if terminated else "truncated (time limit)"
            duration = f"{t:.2f} {self.units.time}"
            self.rec.log(EVENTS, rr.TextLog(
                f"episode {self.episode} ends after {self.episode_steps} steps ({duration}): "
                f"{outcome}; success = {bool(info.get('is_success', False))}, return = {self.episode_return:.2f}",
                level="WARN" if terminated and not info.get("finished") else "INFO"))
            if self.mode_fn is not None:
                self.rec.log(MODE, rr.StateChange(state=[""]))  # the mode lane ends with the episode
                self._last_mode = None
            self.flush()
        elif len(self._buffer) >= self.flush_every:
            self.flush()

    def mark_interrupted(self) -> None:
        """The run was interrupted: :meth:`close` finalises the file under its partial name
        (``flight.partial.rrd``), with an event saying so."""
        self._interrupted = True

    def close(self) -> None:
        """Send what is buffered and close the sinks: the .rrd is complete (its footer written) and
        renamed to its final name, or to its partial name after :meth:`mark_interrupted`."""
        if self._closed:
            return
        self._closed = True
        atexit.unregister(self._exit_hook)
        self.flush()
        if self._interrupted:
            import rerun as rr

            self.rec.log(EVENTS, rr.TextLog(f"recording interrupted in episode {self.episode} after "
                                            f"{self.episode_steps} steps", level="WARN"))
        try:
            self.rec.flush()
        except RuntimeError as e:  # e.g. no viewer at the gRPC URL; a file sink is still completed
            import warnings

            warnings.warn(f"Rerun could not deliver the recording to every sink: {e}", RuntimeWarning, stacklevel=2)
        self.rec.disconnect()
        if self._output is not None:
            self.written = self._output.keep_partial() if self._interrupted else self._output.commit()

    def __del__(self) -> None:
        # a logger dropped without close(): its buffered frames are still written
        if not getattr(self, "_closed", True):
            self.close()
