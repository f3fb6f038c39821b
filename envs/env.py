"""One Gymnasium environment = the simulator (:mod:`.sim`) + a task (:mod:`.tasks`).

Action (``Box``, float32, physical units, the airframe's bounds):

=====  ==================================  ==================  =========
index  action                              bounds              unit
=====  ==================================  ==================  =========
0      thrust along the nose               [T_min, T_max]      N
1      pitch torque, nose-up positive      [-τ_max, τ_max]     N·m
=====  ==================================  ==================  =========

Wrong shape, NaN or inf raise ``ValueError``, a non-numeric action ``TypeError``; finite values
outside the bounds are clipped and ``info["action_clipped"]`` says so. Observation:
:mod:`.layout` (state block) + the task block.

One ``step``: validate -> clip -> one ``mj_step`` of ``frame_skip`` substeps, the compiled
aerodynamics inside every integrator stage -> measured state (sensor noise) -> observation,
reward terms (their sum is the reward), termination (crash, flight envelope, divergence),
truncation at the task's duration.

``info`` keys (every step, also at reset):

==================  ====================================================================  ========
key                 meaning                                                               unit
==================  ====================================================================  ========
time                simulation time                                                       s
thrust_cmd          commanded thrust (before clipping)                                    N
torque_cmd          commanded pitch torque (before clipping)                              N·m
thrust, torque      applied thrust and torque                                             N, N·m
action_clipped      the command was outside the bounds                                    bool
wind                wind at the aircraft (wx, wz), world frame                            m/s
alpha               main wing's angle of attack                                           rad
airspeed            main wing's air-relative speed                                        m/s
lift, drag          main wing's lift and drag magnitudes                                  N
reward_terms        the named terms whose sum is the reward                               -
tracking_error      the task's scalar tracking error                                      task's
crashed             ground contact faster than the touch-down speed in this step          bool
out_of_envelope     left the flight envelope (speed, altitude, pitch rate, distance)     bool
diverged            the simulation diverged (physical quantities are then NaN)            bool
is_success          the task is achieved at this instant                                  bool
==================  ====================================================================  ========

(The ``pvtol`` airframe is Hauser's normalised PVTOL: its quantities are in normalised units.)
"""

from __future__ import annotations

import copy
import math
import numbers
import warnings
from typing import Any

import gymnasium as gym
import numpy as np

from tailsitter.envs.checks import positive_int, real
from tailsitter.envs.frames import wrap_angle
from tailsitter.envs.layout import ObservationLayout
from tailsitter.envs.physics.airframes import Airframe, FlightEnvelope, get_airframe
from tailsitter.envs.physics.ground import GroundClearance
from tailsitter.envs.physics.model import INTEGRATORS
from tailsitter.envs.physics.sim import STATE_KEYS, Simulator
from tailsitter.envs.physics.timing import control_and_physics_steps
from tailsitter.envs.sensors import SensorNoise, make_sensor_noise
from tailsitter.envs.tasks import make_task
from tailsitter.envs.wind import make_wind

DEFAULT_AIRFRAME = {"hover": "casau", "transition": "pucci", "recovery": "casau", "path_following": "pvtol"}
"""The airframe each task flies when ``airframe`` is not given (each paper's scenario)."""

def make_env(**kwargs) -> TailSitterEnv:
    """The entry point of the registered ids: a :class:`TailSitterEnv` built from ``kwargs``.

    A function rather than the class, so that ``gymnasium.make`` hands every argument to the
    env's own checks (``render_mode=1`` gets a clear ``ValueError``, ``render_mode="human"`` is
    refused instead of silently wrapped).
    """
    return TailSitterEnv(**kwargs)


