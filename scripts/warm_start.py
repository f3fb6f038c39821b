"""Warm-start an agent from a baseline: behaviour cloning with DAgger, then RL as usual.

A task whose reward is sparse at the end of a long manoeuvre (Landing: a touchdown tens of
seconds after a back-transition) is hard to discover from a random Gaussian policy. A baseline
that flies it is a teacher: :func:`dagger` fits the agent's policy network to the baseline's
actions (behaviour cloning) on states the *agent* visits (DAgger, Ross, Gordon & Bagnell 2011,
"A reduction of imitation learning and structured prediction to no-regret online learning"):

- round 0: the baseline flies ``n_envs`` aircraft of the native vector env for one episode each,
  its (observation, action) pairs are the data set and its observations fit the agent's
  ``VecNormalize`` statistics (then frozen for the warm start);
- rounds 1..: the agent flies (its deterministic action), the baseline, fed the same
  observations as a shadow, labels every step; the data are aggregated and the network refit
  (the mean of the Gaussian policy to the baseline's action in the agent's [-1, 1] units, mean
  squared error).

The agent is then an ordinary SB3 PPO policy (the same network, format and loader as every
agent); :func:`tailsitter.scripts.train.train` continues with PPO on the task's reward, its
value function trained first for ``value_warmup_steps`` with the policy frozen (a fresh critic
would otherwise push the cloned policy around with noise), from a policy standard deviation of
``exp(log_std)``. The record of every round (samples, loss, the agent's successes while flying)
goes to ``meta.json``.
"""

from __future__ import annotations

from dataclasses import asdict
from typing import Any

import gymnasium as gym
import numpy as np

from tailsitter.controllers.batch import PolicyBatch
from tailsitter.controllers.sb3_policy import kept_observation_indices
from tailsitter.scripts.rl_configs import TrainConfig, WarmStart
from tailsitter.scripts.train_envs import agent_action_space, env_arguments


