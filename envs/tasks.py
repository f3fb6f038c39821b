"""Tasks: reference, observation of the errors, reward terms, success and task-specific limits.

A task never touches MuJoCo. It sees the state as a tuple ``(x, z, theta, vx, vz, q)`` (SI,
project frame, :mod:`tailsitter.envs.frames`) and the normalised action. The same aircraft and
simulator serve every task; :class:`tailsitter.envs.env.TailSitterEnv` combines them.

Reward: every task returns named terms whose sum is the reward (``info["reward_terms"]``):
``alive`` (+1 per step while flying), minus weighted tracking errors, minus control effort
``w_effort · |a - a_hover|²`` with ``a`` the action scaled to [-1, 1] by the airframe's bounds.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field, fields, replace

import numpy as np

from .airframes import Airframe
from .checks import finite
from .frames import HOVER_PITCH, wrap_angle

State = tuple[float, float, float, float, float, float]


def _check_config(config, noise_keys: tuple[str, ...]) -> None:
    """Types and values of a task config: numbers are finite reals, ``weights`` a :class:`RewardWeights`."""
    name = type(config).__name__
    for f in fields(config):
        value = getattr(config, f.name)
        if isinstance(f.default, (int, float)) and not isinstance(f.default, bool):
            finite(f"{name}.{f.name}", value)  # TypeError / ValueError naming the field
        elif f.default is None and value is not None and f.name not in ("target", "start"):
            finite(f"{name}.{f.name}", value)
        if isinstance(value, float | int) and not isinstance(value, bool) and not math.isfinite(value):
            raise ValueError(f"{name}.{f.name} must be finite, got {value}")
    weights = getattr(config, "weights", RewardWeights())
    if not isinstance(weights, RewardWeights):
        raise ValueError(f"{name}.weights must be a RewardWeights, got {weights!r}")
    target = getattr(config, "target", None)
    if target is not None:
        if isinstance(target, (str, bytes)) or not hasattr(target, "__len__") or len(target) != 2:
            raise ValueError(f"{name}.target must be None or (x, z) in m, got {target!r}")
        for v in target:
            finite(f"{name}.target", v, "m")
    if getattr(config, "duration", 1.0) is not None and not getattr(config, "duration", 1.0) > 0:
        raise ValueError(f"{name}.duration must be a positive number of seconds, got {config.duration}")
    if getattr(config, "altitude", 0.0) is not None and getattr(config, "altitude", 0.0) < 0:
        raise ValueError(f"{name}.altitude must be >= 0 m (the ground is z = 0), got {config.altitude}")
    noise = getattr(config, "reset_noise", {})
    if not isinstance(noise, dict):
        raise ValueError(f"{name}.reset_noise must be a dict of uniform half-widths, got {noise!r}")
    for key, scale in noise.items():
        if key not in noise_keys:
            raise ValueError(f"{name}.reset_noise: unknown key {key!r}; expected some of {noise_keys}")
        if not (math.isfinite(scale) and scale >= 0):
            raise ValueError(f"{name}.reset_noise[{key!r}] must be a finite half-width >= 0, got {scale}")


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the reward terms (per control step)."""

    alive: float = 1.0
    position: float = 0.1  # per m
    velocity: float = 0.1  # per m/s
    attitude: float = 0.5  # per rad
    effort: float = 0.05  # per squared normalised action

    def __post_init__(self) -> None:
        for f in fields(self):
            finite(f"RewardWeights.{f.name}", getattr(self, f.name))


class Task(ABC):
    """Reference, observation block, reward, success for one flight task."""

    name: str
    observation_names: tuple[str, ...]
    default_wind: object = None
    """Wind spec used when the env is made without ``wind`` (see :func:`tailsitter.envs.wind.make_wind`)."""
    reset_noise_keys: tuple[str, ...] = ("x", "z", "theta", "vx", "vz", "q")
    """Keys the config's ``reset_noise`` may have (uniform half-widths, SI)."""

    def __init__(self, airframe: Airframe, config):
        _check_config(config, self.reset_noise_keys)
        self.airframe = airframe
        self.config = config

    @property
    def duration(self) -> float:
        """Episode length [s] (the env's time limit)."""
        return self.config.duration

    @abstractmethod
    def default_state(self) -> dict[str, float]:
        """The nominal initial state."""

    def sample_initial_state(self, rng: np.random.Generator) -> dict[str, float]:
        """Default state plus the task's uniform reset noise."""
        state = self.default_state()
        for key, scale in self.config.reset_noise.items():
            state[key] += float(rng.uniform(-scale, scale))
        return state

    def reset(self, state: State) -> None:
        """Called once the initial state is set. The default implementation is a no-op."""

    def advance(self, state: State) -> None:
        """Called once after every control step with the true state. The default implementation is a no-op."""

    @abstractmethod
    def observation(self, t: float, state: State) -> list[float]:
        """The task block of the observation (same order as ``observation_names``)."""

    @abstractmethod
    def tracking_error(self, t: float, state: State) -> float:
        """A scalar, SI, task-specific tracking error (for info and benchmarks)."""

    @abstractmethod
    def reward_terms(self, t: float, state: State, effort: float) -> dict[str, float]:
        """Named reward terms; ``effort`` is |a - a_hover|² of the normalised action."""

    @abstractmethod
    def is_success(self, t: float, state: State) -> bool:
        """Whether the task is achieved at this instant."""


