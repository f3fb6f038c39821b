"""The compiled MuJoCo model carries the preset's physics exactly, in the project frame."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from tailsitter.envs.physics.airframes import AIRFRAMES, CASAU, PUCCI, Airframe, get_airframe
from tailsitter.envs.physics.model import build_model


@pytest.mark.parametrize("name", sorted(AIRFRAMES))
def test_mass_inertia_gravity_equal_the_preset(name):
    airframe = AIRFRAMES[name]
    model = build_model(airframe, 0.002)
    body = model.body("aircraft").id
    assert model.body_mass[body] == airframe.mass
    assert model.body_inertia[body][1] == airframe.inertia_yy
    np.testing.assert_array_equal(model.body_ipos[body], [0, 0, 0])
    np.testing.assert_array_equal(model.opt.gravity, [0, 0, -airframe.gravity])
    assert model.opt.timestep == 0.002
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert build_model(airframe, 0.002, "Euler").opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
    # total mass of the tree: the geoms carry no mass of their own
    assert model.body_subtreemass[body] == airframe.mass


def test_changed_airframe_changes_the_model():
    heavier = PUCCI.with_changes(mass=12.5, inertia_yy=2.0)
    model = build_model(heavier, 0.002)
    body = model.body("aircraft").id
    assert model.body_mass[body] == 12.5 and model.body_inertia[body][1] == 2.0


@pytest.mark.parametrize("theta", [0.0, math.pi / 2, -3 * math.pi / 4])
def test_pitch_joint_is_nose_up_and_thrust_acts_along_the_nose(theta):
    """At rest (no airspeed) only thrust (less Casau's slipstream drag, also along the nose) and gravity act."""
    model = build_model(CASAU, 0.002)
    data = mujoco.MjData(model)
    data.qpos[:] = (0.0, 10.0, theta)
    data.userdata[:] = (5.0, 0.0)
    mujoco.mj_forward(model, data)
    body = model.body("aircraft").id
    nose = data.xmat[body].reshape(3, 3)[:, 0]
    np.testing.assert_allclose(nose, [math.cos(theta), 0.0, math.sin(theta)], atol=1e-12)
    # Casau (4)-(5): ½ρ u_p² A_p,hs c_D(0) with u_p² = T/(ρ A_p): T A_p,hs c_D(0) / (2 A_p)
    stabiliser = CASAU.surfaces[1]
    net = 5.0 * (1.0 - stabiliser.slipstream_area * stabiliser.coefficients.cd0 / (2.0 * CASAU.propeller_disk_area))
    acc = data.qacc
    np.testing.assert_allclose(acc[:2], [net / CASAU.mass * math.cos(theta), net / CASAU.mass * math.sin(theta) - 9.81],
                               atol=1e-9)
    assert abs(acc[2]) < 1e-9


def test_torque_actuator_is_nose_up_positive():
    model = build_model(CASAU, 0.002)
    data = mujoco.MjData(model)
    data.qpos[:] = (0.0, 10.0, 0.3)
    data.userdata[:] = (0.0, 0.4)
    mujoco.mj_forward(model, data)
    assert data.qacc[2] == pytest.approx(0.4 / CASAU.inertia_yy, rel=1e-9)


def test_xfrc_applied_acts_at_the_centre_of_mass():
    """A pure force written to xfrc_applied produces no pitch acceleration (the CoM is the body origin)."""
    model = build_model(CASAU, 0.002)
    data = mujoco.MjData(model)
    data.qpos[:] = (0.0, 10.0, 0.7)
    mujoco.mj_forward(model, data)
    body = model.body("aircraft").id
    np.testing.assert_allclose(data.xipos[body], data.xpos[body], atol=1e-12)
    data.xfrc_applied[body] = [3.0, 0.0, -2.0, 0.0, 0.0, 0.0]
    mujoco.mj_forward(model, data)
    assert abs(data.qacc[2]) < 1e-9


def test_bad_airframes_are_rejected():
    with pytest.raises(ValueError, match="unknown airframe"):
        get_airframe("cessna")
    with pytest.raises(ValueError, match="mass"):
        PUCCI.with_changes(mass=-1.0)
    with pytest.raises(ValueError, match="thrust_min"):
        PUCCI.with_changes(thrust_min=500.0)
    with pytest.raises(ValueError, match="physics_dt"):
        build_model(PUCCI, float("nan"))
    assert isinstance(get_airframe(PUCCI), Airframe)
