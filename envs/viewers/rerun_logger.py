"""FlightLogger: one tailsitter env's resets and steps written to one Rerun recording.

What it draws comes from the shared viewer modules, so it knows no task: the arrows of
:func:`.flight_scene.flight_vectors`, the reference of :meth:`~tailsitter.envs.env.TailSitterEnv.reference_geometry`, the unit
labels of :mod:`.units`; the entity paths are those of :mod:`.rerun_entities` and the layout is
:func:`.rerun_blueprint.make_blueprint`, sent at the first reset (it frames the aircraft where
it starts). Buffered frames (:mod:`.rerun_buffers`) are sent every ``flush_every`` steps, at
every episode end, at ``close()``, and, for a logger that is never closed, when it is garbage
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
from tailsitter.envs.viewers.rerun_blueprint import Framing, make_blueprint
from tailsitter.envs.viewers.rerun_buffers import TRAIL_WIDTH, FrameColumns
from tailsitter.envs.viewers.rerun_entities import (
    AIRCRAFT,
    ARROW_ENTITIES,
    EVENTS,
    GEOMETRY,
    MODE,
    MODE_EVENTS,
    PLOT_GROUPS,
    PLOTS,
    REFERENCE,
    TRAIL,
    WORLD,
)
from tailsitter.envs.viewers.rerun_geometry import aircraft_geometry, mujoco_to_rerun_quaternion, pitch_quaternion_wxyz
from tailsitter.envs.units import unit_labels
from tailsitter.envs.viewers.policy_modes import default_modes, mode_reader

DEFAULT_GRPC_PORT = 9876
POINT_WIDTH = 6.0
"""Reference point radius over :func:`.flight_scene.line_radius` (arrows and reference lines: 1)."""
_STATE_PLOTS = {"theta": ("angles_deg", "pitch_ref_deg"), "vx": ("speed", "vx_ref"), "vz": ("speed", "vz_ref"),
                "z": ("altitude", "z_ref")}
"""Plot group and series name of each reference value (:meth:`~tailsitter.envs.env.TailSitterEnv.reference_values`)."""


def _close_at_exit(ref: weakref.ref) -> None:
    logger = ref()
    if logger is not None:
        logger.close()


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
        flush_every: steps buffered before they are sent (and always at an episode's end).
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
        flush_every: int = 100,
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
        if int(flush_every) < 1 or int(trail_every) < 1:
            raise ValueError(f"flush_every and trail_every must be >= 1, got {flush_every}, {trail_every}")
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
        self.time_offset = 0.0
        self.episode_steps = 0
        self.episode_return = 0.0
        self._last_time = 0.0
        self._last_mode: str | None = None
        self._reward_terms: tuple[str, ...] | None = None
        self._buffer = FrameColumns(TRAIL_WIDTH * self.line_radius)
        self._log_static()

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
        t = self.time_offset + self.sim.time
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
        self._buffer.add_scalars(self.time_offset + self.sim.time, self.frame, rows)
        if self.mode_fn is not None:
            mode = self.mode_fn()
            if mode != self._last_mode:
                self._log_mode(mode)

    def _log_mode(self, mode: str | None) -> None:
        import rerun as rr

        if mode is not None and mode not in self.modes:
            self.modes.append(mode)
        self._set_time(self.time_offset + self.sim.time, self.frame)
        self.rec.log(MODE, rr.StateChange(state=[mode if mode is not None else ""]))
        text = f"mode -> {mode} at t = {self.sim.time:.2f} {self.units.time}"
        self.rec.log(MODE_EVENTS, rr.TextLog(text, level="INFO"))
        self._last_mode = mode

    def _set_time(self, t: float, frame: int) -> None:
        self.rec.set_time("sim_time", duration=t)
        self.rec.set_time("step", sequence=frame)

    def flush(self) -> None:
        """Send the buffered frames."""
        self._buffer.send(self.rec)

    # --- episode events -----------------------------------------------------------------

    def on_reset(self, seed: int | None = None) -> None:
        """Log the initial frame of a new episode (call after ``env.reset``)."""
        import rerun as rr

        if self.episode >= 0:
            self.flush()
            # the next episode starts one control period after the previous one's last frame
            self.time_offset = self._last_time + self.sim.control_dt
        self.episode += 1
        self.frame += 1
        self.episode_steps = 0
        self.episode_return = 0.0
        self._last_mode = None
        t = self.time_offset + self.sim.time
        self._last_time = t
        self._set_time(t, self.frame)
        x, z, th = self.sim.state_tuple()[:3]
        if self.episode == 0:
            self._send_blueprint((x, 0.0, z))
        else:
            # a hole in every plotted line between the episodes, and the old trail gone
            self.rec.log(PLOTS, rr.Clear(recursive=True))
            self.rec.log(self._buffer.trail_root, rr.Clear(recursive=True))
        self._buffer.start_trail(f"{TRAIL}/episode{self.episode:03d}")
        trail_style = rr.LineStrips3D.from_fields(colors=[rgb8("trail")], radii=[self._buffer.trail_radius])
        self.rec.log(f"{self._buffer.trail_root}/head", trail_style, static=True)
        self._capture_frame(self.base.reference_values())
        self._buffer.add_trail_row(t, self.frame)
        u = self.units
        self.rec.log(EVENTS, rr.TextLog(
            f"episode {self.episode} starts (seed {seed}) at x = {x:.2f} {u.length}, z = {z:.2f} {u.length}, "
            f"pitch = {math.degrees(th):.1f} deg; {u.describe()}", level="INFO"))
        self._log_reference()
        if self.mode_fn is not None:
            mode = self.mode_fn()
            if mode is not None:
                self._log_mode(mode)

    def _send_blueprint(self, look_at: tuple[float, float, float]) -> None:
        groups = [g for g in PLOT_GROUPS if g in self.series_names() or g == "reward"]
        blueprint = make_blueprint(look_at=look_at, framing=self.framing, aircraft_radius=self.aircraft_radius,
                                   units=self.units, with_mode=self.mode_fn is not None, plot_groups=groups)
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
        """Log the frame after one ``env.step``."""
        import rerun as rr

        self.frame += 1
        self.episode_steps += 1
        self.episode_return += float(reward)
        self._last_time = self.time_offset + self.sim.time
        reference = self.base.reference_values()
        state = self._capture_frame(reference)
        self._capture_scalars(state, info, float(reward), reference)
        if terminated or truncated or self.episode_steps % self.trail_every == 0:
            self._buffer.add_trail_row(self._last_time, self.frame)
        if terminated or truncated:
            self._set_time(self._last_time, self.frame)
            reasons = [k for k in ("crashed", "out_of_envelope", "diverged") if info.get(k)]
            outcome = "terminated: " + ", ".join(reasons or ["terminated"]) if terminated else "truncated (time limit)"
            duration = f"{self.sim.time:.2f} {self.units.time}"
            self.rec.log(EVENTS, rr.TextLog(
                f"episode {self.episode} ends after {self.episode_steps} steps ({duration}): "
                f"{outcome}; success = {bool(info.get('is_success', False))}, return = {self.episode_return:.2f}",
                level="WARN" if terminated else "INFO"))
            if self.mode_fn is not None:
                self.rec.log(MODE, rr.StateChange(state=[""]))  # the mode lane ends with the episode
                self._last_mode = None
            self.flush()
        elif self.episode_steps % self.flush_every == 0:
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
