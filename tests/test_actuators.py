"""Actuator models (envs/physics/actuators.py, native/actuators.h) against independent references.

The references share no code with the package: the lag ODE dx/dt = clip((u - x)/lag, ±rate)
integrated by scipy's ``solve_ivp`` (DOP853, rtol 1e-12), its closed forms (exponential step
response, the rate-limited ramp), and the planar equations of ``tests/reference_model.py``
driven by the actuators' ODE for whole flights.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from reference_model import reference_rhs
from scipy.integrate import solve_ivp

import tailsitter  # noqa: F401
from tailsitter.envs.physics import native_aero
from tailsitter.envs.physics.actuators import IDEAL, TYPICAL, Actuators, make_actuators, typical_actuators
from tailsitter.envs.physics.airframes import AIRFRAMES, CASAU
from tailsitter.envs.physics.sim import STATE_KEYS, Simulator
from tailsitter.envs.randomization import Randomization
from tailsitter.envs.wind import ConstantWind

HOVER = dict(zip(STATE_KEYS, (0.0, 50.0, math.pi / 2, 0.0, 0.0, 0.0)))
CRUISE = dict(zip(STATE_KEYS, (0.0, 50.0, 0.35, 9.0, 0.5, 0.0)))


def _sim(actuators: Actuators, physics_dt=0.005, control_dt=0.02, airframe=CASAU, state=HOVER) -> Simulator:
    sim = Simulator(airframe.with_changes(actuators=actuators), ConstantWind(0.0, 0.0), physics_dt, control_dt)
    sim.reset(state, np.random.default_rng(0))
    return sim


def _lag_rhs(u, lag, rate):
    """The independent actuator ODE of one channel."""

    def f(x):
        d = (u - x) / lag if lag > 0 else math.copysign(rate, u - x) if u != x else 0.0
        return max(-rate, min(rate, d))

    return f


def _commands(steps, seed=3):
    rng = np.random.default_rng(seed)
    return [(float(rng.uniform(8.0, 30.0)), float(rng.uniform(-3.0, 3.0))) for _ in range(steps)]


def test_lag_step_response_is_the_exponential_at_every_physics_step():
    lag = 0.05
    sim = _sim(Actuators(thrust_lag=lag, pitch_lag=0.02), physics_dt=0.001, control_dt=0.001)
    assert sim.step(10.0, 0.0)  # held before: starts at rest at its command
    assert sim.actuator_outputs() == (10.0, 0.0)
    for k in range(1, 200):
        assert sim.step(20.0, 2.0)
        thrust, torque = sim.actuator_outputs()
        t = k * 0.001
        assert thrust == pytest.approx(20.0 - 10.0 * math.exp(-t / lag), abs=1e-12)
        assert torque == pytest.approx(2.0 - 2.0 * math.exp(-t / 0.02), abs=1e-12)


def test_rate_limit_ramp_then_lag_is_the_closed_form():
    """A slew-rate limit alone is a ramp at the rate; with a lag, the ramp until the lag's own rate
    falls below the limit (a = rate lag), then the exponential."""
    sim = _sim(Actuators(thrust_rate=100.0, pitch_lag=0.04, pitch_rate=20.0), physics_dt=0.001, control_dt=0.001)
    assert sim.step(5.0, 0.0)
    t1 = (4.0 - 20.0 * 0.04) / 20.0  # pitch: |u - x| = 4 reaches rate lag = 0.8 at t1 = 0.16 s
    for k in range(1, 400):
        assert sim.step(30.0, 4.0)
        thrust, torque = sim.actuator_outputs()
        t = k * 0.001
        assert thrust == pytest.approx(min(30.0, 5.0 + 100.0 * t), abs=1e-11)
        expected = 20.0 * t if t <= t1 else 4.0 - 0.8 * math.exp(-(t - t1) / 0.04)
        assert torque == pytest.approx(expected, abs=1e-11)


def test_actuator_outputs_match_solve_ivp_of_the_lag_ode_under_a_command_sequence():
    act = Actuators(thrust_lag=0.03, thrust_rate=200.0, pitch_lag=0.02, pitch_rate=60.0)
    sim = _sim(act)
    commands = _commands(60)
    x = list(commands[0])
    worst = 0.0
    for u in commands:
        assert sim.step(*u)
        for c, (lag, rate) in enumerate(((act.thrust_lag, act.thrust_rate), (act.pitch_lag, act.pitch_rate))):
            f = _lag_rhs(u[c], lag, rate)
            x[c] = solve_ivp(lambda t, y: [f(y[0])], (0.0, 0.02), [x[c]], method="DOP853", rtol=1e-12,
                             atol=1e-12, max_step=1e-3).y[0, -1]
        worst = max(worst, *(abs(a - b) for a, b in zip(sim.actuator_outputs(), x)))
    # measured 4.4e-10 N: solve_ivp's own error at the rate limit's kinks (1e-14 for a lag alone);
    # RK4 of the same ODE at the 5 ms step (an integrated actuator state) errs by 3.5e-3 N
    assert worst < 1e-8, worst


def _reference_flight(airframe, act, state0, commands, control_dt):
    """The planar reference (tests/reference_model.py) with the actuators' ODE as two more states."""
    y = np.array(list(state0) + list(commands[0]), dtype=float)
    for u in commands:
        ft = _lag_rhs(u[0], act.thrust_lag, act.thrust_rate)
        fm = _lag_rhs(u[1], act.pitch_lag, act.pitch_rate)

        def rhs(t, s):
            return reference_rhs(airframe, s[6], s[7])(t, s[:6]) + [ft(s[6]), fm(s[7])]

        y = solve_ivp(rhs, (0.0, control_dt), y, method="DOP853", rtol=1e-12, atol=1e-12, max_step=2e-3).y[:, -1]
    return y


