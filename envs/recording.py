"""Rerun logging of tail-sitter flights: a Gymnasium wrapper and a function for scripts.

:class:`FlightLogger` writes one Rerun recording (an ``.rrd`` file, a spawned viewer, a running
viewer, or several of them); :class:`RerunRecorder` is the Gymnasium wrapper around it for any
tailsitter env, and :func:`record_rerun` flies a policy for some episodes with it. Open the file
with ``rerun out/flight.rrd``; the recording carries its blueprint (3D view + plots).

Timelines: ``sim_time`` (simulation time [s]; episode k starts where episode k-1 ended, so episodes
follow each other) and ``step`` (frame counter: one frame per ``reset`` and one per ``step``, so
in the first episode ``step`` is the number of env steps taken).

Entities (world frame: MuJoCo's, x forward, z up; the flight is in the plane y = 0):

=============================  ===============================================================
``world/aircraft``             pose (Transform3D), one row per frame
``world/aircraft/geometry/*``  the airframe's MuJoCo geoms (capsule, boxes, cylinder, spheres)
``world/trail/episodeNNN/*``   the path flown in episode NNN: ``chunkNNNN`` line strips, one per
                               flush, and ``head``, the part since the last flush (cleared at
                               the next episode's reset)
``world/forces/thrust``        thrust at the propeller, along the nose [N x ``force_scale``]
``world/forces/weight``        weight at the centre of mass
``world/forces/lift|drag``     per lifting surface, at its aerodynamic centre
``world/wind``                 wind velocity at the centre of mass [m/s x ``velocity_scale``]
``world/velocity``             inertial velocity at the centre of mass
``world/reference/*``          hover ``target`` point, transition ``velocity`` arrow and
                               ``altitude`` line, path-following ``path`` line strip
``plots/*``                    angles_deg (alpha, pitch[, pitch_ref]), speed, altitude, thrust,
                               torque, aero (lift/drag per surface), wind, reward (total +
                               terms), tracking_error, mode (index into the policy's modes)
``events``                     episode boundaries and outcomes; ``events/mode``: mode switches
=============================  ===============================================================

Cost: per-step values are buffered in Python lists and sent column-wise every ``flush_every``
steps and at every episode end (``rr.send_columns``), which is ~20x cheaper than one ``rr.log``
per entity per step; a viewer streaming live lags by at most ``flush_every`` steps. With
``enabled=False`` the wrapper is a pass-through and ``rerun`` is not imported.
Quaternions: MuJoCo's are (w, x, y, z), Rerun's (x, y, z, w); :func:`mujoco_to_rerun_quaternion`
is the one conversion.
"""

from __future__ import annotations

import math
import uuid
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

DEFAULT_GRPC_PORT = 9876

AIRCRAFT = "world/aircraft"
GEOMETRY = "world/aircraft/geometry"
TRAIL = "world/trail"
FORCES = "world/forces"
REFERENCE = "world/reference"
PLOTS = "plots"
EVENTS = "events"
MODE_EVENTS = "events/mode"

_COLORS = {
    "thrust": (255, 140, 0),
    "weight": (60, 60, 60),
    "lift": (30, 170, 60),
    "drag": (210, 40, 40),
    "wind": (0, 180, 220),
    "velocity": (40, 80, 230),
    "reference": (200, 0, 200),
    "trail": (90, 90, 200),
}


# --- frames at the Rerun boundary -------------------------------------------------------------


def mujoco_to_rerun_quaternion(wxyz) -> tuple[float, float, float, float]:
    """MuJoCo quaternion (w, x, y, z) -> Rerun's (x, y, z, w)."""
    w, x, y, z = (float(v) for v in wxyz)
    return x, y, z, w


def pitch_quaternion_wxyz(theta: float) -> tuple[float, float, float, float]:
    """Body orientation for pitch θ [rad] in MuJoCo's (w, x, y, z): the hinge turns about world -y."""
    half = 0.5 * theta
    return math.cos(half), 0.0, -math.sin(half), 0.0


# --- static airframe geometry -----------------------------------------------------------------


