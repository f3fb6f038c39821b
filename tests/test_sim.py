"""The simulator against an independent reference: the same equations integrated by scipy.

The reference (``tests/reference_model.py``) writes the planar rigid-body equations directly
(Newton–Euler in the world frame, forces from Pucci (2) at each surface's aerodynamic centre, the
point's velocity including q × r, Casau's slipstream drag, Hauser's torque–force coupling) in
plain Python and integrates them with ``solve_ivp`` (DOP853, rtol 1e-12). The simulator runs the
compiled wrench inside MuJoCo's step. We check (a) that the default integrator and step (RK4,
5 ms) fly open-loop flights to within 1e-5 of the distance flown over 5 s (the target is 1e-4),
(b) that the error has the order of the integrator (4 for RK4, 1 for semi-implicit Euler) — a
wrong force, sign, moment arm or frame would leave an error that does not converge — and (c)
that one RK4 step equals a hand-written RK4 step of the reference equations, so the wrench is
evaluated at every stage with that stage's state and time.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from reference_model import reference_rhs
from scipy.integrate import solve_ivp

from tailsitter.envs.frames import pvtol_roll_to_pitch
from tailsitter.envs.physics.airframes import CASAU, PUCCI, PVTOL
from tailsitter.envs.physics.native_aero import Slots
from tailsitter.envs.physics.sim import STATE_KEYS, Simulator
from tailsitter.envs.wind import ConstantWind, OneCosineGust
from tailsitter.scripts.bench_integrators import cases as integrator_cases

DURATION = 5.0


def simulate(airframe, state0, thrust, torque, duration, physics_dt, wind=(0.0, 0.0), integrator="RK4",
             control_dt=0.02):
    """Final state and distance flown [m]."""
    sim = Simulator(airframe, ConstantWind(*wind), physics_dt, control_dt, integrator=integrator)
    sim.reset(dict(zip(STATE_KEYS, state0)), np.random.default_rng(0))
    distance, last = 0.0, np.array(state0[:2], dtype=float)
    for _ in range(int(round(duration / sim.control_dt))):
        assert sim.step(thrust, torque)
        pos = sim.data.qpos[:2].copy()
        distance += float(np.hypot(*(pos - last)))
        last = pos
    return np.concatenate([sim.data.qpos, sim.data.qvel]), distance


def reference(airframe, state0, thrust, torque, duration, wind=(0.0, 0.0)):
    sol = solve_ivp(reference_rhs(airframe, thrust, torque, wind), (0, duration), state0, method="DOP853",
                    rtol=1e-12, atol=1e-12)
    return sol.y[:, -1]


def _cases():
    """The integrator benchmark's flights (glide, dive, powered climb, tumble on both airframes),
    and hovering into a gusty side wind: α sweeps through the post-stall range, slipstream on."""
    out = {name.replace(" ", "_"): case for name, case in integrator_cases().items()}
    out["casau_hover_wind"] = (CASAU, [0, 500, math.pi / 2, 0, 0, 0], CASAU.weight, 0.02, (4.0, -1.0))
    return out


CASES = _cases()


@pytest.mark.parametrize("case", sorted(CASES))
def test_default_integration_matches_the_independent_reference(case):
    airframe, state0, thrust, torque, wind = CASES[case]
    ref = reference(airframe, state0, thrust, torque, DURATION, wind)
    ours, distance = simulate(airframe, state0, thrust, torque, DURATION, 0.005, wind)
    assert distance > 20.0  # the premise: a real flight
    # measured: at most 2.5e-6 (the pucci tumble, q0 = 8 rad/s); the target is 1e-4
    assert np.hypot(*(ours[:2] - ref[:2])) <= 1e-5 * distance, (ours, ref)
    assert abs(ours[2] - ref[2]) < 1e-5 and np.all(np.abs(ours[3:] - ref[3:]) < 1e-4)


def test_rk4_error_is_fourth_order_and_euler_first_order():
    airframe, state0, thrust, torque, wind = CASES["pucci_dive"]
    ref = reference(airframe, state0, thrust, torque, DURATION, wind)

    def error(dt, integrator):
        ours, _ = simulate(airframe, state0, thrust, torque, DURATION, dt, wind, integrator)
        return float(np.linalg.norm(ours - ref))

    rk4_ratio = error(0.01, "RK4") / error(0.005, "RK4")
    euler_ratio = error(0.004, "Euler") / error(0.001, "Euler")
    assert 12.0 < rk4_ratio < 20.0, rk4_ratio  # 2^4 = 16 (measured 16)
    assert 3.0 < euler_ratio < 5.0, euler_ratio  # 4^1 = 4


def test_one_rk4_step_is_rk4_of_the_reference_equations_with_a_gust():
    """Every RK4 stage sees its own state and time: the wrench (and a gust, a function of time)
    are re-evaluated at the 4 stages. Written out here as Runge–Kutta's classical tableau."""
    gust = OneCosineGust(amplitude=6.0, direction=(0.6, 0.8), start=0.0, duration=0.05)
    h = 0.01
    sim = Simulator(CASAU, gust, h, h, integrator="RK4")
    y0 = np.array([0.0, 50.0, 0.4, 11.0, -1.0, 2.0])
    sim.reset(dict(zip(STATE_KEYS, y0)), np.random.default_rng(0))
    thrust, torque = 6.0, 0.3
    t0 = 0.012
    sim.data.time = t0  # and the aircraft's own clock, which the plugin reads
    sim.plugin_state[Slots.LOCAL_TIME] = sim.plugin_state[Slots.STEP_START] = t0

    def f(t, s):
        wx, wz = gust.velocity(t, 0.0, 0.0)
        return np.array(reference_rhs(CASAU, thrust, torque, (wx, wz))(t, s))

    y = y0.copy()
    for _ in range(3):  # into the gust, from a time that is not a step boundary
        sim.data.qpos[:], sim.data.qvel[:] = y[:3], y[3:]
        t = sim.data.time
        k1 = f(t, y)
        k2 = f(t + h / 2, y + h / 2 * k1)
        k3 = f(t + h / 2, y + h / 2 * k2)
        k4 = f(t + h, y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        assert sim.step(thrust, torque)
        np.testing.assert_allclose(np.concatenate([sim.data.qpos, sim.data.qvel]), y, rtol=1e-12, atol=1e-12)
    assert gust.velocity(t0 + 0.02, 0, 0) != (0.0, 0.0)  # the premise: the gust acted


def test_pvtol_matches_consolini_equations_in_hauser_coordinates():
    """Consolini (1) integrated in Hauser's own coordinates, converted through frames.py."""
    mu_over_inertia = 1.0 / PVTOL.inertia_yy
    eps, g = PVTOL.torque_force_coupling, PVTOL.gravity
    u1, u2 = 1.05, 0.03  # thrust per unit mass, torque

    def rhs(t, x):
        return [x[1], -u1 * math.sin(x[4]) + eps * u2 * math.cos(x[4]), x[3],
                -g + u1 * math.cos(x[4]) + eps * u2 * math.sin(x[4]), x[5], mu_over_inertia * u2]

    x0 = [0.0, 0.1, 10.0, 0.0, 0.05, 0.0]
    sol = solve_ivp(rhs, (0, 3.0), x0, rtol=1e-12, atol=1e-12).y[:, -1]
    state0 = [x0[0], x0[2], pvtol_roll_to_pitch(x0[4]), x0[1], x0[3], x0[5]]
    ours, _ = simulate(PVTOL, state0, u1 * PVTOL.mass, u2, 3.0, 0.005)
    hauser_as_ours = [sol[0], sol[2], pvtol_roll_to_pitch(sol[4]), sol[1], sol[3], sol[5]]
    np.testing.assert_allclose(ours, hauser_as_ours, atol=1e-9)


def test_control_dt_must_be_a_multiple_of_physics_dt():
    with pytest.raises(ValueError, match="integer multiple"):
        Simulator(PUCCI, ConstantWind(), 0.002, 0.003)
    with pytest.raises(ValueError, match="positive"):
        Simulator(PUCCI, ConstantWind(), 0.002, -0.02)
    with pytest.raises(ValueError, match="physics_dt"):
        Simulator(PUCCI, ConstantWind(), 0.0, 0.02)
    with pytest.raises(ValueError, match="integrator"):
        Simulator(PUCCI, ConstantWind(), 0.002, 0.02, integrator="rk4")
