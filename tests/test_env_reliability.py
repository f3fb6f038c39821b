"""Nothing lost, nothing silent: copies, failed resets, bad input, stepping after the end, MuJoCo's warnings.

Each test reproduces a defect found by fuzzing or by a newcomer (issue 11, items 1-6).
"""

from __future__ import annotations

import copy
import math
import os
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest

import tailsitter  # noqa: F401
from tailsitter.envs import ENV_IDS
from tailsitter.envs.physics.airframes import FlightEnvelope


def _actions(env, n, seed=3):
    rng = np.random.default_rng(seed)
    a = env.unwrapped.airframe
    return [np.array([rng.uniform(0.8, 1.2) * min(a.weight, a.thrust_max), rng.uniform(-0.05, 0.05) * a.torque_max],
                     dtype=np.float32) for _ in range(n)]


def _fly(env, actions):
    out = []
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        out.append((obs, reward, info["wind"], info["alpha"]))
        if terminated or truncated:
            break
    return out


def _same(a, b):
    assert len(a) == len(b)
    for (o1, r1, w1, al1), (o2, r2, w2, al2) in zip(a, b):
        assert np.array_equal(o1, o2) and r1 == r2 and w1 == w2 and al1 == al2


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_deepcopy_and_pickle_continue_the_same_flight_bit_for_bit(env_id):
    env = gym.make(env_id, sensor_noise="casau" if "Hover" in env_id else None)
    for surface in env.unwrapped.airframe.surfaces:  # a scalar call caches ctypes buffers on the model
        surface.coefficients.coefficients(0.1)
    env.reset(seed=4)
    actions = _actions(env, 60)
    _fly(env, actions[:10])
    twin = copy.deepcopy(env)
    thawed = pickle.loads(pickle.dumps(env))
    original = _fly(env, actions[10:])
    _same(original, _fly(twin, actions[10:]))
    _same(original, _fly(thawed, actions[10:]))
    # the copies own their MjData: stepping one does not move the other
    assert twin.unwrapped.sim.data is not env.unwrapped.sim.data
    assert twin.unwrapped.sim.plugin_state.base is not env.unwrapped.sim.plugin_state.base


def test_a_failed_reset_leaves_the_env_exactly_as_it_was():
    env = gym.make("TailSitter/Hover-v0")  # Dryden wind: the case that raised "time went back"
    ref = gym.make("TailSitter/Hover-v0")
    actions = _actions(env, 40)
    for e in (env, ref):
        e.reset(seed=2)
        _fly(e, actions[:20])
    for bad in ({"state": {"x": math.nan}}, {"state": {"x": None}}, {"state": {"vx": 1e308}}, {"nope": 1},
                {"state": {"z": -5.0e6}}):
        with pytest.raises((ValueError, TypeError)):
            env.reset(seed=9, options=bad)
    _same(_fly(ref, actions[20:]), _fly(env, actions[20:]))


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        ({"control_dt": "0.02"}, TypeError, "control_dt must be a real number"),
        ({"control_dt": True}, TypeError, "control_dt must be a real number"),
        ({"control_dt": -0.02}, ValueError, "control_dt must be a positive"),
        ({"physics_dt": 0.003}, ValueError, "integer multiple"),
        ({"render_mode": 1}, ValueError, "render_mode must be None or one of"),
        ({"render_mode": "Human"}, ValueError, "render_mode"),
        ({"camera": "nope"}, ValueError, "unknown camera 'nope'"),
        ({"width": 0}, ValueError, "width must be a positive integer"),
        ({"height": 2.5}, TypeError, "height must be a positive integer"),
        ({"target": (1,)}, ValueError, "target"),
        ({"weights": None}, ValueError, "weights"),
        ({"envelope": "bad"}, ValueError, "envelope must be a FlightEnvelope"),
        ({"crash_penalty": "100"}, TypeError, "crash_penalty"),
        ({"integrator": "rk4"}, ValueError, "unknown integrator"),
        ({"turbulence": "cubic"}, ValueError, "turbulence"),
        ({"sensor_noise": {"velocity": 1e308}}, ValueError, "sensor noise velocity"),
        ({"sensor_noise": {"velocity": "0.1"}}, TypeError, "sensor noise velocity"),
    ],
)
def test_bad_construction_arguments_raise_a_clear_error_at_construction(kwargs, error, match):
    with pytest.raises(error, match=match):
        gym.make("TailSitter/Hover-v0", **kwargs)


