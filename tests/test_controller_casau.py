"""Casau et al. hybrid controller: trims, LQR helpers, reference inversion, the two runs of VII-C."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import tailsitter  # noqa: F401  (registers the env ids)
from tailsitter.controllers.casau import (
    EDGES,
    CasauConfig,
    CasauController,
    GuardConfig,
    Maneuver,
    RecoveryGains,
    ReferenceTrajectory,
)
from tailsitter.controllers.casau_model import (
    NominalModel,
    casau_to_world_state,
    world_to_casau_state,
)
from tailsitter.controllers.lqr import RegulatorWeights, design_regulator, hover_trim, level_trim, linearize
from tailsitter.envs.layout import ObservationLayout
from tailsitter.envs.physics.airframes import CASAU
from tailsitter.scripts import reproduce_casau as rc

MODEL = NominalModel(CASAU)
TRIM = level_trim(MODEL, theta=math.radians(10.0))


# --- model, trims, LQR --------------------------------------------------------------------------


def test_casau_state_conversion_round_trip_and_hover_axes():
    # hover, climbing at 1 m/s and drifting forward at 2 m/s: u = climb rate, w = forward speed
    xi = world_to_casau_state(3.0, 50.0, math.pi / 2, 2.0, 1.0, 0.1)
    np.testing.assert_allclose(xi, [1.0, 2.0, 0.1, math.pi / 2, 3.0, -50.0], atol=1e-12)
    np.testing.assert_allclose(casau_to_world_state(xi), (3.0, 50.0, math.pi / 2, 2.0, 1.0, 0.1), atol=1e-12)


def test_casau_derivatives_match_gravity_in_ned():
    # at rest, no thrust: ẇ = g cos θ, u̇ = -g sin θ (Casau (6)); ż_c = 0 but z̈_c = +g
    for theta in (0.0, 0.3, math.pi / 2, -2.0):
        d = MODEL.casau_derivatives(np.array([0, 0, 0, theta, 0, 0.0]), 0.0, 0.0)
        assert d[0] == pytest.approx(-9.81 * math.sin(theta), abs=1e-12)
        assert d[1] == pytest.approx(9.81 * math.cos(theta), abs=1e-12)


def test_level_trim_is_an_equilibrium_near_the_paper():
    d = MODEL.casau_derivatives(TRIM.xi, TRIM.thrust, TRIM.torque)
    np.testing.assert_allclose(d[:4], 0.0, atol=1e-9)
    assert d[5] == pytest.approx(0.0, abs=1e-9)  # level: no climb
    # paper: u ≈ 13.4, w ≈ 2.4 m/s; the stabiliser's lift (20 % more area at the same α) lowers ours
    assert TRIM.u == pytest.approx(13.02, abs=0.02) and TRIM.w == pytest.approx(2.30, abs=0.02)
    assert abs(TRIM.u - 13.4) < 0.5 and abs(TRIM.w - 2.4) < 0.2
    # the elevator holds the stabiliser's nose-down moment, inside the preset's bound
    assert 1.3 < TRIM.torque < CASAU.torque_max
    wing_only = level_trim(
        NominalModel(CASAU.with_changes(surfaces=CASAU.surfaces[:1], propeller_disk_area=None)), theta=math.radians(10)
    )
    assert wing_only.u == pytest.approx(14.3, abs=0.1) and wing_only.w == pytest.approx(2.5, abs=0.05)  # NOTES.md


def test_level_trim_by_speed_inverts_trim_by_pitch():
    again = level_trim(MODEL, speed=TRIM.speed)
    assert again.theta == pytest.approx(TRIM.theta, abs=1e-7)
    assert again.thrust == pytest.approx(TRIM.thrust, rel=1e-6)


@pytest.mark.parametrize("kwargs", [{}, {"theta": 0.1, "speed": 10.0}, {"theta": 1.2}, {"speed": -1.0}])
def test_level_trim_rejects_bad_requests(kwargs):
    with pytest.raises(ValueError):
        level_trim(MODEL, **kwargs)


def test_hover_trim_thrust_includes_the_slipstream_drag():
    h = hover_trim(MODEL)
    eta = 1 - 0.0155 * CASAU.surfaces[1].coefficients.coefficients(0.0)[1] / (2 * 0.0415)
    assert h.thrust == pytest.approx(1.64 * 9.81 / eta, rel=1e-12)
    np.testing.assert_allclose(MODEL.casau_derivatives(h.xi, h.thrust, h.torque), 0.0, atol=1e-12)


def test_lqr_with_integral_action_equals_the_hand_augmented_riccati_solution():
    """``control.lqr(A, B, Q, R, integral_action=C)`` gives the gains of the augmented system
    ``[[A, 0], [C, 0]], [B; 0]`` solved with scipy's CARE (measured difference 0 for both regulators,
    as with the former hand-written augmentation)."""
    from scipy.linalg import solve_continuous_are

    ctrl = CasauController(CasauConfig(airframe=CASAU), ObservationLayout.with_task(()))
    for reg in (ctrl.hover_lqr, ctrl.level_lqr):
        w = reg.weights
        a_full, b_full = linearize(MODEL, reg.trim.xi, reg.trim.mu)
        idx = list(w.states)
        a, b = a_full[np.ix_(idx, idx)], b_full[idx, :]
        n, k = len(idx), len(w.integrated)
        c = np.zeros((k, n))
        for row, i in enumerate(w.integrated):
            c[row, idx.index(i)] = 1.0
        a_aug = np.block([[a, np.zeros((n, k))], [c, np.zeros((k, k))]])
        b_aug = np.vstack([b, np.zeros((k, 2))])
        q = np.diag(np.array([*w.state_max, *w.integral_max]) ** -2.0)
        r = np.diag(np.array(w.input_max) ** -2.0)
        p = solve_continuous_are(a_aug, b_aug, q, r)
        gain = np.linalg.solve(r, b_aug.T @ p)
        np.testing.assert_allclose(reg.gain, gain, rtol=1e-8, atol=1e-10)
        np.testing.assert_allclose(np.sort_complex(reg.poles), np.sort_complex(np.linalg.eigvals(a_aug - b_aug @ gain)),
                                   rtol=1e-8)
    # the hover gain of the altitude integral (measured -1.3333 N per m·s) and the level speed integral
    assert ctrl.hover_lqr.gain[0, 7] == pytest.approx(-4.0 / 3.0, rel=1e-6)  # = -(R/Q)^(1/2) = -(4 N)/(3 m·s)
    assert ctrl.level_lqr.gain[0, 6] == pytest.approx(0.519856, abs=1e-6)


def test_regulator_design_rejects_omitted_coupled_states_and_bad_weights():
    with pytest.raises(ValueError, match="depend on the omitted"):
        design_regulator(MODEL, TRIM, RegulatorWeights(states=(0, 2, 3), state_max=(1.0, 0.5, 0.1), integrated=(),
                                                        integral_max=(), input_max=(2.0, 0.3)))
    with pytest.raises(ValueError, match="one maximum deviation"):
        RegulatorWeights(states=(0, 1), state_max=(1.0,), integrated=(), integral_max=(), input_max=(1.0, 1.0))
    with pytest.raises(ValueError, match="must be regulated"):
        RegulatorWeights(states=(0, 1), state_max=(1.0, 1.0), integrated=(5,), integral_max=(1.0,), input_max=(1.0, 1.0))


def test_linearisation_of_the_level_trim_is_open_loop_unstable_and_lqr_stabilises():
    a, b = linearize(MODEL, TRIM.xi, TRIM.mu)
    assert np.max(np.real(np.linalg.eigvals(a[:4, :4]))) > 0.1  # phugoid-like divergence of the bare plant
    assert b[2, 1] == pytest.approx(1 / 0.08, rel=1e-6)  # q̇ per N·m of elevator moment
    ctrl = CasauController(CasauConfig(airframe=CASAU), ObservationLayout.with_task(()))
    for reg in (ctrl.hover_lqr, ctrl.level_lqr):
        assert np.max(np.real(reg.poles)) < -0.1


# --- reference maneuver (Section V) ------------------------------------------------------------


def test_reference_maneuver_by_inversion():
    m = Maneuver(u_inf=TRIM.u, theta_inf=TRIM.theta)
    ref = ReferenceTrajectory(MODEL, m)
    assert m.u(0.0) == (1.0, 0.0) and m.theta(0.0)[0] == math.pi / 2  # Fig. 7 start
    xi_end, thrust_end, torque_end = ref(30.0)
    assert xi_end[0] == pytest.approx(TRIM.u, abs=1e-6)
    assert xi_end[1] == pytest.approx(TRIM.w, abs=0.01)  # w* converges to the trim (δ(α) > 0)
    assert thrust_end == pytest.approx(TRIM.thrust, abs=0.05)
    assert torque_end == pytest.approx(TRIM.torque, abs=0.01)
    ts = np.linspace(0, 30, 301)
    samples = [ref(t) for t in ts]
    thrusts = np.array([s[1] for s in samples])
    torques = np.array([s[2] for s in samples])
    alphas = np.array([ref.alpha(t) for t in ts])
    # the paper's guidelines: ν_T ≈ 0.45 (T* ≤ 1.45 m g), |α*| < 15°, u* > 0, inputs inside the bounds
    assert thrusts.max() == pytest.approx(1.45 * 1.64 * 9.81, rel=0.05)
    assert np.all(np.abs(alphas) < math.radians(15)) and min(s[0][0] for s in samples) >= 1.0
    assert np.all(np.abs(torques) < CASAU.torque_max) and np.all(thrusts < CASAU.thrust_max)
    # inversion: the model, driven by the reference inputs, follows the reference derivatives
    t = 2.0
    xi, thrust, torque = ref(t)
    d = MODEL.casau_derivatives(xi, thrust, torque)
    assert d[0] == pytest.approx(m.u(t)[1], abs=1e-9)
    assert d[2] == pytest.approx(m.theta(t)[2], abs=1e-9)
    h = 1e-4
    assert d[1] == pytest.approx((ref(t + h)[0][1] - ref(t - h)[0][1]) / (2 * h), abs=1e-4)


# --- policy interface, bad input ----------------------------------------------------------------


def _env(env_id="TailSitter/Transition-v0", **kwargs):
    return gym.make(env_id, airframe=rc.casau_airframe(), **kwargs)


def test_from_env_reads_recovery_and_transition_layouts():
    for env_id in ("TailSitter/Recovery-v0", "TailSitter/Transition-v0"):
        env = _env(env_id)
        ctrl = CasauController.from_env(env)
        obs, _ = env.reset(seed=1)
        action, _ = ctrl.predict(obs)
        assert env.action_space.contains(action)
        assert ctrl.mode in ("hover", "recovery")
        env.close()


def test_bad_observations_raise_value_error():
    env = _env()
    ctrl = CasauController.from_env(env)
    obs, _ = env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        ctrl.predict(obs[:-1])
    bad = obs.copy()
    bad[4] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        ctrl.predict(bad)
    with pytest.raises(ValueError, match="unknown observation entry"):
        CasauController(CasauConfig(airframe=CASAU), ObservationLayout(("x", "z")))
    env.close()


@pytest.mark.parametrize(
    "make",
    [
        lambda: CasauConfig(airframe=CASAU, target="orbit"),
        lambda: CasauConfig(airframe=CASAU, dt=0.0),
        lambda: CasauConfig(airframe=CASAU, initial_mode="cruise"),
        lambda: GuardConfig(hover_low=2.0, hover_high=1.0),
        lambda: GuardConfig(epsilon0=3.0, epsilon=2.0),
        lambda: RecoveryGains(lambda_x=2.0),
        lambda: RecoveryGains(lambda_z=1.5),
        lambda: Maneuver(u0=-1.0),
    ],
)
def test_impossible_parameters_raise_value_error(make):
    with pytest.raises(ValueError):
        make()


def test_episode_start_resets_mode_and_clock():
    env = _env("TailSitter/Recovery-v0")
    ctrl = CasauController.from_env(env)
    obs, _ = env.reset(seed=0, options={"state": {"theta": -3 * math.pi / 4}})
    for _ in range(5):
        ctrl.predict(obs)
    assert ctrl.time == pytest.approx(5 * env.unwrapped.dt)
    obs, _ = env.reset(seed=0, options={"state": {"theta": math.pi / 2}})
    ctrl.predict(obs, episode_start=np.array([True]))
    assert ctrl.mode_history == [(0.0, "hover")] and ctrl.time == pytest.approx(env.unwrapped.dt)
    env.close()


# --- the paper's runs (Section VII-C), in the MuJoCo env ------------------------------------------


@pytest.fixture(scope="module")
def run1():
    return rc.run(rc.run_specs()[1], seed=0)


@pytest.fixture(scope="module")
def run2():
    return rc.run(rc.run_specs()[2], seed=0)


def _edges_are_legal(history):
    modes = [m for _, m in history]
    return all((a, b) in EDGES for a, b in zip(modes, modes[1:]))


def test_run1_recovers_from_upside_down_and_reaches_the_level_trim(run1):
    assert rc.mode_sequence(run1["mode_history"]) == ["recovery", "hover", "transition", "level"]
    assert not run1["terminated"]
    assert np.min(run1["z"]) > 80.0  # it sinks only a few metres before pulling out (started at 100 m)
    # the last 5 s: at our level trim (u 13.02, w 2.30 m/s, θ 10°), not the paper's 13.4 / 2.4
    late = run1["t"] > run1["t"][-1] - 5.0
    assert np.mean(run1["u"][late]) == pytest.approx(TRIM.u, abs=0.15)
    assert np.mean(run1["w"][late]) == pytest.approx(TRIM.w, abs=0.15)
    assert np.degrees(np.mean(np.unwrap(run1["theta"][late]) % (2 * np.pi))) == pytest.approx(10.0, abs=0.5)
    assert np.std(run1["z"][late]) < 0.5  # level: altitude held
    assert np.all(np.abs(run1["torque"]) <= rc.TORQUE_MAX + 1e-6) and np.all(run1["thrust"] <= CASAU.thrust_max + 1e-4)


def test_run2_gust_sends_the_transition_to_recovery_and_the_retry_reaches_level(run2):
    hist = run2["mode_history"]
    assert rc.mode_sequence(hist) == ["hover", "transition", "recovery", "hover", "transition", "level"]
    assert _edges_are_legal(hist)
    gust_start = rc.run_specs()[2].gust_start
    t_transition, t_recovery = hist[1][0], hist[2][0]
    assert t_transition < gust_start  # the gust hits during the transition ...
    assert gust_start < t_recovery < gust_start + 1.5  # ... and trips the X -> R guard while it blows
    late = run2["t"] > run2["t"][-1] - 5.0
    assert np.mean(run2["u"][late]) == pytest.approx(TRIM.u, abs=0.15)
    assert np.mean(run2["w"][late]) == pytest.approx(TRIM.w, abs=0.15)
    assert not run2["terminated"]


def test_without_the_gust_the_transition_goes_straight_to_level():
    spec = rc.run_specs(duration=12.0)[2]
    calm = rc.RunSpec(spec.name, spec.env_id, spec.initial_state, spec.duration, gust_start=None)
    result = rc.run(calm, seed=3)
    assert rc.mode_sequence(result["mode_history"]) == ["hover", "transition", "level"]
    assert rc.time_to_level(result["mode_history"]) == pytest.approx(2.0 + 5.6, abs=0.6)


def test_script_writes_pngs(tmp_path, capsys):
    assert rc.main(["--out", str(tmp_path), "--runs", "2", "--duration", "8"]) == 0
    assert (tmp_path / "casau_run2.png").stat().st_size > 10_000
    out = capsys.readouterr().out
    assert "paper (VII-A)" in out and "our mode sequence" in out


def test_level_to_hover_branch_of_the_automaton():
    env = gym.make("TailSitter/Transition-v0", airframe=rc.casau_airframe(), sensor_noise="casau",
                   duration=30.0, altitude=100.0)
    ctrl = CasauController.from_env(env)
    obs, _ = env.reset(seed=0, options={"state": {"theta": math.pi / 2}})
    for k in range(int(30.0 / env.unwrapped.dt)):
        if k == int(15.0 / env.unwrapped.dt):
            assert ctrl.mode == "level"
            ctrl.set_target("hover")
        action, _ = ctrl.predict(obs)
        obs, _, terminated, _truncated, _ = env.step(action)
        assert not terminated
    assert rc.mode_sequence(ctrl.mode_history) == ["hover", "transition", "level", "transition", "hover"]
    s = env.unwrapped.state
    assert abs(s["theta"] - math.pi / 2) < math.radians(3) and math.hypot(s["vx"], s["vz"]) < 0.5
    with pytest.raises(ValueError):
        ctrl.set_target("cruise")
    env.close()


def _fly_registry(env_id, seed, **env_kwargs):
    from tailsitter.controllers.registry import make_policy, policy_env_kwargs

    env = gym.make(env_id, **{**policy_env_kwargs("casau"), **env_kwargs})
    policy = make_policy("casau", env)
    obs, info = env.reset(seed=seed)
    start, terminated, truncated = True, False, False
    while not (terminated or truncated):
        action, _ = policy.predict(obs, episode_start=start)
        start = False
        obs, _, terminated, truncated, info = env.step(action)
    return policy, info, terminated


@pytest.mark.parametrize("seed", [0, 1])
def test_registry_casau_holds_the_hover_point_of_hover_v0_in_turbulence(seed):
    """On Hover-v0 (light Dryden turbulence) the automaton stays in hover at the task's point
    (measured end errors 0.19 and 0.09 m from starts up to 1.4 m away)."""
    policy, info, terminated = _fly_registry("TailSitter/Hover-v0", seed)
    assert not terminated and policy.mode == "hover" and [m for _, m in policy.mode_history] == ["hover"]
    assert info["is_success"] and info["tracking_error"] < 0.5


def test_registry_casau_recovers_on_recovery_v0_and_stays_in_hover():
    policy, info, terminated = _fly_registry("TailSitter/Recovery-v0", 3)
    assert not terminated and info["is_success"]
    assert policy.mode == "hover" and policy.mode_history[0][1] == "recovery"