# --- Hover -----------------------------------------------------------------------------------


@dataclass(frozen=True)
class HoverConfig:
    """Hold a hover point. ``target`` (x, z) [m] defaults to ``(0, altitude)``; the initial state
    is that point, hovering, plus uniform ``reset_noise``.

    Success: within ``success_radius`` [m] of the target, pitch within ``success_pitch`` [rad]
    of vertical and speed below ``success_speed`` [m/s].
    """

    altitude: float = 20.0
    target: tuple[float, float] | None = None
    duration: float = 10.0
    reset_noise: dict = field(default_factory=lambda: {"x": 1.0, "z": 1.0, "theta": 0.15, "vx": 0.5, "vz": 0.5, "q": 0.2})
    success_radius: float = 0.5
    success_pitch: float = math.radians(10.0)
    success_speed: float = 0.5
    weights: RewardWeights = RewardWeights()


class HoverTask(Task):
    """``TailSitter/Hover-v0``: hold a hover point under disturbances.

    Task block: ``x_error, z_error, theta_error`` = x - x_ref [m], z - z_ref [m], wrap(θ - π/2) [rad].
    """

    name = "hover"
    observation_names = ("x_error", "z_error", "theta_error")
    # "under disturbances": light MIL-F-8785C turbulence at 20 m (σ_u ≈ 1.4 m/s, σ_w ≈ 0.8 m/s)
    default_wind = {"type": "dryden", "altitude": 20.0, "w20": "light", "airspeed": 5.0}

    def __init__(self, airframe: Airframe, config: HoverConfig | None = None):
        super().__init__(airframe, config or HoverConfig())
        self.target = (0.0, self.config.altitude)

    def default_state(self):
        target = self.config.target or (0.0, self.config.altitude)
        return {"x": target[0], "z": target[1], "theta": HOVER_PITCH, "vx": 0.0, "vz": 0.0, "q": 0.0}

    def reset(self, state):
        # the nominal hover point: the reset noise displaces the start from it
        self.target = self.config.target or (0.0, self.config.altitude)

    def observation(self, t, state):
        return [state[0] - self.target[0], state[1] - self.target[1], wrap_angle(state[2] - HOVER_PITCH)]

    def tracking_error(self, t, state):
        return math.hypot(state[0] - self.target[0], state[1] - self.target[1])

    def reward_terms(self, t, state, effort):
        w = self.config.weights
        return {
            "alive": w.alive,
            "position": -w.position * self.tracking_error(t, state),
            "velocity": -w.velocity * math.hypot(state[3], state[4]),
            "attitude": -w.attitude * abs(wrap_angle(state[2] - HOVER_PITCH)),
            "effort": -w.effort * effort,
        }

    def is_success(self, t, state):
        c = self.config
        return (
            self.tracking_error(t, state) < c.success_radius
            and abs(wrap_angle(state[2] - HOVER_PITCH)) < c.success_pitch
            and math.hypot(state[3], state[4]) < c.success_speed
        )


# --- Transition ------------------------------------------------------------------------------


_TRANSITION_DEFAULTS = {
    # Pucci Section V-A (35): a horizontal ramp of 2 m/s² to 20 m/s, then cruise.
    "pucci": {"target_speed": 20.0, "ramp_acceleration": 2.0, "duration": 20.0, "altitude": 100.0},
    # Casau: to the level trim speed of our casau model at θ = 10° (13.2 m/s: u = 13.02, w = 2.30).
    "casau": {"target_speed": 13.2, "ramp_acceleration": 3.0, "duration": 15.0, "altitude": 50.0},
}


