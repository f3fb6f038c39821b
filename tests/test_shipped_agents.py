"""The shipped agents fly their tasks: each succeeds on the first benchmark seeds, as measured in
docs/results.md (so a change of the env, the loader or the package data that breaks an agent
shows here, not only in a benchmark run)."""

from __future__ import annotations

import functools

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import tailsitter  # noqa: E402, F401
from tailsitter.controllers.registry import make_policy, policy_env_kwargs  # noqa: E402
from tailsitter.envs import resolve_env_id  # noqa: E402
from tailsitter.scripts.benchmarking.conditions import sweep_conditions  # noqa: E402

SEEDS = range(4)
HOVER_SEEDS = range(20)
"""Hover's agents succeed in 56-72 % of fresh episodes (docs/results.md): 4 episodes cannot tell
one that works from one that broke, 20 can (at least 8 needed; the random floor gets 0)."""

# agent -> (task, seeds flown, successes needed). Measured on 200 fresh seeds 40000-40199
# (docs/results.md): hover_ppo 72 % (its run), hover_ppo_randomized 56 %, transition_ppo 99.5 %,
# recovery's and path_following_ppo 100 %.
AGENTS = {
    "hover_ppo": ("hover", HOVER_SEEDS, 8),
    "hover_ppo_randomized": ("hover", HOVER_SEEDS, 8),
    "transition_ppo": ("transition", SEEDS, 4),
    "recovery_ppo": ("recovery", SEEDS, 4),
    "recovery_ppo_noise_trained": ("recovery", SEEDS, 4),
    "path_following_ppo": ("path_following", SEEDS, 4),
}


def episodes(name: str, task: str, seeds=SEEDS, **env_kwargs):
    """Each seed's (success: is_success at the end and not terminated, tracking errors of every
    step) for the agent ``name`` on ``task``'s env made with its own and ``env_kwargs``."""
    env = gym.make(resolve_env_id(task), **policy_env_kwargs(name), **env_kwargs)
    policy = make_policy(name, env)
    out = []
    for seed in seeds:
        obs, _ = env.reset(seed=seed)
        policy.reset()
        errors = []
        while True:
            action, _ = policy.predict(obs)
            obs, _, terminated, truncated, info = env.step(action)
            errors.append(info["tracking_error"])
            if terminated or truncated:
                break
        out.append((bool(info["is_success"]) and not terminated, np.array(errors)))
    return out


fly = functools.cache(episodes)
"""The nominal episodes, flown once per agent for all the tests."""


@pytest.mark.parametrize("name", sorted(AGENTS))
def test_shipped_agent_succeeds_on_the_first_benchmark_seeds(name):
    task, seeds, needed = AGENTS[name]
    successes = sum(success for success, _ in fly(name, task, seeds))
    assert successes >= needed, f"{name}: {successes} of {len(seeds)} episodes succeeded, expected >= {needed}"


def test_noise_trained_recovery_agent_recovers_under_five_times_casaus_sensor_noise():
    """Trained under 5x Casau's noise, it held hover in 98 % [90, 100] of 50 fresh episodes at 5x
    (seeds 40000-40049, docs/results.md), where recovery_ppo got 0 %; at 10x both got 0 %."""
    (five_times,) = sweep_conditions("noise", values=[5.0])  # the benchmark's 5x sweep point
    for seed, (success, _) in zip(SEEDS, episodes("recovery_ppo_noise_trained", "recovery",
                                                  sensor_noise=five_times.sensor_noise)):
        assert success, seed


def test_path_following_agent_stays_within_the_success_distance_all_the_way_round():
    """Not only at the last instant: after 5 s (250 steps) the agent keeps within 0.1 of the circle
    (the success distance) on every lap; its largest distance was 0.079 on the selection seeds."""
    for success, errors in fly("path_following_ppo", "path_following", SEEDS):
        assert success
        assert errors[250:].max() < 0.1, errors[250:].max()


@pytest.mark.parametrize("name", sorted(AGENTS))
def test_shipped_agent_acts_as_when_it_was_shipped(name):
    """The data files fly exactly as the agent did when it was shipped: ``tests/data/<name>_actions.npz``
    holds every 5th observation of benchmark seeds 0 and 1 and the agent's actions there, one by
    one and in one batched call: from the pickled model.zip + vecnormalize.pkl for the agents
    converted from pickles (``python -m tailsitter.scripts.convert_agent ... --check-every 5
    --save-check``), from the chosen run itself for the agents shipped by ``python -m
    tailsitter.scripts.train_seeds NAME --ship models/NAME --save-check ...``."""
    from pathlib import Path

    from tailsitter.controllers.sb3_policy import load_sb3_policy

    reference = np.load(Path(__file__).parent / "data" / f"{name}_actions.npz", allow_pickle=False)
    observations, actions = reference["observations"], reference["actions"]
    env = gym.make(resolve_env_id(AGENTS[name][0]), **policy_env_kwargs(name))
    policy = load_sb3_policy(name, env)
    assert len(observations) >= 200
    single = np.array([policy.predict(o)[0] for o in observations])
    assert np.abs(single - actions).max() <= 1e-6
    assert np.abs(policy.predict_batch(observations) - reference["batch_actions"]).max() <= 1e-6