def _aircraft_geometry(model) -> list[tuple[str, Any]]:
    """Rerun archetypes of every geom of the ``aircraft`` body, in the body frame."""
    import mujoco
    import rerun as rr

    body = model.body("aircraft").id
    out = []
    gt = mujoco.mjtGeom
    for i in range(model.ngeom):
        if model.geom_bodyid[i] != body:
            continue
        name = model.geom(i).name or f"geom{i}"
        size = model.geom_size[i]
        pos = model.geom_pos[i].astype(float)
        quat = mujoco_to_rerun_quaternion(model.geom_quat[i])
        matid = model.geom_matid[i]
        rgba = model.mat_rgba[matid] if matid >= 0 else model.geom_rgba[i]
        color = [int(round(255 * float(c))) for c in rgba]
        gtype = model.geom_type[i]
        if gtype == gt.mjGEOM_CAPSULE:
            # Rerun's capsule starts at its translation and runs along local +z; MuJoCo's is centred.
            axis = np.zeros(3)
            mujoco.mju_rotVecQuat(axis, np.array([0.0, 0.0, float(size[1])]), model.geom_quat[i])
            arch = rr.Capsules3D(lengths=[2 * size[1]], radii=[size[0]], translations=[pos - axis],
                                 quaternions=[quat], colors=[color], fill_mode="solid")
        elif gtype == gt.mjGEOM_BOX:
            arch = rr.Boxes3D(half_sizes=[size], centers=[pos], quaternions=[quat], colors=[color], fill_mode="solid")
        elif gtype == gt.mjGEOM_CYLINDER:
            arch = rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], centers=[pos], quaternions=[quat],
                                  colors=[color], fill_mode="solid")
        elif gtype == gt.mjGEOM_SPHERE:
            arch = rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], centers=[pos], colors=[color], fill_mode="solid")
        elif gtype == gt.mjGEOM_ELLIPSOID:
            arch = rr.Ellipsoids3D(half_sizes=[size], centers=[pos], quaternions=[quat], colors=[color], fill_mode="solid")
        else:
            continue
        out.append((name, arch))
    return out


# --- blueprint --------------------------------------------------------------------------------

PLOT_GROUPS = ("angles_deg", "speed", "altitude", "thrust", "torque", "aero", "wind", "reward", "tracking_error", "mode")


