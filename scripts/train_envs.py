"""The envs an agent trains on, as ``tailsitter-train`` builds them (:func:`make_vec_env`).

Every path shows the agent the same thing: the observation without the entries the config drops
(selected by layout name, :func:`tailsitter.controllers.sb3_policy.kept_observation_indices`) and
actions in [-1, 1], mapped onto ``[thrust (N), torque (N·m)]`` by Gymnasium's ``rescale_box``,
the map :mod:`tailsitter.controllers.sb3_policy` inverts when an agent flies. So an agent trained
on either path loads and flies single envs the same way. The box [-1, 1]² is mapped onto is the
agent's action bounds (:func:`agent_action_space`: the config's ``action_bounds``, else the env's),
which ``meta.json`` records.

* ``native`` (default): ``gymnasium.make_vec(env_id, num_envs=N,
  vectorization_mode="vector_entry_point")`` -> :class:`~tailsitter.controllers.sb3_vec_env.KeepObservationEntries`
  -> :class:`~tailsitter.controllers.sb3_vec_env.RescaleVectorAction` ->
  :class:`~tailsitter.controllers.sb3_vec_env.SB3VecEnv` -> SB3's ``VecMonitor`` (one
  ``vector.monitor.csv``).
* ``dummy`` / ``subproc``: per worker ``gymnasium.make`` -> :class:`SelectObservation` ->
  ``RescaleAction(-1, 1)`` -> ``Monitor`` (``worker<i>.monitor.csv``), in SB3's ``DummyVecEnv`` or
  ``SubprocVecEnv``.

No ``ClipAction``: its action space is unbounded, which would hide the [-1, 1] bounds from SB3
(PPO clips to them, SAC/TD3 squash); the env clips anything outside its bounds itself.
Worker/sub-env ``i`` is seeded ``seed + i``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from tailsitter.controllers.sb3_policy import kept_observation_indices
from tailsitter.scripts.rl_configs import TrainConfig

INFO_KEYWORDS = ("is_success",)
"""Info entries written with each episode in the monitor files."""


class SelectObservation(gym.ObservationWrapper):
    """Keep the observation entries an agent sees (all but ``drop``, by layout name)."""

    def __init__(self, env: gym.Env, drop: tuple[str, ...]):
        super().__init__(env)
        self.kept = kept_observation_indices(tuple(env.unwrapped.observation_layout.names), drop)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(len(self.kept),), dtype=np.float64)

    def observation(self, observation):
        return observation[self.kept]


def agent_action_space(config: TrainConfig, env_space: gym.spaces.Box) -> gym.spaces.Box:
    """The box the agent's [-1, 1]² is mapped onto [N, N·m]: the config's ``action_bounds``, which
    must lie inside the env's ``env_space`` (``ValueError`` otherwise), or ``env_space`` itself."""
    if config.action_bounds is None:
        return env_space
    low, high = (np.asarray(b, dtype=np.float32) for b in config.action_bounds)
    if np.any(low < env_space.low) or np.any(high > env_space.high):
        raise ValueError(f"action bounds {[low.tolist(), high.tolist()]} [thrust (N), torque (N·m)] reach outside "
                         f"the env's {[env_space.low.tolist(), env_space.high.tolist()]}")
    return gym.spaces.Box(low, high, dtype=env_space.dtype)


class NarrowAction(gym.ActionWrapper):
    """The env with a narrower action box (actions pass through unchanged): what
    ``RescaleAction`` then maps [-1, 1] onto."""

    def __init__(self, env: gym.Env, space: gym.spaces.Box):
        super().__init__(env)
        self.action_space = space

    def action(self, action):
        return action


class ActionBox(gym.Wrapper):
    """The env's physical action box narrowed to ``[low, high]`` ([thrust N, torque N·m]) and shown
    as [-1, 1]² (affinely onto it: Gymnasium's ``rescale_box``), for a library that explores around
    0 with a unit scale (the rl-zoo3 hyper-parameters of PathFollowing: Hauser's PVTOL hovers at a
    thrust of 1 in bounds of [-40, 120], which ``action_space="normalized"`` keeps)."""

    def __init__(self, env: gym.Env, low, high):
        narrowed = NarrowAction(env, gym.spaces.Box(np.asarray(low, dtype=np.float32), np.asarray(high, dtype=np.float32),
                                                    dtype=np.float32))
        space = agent_action_space(TrainConfig(env.spec.id if env.spec else "", "ppo", 1,
                                               action_bounds=(tuple(low), tuple(high))), env.action_space)
        narrowed.action_space = space
        super().__init__(gym.wrappers.RescaleAction(narrowed, np.float32(-1.0), np.float32(1.0)))


def make_training_env(config: TrainConfig, monitor_file: str | None = None, training: bool = False) -> gym.Env:
    """One worker: the env as the agent sees it (selected observation, actions in [-1, 1]);
    ``training``: with the config's ``train_env_kwargs`` on top of its ``env_kwargs``."""
    from stable_baselines3.common.monitor import Monitor

    env = gym.make(config.env_id, **env_arguments(config, training))
    env = SelectObservation(env, tuple(config.drop_observations))
    space = agent_action_space(config, env.action_space)
    if space is not env.action_space:
        env = NarrowAction(env, space)
    env = gym.wrappers.RescaleAction(env, np.float32(-1.0), np.float32(1.0))
    return Monitor(env, monitor_file, info_keywords=INFO_KEYWORDS)


def env_arguments(config: TrainConfig, training: bool) -> dict[str, Any]:
    """The env arguments of the agent's env (``env_kwargs``), and for ``training`` those of the
    training env (``train_env_kwargs`` on top; a ``weights`` dict made the task's ``RewardWeights``)."""
    return with_reward_weights(config.env_id, {**config.env_kwargs, **(config.train_env_kwargs if training else {})})


