"""Starts inside the ground are refused (the contact solver would kick the airframe out).

The depth is MuJoCo's collision of the airframe's geoms with the ground plane; it is checked
here against the airframe's geometry by hand: at hover pitch the tail end of the fuselage
capsule is lowest, at nose-down the nose.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import tailsitter  # noqa: F401
from tailsitter.envs.physics.airframes import CASAU, PUCCI
from tailsitter.envs.physics.ground import GroundClearance
from tailsitter.envs.physics.model import build_model


@pytest.mark.parametrize("airframe", [CASAU, PUCCI], ids=lambda a: a.name)
def test_depth_is_the_airframe_geometry_below_its_centre_of_mass(airframe):
    g = airframe.geometry
    ground = GroundClearance(build_model(airframe, 0.005))
    tail = g.fuselage_length - g.nose_x + g.fuselage_radius  # below the CoM, nose up
    nose = g.nose_x + g.fuselage_radius  # nose down
    assert ground.depth(0.0, math.pi / 2) == pytest.approx(tail, abs=1e-9)
    assert ground.depth(0.0, -math.pi / 2) == pytest.approx(nose, abs=1e-9)
    assert ground.depth(0.25, math.pi / 2) == pytest.approx(tail - 0.25, abs=1e-9)
    assert ground.depth(tail + 1e-6, math.pi / 2) == 0.0
    depth, theta = ground.deepest(0.0, np.linspace(-math.pi, math.pi, 9))
    assert (depth, theta) == (pytest.approx(tail, abs=1e-9), pytest.approx(math.pi / 2))


def test_a_given_start_in_the_ground_is_refused_and_one_resting_on_it_is_not():
    env = gym.make("TailSitter/Hover-v0")  # the Casau airframe
    tail = CASAU.geometry.fuselage_length - CASAU.geometry.nose_x + CASAU.geometry.fuselage_radius
    with pytest.raises(ValueError, match=r"theta = 1.5707963267948966 rad puts the airframe 0\.095 m into the ground"):
        env.reset(seed=0, options={"state": {"z": tail - 0.095}})
    obs, _ = env.reset(seed=0, options={"state": {"z": tail}})  # standing on its tail
    assert obs[1] == pytest.approx(tail)


def test_a_task_whose_random_starts_reach_into_the_ground_is_refused_at_construction():
    # altitude 1.5 m less the default reset noise of 1 m: 0.5 m, the tail reaches 0.695 m down
    with pytest.raises(ValueError, match=r"starts reach down to z = 0\.500 m.*0\.195 m into the ground"):
        gym.make("TailSitter/Hover-v0", altitude=1.5)
    with pytest.raises(ValueError, match="into the ground"):
        gym.make_vec("TailSitter/Hover-v0", 4, vectorization_mode="vector_entry_point", altitude=1.5)
    with pytest.raises(ValueError, match="into the ground"):  # any pitch: the tail's 0.695 m
        gym.make("TailSitter/Recovery-v0", altitude=0.6)
    with pytest.raises(ValueError, match="with randomization.start"):  # 20 m less 1 m less 18.5 m
        gym.make_vec("TailSitter/Hover-v0", 2, vectorization_mode="vector_entry_point",
                     randomization={"start": {"z": 18.5}})
    gym.make("TailSitter/Hover-v0", altitude=1.5, reset_noise={"z": 0.5})  # 1.0 m: clear
    gym.make("TailSitter/Recovery-v0", altitude=0.7)


def test_the_vector_env_refuses_a_start_in_the_ground_and_keeps_its_state():
    venvs = [gym.make_vec("TailSitter/Hover-v0", 2, vectorization_mode="vector_entry_point") for _ in range(2)]
    for venv in venvs:
        venv.reset(seed=0)
    with pytest.raises(ValueError, match="into the ground"):
        venvs[0].reset(options={"reset_mask": np.array([False, True]), "state": {"z": 0.3}})
    actions = np.tile([9.0, 0.0], (2, 1))
    np.testing.assert_array_equal(venvs[0].step(actions)[0], venvs[1].step(actions)[0])  # as if never asked


def test_a_vector_reset_refused_for_one_sub_env_changes_none():
    """The second sub-env's randomised start leaves the envelope: the reset raises, and every
    sub-env (the first, drawn before, included) flies on as if it had never been asked."""
    kwargs = {"vectorization_mode": "vector_entry_point", "randomization": {"start": {"vx": 1.0}}}
    venvs = [gym.make_vec("TailSitter/Hover-v0", 3, **kwargs) for _ in range(2)]
    for venv in venvs:
        venv.reset(seed=0)
    max_speed = venvs[0].unwrapped.config.envelope.max_speed
    with pytest.raises(ValueError, match="outside the flight envelope"):
        venvs[0].reset(options={"state": {"vx": max_speed - 0.5}})
    actions = np.tile([9.0, 0.0], (3, 1))
    for _ in range(2):  # the second step: generators of the next episodes untouched too
        np.testing.assert_array_equal(venvs[0].step(actions)[0], venvs[1].step(actions)[0])
    for venv in venvs:
        venv.reset()
    np.testing.assert_array_equal(venvs[0].step(actions)[0], venvs[1].step(actions)[0])
