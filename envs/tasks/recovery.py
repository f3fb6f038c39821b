"""Recovery: back to hover from any attitude and velocity (config, scalar task, batch of N)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tailsitter.envs.frames import HOVER_PITCH, wrap_angle
from tailsitter.envs.frames import wrap_angle_array as wrap_array
from tailsitter.envs.physics.airframes import Airframe
from tailsitter.envs.tasks.base import RewardWeights, Task, TaskBatch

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

    def start_bounds(self):
        return self.config.altitude, -math.pi, math.pi

    def observation(self, t, state):
        return [wrap_angle(state.theta - HOVER_PITCH), state.vx, state.vz]

    def tracking_error(self, t, state):
        return math.hypot(state.vx, state.vz)

    def reward_terms(self, t, state, effort):
        w = self.config.weights
        return {
            "alive": w.alive,
            "velocity": -w.velocity * self.tracking_error(t, state),
            "attitude": -w.attitude * abs(wrap_angle(state.theta - HOVER_PITCH)),
            "effort": -w.effort * effort,
        }

    def is_success(self, t, state):
        c = self.config
        return (
            abs(wrap_angle(state.theta - HOVER_PITCH)) < c.success_pitch
            and math.hypot(state.vx, state.vz) < c.success_speed
            and abs(state.q) < c.success_rate
        )


class RecoveryBatch(TaskBatch):
    """:class:`RecoveryTask` for ``n`` aircraft."""

    def observation(self, t, states, measured=False):
        return np.column_stack([wrap_array(states[:, 2] - HOVER_PITCH), states[:, 3], states[:, 4]])

    def tracking_error(self, t, states):
        return np.hypot(states[:, 3], states[:, 4])

    def reward_terms(self, t, states, effort):
        w = self.config.weights
        return {
            "alive": np.full(self.n, w.alive),
            "velocity": -w.velocity * self.tracking_error(t, states),
            "attitude": -w.attitude * np.abs(wrap_array(states[:, 2] - HOVER_PITCH)),
            "effort": -w.effort * effort,
        }

    def is_success(self, t, states):
        c = self.config
        return (
            (np.abs(wrap_array(states[:, 2] - HOVER_PITCH)) < c.success_pitch)
            & (np.hypot(states[:, 3], states[:, 4]) < c.success_speed)
            & (np.abs(states[:, 5]) < c.success_rate)
        )


RecoveryTask.batch_class = RecoveryBatch
