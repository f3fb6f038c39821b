"""Gymnasium API of every id: checkers, determinism, bad input, clipping, crash, divergence."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

import tailsitter  # noqa: F401  (registers the ids)
from tailsitter.envs import ENV_IDS
from tailsitter.envs.env import TailSitterEnv
from tailsitter.envs.layout import STATE_NAMES
from tailsitter.envs.physics.airframes import CASAU, PUCCI

STATE = {"x": 1.0, "z": 30.0, "theta": 1.2, "vx": 2.0, "vz": -1.0, "q": 0.3}


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gymnasium_check_env(env_id):
    from gymnasium.utils.env_checker import check_env

    env = gym.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env.unwrapped, skip_render_check=True)
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_sb3_check_env(env_id):
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env = gym.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sb3_checker.check_env(env.unwrapped, warn=False)
    env.close()


def _rollout(env, seed, steps=60):
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    trajectory = [obs]
    rewards = []
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        trajectory.append(obs)
        rewards.append(reward)
        if terminated or truncated:
            break
    return np.array(trajectory), np.array(rewards)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_same_seed_same_episode_bit_for_bit(env_id):
    kwargs = {}
    if env_id != "TailSitter/PathFollowing-v0":
        kwargs = {"wind": {"type": "dryden", "altitude": 50.0, "w20": "moderate", "airspeed": 10.0}, "sensor_noise": "casau"}
    env_a, env_b = gym.make(env_id, **kwargs), gym.make(env_id, **kwargs)
    obs_a, rew_a = _rollout(env_a, seed=123)
    obs_b, rew_b = _rollout(env_b, seed=123)
    np.testing.assert_array_equal(obs_a, obs_b)
    np.testing.assert_array_equal(rew_a, rew_b)
    obs_c, _ = _rollout(env_a, seed=124)
    assert not np.array_equal(obs_a[: len(obs_c)], obs_c[: len(obs_a)])


def test_reset_state_option_sets_exactly_that_state():
    env = gym.make("TailSitter/Hover-v0")
    obs, _ = env.reset(seed=0, options={"state": STATE})
    assert env.unwrapped.state == pytest.approx(STATE, abs=1e-15)
    layout = env.unwrapped.observation_layout
    decoded = layout.decode(obs)
    for key in ("x", "z", "vx", "vz", "q"):
        assert decoded[key] == STATE[key]
    assert decoded["theta"] == pytest.approx(STATE["theta"], abs=1e-15)
    assert layout.names[: len(STATE_NAMES)] == STATE_NAMES


def test_bad_actions_raise_with_a_message():
    env = gym.make("TailSitter/Hover-v0")
    env.reset(seed=0)
    for bad, match in (
        ([1.0], "shape"),
        ([1.0, 2.0, 3.0], "shape"),
        ([[1.0, 2.0]], "shape"),
        ([float("nan"), 0.0], "finite"),
        ([0.0, float("inf")], "finite"),
    ):
        with pytest.raises(ValueError, match=match):
            env.step(np.array(bad))
    # wrong types: TypeError naming what was expected, never OverflowError or a silent conversion
    for bad in (["a", "b"], ["1.0", "2.0"], [1 + 2j, 0.0], np.array([1j, 0]), [10**400, 0], [True, False], None):
        with pytest.raises(TypeError, match=r"2 real numbers \[thrust \(N\), torque \(N·m\)\]"):
            env.step(bad)


def test_out_of_bound_actions_are_clipped_and_reported():
    env = gym.make("TailSitter/Hover-v0")
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([1e6, -1e6]))
    assert info["action_clipped"]
    assert info["thrust"] == CASAU.thrust_max and info["torque"] == -CASAU.torque_max
    assert info["thrust_cmd"] == 1e6 and info["torque_cmd"] == -1e6
    _, _, _, _, info = env.step(np.array([CASAU.weight, 0.0]))
    assert not info["action_clipped"]


def test_bad_construction_and_reset_arguments():
    with pytest.raises(ValueError, match="unknown airframe"):
        gym.make("TailSitter/Hover-v0", airframe="cessna")
    with pytest.raises(ValueError, match="unknown option"):
        gym.make("TailSitter/Hover-v0", altitud=3.0)
    with pytest.raises(ValueError, match="integer multiple"):
        gym.make("TailSitter/Hover-v0", control_dt=0.015, physics_dt=0.002)
    with pytest.raises(ValueError, match="sensor_noise"):
        gym.make("TailSitter/Hover-v0", sensor_noise="gps")
    with pytest.raises(ValueError, match="render_mode"):
        TailSitterEnv(task="hover", render_mode="window")
    with pytest.raises(ValueError, match="unknown task"):
        TailSitterEnv(task="aerobatics")
    with pytest.raises(ValueError, match="lifting surfaces"):
        gym.make("TailSitter/Transition-v0", airframe="pvtol")
    with pytest.raises(ValueError):
        gym.make("TailSitter/PathFollowing-v0", path="lemniscate")
    env = gym.make("TailSitter/Hover-v0")
    with pytest.raises(ValueError, match="unknown state key"):
        env.reset(options={"state": {"y": 1.0}})
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"wind": 3})
    with pytest.raises(ValueError, match="finite"):
        env.reset(options={"state": {"z": float("nan")}})


def test_reward_is_the_sum_of_its_terms_and_info_has_the_flight_quantities():
    env = gym.make("TailSitter/Transition-v0")
    env.reset(seed=1)
    for _ in range(20):
        _, reward, _, _, info = env.step(np.array([0.9 * PUCCI.weight, 0.0]))
        assert reward == sum(info["reward_terms"].values())
    for key in ("alpha", "airspeed", "lift", "drag", "thrust", "torque", "thrust_cmd", "torque_cmd", "wind",
                "tracking_error", "crashed", "diverged", "is_success", "time"):
        assert key in info
    assert info["time"] == pytest.approx(20 * 0.02)
    assert info["airspeed"] > 0 and info["lift"] >= 0 and info["drag"] > 0


def test_observations_do_not_share_memory_and_no_entry_is_constant():
    env = gym.make("TailSitter/Recovery-v0")
    obs0, _ = env.reset(seed=3)
    obs1, *_ = env.step(env.action_space.sample())
    obs2, *_ = env.step(env.action_space.sample())
    assert not np.shares_memory(obs1, obs2)
    obs1_copy = obs1.copy()
    env.step(env.action_space.sample())
    np.testing.assert_array_equal(obs1, obs1_copy)
    assert np.all(obs0 != obs2)


def test_crash_into_the_ground_terminates():
    env = gym.make("TailSitter/Hover-v0")
    env.reset(seed=0, options={"state": {"z": 1.0, "theta": math.pi / 2, "vz": -5.0}})
    for _ in range(100):
        _, _reward, terminated, truncated, info = env.step(np.array([0.0, 0.0]))
        if terminated:
            break
    assert terminated and info["crashed"] and not truncated
    assert info["reward_terms"]["crash"] == -env.unwrapped.crash_penalty


def test_soft_touchdown_is_not_a_crash():
    env = gym.make("TailSitter/Hover-v0")
    # tail skids 0.35 m above the ground, sinking at 0.2 g: touches down at ~1.2 m/s < 1.5 m/s
    env.reset(seed=0, options={"state": {"z": 1.0, "theta": math.pi / 2}})
    crashed = touched = False
    for _ in range(50):
        _, _, _terminated, _, info = env.step(np.array([0.8 * CASAU.weight, 0.0]))
        crashed |= info["crashed"]
        touched |= env.unwrapped.sim.in_contact
    assert touched and not crashed and env.unwrapped.state["z"] < 0.7


def test_leaving_the_flight_envelope_terminates():
    env = gym.make("TailSitter/Hover-v0")
    env.reset(seed=0, options={"state": {"vx": 39.9, "theta": 0.0}})
    _, _, terminated, _, info = env.step(np.array([CASAU.thrust_max, 0.0]))
    for _ in range(200):
        if terminated:
            break
        _, _, terminated, _, info = env.step(np.array([CASAU.thrust_max, 0.0]))
    assert terminated and info["out_of_envelope"] and not info["crashed"]


def test_divergence_ends_the_episode_with_a_flag_and_finite_observation():
    # a physically absurd airframe: 1e-9 kg m^2 of inertia driven by 1e6 N m
    absurd = PUCCI.with_changes(name="absurd", inertia_yy=1e-9, torque_max=1e6)
    env = gym.make("TailSitter/Hover-v0", airframe=absurd)
    obs, _ = env.reset(seed=0)
    terminated, info = False, {}
    for _ in range(50):
        obs, reward, terminated, _truncated, info = env.step(np.array([absurd.weight, 1e6]))
        assert np.all(np.isfinite(obs)) and math.isfinite(reward)
        if terminated:
            break
    assert terminated and info["diverged"]
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.array([0.0, 0.0]))
    env.reset(seed=0)
    env.step(np.array([absurd.weight, 0.0]))


def test_divergence_mid_episode_in_turbulence_keeps_time_and_every_info_key():
    absurd = PUCCI.with_changes(name="absurd", inertia_yy=1e-9, torque_max=1e6)  # no aerodynamic moment
    env = gym.make("TailSitter/Hover-v0", airframe=absurd)  # default wind: Dryden turbulence
    env.reset(seed=0)
    for _ in range(10):
        _, _, terminated, _, info_ok = env.step(np.array([absurd.weight, 0.0]))
        assert not terminated
    obs, reward, terminated, truncated, info = env.step(np.array([absurd.weight, 1e6]))
    assert terminated and not truncated and info["diverged"]
    assert info["time"] > 0.2  # MuJoCo's auto-reset is off: time did not jump back to 0
    assert set(info_ok) <= set(info)
    assert np.all(np.isfinite(obs)) and math.isfinite(reward)


def test_episode_truncates_at_the_task_duration():
    env = gym.make("TailSitter/Hover-v0", duration=0.5)
    env.reset(seed=0)
    steps = 0
    while True:
        _, _, terminated, truncated, info = env.step(np.array([CASAU.weight, 0.0]))
        steps += 1
        if terminated or truncated:
            break
    assert truncated and steps == 25 and not terminated
    assert info["time"] == pytest.approx(0.5)


def test_frame_skip_sets_the_control_period():
    env = gym.make("TailSitter/Hover-v0", frame_skip=5, physics_dt=0.004)
    assert env.unwrapped.dt == pytest.approx(0.02) and env.unwrapped.sim.frame_skip == 5
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([CASAU.weight, 0.0]))
    assert info["time"] == pytest.approx(0.02)
    with pytest.raises(ValueError, match="frame_skip"):
        gym.make("TailSitter/Hover-v0", frame_skip=0)
    with pytest.raises(ValueError, match="not both"):
        gym.make("TailSitter/Hover-v0", frame_skip=5, control_dt=0.02, physics_dt=0.002)


def test_action_space_is_in_physical_units():
    env = gym.make("TailSitter/Transition-v0")
    np.testing.assert_allclose(env.action_space.low, [PUCCI.thrust_min, -PUCCI.torque_max], rtol=1e-6)
    np.testing.assert_allclose(env.action_space.high, [PUCCI.thrust_max, PUCCI.torque_max], rtol=1e-6)
    assert env.unwrapped.dt == pytest.approx(0.02)


def test_action_space_bounds_are_never_clipped():
    for env_id in ENV_IDS:
        env = gym.make(env_id)
        env.reset(seed=0)
        for action in (env.action_space.low, env.action_space.high):
            _, _, _, _, info = env.step(action)
            assert not info["action_clipped"], (env_id, action)


def test_hover_target_is_the_nominal_point_and_reset_noise_displaces_the_start():
    env = gym.make("TailSitter/Hover-v0", wind="calm", altitude=15.0)
    errors = []
    for seed in range(5):
        obs, _info = env.reset(seed=seed)
        assert env.unwrapped.task.target == (0.0, 15.0)
        d = env.unwrapped.observation_layout.decode(obs)
        errors.append(math.hypot(d["x_error"], d["z_error"]))
        assert d["x_error"] == pytest.approx(env.unwrapped.state["x"]) and d["z_error"] == pytest.approx(env.unwrapped.state["z"] - 15.0)
    assert min(errors) > 0.0 and max(errors) <= math.sqrt(2.0)


def test_path_following_observation_is_computed_from_the_measured_state():
    env = gym.make("TailSitter/PathFollowing-v0", sensor_noise={"position": 0.3})
    obs, _ = env.reset(seed=2)
    layout = env.unwrapped.observation_layout
    task = env.unwrapped.task
    d = layout.decode(obs)
    measured = task.path.project(d["x"] - task.origin[0], d["z"] - task.origin[1])
    true = task.path.project(env.unwrapped.state["x"] - task.origin[0], env.unwrapped.state["z"] - task.origin[1])
    assert d["path_distance"] == pytest.approx(measured.signed_distance, abs=1e-9)
    assert abs(measured.signed_distance - true.signed_distance) > 1e-3  # the noise is really there


def test_one_wind_model_instance_serves_several_envs():
    from tailsitter.envs.wind import DrydenTurbulence

    wind = DrydenTurbulence(sigma_u=1.0, sigma_w=0.5, length_u=100.0, length_w=20.0, airspeed=5.0, dt=0.002)
    envs = gym.vector.SyncVectorEnv([lambda: gym.make("TailSitter/Hover-v0", wind=wind) for _ in range(2)])
    envs.reset(seed=0)
    for _ in range(5):
        envs.step(np.tile(np.array([CASAU.weight, 0.0], dtype=np.float32), (2, 1)))
    envs.close()


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"duration": 0.0}, "duration"),
        ({"altitude": -1.0}, "altitude"),
        ({"reset_noise": {"speed": 1.0}}, "unknown key"),
        ({"reset_noise": {"x": -1.0}}, "half-width"),
        ({"envelope": {"max_speed": 3}}, "FlightEnvelope"),
        ({"crash_penalty": float("nan")}, "crash_penalty"),
    ],
)
def test_impossible_task_and_env_parameters_are_rejected(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make("TailSitter/Hover-v0", **kwargs)


def test_reset_state_must_be_a_dict():
    env = gym.make("TailSitter/Hover-v0")
    with pytest.raises(ValueError, match="must be a dict"):
        env.reset(options={"state": None})


def test_impact_speed_is_measured_at_the_substep_of_contact():
    """A 40 ms control step (20 substeps) in which the tail hits the ground at ~3 m/s: the contact
    has stopped the body by the step's end (measured 0.13 m/s), but the crash test uses the speed
    at the substeps in contact (measured 3.18 m/s), so it is a crash."""
    env = gym.make("TailSitter/Hover-v0", wind="calm", control_dt=0.04)
    env.reset(seed=0, options={"state": {"z": 0.75, "theta": math.pi / 2, "vz": -3.0}})
    _, _, terminated, _, info = env.step(np.array([0.0, 0.0]))
    state = env.unwrapped.state
    assert math.hypot(state["vx"], state["vz"]) < CASAU.touchdown_speed < 2.5 < env.unwrapped.sim.contact_speed
    assert terminated and info["crashed"]



@pytest.mark.parametrize("direction, speeds, expected", [
    (0, [-3.0, -1.0, 0.5, 3.0], [2.0, 1.0, 0.5, 2.0]),    # either way, capped at 2 m/s
    (1, [-3.0, -1.0, 0.5, 3.0], [-2.0, -1.0, 0.5, 2.0]),  # along the path earns, against it costs
    (-1, [-3.0, -1.0, 0.5, 3.0], [2.0, 1.0, -0.5, -2.0]),
])
def test_path_following_progress_term_in_its_direction(direction, speeds, expected):
    from tailsitter.envs.tasks.path_following import PathFollowingConfig, progress_reward
    from tailsitter.envs.xp import ARRAYS

    config = PathFollowingConfig(progress_weight=0.5, progress_direction=direction)
    np.testing.assert_array_equal(progress_reward(ARRAYS, config, np.array(speeds)), 0.5 * np.array(expected))
    from tailsitter.envs.xp import FLOATS

    assert progress_reward(FLOATS, config, speeds[1]) == 0.5 * expected[1]  # floats and arrays alike


def test_path_following_progress_direction_is_checked():
    with pytest.raises(ValueError, match="progress_direction must be -1, 0 or"):
        gym.make("TailSitter/PathFollowing-v0", progress_direction=2)
