"""A trained stable-baselines3 agent behind the project's :class:`~.base.Policy` interface.

A saved agent is a directory (written by ``tailsitter-train``) of data files that cannot run code
when read (:mod:`.agent_format`)::

    meta.json           algorithm, env id and kwargs, dropped observation entries, training record
    policy.json         the SB3 policy's class, constructor arguments and spaces
    policy.safetensors  its network weights
    vecnormalize.json   VecNormalize statistics (absent if trained without normalisation)

The agent was trained on ``RescaleAction(env, -1, 1)`` with the observation entries named in
``drop_observations`` removed and normalised by VecNormalize. :class:`SB3Policy` takes the env's
raw observation and returns the action in the env's PHYSICAL units ``[thrust (N), torque (N·m)]``
by applying exactly those steps: select -> normalise -> the policy's ``predict`` -> clip to [-1, 1]
-> Gymnasium's own inverse rescaling (:func:`gymnasium.wrappers.utils.rescale_box`).

Agents saved by SB3 itself (``model.zip``, ``vecnormalize.pkl``: pickles, whose unpickling runs
any code their author put in them) load only with ``trust_code=True`` (``--trust-agent-code`` on
the command lines); without it they are refused before any byte of them is unpickled.
``python -m tailsitter.scripts.convert_agent`` turns a trusted one into data files.

Loading checks every file and names the one that is missing, truncated or does not fit
(:class:`AgentLoadError`, a ``ValueError``), and refuses an env of another task, airframe or
control period than the agent was trained on. The agents shipped in ``tailsitter/models/``
(package data) are found by name (``"hover_ppo"``) from any working directory:
:func:`shipped_agents`, :func:`agent_directory`. A bare name is only ever a shipped agent; a
folder of your own is given as a path (``./hover_ppo``, ``runs/hover/final``, or a ``Path``).
"""

from __future__ import annotations

import json
import math
import os
import pickle
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from tailsitter.controllers.agent_format import (
    NORMALIZER_FILE,
    POLICY_SPEC_FILE,
    WEIGHTS_FILE,
    AgentFormatError,
    load_normalizer,
    load_policy,
)
from tailsitter.controllers.base import Policy

MODEL_FILE = "model.zip"
"""A pickled SB3 model (loaded only with ``trust_code=True``)."""
VECNORMALIZE_FILE = "vecnormalize.pkl"
"""Pickled VecNormalize statistics (loaded only with ``trust_code=True``)."""
META_FILE = "meta.json"
AGENT_FILES = (META_FILE, POLICY_SPEC_FILE, WEIGHTS_FILE, NORMALIZER_FILE)
"""The files of a saved agent (:data:`NORMALIZER_FILE` absent without normalisation)."""
PICKLED_FILES = (MODEL_FILE, VECNORMALIZE_FILE)
ALGORITHMS = ("ppo", "sac", "td3", "a2c", "ddpg")
TRUST_ADVICE = ("unpickling runs any code the file carries: load it only if you trust who made it, with "
                "trust_code=True (--trust-agent-code on the command line), or convert it once with "
                "python -m tailsitter.scripts.convert_agent")


TORCH_THREADS_ENV = "TAILSITTER_TORCH_THREADS"
"""Environment variable: torch's intra-op threads while agents fly (default 1; 0 leaves torch's own
setting). ``--torch-threads`` of ``tailsitter-benchmark`` and ``tailsitter-record`` sets it."""


def use_torch_threads(threads: int | None = None) -> int:
    """Set torch's intra-op threads for running agents: ``threads``, else :data:`TORCH_THREADS_ENV`,
    else 1 (0: leave torch as it is). Returns the number torch then uses.

    One thread is the default wherever the package runs a policy (the loader calls this): an
    agent's network is small (2 x 64), and on a loaded 2-core machine a batched predict of 50
    aircraft took 160 ms on torch's default 2 threads against 8 ms on one (issue 21)."""
    import torch

    if threads is None:
        text = os.environ.get(TORCH_THREADS_ENV, "").strip()
        try:
            threads = int(text) if text else 1
        except ValueError:
            raise ValueError(f"{TORCH_THREADS_ENV} must be an integer >= 0, got {text!r}") from None
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 0:
        raise ValueError(f"torch threads must be an integer >= 0 (0: torch's own setting), got {threads!r}")
    if threads and torch.get_num_threads() != threads:
        torch.set_num_threads(threads)
    return torch.get_num_threads()


