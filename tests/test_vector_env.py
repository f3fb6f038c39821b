"""The native vector env: the same flights as the single env, and Gymnasium 1.x vector semantics."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tailsitter  # noqa: F401
from tailsitter.envs import ENV_IDS
from tailsitter.envs.vector_env import TailSitterVectorEnv


def make_vec(env_id, n, **kwargs) -> TailSitterVectorEnv:
    return gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)


def _actions(airframe, n, steps, seed=1):
    rng = np.random.default_rng(seed)
    hover = min(airframe.weight, airframe.thrust_max)
    return [np.column_stack([rng.uniform(0.7, 1.3, n) * hover, rng.uniform(-0.1, 0.1, n) * airframe.torque_max])
            .astype(np.float32) for _ in range(steps)]


CASES = [(env_id, {}) for env_id in ENV_IDS] + [("TailSitter/Hover-v0", {"sensor_noise": "casau"}),
                                                ("TailSitter/Transition-v0", {"wind": "casau_gust"}),
                                                ("TailSitter/Landing-v0", {"sensor_noise": "casau", "wind": "casau_gust"}),
                                                ("TailSitter/PathFollowing-v0", {"sensor_noise": {"position": 0.01}}),
                                                ("TailSitter/Recovery-v0", {"action_space": "normalized"})]
RANDOMIZED = {"mass": (0.8, 1.2), "inertia": (0.9, 1.1), "aero_scale": (0.7, 1.3), "wind_x": (-3, 3),
              "wind_z": (-1, 1), "start": {"vx": 0.5, "z": 0.5}}
CASES += [("TailSitter/Hover-v0", {"randomization": RANDOMIZED, "sensor_noise": "casau"}),
          ("TailSitter/Landing-v0", {"randomization": RANDOMIZED}),
          ("TailSitter/Transition-v0", {"randomization": RANDOMIZED, "wind": "casau_gust"})]
ACTUATED = {**RANDOMIZED, "thrust_lag": (0.02, 0.1), "pitch_lag": (0.0, 0.04), "delay": (0, 4)}
CASES += [("TailSitter/Hover-v0", {"actuators": "typical", "sensor_noise": "casau"}),
          ("TailSitter/Transition-v0", {"actuators": {"thrust_lag": 0.05, "thrust_rate": 100.0, "delay": 2},
                                        "wind": "casau_gust"}),
          ("TailSitter/Landing-v0", {"actuators": "typical", "randomization": ACTUATED}),
          ("TailSitter/Recovery-v0", {"elevator": "surface", "actuators": "typical"})]


@pytest.mark.parametrize("env_id, kwargs", CASES, ids=[f"{e.split('/')[1]}{'+' if k else ''}{'-'.join(k)}" for e, k in CASES])
def test_sub_env_i_flies_as_the_single_env_seeded_s_plus_i(env_id, kwargs):
    """Sub-env i seeded s + i against gymnasium.make(id) seeded s + i, the same actions, with the
    vector env's next-step autoreset mirrored by a reset of the single env; over several episodes."""
    n, steps = 6, 300
    venv = make_vec(env_id, n, **kwargs)
    singles = [gym.make(env_id, **kwargs) for _ in range(n)]
    obs, reset_info = venv.reset(seed=7)
    for i, env in enumerate(singles):
        o, single_info = env.reset(seed=7 + i)
        np.testing.assert_array_equal(obs[i], o)
        if "randomization" in kwargs:  # the same aircraft drawn
            assert {k: v[i] for k, v in reset_info["randomization"].items() if not k.startswith("_")} == \
                single_info["randomization"]
    airframe = singles[0].unwrapped.airframe
    done = [False] * n
    ended = exact = 0
    for action in _actions(airframe, n, steps):
        obs, rewards, terminated, truncated, info = venv.step(action)
        states = venv.unwrapped.fleet.states()
        for i, env in enumerate(singles):
            if done[i]:
                o, single_info = env.reset()
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, single_info = env.step(action[i])
            done[i] = te or tr
            ended += done[i]
            np.testing.assert_allclose(obs[i], o, rtol=0, atol=1e-12)
            assert rewards[i] == pytest.approx(r, abs=1e-12)
            assert (terminated[i], truncated[i]) == (te, tr)
            for key in ("crashed", "out_of_envelope", "diverged", "is_success", "action_clipped"):
                assert info[key][i] == single_info[key], key
            np.testing.assert_allclose(info["alpha"][i], single_info["alpha"], atol=1e-12)
            np.testing.assert_allclose(info["wind"][i], single_info["wind"], atol=1e-12)
            for key in ("thrust_actuator", "torque_actuator"):
                np.testing.assert_allclose(info[key][i], single_info[key], rtol=0, atol=1e-12, err_msg=key)
            data = env.unwrapped.sim.data
            exact += np.array_equal(states[i], np.concatenate([data.qpos, data.qvel]))
    assert ended > 0 or "Transition" in env_id  # the premise: episodes ended and restarted (Transition is 20 s)
    # the dynamics are bit for bit in the air; a crash step (ground contact) agrees to ~1e-15; a
    # randomised mass or inertia is one MuJoCo constant recomputed per model, to ~1e-14
    assert exact >= (0.0 if "randomization" in kwargs else 0.95) * n * steps


