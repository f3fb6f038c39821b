"""Warm start by DAgger (scripts/warm_start.py): the cloned policy acts like its baseline, the
policy stays frozen while the critic warms up, and the settings are checked."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import tailsitter  # noqa: F401
from tailsitter.controllers.registry import make_policy
from tailsitter.controllers.sb3_policy import load_sb3_policy
from tailsitter.scripts.rl_configs import TrainConfig, WarmStart, get_config
from tailsitter.scripts.train import train


def _config(**warm) -> TrainConfig:
    base = get_config("hover", "ppo")
    settings = WarmStart(**{"expert": "casau", "rounds": 1, "episodes": 2, "epochs": 30, "batch_size": 256,
                            "value_warmup_steps": 10**9, **warm})
    return base.with_n_envs(2, n_steps=64).with_changes(hyperparams={**base.hyperparams, "n_steps": 64, "batch_size": 128},
                                                        total_timesteps=128, eval_freq=10**6, eval_episodes=1,
                                                        checkpoint_freq=10**6, warm_start=settings)


@pytest.fixture(scope="module")
def warm_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("warm")
    record = train(_config(), out, seed=123, progress=False)
    return out, record


def test_dagger_rounds_are_recorded_and_the_clone_flies_like_its_baseline(warm_run):
    out, record = warm_run
    meta = json.loads((out / "final" / "meta.json").read_text())
    warm = meta["warm_start"]
    assert [r["round"] for r in warm["rounds_flown"]] == [0, 1]
    assert warm["rounds_flown"][0]["expert_share"] == 1.0 and warm["rounds_flown"][1]["expert_share"] == 0.5
    # the data set grows by the agent's round, each of 2 episodes of at most 500 steps
    assert 0 < warm["rounds_flown"][0]["samples"] < warm["rounds_flown"][1]["samples"] <= 4 * 501
    assert warm["rounds_flown"][-1]["loss"] < 0.05  # mean squared error in the agent's [-1, 1] units

    # the saved agent's deterministic action is the baseline's on a fresh episode's observations
    import gymnasium as gym

    env = gym.make("TailSitter/Hover-v0")
    agent = load_sb3_policy(out / "final", env)
    baseline = make_policy("casau", env)
    obs, _ = env.reset(seed=999)
    diffs = []
    for _ in range(100):
        a, _ = agent.predict(obs)
        b, _ = baseline.predict(obs)
        diffs.append(np.abs(a - b) / (env.action_space.high - env.action_space.low))
        obs, *_ = env.step(b)
    assert np.median(np.array(diffs)) < 0.05, np.median(np.array(diffs), axis=0)


def test_the_policy_is_frozen_while_the_critic_warms_up(tmp_path):
    import torch

    from stable_baselines3.common.vec_env import VecNormalize

    from tailsitter.scripts.train import _build_model
    from tailsitter.scripts.train_envs import make_vec_env
    from tailsitter.scripts.warm_start import dagger, frozen_policy_callback

    config = _config(rounds=0)
    env = VecNormalize(make_vec_env(config, 5, None), gamma=0.99)
    model = _build_model(config, env, 5)
    dagger(model, env, config, config.warm_start, seed=7, progress=False)
    assert float(model.policy.log_std.detach()[0]) == pytest.approx(config.warm_start.log_std)
    before = {k: v.clone() for k, v in model.policy.state_dict().items()}
    model.learn(total_timesteps=128, callback=[frozen_policy_callback(model, 10**9)])
    after = model.policy.state_dict()
    critic = ("value_net", "mlp_extractor.value_net")
    changed = {k for k in before if not torch.equal(before[k], after[k])}
    assert changed and all(k.startswith(critic) for k in changed), changed
    env.close()


@pytest.mark.parametrize("changes, message", [
    ({"expert": ""}, "expert"),
    ({"rounds": -1}, "rounds"),
    ({"episodes": 0}, "episodes"),
    ({"expert_decay": 1.0}, "expert_decay"),
    ({"learning_rate": 0.0}, "learning_rate"),
    ({"log_std": float("nan")}, "log_std"),
])
def test_bad_settings_are_refused(changes, message):
    with pytest.raises(ValueError, match=message):
        WarmStart(**changes)


def test_warm_start_is_for_ppo_only():
    with pytest.raises(ValueError, match="PPO"):
        get_config("hover", "sac").with_changes(warm_start=WarmStart())
