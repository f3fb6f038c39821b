"""The compiled aerodynamic wrench against the papers' formulas, and inside MuJoCo's step.

One C implementation (``envs/native/aero_model.h``) serves the Python functions of
``envs/wrench.py`` and the engine plugin. Here it is checked against the plain-Python formulas of
``tests/reference_model.py`` to 1e-12 over 10⁴ random states covering all α, with wind and
thrust, for every airframe; and the plugin's generalized forces and MuJoCo's accelerations
against the same reference.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from reference_model import ref_surface_force, ref_wrench

from tailsitter.envs.physics import native_aero
from tailsitter.envs.physics.airframes import AIRFRAMES
from tailsitter.envs.physics.sim import STATE_KEYS, Simulator
from tailsitter.envs.physics.wrench import aerodynamic_wrench, aerodynamic_wrench_at, state_derivative, surface_forces
from tailsitter.envs.wind import ConstantWind


def _random_states(rng, n):
    return np.column_stack([
        rng.uniform(-5, 5, n), rng.uniform(5, 50, n), rng.uniform(-np.pi, np.pi, n),
        rng.uniform(-25, 25, n), rng.uniform(-15, 15, n), rng.uniform(-8, 8, n),
    ])


@pytest.mark.parametrize("name", sorted(AIRFRAMES))
def test_compiled_wrench_equals_the_papers_formulas_on_random_states(name):
    airframe = AIRFRAMES[name]
    rng = np.random.default_rng(11)
    n = 10_000
    states = _random_states(rng, n)
    wind = rng.normal(0.0, 4.0, size=(n, 2))
    thrust = rng.uniform(airframe.thrust_min, airframe.thrust_max, n)
    fx, fz, moment = aerodynamic_wrench(airframe, states, wind, thrust)
    alphas = []
    scale = 0.0
    for i in range(n):
        ref = ref_wrench(airframe, states[i, 2], states[i, 3], states[i, 4], states[i, 5], *wind[i], thrust[i])
        size = 1.0 + max(abs(v) for v in ref)
        scale = max(scale, size)
        assert abs(fx[i] - ref[0]) <= 1e-12 * size and abs(fz[i] - ref[1]) <= 1e-12 * size, (i, ref)
        assert abs(moment[i] - ref[2]) <= 1e-12 * size, (i, ref)
        if airframe.surfaces:
            s = airframe.surfaces[0]
            alphas.append(ref_surface_force(airframe.air_density, s.area, s.x_ac, s.coefficients, *states[i, 2:],
                                            *wind[i])[4])
    if airframe.surfaces:  # the premise: the states cover the whole range of α
        counts, _ = np.histogram(alphas, bins=12, range=(-math.pi, math.pi))
        assert counts.min() > 200, counts
        assert scale > 100.0  # and forces of a size where 1e-12 relative is a real bound


@pytest.mark.parametrize("name", sorted(AIRFRAMES))
def test_scalar_and_surface_forms_agree_with_the_array_form(name):
    airframe = AIRFRAMES[name]
    rng = np.random.default_rng(5)
    for state in _random_states(rng, 50):
        wind, thrust = (1.5, -0.5), 0.4 * airframe.thrust_max
        fx, fz, m = aerodynamic_wrench(airframe, state, wind, thrust)
        assert aerodynamic_wrench_at(airframe, *state[2:], wind, thrust) == (float(fx), float(fz), float(m))
        parts = surface_forces(airframe, state, wind, thrust)
        assert len(parts) == len(airframe.surfaces)
        for surface, part in zip(airframe.surfaces, parts):
            ref = ref_surface_force(airframe.air_density, surface.area, surface.x_ac, surface.coefficients,
                                    *state[2:], *wind)
            np.testing.assert_allclose((*part.lift, *part.drag, part.alpha, part.airspeed), ref, rtol=1e-12, atol=1e-12)
            assert part.point == pytest.approx((state[0] + surface.x_ac * math.cos(state[2]),
                                                state[1] + surface.x_ac * math.sin(state[2])), abs=1e-12)


@pytest.mark.parametrize("name", sorted(AIRFRAMES))
def test_plugin_forces_and_mujoco_accelerations_match_the_reference(name):
    """The plugin adds exactly the reference wrench, thrust and torque to qfrc_passive; with gravity,
    MuJoCo's accelerations are the reference equations of motion's."""
    airframe = AIRFRAMES[name]
    rng = np.random.default_rng(7)
    wind = (2.5, -1.0)
    thrust, torque = 0.7 * airframe.thrust_max, 0.3 * airframe.torque_max
    sim = Simulator(airframe, ConstantWind(*wind), 0.002, 0.002)
    states = _random_states(rng, 40)
    derivative = state_derivative(airframe, states, thrust, torque, wind)
    for i, state in enumerate(states):
        sim.reset(dict(zip(STATE_KEYS, state)), np.random.default_rng(0))
        sim.data.userdata[:] = (thrust, torque)
        mujoco.mj_forward(sim.model, sim.data)
        ref = ref_wrench(airframe, *state[2:], *wind, thrust)
        np.testing.assert_allclose(sim.aero_wrench(), ref, rtol=1e-12, atol=1e-9)
        # the plugin applies the whole wrench: aerodynamics, thrust along the nose n, the torque and
        # Hauser's coupling ε τ along -b, b = (-sin θ, cos θ)
        th, eps = state[2], airframe.torque_force_coupling
        total = (ref[0] + thrust * math.cos(th) + eps * torque * math.sin(th),
                 ref[1] + thrust * math.sin(th) - eps * torque * math.cos(th), ref[2] + torque)
        np.testing.assert_allclose(sim.data.qfrc_passive, total, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(sim.data.qacc, derivative[i, 3:], rtol=1e-10, atol=1e-8)


def test_bad_shapes_are_rejected():
    airframe = AIRFRAMES["pucci"]
    with pytest.raises(ValueError, match=r"\(\.\.\., 6\)"):
        aerodynamic_wrench(airframe, np.zeros((3, 5)))
    with pytest.raises(ValueError, match=r"\(\.\.\., 2\)"):
        aerodynamic_wrench(airframe, np.zeros((3, 6)), wind=(1.0, 2.0, 3.0))


def test_bad_parameter_arrays_are_refused_by_the_compiled_code():
    params = AIRFRAMES["casau"].native_params().copy()
    bad = params.copy()
    bad[0] = 99.0
    with pytest.raises(ValueError, match="version"):
        native_aero.wrench(bad, np.zeros(6))
    bad = params.copy()
    bad[native_aero.PARAMS_HEADER] = -1.0  # first surface's area
    with pytest.raises(ValueError, match="area must be a positive"):
        native_aero.wrench(bad, np.zeros(6))
    for elevator, effectiveness, message in ((2.0, 0.5, "elevator surface"), (1.5, 0.5, "elevator surface"),
                                             (1.0, 0.0, "effectiveness must be a positive"),
                                             (-1.0, 0.3, "effectiveness must be 0")):
        bad = params.copy()
        bad[5], bad[6] = elevator, effectiveness
        with pytest.raises(ValueError, match=message):
            native_aero.wrench(bad, np.zeros(6))
    with pytest.raises(ValueError, match="entries"):
        native_aero.wrench(params[:-1], np.zeros(6))
