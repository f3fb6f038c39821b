"""One Gymnasium environment = the simulator (:mod:`.sim`) + a task (:mod:`.tasks`).

Action (``Box``, float32, physical units, the airframe's bounds):

=====  ==================================  ==================  =========
index  action                              bounds              unit
=====  ==================================  ==================  =========
0      thrust along the nose               [T_min, T_max]      N
1      pitch torque, nose-up positive      [-τ_max, τ_max]     N·m
=====  ==================================  ==================  =========

With ``elevator="surface"`` action 1 is the elevator's deflection [rad], nose-up positive, within
±δ_max (:class:`~tailsitter.envs.physics.airframes.ElevatorSurface`); its moment comes from the
air (Casau (4)-(5)), and the ``torque`` keys of ``info`` hold that deflection.

Wrong shape, NaN or inf raise ``ValueError``, a non-numeric action ``TypeError``; finite values
outside the bounds are clipped and ``info["action_clipped"]`` says so. Observation:
:mod:`.layout` (state block) + the task block.

One ``step``: validate -> clip -> one ``mj_step`` of ``frame_skip`` substeps, the compiled
aerodynamics inside every integrator stage -> the task's episode memory -> termination (crash,
flight envelope, the task's own end, divergence) and reward terms (their sum is the reward) ->
measured state (sensor noise) -> observation, truncation at the task's duration. Everything
after the physics is :class:`tailsitter.envs.flight_rules.FlightRules`, the same code the vector
env runs on arrays.

``info`` keys (every step, also at reset):

==================  ====================================================================  ========
key                 meaning                                                               unit
==================  ====================================================================  ========
time                simulation time                                                       s
thrust_cmd          commanded thrust (before clipping)                                    N
torque_cmd          commanded pitch torque (before clipping)                              N·m
thrust, torque      the command within the bounds: the actuators' input                   N, N·m
thrust_actuator     thrust the actuator applies at the end of the step (lag, rate, delay)   N
torque_actuator     pitch torque the actuator applies at the end of the step              N·m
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
finished            the task ended the episode (not a failure: e.g. a landing settled)     bool
is_success          the task is achieved at this instant                                  bool
==================  ====================================================================  ========

(The ``pvtol`` airframe is Hauser's normalised PVTOL: its quantities are in normalised units.)
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import gymnasium as gym
import numpy as np

from tailsitter.envs.env_config import EnvConfig, make_env_config
from tailsitter.envs.flight_rules import FlightRules
from tailsitter.envs.frames import State
from tailsitter.envs.physics.sim import Simulator
from tailsitter.envs.randomization import randomization_rng
from tailsitter.envs.tasks.base import STATE_KEYS
from tailsitter.envs.xp import FLOATS


def _restored(saved: tuple) -> np.random.Generator:
    """A generator put back to the state it had (``(generator, bit-generator state)``)."""
    rng, state = saved
    rng.bit_generator.state = state
    return rng


def make_env(**kwargs) -> TailSitterEnv:
    """The entry point of the registered ids: a :class:`TailSitterEnv` built from ``kwargs``.

    A function rather than the class, so that ``gymnasium.make`` hands every argument to the
    env's own checks (``render_mode=1`` gets a clear ``ValueError``, an unsupported render mode
    is refused instead of silently wrapped).
    """
    return TailSitterEnv(**kwargs)


class TailSitterEnv(gym.Env):
    """A planar tail-sitter flying one task. Create it with ``gymnasium.make``.

    Args:
        task: a registered task's name, alias or id, or a :class:`~tailsitter.envs.tasks.Task`
            subclass (set by the id).
        airframe: preset name (``"pucci"``, ``"casau"``, ``"pvtol"``) or an :class:`Airframe`;
            default: the task's.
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
        render_mode: ``None``, ``"rgb_array"`` (off-screen frames from ``render()``; width, height
            [pixels]; camera: a camera of the model, ``"chase"``, ``"side"``) or ``"human"``
            (MuJoCo's viewer window, drawn at every reset and step, at real time:
            :mod:`tailsitter.envs.viewers.live`; needs a display).
        envelope: a :class:`FlightEnvelope` (default: the airframe's).
        crash_penalty: reward term added once when the episode terminates by a failure (>= 0).
        randomization: per-aircraft draws at each reset (:mod:`.randomization`), exactly as
            sub-env i of the vector env seeded s + i draws them when this env is seeded s + i.
        action_space: ``"physical"`` (default: [thrust N, torque N·m], the airframe's bounds) or
            ``"normalized"`` (a [-1, 1]² box, 0 = hover thrust and no torque; ``info`` keeps the
            physical command and applied values).
        actuators: ``None`` (the airframe's: ideal for every preset), ``"ideal"``, ``"typical"``
            (the preset's typical lag and rate limits), a dict or an
            :class:`~tailsitter.envs.physics.actuators.Actuators` (:mod:`.physics.actuators`).
        elevator: ``None`` (the airframe's: a torque for every preset), ``"torque"``, ``"surface"``
            (the preset's elevator on its stabiliser: the pitch action is its deflection [rad]) or an
            :class:`~tailsitter.envs.physics.airframes.ElevatorSurface`.
        **task_options: fields of the task's config dataclass (e.g. ``target_speed``, ``path``).
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 50}

    def __init__(self, task: Any = "hover", **kwargs: Any):
        self._setup(make_env_config(task=task, render_modes=tuple(self.metadata["render_modes"]), **kwargs))

    @classmethod
    def from_config(cls, config: EnvConfig) -> TailSitterEnv:
        """An env from a checked :class:`~tailsitter.envs.env_config.EnvConfig`."""
        env = cls.__new__(cls)
        env._setup(config)
        return env

    def _setup(self, config: EnvConfig) -> None:
        self.config = config
        self.task = config.task
        self.airframe = config.airframe
        self.wind = config.wind
        self.sensor_noise = config.sensor_noise
        self.envelope = config.envelope
        self.crash_penalty = config.crash_penalty
        self.randomization = config.randomization
        self.rules = FlightRules(config)
        self.sim = Simulator(config.airframe, config.wind, config.physics_dt, config.control_dt, config.integrator,
                             config.turbulence)
        self.render_mode = config.render_mode
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.sim.control_dt)}
        self.observation_layout = config.observation_layout
        self.observation_space = config.observation_space
        self.action_space = config.action_space
        self._renderer = None
        self._live = None  # the window of render_mode="human", opened at the first reset
        self._hover_normalised = self.rules.hover_normalised(FLOATS, config.airframe.mass)
        self._noise_rng = np.random.default_rng()
        self._random_rng: np.random.Generator | None = None
        self._randomized = config.randomization.active
        self._episode: dict[str, Any] = {}
        self._start: State | None = None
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

    @property
    def episode(self) -> dict[str, float]:
        """The task's memory of this episode (e.g. ``z_ref`` for Transition; a copy)."""
        return dict(self._episode)

    @property
    def start_state(self) -> State | None:
        """The true state this episode started from (None before the first reset)."""
        return self._start

    def reference_geometry(self):
        """What the viewers draw for this episode (:class:`~tailsitter.envs.tasks.ReferenceGeometry`)."""
        return self.task.reference_geometry(self._start, self._episode, self.dt)

    def reference_values(self) -> dict[str, float]:
        """The task's references of state variables now, by name (what the viewers plot); before
        the first reset, those of an episode from the task's default start (the same names)."""
        if self._start is None:
            default = self.task.default_state()
            return self.task.reference_values(0.0, self.task.start_episode(FLOATS, State(**default)))
        return self.task.reference_values(self.sim.time, self._episode)

    # --- Gymnasium API ---------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        # everything is checked before anything changes: a failed reset leaves the env as it was
        config = self.config
        given = config.initial_state(options)
        saved = [None if g is None else (g, g.bit_generator.state) for g in (self._np_random, self._random_rng)]
        super().reset(seed=seed)
        try:
            if seed is not None or self._random_rng is None:
                self._random_rng = randomization_rng(seed)
            wind_seed, noise_seed = self.np_random.integers(0, 2**63 - 1, size=2)
            state = dict(given) if given is not None else self.task.sample_initial_state(self.np_random)
            drawn = self.randomization.draw(self._random_rng) if self._randomized else None
            if drawn is not None:  # the start offsets, as sub-env i of the vector env adds them
                for key in STATE_KEYS:
                    state[key] = float(state[key]) + drawn[f"start_{key}"]
            if given is None or drawn is not None:
                config.check_start(state)
        except Exception:
            self._np_random, self._random_rng = (None if g is None else _restored(g) for g in saved)
            raise
        sim, af = self.sim, self.airframe
        if drawn is not None:
            mass = af.mass * drawn["mass"]
            sim.vary(mass, af.inertia_yy * drawn["inertia"], drawn["aero_scale"], (drawn["wind_x"], drawn["wind_z"]),
                     self.randomization.actuators(af.actuators, drawn))
            self._hover_normalised = self.rules.hover_normalised(FLOATS, mass)
        sim.reset(state, np.random.default_rng(int(wind_seed)))
        self._noise_rng = np.random.default_rng(int(noise_seed))
        s = sim.state_tuple()
        self._start = s
        self._episode = self.task.start_episode(FLOATS, s)
        self._steps = 0
        self._terminated = False
        values = self.rules.observation(FLOATS, 0.0, self._measure(s), self._episode)
        if not math.isfinite(sum(values)):
            raise ValueError(f"the initial observation {values} is not finite at state {s}")
        self._last_obs = values
        zero = (0.0, 0.0)
        info = self.rules.info(FLOATS, sim.data.time, s, self._episode, zero, zero, False, self._outputs(),
                               self.rules.at_reset(False), sim.actuator_outputs())
        if drawn is not None:
            info["randomization"] = dict(drawn)
        if self.render_mode == "human":
            self._show(reset=True)
        return np.array(values), info

    def step(self, action):
        if self._last_obs is None:
            raise RuntimeError("call reset() before step()")
        if self._terminated:
            raise RuntimeError("the episode has terminated (crash, flight envelope, divergence or the task's end); "
                               "call reset() before stepping again")
        rules, sim, task = self.rules, self.sim, self.task
        command = self._validate_action(action)
        if rules.normalized:
            command = rules.command(FLOATS, *command)
        thrust, torque, clipped = rules.clip(FLOATS, *command)
        ok = sim.step(thrust, torque)
        self._steps += 1
        s = sim.state_tuple()
        finite = ok  # Simulator.step checked the state (finite, within 1e10)
        if not finite:
            s = self._start  # finite numbers for the task; the episode ends as diverged
        t = sim.data.time
        ep = self._episode
        if rules.updates_episode:
            ep = self._episode = task.update_episode(FLOATS, t, s, ep)
        outcome = rules.judge(FLOATS, t, s, ep, sim.contact_speed, thrust, torque, self._hover_normalised)
        values = rules.observation(FLOATS, t, s if self.sensor_noise is None else self._measure(s), ep)
        wx, wz, _, _, _, alpha, speed, lx, lz, dx, dz = sim.raw_outputs()
        info = rules.info(FLOATS, t, s, ep, command, (thrust, torque), clipped,
                          (wx, wz, alpha, speed, lx, lz, dx, dz), outcome, sim.actuator_outputs())
        if finite and math.isfinite(sum(values)):
            terminated = outcome.terminated
            self._last_obs = values
        else:
            if ok:  # MuJoCo's own divergence warning reached Python's warnings already
                warnings.warn(f"tailsitter: non-finite state or observation at t = {t:.4f} s; the episode ends "
                              "with info['diverged'] = True", RuntimeWarning, stacklevel=2)
            rules.mark_diverged(FLOATS, info, True)
            terminated = True
        self._terminated = terminated
        truncated = (not terminated) and self._steps >= self.config.max_steps
        if self._live is not None:
            self._live.on_step()
        return np.array(self._last_obs), float(sum(info["reward_terms"].values())), terminated, truncated, info

    def render(self):
        """``rgb_array``: the frame of the current instant (height, width, 3) uint8; ``human``: the
        window is drawn at every reset and step already (this draws it again), returns None."""
        if self.render_mode == "human":
            if self._live is not None:
                self._live.show()
            return None
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            from tailsitter.envs.viewers.render import OffscreenRenderer

            self._renderer = OffscreenRenderer(self.sim.model, self.config.width, self.config.height,
                                               camera=self.config.camera)
        return self._renderer.render(self.sim.data)

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._live is not None:
            self._live.close()
            self._live = None

    def _show(self, reset: bool) -> None:
        """render_mode="human": the window (opened at the first reset) shows this reset or step."""
        if self._live is None:
            from tailsitter.envs.viewers.live import LiveViewer

            self._live = LiveViewer(self)
        if reset:
            self._live.on_reset()
        else:
            self._live.on_step()

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state["_renderer"] = None  # a GL context cannot be copied; a copy renders with its own
        state["_live"] = None  # nor a window: a copy opens its own
        return state

    # --- helpers ---------------------------------------------------------------------------

    def _measure(self, s: State) -> State:
        """The measured state: sensor noise from 6 normals of the episode's noise generator."""
        if self.sensor_noise is None:
            return s
        return self.rules.measure(FLOATS, s, self._noise_rng.standard_normal(6).tolist())

    def _outputs(self) -> tuple[float, ...]:
        """The plugin's outputs now: wind (x, z), the main wing's alpha, airspeed, lift (x, z), drag (x, z)."""
        wx, wz, _, _, _, alpha, speed, lx, lz, dx, dz = self.sim.raw_outputs()
        return wx, wz, alpha, speed, lx, lz, dx, dz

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
