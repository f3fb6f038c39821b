"""The env's own rules, written once for one aircraft and for many.

What every env step does around the physics, as functions of ``xp`` (:mod:`tailsitter.envs.xp`):
the single env calls them with floats, the vector env with arrays of N aircraft, and both get
the same numbers.

- :meth:`FlightRules.command`: the action as a command [N, N·m] (normalized actions mapped);
- :meth:`FlightRules.clip`: the command clipped to the airframe's bounds;
- :meth:`FlightRules.measure`: the measured state (sensor noise);
- :meth:`FlightRules.observation`: state block + the task's block;
- :meth:`FlightRules.judge`: crash, envelope, the task's own end, the reward terms (with the
  effort term's |a - a_hover|² of the applied action, normalised by the airframe's bounds);
- :meth:`FlightRules.info`: the ``info`` values (keys and units: :mod:`tailsitter.envs.env`).

Units SI, frames of :mod:`tailsitter.envs.frames`.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

from tailsitter.envs.env_config import EnvConfig
from tailsitter.envs.frames import State
from tailsitter.envs.tasks.base import Task

OUTPUT_FIELDS = ("wind_x", "wind_z", "alpha", "airspeed", "lift_x", "lift_z", "drag_x", "drag_z")
"""What the compiled aerodynamics report after a step, in this order: the wind at the aircraft
[m/s], the main wing's angle of attack [rad] and airspeed [m/s], its lift and drag [N] (world)."""


class Outcome(NamedTuple):
    """How a step ended (floats and bools for one aircraft, arrays for many)."""

    crashed: Any
    out_of_envelope: Any
    finished: Any
    terminated: Any
    terms: dict


