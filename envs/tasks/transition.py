"""Transition: from hover to wing-borne flight at a target speed, holding altitude (config, task, batch)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

from tailsitter.envs.frames import HOVER_PITCH, wrap_angle
from tailsitter.envs.frames import wrap_angle_array as wrap_array
from tailsitter.envs.physics.airframes import Airframe
from tailsitter.envs.tasks.base import RewardWeights, Task, TaskBatch

# --- Transition ------------------------------------------------------------------------------




@dataclass(frozen=True)
class TransitionConfig:
    """Hover to level flight: vx_ref = min(a t, V), vz_ref = 0, z_ref = initial altitude.

    ``None`` fields take the airframe's :class:`~tailsitter.envs.physics.airframes.TransitionProfile`
    (Pucci Section V for ``pucci``). Success: after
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
        profile = airframe.transition
        keys = ("target_speed", "ramp_acceleration", "duration", "altitude")
        missing = [k for k in keys if getattr(config, k) is None and profile is None]
        if missing:
            raise ValueError(f"airframe {airframe.name!r} has no transition profile: give {missing} "
                             "(or an Airframe with transition=TransitionProfile(...))")
        values = {k: (getattr(config, k) if getattr(config, k) is not None else getattr(profile, k)) for k in keys}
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
        self.z_ref = state.z

    def reference(self, t: float) -> tuple[float, float, float, float]:
        """(vx_ref, vz_ref, ax_ref, az_ref) at time t [s]."""
        c = self.config
        if t < self.ramp_end:
            return c.ramp_acceleration * t, 0.0, c.ramp_acceleration, 0.0
        return c.target_speed, 0.0, 0.0, 0.0

    def observation(self, t, state):
        vx_ref, vz_ref, ax_ref, az_ref = self.reference(t)
        return [state.vx - vx_ref, state.vz - vz_ref, state.z - self.z_ref, ax_ref, az_ref]

    def tracking_error(self, t, state):
        vx_ref, vz_ref, _, _ = self.reference(t)
        return math.hypot(state.vx - vx_ref, state.vz - vz_ref)

    def reward_terms(self, t, state, effort):
        w = self.config.weights
        return {
            "alive": w.alive,
            "velocity": -w.velocity * self.tracking_error(t, state),
            "position": -w.position * abs(state.z - self.z_ref),
            "effort": -w.effort * effort,
        }

    def is_success(self, t, state):
        c = self.config
        return (
            t >= self.ramp_end
            and self.tracking_error(t, state) < c.success_speed_error
            and abs(state.z - self.z_ref) < c.success_altitude_error
            and abs(wrap_angle(state.theta)) < c.wingborne_pitch
        )


class TransitionBatch(TaskBatch):
    """:class:`TransitionTask` for ``n`` aircraft, each holding the altitude it started at."""

    def __init__(self, task: TransitionTask, n: int):
        super().__init__(task, n)
        self.ramp_end = task.ramp_end
        self.z_ref = np.full(self.n, float(task.config.altitude))

    def reset(self, ids, states):
        self.z_ref[ids] = states[:, 1]

    def reference(self, t):
        """(vx_ref, vz_ref, ax_ref, az_ref), each ``(n,)``, at times ``t`` [s]."""
        c = self.config
        ramp = t < self.ramp_end
        zero = np.zeros_like(t)
        return (np.where(ramp, c.ramp_acceleration * t, c.target_speed), zero,
                np.where(ramp, c.ramp_acceleration, 0.0), zero)

    def observation(self, t, states, measured=False):
        vx_ref, vz_ref, ax_ref, az_ref = self.reference(t)
        return np.column_stack([states[:, 3] - vx_ref, states[:, 4] - vz_ref, states[:, 1] - self.z_ref, ax_ref,
                                az_ref])

    def tracking_error(self, t, states):
        vx_ref, vz_ref, _, _ = self.reference(t)
        return np.hypot(states[:, 3] - vx_ref, states[:, 4] - vz_ref)

    def reward_terms(self, t, states, effort):
        w = self.config.weights
        return {
            "alive": np.full(self.n, w.alive),
            "velocity": -w.velocity * self.tracking_error(t, states),
            "position": -w.position * np.abs(states[:, 1] - self.z_ref),
            "effort": -w.effort * effort,
        }

    def is_success(self, t, states):
        c = self.config
        return (
            (t >= self.ramp_end)
            & (self.tracking_error(t, states) < c.success_speed_error)
            & (np.abs(states[:, 1] - self.z_ref) < c.success_altitude_error)
            & (np.abs(wrap_array(states[:, 2])) < c.wingborne_pitch)
        )


TransitionTask.batch_class = TransitionBatch