class AgentLoadError(ValueError):
    """A saved agent that cannot be used; the message starts with the file at fault."""

    def __init__(self, path: str | Path, problem: str):
        super().__init__(f"{path}: {problem}")
        self.path = Path(path)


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


def shipped_agents() -> dict[str, Path]:
    """The agents shipped with the package (``tailsitter/models/<name>/``), by name."""
    import importlib.resources

    root = Path(str(importlib.resources.files("tailsitter") / "models"))
    if not root.is_dir():
        return {}
    return {p.name: p for p in sorted(root.iterdir()) if (p / META_FILE).is_file()}


def is_agent_path(name_or_path: str | Path) -> bool:
    """Whether the argument is a path rather than a name: a ``Path``, or text with a path separator
    (``./hover_ppo``, ``runs/hover/final``, ``/abs/agent``, ``~/agent``)."""
    if isinstance(name_or_path, Path):
        return True
    text = str(name_or_path)
    return "/" in text or os.sep in text or (os.altsep is not None and os.altsep in text) or text.startswith("~")


def agent_directory(name_or_path: str | Path) -> Path:
    """The folder of a saved agent: a shipped agent's for a bare name (never a folder of the
    working directory that happens to have that name), else the path given (a folder, or the
    folder of a ``model.zip``). Raises :class:`AgentLoadError`."""
    shipped = shipped_agents()
    if not is_agent_path(name_or_path):
        text = str(name_or_path)
        if text in shipped:
            return shipped[text]
        hint = f"; a folder of your own is given as a path: ./{text}" if Path(text).exists() else ""
        raise AgentLoadError(Path(text), "not a shipped agent (shipped: " + (", ".join(shipped) or "none")
                             + f"){hint}")
    path = Path(name_or_path).expanduser()
    if path.is_dir():
        return path
    if path.is_file():
        if path.name != MODEL_FILE:
            raise AgentLoadError(path, f"expected an agent folder or its {MODEL_FILE} (written by tailsitter-train)")
        return path.parent
    raise AgentLoadError(path, "no such agent folder or file; shipped agents: " + (", ".join(shipped) or "none"))


def _read_meta(directory: Path) -> dict[str, Any]:
    """``meta.json``, checked: the keys a loader needs, with the right types."""
    path = directory / META_FILE
    if not path.is_file():
        raise AgentLoadError(path, "missing: a saved agent needs its meta.json (written by tailsitter-train)")
    try:
        meta = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise AgentLoadError(path, f"not readable JSON ({error})") from None
    if not isinstance(meta, dict):
        raise AgentLoadError(path, f"expected a JSON object, got {type(meta).__name__}")

    def need(key: str, ok: bool, expected: str) -> None:
        if not ok:
            raise AgentLoadError(path, f"'{key}' must be {expected}, got {meta.get(key)!r}")

    from tailsitter.envs import ENV_TASKS

    need("algo", meta.get("algo") in ALGORITHMS, f"one of {ALGORITHMS}")
    need("env_id", meta.get("env_id") in ENV_TASKS, f"one of {tuple(ENV_TASKS)}")
    need("env_kwargs", isinstance(meta.get("env_kwargs", {}), dict), "an object")
    need("airframe", isinstance(meta.get("airframe"), str), "the airframe's name")
    names = meta.get("observation_names")
    need("observation_names", isinstance(names, list) and all(isinstance(n, str) for n in names) and names,
         "a list of observation names")
    drop = meta.get("drop_observations", [])
    need("drop_observations", isinstance(drop, list) and set(drop) <= set(names), "a list of observation names")
    bounds = meta.get("action_bounds")
    try:
        ok = (np.asarray(bounds, dtype=np.float64).shape == (2, 2) and np.all(np.isfinite(bounds))
              and not any(isinstance(v, bool) for row in bounds for v in row))
    except (TypeError, ValueError):
        ok = False
    need("action_bounds", bool(ok), "[[thrust_min, torque_min], [thrust_max, torque_max]]")
    dt = meta.get("control_dt")
    need("control_dt", dt is None or (isinstance(dt, (int, float)) and not isinstance(dt, bool)
                                      and math.isfinite(dt) and dt > 0), "a positive number of seconds")
    return meta