def test_an_envelope_with_nan_is_refused():
    with pytest.raises(ValueError, match="FlightEnvelope.max_speed"):
        FlightEnvelope(math.nan, 100.0, 60.0)


def test_bad_reset_options_raise_value_or_type_errors():
    env = gym.make("TailSitter/Hover-v0")
    with pytest.raises(TypeError, match=r"options\['state'\]\['x'\] must be a real number"):
        env.reset(options={"state": {"x": None}})
    with pytest.raises(ValueError, match="unknown state key"):
        env.reset(options={"state": {"w": 0.0}})
    with pytest.raises(ValueError, match="outside the flight envelope"):
        env.reset(options={"state": {"vx": 1e3}})


def test_a_start_at_an_extreme_state_is_refused_not_turned_into_inf():
    env = gym.make("TailSitter/PathFollowing-v0")
    with pytest.raises(ValueError, match="outside the flight envelope"):
        env.reset(options={"state": {"x": 1.7e308}})


def test_stepping_after_termination_raises_and_never_rewards_a_crash():
    env = gym.make("TailSitter/Hover-v0", wind="calm")
    env.reset(seed=0, options={"state": {"z": 0.75, "vz": -8.0}})
    terminated = False
    for _ in range(50):
        _, reward, terminated, _truncated, info = env.step(np.zeros(2, dtype=np.float32))
        if terminated:
            break
    assert terminated and info["crashed"] and reward < 0  # the premise: a crash
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(np.zeros(2, dtype=np.float32))
    env.reset(seed=1)
    env.step(np.zeros(2, dtype=np.float32))  # a reset makes it usable again


def test_mujoco_warnings_reach_python_and_no_log_file_is_written(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    env = gym.make("TailSitter/Transition-v0", wind="calm")
    env.reset(seed=0)
    env.unwrapped.sim.data.qvel[2] = 1e12  # a diverging state
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        _, _, terminated, _, info = env.step(np.zeros(2, dtype=np.float32))
    assert terminated and info["diverged"]
    assert any("MuJoCo" in str(w.message) and "unstable" in str(w.message) for w in caught), [str(w.message) for w in caught]
    assert not os.path.exists(tmp_path / "MUJOCO_LOG.TXT")


@pytest.mark.parametrize("vector", [False, True])
def test_a_huge_or_unwrappable_start_names_the_key(vector):
    env = (gym.make_vec("TailSitter/Hover-v0", 2, vectorization_mode="vector_entry_point") if vector
           else gym.make("TailSitter/Hover-v0"))
    with pytest.raises(ValueError, match=r"options\['state'\]\['x'\] = 1000000000.* too large for a float"):
        env.reset(options={"state": {"x": 10**400}})
    for theta in (1e300, -1e300):
        with pytest.raises(ValueError, match="initial pitch theta must be within"):
            env.reset(options={"state": {"theta": theta}})
    obs, _ = env.reset(seed=0, options={"state": {"theta": 7.0}})  # a few turns are wrapped
    assert np.all(np.isfinite(obs))


def test_a_refused_first_reset_leaves_the_env_as_it_was_and_steps_refuse_cleanly():
    """Gymnasium 1.4's PassiveEnvChecker broke every later step after a refused first reset (it
    is off for the tailsitter ids: they pass check_env)."""
    env = gym.make("TailSitter/Hover-v0")
    with pytest.raises(ValueError, match="outside the flight envelope"):
        env.reset(seed=0, options={"state": {"x": 1e9}})
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(np.array([16.0, 0.0], dtype=np.float32))
    assert env.unwrapped.sim.time == 0.0  # nothing flew
    obs, _ = env.reset(seed=0)
    fresh = gym.make("TailSitter/Hover-v0")
    np.testing.assert_array_equal(obs, fresh.reset(seed=0)[0])
    for _ in range(3):
        a = np.array([16.0, 0.0], dtype=np.float32)
        np.testing.assert_array_equal(env.step(a)[0], fresh.step(a)[0])
