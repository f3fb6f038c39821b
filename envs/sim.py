"""The MuJoCo adapter: state in, aerodynamic forces out, the substep loop.

Every physics substep runs ``mj_step1`` (kinematics at the current state) -> aerodynamic forces
of each lifting surface from the fresh state and the wind -> wrench about the centre of mass
written to ``xfrc_applied`` -> ``mj_step2`` (forces, acceleration, semi-implicit Euler). So the
aerodynamics are recomputed before every substep, not held over a control period as
``MujocoEnv.do_simulation`` would, and without an extra ``mj_forward``.

Thrust and pitch torque are MuJoCo actuators (``ctrl``), held constant over a control period.
Frames: :mod:`tailsitter.envs.frames`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from .airframes import Airframe
from .frames import wrap_angle
from .model import build_model

STATE_KEYS = ("x", "z", "theta", "vx", "vz", "q")

_BAD_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
)


@dataclass(frozen=True)
class SurfaceForces:
    """Aerodynamic state of one surface at one instant (world frame, SI)."""

    name: str
    point: tuple[float, float]
    alpha: float
    airspeed: float
    lift: tuple[float, float]
    drag: tuple[float, float]


class Simulator:
    """One tail-sitter in MuJoCo, stepped at ``physics_dt`` with aerodynamics every substep.

    Args:
        airframe: the aircraft.
        wind: a wind model with ``is_constant``, ``reset(rng)``, ``velocity(t, x, z)``.
        physics_dt: MuJoCo timestep [s].
        control_dt: control period [s]; must be an integer multiple of ``physics_dt``.
    """

    def __init__(self, airframe: Airframe, wind, physics_dt: float, control_dt: float):
        if not (math.isfinite(control_dt) and control_dt > 0):
            raise ValueError(f"control_dt must be a positive number of seconds, got {control_dt}")
        self.model = build_model(airframe, physics_dt)
        ratio = control_dt / physics_dt
        self.frame_skip = int(round(ratio))
        if self.frame_skip < 1 or abs(ratio - self.frame_skip) > 1e-9 * max(1.0, ratio):
            raise ValueError(
                f"control_dt ({control_dt} s) must be an integer multiple of physics_dt ({physics_dt} s)"
            )
        self.airframe = airframe
        self.wind = wind
        self.physics_dt = physics_dt
        self.control_dt = self.frame_skip * physics_dt
        self.data = mujoco.MjData(self.model)
        self._body = self.model.body("aircraft").id
        self._xfrc = self.data.xfrc_applied[self._body]
        self._qpos = self.data.qpos
        self._qvel = self.data.qvel
        rho = airframe.air_density
        # (x_ac, ½ρA, coefficient function) per surface, bound once for the hot path.
        self._surfaces = tuple((s.x_ac, 0.5 * rho * s.area, s.coefficients.coefficients) for s in airframe.surfaces)
        # Casau (4)-(5): slipstream u_p² = T/(ρ A_p) over the washed area at α = 0 (zero elevator):
        # drag ½ρu_p² A_p,hs c_D(0) = T · A_p,hs c_D(0) / (2 A_p), along -nose, on the thrust line.
        self._slip_drag_per_thrust = sum(
            s.slipstream_area * s.coefficients.coefficients(0.0)[1] / (2.0 * airframe.propeller_disk_area)
            for s in airframe.surfaces
            if s.slipstream_area > 0
        )
        self._thrust = 0.0
        self._torque = 0.0
        self._warnings = tuple(self.data.warning[w] for w in _BAD_WARNINGS)
        #: highest CoM speed [m/s] at a substep in ground contact during the last step (0: none)
        self.contact_speed = 0.0

    # --- state -----------------------------------------------------------------------------

    @property
    def time(self) -> float:
        """Simulation time [s]."""
        return self.data.time

    @property
    def state(self) -> dict[str, float]:
        """True state ``x, z, theta, vx, vz, q`` (SI, project frame; θ wrapped to [-π, π))."""
        x, z, th = self._qpos.tolist()
        vx, vz, q = self._qvel.tolist()
        return {"x": x, "z": z, "theta": wrap_angle(th), "vx": vx, "vz": vz, "q": q}

    def state_tuple(self) -> tuple[float, float, float, float, float, float]:
        """``(x, z, theta, vx, vz, q)`` with θ wrapped to [-π, π)."""
        x, z, th = self._qpos.tolist()
        vx, vz, q = self._qvel.tolist()
        return x, z, wrap_angle(th), vx, vz, q

    def reset(self, state: dict[str, float], rng: np.random.Generator) -> None:
        """Start from exactly ``state`` at t = 0, with the wind reset from ``rng``."""
        mujoco.mj_resetData(self.model, self.data)
        values = [float(state[k]) for k in STATE_KEYS]
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"initial state must be finite, got {dict(zip(STATE_KEYS, values))}")
        x, z, th, vx, vz, q = values
        self._qpos[:] = (x, z, th)
        self._qvel[:] = (vx, vz, q)
        self.wind.reset(rng)
        self._thrust = self._torque = 0.0
        self.contact_speed = 0.0
        self.data.ctrl[:] = 0.0
        self._xfrc[:] = 0.0
        mujoco.mj_forward(self.model, self.data)

    # --- stepping --------------------------------------------------------------------------

    def step(self, thrust: float, torque: float) -> bool:
        """Advance one control period with ``thrust`` [N] and ``torque`` [N·m] held.

        Returns False when MuJoCo reported a non-finite or huge state or acceleration (the
        simulation diverged); the state is then not meaningful (MuJoCo's auto-reset is disabled,
        so time keeps running and the state is whatever diverged).
        """
        model, data = self.model, self.data
        self._thrust, self._torque = thrust, torque
        data.ctrl[0] = thrust
        data.ctrl[1] = torque
        warnings_before = self._warning_count()
        qpos, qvel, xfrc = self._qpos, self._qvel, self._xfrc
        surfaces = self._surfaces
        slip = self._slip_drag_per_thrust * thrust
        wind = self.wind
        constant_wind = wind.is_constant
        if constant_wind:
            wx, wz = wind.velocity(data.time, 0.0, 0.0)
        sqrt, atan2, cos, sin, pi, two_pi = math.sqrt, math.atan2, math.cos, math.sin, math.pi, 2.0 * math.pi
        step1, step2 = mujoco.mj_step1, mujoco.mj_step2
        contact_speed = 0.0
        for _ in range(self.frame_skip):
            step1(model, data)
            x, z, th = qpos.tolist()
            vx, vz, q = qvel.tolist()
            if data.ncon:  # ground contact found by this substep's collision detection
                contact_speed = max(contact_speed, sqrt(vx * vx + vz * vz))
            c, s = cos(th), sin(th)
            if not constant_wind:
                wx, wz = wind.velocity(data.time, x, z)
            fx, fz, moment = -slip * c, -slip * s, 0.0
            for x_ac, half_rho_area, coefficients in surfaces:
                # air-relative velocity of the aerodynamic centre r = x_ac n: v + q x_ac b - wind
                ax = vx - q * x_ac * s - wx
                az = vz + q * x_ac * c - wz
                speed = sqrt(ax * ax + az * az)
                if speed > 1e-12:
                    cl, cd = coefficients((th - atan2(az, ax) + pi) % two_pi - pi)  # α in [-π, π)
                    k = half_rho_area * speed
                    sfx = k * (-cl * az - cd * ax)
                    sfz = k * (cl * ax - cd * az)
                    fx += sfx
                    fz += sfz
                    moment += x_ac * (c * sfz - s * sfx)  # (r × F), nose-up positive
            xfrc[0] = fx
            xfrc[2] = fz
            xfrc[4] = -moment  # nose-up is about world -y
            step2(model, data)
        self.contact_speed = contact_speed
        return self._warning_count() == warnings_before

    def _warning_count(self) -> int:
        w_pos, w_vel, w_acc = self._warnings
        return w_pos.number + w_vel.number + w_acc.number

    # --- reporting (not on the hot path) ---------------------------------------------------

    def wind_velocity(self) -> tuple[float, float]:
        """Wind at the aircraft now [m/s] (world)."""
        x, z, *_ = self._qpos.tolist()
        return self.wind.velocity(self.data.time, x, z)

    def surface_forces(self, count: int | None = None) -> list[SurfaceForces]:
        """Lift and drag of each surface (or of the first ``count``) at the current state, as
        the aerodynamics of the next substep see them."""
        x, z, th, vx, vz, q = self.state_tuple()
        c, s = math.cos(th), math.sin(th)
        wx, wz = self.wind_velocity()
        out = []
        for surface, (x_ac, half_rho_area, coefficients) in zip(self.airframe.surfaces[:count], self._surfaces):
            ax = vx - q * x_ac * s - wx
            az = vz + q * x_ac * c - wz
            speed = math.hypot(ax, az)
            alpha = wrap_angle(th - math.atan2(az, ax)) if speed > 1e-12 else 0.0
            cl, cd = coefficients(alpha)
            k = half_rho_area * speed
            out.append(
                SurfaceForces(
                    name=surface.name,
                    point=(x + x_ac * c, z + x_ac * s),
                    alpha=alpha,
                    airspeed=speed,
                    lift=(-k * cl * az, k * cl * ax),
                    drag=(-k * cd * ax, -k * cd * az),
                )
            )
        return out

    @property
    def in_contact(self) -> bool:
        """True when the aircraft touches the ground."""
        return self.data.ncon > 0

    @property
    def applied_thrust(self) -> float:
        return self._thrust

    @property
    def applied_torque(self) -> float:
        return self._torque
