"""controllers/agent_format.py: every algorithm tailsitter-train writes rebuilds from its data files
to the same network (the same actions, bit for bit), VecNormalize statistics come back exactly,
and a policy.json can only name classes from the fixed tables."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("safetensors")

import tailsitter  # noqa: E402, F401
from tailsitter.controllers import agent_format  # noqa: E402
from tailsitter.controllers.agent_format import AgentFormatError  # noqa: E402
from tailsitter.scripts.rl_configs import get_config  # noqa: E402
from tailsitter.scripts.train_envs import make_training_env  # noqa: E402


@pytest.fixture(scope="module")
def venv():
    from stable_baselines3.common.vec_env import DummyVecEnv

    return DummyVecEnv([lambda: make_training_env(get_config("hover", "ppo"))])


@pytest.mark.parametrize("algo, kwargs", [
    ("ppo", {"policy_kwargs": {"net_arch": {"pi": [16, 8], "vf": [16]}, "activation_fn": "ReLU", "log_std_init": -1}}),
    ("a2c", {}),
    ("sac", {"policy_kwargs": {"net_arch": [32, 32]}, "learning_starts": 0}),
    ("td3", {"learning_starts": 0}),
])
def test_every_algorithm_rebuilds_to_the_same_actions(algo, kwargs, venv, tmp_path):
    import stable_baselines3 as sb3
    import torch

    cls = {"ppo": sb3.PPO, "a2c": sb3.A2C, "sac": sb3.SAC, "td3": sb3.TD3}[algo]
    policy_kwargs = dict(kwargs.pop("policy_kwargs", {}))
    if "activation_fn" in policy_kwargs:
        policy_kwargs["activation_fn"] = getattr(torch.nn, policy_kwargs["activation_fn"])
    model = cls("MlpPolicy", venv, seed=3, device="cpu", policy_kwargs=policy_kwargs, **kwargs)
    agent_format.save_policy(model.policy, algo, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["policy.json", "policy.safetensors"]
    rebuilt = agent_format.load_policy(tmp_path, algo)
    assert type(rebuilt) is type(model.policy)
    assert rebuilt.observation_space == model.observation_space and rebuilt.action_space == model.action_space
    obs = np.random.default_rng(0).normal(size=(64, model.observation_space.shape[0])).astype(np.float32)
    expected, _ = model.predict(obs, deterministic=True)
    actions, _ = rebuilt.predict(obs, deterministic=True)
    np.testing.assert_array_equal(actions, expected)
    with pytest.raises(AgentFormatError, match="meta.json says"):
        agent_format.load_policy(tmp_path, "td3" if algo != "td3" else "sac")


def test_statistics_come_back_bit_for_bit(venv, tmp_path):
    from stable_baselines3.common.vec_env import VecNormalize

    vecnorm = VecNormalize(venv, clip_obs=5.0)
    rng = np.random.default_rng(1)
    vecnorm.obs_rms.update(rng.normal(3.0, 7.0, size=(1000, venv.observation_space.shape[0])))
    vecnorm.training = False
    agent_format.save_normalizer(vecnorm, tmp_path)
    normalizer = agent_format.load_normalizer(tmp_path / "vecnormalize.json", venv.observation_space.shape[0])
    np.testing.assert_array_equal(normalizer.mean, vecnorm.obs_rms.mean)
    np.testing.assert_array_equal(normalizer.var, vecnorm.obs_rms.var)
    obs = rng.normal(0.0, 30.0, size=(200, venv.observation_space.shape[0]))
    # VecNormalize hands the policy float32, as SB3Policy does after normalize_obs
    np.testing.assert_array_equal(normalizer.normalize_obs(obs).astype(np.float32), vecnorm.normalize_obs(obs))
    with pytest.raises(AgentFormatError, match="observations"):
        agent_format.load_normalizer(tmp_path / "vecnormalize.json", 3)


def test_spaces_with_infinite_bounds_round_trip_through_json():
    space = gym.spaces.Box(np.array([-np.inf, 0.0]), np.array([np.inf, 2.5]), dtype=np.float64)
    text = json.dumps(agent_format.box_to_json(space), allow_nan=False)  # strict JSON: no Infinity literals
    assert agent_format.box_from_json(json.loads(text)) == space


@pytest.mark.parametrize("key, value", [
    ("activation_fn", "os.system"), ("optimizer_class", "builtins.exec"), ("features_extractor_class", "Popen"),
])
def test_a_policy_json_names_only_classes_of_the_fixed_tables(key, value, venv, tmp_path):
    from stable_baselines3 import PPO

    agent_format.save_policy(PPO("MlpPolicy", venv, device="cpu").policy, "ppo", tmp_path)
    spec = json.loads((tmp_path / "policy.json").read_text())
    spec["policy_kwargs"][key] = value
    (tmp_path / "policy.json").write_text(json.dumps(spec))
    with pytest.raises(AgentFormatError, match=key):
        agent_format.load_policy(tmp_path, "ppo")
