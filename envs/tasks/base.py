"""The task interface: one class per task, written once for one aircraft and for many.

A task owns its facts (id, default airframe, episode length, observation block, tracking error
with its label and unit, success, the reference the viewers draw) and its per-step formulas. It
never touches MuJoCo: it sees the true state as a :class:`~tailsitter.envs.frames.State`
``(x, z, theta, vx, vz, q)`` (SI, project frame, θ wrapped to [-π, π)) and the normalised action
effort. :func:`tailsitter.envs.tasks.register_task` makes it a Gymnasium id for ``gymnasium.make``
and ``gymnasium.make_vec``; the command-line tools, the viewers and the benchmark then know it.

Written once: every per-step method takes ``xp`` first (:mod:`tailsitter.envs.xp`) and works on
floats (the single env passes :data:`~tailsitter.envs.xp.FLOATS`, ``s.x`` a float) and on arrays
(the vector env passes :data:`~tailsitter.envs.xp.ARRAYS`, ``s.x`` of shape ``(N,)``) alike: only
``xp.<function>``, arithmetic and ``& |`` on comparisons; never ``and``, ``or``, ``not`` or ``if``
on a value. A constant (``w.alive``) is a valid result in both.

Per-episode memory (the Transition's held altitude, the path projection and the laps): the task
returns it as a dict from :meth:`Task.start_episode` and :meth:`Task.update_episode`; the env
keeps it (floats for one aircraft, arrays for many) and hands it back as ``ep``.

Reward: named terms whose sum is the reward (``info["reward_terms"]``), conventionally ``alive``
(+1 per step while flying), minus weighted tracking errors, minus control effort
``w_effort · |a - a_hover|²`` with ``a`` the action scaled to [-1, 1] by the airframe's bounds;
the env adds ``crash`` (minus its penalty, once, on a failure).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import numpy as np

from tailsitter.envs.checks import finite
from tailsitter.envs.frames import State
from tailsitter.envs.physics.airframes import Airframe
from tailsitter.envs.tasks.reference import ReferenceGeometry
from tailsitter.envs.units import QUANTITIES

STATE_KEYS = ("x", "z", "theta", "vx", "vz", "q")
"""The state's entries by name, in :class:`~tailsitter.envs.frames.State` order."""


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


@dataclass(frozen=True)
class Tracking:
    """What ``info["tracking_error"]`` measures: a label (``"position error"``) and its quantity,
    one of :data:`tailsitter.envs.units.QUANTITIES` (``"length"``, ``"speed"``, ...), which gives
    the unit on each airframe (m, or normalised units on the PVTOL)."""

    label: str
    quantity: str

    def __post_init__(self) -> None:
        if not isinstance(self.label, str) or not self.label:
            raise ValueError(f"Tracking.label must be a non-empty string, got {self.label!r}")
        if self.quantity not in QUANTITIES:
            raise ValueError(f"Tracking.quantity must be one of {QUANTITIES}, got {self.quantity!r}")


def _numeric(annotation) -> tuple[bool, bool]:
    """``(is a number, may be None)`` from a dataclass field's annotation (a type or its string)."""
    text = annotation if isinstance(annotation, str) else getattr(annotation, "__name__", str(annotation))
    parts = [p.strip() for p in text.replace("Optional[", "").rstrip("]").split("|")]
    return bool(parts) and parts[0] in ("float", "int"), "None" in parts


def check_config(config, noise_keys: tuple[str, ...]) -> None:
    """Types and values of a task config: fields annotated ``float``/``int`` (``| None``) are finite
    reals (or None), ``weights`` a :class:`RewardWeights`, ``duration`` positive, ``reset_noise``
    half-widths >= 0 by known keys (``TypeError`` / ``ValueError`` naming the field)."""
    name = type(config).__name__
    for f in fields(config):
        value = getattr(config, f.name)
        number, optional = _numeric(f.type)
        if number and not (optional and value is None):
            finite(f"{name}.{f.name}", value)  # TypeError / ValueError naming the field
        elif isinstance(value, float) and not math.isfinite(value):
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
    duration = getattr(config, "duration", 1.0)
    if duration is not None and not duration > 0:
        raise ValueError(f"{name}.duration must be a positive number of seconds, got {duration}")
    altitude = getattr(config, "altitude", 0.0)
    if altitude is not None and altitude < 0:
        raise ValueError(f"{name}.altitude must be >= 0 m (the ground is z = 0), got {altitude}")
    noise = getattr(config, "reset_noise", {})
    if not isinstance(noise, dict):
        raise ValueError(f"{name}.reset_noise must be a dict of uniform half-widths, got {noise!r}")
    for key, scale in noise.items():
        if key not in noise_keys:
            raise ValueError(f"{name}.reset_noise: unknown key {key!r}; expected some of {noise_keys}")
        if not (math.isfinite(scale) and scale >= 0):
            raise ValueError(f"{name}.reset_noise[{key!r}] must be a finite half-width >= 0, got {scale}")


