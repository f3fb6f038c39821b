"""The task interface: reference, observation of the errors, reward terms, success; shared checks.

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
from dataclasses import dataclass, fields

import numpy as np

from tailsitter.envs.checks import finite
from tailsitter.envs.frames import State
from tailsitter.envs.physics.airframes import Airframe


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

    batch_class: type[TaskBatch]
    """The vectorised form of the task (:class:`TaskBatch`)."""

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

    def batch(self, n: int) -> TaskBatch:
        """``n`` copies of this task for the vector env."""
        return self.batch_class(self, n)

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

    def start_bounds(self) -> tuple[float, float, float]:
        """``(lowest z [m], lowest θ [rad], highest θ [rad])`` of the states
        :meth:`sample_initial_state` draws (the env checks them against the ground at construction)."""
        state, noise = self.default_state(), self.config.reset_noise
        dz, dth = noise.get("z", 0.0), noise.get("theta", 0.0)
        return state["z"] - dz, state["theta"] - dth, state["theta"] + dth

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


class TaskBatch(ABC):
    """``n`` copies of one task (the same config) for the vector env, their state in arrays.

    The same quantities as :class:`Task`, for all aircraft at once, in numpy: ``t`` is ``(n,)``
    (each aircraft's episode time [s]), ``states`` ``(n, 6)`` (θ wrapped), results ``(n,)`` or
    ``(n, k)``. Each task's batch follows its scalar task formula by formula; a test checks that
    both give the same numbers.
    """

    def __init__(self, task: Task, n: int):
        self.task = task
        self.config = task.config
        self.n = int(n)

    def reset(self, ids: np.ndarray, states: np.ndarray) -> None:
        """Aircraft ``ids`` start episodes at ``states`` ``(k, 6)``. The default implementation is a no-op."""

    def advance(self, states: np.ndarray) -> None:
        """Called once after every control step with the true states. The default implementation is a no-op."""

    @abstractmethod
    def observation(self, t: np.ndarray, states: np.ndarray, measured: bool = False) -> np.ndarray:
        """The task blocks ``(n, len(observation_names))``; ``measured``: the states carry sensor
        noise (they are not the true states that :meth:`advance` saw)."""

    @abstractmethod
    def tracking_error(self, t: np.ndarray, states: np.ndarray) -> np.ndarray:
        """``(n,)`` scalar tracking errors (SI)."""

    @abstractmethod
    def reward_terms(self, t: np.ndarray, states: np.ndarray, effort: np.ndarray) -> dict[str, np.ndarray]:
        """Named ``(n,)`` reward terms."""

    @abstractmethod
    def is_success(self, t: np.ndarray, states: np.ndarray) -> np.ndarray:
        """``(n,)`` booleans."""
