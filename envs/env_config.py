"""The checked configuration of an env: one aircraft (:class:`~tailsitter.envs.env.TailSitterEnv`)
and many (:class:`~tailsitter.envs.vector_env.TailSitterVectorEnv`) are built from the same one.

:func:`make_env_config` takes the env's keyword arguments (every id's), checks each (a wrong type
raises ``TypeError``, a wrong value ``ValueError``, each naming what was expected) and resolves
the defaults: the task's airframe and wind, the control period and the physics step. It also
checks the starts: :meth:`EnvConfig.initial_state` reads ``reset(options={"state": ...})``,
:meth:`EnvConfig.check_start` refuses a start outside the envelope or inside the ground.
"""

from __future__ import annotations

import copy
import math
import numbers
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from tailsitter.envs.checks import positive_int, real
from tailsitter.envs.layout import ObservationLayout
from tailsitter.envs.physics.actuators import make_actuators
from tailsitter.envs.physics.airframes import Airframe, ElevatorSurface, FlightEnvelope, get_airframe
from tailsitter.envs.physics.ground import GroundClearance
from tailsitter.envs.physics.model import INTEGRATORS, build_model
from tailsitter.envs.physics.sim import TURBULENCE_MODES, frame_skip_for
from tailsitter.envs.physics.timing import control_and_physics_steps
from tailsitter.envs.randomization import Randomization, make_randomization
from tailsitter.envs.sensors import SensorNoise, make_sensor_noise
from tailsitter.envs.tasks import make_task, task_class
from tailsitter.envs.tasks.base import STATE_KEYS, Task
from tailsitter.envs.wind import WindModel, make_wind

RENDER_MODES = ("rgb_array",)
"""The render modes every id supports (off-screen RGB frames)."""

ACTION_SPACES = ("physical", "normalized")
"""``physical``: [thrust N, torque N·m] within the airframe's bounds; ``normalized``: a [-1, 1]²
box mapped affinely onto them, centred on hover (see :func:`normalized_action_map`)."""

MAX_START_PITCH = 1e4
"""Largest |θ| [rad] a start may give (beyond it a float cannot resolve the attitude; wrap it)."""


@dataclass(frozen=True)
class EnvConfig:
    """Everything an env is made of, checked (see :func:`make_env_config` for the arguments).

    Attributes:
        task: the task (its config resolved for the airframe).
        airframe: the aircraft.
        wind: the wind model (each simulation flies a private copy).
        sensor_noise: the sensor noise, or None.
        control_dt, physics_dt [s]; frame_skip substeps per control step; integrator; turbulence.
        envelope: leaving it ends the episode; crash_penalty: the reward term on a failure (>= 0).
        randomization: per-aircraft draws at each reset (:mod:`tailsitter.envs.randomization`).
        render_mode, width, height, camera: rendering.
        max_steps: control steps per episode (the task's duration over the control period).
        observation_layout; observation_space, action_space: one aircraft's spaces.
        action_low, action_high: the airframe's bounds ([thrust N, torque N·m]).
        action_mode: ``"physical"`` or ``"normalized"``; action_offset, action_scale: the
            command is ``offset + scale * action`` [N, N·m] (0 and 1 for physical actions).
    """

    task: Task
    airframe: Airframe
    wind: WindModel
    sensor_noise: SensorNoise | None
    control_dt: float
    physics_dt: float
    frame_skip: int
    integrator: str
    turbulence: str
    envelope: FlightEnvelope
    crash_penalty: float
    randomization: Randomization
    render_mode: str | None
    width: int
    height: int
    camera: str
    max_steps: int
    observation_layout: ObservationLayout
    observation_space: gym.spaces.Box
    action_space: gym.spaces.Box
    action_low: tuple[float, float]
    action_high: tuple[float, float]
    ground: GroundClearance
    action_mode: str = "physical"
    action_offset: tuple[float, float] = (0.0, 0.0)
    action_scale: tuple[float, float] = (1.0, 1.0)

    # --- starts ---------------------------------------------------------------------------------

    def initial_state(self, options: dict | None) -> dict[str, float] | None:
        """The initial state given in ``reset(options=...)``, completed from the task's default
        state and checked (:meth:`check_start`), or None for the task's sampled one."""
        if options is None:
            return None
        if not isinstance(options, dict):
            raise TypeError(f"options must be a dict or None, got {options!r}")
        unknown = set(options) - {"state"}
        if unknown:
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}; expected 'state'")
        if "state" not in options:
            return None
        given = options["state"]
        if not isinstance(given, dict):
            raise ValueError(f"options['state'] must be a dict with some of {STATE_KEYS}, got {given!r}")
        bad = set(given) - set(STATE_KEYS)
        if bad:
            raise ValueError(f"unknown state key(s) {sorted(bad)}; expected some of {STATE_KEYS}")
        state = self.task.default_state()
        for key, value in given.items():
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise TypeError(f"options['state'][{key!r}] must be a real number, got {value!r}")
            try:
                state[key] = float(value)
            except OverflowError:
                raise ValueError(f"options['state'][{key!r}] = {value!r} is too large for a float") from None
        self.check_start(state)
        return state

    def check_start(self, state: dict[str, float]) -> tuple[float, ...]:
        """``state`` as 6 floats in :data:`STATE_KEYS` order; ``ValueError`` unless they are finite,
        θ is within ±:data:`MAX_START_PITCH`, the state inside the envelope and clear of the ground."""
        values = []
        for key in STATE_KEYS:
            value = state[key]
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise ValueError(f"initial state {key!r} must be a real number, got {value!r}")
            values.append(float(value))
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"initial state must be finite, got {dict(zip(STATE_KEYS, values))}")
        x, z, theta, vx, vz, q = values
        if abs(theta) > MAX_START_PITCH:
            raise ValueError(f"initial pitch theta must be within ±{MAX_START_PITCH:g} rad (wrap it to [-π, π)), "
                             f"got {theta!r}")
        if z < 0:
            raise ValueError(f"initial altitude z must be >= 0 m (the ground is z = 0), got {z!r}")
        if not self.envelope.contains(x, z, vx, vz, q):
            raise ValueError(f"initial state {dict(zip(STATE_KEYS, values))} is outside the flight envelope "
                             f"{self.envelope}")
        self.ground.check_start(z, theta)
        return tuple(values)


