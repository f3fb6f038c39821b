"""A trained stable-baselines3 agent behind the project's :class:`~.base.Policy` interface.

A saved agent is a directory (written by ``tailsitter-train``)::

    model.zip           the SB3 model (PPO, SAC or TD3)
    vecnormalize.pkl    VecNormalize statistics (absent if trained without observation normalisation)
    meta.json           algorithm, env id and kwargs, dropped observation entries, training record

The agent was trained on ``RescaleAction(env, -1, 1)`` with the observation entries named in
``drop_observations`` removed and normalised by VecNormalize. :class:`SB3Policy` takes the env's
raw observation and returns the action in the env's PHYSICAL units ``[thrust (N), torque (N·m)]``
by applying exactly those steps: select -> normalise -> ``model.predict`` -> clip to [-1, 1] ->
Gymnasium's own inverse rescaling (:func:`gymnasium.wrappers.utils.rescale_box`).
"""

from __future__ import annotations

import json
import pickle
from pathlib import Path
from typing import Any

import numpy as np

from .base import Policy

MODEL_FILE = "model.zip"
VECNORMALIZE_FILE = "vecnormalize.pkl"
META_FILE = "meta.json"


def kept_observation_indices(layout_names: tuple[str, ...], drop: tuple[str, ...] | list[str]) -> np.ndarray:
    """Indices of the observation entries an agent sees: every name of the layout except ``drop``."""
    unknown = sorted(set(drop) - set(layout_names))
    if unknown:
        raise ValueError(f"cannot drop observation entries {unknown}; the layout has {tuple(layout_names)}")
    return np.array([i for i, name in enumerate(layout_names) if name not in set(drop)], dtype=np.intp)


def action_from_normalised(action_space) -> Any:
    """The map [-1, 1]² -> physical action that ``RescaleAction(env, -1, 1)`` applies (same function)."""
    from gymnasium.wrappers.utils import rescale_box

    _, _, backward = rescale_box(action_space, np.float32(-1.0), np.float32(1.0))
    return backward


def _resolve(path: str | Path) -> Path:
    path = Path(path)
    if path.is_file() and path.name.endswith(".zip"):
        path = path.parent
    if not (path / MODEL_FILE).is_file():
        raise ValueError(f"{path} is not a saved agent: expected a directory with {MODEL_FILE} (written by tailsitter-train)")
    return path


def _algorithm_class(name: str):
    import stable_baselines3 as sb3

    classes = {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3, "a2c": sb3.A2C, "ddpg": sb3.DDPG}
    if name not in classes:
        raise ValueError(f"unknown algorithm {name!r} in {META_FILE}; expected one of {sorted(classes)}")
    return classes[name]


class SB3Policy(Policy):
    """A loaded SB3 agent acting in physical units. Build it with :func:`load_sb3_policy`."""

    def __init__(self, model, obs_normalizer, kept: np.ndarray, action_space, meta: dict[str, Any], n_obs: int):
        self.model = model
        self.meta = meta
        self._normalizer = obs_normalizer
        self._kept = kept
        self._n_obs = n_obs
        self._to_physical = action_from_normalised(action_space)
        self._low = np.asarray(action_space.low, dtype=np.float64)
        self._high = np.asarray(action_space.high, dtype=np.float64)
        self.name = meta.get("name", f"{meta.get('algo', 'sb3')}")

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation, dtype=np.float64)
        if obs.shape != (self._n_obs,):
            raise ValueError(f"observation must have shape ({self._n_obs},), got {obs.shape}")
        if not np.all(np.isfinite(obs)):
            raise ValueError(f"observation must be finite, got {obs.tolist()}")
        agent_obs = obs[self._kept]
        if self._normalizer is not None:
            agent_obs = self._normalizer.normalize_obs(agent_obs)
        normalised, _ = self.model.predict(agent_obs.astype(np.float32), deterministic=deterministic)
        normalised = np.clip(np.asarray(normalised, dtype=np.float32).reshape(2), -1.0, 1.0)
        action = np.asarray(self._to_physical(normalised), dtype=np.float64)
        # float32 rounding of the affine map may overshoot a bound by one ulp
        return np.clip(action, self._low, self._high), state


def load_sb3_policy(path: str | Path, env) -> SB3Policy:
    """Load a saved agent (its directory or its ``model.zip``) to act in ``env``.

    ``env`` is the env the policy will fly (any wrapper of :class:`TailSitterEnv`). Its observation
    layout must be the one the agent was trained on. The agent's normalised action is mapped onto
    the action bounds it was trained with (``meta.json``); the env's bounds must contain them.
    """
    directory = _resolve(path)
    meta_path = directory / META_FILE
    meta = json.loads(meta_path.read_text()) if meta_path.is_file() else {}
    algo = meta.get("algo")
    if algo is None:
        raise ValueError(f"{meta_path} is missing or has no 'algo'; cannot tell which SB3 algorithm to load")
    model = _algorithm_class(algo).load(directory / MODEL_FILE, device="cpu")

    base = env.unwrapped
    names = tuple(base.observation_layout.names)
    trained_names = tuple(meta.get("observation_names", names))
    if trained_names != names:
        raise ValueError(f"agent trained on observation {trained_names}, env has {names}")
    kept = kept_observation_indices(names, tuple(meta.get("drop_observations", ())))
    if model.observation_space.shape != (len(kept),):
        raise ValueError(f"agent expects {model.observation_space.shape} observations, the env gives {len(kept)} after selection")
    # The agent's [-1, 1] maps onto the bounds it was TRAINED with. An env with wider bounds (a
    # stronger actuator) is fine: the agent uses the authority it learned with. Narrower is not.
    action_space = base.action_space
    bounds = meta.get("action_bounds")
    if bounds is not None:
        low, high = np.asarray(bounds[0], dtype=np.float32), np.asarray(bounds[1], dtype=np.float32)
        env_low, env_high = base.action_space.low, base.action_space.high
        if np.any(low < env_low - 1e-6 * np.abs(env_low)) or np.any(high > env_high + 1e-6 * np.abs(env_high)):
            raise ValueError(
                f"agent trained with action bounds {bounds}, wider than the env's {env_low.tolist()}, {env_high.tolist()}"
            )
        import gymnasium as gym

        action_space = gym.spaces.Box(low, high, dtype=np.float32)
        meta = {**meta, "narrower_than_env": bool(np.any(low > env_low) or np.any(high < env_high))}

    normalizer = None
    stats = directory / VECNORMALIZE_FILE
    if stats.is_file():
        with stats.open("rb") as f:
            normalizer = pickle.load(f)  # a VecNormalize pickled without its venv
        normalizer.training = False
        if not normalizer.norm_obs:
            normalizer = None
    meta = {**meta, "name": meta.get("name", directory.name)}
    return SB3Policy(model, normalizer, kept, action_space, meta, len(names))
