"""Loading a saved agent: one clear error naming the bad file; agents for another airframe, task
or control period are refused; shipped agents are found by name from any folder and load with
plain stable-baselines3 as the README shows."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import tailsitter  # noqa: E402
from tailsitter.controllers.registry import make_policy, policy_env_kwargs  # noqa: E402
from tailsitter.controllers.sb3_policy import (  # noqa: E402
    AgentLoadError,
    agent_directory,
    load_sb3_policy,
    shipped_agents,
)

SHIPPED = Path(tailsitter.__file__).parent / "models"


@pytest.fixture
def agent(tmp_path):
    """A private copy of the shipped hover agent, to damage."""
    return Path(shutil.copytree(SHIPPED / "hover_ppo", tmp_path / "hover_copy"))


@pytest.fixture(scope="module")
def hover_env():
    return gym.make("TailSitter/Hover-v0")


def _refused(path, env, file_name: str) -> str:
    with pytest.raises(AgentLoadError) as info:
        load_sb3_policy(path, env)
    message = str(info.value)
    assert file_name in message, message
    assert isinstance(info.value, ValueError)  # callers that catch ValueError keep working
    return message


def test_missing_files_are_named(agent, hover_env, tmp_path):
    message = _refused(tmp_path / "nowhere", hover_env, "nowhere")
    assert "hover_ppo" in message  # says which shipped agents exist
    for name in ("model.zip", "meta.json", "vecnormalize.pkl"):
        damaged = Path(shutil.copytree(agent, tmp_path / f"without_{name}"))
        (damaged / name).unlink()
        _refused(damaged, hover_env, name)


@pytest.mark.parametrize("name", ["model.zip", "meta.json", "vecnormalize.pkl"])
def test_truncated_files_are_named(name, agent, hover_env):
    data = (agent / name).read_bytes()
    (agent / name).write_bytes(data[: len(data) // 2])
    _refused(agent, hover_env, name)


def test_mismatched_files_are_named(agent, hover_env, tmp_path):
    transition = SHIPPED / "transition_ppo"
    other = Path(shutil.copytree(agent, tmp_path / "mixed_stats"))
    shutil.copy(transition / "vecnormalize.pkl", other / "vecnormalize.pkl")  # 10 entries, the agent sees 8
    _refused(other, hover_env, "vecnormalize.pkl")
    other = Path(shutil.copytree(agent, tmp_path / "mixed_model"))
    shutil.copy(transition / "model.zip", other / "model.zip")
    _refused(other, hover_env, "model.zip")
    other = Path(shutil.copytree(agent, tmp_path / "wrong_algo"))
    meta = json.loads((other / "meta.json").read_text())
    (other / "meta.json").write_text(json.dumps({**meta, "algo": "sac"}))  # a PPO zip said to be SAC
    _refused(other, hover_env, "model.zip")
    for key, value in (("algo", "dqn"), ("action_bounds", [[0.0], [1.0]]), ("observation_names", "x"),
                       ("env_id", "TailSitter/Cruise-v0")):
        other = Path(shutil.copytree(agent, tmp_path / f"bad_{key}"))
        (other / "meta.json").write_text(json.dumps({**meta, key: value}))
        message = _refused(other, hover_env, "meta.json")
        assert key in message


def test_agent_for_another_airframe_task_or_control_period_is_refused(agent):
    assert "airframe" in _refused(agent, gym.make("TailSitter/Hover-v0", airframe="pucci"), "meta.json")
    assert "task" in _refused(agent, gym.make("TailSitter/Recovery-v0"), "meta.json")
    assert "control period" in _refused(agent, gym.make("TailSitter/Hover-v0", control_dt=0.01), "meta.json")
    transition = gym.make("TailSitter/Transition-v0", airframe="casau")  # same airframe, other task
    assert "task" in _refused(agent, transition, "meta.json")


def test_shipped_agents_are_found_by_name_from_any_folder(tmp_path, monkeypatch, hover_env):
    monkeypatch.chdir(tmp_path)
    assert set(shipped_agents()) == {"hover_ppo", "hover_ppo_randomized", "transition_ppo", "recovery_ppo",
                                     "recovery_ppo_noise_trained", "path_following_ppo"}
    assert agent_directory("hover_ppo") == SHIPPED / "hover_ppo"
    policy = make_policy("hover_ppo", hover_env)
    obs, _ = hover_env.reset(seed=0)
    action, _ = policy.predict(obs)
    assert action.shape == (2,) and np.all(np.isfinite(action))
    assert policy_env_kwargs("transition_ppo") == {}  # what the agent was trained with
    with pytest.raises(AgentLoadError, match="hover_ppo"):
        agent_directory("hover_pp")


def test_plain_sb3_loading_as_in_the_readme_gives_the_same_action(hover_env):
    """The README's recipe: PPO.load + VecNormalize.load on the training wrappers."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from tailsitter.scripts.train import SelectObservation

    directory = agent_directory("hover_ppo")
    meta = json.loads((directory / "meta.json").read_text())

    def make():
        env = gym.make(meta["env_id"], **meta["env_kwargs"])
        env = SelectObservation(env, tuple(meta["drop_observations"]))
        return gym.wrappers.RescaleAction(env, np.float32(-1), np.float32(1))

    venv = VecNormalize.load(str(directory / "vecnormalize.pkl"), DummyVecEnv([make]))
    venv.training, venv.norm_reward = False, False
    model = PPO.load(directory / "model.zip", env=venv, device="cpu")
    venv.seed(4)
    obs = venv.reset()
    normalised, _ = model.predict(obs, deterministic=True)
    wrapped = venv.venv.envs[0]  # RescaleAction: its action() maps [-1, 1] to N, N·m
    policy = load_sb3_policy(directory, hover_env)
    obs_raw, _ = hover_env.reset(seed=4)  # the same start as the vector env's (seed 4)
    action, _ = policy.predict(obs_raw)
    np.testing.assert_allclose(action, wrapped.action(np.clip(normalised[0], -1, 1)), rtol=0, atol=1e-4)
