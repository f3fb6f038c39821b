"""Every frame and sign convention of the project, written once.

Project frame (MuJoCo world), used by the simulator, the environments, the observations and
``env.unwrapped.state``::

    z (up)
    ^        nose / thrust direction  n = (cos θ, sin θ)
    |       /
    |      /  θ  (pitch, positive nose-up, radians)
    |     /_____________
    +------------------------> x (forward, horizontal)

- World axes: x forward (horizontal), z up, gravity (0, 0, -g). The aircraft moves in the x–z plane.
- Body axes: body x = nose = thrust direction = wing zero-lift line; body z = "belly-to-back",
  ``b = (-sin θ, cos θ)`` in the world. At θ = 0 the body frame equals the world frame.
- Pitch θ: angle from world +x to the body x axis, positive nose-up. It is a MuJoCo hinge about
  the world -y axis, so that positive qpos is nose-up. Hover (nose up) is θ = π/2; level flight is
  θ ≈ 0. Pitch rate q = dθ/dt, positive nose-up.
- Velocities ``vx, vz`` are world-frame velocities of the centre of mass [m/s].
- Air-relative velocity ``v_air = v - wind``. Flight-path angle ``γ = atan2(v_air_z, v_air_x)``.
- Angle of attack ``α = wrap(θ - γ)`` in [-π, π): positive when the air comes from below the nose.
  A vertical descent in hover (θ = π/2, v = (0, -V)) has α = -π (air from the tail).
- Lift acts along ``v_air`` rotated by +90° in the x–z plane, ``(-v_air_z, v_air_x)/|v_air|``
  (upwards in level flight); drag acts along ``-v_air``.
- Pitch moment ``M`` is about the body's pitch axis, positive nose-up [N·m]. In MuJoCo's world
  frame that is a torque of ``-M`` about +y.

The papers' conventions are converted here, each by one named function:

- Pucci et al.: inertial axes (i0, j0) with i0 pointing *down* (along gravity) and j0 horizontal
  forward; θ_p = 0 is the thrust pointing up; the thrust is ``-T i`` (i the body axis).
  World (x, z) = (p2, -p1) and θ = θ_p + π/2.
- Casau et al.: NED inertial frame, body x to the nose, body z down; θ_c = 90° in hover.
  World (x, z) = (x_c, -z_c); θ = θ_c; body velocities u = v·n, w = -v·b.
- Consolini et al. (Hauser's PVTOL): x horizontal, y up, roll x5 = 0 with the thrust up.
  World (x, z) = (x1, x3) and θ = x5 + π/2.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

HOVER_PITCH = math.pi / 2
"""Pitch of the hover attitude (nose up) [rad]."""


class State(NamedTuple):
    """The planar state in the project frame: position ``x``, ``z`` [m], pitch ``theta`` [rad]
    (wrapped to [-π, π) where a simulator gives it), world velocity ``vx``, ``vz`` [m/s], pitch
    rate ``q`` [rad/s]."""

    x: float
    z: float
    theta: float
    vx: float
    vz: float
    q: float


def wrap_angle(angle: float) -> float:
    """Wrap an angle [rad] to [-π, π)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def wrap_angle_array(angle: np.ndarray) -> np.ndarray:
    """Vectorised :func:`wrap_angle`."""
    return np.mod(np.asarray(angle, dtype=float) + np.pi, 2.0 * np.pi) - np.pi


def nose_axis(theta: float) -> tuple[float, float]:
    """Unit vector of the body x axis (nose, thrust) in the world (x, z)."""
    return math.cos(theta), math.sin(theta)


def belly_to_back_axis(theta: float) -> tuple[float, float]:
    """Unit vector of the body z axis in the world (x, z)."""
    return -math.sin(theta), math.cos(theta)


def world_to_body(vx: float, vz: float, theta: float) -> tuple[float, float]:
    """World-frame velocity -> body components (along nose, along body z)."""
    c, s = math.cos(theta), math.sin(theta)
    return c * vx + s * vz, -s * vx + c * vz


def body_to_world(vb_x: float, vb_z: float, theta: float) -> tuple[float, float]:
    """Body components (along nose, along body z) -> world-frame vector."""
    c, s = math.cos(theta), math.sin(theta)
    return c * vb_x - s * vb_z, s * vb_x + c * vb_z


def angle_of_attack(theta: float, v_air_x: float, v_air_z: float) -> float:
    """Angle of attack α = wrap(θ - atan2(v_air_z, v_air_x)) [rad], in [-π, π)."""
    return wrap_angle(theta - math.atan2(v_air_z, v_air_x))


# --- Pucci et al.: (i0 down, j0 forward), theta_p = 0 thrust up --------------------------------


def world_to_pucci(x: float, z: float) -> tuple[float, float]:
    """World (x, z) -> Pucci's inertial coordinates (p1 down, p2 forward)."""
    return -z, x


def pucci_to_world(p1: float, p2: float) -> tuple[float, float]:
    """Pucci's inertial coordinates (p1 down, p2 forward) -> world (x, z)."""
    return p2, -p1


def pitch_to_pucci(theta: float) -> float:
    """Project pitch θ -> Pucci's θ_p (0 = thrust up), wrapped to [-π, π)."""
    return wrap_angle(theta - math.pi / 2)


def pucci_to_pitch(theta_p: float) -> float:
    """Pucci's θ_p -> project pitch θ, wrapped to [-π, π)."""
    return wrap_angle(theta_p + math.pi / 2)


# --- Casau et al.: NED, theta_c = 90 deg in hover ------------------------------------------------


def world_to_casau(x: float, z: float) -> tuple[float, float]:
    """World (x, z) -> Casau's NED (x north/forward, z down)."""
    return x, -z


def world_velocity_to_casau_body(vx: float, vz: float, theta: float) -> tuple[float, float]:
    """World velocity -> Casau's body velocities (u along the nose, w towards the belly)."""
    u, w_up = world_to_body(vx, vz, theta)
    return u, -w_up


def casau_body_to_world_velocity(u: float, w: float, theta: float) -> tuple[float, float]:
    """Casau's body velocities (u, w down-body) -> world velocity (vx, vz)."""
    return body_to_world(u, -w, theta)


# --- Consolini et al. / Hauser PVTOL: (x1 horizontal, x3 up), x5 = 0 thrust up ------------------


def pitch_to_pvtol_roll(theta: float) -> float:
    """Project pitch θ -> PVTOL roll x5 (0 = thrust up), wrapped to [-π, π)."""
    return wrap_angle(theta - math.pi / 2)


def pvtol_roll_to_pitch(roll: float) -> float:
    """PVTOL roll x5 -> project pitch θ, wrapped to [-π, π)."""
    return wrap_angle(roll + math.pi / 2)
