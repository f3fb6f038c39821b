"""Pucci et al.'s controller (34) on TailSitter/Transition-v0 (Section V-A, Fig. 5): paper figures, the law flown, bad input.

The scenario is flown at a 0.004 s control period (RK4 physics at 4 ms) with the preset's ±500 N·m
of pitch torque (see :mod:`tailsitter.controllers.pucci` for why 0.02 s / ±200 N·m cannot work
with the paper's gains; the 0.02 s failure is asserted below so that the limitation stays
documented). The flight is compared with Pucci's law as the paper states it, ω taken as the input
(θ̇ = ω, no rate loop), integrated independently.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import tailsitter  # noqa: F401
from tailsitter.controllers.base import Policy
from tailsitter.controllers.pucci import AccelerationBias, PucciConfig, PucciController, RateFeedforward
from tailsitter.controllers.spherical_equivalency import (
    PucciModel,
    aerodynamic_force,
    angle_of_attack,
    from_project,
    rotation,
)
from tailsitter.envs.layout import ObservationLayout
from tailsitter.envs.physics.aero import NACA0021_RE160K
from tailsitter.envs.physics.airframes import PUCCI
from tailsitter.scripts.reproduce_pucci import fly_section_v, summary

MG = PUCCI.mass * PUCCI.gravity


@pytest.fixture(scope="module")
def flight():
    return fly_section_v(control_dt=0.004, torque_max=None)  # the pucci preset as users get it


def test_no_crash_and_success(flight):
    assert not flight["terminated"] and not flight["crashed"]
    assert flight["t"][-1] == pytest.approx(20.0 - 0.004, abs=1e-6)
    assert flight["success"]


def test_follows_the_ramp(flight):
    t, v2, vr2 = flight["t"], flight["v_p2"], flight["vref_p2"]
    assert np.all(vr2 == pytest.approx(np.minimum(2 * t, 20.0), abs=1e-9))
    before = t < 8.0  # before the equilibrium jump (measured max 0.70 m/s; Fig. 5: same order)
    assert np.max(np.hypot(flight["v_p1"] - flight["vref_p1"], v2 - vr2)[before]) < 0.8


def test_thrust_at_start_and_bounded_through_the_jump(flight):
    T = flight["thrust"]
    # no thrust spike at the jump (t ≈ 8.2 s): thrust stays below 1.05 m g everywhere ...
    assert np.max(T) / MG < 1.05  # measured 1.009 (at t ≈ 1.6 s, not at the jump)
    jump = (flight["t"] > 7.9) & (flight["t"] < 9.0)
    assert np.max(T[jump]) / MG < 0.7  # measured 0.06
    # ... and its rate stays below 100 m g per second (measured 4.9; one control step = 0.4 m g at most)
    rate = np.abs(np.diff(T)) / np.diff(flight["t"])
    assert np.max(rate) / MG < 100.0


def test_pitch_rate_burst_near_8s(flight):
    s = summary(flight)
    # |F_p| passes close to zero there and μτ is active (paper, Section V-A)
    jump = (flight["t"] > 7.9) & (flight["t"] < 8.5)
    assert np.min(flight["F_p_norm"][jump]) < 80.0 and np.min(flight["mu"][jump]) < 1.0
    # the rate loop follows: flown q reaches at least 90 % of the burst (measured 12.15 of 12.41 rad/s)
    assert np.max(np.abs(flight["q"][jump])) > 0.9 * s["omega_burst"]


TRANSITION_BLOCK = ("vx_error", "vz_error", "z_error", "ax_ref", "az_ref")


def fly_paper_law(dt: float = 0.004, t_end: float = 20.0, z0: float = 100.0) -> dict[str, float]:
    """Pucci (1)-(2) with (34) as the paper states it: θ̇ = ω (ω the input, no rate loop).

    The true plant (m = 10 kg, k_a = ρΣ/2, NACA 0021 at Re 160e3) integrated with RK4 at ``dt`` [s],
    thrust and ω held over each step, the controller fed synthetic observations of the state.
    Returns the figures of :func:`summary` (degrees, N / (m g), rad/s, s, m/s, m).
    """
    layout = ObservationLayout.with_task(TRANSITION_BLOCK)
    ctrl = PucciController(layout, PUCCI, dt)
    plant = PucciModel(PUCCI.mass, 0.5 * PUCCI.air_density * 1.0, NACA0021_RE160K)

    def f(y, thrust, omega):
        xd, th = y[0:2], y[2]
        acc = np.array([plant.gravity, 0.0]) + (aerodynamic_force(plant, xd, th) - thrust * rotation(th)[:, 0]) / plant.mass
        return np.array([acc[0], acc[1], omega, -xd[0]])  # ẋ (Pucci), θ_p, altitude z (up) = -p1

    y = np.array([0.0, 0.0, 0.0, z0])
    rows = []
    for k in range(round(t_end / dt)):
        t = k * dt
        vx, vz, theta = y[1], -y[0], y[2] + math.pi / 2
        vx_ref, ax_ref = (2 * t, 2.0) if t < 10 else (20.0, 0.0)
        obs = np.array([0.0, y[3], math.cos(theta), math.sin(theta), vx, vz, 0.0, vx - vx_ref, vz, y[3] - z0, ax_ref, 0.0])
        c = ctrl.command(obs)
        thrust, omega = min(max(c.thrust, PUCCI.thrust_min), PUCCI.thrust_max), c.omega_cmd
        rows.append((t, omega, thrust))
        k1 = f(y, thrust, omega)
        k2 = f(y + dt / 2 * k1, thrust, omega)
        k3 = f(y + dt / 2 * k2, thrust, omega)
        k4 = f(y + dt * k3, thrust, omega)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    r = np.array(rows)
    i = int(np.argmax(np.abs(r[:, 1])))
    return {
        "theta_end_deg": math.degrees(y[2]),
        "alpha_end_deg": math.degrees(angle_of_attack(y[2], y[:2])),
        "thrust_to_weight_t0": float(r[0, 2] / MG),
        "omega_burst": float(abs(r[i, 1])),
        "burst_time": float(r[i, 0]),
        "speed_error_end": math.hypot(y[1] - 20.0, -y[0]),
        "altitude_end_change": float(y[3] - z0),
    }


@pytest.fixture(scope="module")
def paper_law():
    return fly_paper_law()


def test_pins_the_paper_figures(flight):
    """Fig. 5 / Section V: θ_p -> ≈ -86°, α ≈ 4°, T(0) ≈ 0.9 m g, ω bursts to ≈ 12 rad/s near t ≈ 8 s."""
    s = summary(flight)
    assert s["theta_end_deg"] == pytest.approx(-86.0, abs=0.1)  # measured -85.969
    assert math.degrees(flight["theta_end"]) == pytest.approx(4.0, abs=0.1)  # project pitch, measured 4.031
    assert s["alpha_end_deg"] == pytest.approx(4.0, abs=0.1)  # measured 4.024
    # t = 0: T = F̄_1 = m̂ g = 9 · 9.81 = 0.9 m g (model mismatch; reference acceleration is horizontal)
    assert s["thrust_to_weight_t0"] == pytest.approx(0.9, abs=1e-6)
    assert s["omega_burst"] == pytest.approx(12.0, abs=1.0)  # measured 12.41 rad/s
    assert 8.0 < s["burst_time"] < 8.5  # measured 8.228 s
    # not reported by the paper; pinned at our measurement (the former default flew 0.0219 m/s, -2.00 m)
    assert s["speed_error_end"] == pytest.approx(0.01318, abs=3e-4)
    assert s["altitude_end_change"] == pytest.approx(-2.207, abs=0.05)
    assert s["altitude_min_change"] == pytest.approx(-2.398, abs=0.05)
    # settled: the last 5 s vary by less than 0.01° in pitch (measured 0.0009°)
    late = flight["t"] > 15
    assert np.ptp(np.degrees(flight["theta_p"][late])) < 0.01


def test_flies_the_paper_law(flight, paper_law):
    """The rate loop flies the commanded ω: the flight ends where (34) with θ̇ = ω ends."""
    s = summary(flight)
    # paper's law (RK4 4 ms, ω as input): θ_p -85.96916°, α 4.02435°, 0.013181 m/s, Δz -2.223 m
    assert s["theta_end_deg"] == pytest.approx(paper_law["theta_end_deg"], abs=1e-3)  # measured 1e-5
    assert s["alpha_end_deg"] == pytest.approx(paper_law["alpha_end_deg"], abs=1e-3)  # measured 1e-6
    assert s["speed_error_end"] == pytest.approx(paper_law["speed_error_end"], abs=2e-5)  # measured 1e-7
    assert s["altitude_end_change"] == pytest.approx(paper_law["altitude_end_change"], abs=0.05)  # 0.016
    assert paper_law["thrust_to_weight_t0"] == pytest.approx(0.9, abs=1e-6)
    # the burst: 12.41 (command of the flight) vs 12.23 rad/s, both at t = 8.228 s
    assert s["omega_burst"] == pytest.approx(paper_law["omega_burst"], abs=0.5)
    assert s["burst_time"] == pytest.approx(paper_law["burst_time"], abs=0.02)
    # at the end the command is flown and is zero (|ω_cmd| 1e-7, q 3e-8 rad/s measured)
    assert abs(flight["omega_cmd"][-1]) < 1e-4 and abs(flight["q"][-1]) < 1e-4


def test_uncorrected_model_feedforward_cancels_the_law(paper_law):
    """The former default (no bias estimate): the mismatched model predicts an acceleration at the
    true equilibrium, ω̇_ff settles at -k_ω ω_cmd and the rate loop never flies ω_cmd = -0.354 rad/s."""
    d = fly_section_v(config=PucciConfig(feedforward_bias_time=None))
    s = summary(d)
    assert d["omega_cmd"][-1] == pytest.approx(-0.354, abs=0.005)  # measured -0.3538 rad/s
    assert abs(d["q"][-1]) < 1e-4  # ... while the aircraft does not rotate
    assert s["speed_error_end"] == pytest.approx(0.0219, abs=3e-4)  # measured 0.02189 m/s
    assert s["speed_error_end"] - paper_law["speed_error_end"] > 0.008
    assert s["theta_end_deg"] - paper_law["theta_end_deg"] == pytest.approx(0.047, abs=0.005)  # -85.923°


def test_without_feedforward_the_cruise_mode_oscillates():
    """Why the feed-forward exists: the rate loop's lag (k_ω = 125/s) against the ~54 rad/s cruise mode."""
    d = fly_section_v(config=PucciConfig(rate_feedforward=RateFeedforward.NONE))
    late = d["t"] > 15
    assert np.ptp(np.degrees(d["theta_p"][late])) > 5.0  # measured 18.0°
    assert np.max(np.abs(d["q"][late])) > 3.0  # measured 10.8 rad/s