@dataclass(frozen=True)
class TransitionConfig:
    """Hover to level flight: vx_ref = min(a t, V), vz_ref = 0, z_ref = initial altitude.

    ``None`` fields take the airframe's defaults (Pucci Section V for ``pucci``). Success: after
    the ramp, speed error below ``success_speed_error`` [m/s], altitude error below
    ``success_altitude_error`` [m] and pitch within ``wingborne_pitch`` [rad] of level.
    """

    target_speed: float | None = None
    ramp_acceleration: float | None = None
    duration: float | None = None
    altitude: float | None = None
    reset_noise: dict = field(default_factory=lambda: {"theta": 0.05, "vx": 0.2, "vz": 0.2, "q": 0.05})
    success_speed_error: float = 1.0
    success_altitude_error: float = 5.0
    wingborne_pitch: float = math.radians(30.0)
    weights: RewardWeights = RewardWeights(position=0.02, velocity=0.2)


class TransitionTask(Task):
    """``TailSitter/Transition-v0``: from hover to wing-borne flight at a target speed, holding altitude.

    Task block: ``vx_error, vz_error, z_error, ax_ref, az_ref`` = v - v_ref [m/s],
    z - z_ref [m], reference acceleration [m/s²].
    """

    name = "transition"
    observation_names = ("vx_error", "vz_error", "z_error", "ax_ref", "az_ref")

    def __init__(self, airframe: Airframe, config: TransitionConfig | None = None):
        config = config or TransitionConfig()
        if not airframe.surfaces:
            raise ValueError(
                f"the transition task needs an airframe with lifting surfaces; {airframe.name!r} has none"
            )
        defaults = _TRANSITION_DEFAULTS.get(airframe.name, _TRANSITION_DEFAULTS["casau"])
        values = {k: (getattr(config, k) if getattr(config, k) is not None else v) for k, v in defaults.items()}
        for key in ("target_speed", "ramp_acceleration", "duration"):
            if not values[key] > 0:
                raise ValueError(f"TransitionConfig.{key} must be positive, got {values[key]}")
        config = TransitionConfig(**{**{f.name: getattr(config, f.name) for f in fields(config)}, **values})
        super().__init__(airframe, config)
        self.z_ref = config.altitude
        self.ramp_end = config.target_speed / config.ramp_acceleration

    def default_state(self):
        return {"x": 0.0, "z": self.config.altitude, "theta": HOVER_PITCH, "vx": 0.0, "vz": 0.0, "q": 0.0}

    def reset(self, state):
        self.z_ref = state[1]

    def reference(self, t: float) -> tuple[float, float, float, float]:
        """(vx_ref, vz_ref, ax_ref, az_ref) at time t [s]."""
        c = self.config
        if t < self.ramp_end:
            return c.ramp_acceleration * t, 0.0, c.ramp_acceleration, 0.0
        return c.target_speed, 0.0, 0.0, 0.0

    def observation(self, t, state):
        vx_ref, vz_ref, ax_ref, az_ref = self.reference(t)
        return [state[3] - vx_ref, state[4] - vz_ref, state[1] - self.z_ref, ax_ref, az_ref]

    def tracking_error(self, t, state):
        vx_ref, vz_ref, _, _ = self.reference(t)
        return math.hypot(state[3] - vx_ref, state[4] - vz_ref)

    def reward_terms(self, t, state, effort):
        w = self.config.weights
        return {
            "alive": w.alive,
            "velocity": -w.velocity * self.tracking_error(t, state),
            "position": -w.position * abs(state[1] - self.z_ref),
            "effort": -w.effort * effort,
        }

    def is_success(self, t, state):
        c = self.config
        return (
            t >= self.ramp_end
            and self.tracking_error(t, state) < c.success_speed_error
            and abs(state[1] - self.z_ref) < c.success_altitude_error
            and abs(wrap_angle(state[2])) < c.wingborne_pitch
        )


# --- Recovery --------------------------------------------------------------------------------


@dataclass(frozen=True)
class RecoveryConfig:
    """From an arbitrary attitude and velocity back to hover (Casau run 1 starts at θ = -3π/4).

    The initial pitch is uniform on [-π, π), the velocity components uniform within
    ``max_initial_speed`` [m/s], the pitch rate within ``max_initial_rate`` [rad/s]. Success:
    pitch within ``success_pitch`` of vertical, speed below ``success_speed``, |q| below ``success_rate``.
    """

    altitude: float = 80.0
    duration: float = 30.0
    max_initial_speed: float = 5.0
    max_initial_rate: float = 1.0
    success_pitch: float = math.radians(10.0)
    success_speed: float = 1.0
    success_rate: float = 0.5
    weights: RewardWeights = RewardWeights(position=0.0, velocity=0.2, attitude=1.0)


