"""The tasks' starts and success rule (issue 21): success held for a stated time, settling time,
wide default starts, and the papers' starts by name."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import tailsitter  # noqa: F401
from tailsitter.controllers.registry import make_policy
from tailsitter.envs.tasks.path_following import MANIFOLD_NOISE, PAPER_NOISE
from tailsitter.envs.tasks.transition import START_NOISE


def _fly(env, policy, seed):
    """(times, is_success, the episode memory's settling_time) of each step of one episode."""
    obs, _ = env.reset(seed=seed)
    policy.reset()
    times, success, settled = [], [], []
    while True:
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        times.append(info["time"])
        success.append(bool(info["is_success"]))
        settled.append(float(env.unwrapped.episode["settling_time"]))
        if terminated or truncated:
            return np.array(times), np.array(success), np.array(settled)


@pytest.mark.parametrize("hold", [0.0, 3.0])
def test_hover_success_needs_the_goal_held_for_the_stated_time(hold):
    """Casau's LQR reaches the point in ~2 s: is_success turns on exactly ``hold`` after the goal's
    last onset (the episode memory's settling_time), and stays on while the goal holds."""
    env = gym.make("TailSitter/Hover-v0", success_hold=hold)
    times, success, settled = _fly(env, make_policy("casau", env), seed=3)
    assert success[-1]
    onset = settled[-1]
    assert 0.0 < onset < 8.0
    # from the goal's onset on, success is off for `hold` seconds and on after
    after = times >= onset - 1e-9
    expected = times - onset >= hold - 1e-9
    assert np.array_equal(success[after], expected[after])
    if hold:
        assert not success[after][0]


def test_success_hold_is_checked():
    with pytest.raises(ValueError, match="success_hold"):
        gym.make("TailSitter/Recovery-v0", success_hold=-1.0)
    with pytest.raises(TypeError):
        gym.make("TailSitter/Transition-v0", success_hold="3")


@pytest.mark.parametrize("env_id", ["TailSitter/Hover-v0", "TailSitter/Recovery-v0", "TailSitter/Transition-v0",
                                    "TailSitter/PathFollowing-v0"])
def test_settling_time_is_a_task_metric_and_the_vector_env_agrees(env_id):
    from tailsitter.envs.tasks import task_class

    assert "settling_time" in task_class(env_id).metrics
    env = gym.make(env_id)
    venv = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point")
    obs1, _ = env.reset(seed=7)
    obsv, _ = venv.reset(seed=7)
    action = np.array([env.unwrapped.airframe.weight if env_id != "TailSitter/PathFollowing-v0" else 1.0, 0.0])
    for _ in range(40):
        _, _, t1, _, info1 = env.step(action)
        _, _, tv, _, infov = venv.step(np.stack([action, action]))
        assert bool(info1["is_success"]) == bool(infov["is_success"][0])
        a, b = env.unwrapped.episode["settling_time"], venv.unwrapped.episode_value("settling_time", 0)
        assert (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, abs=1e-12)
        if t1:
            break


def test_transition_default_start_is_wide_and_turbulent_and_the_paper_start_is_exact_and_calm():
    env = gym.make("TailSitter/Transition-v0")
    task = env.unwrapped.task
    assert task.config.start == "random" and task.config.reset_noise == START_NOISE
    assert task.default_wind["type"] == "dryden" and task.default_wind["airspeed"] == 20.0
    starts = []
    for seed in range(40):
        env.reset(seed=seed)
        starts.append(list(env.unwrapped.state.values()))
    starts = np.array(starts)
    # pucci: 100 m, hover at rest, ±20 m, ±0.35 rad, ±2 / ±1 m/s, ±0.3 rad/s
    for column, key in zip(starts.T[1:], ("z", "theta", "vx", "vz", "q")):
        centre = {"z": 100.0, "theta": math.pi / 2}.get(key, 0.0)
        assert np.max(np.abs(column - centre)) <= START_NOISE[key] + 1e-12
        assert np.max(np.abs(column - centre)) > 0.7 * START_NOISE[key], key  # the width is used
    paper = gym.make("TailSitter/Transition-v0", start="paper")
    assert paper.unwrapped.task.default_wind is None and paper.unwrapped.task.config.reset_noise == {}
    for seed in (0, 1):
        paper.reset(seed=seed)
        assert paper.unwrapped.state == {"x": 0.0, "z": 100.0, "theta": math.pi / 2, "vx": 0.0, "vz": 0.0, "q": 0.0}
    with pytest.raises(ValueError, match="start must be one of"):
        gym.make("TailSitter/Transition-v0", start="papers")


def test_path_following_paper_start_is_consolinis_and_the_default_turns_the_heading():
    paper = gym.make("TailSitter/PathFollowing-v0", start="paper")
    task = paper.unwrapped.task
    assert task.config.reset_noise == PAPER_NOISE
    wide = gym.make("TailSitter/PathFollowing-v0")
    assert wide.unwrapped.task.config.start == "manifold" and wide.unwrapped.task.config.reset_noise == MANIFOLD_NOISE
    # the paper start: on the manifold 3-7 cm outside the path, the velocity along it
    for seed in range(5):
        paper.reset(seed=seed)
        d = paper.unwrapped.episode["distance"]
        assert -0.07 - 1e-12 <= d <= -0.03 + 1e-12
    # a heading error turns the velocity at the same speed
    base, turned = task._start_state(-0.05), task._start_state(-0.05, 0.3)
    assert math.hypot(base["vx"], base["vz"]) == pytest.approx(math.hypot(turned["vx"], turned["vz"]), rel=1e-12)
    angle = math.atan2(turned["vz"], turned["vx"]) - math.atan2(base["vz"], base["vx"])
    assert angle == pytest.approx(0.3, abs=1e-12)
    with pytest.raises(ValueError, match="heading"):
        gym.make("TailSitter/PathFollowing-v0", airframe="casau", start="rest", reset_noise={"heading": 0.1})
