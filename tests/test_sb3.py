"""tailsitter.sb3.make_vec_env: the native batch as an SB3 VecEnv, in one call."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO  # noqa: E402
from stable_baselines3.common.vec_env import VecEnv, VecMonitor, VecNormalize  # noqa: E402

from tailsitter.controllers.sb3_vec_env import SB3VecEnv  # noqa: E402
from tailsitter.sb3 import make_vec_env, wrap_vector_env  # noqa: E402


def test_make_vec_env_is_seeded_like_the_single_envs():
    venv = make_vec_env("TailSitter/Hover-v0", n_envs=3, seed=7)
    assert isinstance(venv, VecEnv) and isinstance(venv, VecMonitor) and isinstance(venv.venv, SB3VecEnv)
    assert venv.num_envs == 3
    obs = venv.reset()
    for i in range(3):
        single, _ = gym.make("TailSitter/Hover-v0").reset(seed=7 + i)
        assert np.array_equal(obs[i], single), f"sub-env {i} is gym.make seeded 7 + {i}"
    venv.close()


def test_episode_ends_the_sb3_way():
    """SAME-step autoreset: the last observation in info, the time limit flagged, episode stats."""
    venv = make_vec_env("TailSitter/Hover-v0", n_envs=2, seed=0, env_kwargs={"duration": 0.1, "wind": "calm",
                                                                            "action_space": "normalized"})
    assert venv.action_space.low.tolist() == [-1, -1] and venv.action_space.high.tolist() == [1, 1]
    first = venv.reset()
    for _ in range(5):  # 0.1 s of 20 ms steps
        obs, rewards, dones, infos = venv.step(np.zeros((2, 2), dtype=np.float32))
    assert dones.tolist() == [True, True] and rewards.dtype == np.float32
    for i, info in enumerate(infos):
        assert info["TimeLimit.truncated"] and info["episode"]["l"] == 5
        assert info["terminal_observation"].shape == first[i].shape
        assert not np.array_equal(obs[i], info["terminal_observation"]), "obs is already the next episode's"


def test_ppo_trains_on_it_with_vecnormalize():
    venv = VecNormalize(make_vec_env("TailSitter/Hover-v0", n_envs=16, seed=0, env_kwargs={"action_space": "normalized"}))
    model = PPO("MlpPolicy", venv, n_steps=16, batch_size=128, n_epochs=1, device="cpu", seed=0)
    model.learn(512)
    assert model.num_timesteps == 512
    action, _ = model.predict(venv.reset(), deterministic=True)
    assert action.shape == (16, 2)


def test_wrap_vector_env_and_bad_arguments():
    vector = gym.make_vec("TailSitter/Recovery-v0", num_envs=2, vectorization_mode="vector_entry_point")
    venv = wrap_vector_env(vector, seed=3, monitor=False)
    assert isinstance(venv, SB3VecEnv) and venv.reset().shape == (2, vector.single_observation_space.shape[0])
    with pytest.raises(ValueError, match="n_envs"):
        make_vec_env("TailSitter/Hover-v0", n_envs=0)
    with pytest.raises(TypeError, match="n_envs"):
        make_vec_env("TailSitter/Hover-v0", n_envs=2.0)
    with pytest.raises(TypeError, match="env_kwargs"):
        make_vec_env("TailSitter/Hover-v0", n_envs=2, env_kwargs=[("wind", "calm")])
    with pytest.raises(ValueError, match="monitor_file"):
        wrap_vector_env(vector, monitor=False, monitor_file="x.csv")
    with pytest.raises(ValueError, match="airframe"):
        make_vec_env("TailSitter/Hover-v0", n_envs=2, env_kwargs={"airframe": "nope"})