def _wind_model(task: Task, wind: Any, control_dt: float) -> WindModel:
    # a private copy: one wind model instance given to several envs must not be shared
    return copy.deepcopy(make_wind(task.default_wind if isinstance(wind, str) and wind == "default" else wind,
                                   dt=control_dt))


def _action_space(low: np.ndarray, high: np.ndarray) -> gym.spaces.Box:
    """float32 bounds rounded inwards, so that every action in the space is within the airframe's bounds."""
    low32, high32 = low.astype(np.float32), high.astype(np.float32)
    low32 = np.where(low32 < low, np.nextafter(low32, np.float32(np.inf)), low32)
    high32 = np.where(high32 > high, np.nextafter(high32, np.float32(-np.inf)), high32)
    return gym.spaces.Box(low32, high32, dtype=np.float32)


def normalized_action_map(airframe: Airframe) -> tuple[tuple[float, float], tuple[float, float]]:
    """``(offset, scale)`` of the normalized action space: thrust = T_hover + a0 · H with T_hover the
    hover thrust (m g, at most T_max) and H = max(T_hover - T_min, T_max - T_hover), so that a0 = 0
    hovers and [-1, 1] covers the whole thrust range (the part beyond a bound is clipped:
    ``info["action_clipped"]``); torque = a1 · τ_max."""
    hover = min(airframe.weight, airframe.thrust_max)
    half = max(hover - airframe.thrust_min, airframe.thrust_max - hover)
    return (hover, 0.0), (half, float(airframe.pitch_input_max))


