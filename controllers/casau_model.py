"""The controllers' nominal model of a planar tail-sitter, and Casau's state variables.

The model is the simulator's equations without wind (or with a constant wind, for offline
validation), written from an :class:`~tailsitter.envs.physics.airframes.Airframe`:

- thrust ``T`` along the nose ``n = (cos θ, sin θ)``, gravity ``-m g ẑ``;
- every lifting surface at ``r = x_ac n`` sees ``v + q x_ac b - wind`` (``b = (-sin θ, cos θ)``),
  ``α = θ - atan2(v_air_z, v_air_x)``, force ``½ρA|v_air| [c_L (-v_air_z, v_air_x) - c_D v_air]``,
  nose-up moment ``x_ac (cos θ F_z - sin θ F_x)``;
- Casau (4)-(5) slipstream drag on the washed area: ``T A_p,hs c_D(0) / (2 A_p)`` along ``-n``;
- ``I_yy q̇ = τ + M_passive``, ``τ`` the elevator moment (the action), ``M_passive`` the moment of
  the surfaces' own lift and drag (for ``casau``: the horizontal stabiliser at x_ac = -0.56 m).

Casau's variables (the ONE conversion between the project frame and Casau's NED/body frame,
through :mod:`tailsitter.envs.frames`): ``ξ = (u, w, q, θ, x_c, z_c)`` with ``u`` the body
velocity along the nose, ``w`` along the body z axis pointing to the belly (``w = -v·b``),
``θ_c = θ`` (hover 90°), ``x_c = x`` and ``z_c = -z`` (NED, z down). In these variables
(Casau (6)): ``u̇ = (X + T_eff)/m - g sin θ - q w``, ``ẇ = Z/m + g cos θ + q u``, ``θ̇ = q``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tailsitter.envs.frames import casau_body_to_world_velocity, world_to_casau, world_velocity_to_casau_body
from tailsitter.envs.physics.airframes import Airframe
from tailsitter.envs.physics.wrench import aerodynamic_wrench_at

# Indices of Casau's state vector ξ.
U, W, Q, TH, XC, ZC = range(6)


def world_to_casau_state(x: float, z: float, theta: float, vx: float, vz: float, q: float) -> np.ndarray:
    """Project-frame state -> Casau's ξ = (u [m/s], w [m/s], q [rad/s], θ [rad], x_c [m], z_c [m]).

    u = v·n (nose), w = -v·b (towards the belly), θ_c = θ, (x_c, z_c) = (x, -z) (NED).
    """
    u, w = world_velocity_to_casau_body(vx, vz, theta)
    x_c, z_c = world_to_casau(x, z)
    return np.array([u, w, q, theta, x_c, z_c], dtype=float)


def casau_to_world_state(xi: np.ndarray) -> tuple[float, float, float, float, float, float]:
    """Casau's ξ (SI, see :func:`world_to_casau_state`) -> project-frame ``(x, z [m], theta [rad], vx, vz [m/s], q [rad/s])``."""
    u, w, q, theta, x_c, z_c = (float(v) for v in xi)
    vx, vz = casau_body_to_world_velocity(u, w, theta)
    return x_c, -z_c, theta, vx, vz, q


