"""A Gymnasium 1.x ``VectorEnv`` as a stable-baselines3 ``VecEnv`` (:class:`SB3VecEnv`), and two
batched vector wrappers for training through it (:class:`KeepObservationEntries`,
:class:`RescaleVectorAction`).

SB3's contract is SAME-step autoreset: when sub-env ``i`` ends at a step, ``obs[i]`` is already its
reset observation, ``dones[i]`` is True, ``infos[i]["terminal_observation"]`` is the observation
the episode ended on and ``infos[i]["TimeLimit.truncated"]`` is ``truncated and not terminated``;
``infos`` is a list of ``num_envs`` dicts (the ended step's info for an ended sub-env; its reset
info goes to ``reset_infos[i]``, as in SB3's ``DummyVecEnv``). :class:`SB3VecEnv` delivers it for
each of Gymnasium's autoreset modes (``env.metadata["autoreset_mode"]``):

* ``SameStep``: the env already reset the sub-env; the final observation and info are taken from
  ``info["final_obs"]`` and ``info["final_info"]``.
* ``NextStep`` (Gymnasium's default) and ``Disabled``: the ended sub-envs are reset at once with
  ``env.reset(options={"reset_mask": dones})`` (Gymnasium 1.x's ``SyncVectorEnv``,
  ``AsyncVectorEnv`` and :class:`tailsitter.envs.vector_env.TailSitterVectorEnv` accept it), so the
  env's own next-step reset never happens. Their next episodes are those the autoreset would have
  started (same generators, no new seed).

Rewards are returned as float32 and dones as bool, as ``DummyVecEnv`` does. Episode statistics:
wrap the adapter in SB3's ``VecMonitor`` (``info["episode"]`` at each episode's end; ``EvalCallback``
and ``evaluate_policy`` use it); ``VecNormalize`` works on top. Time spent in the env's ``step``
(and partial resets) is accumulated in :attr:`SB3VecEnv.env_seconds` [s], and the conversion of
``info`` to SB3's list in :attr:`SB3VecEnv.info_seconds` [s].

A native vector env has no per-sub-env Python objects: ``get_attr`` returns the vector env's
attribute for every index, ``set_attr`` sets it for all sub-envs at once, and ``env_method`` raises
``NotImplementedError`` (call the method on :attr:`SB3VecEnv.vector_env`); over a ``SyncVectorEnv``
they reach the sub-envs. ``env_is_wrapped`` is False for a native env's sub-envs (no ``gym.Wrapper``
around them: use ``VecMonitor`` rather than ``Monitor``).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from gymnasium.vector.vector_env import VectorActionWrapper, VectorObservationWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvObs, VecEnvStepReturn

_FINAL_KEYS = ("final_obs", "_final_obs", "final_info", "_final_info")


def info_to_list(info: dict[str, Any], num_envs: int) -> list[dict[str, Any]]:
    """Gymnasium's vector ``info`` (a dict of arrays, with ``_key`` masks; nested dicts allowed) as
    ``num_envs`` dicts: sub-env ``i`` gets ``key`` where ``info["_key"][i]`` is True (every sub-env
    where a key has no mask). Entries of 1-D numeric arrays become Python scalars (as the single
    env's info has them), rows of other arrays numpy arrays."""
    keys: list[str] = []
    columns: list[Sequence[Any]] = []
    partial: list[tuple[str, Sequence[Any], np.ndarray]] = []
    for key, value in info.items():
        if key.startswith("_"):
            continue
        if isinstance(value, dict):
            rows: Sequence[Any] = info_to_list(value, num_envs)
        elif isinstance(value, np.ndarray):
            rows = value.tolist() if value.ndim == 1 and value.dtype != object else list(value)
        else:
            rows = list(value)
        if len(rows) != num_envs:
            raise ValueError(f"info[{key!r}] has {len(rows)} entries; expected one per sub-env ({num_envs})")
        mask = info.get("_" + key)
        if mask is not None:
            mask = np.asarray(mask, dtype=bool)
        if mask is None or mask.all():
            keys.append(key)
            columns.append(rows)
        elif mask.any():
            partial.append((key, rows, np.flatnonzero(mask)))
    out = [dict(zip(keys, values)) for values in zip(*columns)] if columns else [{} for _ in range(num_envs)]
    for key, rows, ids in partial:
        for i in ids.tolist():
            out[i][key] = rows[i]
    return out


def _chain(env: VectorEnv) -> list[VectorEnv]:
    """``env``, the env it wraps, ..., the unwrapped vector env."""
    chain = [env]
    while hasattr(chain[-1], "env") and isinstance(chain[-1].env, VectorEnv):
        chain.append(chain[-1].env)
    return chain


class SB3VecEnv(VecEnv):
    """stable-baselines3 ``VecEnv`` over a Gymnasium 1.x ``VectorEnv`` (see the module docstring).

    Args:
        env: the vector env (wrappers allowed), with ``single_observation_space`` and
            ``single_action_space``, batched numpy observations and ``metadata["autoreset_mode"]``
            (``NextStep`` when absent, Gymnasium's default).
    """

    def __init__(self, env: VectorEnv):
        if not isinstance(env, VectorEnv):
            raise TypeError(f"SB3VecEnv wraps a gymnasium.vector.VectorEnv, got {type(env).__name__}")
        mode = env.metadata.get("autoreset_mode", AutoresetMode.NEXT_STEP)
        try:
            self.autoreset_mode = AutoresetMode(mode)
        except ValueError:
            raise ValueError(f"unknown autoreset_mode {mode!r} in the env's metadata") from None
        self.vector_env = env
        self.spec = env.spec  # VecMonitor writes its id into the monitor file's header
        n = int(env.num_envs)
        super().__init__(n, env.single_observation_space, env.single_action_space)
        self._actions: np.ndarray | None = None
        self._started = False
        self.env_seconds = 0.0
        self.info_seconds = 0.0
        self.env_steps = 0

    # --- stepping ------------------------------------------------------------------------------------

    def reset(self) -> VecEnvObs:
        """Reset every sub-env, with the seeds of :meth:`seed` (sub-env ``i``: ``seed + i``) and the
        options of ``set_options``, both used once."""
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        options = self._options
        if not any(options):
            shared = None
        elif all(o == options[0] for o in options):
            shared = dict(options[0])
        else:
            raise NotImplementedError("a Gymnasium VectorEnv takes one options dict for all sub-envs; "
                                      "set_options() was given different options per sub-env")
        obs, info = self.vector_env.reset(seed=seeds, options=shared)
        self.reset_infos = info_to_list(info, self.num_envs)
        self._reset_seeds()
        self._reset_options()
        self._started = True
        return np.array(obs)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> VecEnvStepReturn:
        if not self._started:
            raise RuntimeError("call reset() before step()")
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async(actions)")
        actions, self._actions = self._actions, None
        start = time.perf_counter()
        obs, rewards, terminated, truncated, info = self.vector_env.step(actions)
        obs = np.array(obs)
        terminated, truncated = np.asarray(terminated, dtype=bool), np.asarray(truncated, dtype=bool)
        dones = terminated | truncated
        ended = np.flatnonzero(dones)
        final_obs, reset_info = None, None
        if len(ended) and self.autoreset_mode == AutoresetMode.SAME_STEP:
            if "final_obs" not in info or "final_info" not in info:
                raise RuntimeError("a SameStep vector env must report info['final_obs'] and info['final_info'] "
                                   "for the sub-envs that ended")
            final_obs = info["final_obs"]
        elif len(ended):  # NextStep / Disabled: reset them now, as SB3 expects
            final_obs = obs.copy()
            reset_obs, reset_info = self.vector_env.reset(options={"reset_mask": dones.copy()})
            obs[ended] = np.asarray(reset_obs)[ended]
        middle = time.perf_counter()
        infos = self._infos(info, ended, reset_info)
        for i in ended.tolist():
            infos[i]["terminal_observation"] = np.array(final_obs[i])
        for entry, trunc, term in zip(infos, truncated.tolist(), terminated.tolist()):
            entry["TimeLimit.truncated"] = trunc and not term
        end = time.perf_counter()
        self.env_seconds += middle - start
        self.info_seconds += end - middle
        self.env_steps += 1
        return obs, np.asarray(rewards, dtype=np.float32), dones, infos

    def _infos(self, info: dict, ended: np.ndarray, reset_info: dict | None) -> list[dict[str, Any]]:
        """The step's info per sub-env (the ended step's for ended ones); their reset info into
        :attr:`reset_infos`."""
        n = self.num_envs
        if not len(ended):
            return info_to_list(info, n)
        if reset_info is not None:  # NextStep / Disabled: the step's info is the ended step's
            resets = info_to_list(reset_info, n)
            for i in ended.tolist():
                self.reset_infos[i] = resets[i]
            return info_to_list(info, n)
        infos = info_to_list({k: v for k, v in info.items() if k not in _FINAL_KEYS}, n)
        finals = info_to_list(info["final_info"], n)
        for i in ended.tolist():
            self.reset_infos[i] = infos[i]
            infos[i] = finals[i]
        return infos

    def close(self) -> None:
        self.vector_env.close()

    # --- attributes and methods ----------------------------------------------------------------------

    def _sub_envs(self) -> list[gym.Env] | None:
        """The sub-env objects of a ``SyncVectorEnv`` underneath (``None`` for a native vector env)."""
        envs = getattr(self.vector_env.unwrapped, "envs", None)
        return list(envs) if isinstance(envs, (list, tuple)) and len(envs) == self.num_envs else None

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The attribute of each indexed sub-env; for a native vector env, the vector env's (the
        outermost wrapper that has it), the same value for every index."""
        ids = list(self._get_indices(indices))
        envs = self._sub_envs()
        if envs is not None:
            return [envs[i].get_wrapper_attr(attr_name) for i in ids]
        for level in _chain(self.vector_env):
            if hasattr(level, attr_name):
                value = getattr(level, attr_name)
                return [value for _ in ids]
        raise AttributeError(f"{type(self.vector_env).__name__} and the envs it wraps have no attribute {attr_name!r}")

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set the attribute of the indexed sub-envs; on a native vector env only for all of them
        at once (on the unwrapped vector env)."""
        ids = list(self._get_indices(indices))
        envs = self._sub_envs()
        if envs is not None:
            for i in ids:
                setattr(envs[i], attr_name, value)
            return
        if sorted(ids) != list(range(self.num_envs)):
            raise NotImplementedError(f"{type(self.vector_env.unwrapped).__name__} is one object for all "
                                      f"{self.num_envs} sub-envs: set_attr({attr_name!r}) cannot set it for "
                                      f"sub-envs {ids} only")
        setattr(self.vector_env.unwrapped, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> list[Any]:
        """Call a method of each indexed sub-env (``SyncVectorEnv`` only; a native vector env has no
        sub-env objects: call ``adapter.vector_env.<method>`` for all sub-envs at once)."""
        envs = self._sub_envs()
        if envs is None:
            raise NotImplementedError(f"{type(self.vector_env.unwrapped).__name__} steps its {self.num_envs} "
                                      f"sub-envs as one object; env_method({method_name!r}) has no sub-env to "
                                      f"call: use SB3VecEnv.vector_env.{method_name}(...) for all of them")
        return [envs[i].get_wrapper_attr(method_name)(*method_args, **method_kwargs)
                for i in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        """Whether each indexed sub-env is wrapped in ``wrapper_class`` (always False for a native
        vector env: its sub-envs have no ``gym.Wrapper``; vector wrappers are not ``gym.Wrapper``)."""
        from stable_baselines3.common.env_util import is_wrapped

        envs = self._sub_envs()
        ids = list(self._get_indices(indices))
        if envs is None:
            return [False for _ in ids]
        return [is_wrapped(envs[i], wrapper_class) for i in ids]

    def get_images(self) -> Sequence[np.ndarray | None]:
        """The frames the vector env renders: one per sub-env for a ``SyncVectorEnv``, the one
        sub-env a native vector env draws (``render_env``) otherwise."""
        if self.render_mode != "rgb_array":
            raise ValueError(f"get_images() needs render_mode='rgb_array'; the env's is {self.render_mode!r}")
        frames = self.vector_env.render()
        if frames is None:
            return [None for _ in range(self.num_envs)]
        if isinstance(frames, np.ndarray) and frames.ndim == 3:
            return [frames]
        return list(frames)


class KeepObservationEntries(VectorObservationWrapper):
    """Batched observations reduced to the entries ``kept`` (column indices), as
    ``observation[kept]`` does to one env's observation (the same numbers, bit for bit)."""

    def __init__(self, env: VectorEnv, kept: Sequence[int] | np.ndarray):
        super().__init__(env)
        space = env.single_observation_space
        if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
            raise TypeError(f"KeepObservationEntries needs a 1-D Box observation space, got {space}")
        self.kept = np.asarray(kept, dtype=np.intp)
        if self.kept.ndim != 1 or np.any(self.kept < 0) or np.any(self.kept >= space.shape[0]):
            raise ValueError(f"kept must be indices in [0, {space.shape[0]}), got {list(kept)}")
        self.single_observation_space = gym.spaces.Box(space.low[self.kept], space.high[self.kept],
                                                       dtype=space.dtype)
        self.observation_space = batch_space(self.single_observation_space, env.num_envs)

    def observations(self, observations: np.ndarray) -> np.ndarray:
        return observations[:, self.kept]


class RescaleVectorAction(VectorActionWrapper):
    """Actions in ``[min_action, max_action]`` mapped affinely onto the env's Box bounds (or onto
    ``onto``, a box inside them: the agent's action bounds), the whole batch at once, by the same
    function as ``gymnasium.wrappers.RescaleAction`` applies to one action
    (:func:`gymnasium.wrappers.utils.rescale_box`; elementwise, so each row is bit for bit the
    single wrapper's). Gymnasium's ``wrappers.vector.RescaleAction`` loops over the rows."""

    def __init__(self, env: VectorEnv, min_action: float | np.floating, max_action: float | np.floating,
                 onto: gym.spaces.Box | None = None):
        from gymnasium.wrappers.utils import rescale_box

        super().__init__(env)
        space = env.single_action_space if onto is None else onto
        if not isinstance(space, gym.spaces.Box):
            raise TypeError(f"RescaleVectorAction needs a Box action space, got {space}")
        self.single_action_space, _, self._backward = rescale_box(space, min_action, max_action)
        self.action_space = batch_space(self.single_action_space, env.num_envs)

    def actions(self, actions: np.ndarray) -> np.ndarray:
        return self._backward(np.asarray(actions))