@pytest.mark.parametrize("state", [HOVER, CRUISE], ids=["hover", "cruise"])
def test_a_flight_with_actuators_matches_the_reference_ode(state):
    """The whole flight: MuJoCo's RK4 with the actuators' exact outputs at each stage, against the
    reference ODE of the body and the actuators together."""
    act = Actuators(thrust_lag=0.05, thrust_rate=150.0, pitch_lag=0.02, pitch_rate=40.0)
    commands = [(CASAU.weight * (1.0 + 0.3 * math.sin(0.7 * k)), 0.4 * math.sin(0.3 * k)) for k in range(100)]
    sim = _sim(act, state=state)
    for u in commands:
        assert sim.step(*u)
    ours = np.concatenate([sim.data.qpos, sim.data.qvel])
    ref = _reference_flight(CASAU, act, [state[k] for k in STATE_KEYS], commands, 0.02)
    # measured 1.8e-7 (hover), 1.3e-7 (cruise): RK4's own error (ideal actuators: 3.8e-7, 1.6e-7)
    assert np.abs(ours[:3] - ref[:3]).max() < 1e-6, (ours, ref[:6])
    assert np.abs(ours[3:] - ref[3:6]).max() < 1e-6
    assert np.allclose(sim.actuator_outputs(), ref[6:], rtol=0, atol=1e-9)  # measured 3.6e-15


def test_rk4_stays_fourth_order_with_a_lag():
    act = Actuators(thrust_lag=0.04, pitch_lag=0.03)
    commands = [(CASAU.weight * (1.0 + 0.3 * math.sin(0.7 * k)), 0.4 * math.sin(0.3 * k)) for k in range(50)]
    ref = _reference_flight(CASAU, act, [CRUISE[k] for k in STATE_KEYS], commands, 0.02)

    def error(dt):
        sim = _sim(act, physics_dt=dt, state=CRUISE)
        for u in commands:
            sim.step(*u)
        return float(np.linalg.norm(np.concatenate([sim.data.qpos, sim.data.qvel]) - ref[:6]))

    ratio = error(0.01) / error(0.005)
    assert 12.0 < ratio < 20.0, ratio  # 2^4 = 16


def test_a_delay_of_a_control_period_flies_the_commands_one_step_late_bit_for_bit():
    commands = _commands(40)
    delayed = _sim(Actuators(delay=4))  # 4 physics steps of 5 ms = one 20 ms control step
    late = _sim(IDEAL)
    for k, u in enumerate(commands):
        delayed.step(*u)
        late.step(*commands[max(k - 1, 0)])
        np.testing.assert_array_equal(delayed.data.qpos, late.data.qpos)
        np.testing.assert_array_equal(delayed.data.qvel, late.data.qvel)
    assert delayed.actuator_outputs() == commands[-1]  # the next step's, applied from now on


def test_a_delay_shorter_than_the_control_period_shifts_within_it():
    sim = _sim(Actuators(delay=3), physics_dt=0.001, control_dt=0.005)
    sim.step(1.0, 0.0)
    sim.step(2.0, 0.0)  # physics steps 5..9: commands 1, 1, 1, 2, 2 -> after it, the next applies 2
    sim.step(3.0, 0.0)  # 10..14: 2, 2, 2, 3, 3
    assert sim.actuator_outputs()[0] == 3.0
    ideal = _sim(IDEAL, physics_dt=0.001, control_dt=0.001)
    for u in [1.0] * 5 + [1.0, 1.0, 1.0, 2.0, 2.0] + [2.0, 2.0, 2.0, 3.0, 3.0]:
        ideal.step(u, 0.0)
    np.testing.assert_array_equal(sim.data.qpos, ideal.data.qpos)