def test_spaces_seeding_and_masks():
    venv = make_vec("TailSitter/Hover-v0", 4)
    single = gym.make("TailSitter/Hover-v0")
    assert venv.num_envs == 4
    assert venv.observation_space.shape == (4,) + single.observation_space.shape
    assert venv.action_space.shape == (4, 2) and venv.single_action_space == single.action_space
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    obs1, info = venv.reset(seed=3)
    assert obs1.shape == (4, single.observation_space.shape[0]) and obs1.dtype == np.float64
    assert info["_time"].all() and set(info) >= {"alpha", "_alpha", "wind", "_wind", "reward_terms"}
    action = np.tile([single.unwrapped.airframe.weight, 0.0], (4, 1))
    first = [venv.step(action) for _ in range(20)]
    again = make_vec("TailSitter/Hover-v0", 4)
    obs2, _ = again.reset(seed=3)
    second = [again.step(action) for _ in range(20)]
    np.testing.assert_array_equal(obs1, obs2)
    for a, b in zip(first, second):
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_array_equal(a[1], b[1])
    _, _, _, _, info = first[-1]
    terms = info["reward_terms"]
    assert terms["_alive"].all() and np.array_equal(sum(v for k, v in terms.items() if not k.startswith("_")),
                                                   first[-1][1])
    other = make_vec("TailSitter/Hover-v0", 4)
    assert not np.array_equal(other.reset(seed=4)[0], obs1)


def _crash_all(venv):
    """Reset every sub-env falling fast just above the ground: the next step crashes them."""
    return venv.reset(seed=0, options={"state": {"z": 0.75, "vz": -8.0}})


def test_next_step_autoreset():
    venv = make_vec("TailSitter/Hover-v0", 3, wind="calm")
    _crash_all(venv)
    zero = np.zeros((3, 2), dtype=np.float32)
    obs, rewards, terminated, _, info = venv.step(zero)
    assert terminated.all() and info["crashed"].all() and (rewards < -50).all()
    obs, rewards, terminated, truncated, info = venv.step(zero)  # the reset step
    assert not terminated.any() and not truncated.any() and (rewards == 0).all()
    assert (info["time"] == 0).all() and not info["reward_terms"]["_alive"].any()
    np.testing.assert_allclose(obs[:, 1], 20.0, atol=1.5)  # back at the hover point (reset noise ±1 m)


def test_same_step_autoreset_gives_the_final_observation():
    venv = make_vec("TailSitter/Hover-v0", 3, wind="calm", autoreset_mode="SameStep")
    _crash_all(venv)
    obs, _rewards, terminated, _, info = venv.step(np.zeros((3, 2), dtype=np.float32))
    assert terminated.all() and info["_final_obs"].all()
    assert all(final[1] < 1.0 for final in info["final_obs"])  # on the ground
    np.testing.assert_allclose(obs[:, 1], 20.0, atol=1.5)  # already reset
    assert info["final_info"]["crashed"].all()