class RecoveryTask(Task):
    """``TailSitter/Recovery-v0``: back to hover from any attitude and velocity.

    Task block: ``theta_error, vx_error, vz_error`` = wrap(θ - π/2) [rad], vx [m/s], vz [m/s].
    """

    name = "recovery"
    observation_names = ("theta_error", "vx_error", "vz_error")

    def __init__(self, airframe: Airframe, config: RecoveryConfig | None = None):
        super().__init__(airframe, config or RecoveryConfig())

    def default_state(self):
        return {"x": 0.0, "z": self.config.altitude, "theta": -3 * math.pi / 4, "vx": 0.0, "vz": 0.0, "q": 0.0}

    def sample_initial_state(self, rng):
        c = self.config
        state = self.default_state()
        state["theta"] = float(rng.uniform(-math.pi, math.pi))
        state["vx"] = float(rng.uniform(-c.max_initial_speed, c.max_initial_speed))
        state["vz"] = float(rng.uniform(-c.max_initial_speed, c.max_initial_speed))
        state["q"] = float(rng.uniform(-c.max_initial_rate, c.max_initial_rate))
        return state

    def observation(self, t, state):
        return [wrap_angle(state[2] - HOVER_PITCH), state[3], state[4]]

    def tracking_error(self, t, state):
        return math.hypot(state[3], state[4])

    def reward_terms(self, t, state, effort):
        w = self.config.weights
        return {
            "alive": w.alive,
            "velocity": -w.velocity * self.tracking_error(t, state),
            "attitude": -w.attitude * abs(wrap_angle(state[2] - HOVER_PITCH)),
            "effort": -w.effort * effort,
        }

    def is_success(self, t, state):
        c = self.config
        return (
            abs(wrap_angle(state[2] - HOVER_PITCH)) < c.success_pitch
            and math.hypot(state[3], state[4]) < c.success_speed
            and abs(state[5]) < c.success_rate
        )


# --- Path following --------------------------------------------------------------------------


@dataclass(frozen=True)
class PathFollowingConfig:
    """Follow a closed planar path (Consolini et al.): ``circle``, ``spline`` or ``cassini``.

    The path is centred at ``(0, altitude)``. The aircraft starts at the path point
    ``start_progress`` (fraction of the length; None: the path's θ0, its lowest point on the
    symmetry axis), offset along the normal by ``start_offset`` [m] (positive: left of travel,
    i.e. inside these counter-clockwise paths), and

    - ``start="manifold"`` (default when the airframe has Hauser's torque-force coupling, i.e.
      the PVTOL): flying on the roll-dynamics manifold with the energy ``start_energy_margin``
      above the separatrix (:func:`tailsitter.envs.roll_manifold.manifold_start_state`), the
      paper's setting, from which the whole path can be traversed;
    - ``start="rest"``: hovering at rest (below the separatrix: Consolini's controller then
      oscillates about the lowest point instead of traversing, Remark 3.11).

    Success: within ``success_distance`` of the path after one full lap.
    """

    path: str = "circle"
    altitude: float = 10.0
    duration: float = 40.0
    start: str | None = None
    start_progress: float | None = None
    start_offset: float = -0.05
    start_energy_margin: float = 0.1
    reset_noise: dict = field(default_factory=lambda: {"offset": 0.02})
    success_distance: float = 0.1
    weights: RewardWeights = RewardWeights(position=1.0, velocity=0.2)
    progress_weight: float = 0.1  # per m/s of speed along the path (either direction)
    progress_speed_cap: float = 2.0  # [m/s] speed beyond which progress earns no more reward


