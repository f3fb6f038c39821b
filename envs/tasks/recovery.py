"""Recovery: back to hover from any attitude and velocity (``TailSitter/Recovery-v0``)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from tailsitter.envs.frames import HOVER_PITCH
from tailsitter.envs.tasks.base import RewardWeights, Task, Tracking
from tailsitter.envs.tasks.registry import register_task
from tailsitter.envs.tasks.success_hold import SETTLING_METRIC, check_hold, held, start_hold, update_hold


@dataclass(frozen=True)
class RecoveryConfig:
    """From an arbitrary attitude and velocity back to hover (Casau run 1 starts at θ = -3π/4).

    The initial pitch is uniform on [-π, π), the velocity components uniform within
    ``max_initial_speed`` [m/s], the pitch rate within ``max_initial_rate`` [rad/s]. Success:
    pitch within ``success_pitch`` of vertical, speed below ``success_speed``, |q| below ``success_rate``
    (the goal), held for the last ``success_hold`` [s] (:mod:`~tailsitter.envs.tasks.success_hold`).
    """

    altitude: float = 80.0
    duration: float = 30.0
    max_initial_speed: float = 5.0
    max_initial_rate: float = 1.0
    success_pitch: float = math.radians(10.0)
    success_speed: float = 1.0
    success_rate: float = 0.5
    success_hold: float = 5.0
    weights: RewardWeights = RewardWeights(position=0.0, velocity=0.2, attitude=1.0)


class RecoveryTask(Task):
    """``TailSitter/Recovery-v0``: back to hover from any attitude and velocity.

    Task block: ``theta_error, vx_error, vz_error`` = wrap(θ - π/2) [rad], vx [m/s], vz [m/s].
    Episode memory: ``settling_time`` [s], from which the goal has held (NaN: not holding).
    """

    name = "recovery"
    env_id = "TailSitter/Recovery-v0"
    config_class = RecoveryConfig
    default_airframe = "casau"
    observation_names = ("theta_error", "vx_error", "vz_error")
    tracking = Tracking("speed", "speed")
    metrics = SETTLING_METRIC

    def __init__(self, airframe, config: RecoveryConfig | None = None):
        super().__init__(airframe, config)
        check_hold(self.config)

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

    def start_episode(self, xp, s):
        return start_hold(xp, s)

    def update_episode(self, xp, t, s, ep):
        return update_hold(xp, t, self.goal(xp, t, s, ep), ep)

    def observation(self, xp, t, s, ep):
        return xp.wrap_angle(s.theta - HOVER_PITCH), s.vx, s.vz

    def tracking_error(self, xp, t, s, ep):
        return xp.hypot(s.vx, s.vz)

    def reward_terms(self, xp, t, s, ep, effort):
        w = self.config.weights
        return {
            "alive": w.alive,
            "velocity": -w.velocity * self.tracking_error(xp, t, s, ep),
            "attitude": -w.attitude * xp.abs(xp.wrap_angle(s.theta - HOVER_PITCH)),
            "effort": -w.effort * effort,
        }

    def goal(self, xp, t, s, ep):
        """Upright, slow and not rotating at this instant."""
        c = self.config
        return ((xp.abs(xp.wrap_angle(s.theta - HOVER_PITCH)) < c.success_pitch)
                & (xp.hypot(s.vx, s.vz) < c.success_speed)
                & (xp.abs(s.q) < c.success_rate))

    def is_success(self, xp, t, s, ep):
        return held(xp, t, self.goal(xp, t, s, ep), ep, self.config.success_hold)

    def reference_values(self, t, ep):
        return {"theta": HOVER_PITCH, "vx": 0.0, "vz": 0.0}


register_task(RecoveryTask)
