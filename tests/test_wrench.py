"""The vectorised wrench and equations of motion equal the simulator's per-substep physics."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from tailsitter.envs.airframes import AIRFRAMES
from tailsitter.envs.sim import Simulator
from tailsitter.envs.wind import ConstantWind
from tailsitter.envs.wrench import aerodynamic_wrench, aerodynamic_wrench_at, state_derivative


def _random_states(rng, n):
    return np.column_stack([
        rng.uniform(-5, 5, n), rng.uniform(5, 50, n), rng.uniform(-np.pi, np.pi, n),
        rng.uniform(-25, 25, n), rng.uniform(-15, 15, n), rng.uniform(-3, 3, n),
    ])


@pytest.mark.parametrize("name", sorted(AIRFRAMES))
def test_vectorised_wrench_and_accelerations_match_the_simulator(name):
    airframe = AIRFRAMES[name]
    rng = np.random.default_rng(7)
    states = _random_states(rng, 40)
    wind = (2.5, -1.0)
    thrust, torque = 0.7 * airframe.thrust_max, 0.3 * airframe.torque_max
    fx, fz, moment = aerodynamic_wrench(airframe, states, wind, thrust)
    derivative = state_derivative(airframe, states, thrust, torque, wind)
    sim = Simulator(airframe, ConstantWind(*wind), 0.002, 0.002)
    body = sim.model.body("aircraft").id
    for i, state in enumerate(states):
        sim.reset(dict(zip(("x", "z", "theta", "vx", "vz", "q"), state)), np.random.default_rng(0))
        sim.step(thrust, torque)  # one substep: writes the wrench of the initial state
        xfrc = sim.data.xfrc_applied[body]
        np.testing.assert_allclose([xfrc[0], xfrc[2], -xfrc[4]], [fx[i], fz[i], moment[i]], rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(aerodynamic_wrench_at(airframe, *state[2:], wind, thrust), [fx[i], fz[i], moment[i]],
                                   rtol=1e-12, atol=1e-9)
        # MuJoCo's accelerations for that wrench and those actuators
        sim.reset(dict(zip(("x", "z", "theta", "vx", "vz", "q"), state)), np.random.default_rng(0))
        sim.data.ctrl[:] = (thrust, torque)
        sim.data.xfrc_applied[body] = [fx[i], 0, fz[i], 0, -moment[i], 0]
        mujoco.mj_forward(sim.model, sim.data)
        np.testing.assert_allclose(sim.data.qacc, derivative[i, 3:], rtol=1e-10, atol=1e-8)


def test_bad_shapes_are_rejected():
    airframe = AIRFRAMES["pucci"]
    with pytest.raises(ValueError, match=r"\(\.\.\., 6\)"):
        aerodynamic_wrench(airframe, np.zeros((3, 5)))
    with pytest.raises(ValueError, match=r"\(\.\.\., 2\)"):
        aerodynamic_wrench(airframe, np.zeros((3, 6)), wind=(1.0, 2.0, 3.0))
