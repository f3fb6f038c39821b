"""The aerodynamic wrench and the planar equations of motion, on floats and arrays.

The wrench is the compiled one (``envs/physics/native/aero_model.h``) that the MuJoCo plugin applies at
every integrator stage: every surface's lift and drag at its aerodynamic centre with the
air-relative velocity of that point (wind subtracted), their moment ``r × F`` about the centre
of mass, and the slipstream drag of Casau (4)–(5). For controllers, planners, plots and tests.

States are ``(x, z, theta, vx, vz, q)`` in the project frame (:mod:`tailsitter.envs.frames`),
SI units: [m, m, rad, m/s, m/s, rad/s].
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numpy as np

from tailsitter.envs.physics import native_aero
from tailsitter.envs.physics.airframes import Airframe


@lru_cache(maxsize=64)
def airframe_params(airframe: Airframe) -> np.ndarray:
    """The compiled parameter array of ``airframe`` (cached; airframes are frozen)."""
    params = airframe.native_params()
    params.flags.writeable = False
    return params


def aerodynamic_wrench(airframe: Airframe, states, wind=(0.0, 0.0), thrust=0.0, aero_scale=1.0):
    """Aerodynamic force (world) and nose-up moment about the CoM, for arrays of states.

    Args:
        states: ``(..., 6)`` array.
        wind: ``(..., 2)`` or ``(2,)`` world wind velocity [m/s].
        thrust: scalar or ``(...)`` [N], for the slipstream drag (Casau (4)–(5)).
        aero_scale: multiplier of every aerodynamic force [-] (scalar or ``(...)``).

    Returns:
        ``(F_x, F_z, M)`` arrays of shape ``(...)`` [N, N, N·m].
    """
    out = native_aero.wrench(airframe_params(airframe), states, wind, thrust, aero_scale)
    return out[..., 0], out[..., 1], out[..., 2]


def aerodynamic_wrench_at(
    airframe: Airframe, theta: float, vx: float, vz: float, q: float, wind=(0.0, 0.0), thrust: float = 0.0
) -> tuple[float, float, float]:
    """:func:`aerodynamic_wrench` for one state, as floats ``(F_x [N], F_z [N], M [N·m])``."""
    out = native_aero.wrench(airframe_params(airframe), (0.0, 0.0, theta, vx, vz, q), wind, thrust)
    return float(out[0]), float(out[1]), float(out[2])


class SurfaceState(NamedTuple):
    """Aerodynamic state of one surface (world frame, SI)."""

    name: str
    point: tuple[float, float]
    """aerodynamic centre (x, z) [m]"""
    alpha: float
    """angle of attack [rad]"""
    airspeed: float
    """air-relative speed of the aerodynamic centre [m/s]"""
    lift: tuple[float, float]
    """lift force (x, z) [N]"""
    drag: tuple[float, float]
    """drag force (x, z) [N]"""


def surface_states(airframe: Airframe, state, per_surface) -> list[SurfaceState]:
    """Per-surface outputs ``(S, 6)`` of the compiled wrench (:data:`native_aero.SURFACE_OUT_FIELDS`)
    at ``state`` as :class:`SurfaceState` records, with each surface's point in the world."""
    x, z, theta = float(state[0]), float(state[1]), float(state[2])
    c, s = np.cos(theta), np.sin(theta)
    out = []
    for surface, (alpha, speed, lx, lz, dx, dz) in zip(airframe.surfaces, np.asarray(per_surface).tolist()):
        point = (x + surface.x_ac * float(c), z + surface.x_ac * float(s))
        out.append(SurfaceState(surface.name, point, alpha, speed, (lx, lz), (dx, dz)))
    return out


def surface_forces(airframe: Airframe, state, wind=(0.0, 0.0), thrust: float = 0.0) -> list[SurfaceState]:
    """Lift and drag of each surface at one state ``(x, z, theta, vx, vz, q)`` with ``wind`` [m/s]."""
    _, per_surface = native_aero.wrench(airframe_params(airframe), state, wind, thrust, surfaces=True)
    return surface_states(airframe, state, per_surface)


def state_derivative(airframe: Airframe, states, thrust, torque, wind=(0.0, 0.0)):
    """d/dt of ``(x, z, theta, vx, vz, q)`` for arrays of states, thrust [N] and torque [N·m].

    The compiled generalized force that the plugin applies (``ts_applied_wrench``: the aerodynamic
    wrench, thrust along the nose on a line through the CoM, the torque, which also pushes with
    ``ε τ`` along ``-b``, Hauser's coupling, zero for real airframes) over the airframe's mass and
    pitch inertia; gravity is ``-g ẑ``. ``thrust``, ``torque`` and ``wind`` ``(..., 2)`` broadcast
    against the states' leading shape.
    """
    return native_aero.state_derivative(airframe_params(airframe), airframe.mass, airframe.inertia_yy,
                                        airframe.gravity, states, thrust, torque, wind)


def elevator_moment(airframe: Airframe, states, deflection, wind=(0.0, 0.0), thrust=0.0):
    """The moment [N·m] of a surface elevator deflected by ``deflection`` [rad] (positive nose-up)
    at ``states`` ``(..., 6)``: its surface's moment in the local free stream and the slipstream
    of ``thrust`` [N] (Casau (4)-(5)) minus the moment at zero deflection (the compiled model the
    plugin flies). ``ValueError`` for an airframe whose pitch action is a torque."""
    if airframe.elevator is None:
        raise ValueError(f"airframe {airframe.name!r} has no surface elevator (its pitch action is a torque)")
    _, moment = native_aero.wrench(airframe_params(airframe), states, wind, thrust, deflection=deflection,
                                   elevator_moment=True)
    return moment
