"""SB3VecEnv: the native vector env (and any Gymnasium VectorEnv) under SB3's VecEnv contract.

The reference for the contract is SB3's own DummyVecEnv over single envs seeded ``seed + i``: the
adapter must give the same observations, rewards, dones, terminal observations, time-limit flags,
infos, episode statistics and normalisation statistics.
"""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from gymnasium.wrappers.vector import DictInfoToList
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor, VecNormalize

import tailsitter  # noqa: F401
from tailsitter.controllers.sb3_vec_env import (
    KeepObservationEntries,
    RescaleVectorAction,
    SB3VecEnv,
    info_to_list,
)
from tailsitter.scripts.rl_configs import get_config
from tailsitter.scripts.train_envs import make_native_vec_env, make_training_env

ID = "TailSitter/Hover-v0"
SHORT = {"duration": 1.0, "altitude": 2.0}  # 50-step episodes, 2 m up: time limits and crashes soon
CONFIG = get_config("hover", "ppo").with_changes(env_kwargs=SHORT)


def dummy_reference(n: int, seed: int) -> DummyVecEnv:
    """SB3's own VecEnv of the training pipeline's single envs (Monitor, selection, RescaleAction)."""
    venv = DummyVecEnv([lambda: make_training_env(CONFIG) for _ in range(n)])
    venv.seed(seed)
    return venv


def native(n: int, seed: int, **kwargs) -> VecMonitor:
    venv = make_native_vec_env(CONFIG, n, **kwargs)
    venv.seed(seed)
    return venv


def random_actions(n: int, steps: int, seed: int = 0) -> np.ndarray:
    """Normalised actions, uniform in [-1, 1] except the thrust of even sub-envs, in [-1, -0.5]:
    those fall and crash (terminated) in about 20-50 steps; most others time out."""
    actions = np.random.default_rng(seed).uniform(-1, 1, size=(steps, n, 2))
    actions[:, ::2, 0] = -0.75 + 0.25 * actions[:, ::2, 0]
    return actions.astype(np.float32)


def assert_same_step(got, want, step: int, info_keys=("is_success", "crashed", "tracking_error", "time")) -> None:
    obs, rew, done, infos = got
    obs_ref, rew_ref, done_ref, infos_ref = want
    np.testing.assert_allclose(obs, obs_ref, rtol=0, atol=1e-9, err_msg=f"obs, step {step}")
    np.testing.assert_allclose(rew, rew_ref, rtol=1e-6, atol=1e-6, err_msg=f"reward, step {step}")
    np.testing.assert_array_equal(done, done_ref, err_msg=f"dones, step {step}")
    for i, (info, ref) in enumerate(zip(infos, infos_ref)):
        assert info["TimeLimit.truncated"] == ref["TimeLimit.truncated"], (step, i)
        assert ("terminal_observation" in info) == bool(done_ref[i]), (step, i)
        if done_ref[i]:
            np.testing.assert_allclose(info["terminal_observation"], ref["terminal_observation"], rtol=0, atol=1e-9)
            assert info["episode"]["l"] == ref["episode"]["l"], (step, i)
            assert info["episode"]["r"] == pytest.approx(ref["episode"]["r"], abs=1e-4), (step, i)
        for key in info_keys:
            assert info[key] == pytest.approx(ref[key], abs=1e-9), (step, i, key)


def test_adapter_follows_sb3s_contract_as_dummy_vec_env_does():
    n, steps = 4, 120
    adapter, reference = native(n, seed=3), dummy_reference(n, seed=3)
    np.testing.assert_allclose(adapter.reset(), reference.reset(), rtol=0, atol=1e-12)
    ended = {"terminated": 0, "truncated": 0}
    for k, actions in enumerate(random_actions(n, steps)):
        got, want = adapter.step(actions), reference.step(actions)
        assert_same_step(got, want, k)
        obs, _, dones, infos = got
        for i in np.flatnonzero(dones):
            ended["truncated" if infos[i]["TimeLimit.truncated"] else "terminated"] += 1
            # the row is the reset observation, not the final one
            assert not np.array_equal(obs[i], infos[i]["terminal_observation"])
    assert ended["terminated"] >= 2 and ended["truncated"] >= 2, ended  # both kinds of ending were checked
    assert got[3][0].keys() >= {"alpha", "wind", "reward_terms", "is_success"}  # every info key, every step


