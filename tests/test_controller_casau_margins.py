"""Casau et al. beyond the paper's runs: our altitude loop on the Transition task, run 2's margins (gust against ε, elevator bound)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tailsitter  # noqa: F401  (registers the env ids)
from tailsitter.controllers.casau import CasauConfig, CasauController, GuardConfig
from tailsitter.envs.physics.airframes import CASAU
from tailsitter.scripts import reproduce_casau as rc

# --- the Transition task's altitude (our level-flight altitude loop) -------------------------------


def _fly_transition(duration: float, seed: int = 0, **overrides):
    """Casau on TailSitter/Transition-v0 (casau preset, 13.2 m/s); returns the policy, the altitude
    change [m] over time, the speed error [m/s] and success of every step, and the final info.
    The papers' start (hover at rest, calm air) and success at the instant (``success_hold=0``): the
    numbers below were measured so, and what they check is the altitude loop."""
    env = gym.make("TailSitter/Transition-v0", airframe="casau", duration=duration, start="paper",
                   success_hold=0.0)
    policy = CasauController.from_env(env, **overrides)
    obs, info = env.reset(seed=seed)
    z0 = env.unwrapped.episode["z_ref"]
    rows, done = [], False
    while not done:
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        rows.append((info["time"], env.unwrapped.state["z"] - z0, info["tracking_error"], info["is_success"]))
    env.close()
    return policy, np.array(rows), info, terminated


def test_level_altitude_loop_brings_the_transition_back_to_the_task_altitude():
    """Fig. 7's maneuver climbs 26 m; our loop (level regulator tracking the task's altitude, the error
    limited to 1 m) glides back at about 1 m/s with zero thrust: success from t = 31.1 s (measured on
    20 seeds: 20/20 at 45 s, 0/20 at the task's 15 s, where it is still 19 m high)."""
    policy, rows, info, terminated = _fly_transition(45.0)
    t, dz, speed_error, success = rows.T
    assert not terminated and rc.mode_sequence(policy.mode_history) == ["hover", "transition", "level"]
    assert np.max(dz) == pytest.approx(26.2, abs=1.0)  # measured 26.22 m
    at_15 = np.searchsorted(t, 15.0)
    assert dz[at_15] == pytest.approx(19.0, abs=1.0) and not success[at_15]  # measured 18.97 m
    assert info["is_success"] and abs(dz[-1]) < 0.5 and speed_error[-1] < 0.3  # measured 0.10 m, 0.148 m/s
    first = t[np.argmax(success.astype(bool) & (np.cumsum(~success.astype(bool)[::-1])[::-1] == 0))]
    assert first == pytest.approx(31.1, abs=1.5)  # successful from here to the end


def test_without_the_altitude_loop_level_flight_holds_the_climb():
    """The paper's reading (hold the altitude where level flight began): 25.6 m above the task's."""
    _, rows, info, _ = _fly_transition(20.0, altitude_error_limit=None)
    assert rows[-1, 1] == pytest.approx(25.6, abs=0.5)  # measured 25.59 m
    assert not info["is_success"] and rows[-1, 2] < 0.1  # at the target speed (0.02 m/s), too high


# --- run 2's margins: the gust against ε, the elevator bound against the stabiliser ---------------------


@pytest.mark.parametrize(("amplitude", "peak"), [(8.0, 1.70), (10.0, 2.35)])
def test_run2_gust_against_the_transition_guard(amplitude, peak):
    """With the X -> R guard off, ‖ξ - ξ*‖ peaks 1.8 s into the transition at 1.70 (8 m/s gust) and
    2.35 (the paper's 10 m/s) against ε = 2: the guard trips from about 9 m/s."""
    spec = rc.run_specs(duration=12.0, gust_amplitude=amplitude)[2]
    result = rc.run(spec, seed=0, guards=GuardConfig(epsilon=1000.0))
    assert np.nanmax(result["tracking_error"]) == pytest.approx(peak, abs=0.05)
    assert rc.mode_sequence(result["mode_history"]) == ["hover", "transition", "level"]


@pytest.mark.parametrize(("torque_max", "recovers"), [(4.0, False), (5.0, True)])
def test_run2_gust_3_s_into_the_transition_needs_more_elevator(torque_max, recovers):
    """A gust 3 s in trips the guard when the aircraft flies at 11 m/s: the recovery with the preset's
    4 N·m cannot hold the stabiliser's 6 N·m and leaves the envelope; 5 N·m recovers (4.5 N·m is
    the measured least) and goes on to level flight at 31.8 s."""
    spec = rc.run_specs(duration=34.0, gust_delay=3.0)[2]
    result = rc.run(spec, seed=0, torque_max=torque_max)
    seq = rc.mode_sequence(result["mode_history"])
    assert seq[:3] == ["hover", "transition", "recovery"]
    assert np.max(np.abs(result["torque"])) == pytest.approx(torque_max, abs=1e-6)  # saturated
    if recovers:
        assert seq == ["hover", "transition", "recovery", "hover", "transition", "level"]
        assert not result["terminated"] and rc.time_to_level(result["mode_history"]) == pytest.approx(31.8, abs=0.5)
        assert np.max(np.hypot(result["u"], result["w"])) == pytest.approx(37.8, abs=1.0)  # of the 40 m/s envelope
    else:
        assert result["terminated"] and result["out_of_envelope"] and not result["crashed"]


def test_torque_bound_is_the_airframes():
    """The elevator bound is the plant's (``Airframe.torque_max``), passed with the env's airframe."""
    env = gym.make("TailSitter/Hover-v0", airframe=CASAU.with_changes(torque_max=8.0))
    assert CasauController.from_env(env).torque_bound == 8.0
    assert CasauController.from_env(gym.make("TailSitter/Hover-v0")).torque_bound == CASAU.torque_max == 4.0
    assert rc.casau_airframe(2.0).torque_max == 2.0 and rc.casau_airframe() is CASAU
    with pytest.raises(ValueError, match="torque_max"):
        rc.casau_airframe(0.0)
    with pytest.raises(ValueError, match="altitude_error_limit"):
        CasauConfig(airframe=CASAU, altitude_error_limit=0.0)
