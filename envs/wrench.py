"""Vectorised aerodynamic wrench and planar equations of motion for arrays of states.

The same physics as the simulator's per-substep loop (:meth:`tailsitter.envs.sim.Simulator.step`),
in numpy over arrays of states: for controllers, planners, batch evaluation and plots. A test
checks both agree to rounding.

States are arrays ``(..., 6)`` of ``(x, z, theta, vx, vz, q)`` in the project frame
(:mod:`tailsitter.envs.frames`), SI units.
"""

from __future__ import annotations

import math

import numpy as np

from .airframes import Airframe


def aerodynamic_wrench_at(
    airframe: Airframe, theta: float, vx: float, vz: float, q: float, wind=(0.0, 0.0), thrust: float = 0.0
) -> tuple[float, float, float]:
    """Scalar :func:`aerodynamic_wrench` for one state (floats, :mod:`math`): ``(F_x, F_z, M)``."""
    c, s = math.cos(theta), math.sin(theta)
    rho = airframe.air_density
    fx = fz = moment = 0.0
    for surface in airframe.surfaces:
        x_ac = surface.x_ac
        ax = vx - q * x_ac * s - wind[0]
        az = vz + q * x_ac * c - wind[1]
        speed = math.hypot(ax, az)
        if speed > 1e-12:
            alpha = (theta - math.atan2(az, ax) + math.pi) % (2 * math.pi) - math.pi
            cl, cd = surface.coefficients.coefficients(alpha)
            k = 0.5 * rho * surface.area * speed
            sfx = k * (-cl * az - cd * ax)
            sfz = k * (cl * ax - cd * az)
            fx += sfx
            fz += sfz
            moment += x_ac * (c * sfz - s * sfx)
        if surface.slipstream_area > 0 and thrust:
            slip = thrust * surface.slipstream_area * surface.coefficients.coefficients(0.0)[1] / (
                2.0 * airframe.propeller_disk_area
            )
            fx -= slip * c
            fz -= slip * s
    return fx, fz, moment


def aerodynamic_wrench(airframe: Airframe, states, wind=(0.0, 0.0), thrust=0.0):
    """Aerodynamic force (world) and nose-up moment about the CoM, for arrays of states.

    Args:
        states: ``(..., 6)`` array.
        wind: ``(..., 2)`` or ``(2,)`` world wind velocity [m/s].
        thrust: scalar or ``(...)`` [N], for the slipstream drag (Casau (4)–(5)).

    Returns:
        ``(F_x, F_z, M)`` arrays of shape ``(...)`` [N, N, N·m].
    """
    s = np.asarray(states, dtype=float)
    if s.shape[-1] != 6:
        raise ValueError(f"states must have shape (..., 6) = (x, z, theta, vx, vz, q), got {s.shape}")
    w = np.asarray(wind, dtype=float)
    if w.shape[-1] != 2:
        raise ValueError(f"wind must have shape (..., 2) = (wx, wz), got {w.shape}")
    th, vx, vz, q = s[..., 2], s[..., 3], s[..., 4], s[..., 5]
    c, sn = np.cos(th), np.sin(th)
    fx = np.zeros_like(th)
    fz = np.zeros_like(th)
    moment = np.zeros_like(th)
    rho = airframe.air_density
    for surface in airframe.surfaces:
        ax = vx - q * surface.x_ac * sn - w[..., 0]
        az = vz + q * surface.x_ac * c - w[..., 1]
        speed = np.hypot(ax, az)
        cl, cd = surface.coefficients.coefficients_array(np.mod(th - np.arctan2(az, ax) + np.pi, 2 * np.pi) - np.pi)
        k = 0.5 * rho * surface.area * speed
        sfx = k * (-cl * az - cd * ax)
        sfz = k * (cl * ax - cd * az)
        fx = fx + sfx
        fz = fz + sfz
        moment = moment + surface.x_ac * (c * sfz - sn * sfx)
        if surface.slipstream_area > 0:
            cd0 = surface.coefficients.coefficients_array(0.0)[1]
            slip = np.asarray(thrust, dtype=float) * surface.slipstream_area * cd0 / (2.0 * airframe.propeller_disk_area)
            fx = fx - slip * c
            fz = fz - slip * sn
    return fx, fz, moment


def state_derivative(airframe: Airframe, states, thrust, torque, wind=(0.0, 0.0)):
    """d/dt of ``(x, z, theta, vx, vz, q)`` for arrays of states, thrust [N] and torque [N·m].

    Thrust acts along the nose on a line through the CoM; the torque also pushes with
    ``ε τ`` along ``-b`` (Hauser's coupling, zero for real airframes); gravity is ``-g ẑ``.
    """
    s = np.asarray(states, dtype=float)
    fx, fz, moment = aerodynamic_wrench(airframe, s, wind, thrust)
    th = s[..., 2]
    c, sn = np.cos(th), np.sin(th)
    thrust = np.asarray(thrust, dtype=float)
    torque = np.asarray(torque, dtype=float)
    eps = airframe.torque_force_coupling
    ax = (fx + thrust * c + eps * torque * sn) / airframe.mass
    az = (fz + thrust * sn - eps * torque * c) / airframe.mass - airframe.gravity
    qdot = (moment + torque) / airframe.inertia_yy
    return np.stack(np.broadcast_arrays(s[..., 3], s[..., 4], s[..., 5], ax, az, qdot), axis=-1)
