"""Many aircraft straight into stable-baselines3: :func:`make_vec_env`.

``tailsitter.sb3.make_vec_env("TailSitter/Hover-v0", n_envs=64)`` is the native vector env
(``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``: N aircraft stepped as one
MuJoCo batch) behind SB3's ``VecEnv`` interface
(:class:`~tailsitter.controllers.sb3_vec_env.SB3VecEnv`, SAME-step autoreset with
``info["terminal_observation"]``) and SB3's ``VecMonitor`` (episode returns and lengths in
``info["episode"]``), ready for ``PPO("MlpPolicy", venv)``, ``VecNormalize``, ``EvalCallback``
and ``evaluate_policy``. Sub-env ``i`` is seeded ``seed + i`` at the first ``reset()``, and flies
exactly as ``gymnasium.make(env_id)`` seeded ``seed + i``.

Needs the ``rl`` extra (``pip install 'tailsitter[rl]'``: stable-baselines3 and a CPU torch).
"""

from __future__ import annotations

from typing import Any

try:
    from stable_baselines3.common.vec_env import VecEnv, VecMonitor
except ImportError as e:  # pragma: no cover - exercised without the rl extra
    raise ImportError("tailsitter.sb3 needs stable-baselines3, which the rl extra installs: "
                      "pip install 'tailsitter[rl]'") from e

import gymnasium as gym

import tailsitter  # noqa: F401  (registers the TailSitter/* ids)
from tailsitter.controllers.sb3_vec_env import SB3VecEnv

__all__ = ["SB3VecEnv", "make_vec_env", "wrap_vector_env"]


def wrap_vector_env(vector_env: gym.vector.VectorEnv, seed: int | None = None, monitor: bool = True,
                    monitor_file: str | None = None, info_keywords: tuple[str, ...] = ("is_success",)) -> VecEnv:
    """A Gymnasium ``VectorEnv`` (e.g. ``gymnasium.make_vec(id, num_envs=N,
    vectorization_mode="vector_entry_point")``, vector wrappers allowed) as an SB3 ``VecEnv``.

    Args:
        vector_env: the vector env.
        seed: sub-env ``i`` is seeded ``seed + i`` at the first ``reset()`` (None: unseeded).
        monitor: wrap in SB3's ``VecMonitor`` (episode statistics in ``info["episode"]``).
        monitor_file: the ``VecMonitor``'s CSV file (None: none).
        info_keywords: ``info`` entries the monitor records with each episode.
    """
    venv: VecEnv = SB3VecEnv(vector_env)
    if monitor:
        venv = VecMonitor(venv, monitor_file, info_keywords=info_keywords)
    elif monitor_file is not None:
        raise ValueError("monitor_file needs monitor=True")
    if seed is not None:
        venv.seed(seed)
    return venv


def make_vec_env(env_id: str, n_envs: int = 1, seed: int | None = None, env_kwargs: dict[str, Any] | None = None,
                 monitor: bool = True, monitor_file: str | None = None,
                 info_keywords: tuple[str, ...] = ("is_success",)) -> VecEnv:
    """``n_envs`` aircraft of ``env_id`` as one SB3 ``VecEnv`` over the native vector env.

    Named and ordered as SB3's own ``make_vec_env``. Example::

        from stable_baselines3 import PPO
        from tailsitter.sb3 import make_vec_env

        venv = make_vec_env("TailSitter/Hover-v0", n_envs=64, seed=0,
                            env_kwargs={"action_space": "normalized"})
        model = PPO("MlpPolicy", venv, n_steps=128).learn(8192)

    Args:
        env_id: a registered id (``"TailSitter/Hover-v0"``, or ``"my_module:MyLab/Climb-v0"``,
            Gymnasium's form that imports the module first).
        n_envs: number of aircraft (>= 1).
        seed: sub-env ``i`` is seeded ``seed + i`` at the first ``reset()`` (None: unseeded).
        env_kwargs: the env's keyword arguments (every id's: ``airframe``, ``wind``,
            ``action_space="normalized"`` for a [-1, 1]² action box, ``randomization``, ...).
        monitor, monitor_file, info_keywords: see :func:`wrap_vector_env`.

    Raises:
        ValueError: ``n_envs`` below 1; TypeError: ``n_envs`` not an integer or ``env_kwargs``
            not a dict; the env's own errors for its arguments.
    """
    if isinstance(n_envs, bool) or not isinstance(n_envs, int):
        raise TypeError(f"n_envs must be an integer >= 1, got {n_envs!r}")
    if n_envs < 1:
        raise ValueError(f"n_envs must be >= 1, got {n_envs}")
    if env_kwargs is not None and not isinstance(env_kwargs, dict):
        raise TypeError(f"env_kwargs must be a dict of the env's keyword arguments, got {env_kwargs!r}")
    vector = gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point", **(env_kwargs or {}))
    return wrap_vector_env(vector, seed=seed, monitor=monitor, monitor_file=monitor_file, info_keywords=info_keywords)