def test_terminal_observation_is_the_last_step_of_the_episode():
    """Next-step env seen directly: the final obs is what the episode's last step returned, and the
    obs SB3 gets instead is the one the env's own autoreset produces a step later. (After that the
    two envs are a step apart for that sub-env: it is compared no further.)"""
    n, steps = 5, 60
    kwargs = dict(num_envs=n, vectorization_mode="vector_entry_point", **SHORT)
    adapter = SB3VecEnv(gym.make_vec(ID, **kwargs))
    plain = gym.make_vec(ID, **kwargs)
    adapter.seed(5)
    np.testing.assert_array_equal(adapter.reset(), plain.reset(seed=5)[0])
    weight = plain.unwrapped.airframe.weight
    rng = np.random.default_rng(1)
    pending: dict[int, np.ndarray] = {}
    apart: set[int] = set()
    checked = 0
    for _ in range(steps):
        thrust = rng.uniform(0.0, 0.9, n) * weight  # falling from 2 m: crashes, some time out first
        actions = np.column_stack([thrust, rng.uniform(-1, 1, n)]).astype(np.float32)
        obs, _, dones, infos = adapter.step(actions)
        obs_p, _, term, trunc, _ = plain.step(actions)
        for i, reset_obs in pending.items():  # the plain env resets now: the obs SB3 got a step earlier
            np.testing.assert_array_equal(obs_p[i], reset_obs)
            checked += 1
        apart |= set(pending)
        pending = {}
        live = np.array([i not in apart for i in range(n)])
        np.testing.assert_array_equal(dones[live], (term | trunc)[live])
        for i in np.flatnonzero(dones & live):
            np.testing.assert_array_equal(infos[i]["terminal_observation"], obs_p[i])
            assert infos[i]["TimeLimit.truncated"] == bool(trunc[i] and not term[i])
            assert not np.array_equal(obs[i], obs_p[i])
            pending[int(i)] = obs[i]
        running = live & ~dones
        np.testing.assert_array_equal(obs[running], obs_p[running])
    assert checked >= 4


def test_same_step_and_next_step_envs_give_the_same_sb3_steps():
    n, steps = 3, 80
    adapters = [SB3VecEnv(gym.make_vec(ID, num_envs=n, vectorization_mode="vector_entry_point",
                                       autoreset_mode=mode, **SHORT)) for mode in ("NextStep", "SameStep")]
    assert [a.autoreset_mode.value for a in adapters] == ["NextStep", "SameStep"]
    weight = adapters[0].vector_env.unwrapped.airframe.weight
    outs = []
    for adapter in adapters:
        adapter.seed(11)
        run = [adapter.reset()]
        rng = np.random.default_rng(2)
        for _ in range(steps):
            actions = np.column_stack([rng.uniform(0.0, 1.5, n) * weight, rng.uniform(-4, 4, n)])
            run.append(adapter.step(actions.astype(np.float32)))
        outs.append(run)
    np.testing.assert_array_equal(outs[0][0], outs[1][0])
    ends = 0
    for k, (a, b) in enumerate(zip(outs[0][1:], outs[1][1:])):
        np.testing.assert_array_equal(a[0], b[0], err_msg=f"step {k}")
        np.testing.assert_array_equal(a[1], b[1])
        np.testing.assert_array_equal(a[2], b[2])
        for info_a, info_b in zip(a[3], b[3]):
            assert info_a.keys() == info_b.keys()
            for key in ("terminal_observation", "time", "is_success", "tracking_error", "TimeLimit.truncated"):
                if key in info_a:
                    np.testing.assert_array_equal(info_a[key], info_b[key])
        ends += int(a[2].sum())
    assert ends >= 3
    # the reset info of an ended sub-env is kept aside, as DummyVecEnv keeps it
    assert adapters[0].reset_infos[0]["time"] == adapters[1].reset_infos[0]["time"] == 0.0