def _trained_control_dt(meta: dict[str, Any]) -> float:
    """The agent's control period [s]: ``meta["control_dt"]``, or (agents saved before it was
    recorded) that of the env made as training made it, ``gym.make(env_id, **env_kwargs)``."""
    if meta.get("control_dt") is not None:
        return float(meta["control_dt"])
    import gymnasium as gym

    probe = gym.make(meta["env_id"], **meta.get("env_kwargs", {}))
    try:
        return float(probe.unwrapped.dt)
    finally:
        probe.close()


def _algorithm_class(name: str):
    import stable_baselines3 as sb3

    return {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3, "a2c": sb3.A2C, "ddpg": sb3.DDPG}[name]


def agent_format(directory: Path) -> str:
    """``"data"`` (policy.json + policy.safetensors), ``"pickle"`` (an SB3 model.zip only) or
    ``"none"``."""
    if (directory / WEIGHTS_FILE).exists() or (directory / POLICY_SPEC_FILE).exists():
        return "data"
    return "pickle" if (directory / MODEL_FILE).exists() else "none"


def load_agent_files(name_or_path: str | Path, trust_code: bool = False) -> tuple[Any, Any, dict[str, Any], Path]:
    """(SB3 policy, observation normaliser or None, meta, folder) of a saved agent, every file
    checked against the others (no env needed). Raises :class:`AgentLoadError` naming the bad file.

    ``trust_code``: also load an agent saved as SB3 pickles (``model.zip``, ``vecnormalize.pkl``),
    which runs any code they carry; without it such an agent is refused before it is read.
    Torch is set to run agents on one thread (:func:`use_torch_threads`: ``TAILSITTER_TORCH_THREADS``
    says otherwise).
    """
    directory = agent_directory(name_or_path)
    use_torch_threads()
    kind = agent_format(directory)
    if kind == "none" and not (directory / META_FILE).exists():
        raise AgentLoadError(directory, f"not a saved agent: no {META_FILE}, {POLICY_SPEC_FILE} or {WEIGHTS_FILE} "
                                        "(an agent folder is written by tailsitter-train)")
    if kind == "pickle" and not trust_code:
        raise AgentLoadError(directory / MODEL_FILE, f"a pickled stable-baselines3 model; {TRUST_ADVICE}")
    meta = _read_meta(directory)
    n_seen = len(meta["observation_names"]) - len(set(meta.get("drop_observations", [])))
    config = meta.get("config", {}) if isinstance(meta.get("config"), dict) else {}
    if kind == "pickle":
        policy, normalizer = _load_pickled(directory, meta, n_seen)
    else:
        for name in (POLICY_SPEC_FILE, WEIGHTS_FILE):
            if not (directory / name).is_file():
                raise AgentLoadError(directory / name, f"missing: a saved agent needs {POLICY_SPEC_FILE} and "
                                                       f"{WEIGHTS_FILE}")
        try:
            policy = load_policy(directory, meta["algo"])
        except AgentFormatError as error:
            raise AgentLoadError(getattr(error, "file", directory / POLICY_SPEC_FILE), str(error)) from None
        normalizer = None
        stats = directory / NORMALIZER_FILE
        if stats.is_file():
            try:
                normalizer = load_normalizer(stats, n_seen)
            except AgentFormatError as error:
                raise AgentLoadError(stats, str(error)) from None
        elif (directory / VECNORMALIZE_FILE).is_file():
            if not trust_code:
                raise AgentLoadError(directory / VECNORMALIZE_FILE, f"pickled VecNormalize statistics; {TRUST_ADVICE}")
            normalizer = _unpickle_normalizer(directory / VECNORMALIZE_FILE, n_seen)
        elif config.get("norm_obs", False):
            raise AgentLoadError(stats, f"missing: the agent was trained with observation normalisation ({META_FILE})")
    model_file = directory / (MODEL_FILE if kind == "pickle" else POLICY_SPEC_FILE)
    if policy.observation_space.shape != (n_seen,):
        raise AgentLoadError(model_file, f"the model takes {policy.observation_space.shape} observations; "
                                         f"{META_FILE} says the agent sees {n_seen}")
    if getattr(policy.action_space, "shape", None) != (2,):
        raise AgentLoadError(model_file, f"the model acts in {policy.action_space}, expected 2 actions")
    return policy, normalizer, meta, directory


