"""Transition: from hover to wing-borne flight at a target speed, holding altitude (``TailSitter/Transition-v0``)."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from tailsitter.envs.frames import HOVER_PITCH
from tailsitter.envs.tasks.base import RewardWeights, Task, Tracking, check_config
from tailsitter.envs.tasks.reference import ReferenceGeometry
from tailsitter.envs.tasks.registry import register_task
from tailsitter.envs.tasks.success_hold import SETTLING_METRIC, check_hold, held, start_hold, update_hold
from tailsitter.envs.xp import ARRAYS, FLOATS


START_NOISE = {"z": 20.0, "theta": 0.35, "vx": 2.0, "vz": 1.0, "q": 0.3}
"""The default start's uniform half-widths (SI: m, rad, m/s, rad/s) around hover at rest at the
profile's altitude: ±20 m of altitude, ±20° of pitch, ±2 m/s forward and ±1 m/s vertical speed,
±0.3 rad/s of pitch rate."""
STARTS = ("random", "paper")
TURBULENCE = "light"
"""MIL-F-8785C intensity of the default start's Dryden turbulence."""


@dataclass(frozen=True)
class TransitionConfig:
    """Hover to level flight: vx_ref = min(a t, V), vz_ref = 0, z_ref = initial altitude.

    ``None`` fields take the airframe's :class:`~tailsitter.envs.physics.airframes.TransitionProfile`
    (Pucci Section V for ``pucci``). Goal: after the ramp, speed error below
    ``success_speed_error`` [m/s], altitude error below ``success_altitude_error`` [m] and pitch
    within ``wingborne_pitch`` [rad] of level; success: the goal held for the last
    ``success_hold`` [s] (:mod:`~tailsitter.envs.tasks.success_hold`).

    Starts: ``start="random"`` (default) draws the start around hover at rest at ``altitude`` with
    ``reset_noise`` (None: :data:`START_NOISE`, altitude, attitude, speed and pitch rate) and flies in
    light Dryden turbulence (the env's ``wind="default"``: MIL-F-8785C light at the start altitude,
    airspeed the target speed); ``start="paper"`` is the papers' scenario, hover at rest at
    ``altitude`` exactly, in calm air (``reset_noise`` None: none).
    """

    target_speed: float | None = None
    ramp_acceleration: float | None = None
    duration: float | None = None
    altitude: float | None = None
    start: str = "random"
    reset_noise: dict | None = None
    success_speed_error: float = 1.0
    success_altitude_error: float = 5.0
    wingborne_pitch: float = math.radians(30.0)
    success_hold: float = 5.0
    weights: RewardWeights = RewardWeights(position=0.02, velocity=0.2)


class TransitionTask(Task):
    """``TailSitter/Transition-v0``: from hover to wing-borne flight at a target speed, holding altitude.

    Task block: ``vx_error, vz_error, z_error, ax_ref, az_ref`` = v - v_ref [m/s],
    z - z_ref [m], reference acceleration [m/s²]. Episode memory: ``z_ref``, the start altitude,
    and ``settling_time`` [s], from which the goal has held (NaN: not holding).
    """

    name = "transition"
    env_id = "TailSitter/Transition-v0"
    config_class = TransitionConfig
    default_airframe = "pucci"
    observation_names = ("vx_error", "vz_error", "z_error", "ax_ref", "az_ref")
    tracking = Tracking("velocity error", "speed")
    metrics = SETTLING_METRIC

    def __init__(self, airframe, config: TransitionConfig | None = None):
        config = config or TransitionConfig()
        if not isinstance(config.start, str) or config.start not in STARTS:
            raise ValueError(f"TransitionConfig.start must be one of {STARTS}, got {config.start!r}")
        if config.reset_noise is None:
            config = replace(config, reset_noise=dict(START_NOISE) if config.start == "random" else {})
        check_config(config, self.reset_noise_keys)  # types first: the profile's values are compared below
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
        check_hold(self.config)
        self.ramp_end = config.target_speed / config.ramp_acceleration
        self.default_wind = None if config.start == "paper" else {
            "type": "dryden", "altitude": float(config.altitude), "w20": TURBULENCE,
            "airspeed": float(config.target_speed)}
        """The env's ``wind="default"``: light turbulence (``start="random"``), calm for the paper's start."""

    def default_state(self):
        return {"x": 0.0, "z": self.config.altitude, "theta": HOVER_PITCH, "vx": 0.0, "vz": 0.0, "q": 0.0}

    def start_episode(self, xp, s):
        return {"z_ref": s.z, **start_hold(xp, s)}

    def update_episode(self, xp, t, s, ep):
        return {"z_ref": ep["z_ref"], **update_hold(xp, t, self.goal(xp, t, s, ep), ep)}

    def reference(self, xp, t):
        """``(vx_ref, vz_ref, ax_ref, az_ref)`` at time ``t`` [s]: the ramp, then the target speed."""
        c = self.config  # a t reaches V at the ramp's end
        return xp.minimum(c.ramp_acceleration * t, c.target_speed), 0.0, c.ramp_acceleration * (t < self.ramp_end), 0.0

    def observation(self, xp, t, s, ep):
        vx_ref, vz_ref, ax_ref, az_ref = self.reference(xp, t)
        return s.vx - vx_ref, s.vz - vz_ref, s.z - ep["z_ref"], ax_ref, az_ref

    def tracking_error(self, xp, t, s, ep):
        vx_ref, vz_ref, _, _ = self.reference(xp, t)
        return xp.hypot(s.vx - vx_ref, s.vz - vz_ref)

    def reward_terms(self, xp, t, s, ep, effort):
        w = self.config.weights
        return {
            "alive": w.alive,
            "velocity": -w.velocity * self.tracking_error(xp, t, s, ep),
            "position": -w.position * xp.abs(s.z - ep["z_ref"]),
            "effort": -w.effort * effort,
        }

    def goal(self, xp, t, s, ep):
        """After the ramp, at the reference speed, at the altitude and wing-borne at this instant."""
        c = self.config
        return ((t >= self.ramp_end)
                & (self.tracking_error(xp, t, s, ep) < c.success_speed_error)
                & (xp.abs(s.z - ep["z_ref"]) < c.success_altitude_error)
                & (xp.abs(xp.wrap_angle(s.theta)) < c.wingborne_pitch))

    def is_success(self, xp, t, s, ep):
        return held(xp, t, self.goal(xp, t, s, ep), ep, self.config.success_hold)

    def reference_geometry(self, start, ep, control_dt):
        # z_ref over the distance the reference velocity covers in the episode
        ts = np.arange(0.0, self.duration + 1e-9, control_dt)
        vx_ref = self.reference(ARRAYS, ts)[0]
        x_end = start.x + float(np.sum(vx_ref) * control_dt)
        z_ref = float(ep["z_ref"])
        return ReferenceGeometry(polylines=(("altitude", np.array([[start.x, z_ref], [x_end, z_ref]])),))

    def reference_values(self, t, ep):
        vx, vz, _, _ = self.reference(FLOATS, t)
        return {"vx": float(vx), "vz": float(vz), "z": float(ep["z_ref"])}


register_task(TransitionTask)
