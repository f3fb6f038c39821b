"""Hover: hold a hover point under disturbances (``TailSitter/Hover-v0``)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from tailsitter.envs.frames import HOVER_PITCH
from tailsitter.envs.tasks.base import RewardWeights, Task, Tracking
from tailsitter.envs.tasks.reference import ReferenceGeometry
from tailsitter.envs.tasks.registry import register_task
from tailsitter.envs.tasks.success_hold import SETTLING_METRIC, check_hold, held, start_hold, update_hold


@dataclass(frozen=True)
class HoverConfig:
    """Hold a hover point. ``target`` (x, z) [m] defaults to ``(0, altitude)``; the initial state
    is that point, hovering, plus uniform ``reset_noise``.

    Success: within ``success_radius`` [m] of the target, pitch within ``success_pitch`` [rad]
    of vertical and speed below ``success_speed`` [m/s] (the goal), held for the last
    ``success_hold`` [s] (:mod:`~tailsitter.envs.tasks.success_hold`; 0: at the instant).
    """

    altitude: float = 20.0
    target: tuple[float, float] | None = None
    duration: float = 10.0
    reset_noise: dict = field(default_factory=lambda: {"x": 1.0, "z": 1.0, "theta": 0.15, "vx": 0.5, "vz": 0.5, "q": 0.2})
    success_radius: float = 0.5
    success_pitch: float = math.radians(10.0)
    success_speed: float = 0.5
    success_hold: float = 3.0
    weights: RewardWeights = RewardWeights()


class HoverTask(Task):
    """``TailSitter/Hover-v0``: hold a hover point under disturbances.

    Task block: ``x_error, z_error, theta_error`` = x - x_ref [m], z - z_ref [m], wrap(θ - π/2) [rad].
    Episode memory: ``settling_time`` [s], from which the goal has held (NaN: not holding).
    """

    name = "hover"
    env_id = "TailSitter/Hover-v0"
    config_class = HoverConfig
    default_airframe = "casau"
    observation_names = ("x_error", "z_error", "theta_error")
    tracking = Tracking("position error", "length")
    metrics = SETTLING_METRIC
    # "under disturbances": light MIL-F-8785C turbulence at 20 m (σ_u ≈ 1.4 m/s, σ_w ≈ 0.8 m/s)
    default_wind = {"type": "dryden", "altitude": 20.0, "w20": "light", "airspeed": 5.0}

    def __init__(self, airframe, config: HoverConfig | None = None):
        super().__init__(airframe, config)
        check_hold(self.config)
        self.target = tuple(float(v) for v in (self.config.target or (0.0, self.config.altitude)))

    def default_state(self):
        x, z = self.target
        return {"x": x, "z": z, "theta": HOVER_PITCH, "vx": 0.0, "vz": 0.0, "q": 0.0}

    def start_episode(self, xp, s):
        return start_hold(xp, s)

    def update_episode(self, xp, t, s, ep):
        return update_hold(xp, t, self.goal(xp, t, s, ep), ep)

    def observation(self, xp, t, s, ep):
        return s.x - self.target[0], s.z - self.target[1], xp.wrap_angle(s.theta - HOVER_PITCH)

    def tracking_error(self, xp, t, s, ep):
        return xp.hypot(s.x - self.target[0], s.z - self.target[1])

    def reward_terms(self, xp, t, s, ep, effort):
        w = self.config.weights
        return {
            "alive": w.alive,
            "position": -w.position * self.tracking_error(xp, t, s, ep),
            "velocity": -w.velocity * xp.hypot(s.vx, s.vz),
            "attitude": -w.attitude * xp.abs(xp.wrap_angle(s.theta - HOVER_PITCH)),
            "effort": -w.effort * effort,
        }

    def goal(self, xp, t, s, ep):
        """Near the point, upright and slow at this instant."""
        c = self.config
        return ((self.tracking_error(xp, t, s, ep) < c.success_radius)
                & (xp.abs(xp.wrap_angle(s.theta - HOVER_PITCH)) < c.success_pitch)
                & (xp.hypot(s.vx, s.vz) < c.success_speed))

    def is_success(self, xp, t, s, ep):
        return held(xp, t, self.goal(xp, t, s, ep), ep, self.config.success_hold)

    def reference_geometry(self, start, ep, control_dt):
        return ReferenceGeometry(points=(("target", self.target),))

    def reference_values(self, t, ep):
        return {"theta": HOVER_PITCH, "z": self.target[1]}


register_task(HoverTask)