class TailSitterEnv(gym.Env):
    """A planar tail-sitter flying one task. Create it with ``gymnasium.make``.

    Args:
        task: ``"hover"``, ``"transition"``, ``"recovery"`` or ``"path_following"`` (set by the id).
        airframe: preset name (``"pucci"``, ``"casau"``, ``"pvtol"``) or an :class:`Airframe`.
        wind: ``"default"`` (the task's: light Dryden turbulence for hover, calm otherwise),
            ``None``/``"calm"``, a preset name, a dict spec or a wind model (:mod:`.wind`).
        sensor_noise: ``None``, ``"casau"``, a dict or a :class:`SensorNoise`.
        control_dt: control period [s] (default 0.02 s).
        frame_skip: physics substeps per control step (``control_dt = frame_skip * physics_dt``);
            give it or ``control_dt``.
        physics_dt: MuJoCo timestep [s]; default: the largest step that divides the control period
            and is at most 5 ms for RK4 (2 ms for the others).
        integrator: ``"RK4"`` (default), ``"Euler"``, ``"implicitfast"`` or ``"implicit"``.
        turbulence: the sampled wind (Dryden) between control steps: ``"linear"`` (default) or ``"hold"``.
        render_mode: ``None`` or ``"rgb_array"`` (off-screen); width, height [pixels]; camera: a
            camera of the model (``"chase"``, ``"side"``).
        envelope: a :class:`FlightEnvelope` (default: the airframe's).
        crash_penalty: reward term added once when the episode terminates by a failure (>= 0).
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
        **task_options: Any,
    ):
        if task not in DEFAULT_AIRFRAME:
            raise ValueError(f"unknown task {task!r}; expected one of {sorted(DEFAULT_AIRFRAME)}")
        if render_mode is not None and render_mode != "rgb_array":
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if integrator not in INTEGRATORS:
            raise ValueError(f"unknown integrator {integrator!r}; expected one of {sorted(INTEGRATORS)}")
        control_dt, physics_dt = control_and_physics_steps(control_dt, physics_dt, frame_skip, integrator)
        self.airframe = get_airframe(airframe if airframe is not None else DEFAULT_AIRFRAME[task])
        self.task = make_task(task, self.airframe, **task_options)
        # a private copy: one wind model instance given to several envs (vector envs) must not be shared
        self.wind = copy.deepcopy(
            make_wind(self.task.default_wind if isinstance(wind, str) and wind == "default" else wind, dt=control_dt)
        )
        self.sensor_noise: SensorNoise | None = make_sensor_noise(sensor_noise)
        if envelope is not None and not isinstance(envelope, FlightEnvelope):
            raise ValueError(f"envelope must be a FlightEnvelope, got {envelope!r}")
        self.envelope = envelope or self.airframe.envelope
        self.crash_penalty = real("crash_penalty", crash_penalty)
        if not (math.isfinite(self.crash_penalty) and self.crash_penalty >= 0):
            raise ValueError(f"crash_penalty must be a finite number >= 0, got {crash_penalty!r}")
        self.sim = Simulator(self.airframe, self.wind, physics_dt, control_dt, integrator, turbulence)
        self._ground = GroundClearance(self.sim.model)
        self._ground.check_start_bounds(self.task.name, *self.task.start_bounds())
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.sim.control_dt)}
        self._render_size = (positive_int("width", width), positive_int("height", height))
        cameras = [self.sim.model.camera(i).name for i in range(self.sim.model.ncam)]
        if camera not in cameras:
            raise ValueError(f"unknown camera {camera!r}; this model has {cameras}")
        self._camera = camera
        self._renderer = None

        self.observation_layout = ObservationLayout.with_task(self.task.observation_names)
        size = self.observation_layout.size
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float64)
        a = self.airframe
        self._action_low = np.array([a.thrust_min, -a.torque_max])
        self._action_high = np.array([a.thrust_max, a.torque_max])
        # float32 bounds rounded inwards, so that every action in the space is within the airframe's bounds
        low32 = self._action_low.astype(np.float32)
        high32 = self._action_high.astype(np.float32)
        low32 = np.where(low32 < self._action_low, np.nextafter(low32, np.float32(np.inf)), low32)
        high32 = np.where(high32 > self._action_high, np.nextafter(high32, np.float32(-np.inf)), high32)
        self.action_space = gym.spaces.Box(low32, high32, dtype=np.float32)
        self._thrust_min, self._thrust_max = float(a.thrust_min), float(a.thrust_max)
        self._torque_max = float(a.torque_max)
        self._thrust_mid = 0.5 * (a.thrust_min + a.thrust_max)
        self._thrust_half = 0.5 * (a.thrust_max - a.thrust_min)
        # normalised thrust of hover (zero torque), the reference of the effort term
        self._hover_normalised = (min(a.weight, a.thrust_max) - self._thrust_mid) / self._thrust_half
        self._max_steps = int(math.ceil(self.task.duration / self.sim.control_dt - 1e-9))
        self._touchdown_speed = float(a.touchdown_speed)
        self._has_surfaces = bool(a.surfaces)
        self._noise_rng = np.random.default_rng()
        self._steps = 0
        self._terminated = False
        self._last_obs: list[float] | None = None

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
        """Simulation time [s]."""
        return self.sim.time

    # --- Gymnasium API ---------------------------------------------------------------------

    def _initial_state(self, options: dict | None) -> dict[str, float] | None:
        """The initial state given in ``options`` (checked), or None for the task's sampled one."""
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
        for key, value in given.items():
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise TypeError(f"options['state'][{key!r}] must be a real number, got {value!r}")
        return {**self.task.default_state(), **{k: float(v) for k, v in given.items()}}

    def _check_start(self, state: dict[str, float]) -> None:
        values = Simulator.check_state(state)
        x, z, theta, vx, vz, q = values
        if z < 0:
            raise ValueError(f"initial altitude z must be >= 0 m (the ground is z = 0), got {z!r}")
        if not self.envelope.contains(x, z, vx, vz, q):
            raise ValueError(f"initial state {dict(zip(STATE_KEYS, values))} is outside the flight envelope "
                             f"{self.envelope}")
        self._ground.check_start(z, theta)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        # everything is checked before anything changes: a failed reset leaves the env as it was
        given = self._initial_state(options)
        if given is not None:
            self._check_start(given)
        super().reset(seed=seed)
        wind_seed, noise_seed = self.np_random.integers(0, 2**63 - 1, size=2)
        state = given if given is not None else self.task.sample_initial_state(self.np_random)
        if given is None:
            self._check_start(state)
        self.sim.reset(state, np.random.default_rng(int(wind_seed)))
        self._noise_rng = np.random.default_rng(int(noise_seed))
        true_state = self.sim.state_tuple()
        self.task.reset(true_state)
        self._steps = 0
        self._terminated = False
        values = self._observation_values(true_state)
        if not math.isfinite(sum(values)):
            raise ValueError(f"the initial observation {values} is not finite at state {true_state}")
        self._last_obs = values
        return np.array(values), self._info(true_state, 0.0, 0.0, 0.0, 0.0, False, {}, False, False)

    def step(self, action):
        if self._last_obs is None:
            raise RuntimeError("call reset() before step()")
        if self._terminated:
            raise RuntimeError(
                "the episode has terminated (crash, flight envelope or divergence); call reset() before stepping again"
            )
        thrust_cmd, torque_cmd = self._validate_action(action)
        thrust = min(max(thrust_cmd, self._thrust_min), self._thrust_max)
        torque = min(max(torque_cmd, -self._torque_max), self._torque_max)
        clipped = thrust != thrust_cmd or torque != torque_cmd

        sim = self.sim
        ok = sim.step(thrust, torque)
        self._steps += 1
        state = sim.state_tuple()
        if not ok or not math.isfinite(sum(state)):
            return self._diverged_step(thrust_cmd, torque_cmd, thrust, torque, clipped, warn=ok)
        task = self.task
        task.advance(state)

        t = sim.data.time
        # a crash: ground contact, at any force evaluation of this step, faster than the touch-down speed
        crashed = sim.contact_speed > self._touchdown_speed
        out_of_envelope = not self.envelope.contains(state.x, state.z, state.vx, state.vz, state.q)
        terminated = crashed or out_of_envelope
        truncated = (not terminated) and self._steps >= self._max_steps

        terms = task.reward_terms(t, state, self.effort(thrust, torque, self._hover_normalised))
        terms["crash"] = -self.crash_penalty if terminated else 0.0
        values = self._observation_values(state)
        if not math.isfinite(sum(values)):
            return self._diverged_step(thrust_cmd, torque_cmd, thrust, torque, clipped, warn=True)
        self._terminated = terminated
        self._last_obs = values
        info = self._info(state, thrust_cmd, torque_cmd, thrust, torque, clipped, terms, crashed, out_of_envelope)
        return np.array(values), float(sum(terms.values())), terminated, truncated, info

    def effort(self, thrust, torque, hover_normalised):
        """The effort term's squared normalised action: thrust [N] as a deviation from hover thrust
        (``hover_normalised``, in the normalised units of the thrust range) and torque [N·m] over its
        bound; floats, or arrays of N aircraft (the vector env's, each with its own hover thrust)."""
        u0 = (thrust - self._thrust_mid) / self._thrust_half - hover_normalised
        u1 = torque / self._torque_max
        return u0 * u0 + u1 * u1

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            from tailsitter.envs.viewers.render import OffscreenRenderer

            self._renderer = OffscreenRenderer(self.sim.model, *self._render_size, camera=self._camera)
        return self._renderer.render(self.sim.data)

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state["_renderer"] = None  # a GL context cannot be copied; a copy renders with its own
        return state

    # --- helpers ---------------------------------------------------------------------------

    @staticmethod
    def _validate_action(action) -> tuple[float, float]:
        if isinstance(action, np.ndarray) and action.dtype.kind == "f" and action.shape == (2,):
            thrust, torque = action.tolist()  # the common case, fast
        else:
            try:
                command = np.asarray(action)
            except (TypeError, ValueError, OverflowError):
                raise TypeError(f"action must be 2 real numbers [thrust (N), torque (N·m)], got {action!r}") from None
            if command.dtype.kind not in "biuf" or command.dtype.kind == "b":
                raise TypeError(
                    f"action must be 2 real numbers [thrust (N), torque (N·m)], got {action!r} (dtype {command.dtype})"
                )
            if command.shape != (2,):
                raise ValueError(f"action must have shape (2,) = [thrust (N), torque (N·m)], got shape {command.shape}")
            thrust, torque = command.astype(np.float64).tolist()
        if not (math.isfinite(thrust) and math.isfinite(torque)):
            raise ValueError(f"action must be finite [thrust (N), torque (N·m)], got {[thrust, torque]}")
        return thrust, torque

    def _observation_values(self, state) -> list[float]:
        """The observation as a list of floats (measured state: sensor noise added)."""
        noise = self.sensor_noise
        measured = state if noise is None else noise.apply(state, self._noise_rng.standard_normal(6).tolist())
        x, z, th, vx, vz, q = measured
        return [x, z, math.cos(th), math.sin(th), vx, vz, q, *self.task.observation(self.sim.data.time, measured)]

    def _info(self, state, thrust_cmd, torque_cmd, thrust, torque, clipped, terms, crashed, out_of_envelope) -> dict:
        t = self.sim.data.time
        wind, alpha, airspeed, lift, drag = self.sim.outputs()
        if not self._has_surfaces:  # no surfaces: the CoM's α and airspeed
            vx, vz = state[3] - wind[0], state[4] - wind[1]
            airspeed = math.hypot(vx, vz)
            alpha = wrap_angle(state[2] - math.atan2(vz, vx)) if airspeed else 0.0
        return {
            "time": t,
            "thrust_cmd": thrust_cmd,
            "torque_cmd": torque_cmd,
            "thrust": thrust,
            "torque": torque,
            "action_clipped": clipped,
            "wind": wind,
            "reward_terms": terms,
            "tracking_error": self.task.tracking_error(t, state),
            "crashed": crashed,
            "out_of_envelope": out_of_envelope,
            "diverged": False,
            "is_success": self.task.is_success(t, state),
            "alpha": alpha,
            "airspeed": airspeed,
            "lift": lift,
            "drag": drag,
        }

    def _diverged_step(self, thrust_cmd, torque_cmd, thrust, torque, clipped, warn: bool):
        """The step in which the simulation diverged: last finite observation, every info key
        (physical quantities NaN), terminated with ``info["diverged"] = True``. (MuJoCo's own
        divergence warnings reach Python's ``warnings`` through the simulator; ``warn`` adds one
        for a non-finite state or observation that MuJoCo did not flag.)"""
        self._terminated = True
        if warn:
            warnings.warn(
                f"tailsitter: non-finite state or observation at t = {self.sim.time:.4f} s; "
                "the episode ends with info['diverged'] = True",
                RuntimeWarning,
                stacklevel=3,
            )
        obs = np.array(self._last_obs)
        terms = {"crash": -self.crash_penalty}
        nan = math.nan
        info = {
            "time": self.sim.time,
            "thrust_cmd": thrust_cmd,
            "torque_cmd": torque_cmd,
            "thrust": thrust,
            "torque": torque,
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