class Task:
    """A flight task. Subclass it, set the facts, write the per-step methods once, register it.

    Facts (class attributes, checked by :func:`~tailsitter.envs.tasks.register_task`):

    - ``name``: short name (``"hover"``), also the command-line alias;
    - ``env_id``: the Gymnasium id (``"TailSitter/Hover-v0"``; a namespace of your own for yours);
    - ``config_class``: a frozen dataclass of the task's options, with ``duration`` [s]; its fields
      are the env's keyword arguments (``gymnasium.make(id, duration=5)``);
    - ``default_airframe``: the preset flown when ``airframe`` is not given;
    - ``observation_names``: the task block of the observation, after the state block;
    - ``tracking``: a :class:`Tracking`, what ``info["tracking_error"]`` measures;
    - ``default_wind`` (optional): the wind spec when the env is made with ``wind="default"``;
    - ``aliases`` (optional): more command-line names;
    - ``metrics`` (optional): episode-memory entries the benchmark reports per episode.

    Per episode (plain Python, one aircraft at a time): :meth:`default_state`,
    :meth:`sample_initial_state`, :meth:`start_bounds`. Per step (written once, ``xp`` first):
    :meth:`observation`, :meth:`tracking_error`, :meth:`reward_terms`, :meth:`is_success`, and
    optionally :meth:`start_episode`, :meth:`update_episode`, :meth:`is_finished`. For the
    viewers: :meth:`reference_geometry`, :meth:`reference_values` (optional).
    """

    name: ClassVar[str]
    env_id: ClassVar[str]
    config_class: ClassVar[type]
    default_airframe: ClassVar[str]
    observation_names: ClassVar[tuple[str, ...]]
    tracking: ClassVar[Tracking]
    default_wind: ClassVar[Any] = None
    """Wind spec used when the env is made with ``wind="default"`` (see :func:`tailsitter.envs.wind.make_wind`)."""
    aliases: ClassVar[tuple[str, ...]] = ()
    metrics: ClassVar[dict[str, tuple[str, str]]] = {}
    """Entries of the episode memory the benchmark reports at each episode's end, as
    ``{key: (label, quantity)}`` (quantity as in :class:`Tracking`; NaN: not defined)."""
    reset_noise_keys: ClassVar[tuple[str, ...]] = STATE_KEYS
    """Keys the config's ``reset_noise`` may have (uniform half-widths, SI)."""

    def __init__(self, airframe: Airframe, config=None):
        config = self.config_class() if config is None else config
        if not isinstance(config, self.config_class):
            raise TypeError(f"{type(self).__name__} needs a {self.config_class.__name__}, got {config!r}")
        check_config(config, self.reset_noise_keys)
        self.airframe = airframe
        self.config = config

    @property
    def duration(self) -> float:
        """Episode length [s] (the env truncates at it)."""
        return float(self.config.duration)

    # --- starts: one aircraft at a time, plain Python -----------------------------------------

    def default_state(self) -> dict[str, float]:
        """The nominal initial state, by :data:`STATE_KEYS` (SI)."""
        raise NotImplementedError(f"{type(self).__name__} must define default_state()")

    def sample_initial_state(self, rng: np.random.Generator) -> dict[str, float]:
        """The default state plus the config's uniform ``reset_noise`` (drawn in the order of its keys)."""
        state = self.default_state()
        for key, scale in getattr(self.config, "reset_noise", {}).items():
            state[key] += float(rng.uniform(-scale, scale))
        return state

    def start_bounds(self) -> tuple[float, float, float]:
        """``(lowest z [m], lowest θ [rad], highest θ [rad])`` of the states
        :meth:`sample_initial_state` draws (the env checks them against the ground at construction)."""
        state, noise = self.default_state(), getattr(self.config, "reset_noise", {})
        dz, dth = noise.get("z", 0.0), noise.get("theta", 0.0)
        return state["z"] - dz, state["theta"] - dth, state["theta"] + dth

    # --- per-episode memory (xp) ---------------------------------------------------------------

    def start_episode(self, xp, s: State) -> dict[str, Any]:
        """The episode's memory from its true start state. The default implementation is empty."""
        return {}

    def update_episode(self, xp, t, s: State, ep: dict[str, Any]) -> dict[str, Any]:
        """The memory after a control step, from the true state at time ``t`` [s]. The default
        implementation keeps it."""
        return ep

    # --- every control step (xp) ---------------------------------------------------------------

    def observation(self, xp, t, s: State, ep: dict[str, Any]) -> tuple:
        """The task block, in ``observation_names`` order, of the *measured* state ``s`` at time
        ``t`` [s] (with sensor noise off it is the true state)."""
        raise NotImplementedError(f"{type(self).__name__} must define observation()")

    def tracking_error(self, xp, t, s: State, ep: dict[str, Any]):
        """The task's scalar tracking error (``tracking``'s quantity, SI) of the true state."""
        raise NotImplementedError(f"{type(self).__name__} must define tracking_error()")

    def reward_terms(self, xp, t, s: State, ep: dict[str, Any], effort) -> dict[str, Any]:
        """Named reward terms of the true state; ``effort`` is |a - a_hover|² of the normalised action."""
        raise NotImplementedError(f"{type(self).__name__} must define reward_terms()")

    def is_success(self, xp, t, s: State, ep: dict[str, Any]):
        """Whether the task is achieved at this instant."""
        raise NotImplementedError(f"{type(self).__name__} must define is_success()")

    def is_finished(self, xp, t, s: State, ep: dict[str, Any]):
        """Whether the task ends the episode now (``terminated``, not a failure: a landing that
        has settled). The default implementation never does."""
        return False

    # --- what the viewers draw (one aircraft, plain Python) ---------------------------------------

    def reference_geometry(self, start: State, ep: dict[str, float], control_dt: float) -> ReferenceGeometry:
        """Shapes to draw for the episode that starts at ``start`` (world (x, z) [m]). The
        default implementation draws nothing."""
        return ReferenceGeometry()

    def reference_values(self, t: float, ep: dict[str, float]) -> dict[str, float]:
        """References of state variables at time ``t`` [s], by name (``theta`` [rad], ``vx``,
        ``vz`` [m/s], ``z`` [m]); the viewers plot each beside that variable. The keys must not
        change with ``t``. The default implementation has none."""
        return {}