def test_acceleration_bias_filter_converges_to_the_model_error():
    """b -> ẍ_model - ẍ for a constant acceleration; zero when the model is right; 59 % after 2 T."""
    dt, t_b = 0.004, 0.5
    accel, model_error = np.array([1.5, -2.0]), np.array([0.3, 0.7])
    for err in (model_error, np.zeros(2)):
        f = AccelerationBias.start(np.zeros(2), dt, t_b)
        assert np.all(f.bias == 0.0)
        for k in range(1, int(5.0 / dt) + 1):
            f = f.step(accel * k * dt, accel + err)
        np.testing.assert_allclose(f.bias, err, rtol=1e-3, atol=1e-9)  # 1 - 11 e^-10 of the step: 5e-4 · err
    f = AccelerationBias.start(np.zeros(2), dt, t_b)
    for k in range(1, int(1.0 / dt) + 1):  # the step response of 1/(T s + 1)² at t = 2 T: 1 - 3 e^-2
        f = f.step(accel * k * dt, accel + model_error)
    np.testing.assert_allclose(f.bias, (1 - 3 * math.exp(-2)) * model_error, rtol=0.02)
    with pytest.raises(ValueError, match="dt < time_constant"):
        AccelerationBias.start(np.zeros(2), 0.5, 0.5)