class FlightRules:
    """The step rules of one :class:`~tailsitter.envs.env_config.EnvConfig` (see the module docstring)."""

    def __init__(self, config: EnvConfig):
        a = config.airframe
        self.task = config.task
        self.envelope = config.envelope
        self.crash_penalty = config.crash_penalty
        self.noise = config.sensor_noise
        self.touchdown_speed = float(a.touchdown_speed)
        self.has_surfaces = bool(a.surfaces)
        self.thrust_min, self.thrust_max = config.action_low[0], config.action_high[0]
        self.torque_max = config.action_high[1]
        self._thrust_mid = 0.5 * (a.thrust_min + a.thrust_max)
        self._thrust_half = 0.5 * (a.thrust_max - a.thrust_min)
        self._gravity = a.gravity
        self.normalized = config.action_mode == "normalized"
        # the base class's no-op hooks are not called (a Python call each per step)
        self.updates_episode = type(self.task).update_episode is not Task.update_episode
        self._finishes = type(self.task).is_finished is not Task.is_finished
        self._offset, self._scale = config.action_offset, config.action_scale

    def command(self, xp, a0, a1):
        """``(thrust [N], torque [N·m])`` commanded by an action: itself in the physical action
        space, ``offset + scale · a`` in the normalized one (:func:`~tailsitter.envs.env_config.normalized_action_map`)."""
        if not self.normalized:
            return a0, a1
        return self._offset[0] + self._scale[0] * a0, self._offset[1] + self._scale[1] * a1

    def clip(self, xp, thrust_cmd, torque_cmd):
        """``(thrust [N], torque [N·m], clipped)``: the command within the airframe's bounds."""
        thrust = xp.clip(thrust_cmd, self.thrust_min, self.thrust_max)
        torque = xp.clip(torque_cmd, -self.torque_max, self.torque_max)
        return thrust, torque, (thrust != thrust_cmd) | (torque != torque_cmd)

    def hover_normalised(self, xp, mass):
        """The normalised thrust of hover for an aircraft of ``mass`` [kg] (the effort term's
        reference; the hover thrust is at most the airframe's maximum)."""
        return (xp.minimum(mass * self._gravity, self.thrust_max) - self._thrust_mid) / self._thrust_half

    def measure(self, xp, s: State, normals) -> State:
        """The measured state: ``s`` plus the sensor noise scaled from 6 standard normals
        (``normals``, in state order), θ wrapped; ``s`` itself without sensor noise."""
        noise = self.noise
        if noise is None:
            return s
        return noise.measure(xp, s, normals)

    def observation(self, xp, t, measured: State, ep: dict) -> list:
        """The observation's entries (state block, then the task's block) of a measured state."""
        return [measured.x, measured.z, xp.cos(measured.theta), xp.sin(measured.theta), measured.vx, measured.vz,
                measured.q, *self.task.observation(xp, t, measured, ep)]

    def judge(self, xp, t, s: State, ep: dict, contact_speed, thrust, torque, hover_normalised) -> Outcome:
        """Crash (ground contact faster than the touch-down speed at any force evaluation of the
        step: ``contact_speed`` [m/s]), leaving the envelope, the task's own end, and the reward
        terms (the task's, with the effort of the applied ``thrust`` [N], ``torque`` [N·m]
        (:meth:`effort`), plus ``crash``: minus the penalty on a failure)."""
        crashed = contact_speed > self.touchdown_speed
        out = self.envelope.contains(s.x, s.z, s.vx, s.vz, s.q) ^ True  # ^ True: not, on bools and arrays
        failed = crashed | out
        finished = (self.task.is_finished(xp, t, s, ep) & (failed ^ True)) if self._finishes else failed & False
        u0 = (thrust - self._thrust_mid) / self._thrust_half - hover_normalised
        u1 = torque / self.torque_max
        terms = self.task.reward_terms(xp, t, s, ep, u0 * u0 + u1 * u1)
        terms["crash"] = 0.0 - self.crash_penalty * failed
        return Outcome(crashed, out, finished, failed | finished, terms)

    @staticmethod
    def at_reset(flags) -> Outcome:
        """The outcome reported at a reset: nothing happened (``flags``: ``False``, or an all-False
        array of N), no reward terms."""
        return Outcome(flags, flags, flags, flags, {})

    def info(self, xp, t, s: State, ep: dict, command, applied, clipped, outputs, outcome: Outcome,
             actuators) -> dict:
        """The ``info`` values of a step: ``command`` and ``applied`` are ``(thrust, torque)``,
        ``outputs`` the plugin's :data:`OUTPUT_FIELDS`, ``actuators`` what the actuators apply
        after the step ``(thrust [N], pitch input)``."""
        wx, wz, alpha, airspeed, lx, lz, dx, dz = outputs
        if self.has_surfaces:
            lift, drag = xp.hypot(lx, lz), xp.hypot(dx, dz)
        else:  # no surfaces: the CoM's α and airspeed, no lift or drag
            ax, az = s.vx - wx, s.vz - wz
            airspeed = xp.hypot(ax, az)
            alpha = xp.where(airspeed > 0, xp.wrap_angle(s.theta - xp.atan2(az, ax)), 0.0)
            lift = drag = 0.0 * airspeed
        task = self.task
        return {
            "time": t,
            "thrust_cmd": command[0],
            "torque_cmd": command[1],
            "thrust": applied[0],
            "torque": applied[1],
            "thrust_actuator": actuators[0],
            "torque_actuator": actuators[1],
            "action_clipped": clipped,
            "wind": xp.pair(wx, wz),
            "reward_terms": outcome.terms,
            "tracking_error": task.tracking_error(xp, t, s, ep),
            "crashed": outcome.crashed,
            "out_of_envelope": outcome.out_of_envelope,
            "diverged": outcome.crashed & False,
            "finished": outcome.finished,
            "is_success": task.is_success(xp, t, s, ep),
            "alpha": alpha,
            "airspeed": airspeed,
            "lift": lift,
            "drag": drag,
        }

    def mark_diverged(self, xp, info: dict, bad) -> None:
        """Aircraft ``bad`` diverged (their state was not finite): their physical ``info`` values
        become NaN, their flags False but ``diverged``, their reward terms 0 but ``crash``."""
        nan = math.nan
        for key in ("tracking_error", "alpha", "airspeed", "lift", "drag", "thrust_actuator",
                    "torque_actuator"):
            info[key] = xp.where(bad, nan, info[key])
        info["wind"] = xp.where_pair(bad, nan, info["wind"])
        for key in ("crashed", "out_of_envelope", "finished", "is_success"):
            info[key] = info[key] & xp.logical_not(bad)
        info["diverged"] = info["diverged"] | bad
        terms = info["reward_terms"]
        for key in terms:
            terms[key] = xp.where(bad, -self.crash_penalty if key == "crash" else 0.0, terms[key])
