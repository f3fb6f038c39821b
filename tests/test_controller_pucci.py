"""Pucci et al.'s controller (34) on TailSitter/Transition-v0 (Section V-A, Fig. 5) + bad input.

The scenario is flown at a 0.004 s control period with the preset's ±500 N·m of pitch torque (see
:mod:`tailsitter.controllers.pucci` for why 0.02 s / ±200 N·m cannot work with the paper's gains;
both failures are asserted below so that the limitation stays documented).
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import tailsitter  # noqa: F401
from tailsitter.controllers.base import Policy
from tailsitter.controllers.pucci import PucciConfig, PucciController
from tailsitter.envs.physics.aero import NACA0021_RE160K
from tailsitter.envs.physics.airframes import PUCCI
from tailsitter.envs.layout import ObservationLayout
from tailsitter.controllers.spherical_equivalency import PucciModel, aerodynamic_force, from_project, rotation
from tailsitter.scripts.reproduce_pucci import fly_section_v, summary

MG = PUCCI.mass * PUCCI.gravity


@pytest.fixture(scope="module")
def flight():
    return fly_section_v(control_dt=0.004, torque_max=None)  # the pucci preset as users get it


def test_no_crash_and_success(flight):
    assert not flight["terminated"] and not flight["crashed"]
    assert flight["t"][-1] == pytest.approx(20.0 - 0.004, abs=1e-6)
    assert flight["success"]


def test_ends_wing_borne_at_the_paper_equilibrium(flight):
    s = summary(flight)
    # paper (Fig. 5): θ_p -> ≈ -86°, α ≈ 4° (the true plant's cruise equilibrium at 20 m/s)
    assert s["theta_end_deg"] == pytest.approx(-86.0, abs=0.5)  # measured -85.92
    assert math.degrees(flight["theta_end"]) == pytest.approx(4.0, abs=0.5)  # project pitch
    assert s["alpha_end_deg"] == pytest.approx(4.0, abs=0.3)  # measured 4.02
    # settled: the last 5 s vary by less than 0.05° in pitch
    late = flight["t"] > 15
    assert np.ptp(np.degrees(flight["theta_p"][late])) < 0.05


def test_follows_the_ramp(flight):
    t, v2, vr2 = flight["t"], flight["v_p2"], flight["vref_p2"]
    assert np.all(vr2 == pytest.approx(np.minimum(2 * t, 20.0), abs=1e-9))
    before = t < 8.0  # before the equilibrium jump (measured max 0.70 m/s; Fig. 5: same order)
    assert np.max(np.hypot(flight["v_p1"] - flight["vref_p1"], v2 - vr2)[before]) < 0.8
    s = summary(flight)
    assert s["speed_error_end"] < 0.05  # measured 0.022 m/s (model mismatch, no integral action)


def test_altitude_not_lost(flight):
    s = summary(flight)
    # Pucci controls velocity only; the mismatch costs about 2.4 m of altitude (measured -2.38 m)
    assert s["altitude_min_change"] > -3.0
    assert s["altitude_end_change"] > -3.0


def test_thrust_at_start_and_bounded_through_the_jump(flight):
    T = flight["thrust"]
    # t = 0: T = F̄_1 = m̂ g = 9 · 9.81 = 0.9 m g (model mismatch; reference acceleration is horizontal)
    assert T[0] / MG == pytest.approx(0.9, abs=1e-6)
    # no thrust spike at the jump (t ≈ 8.2 s): thrust stays below 1.05 m g everywhere ...
    assert np.max(T) / MG < 1.05  # measured 1.009 (at t ≈ 1.6 s, not at the jump)
    jump = (flight["t"] > 7.9) & (flight["t"] < 9.0)
    assert np.max(T[jump]) / MG < 0.7
    # ... and its rate stays below 100 m g per second (one control step = 0.4 m g at most)
    rate = np.abs(np.diff(T)) / np.diff(flight["t"])
    assert np.max(rate) / MG < 100.0


def test_pitch_rate_burst_near_8s(flight):
    s = summary(flight)
    assert 8.0 < s["burst_time"] < 8.5  # measured 8.23 s
    assert s["omega_burst"] == pytest.approx(12.0, abs=1.5)  # measured 12.66 rad/s; paper ≈ 12
    # |F_p| passes close to zero there and μτ is active (paper, Section V-A)
    jump = (flight["t"] > 7.9) & (flight["t"] < 8.5)
    assert np.min(flight["F_p_norm"][jump]) < 80.0 and np.min(flight["mu"][jump]) < 1.0
    # the rate loop follows: flown q reaches at least 75 % of the burst
    assert np.max(np.abs(flight["q"][jump])) > 0.75 * s["omega_burst"]


def test_altitude_loop_holds_altitude():
    """Our optional outer loop (k_z = 1/s): altitude within 0.6 m, same cruise equilibrium."""
    d = fly_section_v(control_dt=0.004, torque_max=300.0, config=PucciConfig(altitude_gain=1.0))
    s = summary(d)
    assert d["success"]
    assert s["altitude_min_change"] > -0.6  # measured -0.54 m
    assert abs(s["altitude_end_change"]) < 0.1  # measured 0.02 m
    assert s["theta_end_deg"] == pytest.approx(-86.0, abs=0.5)


def test_sampling_at_0_02_s_is_unstable():
    """Documented limitation: the ~54 rad/s cruise mode of (34) does not survive a 0.02 s hold."""
    d = fly_section_v(control_dt=0.02, torque_max=300.0, config=PucciConfig(max_control_dt=math.inf))
    late = d["t"] > 15
    assert np.ptp(np.degrees(d["theta_p"][late])) > 20  # sustained pitch oscillation (measured ≈ 150°)
    assert not d["success"]


# --- independent check: Pucci (1)-(2) with scipy, same controller fed with synthetic observations ---


def test_env_matches_independent_integration_of_pucci_1_2():
    """First 7 s (before the jump): env trajectory vs solve_ivp of m ẍ = m g e1 + F_a - T i, θ̈ = τ/I."""
    dt, t_end = 0.004, 7.0
    layout = ObservationLayout.with_task(("vx_error", "vz_error", "z_error", "ax_ref", "az_ref"))
    airframe = PUCCI.with_changes(torque_max=300.0)
    ctrl = PucciController(layout, airframe, dt)
    plant = PucciModel(10.0, 0.5 * 1.292 * 1.0, NACA0021_RE160K)

    def rhs(_, y, T, tau):
        xd, th = y[0:2], y[2]
        acc = np.array([plant.gravity, 0.0]) + (aerodynamic_force(plant, xd, th) - T * rotation(th)[:, 0]) / plant.mass
        return [acc[0], acc[1], y[3], tau / airframe.inertia_yy, -xd[0]]  # last: altitude z (up) = -p1

    y = np.array([0.0, 0.0, 0.0, 0.0, 100.0])  # ẋ (Pucci), θ_p, q, z
    ours = []
    for k in range(int(round(t_end / dt))):
        t = k * dt
        vx, vz, theta = y[1], -y[0], y[2] + math.pi / 2
        vx_ref, ax_ref = (2 * t, 2.0) if t < 10 else (20.0, 0.0)
        obs = [0.0, y[4], math.cos(theta), math.sin(theta), vx, vz, y[3], vx - vx_ref, vz, y[4] - 100.0, ax_ref, 0.0]
        action, _ = ctrl.predict(np.array(obs), episode_start=(k == 0))
        ours.append((vx, vz, theta))
        y = solve_ivp(rhs, (t, t + dt), y, args=(float(action[0]), float(action[1])), rtol=1e-10, atol=1e-10).y[:, -1]
    ref = np.array(ours)

    d = fly_section_v(control_dt=dt, torque_max=300.0, duration=t_end)
    n = len(ref)
    env = np.column_stack([d["vx"][:n], d["vz"][:n], d["theta_p"][:n] + math.pi / 2])
    assert len(d["t"]) == n
    np.testing.assert_allclose(env[:, :2], ref[:, :2], atol=0.005)  # m/s (measured 0.0007)
    np.testing.assert_allclose(env[:, 2], ref[:, 2], atol=math.radians(0.1))  # measured 0.034°
    # frame round trip used by the controller
    xdot, th_p = from_project(1.0, 2.0, 0.3)
    np.testing.assert_allclose(xdot, [-2.0, 1.0])
    assert th_p == pytest.approx(0.3 - math.pi / 2)


# --- interface and bad input ---------------------------------------------------------------------


@pytest.fixture(scope="module")
def env():
    e = gym.make("TailSitter/Transition-v0", airframe="pucci", control_dt=0.004)
    yield e
    e.close()


def test_policy_interface_and_reset(env):
    ctrl = PucciController.from_env(env)
    assert isinstance(ctrl, Policy)
    obs, _ = env.reset(seed=1, options={"state": {"theta": math.pi / 2, "vx": 0.0, "vz": 0.0, "q": 0.0}})
    action, state = ctrl.predict(obs, state="s", episode_start=np.array([True]))
    assert state == "s"
    assert action.shape == (2,) and env.action_space.contains(action)
    assert action[0] == pytest.approx(0.9 * MG, rel=1e-6)
    # difference feed-forward keeps memory; episode_start clears it
    c = PucciController.from_env(env, PucciConfig(rate_feedforward="difference"))
    c.predict(obs)
    assert c._prev_omega is not None
    c.predict(obs, episode_start=True)
    assert c.last.omega_dot == 0.0


def test_torque_is_clipped_to_the_airframe(env):
    ctrl = PucciController.from_env(env)
    obs, _ = env.reset(seed=1, options={"state": {"theta": math.pi / 2, "vx": 0.0, "vz": 0.0, "q": 30.0}})
    action, _ = ctrl.predict(obs)
    assert action[1] == pytest.approx(-PUCCI.torque_max)
    assert ctrl.last.torque < -PUCCI.torque_max


@pytest.mark.parametrize(
    "bad", [np.zeros(11), np.zeros(13), np.zeros((2, 12)), np.full(12, np.nan), np.r_[np.zeros(11), np.inf]]
)
def test_rejects_bad_observations(env, bad):
    ctrl = PucciController.from_env(env)
    with pytest.raises(ValueError):
        ctrl.predict(bad)


def test_rejects_layout_without_transition_entries():
    hover = ObservationLayout.with_task(("x_error", "z_error", "theta_error"))
    with pytest.raises(ValueError, match="vx_error"):
        PucciController(hover, PUCCI, 0.02)


@pytest.mark.parametrize(
    "kwargs",
    [{"mass": 0.0}, {"k1": -1.0}, {"tau": 0.0}, {"k_a": float("nan")}, {"rate_gain": -1.0},
     {"rate_feedforward": "magic"}, {"altitude_gain": -0.1}, {"inertia_yy": 0.0}],
)
def test_rejects_bad_config(kwargs):
    with pytest.raises(ValueError):
        PucciConfig(**kwargs)


def test_rejects_bad_dt_and_unstable_rate_gain(env):
    layout = env.unwrapped.observation_layout
    with pytest.raises(ValueError):
        PucciController(layout, PUCCI, 0.0)
    with pytest.raises(ValueError, match="unstable"):
        PucciController(layout, PUCCI, 0.004, PucciConfig(rate_gain=600.0))
    # the default 0.02 s env is too slow for the paper's gains: a clear error, not a silent failure
    with pytest.raises(ValueError, match="control period <= 0.005"):
        PucciController.from_env(gym.make("TailSitter/Transition-v0", airframe="pucci"))
