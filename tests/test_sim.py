"""The simulator against an independent reference: the same equations of motion integrated by scipy.

The reference writes the planar rigid-body equations directly (Newton-Euler in the world frame,
forces from Pucci (2) at each surface's aerodynamic centre, the point's velocity including q × r,
Casau's slipstream drag, Hauser's torque-force coupling for the PVTOL) and integrates them with
``solve_ivp`` (RK45, rtol 1e-10). MuJoCo integrates with semi-implicit Euler, a first-order method:
its global error grows like C·dt. We check (a) that the error at dt = 2 ms is below a bound that
matters for control (centimetres after seconds of flight), and (b) that it shrinks by ≈ 4× when
dt shrinks 4× — the signature of a first-order integrator of the *same* equations; a wrong force,
sign, moment arm or frame would leave an error that does not converge to zero.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tailsitter.envs.airframes import CASAU, PUCCI, PVTOL, Airframe
from tailsitter.envs.frames import pvtol_roll_to_pitch
from tailsitter.envs.sim import Simulator
from tailsitter.envs.wind import ConstantWind


def reference_rhs(airframe: Airframe, thrust: float, torque: float, wind=(0.0, 0.0)):
    m, inertia, g, rho = airframe.mass, airframe.inertia_yy, airframe.gravity, airframe.air_density
    surfaces = [(s.x_ac, s.area, s.coefficients, s.slipstream_area) for s in airframe.surfaces]

    def rhs(t, y):
        x, z, th, vx, vz, q = y
        n = np.array([math.cos(th), math.sin(th)])
        b = np.array([-math.sin(th), math.cos(th)])
        force = thrust * n + np.array([0.0, -m * g])
        moment = torque
        # Hauser/Consolini coupling: a torque also pushes along -b with epsilon * torque.
        force = force - airframe.torque_force_coupling * torque * b
        for x_ac, area, model, slip_area in surfaces:
            r = x_ac * n
            v_point = np.array([vx, vz]) + q * x_ac * b
            va = v_point - np.asarray(wind)
            speed = np.linalg.norm(va)
            alpha = th - math.atan2(va[1], va[0])
            cl, cd = model.coefficients_array(np.array([alpha]))
            f = 0.5 * rho * area * speed * (cl[0] * np.array([-va[1], va[0]]) - cd[0] * va)
            force = force + f
            moment += r[0] * f[1] - r[1] * f[0]
            if slip_area:
                up2 = thrust / (rho * airframe.propeller_disk_area)
                cd0 = model.coefficients_array(np.array([0.0]))[1][0]
                force = force - 0.5 * rho * up2 * slip_area * cd0 * n
        return [vx, vz, q, force[0] / m, force[1] / m, moment / inertia]

    return rhs


def simulate(airframe, state0, thrust, torque, duration, physics_dt, wind=(0.0, 0.0)):
    sim = Simulator(airframe, ConstantWind(*wind), physics_dt, physics_dt * 10)
    sim.reset(dict(zip(("x", "z", "theta", "vx", "vz", "q"), state0)), np.random.default_rng(0))
    steps = int(round(duration / sim.control_dt))
    for _ in range(steps):
        assert sim.step(thrust, torque)
    s = sim.state
    return np.array([s["x"], s["z"], sim.data.qpos[2], s["vx"], s["vz"], s["q"]])


def reference(airframe, state0, thrust, torque, duration, wind=(0.0, 0.0)):
    sol = solve_ivp(reference_rhs(airframe, thrust, torque, wind), (0, duration), state0, rtol=1e-10, atol=1e-10)
    return sol.y[:, -1]


CASES = {
    # unpowered glide of the point-mass Pucci airframe from level flight at 15 m/s
    "pucci_glide": (PUCCI, [0.0, 100.0, 0.1, 15.0, 0.0, 0.0], 0.0, 0.0, 3.0, (0.0, 0.0)),
    # powered climb at 0.6 m g, nose 0.3 rad up, into a 3 m/s head wind
    "pucci_climb": (PUCCI, [0.0, 100.0, 0.3, 20.0, 0.0, 0.0], 0.6 * PUCCI.weight, 0.0, 3.0, (-3.0, 0.0)),
    # Casau airframe: wing + stabiliser (moment r x F, pitch damping from q x r), slipstream
    "casau_pitching": (CASAU, [0.0, 50.0, 0.15, 14.0, 0.0, 0.0], 3.0, 0.05, 2.0, (0.0, 0.0)),
    # Casau hovering into a gusty side: alpha sweeps through the post-stall range
    "casau_hover_wind": (CASAU, [0.0, 50.0, math.pi / 2, 0.0, 0.0, 0.0], CASAU.weight, 0.0, 2.0, (4.0, -1.0)),
    # normalised PVTOL with the torque-force coupling
    "pvtol": (PVTOL, [0.0, 10.0, math.pi / 2 + 0.1, 0.2, 0.0, 0.0], 1.1, 0.05, 3.0, (0.0, 0.0)),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_matches_scipy_and_converges_first_order(case):
    airframe, state0, thrust, torque, duration, wind = CASES[case]
    ref = reference(airframe, state0, thrust, torque, duration, wind)
    coarse = simulate(airframe, state0, thrust, torque, duration, 0.002, wind)
    fine = simulate(airframe, state0, thrust, torque, duration, 0.0005, wind)
    err_coarse = np.abs(coarse - ref)
    err_fine = np.abs(fine - ref)
    scale = max(1.0, float(np.max(np.abs(ref[3:5]))))  # velocities set the size of position errors
    # (a) at the default 2 ms step: position within 5 cm per 10 m/s of speed, velocity 2 cm/s per 10 m/s,
    #     pitch within 2 mrad after 2-3 s of flight
    assert np.all(err_coarse[:2] < 0.005 * scale * duration), (coarse, ref)
    assert np.all(err_coarse[3:5] < 0.002 * scale * duration), (coarse, ref)
    assert err_coarse[2] < 2e-3 and err_coarse[5] < 5e-3, (coarse, ref)
    # (b) first-order convergence: the error shrinks ~4x for a 4x smaller step (3x..5x allowed)
    total_coarse, total_fine = np.linalg.norm(err_coarse), np.linalg.norm(err_fine)
    if total_coarse > 1e-9:
        assert 3.0 < total_coarse / total_fine < 5.0, (total_coarse, total_fine)


def test_pvtol_matches_consolini_equations_in_hauser_coordinates():
    """Consolini (1) integrated in Hauser's own coordinates, converted through frames.py."""
    mu_over_inertia = 1.0 / PVTOL.inertia_yy
    eps, g = PVTOL.torque_force_coupling, PVTOL.gravity
    u1, u2 = 1.05, 0.03  # thrust per unit mass, torque

    def rhs(t, x):
        return [x[1], -u1 * math.sin(x[4]) + eps * u2 * math.cos(x[4]), x[3],
                -g + u1 * math.cos(x[4]) + eps * u2 * math.sin(x[4]), x[5], mu_over_inertia * u2]

    x0 = [0.0, 0.1, 10.0, 0.0, 0.05, 0.0]
    sol = solve_ivp(rhs, (0, 3.0), x0, rtol=1e-11, atol=1e-11).y[:, -1]
    state0 = [x0[0], x0[2], pvtol_roll_to_pitch(x0[4]), x0[1], x0[3], x0[5]]
    ours = simulate(PVTOL, state0, u1 * PVTOL.mass, u2, 3.0, 0.0005)
    hauser_as_ours = [sol[0], sol[2], pvtol_roll_to_pitch(sol[4]), sol[1], sol[3], sol[5]]
    np.testing.assert_allclose(ours, hauser_as_ours, atol=3e-3)


