"""Policies flying a batch: the baselines and an agent fly the vector env as they fly single envs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tailsitter  # noqa: F401
from tailsitter.controllers.batch import PolicyBatch
from tailsitter.controllers.registry import make_policy


@pytest.mark.parametrize("env_id, name, kwargs, tolerance", [
    ("TailSitter/Hover-v0", "casau", {}, 1e-6),
    ("TailSitter/Transition-v0", "pucci", {"control_dt": 0.004}, 1e-6),
    # a float32 network: a batch of rows and one row round differently (measured 1.3e-6 N·m)
    ("TailSitter/Hover-v0", "hover_ppo", {}, 1e-4),
])
def test_a_batch_flies_as_single_envs(env_id, name, kwargs, tolerance):
    n, steps = 3, 150
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    batch = PolicyBatch.make(name, venv)
    singles = [gym.make(env_id, **kwargs) for _ in range(n)]
    policies = [make_policy(name, env) for env in singles]
    obs, _ = venv.reset(seed=5)
    single_obs = [env.reset(seed=5 + i)[0] for i, env in enumerate(singles)]
    starts = np.ones(n, dtype=bool)
    for _ in range(steps):
        actions, _ = batch.predict(obs, episode_start=starts)
        for i, (env, policy) in enumerate(zip(singles, policies)):
            action, _ = policy.predict(single_obs[i], episode_start=np.array([starts[i]]))
            np.testing.assert_allclose(actions[i], action, rtol=tolerance, atol=tolerance)
            single_obs[i], _, te, tr, _ = env.step(action)
            if te or tr:
                single_obs[i], _ = env.reset()
        obs, _, terminated, truncated, _ = venv.step(actions)
        starts = terminated | truncated
    assert batch.n == n


def test_bad_batches_are_refused():
    venv = gym.make_vec("TailSitter/Hover-v0", num_envs=2, vectorization_mode="vector_entry_point")
    batch = PolicyBatch.make("random", venv, seed=0)
    with pytest.raises(ValueError, match=r"shape \(2, obs\)"):
        batch.predict(np.zeros((3, 10)))
    with pytest.raises(ValueError, match="at least one"):
        PolicyBatch([])


def test_a_seeded_random_floor_draws_each_sub_env_as_its_single_env():
    venv = gym.make_vec("TailSitter/Hover-v0", num_envs=3, vectorization_mode="vector_entry_point")
    batch = PolicyBatch.make("random", venv, seed=4)
    singles = [make_policy("random", gym.make("TailSitter/Hover-v0"), seed=4 + i) for i in range(3)]
    obs = np.zeros((3, venv.single_observation_space.shape[0]))
    for _ in range(5):
        actions, _ = batch.predict(obs)
        for i, policy in enumerate(singles):
            np.testing.assert_array_equal(actions[i], policy.predict(obs[i])[0])
    assert not np.array_equal(actions[0], actions[1])


def test_copies_of_a_stateful_controller_are_independent():
    venv = gym.make_vec("TailSitter/Recovery-v0", num_envs=2, vectorization_mode="vector_entry_point")
    batch = PolicyBatch.make("casau", venv)
    assert batch.policies[0] is not batch.policies[1]
    obs, _ = venv.reset(seed=0)
    batch.predict(obs, episode_start=np.ones(2, dtype=bool))
    assert batch.modes[0] is not None
