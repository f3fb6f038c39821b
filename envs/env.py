"""One Gymnasium environment = the simulator (:mod:`.sim`) + a task (:mod:`.tasks`).

Action (``Box``, float32, physical units, the airframe's bounds):

=====  ==================================  ==================  =========
index  action                              bounds              unit
=====  ==================================  ==================  =========
0      thrust along the nose               [T_min, T_max]      N
1      pitch torque, nose-up positive      [-τ_max, τ_max]     N·m
=====  ==================================  ==================  =========

Wrong shape, NaN or inf raise ``ValueError``; finite values outside the bounds are clipped and
``info["action_clipped"]`` says so. Observation: :mod:`.layout` (state block) + the task block.

One ``step``: validate -> clip -> ``frame_skip`` substeps of (``mj_step1`` -> aerodynamics ->
``xfrc_applied`` -> ``mj_step2``) -> measured state (sensor noise) -> observation, reward terms
(their sum is the reward), termination (crash, flight envelope, divergence), truncation at the
task's duration.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from .airframes import Airframe, get_airframe
from .frames import wrap_angle
from .layout import ObservationLayout
from .sim import STATE_KEYS, Simulator
from .tasks import make_task
from .wind import make_wind

DEFAULT_AIRFRAME = {"hover": "casau", "transition": "pucci", "recovery": "casau", "path_following": "pvtol"}
"""The airframe each task flies when ``airframe`` is not given (each paper's scenario)."""


@dataclass(frozen=True)
class SensorNoise:
    """Zero-mean white Gaussian noise on the measured state (standard deviations).

    ``position`` [m], ``velocity`` [m/s] (each world component), ``pitch`` [rad], ``pitch_rate`` [rad/s].
    """

    position: float = 0.0
    velocity: float = 0.0
    pitch: float = 0.0
    pitch_rate: float = 0.0

    def __post_init__(self) -> None:
        for name in ("position", "velocity", "pitch", "pitch_rate"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"sensor noise {name} must be a finite standard deviation >= 0, got {value}")

    @property
    def is_zero(self) -> bool:
        return self.position == self.velocity == self.pitch == self.pitch_rate == 0.0


SENSOR_NOISE_PRESETS = {
    # Casau et al., Section VII-A: velocity 0.1 m/s, attitude 0.1 deg, angular velocity 0.05 deg/s.
    "casau": SensorNoise(velocity=0.1, pitch=math.radians(0.1), pitch_rate=math.radians(0.05)),
}


def make_sensor_noise(spec) -> SensorNoise | None:
    """``None`` | ``"casau"`` | dict of :class:`SensorNoise` fields | a :class:`SensorNoise`."""
    if spec is None:
        return None
    if isinstance(spec, SensorNoise):
        return None if spec.is_zero else spec
    if isinstance(spec, str):
        if spec not in SENSOR_NOISE_PRESETS:
            raise ValueError(f"unknown sensor_noise preset {spec!r}; expected one of {sorted(SENSOR_NOISE_PRESETS)}")
        return SENSOR_NOISE_PRESETS[spec]
    if isinstance(spec, dict):
        known = {"position", "velocity", "pitch", "pitch_rate"}
        if set(spec) - known:
            raise ValueError(f"unknown sensor_noise keys {sorted(set(spec) - known)}; expected some of {sorted(known)}")
        return make_sensor_noise(SensorNoise(**{k: float(v) for k, v in spec.items()}))
    raise ValueError(f"sensor_noise must be None, a preset name, a dict or a SensorNoise, got {spec!r}")


@dataclass(frozen=True)
class FlightEnvelope:
    """Leaving it terminates the episode. Speeds [m/s], altitude [m], pitch rate [rad/s]."""

    max_speed: float
    max_altitude: float
    max_pitch_rate: float


_ENVELOPES = {
    "pucci": FlightEnvelope(max_speed=60.0, max_altitude=2000.0, max_pitch_rate=60.0),
    "casau": FlightEnvelope(max_speed=40.0, max_altitude=1000.0, max_pitch_rate=60.0),
    "pvtol": FlightEnvelope(max_speed=20.0, max_altitude=200.0, max_pitch_rate=60.0),
}


class TailSitterEnv(gym.Env):
    """A planar tail-sitter flying one task. Create it with ``gymnasium.make``.

    Args:
        task: ``"hover"``, ``"transition"``, ``"recovery"`` or ``"path_following"`` (set by the id).
        airframe: preset name (``"pucci"``, ``"casau"``, ``"pvtol"``) or an :class:`Airframe`.
        wind: ``"default"`` (the task's: light Dryden turbulence for hover, calm otherwise),
            ``None``/``"calm"``, a preset name, a dict spec or a wind model (:mod:`.wind`).
        sensor_noise: ``None``, ``"casau"``, a dict or a :class:`SensorNoise`.
        control_dt: control period [s] (default 0.02 s); physics_dt: MuJoCo timestep [s]
            (control_dt must be an integer multiple of it).
        frame_skip: physics substeps per control step, the Gymnasium-MuJoCo way of setting the
            control period (``control_dt = frame_skip * physics_dt``); give it or ``control_dt``.
        render_mode: ``None`` or ``"rgb_array"`` (off-screen, chase camera).
        envelope: a :class:`FlightEnvelope` (default per airframe).
        crash_penalty: reward term added once when the episode terminates by a failure.
        **task_options: fields of the task's config dataclass (e.g. ``target_speed``, ``path``).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(
        self,
        task: str = "hover",
        airframe: str | Airframe | None = None,
        wind: Any = "default",
        sensor_noise: Any = None,
        control_dt: float | None = None,
        physics_dt: float = 0.002,
        frame_skip: int | None = None,
        render_mode: str | None = None,
        width: int = 640,
        height: int = 480,
        camera: str = "chase",
        envelope: FlightEnvelope | None = None,
        crash_penalty: float = 100.0,
        **task_options: Any,
    ):
        if task not in DEFAULT_AIRFRAME:
            raise ValueError(f"unknown task {task!r}; expected one of {sorted(DEFAULT_AIRFRAME)}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if frame_skip is not None:
            if isinstance(frame_skip, bool) or not isinstance(frame_skip, int | np.integer) or frame_skip < 1:
                raise ValueError(f"frame_skip must be a positive integer, got {frame_skip!r}")
            if control_dt is not None and abs(control_dt - frame_skip * physics_dt) > 1e-12:
                raise ValueError(
                    f"give frame_skip or control_dt, not both inconsistent: {frame_skip} x {physics_dt} s != {control_dt} s"
                )
            control_dt = frame_skip * physics_dt
        elif control_dt is None:
            control_dt = 0.02
        self.airframe = get_airframe(airframe if airframe is not None else DEFAULT_AIRFRAME[task])
        self.task = make_task(task, self.airframe, **task_options)
        # a private copy: one wind model instance given to several envs (vector envs) must not be shared
        self.wind = copy.deepcopy(
            make_wind(self.task.default_wind if isinstance(wind, str) and wind == "default" else wind, dt=physics_dt)
        )
        self.sensor_noise = make_sensor_noise(sensor_noise)
        self.sim = Simulator(self.airframe, self.wind, physics_dt, control_dt)
        if envelope is not None and not isinstance(envelope, FlightEnvelope):
            raise ValueError(f"envelope must be a FlightEnvelope, got {envelope!r}")
        self.envelope = envelope or _ENVELOPES.get(self.airframe.name, _ENVELOPES["pucci"])
        self.crash_penalty = float(crash_penalty)
        if not (math.isfinite(self.crash_penalty) and self.crash_penalty >= 0):
            raise ValueError(f"crash_penalty must be a finite number >= 0, got {crash_penalty!r}")
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.sim.control_dt)}
        self._render_size = (int(width), int(height))
        self._camera = camera
        self._renderer = None

        self.observation_layout = ObservationLayout.with_task(self.task.observation_names)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(self.observation_layout.size,), dtype=np.float64)
        a = self.airframe
        self._action_low = np.array([a.thrust_min, -a.torque_max])
        self._action_high = np.array([a.thrust_max, a.torque_max])
        # float32 bounds rounded inwards, so that every action in the space is within the airframe's bounds
        low32 = self._action_low.astype(np.float32)
        high32 = self._action_high.astype(np.float32)
        low32 = np.where(low32 < self._action_low, np.nextafter(low32, np.float32(np.inf)), low32)
        high32 = np.where(high32 > self._action_high, np.nextafter(high32, np.float32(-np.inf)), high32)
        self.action_space = gym.spaces.Box(low32, high32, dtype=np.float32)
        self._thrust_bounds = (float(a.thrust_min), float(a.thrust_max))
        self._torque_max = float(a.torque_max)
        self._action_mid = 0.5 * (self._action_low + self._action_high)
        self._action_half = 0.5 * (self._action_high - self._action_low)
        # normalised action of the hover thrust (zero torque), the reference of the effort term
        self._hover_normalised = ((min(a.weight, a.thrust_max) - self._action_mid[0]) / self._action_half[0], 0.0)
        self._max_steps = int(math.ceil(self.task.duration / self.sim.control_dt - 1e-9))
        self._noise_rng = np.random.default_rng()
        self._steps = 0
        self._diverged = False
        self._last_obs: np.ndarray | None = None

    # --- properties ------------------------------------------------------------------------

    @property
    def dt(self) -> float:
        """Control period [s]."""
        return self.sim.control_dt

    @property
    def state(self) -> dict[str, float]:
        """True state by name: ``x, z, theta, vx, vz, q`` (SI, project frame)."""
        return self.sim.state

    @property
    def time(self) -> float:
        return self.sim.time

    # --- Gymnasium API ---------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        wind_seed, noise_seed = self.np_random.integers(0, 2**63 - 1, size=2)
        options = dict(options or {})
        unknown = set(options) - {"state"}
        if unknown:
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}; expected 'state'")
        state = self.task.sample_initial_state(self.np_random)
        if "state" in options:
            if not isinstance(options["state"], dict):
                raise ValueError(f"options['state'] must be a dict with some of {STATE_KEYS}, got {options['state']!r}")
            given = dict(options["state"])
            bad = set(given) - set(STATE_KEYS)
            if bad:
                raise ValueError(f"unknown state key(s) {sorted(bad)}; expected some of {STATE_KEYS}")
            state = {**self.task.default_state(), **{k: float(v) for k, v in given.items()}}
        self.sim.reset(state, np.random.default_rng(int(wind_seed)))
        self._noise_rng = np.random.default_rng(int(noise_seed))
        true_state = self.sim.state_tuple()
        self.task.reset(true_state)
        self._steps = 0
        self._diverged = False
        obs = self._observation(true_state)
        self._last_obs = obs
        return obs.copy(), self._info(true_state, (0.0, 0.0), (0.0, 0.0), False, {}, False, False)

    def step(self, action):
        if self._diverged:
            raise RuntimeError("the simulation diverged in the last step; call reset() before stepping again")
        thrust_cmd, torque_cmd = self._validate_action(action)
        thrust = min(max(thrust_cmd, self._thrust_bounds[0]), self._thrust_bounds[1])
        torque = min(max(torque_cmd, -self._torque_max), self._torque_max)
        clipped = thrust != thrust_cmd or torque != torque_cmd
        command, applied = (thrust_cmd, torque_cmd), (thrust, torque)

        ok = self.sim.step(thrust, torque)
        self._steps += 1
        state = self.sim.state_tuple()
        if not ok or not all(math.isfinite(v) for v in state):
            return self._diverged_step(command, applied, clipped)
        if hasattr(self.task, "advance"):
            self.task.advance(state)

        t = self.sim.time
        # a crash: ground contact, at any substep of this step, faster than the touch-down speed
        crashed = self.sim.contact_speed > self.airframe.touchdown_speed
        out_of_envelope = self._out_of_envelope(state)
        terminated = crashed or out_of_envelope
        truncated = (not terminated) and self._steps >= self._max_steps

        u0 = (thrust - self._action_mid[0]) / self._action_half[0] - self._hover_normalised[0]
        u1 = torque / self._action_half[1]
        terms = self.task.reward_terms(t, state, u0 * u0 + u1 * u1)
        terms["crash"] = -self.crash_penalty if terminated else 0.0
        reward = float(sum(terms.values()))
        obs = self._observation(state)
        self._last_obs = obs
        info = self._info(state, command, applied, clipped, terms, crashed, out_of_envelope)
        return obs.copy(), reward, terminated, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            from .render import OffscreenRenderer

            self._renderer = OffscreenRenderer(self.sim.model, *self._render_size, camera=self._camera)
        return self._renderer.render(self.sim.data)

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # --- helpers ---------------------------------------------------------------------------

    @staticmethod
    def _validate_action(action) -> tuple[float, float]:
        try:
            command = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"action must be numeric [thrust (N), torque (N·m)], got {action!r}") from None
        if command.shape != (2,):
            raise ValueError(f"action must have shape (2,) = [thrust (N), torque (N·m)], got shape {command.shape}")
        thrust, torque = command.tolist()
        if not (math.isfinite(thrust) and math.isfinite(torque)):
            raise ValueError(f"action must be finite [thrust (N), torque (N·m)], got {[thrust, torque]}")
        return thrust, torque

    def _measured_state(self, state):
        noise = self.sensor_noise
        if noise is None:
            return state
        n = self._noise_rng.standard_normal(6)
        x, z, th, vx, vz, q = state
        return (
            x + noise.position * n[0],
            z + noise.position * n[1],
            wrap_angle(th + noise.pitch * n[2]),
            vx + noise.velocity * n[3],
            vz + noise.velocity * n[4],
            q + noise.pitch_rate * n[5],
        )

    def _observation(self, state) -> np.ndarray:
        measured = self._measured_state(state)
        x, z, th, vx, vz, q = measured
        block = self.task.observation(self.sim.time, measured)
        return np.array([x, z, math.cos(th), math.sin(th), vx, vz, q, *block], dtype=np.float64)

    def _out_of_envelope(self, state) -> bool:
        e = self.envelope
        return (
            math.hypot(state[3], state[4]) > e.max_speed
            or state[1] > e.max_altitude
            or abs(state[5]) > e.max_pitch_rate
        )

    def _info(self, state, command, applied, clipped, terms, crashed, out_of_envelope) -> dict:
        t = self.sim.time
        wx, wz = self.sim.wind_velocity()
        info = {
            "time": t,
            "thrust_cmd": command[0],
            "torque_cmd": command[1],
            "thrust": applied[0],
            "torque": applied[1],
            "action_clipped": clipped,
            "wind": (wx, wz),
            "reward_terms": terms,
            "tracking_error": self.task.tracking_error(t, state),
            "crashed": crashed,
            "out_of_envelope": out_of_envelope,
            "diverged": False,
            "is_success": self.task.is_success(t, state),
        }
        surfaces = self.sim.surface_forces(count=1)
        if surfaces:
            wing = surfaces[0]
            info["alpha"] = wing.alpha
            info["airspeed"] = wing.airspeed
            info["lift"] = math.hypot(*wing.lift)
            info["drag"] = math.hypot(*wing.drag)
        else:
            vx, vz = state[3] - wx, state[4] - wz
            info["alpha"] = wrap_angle(state[2] - math.atan2(vz, vx)) if (vx or vz) else 0.0
            info["airspeed"] = math.hypot(vx, vz)
            info["lift"] = info["drag"] = 0.0
        return info

    def _diverged_step(self, command, applied, clipped):
        """The step in which the simulation diverged: last finite observation, every info key
        (physical quantities NaN), terminated with ``info["diverged"] = True``."""
        self._diverged = True
        obs = self._last_obs.copy()
        terms = {"crash": -self.crash_penalty}
        nan = math.nan
        info = {
            "time": self.sim.time,
            "thrust_cmd": command[0],
            "torque_cmd": command[1],
            "thrust": applied[0],
            "torque": applied[1],
            "action_clipped": clipped,
            "wind": (nan, nan),
            "reward_terms": terms,
            "tracking_error": nan,
            "crashed": False,
            "out_of_envelope": False,
            "diverged": True,
            "is_success": False,
            "alpha": nan,
            "airspeed": nan,
            "lift": nan,
            "drag": nan,
        }
        return obs, float(sum(terms.values())), True, False, info