def test_forces_are_recomputed_every_substep():
    """Holding the aerodynamic force over a control period (as MujocoEnv.do_simulation does) is
    measurably different from recomputing it each substep; our result must match the per-substep
    reference at dt, not the held-force one."""
    airframe, state0, thrust, torque, duration, wind = CASES["casau_pitching"]
    ref = reference(airframe, state0, thrust, torque, duration, wind)
    sim = Simulator(airframe, ConstantWind(), 0.002, 0.04)  # 20 substeps per control step
    sim.reset(dict(zip(("x", "z", "theta", "vx", "vz", "q"), state0)), np.random.default_rng(0))
    for _ in range(int(round(duration / 0.04))):
        sim.step(thrust, torque)
    s = sim.state
    # measured: per-substep forces 3.9e-5 rad and 0.018 m; forces held over the 40 ms control
    # period (what do_simulation does) 1.3e-3 rad and 0.080 m
    assert abs(s["theta"] - ref[2]) < 3e-4 and abs(s["z"] - ref[1]) < 0.035


def test_control_dt_must_be_a_multiple_of_physics_dt():
    with pytest.raises(ValueError, match="integer multiple"):
        Simulator(PUCCI, ConstantWind(), 0.002, 0.003)
    with pytest.raises(ValueError, match="positive"):
        Simulator(PUCCI, ConstantWind(), 0.002, -0.02)
    with pytest.raises(ValueError, match="physics_dt"):
        Simulator(PUCCI, ConstantWind(), 0.0, 0.02)