def _load_pickled(directory: Path, meta: dict[str, Any], n_seen: int) -> tuple[Any, Any]:
    """(SB3 policy, normaliser) of an agent saved as SB3 pickles: RUNS THE CODE IN THEM (trusted only)."""
    model_path = directory / MODEL_FILE
    if not model_path.is_file():
        raise AgentLoadError(model_path, "missing: a saved agent needs its SB3 model")
    if not zipfile.is_zipfile(model_path):
        raise AgentLoadError(model_path, "not a zip archive (truncated or not an SB3 model)")
    try:
        model = _algorithm_class(meta["algo"]).load(model_path, device="cpu")
    except Exception as error:  # SB3 raises whatever its unpickling meets (AssertionError, KeyError, ...)
        raise AgentLoadError(model_path, f"cannot be loaded as {meta['algo'].upper()} as {META_FILE} says "
                                         f"({type(error).__name__}: {error})") from None
    normalizer = None
    stats = directory / VECNORMALIZE_FILE
    config = meta.get("config", {}) if isinstance(meta.get("config"), dict) else {}
    if stats.is_file():
        normalizer = _unpickle_normalizer(stats, n_seen)
    elif config.get("norm_obs", False):
        raise AgentLoadError(stats, f"missing: the agent was trained with observation normalisation ({META_FILE})")
    return model.policy, normalizer


def _unpickle_normalizer(stats: Path, n_seen: int):
    """A pickled VecNormalize (without its venv), frozen; None if it does not normalise
    observations. RUNS THE CODE IN THE FILE (trusted only)."""
    try:
        with stats.open("rb") as f:
            normalizer = pickle.load(f)  # noqa: S301  (only with trust_code=True)
    except Exception as error:  # truncated or foreign pickles raise many types
        raise AgentLoadError(stats, f"cannot be unpickled ({type(error).__name__}: {error})") from None
    mean = getattr(getattr(normalizer, "obs_rms", None), "mean", None)
    if not hasattr(normalizer, "normalize_obs") or mean is None:
        raise AgentLoadError(stats, f"not VecNormalize statistics (a {type(normalizer).__name__})")
    if normalizer.norm_obs and np.shape(mean) != (n_seen,):
        raise AgentLoadError(stats, f"statistics of {np.shape(mean)} observations; the agent sees {n_seen}")
    normalizer.training = False
    return normalizer if normalizer.norm_obs else None

class SB3Policy(Policy):
    """A loaded SB3 agent acting in physical units. Build it with :func:`load_sb3_policy`.
    :attr:`model` is the SB3 policy (a ``BasePolicy``: ``predict``, ``observation_space``,
    ``action_space``), rebuilt from the agent's data files."""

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

    def predict_batch(self, observations: np.ndarray, deterministic: bool = True) -> np.ndarray:
        """Actions ``(N, 2)`` [thrust N, torque N·m] for observations ``(N, obs)`` in one network call
        (the same transform as :meth:`predict`, row by row)."""
        obs = np.asarray(observations, dtype=np.float64)
        if obs.ndim != 2 or obs.shape[1] != self._n_obs:
            raise ValueError(f"observations must have shape (N, {self._n_obs}), got {obs.shape}")
        if not np.all(np.isfinite(obs)):
            rows = np.flatnonzero(~np.isfinite(obs).all(axis=1)).tolist()
            raise ValueError(f"observations must be finite; rows {rows[:10]} are not")
        agent_obs = obs[:, self._kept]
        if self._normalizer is not None:
            agent_obs = self._normalizer.normalize_obs(agent_obs)
        normalised, _ = self.model.predict(agent_obs.astype(np.float32), deterministic=deterministic)
        normalised = np.clip(np.asarray(normalised, dtype=np.float32).reshape(len(obs), 2), -1.0, 1.0)
        action = np.asarray(self._to_physical(normalised), dtype=np.float64)
        return np.clip(action, self._low, self._high)


