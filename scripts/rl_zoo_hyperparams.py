"""rl-zoo3 hyper-parameters of every task: ``python -m rl_zoo3.train --gym-packages tailsitter --conf-file tailsitter.scripts.rl_zoo_hyperparams``.

For users of `rl-zoo3 <https://github.com/DLR-RM/rl-baselines3-zoo>`_ (in the ``rl`` extra), e.g.::

    python -m rl_zoo3.train --gym-packages tailsitter --algo ppo --env TailSitter/Hover-v0 \\
        --conf-file tailsitter.scripts.rl_zoo_hyperparams -f logs/

rl-zoo3 reads the dict :data:`hyperparams` of this module (by its import name: it works from any
folder once tailsitter is installed) under the env id. Each entry is the shipped agent's config
(:data:`tailsitter.scripts.rl_configs.AGENT_CONFIGS`) as rl-zoo3 runs it: PPO on ``n_envs``
single envs (rl-zoo3's ``DummyVecEnv``; ``tailsitter-train`` uses the batched native env instead),
the same steps per update, minibatch size, epochs, learning rate, discount, network and initial
log-std, ``VecNormalize`` on observations and rewards, the same observation entries hidden
(:class:`~tailsitter.scripts.train_envs.SelectObservation`) and training-env options (reward weights).
The actions are the env's ``action_space="normalized"`` (a [-1, 1]² box, 0 = hover thrust, no
torque), which a library's Gaussian policy centred on 0 can learn; PathFollowing's agent acts on a
narrower box (thrust [-4, 8], torque ±8: :class:`~tailsitter.scripts.train_envs.ActionBox`), as
``tailsitter-train`` trains it. ``n_timesteps`` is the config's budget.
"""

from __future__ import annotations

from typing import Any

from tailsitter.scripts.rl_configs import AGENT_CONFIGS, TrainConfig

TASK_AGENTS = ("hover_ppo", "transition_ppo", "recovery_ppo", "path_following_ppo", "landing_ppo")
"""The config of each task that rl-zoo3 gets (one per env id)."""
N_ENVS = 8
"""rl-zoo3's single envs (its DummyVecEnv): PPO's steps per worker are the config's update divided by them."""


def zoo_entry(config: TrainConfig, n_envs: int = N_ENVS) -> dict[str, Any]:
    """One env's rl-zoo3 entry from a :class:`~tailsitter.scripts.rl_configs.TrainConfig` (PPO only)."""
    from tailsitter.scripts.train_envs import with_reward_weights

    if config.algo != "ppo":
        raise ValueError(f"rl-zoo3 entries are written for PPO configs, not {config.algo}")
    hp = dict(config.hyperparams)
    policy_kwargs = hp.pop("policy_kwargs", {})
    update = int(hp.pop("n_steps")) * config.n_envs
    env_kwargs = with_reward_weights(config.env_id, {**config.env_kwargs, **config.train_env_kwargs})
    wrappers: list[Any] = []
    if config.drop_observations:
        wrappers.append({"tailsitter.scripts.train_envs.SelectObservation": {"drop": list(config.drop_observations)}})
    if config.action_bounds is None:
        env_kwargs["action_space"] = "normalized"
    else:
        (t0, q0), (t1, q1) = config.action_bounds
        wrappers.append({"tailsitter.scripts.train_envs.ActionBox": {"low": [t0, q0], "high": [t1, q1]}})
    entry: dict[str, Any] = {
        "n_envs": n_envs,
        "n_timesteps": float(config.total_timesteps),
        "policy": "MlpPolicy",
        "n_steps": -(-update // n_envs),
        "normalize": {"norm_obs": config.norm_obs, "norm_reward": config.norm_reward, "clip_obs": config.clip_obs},
        "env_kwargs": env_kwargs,
        **hp,
        # rl-zoo3 evaluates policy_kwargs given as text: dict(net_arch=..., log_std_init=...)
        "policy_kwargs": "dict(" + ", ".join(f"{k}={v!r}" for k, v in policy_kwargs.items()) + ")",
    }
    if wrappers:
        entry["env_wrapper"] = wrappers
    return entry


hyperparams: dict[str, dict[str, Any]] = {AGENT_CONFIGS[name].env_id: zoo_entry(AGENT_CONFIGS[name])
                                          for name in TASK_AGENTS}
"""rl-zoo3's hyper-parameters by env id (the name rl-zoo3 looks up)."""
