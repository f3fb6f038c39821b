"""Hover: hold a hover point under disturbances (config, scalar task, batch of N)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from tailsitter.envs.frames import HOVER_PITCH, wrap_angle
from tailsitter.envs.frames import wrap_angle_array as wrap_array
from tailsitter.envs.physics.airframes import Airframe
from tailsitter.envs.tasks.base import RewardWeights, Task, TaskBatch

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
        return [state.x - self.target[0], state.z - self.target[1], wrap_angle(state.theta - HOVER_PITCH)]

    def tracking_error(self, t, state):
        return math.hypot(state.x - self.target[0], state.z - self.target[1])

    def reward_terms(self, t, state, effort):
        w = self.config.weights
        return {
            "alive": w.alive,
            "position": -w.position * self.tracking_error(t, state),
            "velocity": -w.velocity * math.hypot(state.vx, state.vz),
            "attitude": -w.attitude * abs(wrap_angle(state.theta - HOVER_PITCH)),
            "effort": -w.effort * effort,
        }

    def is_success(self, t, state):
        c = self.config
        return (
            self.tracking_error(t, state) < c.success_radius
            and abs(wrap_angle(state.theta - HOVER_PITCH)) < c.success_pitch
            and math.hypot(state.vx, state.vz) < c.success_speed
        )


class HoverBatch(TaskBatch):
    """:class:`HoverTask` for ``n`` aircraft (all aim at the nominal hover point)."""

    def __init__(self, task: HoverTask, n: int):
        super().__init__(task, n)
        self.target = task.config.target or (0.0, task.config.altitude)

    def observation(self, t, states, measured=False):
        return np.column_stack([states[:, 0] - self.target[0], states[:, 1] - self.target[1],
                                wrap_array(states[:, 2] - HOVER_PITCH)])

    def tracking_error(self, t, states):
        return np.hypot(states[:, 0] - self.target[0], states[:, 1] - self.target[1])

    def reward_terms(self, t, states, effort):
        w = self.config.weights
        return {
            "alive": np.full(self.n, w.alive),
            "position": -w.position * self.tracking_error(t, states),
            "velocity": -w.velocity * np.hypot(states[:, 3], states[:, 4]),
            "attitude": -w.attitude * np.abs(wrap_array(states[:, 2] - HOVER_PITCH)),
            "effort": -w.effort * effort,
        }

    def is_success(self, t, states):
        c = self.config
        return (
            (self.tracking_error(t, states) < c.success_radius)
            & (np.abs(wrap_array(states[:, 2] - HOVER_PITCH)) < c.success_pitch)
            & (np.hypot(states[:, 3], states[:, 4]) < c.success_speed)
        )


HoverTask.batch_class = HoverBatch