def test_adapter_over_gymnasiums_sync_vector_env():
    """Any Gymnasium 1.x VectorEnv with next-step autoreset: SyncVectorEnv of the same single envs."""
    n, steps = 2, 60

    def make():
        env = gym.make(ID, **SHORT)
        return gym.wrappers.RescaleAction(env, np.float32(-1), np.float32(1))

    adapter = SB3VecEnv(gym.vector.SyncVectorEnv([make for _ in range(n)]))
    reference = DummyVecEnv([make for _ in range(n)])
    adapter.seed(4)
    reference.seed(4)
    np.testing.assert_array_equal(adapter.reset(), reference.reset())
    for k, actions in enumerate(random_actions(n, steps, seed=3)):
        obs, rew, done, infos = adapter.step(actions)
        obs_r, rew_r, done_r, infos_r = reference.step(actions)
        np.testing.assert_array_equal(obs, obs_r, err_msg=f"step {k}")
        np.testing.assert_array_equal(rew, rew_r)
        np.testing.assert_array_equal(done, done_r)
        for info, ref in zip(infos, infos_r):
            assert info.keys() == ref.keys()
            for key in ("terminal_observation", "TimeLimit.truncated", "time", "is_success"):
                if key in ref:
                    np.testing.assert_array_equal(info[key], ref[key])
    # a SyncVectorEnv has sub-env objects: attributes and methods reach them
    assert adapter.get_attr("dt") == reference.get_attr("dt")
    assert adapter.env_method("get_wrapper_attr", "dt", indices=[1]) == [reference.get_attr("dt")[1]]
    assert adapter.env_is_wrapped(gym.wrappers.RescaleAction) == [True, True]


def test_seeding_is_reproducible_and_sub_env_i_is_seeded_seed_plus_i():
    n, steps = 3, 40
    runs = {}
    for name, seed in (("a", 7), ("b", 7), ("c", 8)):
        venv = native(n, seed)
        run = [venv.reset()]
        for actions in random_actions(n, steps, seed=9):
            run.append(venv.step(actions)[0])
        runs[name] = np.array(run)
    np.testing.assert_array_equal(runs["a"], runs["b"])
    assert not np.allclose(runs["a"][0], runs["c"][0])
    np.testing.assert_array_equal(runs["a"][0, 1:], runs["c"][0, :2])  # seed 7 + 1 is seed 8 + 0
    venv = native(n, 7)
    venv.reset()
    assert not np.array_equal(venv.reset(), runs["a"][0]), "a seed is used once, as in SB3's VecEnvs"


def test_vec_normalize_on_top_matches_dummy_vec_env():
    n, steps = 4, 90
    stacks = [VecNormalize(venv, gamma=0.99) for venv in (native(n, 2), dummy_reference(n, 2))]
    first = [s.reset() for s in stacks]
    np.testing.assert_allclose(first[0], first[1], atol=1e-9)
    ends = 0
    for k, actions in enumerate(random_actions(n, steps, seed=4)):
        (obs, rew, _, infos), (obs_r, rew_r, done_r, infos_r) = (s.step(actions) for s in stacks)
        np.testing.assert_allclose(obs, obs_r, atol=1e-7, err_msg=f"normalised obs, step {k}")
        np.testing.assert_allclose(rew, rew_r, atol=1e-5)
        for i in np.flatnonzero(done_r):  # VecNormalize normalises the terminal observation too
            np.testing.assert_allclose(infos[i]["terminal_observation"], infos_r[i]["terminal_observation"], atol=1e-7)
            ends += 1
    assert ends >= 4
    ours, theirs = stacks
    np.testing.assert_allclose(ours.obs_rms.mean, theirs.obs_rms.mean, atol=1e-9)
    np.testing.assert_allclose(ours.obs_rms.var, theirs.obs_rms.var, rtol=1e-7)
    np.testing.assert_allclose(ours.ret_rms.var, theirs.ret_rms.var, rtol=1e-6)
    loaded = pickle.loads(pickle.dumps(ours))  # what VecNormalize.save writes (without the venv)
    np.testing.assert_array_equal(loaded.obs_rms.mean, ours.obs_rms.mean)