def test_altitude_loop_holds_altitude():
    """Our optional outer loop (k_z = 1/s): altitude within 0.6 m, same cruise equilibrium."""
    d = fly_section_v(control_dt=0.004, torque_max=300.0, config=PucciConfig(altitude_gain=1.0))
    s = summary(d)
    assert d["success"]
    assert s["altitude_min_change"] == pytest.approx(-0.54, abs=0.05)  # measured -0.539 m
    assert abs(s["altitude_end_change"]) < 0.02  # measured 0.002 m
    assert s["theta_end_deg"] == pytest.approx(-85.975, abs=0.01)  # measured -85.975°


def test_sampling_at_0_02_s_is_unstable():
    """Documented limitation: the ~54 rad/s cruise mode of (34) does not survive a 0.02 s hold."""
    d = fly_section_v(control_dt=0.02, torque_max=300.0, config=PucciConfig(max_control_dt=math.inf))
    late = d["t"] > 15
    assert np.ptp(np.degrees(d["theta_p"][late])) > 20  # sustained pitch oscillation (measured 155°)
    assert not d["success"]


# --- independent check: Pucci (1)-(2) with scipy, same controller fed with synthetic observations ---


def test_env_matches_independent_integration_of_pucci_1_2():
    """First 7 s (before the jump): env trajectory vs solve_ivp of m ẍ = m g e1 + F_a - T i, θ̈ = τ/I."""
    dt, t_end = 0.004, 7.0
    layout = ObservationLayout.with_task(TRANSITION_BLOCK)
    airframe = PUCCI.with_changes(torque_max=300.0)
    ctrl = PucciController(layout, airframe, dt)
    plant = PucciModel(10.0, 0.5 * 1.292 * 1.0, NACA0021_RE160K)

    def rhs(_, y, T, tau):
        xd, th = y[0:2], y[2]
        acc = np.array([plant.gravity, 0.0]) + (aerodynamic_force(plant, xd, th) - T * rotation(th)[:, 0]) / plant.mass
        return [acc[0], acc[1], y[3], tau / airframe.inertia_yy, -xd[0]]  # last: altitude z (up) = -p1

    y = np.array([0.0, 0.0, 0.0, 0.0, 100.0])  # ẋ (Pucci), θ_p, q, z
    ours = []
    for k in range(round(t_end / dt)):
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
    e = gym.make("TailSitter/Transition-v0", airframe="pucci", control_dt=0.004, start="paper")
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
     {"rate_feedforward": "magic"}, {"altitude_gain": -0.1}, {"inertia_yy": 0.0},
     {"feedforward_bias_time": 0.0}, {"feedforward_bias_time": float("inf")}, {"feedforward_bias_time": "0.5"}],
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
    with pytest.raises(ValueError, match="must exceed the control period"):
        PucciController(layout, PUCCI, 0.004, PucciConfig(feedforward_bias_time=0.004))
    # the default 0.02 s env is too slow for the paper's gains: a clear error, not a silent failure
    with pytest.raises(ValueError, match="control period <= 0.005"):
        PucciController.from_env(gym.make("TailSitter/Transition-v0", airframe="pucci"))


def test_requirements_give_the_4_ms_env_the_script_flies():
    from tailsitter.scripts import reproduce_pucci

    req = PucciController.requirements
    assert req.tasks == ("transition",) and req.airframes == ("pucci",)
    assert req.control_dt == reproduce_pucci.DEFAULT_CONTROL_DT == 0.004
    env = gym.make("TailSitter/Transition-v0", **PucciController.env_kwargs)
    assert env.unwrapped.dt == pytest.approx(0.004) and env.unwrapped.airframe.name == "pucci"
    PucciController.from_env(env)  # accepted: 4 ms <= max_control_dt
    env.close()