def test_same_step_final_info_masks_only_the_ended_envs():
    venv = make_vec("TailSitter/Hover-v0", 3, wind="calm", autoreset_mode="SameStep")
    venv.reset(seed=0)
    venv.reset(options={"reset_mask": np.array([False, True, False]), "state": {"z": 0.75, "vz": -8.0}})
    _, _, terminated, _, info = venv.step(np.zeros((3, 2), dtype=np.float32))
    ended = np.array([False, True, False])
    np.testing.assert_array_equal(terminated, ended)
    np.testing.assert_array_equal(info["_final_obs"], ended)
    np.testing.assert_array_equal(info["_final_info"], ended)
    final = info["final_info"]
    for key in ("crashed", "time", "airspeed"):
        np.testing.assert_array_equal(final["_" + key], ended)
    np.testing.assert_array_equal(final["reward_terms"]["_crash"], ended)
    assert final["crashed"][1] and info["_time"].all()  # the step's own info keeps every row


def test_disabled_autoreset_needs_a_masked_reset():
    venv = make_vec("TailSitter/Hover-v0", 3, wind="calm", autoreset_mode="Disabled")
    _crash_all(venv)
    venv.step(np.zeros((3, 2), dtype=np.float32))
    with pytest.raises(RuntimeError, match="reset_mask"):
        venv.step(np.zeros((3, 2), dtype=np.float32))
    _obs, info = venv.reset(options={"reset_mask": np.array([True, True, True])})
    assert info["_time"].all()
    venv.step(np.zeros((3, 2), dtype=np.float32))


def test_bad_actions_name_the_rows():
    venv = make_vec("TailSitter/Hover-v0", 4)
    venv.reset(seed=0)
    bad = np.ones((4, 2))
    bad[2, 1] = np.nan
    with pytest.raises(ValueError, match=r"rows \[2\]"):
        venv.step(bad)
    for shape in ((4, 3), (3, 2), (8,)):
        with pytest.raises(ValueError, match=r"shape \(num_envs=4, 2\)"):
            venv.step(np.ones(shape))
    with pytest.raises(TypeError, match="real numbers"):
        venv.step(np.full((4, 2), "1.0"))
    with pytest.raises(ValueError, match="num_envs"):
        make_vec("TailSitter/Hover-v0", 0)
    with pytest.raises(ValueError, match="render_env"):
        make_vec("TailSitter/Hover-v0", 2, render_env=5)


def test_randomization_is_drawn_per_aircraft_reported_and_seeded():
    spec = {"mass": (0.8, 1.2), "aero_scale": (0.8, 1.2), "wind_x": (-2.0, 2.0), "start": {"vx": 0.5}}
    venv = make_vec("TailSitter/Transition-v0", 5, randomization=spec)
    plain = make_vec("TailSitter/Transition-v0", 5)
    obs, info = venv.reset(seed=11)
    plain_obs, _ = plain.reset(seed=11)
    drawn = info["randomization"]
    assert info["_randomization"].all() and drawn["_mass"].all()
    assert np.all((0.8 <= drawn["mass"]) & (drawn["mass"] <= 1.2)) and len(set(drawn["mass"])) == 5
    assert np.all(np.abs(drawn["start_vx"]) <= 0.5)
    # everything else is the un-randomised episode's: the start differs exactly by the drawn offsets
    np.testing.assert_allclose(obs[:, 4] - plain_obs[:, 4], drawn["start_vx"], atol=1e-12)
    np.testing.assert_array_equal(obs[:, 1], plain_obs[:, 1])
    body = venv.unwrapped.fleet
    masses = np.concatenate([body.batch.expanded("body_mass")[s][body._bodies] for s in range(body.nsim)])
    np.testing.assert_allclose(masses, 10.0 * drawn["mass"], rtol=1e-12)
    again = make_vec("TailSitter/Transition-v0", 5, randomization=spec)
    np.testing.assert_array_equal(again.reset(seed=11)[1]["randomization"]["mass"], drawn["mass"])
    with pytest.raises(ValueError, match="Randomization.mass"):
        make_vec("TailSitter/Hover-v0", 2, randomization={"mass": (1.2, 0.8)})


def test_render_draws_the_chosen_sub_env():
    venv = make_vec("TailSitter/Hover-v0", 2, render_mode="rgb_array", width=96, height=64, render_env=1)
    venv.reset(seed=0)
    frame = venv.render()
    assert frame.shape == (64, 96, 3) and frame.dtype == np.uint8 and frame.std() > 0
    sim = venv.unwrapped._render_sim
    np.testing.assert_array_equal(np.concatenate([sim.data.qpos, sim.data.qvel]), venv.unwrapped.fleet.states()[1])
    venv.close()