@dataclass(frozen=True)
class NominalModel:
    """Planar rigid-body + aerodynamics model of an airframe (see the module docstring)."""

    airframe: Airframe

    @property
    def mass(self) -> float:
        """m [kg]."""
        return self.airframe.mass

    @property
    def inertia(self) -> float:
        """I_yy [kg·m²]."""
        return self.airframe.inertia_yy

    @property
    def gravity(self) -> float:
        """g [m/s²]."""
        return self.airframe.gravity

    @property
    def thrust_efficiency(self) -> float:
        """Fraction of the thrust left after the slipstream drag on the washed area, 1 - A_p,hs c_D(0)/(2 A_p)."""
        af = self.airframe
        if not af.propeller_disk_area:
            return 1.0
        loss = sum(
            s.slipstream_area * s.coefficients.coefficients(0.0)[1] / (2.0 * af.propeller_disk_area)
            for s in af.surfaces
            if s.slipstream_area > 0
        )
        return 1.0 - loss

    # --- project frame -------------------------------------------------------------------

    def aero_wrench(self, theta: float, vx: float, vz: float, q: float,
                    wind: tuple[float, float] = (0.0, 0.0)) -> tuple[float, float, float]:
        """World aerodynamic force (F_x, F_z) [N] and nose-up moment [N·m] of all surfaces (no slipstream)
        at pitch θ [rad], velocity (vx, vz) [m/s], pitch rate q [rad/s] in the wind (x, z) [m/s]."""
        return aerodynamic_wrench_at(self.airframe, theta, vx, vz, q, wind)  # slipstream: thrust_efficiency

    def world_derivatives(self, state, thrust: float, torque: float, wind: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
        """d/dt of the project-frame state ``(x, z [m], theta [rad], vx, vz [m/s], q [rad/s])`` for thrust [N],
        torque [N·m] and the wind (x, z) [m/s]."""
        _, _, theta, vx, vz, q = (float(v) for v in state)
        fx, fz, moment = self.aero_wrench(theta, vx, vz, q, wind)
        t_eff = thrust * self.thrust_efficiency
        m = self.mass
        ax = (fx + t_eff * math.cos(theta)) / m
        az = (fz + t_eff * math.sin(theta)) / m - self.gravity
        return np.array([vx, vz, q, ax, az, (torque + moment) / self.inertia])

    # --- Casau's variables ------------------------------------------------------------------

    def passive_moment(self, xi: np.ndarray) -> float:
        """Nose-up moment of the surfaces' lift and drag [N·m] at Casau state ξ = (u, w [m/s], q [rad/s], θ [rad], x_c, z_c [m]) (no wind)."""
        _, _, theta, vx, vz, q = casau_to_world_state(xi)
        return self.aero_wrench(theta, vx, vz, q)[2]

    def casau_derivatives(self, xi: np.ndarray, thrust: float, torque: float,
                          wind: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
        """ξ̇ = f(ξ, T, τ) in Casau's variables, Casau (6) with our aerodynamics.

        ξ = (u, w [m/s], q [rad/s], θ [rad], x_c, z_c [m]), thrust T [N], elevator moment τ [N·m], wind (x, z) [m/s] in the project frame.

        u̇ = a·n - q w and ẇ = -a·b + q u follow from u = v·n, w = -v·b, ṅ = q b, ḃ = -q n.
        """
        u, w, q, theta = float(xi[U]), float(xi[W]), float(xi[Q]), float(xi[TH])
        state = casau_to_world_state(xi)
        d = self.world_derivatives(state, thrust, torque, wind)
        c, s = math.cos(theta), math.sin(theta)
        ax, az = d[3], d[4]
        return np.array([
            ax * c + az * s - q * w,
            -(-ax * s + az * c) + q * u,
            d[5],
            q,
            d[0],
            -d[1],
        ])

    def h_uw(self, u: float, w: float, q: float, theta: float) -> tuple[float, float]:
        """Casau (8): ``h_u = u̇ - T_eff/m`` and ``h_w = ẇ`` at zero thrust [m/s²], at body velocities
        u, w [m/s], pitch rate q [rad/s] and pitch θ [rad]."""
        d = self.casau_derivatives(np.array([u, w, q, theta, 0.0, 0.0]), 0.0, 0.0)
        return float(d[U]), float(d[W])

    def thrust_for(self, tau_u: float) -> float:
        """Thrust [N] that gives the specific thrust τ_u = T_eff/m [m/s²] along the nose."""
        return self.mass * tau_u / self.thrust_efficiency

    def torque_for(self, tau_q: float, xi: np.ndarray) -> float:
        """Elevator moment [N·m] that gives the pitch acceleration τ_q [rad/s²] at ξ = (u, w [m/s], q [rad/s], θ [rad], x_c, z_c [m]) (cancels M_passive)."""
        return self.inertia * tau_q - self.passive_moment(xi)