def make_env_config(
    task: str | type[Task] = "hover",
    airframe: str | Airframe | None = None,
    wind: Any = "default",
    sensor_noise: Any = None,
    control_dt: float | None = None,
    physics_dt: float | None = None,
    frame_skip: int | None = None,
    integrator: str = "RK4",
    turbulence: str = "linear",
    render_mode: str | None = None,
    width: int = 640,
    height: int = 480,
    camera: str = "chase",
    envelope: FlightEnvelope | None = None,
    crash_penalty: float = 100.0,
    randomization: Randomization | dict | None = None,
    action_space: str = "physical",
    actuators: Any = None,
    elevator: Any = None,
    render_modes: tuple[str, ...] = RENDER_MODES,
    **task_options: Any,
) -> EnvConfig:
    """Check an env's arguments (those of :class:`~tailsitter.envs.env.TailSitterEnv`) and resolve
    their defaults; ``render_modes`` are the modes the env being made supports."""
    cls = task_class(task)
    if render_mode is not None and render_mode not in render_modes:
        raise ValueError(f"render_mode must be None or one of {list(render_modes)}, got {render_mode!r}")
    if not isinstance(integrator, str) or integrator not in INTEGRATORS:
        raise ValueError(f"unknown integrator {integrator!r}; expected one of {sorted(INTEGRATORS)}")
    if not isinstance(turbulence, str) or turbulence not in TURBULENCE_MODES:
        raise ValueError(f"turbulence must be one of {TURBULENCE_MODES}, got {turbulence!r}")
    control_dt, physics_dt = control_and_physics_steps(control_dt, physics_dt, frame_skip, integrator)
    frame_skip = frame_skip_for(control_dt, physics_dt)
    control_dt = frame_skip * physics_dt
    airframe = get_airframe(airframe if airframe is not None else cls.default_airframe)
    if elevator is not None:  # the pitch action: a torque (default) or a surface elevator's deflection
        if isinstance(elevator, ElevatorSurface):
            airframe = airframe.with_surface_elevator(elevator)
        elif elevator == "surface":
            airframe = airframe.with_surface_elevator()
        elif elevator == "torque":
            airframe = airframe.with_changes(elevator=None)
        else:
            raise ValueError(f"elevator must be 'torque', 'surface' or an ElevatorSurface, got {elevator!r}")
    if actuators is not None:  # the airframe's actuators replaced (tailsitter.envs.physics.actuators)
        airframe = airframe.with_changes(actuators=make_actuators(actuators, airframe, airframe.actuators))
    task_object = make_task(cls, airframe, **task_options)
    wind_model = _wind_model(task_object, wind, control_dt)
    noise = make_sensor_noise(sensor_noise)
    if envelope is not None and not isinstance(envelope, FlightEnvelope):
        raise ValueError(f"envelope must be a FlightEnvelope, got {envelope!r}")
    penalty = real("crash_penalty", crash_penalty)
    if not (math.isfinite(penalty) and penalty >= 0):
        raise ValueError(f"crash_penalty must be a finite number >= 0, got {crash_penalty!r}")
    randomization = make_randomization(randomization)
    width, height = positive_int("width", width), positive_int("height", height)
    model = build_model(airframe, physics_dt, integrator)
    cameras = [model.camera(i).name for i in range(model.ncam)]
    if camera not in cameras:
        raise ValueError(f"unknown camera {camera!r}; this model has {cameras}")
    ground = GroundClearance(model)
    z, lo, hi = task_object.start_bounds()
    ground.check_start_bounds(task_object.name, z, lo, hi)
    if randomization.start:  # the randomised starts clear of the ground too
        widths = randomization.start
        ground.check_start_bounds(f"{task_object.name} with randomization.start {widths}",
                                  z - widths.get("z", 0.0), lo - widths.get("theta", 0.0),
                                  hi + widths.get("theta", 0.0))
    if not isinstance(action_space, str) or action_space not in ACTION_SPACES:
        raise ValueError(f"action_space must be one of {ACTION_SPACES}, got {action_space!r}")
    layout = ObservationLayout.with_task(task_object.observation_names)
    low = np.array([airframe.thrust_min, -airframe.pitch_input_max])
    high = np.array([airframe.thrust_max, airframe.pitch_input_max])
    offset, scale = ((0.0, 0.0), (1.0, 1.0)) if action_space == "physical" else normalized_action_map(airframe)
    space = (_action_space(low, high) if action_space == "physical"
             else gym.spaces.Box(np.float32(-1.0), np.float32(1.0), shape=(2,), dtype=np.float32))
    return EnvConfig(
        task=task_object, airframe=airframe, wind=wind_model, sensor_noise=noise, control_dt=control_dt,
        physics_dt=physics_dt, frame_skip=frame_skip, integrator=integrator, turbulence=turbulence,
        envelope=envelope or airframe.envelope, crash_penalty=penalty, randomization=randomization,
        render_mode=render_mode, width=width, height=height, camera=camera,
        max_steps=int(math.ceil(task_object.duration / control_dt - 1e-9)), observation_layout=layout,
        observation_space=gym.spaces.Box(-np.inf, np.inf, shape=(layout.size,), dtype=np.float64),
        action_space=space, action_low=(float(low[0]), float(low[1])),
        action_high=(float(high[0]), float(high[1])), ground=ground, action_mode=action_space,
        action_offset=offset, action_scale=scale,
    )