def test_a_randomised_aircraft_flies_as_a_single_env_of_that_airframe():
    """Mass and inertia factors fixed at 1.2 and 0.9: the same flight and rewards (the effort term's
    hover thrust included) as a single env whose airframe has that mass and inertia."""
    from tailsitter.envs.physics.airframes import PUCCI

    venv = make_vec("TailSitter/Transition-v0", 2, randomization={"mass": (1.2, 1.2), "inertia": (0.9, 0.9)})
    single = gym.make("TailSitter/Transition-v0", airframe=PUCCI.with_changes(mass=12.0, inertia_yy=0.9))
    obs, _ = venv.reset(seed=2)
    o, _ = single.reset(seed=2)
    np.testing.assert_array_equal(obs[0], o)
    for action in _actions(PUCCI, 2, 100):
        obs, rewards, terminated, truncated, _ = venv.step(action)
        o, r, te, tr, _ = single.step(action[0])
        np.testing.assert_allclose(obs[0], o, atol=1e-9)
        assert rewards[0] == pytest.approx(r, abs=1e-9) and (terminated[0], truncated[0]) == (te, tr)


@pytest.mark.parametrize("n, nthread, layout", [
    (1, 2, (1, 1)), (2, 2, (1, 2)), (12, 2, (1, 12)), (16, 2, (2, 8)), (64, 2, (2, 32)), (64, 4, (4, 16)),
    (9, 3, (1, 9)), (27, 3, (3, 9)), (1024, 1, (1, 1024)),
])
def test_fleet_layout_keeps_at_least_8_aircraft_per_simulation(n, nthread, layout):
    from tailsitter.envs.physics.fleet import fleet_layout

    assert fleet_layout(n, nthread) == layout


@pytest.mark.parametrize("kwargs", [{}, {"randomization": {"mass": (0.8, 1.2)}, "sensor_noise": "casau"}])
def test_a_copied_or_pickled_vector_env_flies_on_bit_for_bit(kwargs):
    import copy
    import pickle

    venv = make_vec("TailSitter/Hover-v0", 4, **kwargs)
    venv.reset(seed=1)
    action = np.tile([16.0, 0.04], (4, 1))
    for _ in range(30):
        venv.step(action)
    copies = [copy.deepcopy(venv), pickle.loads(pickle.dumps(venv))]
    ended = 0
    for _ in range(600):  # 12 s: every sub-env ends its 10 s episode and restarts
        obs, rewards, terminated, truncated, _ = venv.step(action)
        ended += int((terminated | truncated).sum())
        for other in copies:
            o, r, *_ = other.step(action)
            np.testing.assert_array_equal(o, obs)
            np.testing.assert_array_equal(r, rewards)
    assert ended >= 4  # the premise: the copies' resets (wind, noise, randomisation) were compared too


def test_a_divergence_in_the_vector_env_warns_through_python_and_writes_no_log(tmp_path, monkeypatch, capfd):
    import ctypes

    import mujoco

    monkeypatch.chdir(tmp_path)
    venv = make_vec("TailSitter/Hover-v0", 2, wind="calm")
    venv.reset(seed=0)
    handler = ctypes.c_void_p.in_dll(ctypes.CDLL(mujoco.__file__.replace("__init__.py", "") +
                                                 f"libmujoco.so.{mujoco.__version__}"), "mju_user_warning")
    before = handler.value
    venv.unwrapped.fleet._qvel[0, 0, 2] = 1e12  # aircraft 0 spins at 1e12 rad/s
    with pytest.warns(RuntimeWarning, match=r"sub-envs \[0\] diverged .*MuJoCo: Nan, Inf or huge value"):
        obs, _, terminated, _, info = venv.step(np.tile([16.0, 0.0], (2, 1)))
    assert terminated.tolist() == [True, False] and info["diverged"].tolist() == [True, False]
    assert np.all(np.isfinite(obs))
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    assert "WARNING" not in capfd.readouterr().out
    assert handler.value == before  # MuJoCo's warning handler is the one it was
