"""Landing-v0: the ground contact it reads, the trim it starts from, its touchdown rules, its baseline."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import tailsitter  # noqa: F401
from tailsitter.envs.physics.airframes import AIRFRAMES, CASAU, PUCCI
from tailsitter.envs.physics.ground import GroundClearance
from tailsitter.envs.physics.model import build_model
from tailsitter.envs.physics.trim import level_trim
from tailsitter.envs.physics.wrench import state_derivative
from tailsitter.envs.xp import ARRAYS, FLOATS


@pytest.mark.parametrize("name", sorted(AIRFRAMES))
def test_clearance_in_closed_form_is_mujocos_contact_depth(name):
    ground = GroundClearance(build_model(AIRFRAMES[name], 0.005))
    rng = np.random.default_rng(1)
    z, theta = rng.uniform(-0.3, 1.2, 3000), rng.uniform(-math.pi, math.pi, 3000)
    clearance = ground.clearance(ARRAYS, z, theta)
    assert (clearance < 0).sum() > 500 and (clearance > 0).sum() > 500  # the premise: both sides sampled
    for zi, ti, ci in zip(z, theta, clearance):
        depth = ground.depth(zi, ti)  # MuJoCo's collision detection
        assert depth == pytest.approx(max(0.0, -ci), abs=1e-12)
        assert ground.clearance(FLOATS, float(zi), float(ti)) == pytest.approx(ci, abs=1e-15)
    # standing on its tail: the skids and the fuselage's end touch at the resting altitude
    rest = ground.resting_altitude(math.pi / 2)
    assert ground.depth(rest - 1e-4, math.pi / 2) == pytest.approx(1e-4, abs=1e-9)


@pytest.mark.parametrize("airframe, pitch_deg, torque", [(CASAU, 10.09, 1.468), (PUCCI, 4.03, 0.0)])
def test_the_level_trim_holds_its_speed_and_altitude(airframe, pitch_deg, torque):
    """Casau's own trim at θ = 10° is u = 13.0, w = 2.3 m/s (13.2 m/s); Pucci's §V cruise ends at α ≈ 4°."""
    speed = airframe.transition.target_speed
    trim = level_trim(airframe, speed)
    assert math.degrees(trim.theta) == pytest.approx(pitch_deg, abs=0.01)
    assert trim.torque == pytest.approx(torque, abs=1e-3)
    d = state_derivative(airframe, np.array([0.0, 50.0, trim.theta, speed, 0.0, 0.0]), trim.thrust, trim.torque)
    np.testing.assert_allclose(d[3:], 0.0, atol=1e-9)
    env = gym.make("TailSitter/Landing-v0", airframe=airframe.name, reset_noise={}, pad_distance=200.0,
                   control_dt=0.004 if airframe is PUCCI else 0.02)
    env.reset(seed=0)
    for _ in range(int(1.0 / env.unwrapped.dt)):  # 1 s open loop at the trim inputs
        _, _, terminated, _, _ = env.step(np.array([trim.thrust, trim.torque]))
        assert not terminated
    s = env.unwrapped.state
    assert abs(s["vz"]) < 1e-6 and abs(s["vx"] - speed) < 1e-6 and abs(s["z"] - 20.0) < 1e-6


def _drop(vz: float, x: float = 60.0, theta: float = math.pi / 2, thrust_factor: float = 1.0, lift_off: bool = False):
    """An aircraft just above the pad, descending at ``vz``: steps until the episode ends."""
    env = gym.make("TailSitter/Landing-v0", reset_noise={})
    task = env.unwrapped.task
    env.reset(seed=0, options={"state": {"x": x, "z": task.z_rest + 0.05, "theta": theta, "vx": 0.0, "vz": vz,
                                         "q": 0.0}})
    weight = env.unwrapped.airframe.weight
    for k in range(400):
        thrust = weight * thrust_factor
        if lift_off and env.unwrapped.episode["touched"]:
            thrust = 2.0 * weight
        _, _, terminated, truncated, info = env.step(np.array([thrust, 0.0]))
        if terminated or truncated:
            return info, env.unwrapped.episode, k + 1
    raise AssertionError("the episode did not end")


def test_a_soft_touchdown_on_the_pad_is_a_landing_after_the_settle_time():
    info, ep, steps = _drop(-0.3)
    assert info["finished"] and info["is_success"] and not info["crashed"]
    assert ep["touchdown_speed"] == pytest.approx(0.3, abs=0.05) and ep["pad_distance"] == pytest.approx(0.0)
    assert steps * 0.02 == pytest.approx(1.0 + 0.05 / 0.3, abs=0.1)  # 1 s settle after ~0.17 s of descent
    assert info["reward_terms"]["landing"] == 100.0


@pytest.mark.parametrize("kwargs, why", [
    ({"vz": -0.8}, "too fast"),
    ({"vz": -0.3, "x": 62.0}, "off the pad"),
    ({"vz": -0.3, "theta": math.pi / 2 + math.radians(15)}, "tilted"),
    ({"vz": -0.3, "lift_off": True}, "bounced"),
])
def test_a_touchdown_outside_the_limits_ends_the_episode_without_success(kwargs, why):
    info, ep, steps = _drop(**kwargs)
    assert info["finished"] and not info["is_success"] and not info["crashed"], why
    assert info["reward_terms"]["landing"] == 0.0
    if why == "bounced":
        assert ep["bounced"]
    else:
        assert steps * 0.02 < 0.5  # ended at the touchdown, not after the settle time


def test_contact_faster_than_the_airframes_touchdown_speed_is_a_crash():
    info, _, _ = _drop(-3.0, thrust_factor=0.0)
    assert info["crashed"] and not info["finished"] and not info["is_success"]
    assert info["reward_terms"]["crash"] == -100.0


def test_casaus_automaton_with_the_landing_law_lands():
    from tailsitter.controllers.registry import make_policy

    env = gym.make("TailSitter/Landing-v0")
    policy = make_policy("casau", env)
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        policy.reset()
        while True:
            action, _ = policy.predict(obs)
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        ep = env.unwrapped.episode
        assert info["is_success"], (seed, ep)
        assert ep["touchdown_speed"] < 0.3 and ep["pad_distance"] < 0.05 and 5.0 < ep["balloon"] < 8.0
        assert 5.0 < ep["time_to_hover"] < 10.0 and info["time"] < 50.0


def test_a_landing_ends_as_the_tasks_end_not_as_a_failure():
    from tailsitter.controllers.rollout import end_reason

    info = {"crashed": np.array([False, True]), "out_of_envelope": np.array([False, False]),
            "diverged": np.array([False, False]), "finished": np.array([True, False])}
    assert end_reason(info, 0, True) == "terminated (finished)"
    assert end_reason(info, 1, True) == "terminated (crashed)"
    assert end_reason(info, 0, False) == "time limit"