def load_sb3_policy(path: str | Path, env, trust_code: bool = False) -> SB3Policy:
    """Load a saved agent (a shipped agent's name, or the path of its folder) to act in ``env``.

    ``env`` is the env the policy will fly (any wrapper of :class:`TailSitterEnv`). It must be of
    the task, airframe (by name; a perturbed copy of it is fine), control period and observation
    layout the agent was trained on. The agent's normalised action is mapped onto the action
    bounds it was trained with (``meta.json``); the env's bounds must contain them.
    ``trust_code=True`` also loads an agent saved as SB3 pickles (``model.zip``,
    ``vecnormalize.pkl``): unpickling runs any code they carry, so only for files you trust.
    Raises :class:`AgentLoadError` (a ``ValueError``) naming the file at fault.
    """
    from tailsitter.envs import ENV_TASKS

    model, normalizer, meta, directory = load_agent_files(path, trust_code=trust_code)
    meta_path = directory / META_FILE
    base = env.unwrapped
    trained_task = ENV_TASKS[meta["env_id"]]
    task = getattr(getattr(base, "task", None), "name", None)
    if task != trained_task:
        raise AgentLoadError(meta_path, f"agent trained for the {trained_task!r} task ({meta['env_id']}); "
                                        f"this env's task is {task!r}")
    airframe = getattr(base.airframe, "name", None)
    if airframe != meta["airframe"]:
        raise AgentLoadError(meta_path, f"agent trained on the {meta['airframe']!r} airframe; this env flies {airframe!r}")
    trained_dt = _trained_control_dt(meta)
    if not math.isclose(float(base.dt), trained_dt, rel_tol=1e-9, abs_tol=0.0):
        raise AgentLoadError(meta_path, f"agent trained at a control period of {trained_dt:g} s; this env steps "
                                        f"every {float(base.dt):g} s (make it with control_dt={trained_dt:g})")
    names = tuple(base.observation_layout.names)
    trained_names = tuple(meta["observation_names"])
    if trained_names != names:
        raise AgentLoadError(meta_path, f"agent trained on the observation {trained_names}; this env gives {names}")
    kept = kept_observation_indices(names, tuple(meta.get("drop_observations", ())))
    # The agent's [-1, 1] maps onto the bounds it was TRAINED with. An env with wider bounds (a
    # stronger actuator) is fine: the agent uses the authority it learned with. Narrower is not.
    import gymnasium as gym

    bounds = meta["action_bounds"]
    low, high = np.asarray(bounds[0], dtype=np.float32), np.asarray(bounds[1], dtype=np.float32)
    env_low, env_high = base.action_space.low, base.action_space.high
    if np.any(low < env_low - 1e-6 * np.abs(env_low)) or np.any(high > env_high + 1e-6 * np.abs(env_high)):
        raise AgentLoadError(meta_path, f"agent trained with action bounds {bounds}, wider than the env's "
                                        f"{env_low.tolist()}, {env_high.tolist()}")
    action_space = gym.spaces.Box(low, high, dtype=np.float32)
    meta = {**meta, "narrower_than_env": bool(np.any(low > env_low) or np.any(high < env_high)),
            "name": meta.get("name", directory.name), "path": str(directory)}
    return SB3Policy(model, normalizer, kept, action_space, meta, len(names))