class PathFollowingTask(Task):
    """``TailSitter/PathFollowing-v0``: follow a closed path, traversing it.

    Task block: ``path_distance`` (signed distance to the closest point, positive to the left
    of travel) [m], ``path_distance_rate`` [m/s], ``path_progress`` (arc length / length, in
    [0, 1)), ``path_speed`` (ds/dt) [m/s], ``path_tangent_cos``, ``path_tangent_sin`` (unit
    tangent at the closest point).
    """

    name = "path_following"
    reset_noise_keys = ("offset",)
    observation_names = (
        "path_distance",
        "path_distance_rate",
        "path_progress",
        "path_speed",
        "path_tangent_cos",
        "path_tangent_sin",
    )

    def __init__(self, airframe: Airframe, config: PathFollowingConfig | None = None):
        from .paths import make_path

        config = config or PathFollowingConfig()
        start = config.start or ("manifold" if airframe.torque_force_coupling > 0 else "rest")
        if start not in ("manifold", "rest"):
            raise ValueError(f"PathFollowingConfig.start must be 'manifold' or 'rest', got {config.start!r}")
        if start == "manifold" and not airframe.torque_force_coupling > 0:
            raise ValueError(
                f"start='manifold' needs Hauser's torque-force coupling (airframe 'pvtol'); {airframe.name!r} has none"
            )
        super().__init__(airframe, replace(config, start=start))
        self.path = make_path(self.config.path)
        self.origin = (0.0, self.config.altitude)
        self._manifold = None
        if start == "manifold":
            from .roll_manifold import RollDynamicsManifold

            mu_over_eps = (1.0 / airframe.inertia_yy) / (airframe.torque_force_coupling / airframe.mass)
            self._manifold = RollDynamicsManifold(self.path, mu_over_eps, airframe.gravity)
        self._s_guess: float | None = None
        self._laps = 0.0
        self._last_s: float | None = None
        self._projection = None
        self._projected_state = None

    def default_state(self):
        return self._start_state(self.config.start_offset)

    def _start_state(self, offset: float) -> dict[str, float]:
        c = self.config
        s0 = self.path.theta0 if c.start_progress is None else c.start_progress * self.path.length
        if self._manifold is not None:
            from .roll_manifold import manifold_start_state

            return manifold_start_state(self._manifold, s0, offset, c.start_energy_margin, self.origin)
        px, pz = self.path.point(s0)
        nx, nz = self.path.normal(s0)
        return {
            "x": self.origin[0] + px + offset * nx,
            "z": self.origin[1] + pz + offset * nz,
            "theta": HOVER_PITCH,
            "vx": 0.0,
            "vz": 0.0,
            "q": 0.0,
        }

    def sample_initial_state(self, rng):
        scale = self.config.reset_noise.get("offset", 0.0)
        return self._start_state(self.config.start_offset + float(rng.uniform(-scale, scale)))

    def reset(self, state):
        self._s_guess = None
        self._last_s = None
        self._laps = 0.0
        self._projection = None
        self._project(state)

    def _project(self, state: State):
        p = self.path.project(state[0] - self.origin[0], state[1] - self.origin[1], self._s_guess)
        self._s_guess = p.s
        if self._last_s is not None:
            ds = p.s - self._last_s
            half = 0.5 * self.path.length
            ds = (ds + half) % self.path.length - half
            self._laps += ds / self.path.length
        self._last_s = p.s
        self._projection = p
        self._projected_state = state
        return p

    def observation(self, t, state):
        p = self._projection
        if state is not self._projected_state:  # a measured (noisy) state: project its own position
            p = self.path.project(state[0] - self.origin[0], state[1] - self.origin[1], p.s)
        tx, tz = p.tangent
        nx, nz = p.normal
        vx, vz = state[3], state[4]
        # ds/dt of the closest point: v·t / (1 - κ d) (Frenet frame, d positive to the left).
        denom = 1.0 - p.curvature * p.signed_distance
        path_speed = (vx * tx + vz * tz) / denom if abs(denom) > 1e-9 else 0.0
        return [p.signed_distance, vx * nx + vz * nz, p.s / self.path.length, path_speed, tx, tz]

    def advance(self, state: State) -> None:
        """Update the projection after a step (called once per control step)."""
        self._project(state)

    @property
    def laps(self) -> float:
        """Signed number of laps travelled since reset."""
        return self._laps

    def tracking_error(self, t, state):
        return abs(self._projection.signed_distance)

    def reward_terms(self, t, state, effort):
        w = self.config.weights
        obs = self.observation(t, state)
        return {
            "alive": w.alive,
            "position": -w.position * abs(obs[0]),
            "velocity": -w.velocity * abs(obs[1]),
            "progress": self.config.progress_weight * min(abs(obs[3]), self.config.progress_speed_cap),
            "effort": -w.effort * effort,
        }

    def is_success(self, t, state):
        return abs(self._laps) >= 1.0 and self.tracking_error(t, state) < self.config.success_distance


TASKS = {"hover": (HoverTask, HoverConfig), "transition": (TransitionTask, TransitionConfig),
         "recovery": (RecoveryTask, RecoveryConfig), "path_following": (PathFollowingTask, PathFollowingConfig)}


def make_task(name: str, airframe: Airframe, **kwargs) -> Task:
    """Build a task by name with config fields as keyword arguments."""
    try:
        task_cls, config_cls = TASKS[name]
    except KeyError:
        raise ValueError(f"unknown task {name!r}; expected one of {sorted(TASKS)}") from None
    known = {f.name for f in fields(config_cls)}
    unknown = set(kwargs) - known
    if unknown:
        raise ValueError(f"unknown option(s) {sorted(unknown)} for task {name!r}; expected some of {sorted(known)}")
    return task_cls(airframe, config_cls(**kwargs))
