"""The papers' formulas and the planar equations of motion, re-typed here independently of the
package (plain Python and ``math``; no code of ``tailsitter`` is used for any number).

- Pucci et al. (17), (19), (21), (22) with the parameters (23); Casau et al.'s Beard–McLain blend
  with our stated full-range drag (README).
- One lifting surface: force ``½ ρ A |v_a| (c_L v_a⊥ − c_D v_a)`` at its aerodynamic centre
  ``r = x_ac n`` with the point's air velocity ``v + q × r − w``; moment ``r × F``.
- Casau (4)–(5) slipstream drag ``½ ρ u_p² A_p,hs c_D(0)`` along −n with ``u_p² = T / (ρ A_p)``.
- Newton–Euler for the planar body: thrust along n, Hauser's ``ε τ`` along −b, gravity −g ẑ.
"""

from __future__ import annotations

import math

DEG = math.pi / 180.0


def ref_wrap(a: float) -> float:
    """[-π, π) by repeated shifting (deliberately not fmod / %)."""
    while a >= math.pi:
        a -= 2 * math.pi
    while a < -math.pi:
        a += 2 * math.pi
    return a


def ref_17(a, c0, c1):
    return c1 * math.sin(2 * a), c0 + 2 * c1 * math.sin(a) ** 2


def ref_19(a, c0, c2, c3):
    den = (c2 - c3) * math.cos(a) ** 2 + c3
    return 0.5 * c2**2 / den * math.sin(2 * a), c0 + c2 * c3 / den * math.sin(a) ** 2


def ref_21(ab, k, a):
    a = ref_wrap(a)
    return (1 + math.tanh(k * ab**2 - k * a**2)) / (1 + math.tanh(k * ab**2))


def ref_22(a, c0, c1, c2, c3, ab, kl, kd):
    """Pucci (22); ``ab`` = ᾱ in radians."""
    a = ref_wrap(a)
    cls, cds = ref_19(a, c0, c2, c3)
    cll, cdl = ref_17(a, c0, c1)
    sl, sd = ref_21(ab, kl, a), ref_21(ab, kd, a)
    return cls * sl + cll * (1 - sl), cds * sd + cdl * (1 - sd)


def ref_beard_mclain(a, M=8.9372, a0=0.1426, cl0=0.0, cla=5.5370, cd0=0.0196, k=0.0112):
    a = ref_wrap(a)
    num = 1 + math.exp(-M * (a - a0)) + math.exp(M * (a + a0))
    den = (1 + math.exp(-M * (a - a0))) * (1 + math.exp(M * (a + a0)))
    chi = num / den
    lin = cl0 + cla * a
    cl = (1 - chi) * lin + chi * 2 * math.copysign(1.0, a) * math.sin(a) ** 2 * math.cos(a)
    cd = cd0 + (1 - chi) * k * lin**2 + chi * 2 * abs(math.sin(a)) ** 3
    return cl, cd


def ref_coefficients(model, alpha: float) -> tuple[float, float]:
    """The reference formula for a model of ``tailsitter.envs.physics.aero``, chosen by its class name and
    fed with its public parameters (not its code)."""
    name = type(model).__name__
    if name == "BlendedNacaModel":
        return ref_22(alpha, model.c0, model.c1, model.c2, model.c3, model.alpha_bar, model.k_lift, model.k_drag)
    if name == "BeardMcLainModel":
        return ref_beard_mclain(alpha, model.M, model.alpha0, model.cl0, model.cl_alpha, model.cd0, model.k)
    if name == "FlatPlateModel":
        return ref_17(ref_wrap(alpha), model.c0, model.c1)
    if name == "SmallAngleModel":
        return ref_19(ref_wrap(alpha), model.c0, model.c2, model.c3)
    raise TypeError(name)


def ref_surface_force(rho, area, x_ac, model, theta, vx, vz, q, wx, wz):
    """(lift_x, lift_z, drag_x, drag_z, alpha, airspeed) of one surface (world frame)."""
    nx, nz = math.cos(theta), math.sin(theta)
    bx, bz = -nz, nx
    vax = vx + q * x_ac * bx - wx  # v + q × r with r = x_ac n: q x_ac b
    vaz = vz + q * x_ac * bz - wz
    speed = math.sqrt(vax * vax + vaz * vaz)
    if speed == 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    alpha = ref_wrap(theta - math.atan2(vaz, vax))
    cl, cd = ref_coefficients(model, alpha)
    k = 0.5 * rho * area * speed
    return k * cl * (-vaz), k * cl * vax, -k * cd * vax, -k * cd * vaz, alpha, speed


def ref_wrench(airframe, theta, vx, vz, q, wx=0.0, wz=0.0, thrust=0.0):
    """Aerodynamic (F_x, F_z, M) about the CoM, all surfaces and the slipstream."""
    fx = fz = moment = 0.0
    nx, nz = math.cos(theta), math.sin(theta)
    rho = airframe.air_density
    for s in airframe.surfaces:
        lx, lz, dx, dz, _, _ = ref_surface_force(rho, s.area, s.x_ac, s.coefficients, theta, vx, vz, q, wx, wz)
        f = (lx + dx, lz + dz)
        fx += f[0]
        fz += f[1]
        rx, rz = s.x_ac * nx, s.x_ac * nz
        moment += rx * f[1] - rz * f[0]  # r × F about +y of the (x, z) plane, nose-up positive
        if s.slipstream_area > 0:
            up2 = thrust / (rho * airframe.propeller_disk_area)
            cd0 = ref_coefficients(s.coefficients, 0.0)[1]
            drag = 0.5 * rho * up2 * s.slipstream_area * cd0
            fx -= drag * nx
            fz -= drag * nz
    return fx, fz, moment


def reference_rhs(airframe, thrust: float, torque: float, wind=(0.0, 0.0)):
    """d/dt (x, z, θ, vx, vz, q) for constant thrust [N], torque [N·m] and wind [m/s]."""
    m, inertia, g, eps = airframe.mass, airframe.inertia_yy, airframe.gravity, airframe.torque_force_coupling

    def rhs(t, y):
        _x, _z, th, vx, vz, q = y
        fx, fz, moment = ref_wrench(airframe, th, vx, vz, q, wind[0], wind[1], thrust)
        nx, nz = math.cos(th), math.sin(th)
        bx, bz = -nz, nx
        ax = (fx + thrust * nx - eps * torque * bx) / m
        az = (fz + thrust * nz - eps * torque * bz) / m - g
        return [vx, vz, q, ax, az, (moment + torque) / inertia]

    return rhs