def make_blueprint(with_mode: bool = False):
    """Default layout: a 3D view following the aircraft, the event log, and the time-series plots."""
    import rerun as rr
    import rerun.blueprint as rrb

    titles = {
        "angles_deg": "angles [deg]", "speed": "speed [m/s]", "altitude": "altitude [m]",
        "thrust": "thrust [N]", "torque": "pitch torque [N·m]", "aero": "lift / drag [N]",
        "wind": "wind [m/s]", "reward": "reward (total and terms)", "tracking_error": "tracking error (SI)",
        "mode": "controller mode (index)",
    }
    plots = [rrb.TimeSeriesView(origin=f"{PLOTS}/{g}", name=titles[g]) for g in PLOT_GROUPS if with_mode or g != "mode"]
    flight = rrb.Spatial3DView(
        origin="world",
        name="flight (camera follows the aircraft)",
        eye_controls=rrb.EyeControls3D(tracking_entity=AIRCRAFT),
        line_grid=rrb.LineGrid3D(visible=True, spacing=10.0, plane=rr.components.Plane3D.XY),
    )
    overview = rrb.Spatial3DView(origin="world", name="whole flight",
                                 line_grid=rrb.LineGrid3D(visible=True, spacing=10.0, plane=rr.components.Plane3D.XY))
    left = rrb.Vertical(rrb.Tabs(flight, overview), rrb.TextLogView(origin=EVENTS, name="events"), row_shares=[4, 1])
    return rrb.Blueprint(
        rrb.Horizontal(left, rrb.Grid(*plots, grid_columns=2), column_shares=[3, 2]),
        rrb.TimePanel(timeline="sim_time"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.BlueprintPanel(state="collapsed"),
    )


# --- the logger -------------------------------------------------------------------------------


def _default_modes(policy) -> tuple[str, ...] | None:
    import inspect

    modes = getattr(policy, "modes", None) or getattr(policy, "MODES", None)
    if modes is None and policy is not None:
        modes = getattr(inspect.getmodule(type(policy)), "MODES", None)
    return tuple(modes) if modes else None


def has_modes(policy) -> bool:
    """Whether ``policy`` is a hybrid controller whose ``mode`` is worth logging (it lists its
    modes, in ``modes``/``MODES`` or its module's ``MODES``, or sets ``mode`` on itself)."""
    return policy is not None and (_default_modes(policy) is not None or "mode" in vars(policy))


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
            is the shortcut for ``mode_fn=lambda: policy.mode``.
        modes: the mode names in the order of their plotted index (default: the policy's module
            ``MODES``; otherwise the order of appearance).
        flush_every: steps buffered before they are sent (and always at an episode's end).
        trail_every: the growing end of the trail is updated every this many steps (its points are
            every step); at each flush the points since the previous flush become one line strip.
        force_scale: arrow length per newton [m/N] (default: fuselage length / weight).
        velocity_scale: arrow length per m/s [s] (default: fuselage length / 10 m/s).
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
        application_id: str = "tailsitter",
        recording_name: str | None = None,
    ):
        import rerun as rr

        if path is None and not spawn and not connect:
            raise ValueError("FlightLogger needs a sink: path (.rrd), spawn=True or connect=True/URL")
        if int(flush_every) < 1 or int(trail_every) < 1:
            raise ValueError(f"flush_every and trail_every must be >= 1, got {flush_every}, {trail_every}")
        if mode_fn is not None and policy is not None:
            raise ValueError("give either policy or mode_fn, not both")
        self.base = env.unwrapped
        self.sim = self.base.sim
        self.task = self.base.task
        airframe = self.base.airframe
        self.weight = airframe.mass * airframe.gravity
        length = max(airframe.geometry.fuselage_length, airframe.geometry.wing_span, 0.1)
        self.force_scale = float(force_scale) if force_scale is not None else length / self.weight
        self.velocity_scale = float(velocity_scale) if velocity_scale is not None else length / 10.0
        for name, value in (("force_scale", self.force_scale), ("velocity_scale", self.velocity_scale)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive finite number, got {value}")
        self.nose_x = airframe.geometry.nose_x
        self.surface_names = tuple(s.name for s in airframe.surfaces)
        if policy is not None:
            mode_fn = lambda: getattr(policy, "mode", None)  # noqa: E731
        self.mode_fn = mode_fn
        self.modes: list[str] = list(modes) if modes else list(_default_modes(policy) or ())
        self.flush_every = int(flush_every)
        self.trail_every = int(trail_every)
        self.path = Path(path) if path is not None else None

        self.rec = rr.RecordingStream(application_id, recording_id=uuid.uuid4())
        rr.set_log_time_enabled(False, recording=self.rec)  # only the simulation's timelines
        blueprint = make_blueprint(with_mode=mode_fn is not None)
        sinks = []
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            sinks.append(rr.FileSink(str(self.path)))
        if spawn:
            self.rec.spawn(port=DEFAULT_GRPC_PORT, connect=False)
            sinks.append(rr.GrpcSink(f"rerun+http://127.0.0.1:{DEFAULT_GRPC_PORT}/proxy"))
        if connect:
            url = connect if isinstance(connect, str) else f"rerun+http://127.0.0.1:{DEFAULT_GRPC_PORT}/proxy"
            if not spawn or url != f"rerun+http://127.0.0.1:{DEFAULT_GRPC_PORT}/proxy":
                sinks.append(rr.GrpcSink(url))
        self.rec.set_sinks(*sinks, default_blueprint=blueprint)
        self.rec.send_recording_name(recording_name or f"{self.task.name} ({airframe.name})")

        self.episode = -1
        self.frame = -1
        self.time_offset = 0.0
        self.episode_steps = 0
        self.episode_return = 0.0
        self._last_mode: str | None = None
        self._trail: list[tuple[float, float, float]] = []
        self._reward_terms: tuple[str, ...] | None = None
        self._closed = False
        self._clear_buffers()
        self._log_static()

    # --- static -------------------------------------------------------------------------

    def _log_static(self) -> None:
        import rerun as rr

        rec = self.rec
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for name, arch in _aircraft_geometry(self.sim.model):
            rec.log(f"{GEOMETRY}/{name}", arch, static=True)
        rec.log(AIRCRAFT, rr.TransformAxes3D(0.3), static=True)
        for name in ("thrust", "weight", "lift", "drag"):
            rec.log(f"{FORCES}/{name}", rr.Arrows3D.from_fields(colors=[_COLORS[name]], radii=[0.02]), static=True)
        rec.log("world/wind", rr.Arrows3D.from_fields(colors=[_COLORS["wind"]], radii=[0.02]), static=True)
        rec.log("world/velocity", rr.Arrows3D.from_fields(colors=[_COLORS["velocity"]], radii=[0.02]), static=True)
        for group, names in self._series_names().items():
            rec.log(f"{PLOTS}/{group}", rr.SeriesLines(names=list(names)), static=True)

    def _series_names(self) -> dict[str, tuple[str, ...]]:
        task = self.task.name
        angles = ("alpha_deg", "pitch_deg") + (("pitch_ref_deg",) if task in ("hover", "recovery") else ())
        speed = ("airspeed", "vx", "vz") + (("vx_ref", "vz_ref") if task == "transition" else ())
        altitude = ("z",) + (("z_ref",) if task in ("hover", "transition") else ())
        aero = tuple(f"lift_{n}" for n in self.surface_names) + tuple(f"drag_{n}" for n in self.surface_names)
        return {
            "angles_deg": angles,
            "speed": speed,
            "altitude": altitude,
            "thrust": ("thrust_cmd", "thrust", "weight"),
            "torque": ("torque_cmd", "torque"),
            "aero": aero,
            "wind": ("wx", "wz"),
            "tracking_error": ("tracking_error",),
        }

    # --- buffering ----------------------------------------------------------------------

    def _clear_buffers(self) -> None:
        self._pose_times: list[float] = []
        self._pose_frames: list[int] = []
        self._translations: list[tuple[float, float, float]] = []
        self._quaternions: list[tuple[float, float, float, float]] = []
        self._arrows: dict[str, tuple[list, list]] = {}
        self._step_times: list[float] = []
        self._step_frames: list[int] = []
        self._scalars: dict[str, list[list[float]]] = {}
        self._head_times: list[float] = []
        self._head_frames: list[int] = []
        self._head_lengths: list[int] = []

    def _add_arrows(self, entity: str, origins, vectors) -> None:
        o, v = self._arrows.setdefault(entity, ([], []))
        o.append(origins)
        v.append(vectors)

    def _capture_pose_and_arrows(self, thrust: float) -> tuple[float, float, float, float, float, float]:
        x, z, th, vx, vz, q = self.sim.state_tuple()
        self._pose_times.append(self.time_offset + self.sim.time)
        self._pose_frames.append(self.frame)
        self._translations.append((x, 0.0, z))
        self._quaternions.append(mujoco_to_rerun_quaternion(pitch_quaternion_wxyz(th)))
        c, s = math.cos(th), math.sin(th)
        fs, vs = self.force_scale, self.velocity_scale
        com = (x, 0.0, z)
        self._add_arrows(f"{FORCES}/thrust", [(x + self.nose_x * c, 0.0, z + self.nose_x * s)], [(fs * thrust * c, 0.0, fs * thrust * s)])
        self._add_arrows(f"{FORCES}/weight", [com], [(0.0, 0.0, -fs * self.weight)])
        self._forces = self.sim.surface_forces() if self.surface_names else []
        if self._forces:
            forces = self._forces
            points = [(f.point[0], 0.0, f.point[1]) for f in forces]
            self._add_arrows(f"{FORCES}/lift", points, [(fs * f.lift[0], 0.0, fs * f.lift[1]) for f in forces])
            self._add_arrows(f"{FORCES}/drag", points, [(fs * f.drag[0], 0.0, fs * f.drag[1]) for f in forces])
        wx, wz = self.sim.wind_velocity()
        self._add_arrows("world/wind", [com], [(vs * wx, 0.0, vs * wz)])
        self._add_arrows("world/velocity", [com], [(vs * vx, 0.0, vs * vz)])
        if self.task.name == "transition":
            vx_ref, vz_ref, _, _ = self.task.reference(self.sim.time)
            self._add_arrows(f"{REFERENCE}/velocity", [com], [(vs * vx_ref, 0.0, vs * vz_ref)])
        self._trail.append((x, 0.0, z))
        return x, z, th, vx, vz, q

    def _capture_scalars(self, state, info: dict, reward: float) -> None:
        x, z, th, vx, vz, q = state
        t = self.sim.time
        nan = math.nan
        task = self.task.name
        rows = self._scalars
        self._step_times.append(self.time_offset + t)
        self._step_frames.append(self.frame)

        angles = [math.degrees(info.get("alpha", nan)), math.degrees(th)]
        if task in ("hover", "recovery"):
            angles.append(90.0)
        speed = [info.get("airspeed", nan), vx, vz]
        if task == "transition":
            speed.extend(self.task.reference(t)[:2])
        altitude = [z]
        if task == "hover":
            altitude.append(self.task.target[1])
        elif task == "transition":
            altitude.append(self.task.z_ref)
        forces = self._forces
        aero = [math.hypot(*f.lift) for f in forces] + [math.hypot(*f.drag) for f in forces]
        wind = info.get("wind", (nan, nan))
        terms = info.get("reward_terms", {})
        if self._reward_terms is None:
            self._reward_terms = tuple(terms)
            import rerun as rr

            self.rec.log(f"{PLOTS}/reward", rr.SeriesLines(names=["reward", *self._reward_terms]), static=True)
        values = {
            "angles_deg": angles,
            "speed": speed,
            "altitude": altitude,
            "thrust": [info.get("thrust_cmd", nan), info.get("thrust", nan), self.weight],
            "torque": [info.get("torque_cmd", nan), info.get("torque", nan)],
            "wind": [float(wind[0]), float(wind[1])],
            "reward": [reward, *(terms.get(k, nan) for k in self._reward_terms)],
            "tracking_error": [info.get("tracking_error", nan)],
        }
        if aero:
            values["aero"] = aero
        if self.mode_fn is not None:
            mode = self.mode_fn()
            if mode is not None and mode not in self.modes:
                self.modes.append(mode)
            values["mode"] = [float(self.modes.index(mode)) if mode is not None else nan]
            if mode != self._last_mode:
                self._log_mode(mode)
        for group, row in values.items():
            rows.setdefault(group, []).append(row)

    def _log_mode(self, mode: str | None) -> None:
        import rerun as rr

        self._set_time(self.time_offset + self.sim.time, self.frame)
        index = self.modes.index(mode) if mode is not None else -1
        self.rec.log(MODE_EVENTS, rr.TextLog(f"mode -> {mode} (index {index}) at t = {self.sim.time:.2f} s", level="INFO"))
        self._last_mode = mode

    def _set_time(self, t: float, frame: int) -> None:
        self.rec.set_time("sim_time", duration=t)
        self.rec.set_time("step", sequence=frame)

    def flush(self) -> None:
        """Send the buffered frames."""
        import rerun as rr

        rec = self.rec
        if self._pose_times:
            self._pose_times_last, self._pose_frames_last = self._pose_times[-1], self._pose_frames[-1]
            index = [rr.TimeColumn("sim_time", duration=np.asarray(self._pose_times)),
                     rr.TimeColumn("step", sequence=np.asarray(self._pose_frames))]
            rec.send_columns(AIRCRAFT, indexes=index, columns=rr.Transform3D.columns(
                translation=np.asarray(self._translations), quaternion=np.asarray(self._quaternions)))
            for entity, (origins, vectors) in self._arrows.items():
                lengths = [len(o) for o in origins]
                rec.send_columns(entity, indexes=index, columns=rr.Arrows3D.columns(
                    origins=np.asarray([p for o in origins for p in o]),
                    vectors=np.asarray([p for v in vectors for p in v])).partition(lengths))
        if self._step_times:
            index = [rr.TimeColumn("sim_time", duration=np.asarray(self._step_times)),
                     rr.TimeColumn("step", sequence=np.asarray(self._step_frames))]
            for group, rows in self._scalars.items():
                width = len(rows[0])
                rec.send_columns(f"{PLOTS}/{group}", indexes=index, columns=rr.Scalars.columns(
                    scalars=np.asarray(rows, dtype=np.float64).ravel()).partition(np.full(len(rows), width)))
        if self._head_times:
            # the trail since the last flush, as it grew, then closed into one chunk entity
            index = [rr.TimeColumn("sim_time", duration=np.asarray(self._head_times)),
                     rr.TimeColumn("step", sequence=np.asarray(self._head_frames))]
            rec.send_columns(self._trail_head, indexes=index, columns=rr.LineStrips3D.columns(
                strips=[self._trail[: n] for n in self._head_lengths]))
            self._set_time(self._pose_times_last, self._pose_frames_last)
            rec.log(f"{self._trail_root}/chunk{self._trail_chunks:04d}",
                    rr.LineStrips3D([self._trail], colors=[_COLORS["trail"]], radii=[0.03]))
            self._trail_chunks += 1
            self._trail = self._trail[-1:]
        self._clear_buffers()

    def _add_trail_row(self) -> None:
        self._head_times.append(self.time_offset + self.sim.time)
        self._head_frames.append(self.frame)
        self._head_lengths.append(len(self._trail))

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
        self._trail = []
        self._last_mode = None
        t = self.time_offset + self.sim.time
        self._last_time = t
        self._set_time(t, self.frame)
        if self.episode > 0:
            self.rec.log(self._trail_root, rr.Clear(recursive=True))
        self._trail_root = f"{TRAIL}/episode{self.episode:03d}"
        self._trail_head = f"{self._trail_root}/head"
        self._trail_chunks = 0
        self.rec.log(self._trail_head, rr.LineStrips3D.from_fields(colors=[_COLORS["trail"]], radii=[0.03]), static=True)
        x, z, th, *_ = self._capture_pose_and_arrows(0.0)
        self._add_trail_row()
        self.rec.log(EVENTS, rr.TextLog(
            f"episode {self.episode} starts (seed {seed}) at x = {x:.2f} m, z = {z:.2f} m, "
            f"pitch = {math.degrees(th):.1f} deg", level="INFO"))
        self._log_reference()
        if self.mode_fn is not None:
            mode = self.mode_fn()
            if mode is not None:
                self._log_mode(mode)

    def _log_reference(self) -> None:
        import rerun as rr

        rec, task = self.rec, self.task
        color = [_COLORS["reference"]]
        if task.name == "hover":
            tx, tz = task.target
            rec.log(f"{REFERENCE}/target", rr.Points3D([[tx, 0.0, tz]], radii=[0.15], colors=color))
        elif task.name == "transition":
            # the altitude to hold, over the distance the reference velocity covers in the episode
            x0 = self.sim.state_tuple()[0]
            ts = np.arange(0.0, task.duration + 1e-9, self.sim.control_dt)
            x_end = x0 + float(np.sum([task.reference(t)[0] for t in ts]) * self.sim.control_dt)
            rec.log(f"{REFERENCE}/altitude", rr.LineStrips3D([[[x0, 0.0, task.z_ref], [x_end, 0.0, task.z_ref]]],
                                                             colors=color, radii=[0.03]))
            rec.log(f"{REFERENCE}/velocity", rr.Arrows3D.from_fields(colors=color, radii=[0.02]), static=True)
        elif task.name == "path_following":
            s = np.linspace(0.0, task.path.length, 401)
            pts = np.asarray(task.path.point(s), dtype=float)
            if pts.shape[0] == 2 and pts.shape[1] != 2:
                pts = pts.T
            ox, oz = task.origin
            strip = np.column_stack([pts[:, 0] + ox, np.zeros(len(s)), pts[:, 1] + oz])
            rec.log(f"{REFERENCE}/path", rr.LineStrips3D([strip], colors=color, radii=[0.01]))

    def on_step(self, reward: float, terminated: bool, truncated: bool, info: dict) -> None:
        """Log the frame after one ``env.step``."""
        import rerun as rr

        self.frame += 1
        self.episode_steps += 1
        self.episode_return += float(reward)
        self._last_time = self.time_offset + self.sim.time
        state = self._capture_pose_and_arrows(float(info.get("thrust", 0.0)))
        self._capture_scalars(state, info, float(reward))
        if terminated or truncated or self.episode_steps % self.trail_every == 0:
            self._add_trail_row()
        if terminated or truncated:
            self._set_time(self.time_offset + self.sim.time, self.frame)
            reasons = [k for k in ("crashed", "out_of_envelope", "diverged") if info.get(k)]
            outcome = ("terminated: " + ", ".join(reasons or ["terminated"])) if terminated else "truncated (time limit)"
            self.rec.log(EVENTS, rr.TextLog(
                f"episode {self.episode} ends after {self.episode_steps} steps ({self.sim.time:.2f} s): {outcome}; "
                f"success = {bool(info.get('is_success', False))}, return = {self.episode_return:.2f}",
                level="WARN" if terminated else "INFO"))
            self.flush()
        elif self.episode_steps % self.flush_every == 0:
            self.flush()

    def close(self) -> None:
        """Send what is buffered and close the sinks (the .rrd is complete afterwards)."""
        if self._closed:
            return
        self._closed = True
        self.flush()
        try:
            self.rec.flush()
        except RuntimeError as e:  # e.g. no viewer at the gRPC URL; a file sink is still completed
            import warnings

            warnings.warn(f"Rerun could not deliver the recording to every sink: {e}", RuntimeWarning, stacklevel=2)
        self.rec.disconnect()


# --- the wrapper ------------------------------------------------------------------------------


class RerunRecorder(gym.Wrapper):
    """Gymnasium wrapper logging every reset and step of a tailsitter env to Rerun.

    ``RerunRecorder(env, "out/flight.rrd")`` writes a file; ``spawn=True`` / ``connect=True|URL``
    stream to a viewer. Other keyword arguments go to :class:`FlightLogger` (e.g. ``policy`` or
    ``mode_fn`` to log a hybrid controller's mode). ``enabled=False`` makes it a pass-through
    (no Rerun import, no sink). The recording is complete after ``close()``.
    """

    def __init__(self, env: gym.Env, path: str | Path | None = None, *, enabled: bool = True, **logger_kwargs):
        super().__init__(env)
        self.enabled = bool(enabled)
        self.logger = FlightLogger(env, path, **logger_kwargs) if self.enabled else None
        if not self.enabled:
            # pass-through: bind the inner env's methods directly (no extra Python frame per step)
            self.step = env.step  # type: ignore[method-assign]
            self.reset = env.reset  # type: ignore[method-assign]

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.logger.on_reset(seed)
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.logger.on_step(reward, terminated, truncated, info)
        return obs, reward, terminated, truncated, info

    def close(self):
        if self.logger is not None:
            self.logger.close()
        super().close()


def maybe_record_rerun(env: gym.Env, path: str | Path | None = None, **kwargs) -> gym.Env:
    """``env`` wrapped in a :class:`RerunRecorder` when a sink is given, else ``env`` itself."""
    if path is None and not kwargs.get("spawn") and not kwargs.get("connect"):
        return env
    return RerunRecorder(env, path, **kwargs)


def record_rerun(env: gym.Env, policy, path: str | Path | None = None, *, episodes: int = 1,
                 seed: int | None = 0, **logger_kwargs) -> list[dict]:
    """Fly ``policy`` (``predict``/``reset``) on ``env`` for ``episodes`` episodes, logging to Rerun.

    Episode ``i`` is reset with seed ``seed + i`` (``None``: unseeded). Returns one dict per
    episode: ``steps``, ``return``, ``terminated``, ``truncated``, ``is_success``, ``time`` [s].
    """
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    if "mode_fn" not in logger_kwargs and has_modes(policy):
        logger_kwargs["policy"] = policy
    recorder = RerunRecorder(env, path, **logger_kwargs)
    out = []
    try:
        for i in range(episodes):
            obs, info = recorder.reset(seed=None if seed is None else seed + i)
            if hasattr(policy, "reset"):
                policy.reset()
            total, steps, terminated, truncated = 0.0, 0, False, False
            while not (terminated or truncated):
                action, _ = policy.predict(obs, deterministic=True)
                obs, reward, terminated, truncated, info = recorder.step(action)
                total += float(reward)
                steps += 1
            out.append({"steps": steps, "return": total, "terminated": terminated, "truncated": truncated,
                        "is_success": bool(info.get("is_success", False)), "time": float(info.get("time", math.nan))})
    finally:
        recorder.logger.close()
    return out
