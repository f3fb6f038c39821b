"""The surface elevator (``elevator="surface"``) against Casau (4)-(5), re-typed independently.

Casau (4): M_a = x_ac,hs ½ρ (|v|² A_hs (C_L(α') cos α + C_D(α') sin α) + u_p² A_p,hs C_L(δ')),
u_p² = T / (ρ A_p), with α' = α - τ_e δ; we read the slipstream's angle as the same deflected
section's, δ' = -τ_e δ (positive δ nose-up). The elevator's moment is that minus the same at
δ = 0 (what the undeflected stabiliser gives is part of the airframe's passive moment).
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from reference_model import ref_coefficients, ref_wrap

import tailsitter  # noqa: F401
from tailsitter.controllers.casau_elevator import deflection_for_moment
from tailsitter.envs.physics.airframes import CASAU, PUCCI, ElevatorSurface
from tailsitter.envs.physics.wrench import aerodynamic_wrench, elevator_moment

SURFACE = CASAU.with_surface_elevator()


def casau_4(theta, speed, gamma, thrust, delta):
    """Casau (4) for the casau stabiliser, flight-path angle gamma, no pitch rate, calm air."""
    tail = SURFACE.surfaces[1]
    tau = SURFACE.elevator.effectiveness
    rho = SURFACE.air_density
    alpha = ref_wrap(theta - gamma)

    def moment(d):
        a2 = ref_wrap(alpha - tau * d)
        cl, cd = ref_coefficients(tail.coefficients, a2)
        free = speed**2 * tail.area * (cl * math.cos(alpha) + cd * math.sin(alpha))
        up2 = thrust / (rho * SURFACE.propeller_disk_area)
        slip = up2 * tail.slipstream_area * ref_coefficients(tail.coefficients, -tau * d)[0]
        return tail.x_ac * 0.5 * rho * (free + slip)

    return moment(delta) - moment(0.0)


@pytest.mark.parametrize("thrust", [0.0, 5.0, CASAU.weight, 35.0])
@pytest.mark.parametrize("speed", [0.0, 3.0, 8.0, 15.0, 22.0])
def test_elevator_moment_is_casau_4_at_several_thrusts_and_airspeeds(thrust, speed):
    rng = np.random.default_rng(int(thrust * 10 + speed))
    for _ in range(20):
        theta, gamma = rng.uniform(-math.pi, math.pi), rng.uniform(-0.4, 0.4)
        delta = rng.uniform(-1.0, 1.0) * SURFACE.elevator.max_deflection
        state = (0.0, 0.0, theta, speed * math.cos(gamma), speed * math.sin(gamma), 0.0)
        ours = float(elevator_moment(SURFACE, state, delta, thrust=thrust))
        ref = casau_4(theta, speed, gamma, thrust, delta)
        assert ours == pytest.approx(ref, rel=1e-11, abs=1e-12), (theta, gamma, delta)


def test_authority_vanishes_with_the_air_and_grows_with_thrust_and_speed():
    deflection = SURFACE.elevator.max_deflection
    hover = (0.0, 0.0, math.pi / 2, 0.0, 0.0, 0.0)
    assert float(elevator_moment(SURFACE, hover, deflection, thrust=0.0)) == 0.0
    in_hover = [float(elevator_moment(SURFACE, hover, deflection, thrust=t)) for t in (4.0, 8.0, 16.0)]
    assert 0 < in_hover[0] < in_hover[1] < in_hover[2]
    assert in_hover[1] == pytest.approx(2 * in_hover[0], rel=1e-12)  # the slipstream's ½ρu_p² is T / (2 A_p)
    assert in_hover[2] < CASAU.torque_max  # 0.77 N·m at hover thrust, against the torque model's ±4
    # zero deflection: the same forces as the torque model (the slipstream drag on the thrust line)
    rng = np.random.default_rng(2)
    states = np.column_stack([np.zeros((50, 2)), rng.uniform(-3, 3, 50), rng.uniform(-15, 15, (50, 2)),
                              rng.uniform(-2, 2, 50)])
    for a, b in zip(aerodynamic_wrench(SURFACE, states, thrust=10.0), aerodynamic_wrench(CASAU, states, thrust=10.0)):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)


def test_the_plugin_flies_the_moment_of_the_deflection():
    """One physics step in hover with a deflection: the pitch acceleration is the elevator's moment
    over I_yy (plus the passive moment, zero at rest in hover)."""
    env = gym.make("TailSitter/Hover-v0", elevator="surface", physics_dt=0.0005, control_dt=0.0005, wind="calm")
    env.reset(seed=0, options={"state": {"x": 0.0, "z": 10.0, "theta": math.pi / 2, "vx": 0.0, "vz": 0.0,
                                         "q": 0.0}})
    delta = 0.2
    _, _, _, _, info = env.step(np.array([CASAU.weight, delta], dtype=np.float32))
    q = env.unwrapped.state["q"]
    expected = float(elevator_moment(SURFACE, (0, 10, math.pi / 2, 0, 0, 0), np.float32(delta),
                                     thrust=CASAU.weight)) / CASAU.inertia_yy * 0.0005
    assert q == pytest.approx(expected, rel=1e-3)
    assert env.action_space.high[1] == pytest.approx(SURFACE.elevator.max_deflection, rel=1e-6)


def test_deflection_for_moment_inverts_the_moment():
    state = (0.0, 0.0, 0.17, 13.0, 0.0, 0.0)
    for wanted in (-0.2, 0.3, 1.2):
        delta = deflection_for_moment(SURFACE, state, 3.0, wanted)
        assert float(elevator_moment(SURFACE, state, delta, thrust=3.0)) == pytest.approx(wanted, rel=2e-3)
    # at α = 10° the stabiliser is near stall: nose-down authority is only 0.32 N·m, all of it at -25°
    assert deflection_for_moment(SURFACE, state, 3.0, -1.0) == pytest.approx(-SURFACE.elevator.max_deflection)
    hover = (0.0, 0.0, math.pi / 2, 0.0, 0.0, 0.0)  # more than the air gives: full deflection
    assert deflection_for_moment(SURFACE, hover, CASAU.weight, 3.0) == pytest.approx(SURFACE.elevator.max_deflection)


def test_casau_hovers_with_the_surface_elevator():
    from tailsitter.controllers.registry import make_policy

    env = gym.make("TailSitter/Hover-v0", elevator="surface")
    policy = make_policy("casau", env)
    obs, _ = env.reset(seed=1)
    first = True
    while True:
        action, _ = policy.predict(obs, episode_start=np.array([first]))
        first = False
        assert abs(action[1]) <= SURFACE.elevator.max_deflection
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    assert info["is_success"] and not info["crashed"]


def test_bad_elevators_are_refused():
    with pytest.raises(ValueError, match="no elevator surface"):
        gym.make("TailSitter/Transition-v0", elevator="surface")  # pucci has no tail
    with pytest.raises(ValueError, match="elevator must be"):
        gym.make("TailSitter/Hover-v0", elevator="flap")
    with pytest.raises(ValueError, match="no lifting surface"):
        PUCCI.with_surface_elevator(ElevatorSurface("tail", 0.5, 0.3))
    with pytest.raises(ValueError, match="effectiveness"):
        ElevatorSurface("stabiliser", 0.0, 0.3)
    with pytest.raises(ValueError, match="max_deflection"):
        ElevatorSurface("stabiliser", 0.5, 2.0)
    with pytest.raises(ValueError, match="no surface elevator"):
        elevator_moment(CASAU, np.zeros(6), 0.1)