class _Rollouts:
    """The native vector env of the training config (its training conditions) with the baseline as
    a shadow on every aircraft, and the map between the env's observations and actions and the
    agent's (dropped entries, normalisation, [-1, 1] actions)."""

    def __init__(self, config: TrainConfig, expert: str, seed: int):
        self.venv = gym.make_vec(config.env_id, num_envs=config.n_envs, vectorization_mode="vector_entry_point",
                                 **env_arguments(config, training=True),
                                 **({"randomization": config.randomization} if config.randomization else {}))
        base = self.venv.unwrapped
        self.kept = kept_observation_indices(tuple(base.observation_layout.names), tuple(config.drop_observations))
        space = agent_action_space(config, self.venv.single_action_space)
        self.low, self.high = space.low.astype(np.float64), space.high.astype(np.float64)
        self.experts = PolicyBatch.make(expert, self.venv)
        self.seed = seed
        self.episode_steps = int(base.config.max_steps) + 1

    def to_agent_action(self, action: np.ndarray) -> np.ndarray:
        """Env actions [N, N·m] -> the agent's [-1, 1] (clipped: a baseline may command past the box)."""
        return np.clip(2.0 * (action - self.low) / (self.high - self.low) - 1.0, -1.0, 1.0)

    def to_env_action(self, action: np.ndarray) -> np.ndarray:
        return self.low + (np.clip(action, -1.0, 1.0) + 1.0) * 0.5 * (self.high - self.low)

    def fly(self, n_episodes: int, agent=None, expert_share: float = 0.0, rng: np.random.Generator | None = None,
            progress=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``n_episodes`` episodes flown by the baseline (``agent=None``) or by ``agent`` (a function
        of the agent's observations -> agent actions), the baseline's action taken instead at a
        share ``expert_share`` of the steps (drawn from ``rng``); the agent's observations of every
        step, the baseline's actions there (agent units) and each episode's success (bool)."""
        observations, labels, successes = [], [], []
        n = self.venv.num_envs
        while len(successes) < n_episodes:
            obs, _ = self.venv.reset(seed=self.seed)
            self.seed += n
            starts = np.ones(n, dtype=bool)
            active = np.ones(n, dtype=bool)
            for _ in range(self.episode_steps):
                expert_action, _ = self.experts.predict(obs, episode_start=starts)
                starts[:] = False
                kept = obs[:, self.kept]
                observations.append(kept[active])
                labels.append(self.to_agent_action(expert_action)[active])
                action = expert_action
                if agent is not None:
                    action = self.to_env_action(agent(kept))
                    if expert_share > 0.0:
                        take = rng.random(n) < expert_share
                        action[take] = expert_action[take]
                obs, _, terminated, truncated, info = self.venv.step(action)
                ended = active & (terminated | truncated)
                successes.extend(bool(s) for s in np.asarray(info["is_success"])[ended])
                active &= ~ended
                if progress is not None:
                    progress.update(int(active.sum()))
                if not active.any():
                    break
        return np.concatenate(observations), np.concatenate(labels), np.array(successes[:n_episodes])

    def close(self) -> None:
        self.venv.close()


def _fit(policy, observations: np.ndarray, targets: np.ndarray, settings: WarmStart, rng: np.random.Generator) -> float:
    """Fit the policy's action mean to ``targets`` (MSE); the last epoch's mean loss."""
    import torch

    parameters = [p for name, p in policy.named_parameters() if not name.startswith(("value_net", "mlp_extractor.value_net"))
                  and name != "log_std"]
    optimizer = torch.optim.Adam(parameters, lr=settings.learning_rate)
    x = torch.as_tensor(observations, dtype=torch.float32)
    y = torch.as_tensor(targets, dtype=torch.float32)
    policy.set_training_mode(True)
    loss_sum = 0.0
    for _ in range(settings.epochs):
        order = torch.as_tensor(rng.permutation(len(x)))
        loss_sum, batches = 0.0, 0
        for start in range(0, len(x), settings.batch_size):
            batch = order[start:start + settings.batch_size]
            features = policy.extract_features(x[batch], policy.pi_features_extractor)
            latent = policy.mlp_extractor.forward_actor(features)
            loss = torch.mean((policy.action_net(latent) - y[batch]) ** 2)
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            loss_sum += float(loss.detach())
            batches += 1
        loss_sum /= batches
    policy.set_training_mode(False)
    return loss_sum


def dagger(model, vecnormalize, config: TrainConfig, settings: WarmStart, seed: int,
           progress: bool = True) -> dict[str, Any]:
    """Warm-start ``model`` (an SB3 PPO on ``config``'s training env, under ``vecnormalize`` or
    ``None``) from ``settings.expert`` by DAgger; episodes seeded from ``seed`` on. Returns the
    record: per round the samples, the fit's loss and the success rate of whoever flew."""
    import torch

    rollouts = _Rollouts(config, settings.expert, seed)
    rng = np.random.default_rng(seed)
    record: dict[str, Any] = {**asdict(settings), "rounds_flown": []}

    def normalise(obs: np.ndarray) -> np.ndarray:
        if vecnormalize is None or not vecnormalize.norm_obs:
            return obs.astype(np.float32)
        return vecnormalize.normalize_obs(obs.astype(np.float32))

    def agent(kept: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            action, _ = model.policy.predict(normalise(kept), deterministic=True)
        return action

    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=(settings.rounds + 1) * settings.episodes * rollouts.episode_steps, unit="step",
                   desc=f"DAgger from {settings.expert}", dynamic_ncols=True)
    try:
        data_obs, data_act = [], []
        for round_ in range(settings.rounds + 1):
            share = settings.expert_decay ** round_
            obs, labels, successes = rollouts.fly(settings.episodes, None if round_ == 0 else agent, share, rng, bar)
            if round_ == 0 and vecnormalize is not None and vecnormalize.norm_obs:
                vecnormalize.obs_rms.update(obs.astype(np.float64))
            data_obs.append(obs)
            data_act.append(labels)
            loss = _fit(model.policy, normalise(np.concatenate(data_obs)), np.concatenate(data_act), settings, rng)
            record["rounds_flown"].append({"round": round_, "expert_share": 1.0 if round_ == 0 else share,
                                           "success": float(successes.mean()), "samples": int(sum(map(len, data_obs))),
                                           "loss": round(loss, 6)})
            if bar is not None:
                bar.set_postfix(round=round_, success=f"{successes.mean():.0%}", loss=f"{loss:.4f}")
        _, _, successes = rollouts.fly(settings.episodes, agent, 0.0, rng, bar)
        record["agent_success"] = float(successes.mean())
    finally:
        if bar is not None:
            bar.close()
        rollouts.close()
    with torch.no_grad():
        model.policy.log_std.fill_(settings.log_std)
    return record


def frozen_policy_callback(model, steps: int):
    """An SB3 callback that keeps the policy's parameters (not the critic's) frozen for the first
    ``steps`` env steps of RL, so that the critic learns the cloned policy's values first."""
    from stable_baselines3.common.callbacks import BaseCallback

    policy_parameters = [p for name, p in model.policy.named_parameters()
                         if not name.startswith(("value_net", "mlp_extractor.value_net"))]

    class FreezePolicy(BaseCallback):
        def _on_training_start(self) -> None:
            for p in policy_parameters:
                p.requires_grad_(steps == 0)

        def _on_rollout_end(self) -> None:
            if self.model.num_timesteps >= steps:
                for p in policy_parameters:
                    p.requires_grad_(True)

        def _on_step(self) -> bool:
            return True

    return FreezePolicy()