def test_the_ideal_actuator_is_the_default_and_explicit_choices_are_bit_identical():
    assert all(a.actuators is IDEAL and a.actuators.ideal for a in AIRFRAMES.values())
    assert Actuators(thrust_lag=0.0, thrust_rate=math.inf, delay=0).ideal
    runs = []
    for kwargs in ({}, {"actuators": "ideal"}, {"actuators": IDEAL}, {"actuators": {"thrust_lag": 0.0}}):
        env = gym.make("TailSitter/Transition-v0", **kwargs)
        env.reset(seed=2)
        trace = []
        for u in _commands(50):
            obs, _, _, _, info = env.step(np.array(u))
            trace.append(obs)
            assert (info["thrust_actuator"], info["torque_actuator"]) == (info["thrust"], info["torque"])
        runs.append(np.array(trace))
    for other in runs[1:]:
        np.testing.assert_array_equal(runs[0], other)


def test_info_reports_command_and_actuator_output_in_both_envs():
    env = gym.make("TailSitter/Hover-v0", actuators="typical")
    _, info = env.reset(seed=0)
    assert info["thrust_actuator"] == info["torque_actuator"] == 0.0
    hover = CASAU.weight
    env.step(np.array([hover, 0.0]))
    _, _, _, _, info = env.step(np.array([hover + 6.0, 1.0]))
    lag = TYPICAL["casau"][0]
    assert info["thrust"] == hover + 6.0 and info["torque"] == 1.0
    assert info["thrust_actuator"] == pytest.approx(hover + 6.0 * (1 - math.exp(-0.02 / lag.thrust_lag)), abs=1e-9)
    assert 0.0 < info["torque_actuator"] < 1.0


def test_randomised_actuators_are_drawn_reported_and_flown():
    spec = {"mass": (0.9, 1.1), "thrust_lag": (0.02, 0.1), "pitch_lag": (0.0, 0.05), "delay": (0, 3)}
    env = gym.make("TailSitter/Hover-v0", randomization=spec)
    _, info = env.reset(seed=4)
    drawn = info["randomization"]
    assert 0.02 <= drawn["thrust_lag"] <= 0.1 and 0.0 <= drawn["pitch_lag"] <= 0.05
    assert drawn["delay"] in (0.0, 1.0, 2.0, 3.0)
    sim = env.unwrapped.sim
    assert sim.actuators == Actuators(thrust_lag=drawn["thrust_lag"], pitch_lag=drawn["pitch_lag"],
                                      delay=int(drawn["delay"]))
    # the other draws are those of a randomisation without actuators
    plain = gym.make("TailSitter/Hover-v0", randomization={"mass": (0.9, 1.1)})
    _, other = plain.reset(seed=4)
    assert {k: drawn[k] for k in other["randomization"]} == other["randomization"]


@pytest.mark.parametrize("bad, message", [
    ({"thrust_lag": -0.1}, "time constant"), ({"pitch_lag": math.nan}, "time constant"),
    ({"thrust_rate": 0.0}, "positive rate"), ({"pitch_rate": -5.0}, "positive rate"),
    ({"delay": 1.5}, "whole number"), ({"delay": native_aero.MAX_DELAY + 1}, "whole number"),
    ({"delay": True}, "whole number"),
])
def test_bad_actuators_are_refused(bad, message):
    with pytest.raises(ValueError, match=message):
        Actuators(**bad)


def test_bad_actuator_specs_are_refused():
    with pytest.raises(ValueError, match="unknown actuator keys"):
        make_actuators({"lag": 0.1})
    with pytest.raises(ValueError, match="no typical actuators"):
        typical_actuators("mine")
    with pytest.raises(ValueError, match="actuators must be"):
        gym.make("TailSitter/Hover-v0", actuators=3)
    with pytest.raises(ValueError, match="Randomization.delay"):
        Randomization(delay=(0.5, 2))
    with pytest.raises(ValueError, match="Randomization.thrust_lag"):
        Randomization(thrust_lag=(0.1, 0.05))


def test_every_preset_has_documented_typical_actuators():
    for name in AIRFRAMES:
        act, source = TYPICAL[name]
        assert not act.ideal and len(source) > 40
        assert typical_actuators(name) is act


def test_benchmark_sweeps_of_actuator_lag_and_elevator_are_env_arguments():
    from tailsitter.scripts.benchmarking.conditions import SWEEP_VALUES, condition_env_kwargs, sweep_conditions

    lags = sweep_conditions("actuator_lag")
    assert [c.value for c in lags] == list(SWEEP_VALUES["actuator_lag"]) == [0.0, 0.02, 0.05, 0.1]
    kwargs = condition_env_kwargs("hover", lags[2], {"airframe": "casau"})
    assert kwargs == {"airframe": "casau", "actuators": {"thrust_lag": 0.05, "pitch_lag": 0.05}}
    env = gym.make("TailSitter/Hover-v0", **kwargs)
    assert env.unwrapped.airframe.actuators == Actuators(thrust_lag=0.05, pitch_lag=0.05)
    torque, surface = sweep_conditions("elevator")
    assert condition_env_kwargs("recovery", torque)["elevator"] == "torque"
    env = gym.make("TailSitter/Recovery-v0", **condition_env_kwargs("recovery", surface))
    assert env.unwrapped.airframe.elevator is not None