def test_attributes_and_methods_of_a_native_vector_env():
    venv = make_native_vec_env(CONFIG, 3)
    adapter = venv.venv
    assert isinstance(adapter, SB3VecEnv)
    assert adapter.get_attr("render_mode") == [None, None, None]
    assert venv.get_attr("dt", indices=[0, 2]) == [0.02, 0.02]
    assert venv.has_attr("observation_layout") and not venv.has_attr("no_such_attribute")
    venv.set_attr("render_env", 2)
    assert adapter.vector_env.unwrapped.render_env == 2
    with pytest.raises(NotImplementedError, match="one object for all 3 sub-envs"):
        venv.set_attr("render_env", 1, indices=[1])
    with pytest.raises(NotImplementedError, match="vector_env.reset"):
        venv.env_method("reset")
    assert venv.env_is_wrapped(Monitor) == [False, False, False]
    with pytest.raises(RuntimeError, match="reset"):
        SB3VecEnv(gym.make_vec(ID, num_envs=2, vectorization_mode="vector_entry_point")).step(np.zeros((2, 2)))
    with pytest.raises(TypeError, match="VectorEnv"):
        SB3VecEnv(gym.make(ID))
    adapter.set_options([{"state": None}, {}, {}])
    with pytest.raises(NotImplementedError, match="one options dict"):
        adapter.reset()


def test_render_returns_the_chosen_sub_env_frame():
    venv = SB3VecEnv(gym.make_vec(ID, num_envs=2, vectorization_mode="vector_entry_point", render_mode="rgb_array",
                                  width=96, height=64, render_env=1))
    venv.reset()
    frame = venv.render(mode="rgb_array")
    assert frame.shape == (64, 96, 3) and frame.dtype == np.uint8 and frame.std() > 0


def test_batched_wrappers_equal_the_single_env_transforms():
    n = 5
    vector = gym.make_vec(ID, num_envs=n, vectorization_mode="vector_entry_point")
    ours = RescaleVectorAction(vector, np.float32(-1), np.float32(1))
    gymnasiums = gym.wrappers.vector.RescaleAction(vector, np.float32(-1), np.float32(1))
    single = gym.wrappers.RescaleAction(gym.make(ID), np.float32(-1), np.float32(1))
    actions = np.random.default_rng(0).uniform(-1, 1, (n, 2)).astype(np.float32)
    mapped = ours.actions(actions)
    np.testing.assert_array_equal(mapped, gymnasiums.actions(actions))
    np.testing.assert_array_equal(mapped, np.stack([single.action(a) for a in actions]))
    assert mapped.dtype == np.float32 and ours.single_action_space == single.action_space
    kept = KeepObservationEntries(vector, [2, 3, 9])
    obs, _ = kept.reset(seed=0)
    full, _ = vector.reset(seed=0)
    np.testing.assert_array_equal(obs, full[:, [2, 3, 9]])
    assert kept.single_observation_space.shape == (3,)
    with pytest.raises(ValueError, match="indices"):
        KeepObservationEntries(vector, [10])


def _plain(value):
    """Numbers, arrays and nested dicts as comparable Python values."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return np.asarray(value).tolist()


def test_info_to_list_matches_gymnasiums_conversion_with_partial_masks():
    info = {"a": np.array([1.0, 2.0, 3.0]), "_a": np.array([True, False, True]),
            "w": np.arange(6.0).reshape(3, 2), "_w": np.ones(3, bool),
            "nested": {"x": np.array([0, 1, 2]), "_x": np.array([False, True, True])},
            "_nested": np.array([False, True, True])}
    ours = info_to_list(info, 3)
    theirs = DictInfoToList(gym.make_vec(ID, num_envs=3, vectorization_mode="vector_entry_point"))._convert_info_to_list(info)
    assert [_plain(d) for d in ours] == [_plain(d) for d in theirs]
    assert ours[1] == {"w": pytest.approx([2.0, 3.0]), "nested": {"x": 1}}
    assert type(ours[2]["a"]) is float and "nested" not in ours[0]
    with pytest.raises(ValueError, match="one per sub-env"):
        info_to_list({"a": np.zeros(2)}, 3)