def with_reward_weights(env_id: str, kwargs: dict[str, Any]) -> dict[str, Any]:
    """``kwargs`` with a ``weights`` dict (``{'position': 1.0}``: weights of some of the task's
    reward terms, the others the task's own) made the task's
    :class:`~tailsitter.envs.tasks.base.RewardWeights`; other kwargs unchanged."""
    weights = kwargs.get("weights")
    if not isinstance(weights, dict):
        return dict(kwargs)
    import dataclasses

    from tailsitter.envs.tasks import task_class

    default = next(f.default for f in dataclasses.fields(task_class(env_id).config_class) if f.name == "weights")
    known = {f.name for f in dataclasses.fields(default)}
    if set(weights) - known:
        raise ValueError(f"weights: unknown reward terms {sorted(set(weights) - known)}; expected some of {sorted(known)}")
    return {**kwargs, "weights": dataclasses.replace(default, **weights)}


class _EnvFactory:
    """Picklable worker constructor (SubprocVecEnv)."""

    def __init__(self, config: TrainConfig, monitor_file: str | None, training: bool):
        self.config = config
        self.monitor_file = monitor_file
        self.training = training

    def __call__(self):
        import torch

        torch.set_num_threads(1)
        return make_training_env(self.config, self.monitor_file, self.training)


def make_native_vec_env(config: TrainConfig, n_envs: int, monitor_file: str | None = None, training: bool = False,
                        **vector_kwargs: Any):
    """``n_envs`` aircraft of the native vector env as an SB3 ``VecEnv`` (``VecMonitor`` over
    :class:`~tailsitter.controllers.sb3_vec_env.SB3VecEnv`); ``training``: the training env (the
    config's ``train_env_kwargs`` and ``randomization`` applied); ``vector_kwargs`` go to
    ``gymnasium.make_vec`` (``nthread``, ``randomization``)."""
    from stable_baselines3.common.vec_env import VecMonitor

    from tailsitter.controllers.sb3_vec_env import KeepObservationEntries, RescaleVectorAction, SB3VecEnv

    if training and config.randomization:
        vector_kwargs = {"randomization": config.randomization, **vector_kwargs}
    vector = gym.make_vec(config.env_id, num_envs=n_envs, vectorization_mode="vector_entry_point",
                          **env_arguments(config, training), **vector_kwargs)
    kept = kept_observation_indices(tuple(vector.unwrapped.observation_layout.names), tuple(config.drop_observations))
    vector = KeepObservationEntries(vector, kept)
    vector = RescaleVectorAction(vector, np.float32(-1.0), np.float32(1.0),
                                 onto=agent_action_space(config, vector.single_action_space))
    return VecMonitor(SB3VecEnv(vector), monitor_file, info_keywords=INFO_KEYWORDS)


def make_vec_env(config: TrainConfig, seed: int, monitor_dir: Path | None, n_envs: int | None = None,
                 vec_env: str | None = None, training: bool = True, monitor_suffix: str = ""):
    """The (un-normalised) vectorised env of ``config`` (or ``n_envs`` / ``vec_env`` instead of the
    config's), sub-env ``i`` seeded ``seed + i``; monitor files in ``monitor_dir`` (``None``: none),
    named ``vector<suffix>.monitor.csv`` / ``worker<i><suffix>.monitor.csv``.
    ``training``: the training env (``train_env_kwargs`` and ``randomization`` applied); otherwise
    the agent's own env (evaluation)."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    n = n_envs or config.n_envs
    kind = vec_env or config.vec_env
    if kind == "native":
        venv = make_native_vec_env(config, n, str(monitor_dir / f"vector{monitor_suffix}") if monitor_dir is not None else None,
                                   training=training)
    else:
        factories = [_EnvFactory(config, str(monitor_dir / f"worker{i}{monitor_suffix}") if monitor_dir is not None else None,
                                 training) for i in range(n)]
        venv = (SubprocVecEnv(factories, start_method="forkserver") if kind == "subproc" and n > 1
                else DummyVecEnv(factories))
    venv.seed(seed)
    return venv


def find_adapter(venv):
    """The :class:`~tailsitter.controllers.sb3_vec_env.SB3VecEnv` under SB3 wrappers (``None`` on
    the dummy/subproc paths)."""
    from tailsitter.controllers.sb3_vec_env import SB3VecEnv

    while venv is not None and not isinstance(venv, SB3VecEnv):
        venv = getattr(venv, "venv", None)
    return venv


def describe_vec_env(venv) -> dict[str, Any]:
    """What a run trained on, for ``meta.json``: the SB3 and Gymnasium wrapper stack, outermost
    first, and for the native env its threads and autoreset handling."""
    stack = []
    level = venv
    while level is not None:
        stack.append(type(level).__name__)
        level = getattr(level, "venv", None)
    adapter = find_adapter(venv)
    record: dict[str, Any] = {"n_envs": int(venv.num_envs)}
    if adapter is not None:
        level = adapter.vector_env
        while True:
            stack.append(type(level).__name__)
            if not isinstance(getattr(level, "env", None), gym.vector.VectorEnv):
                break
            level = level.env
        fleet = getattr(adapter.vector_env.unwrapped, "fleet", None)
        if fleet is not None:
            record.update(nthread=fleet.nthread, simulations=fleet.nsim, aircraft_per_simulation=fleet.per)
        mode = adapter.autoreset_mode.value
        record["autoreset"] = (f"{mode}: " + ("the env resets ended sub-envs in their last step" if mode == "SameStep"
                               else "SB3VecEnv resets ended sub-envs in their last step (reset_mask)"))
    record["stack"] = " > ".join(stack)
    return record
