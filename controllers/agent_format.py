"""A saved agent as data: files that cannot run code when they are read.

A stable-baselines3 ``model.zip`` and a ``vecnormalize.pkl`` are pickles: unpickling one runs
whatever code its author put in it. The agents ``tailsitter-train`` writes and the shipped ones
are instead three data files next to ``meta.json``:

    policy.json          the SB3 policy's class (by name), its constructor arguments (net_arch,
                         activation by name, ...) and its observation and action spaces (Box)
    policy.safetensors   its network weights (the policy's ``state_dict``), safetensors format
    vecnormalize.json    VecNormalize's statistics as numbers (absent without normalisation)

:func:`load_policy` rebuilds the SB3 policy from the first two (names are looked up in fixed
tables: only SB3's MLP policies, torch's activations, SB3's flatten extractor and torch's
optimisers), :func:`load_normalizer` the observation normalisation, which
:class:`ObservationNormalizer` applies exactly as ``VecNormalize.normalize_obs`` does. JSON
numbers are written with Python's shortest round-trip repr, so the statistics come back bit for
bit; infinite bounds are the strings ``"inf"``/``"-inf"``.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

FORMAT = "tailsitter-agent/1"
POLICY_SPEC_FILE = "policy.json"
WEIGHTS_FILE = "policy.safetensors"
NORMALIZER_FILE = "vecnormalize.json"

ACTIVATIONS = ("Tanh", "ReLU", "ELU", "LeakyReLU", "GELU", "SiLU", "Sigmoid", "Softplus", "Identity", "Mish")
"""torch.nn activations a policy.json may name."""
OPTIMIZERS = ("Adam", "AdamW", "SGD", "RMSprop")
"""torch.optim optimisers a policy.json may name (an inference policy never steps it)."""
EXTRACTORS = ("FlattenExtractor",)
"""SB3 feature extractors a policy.json may name."""


class AgentFormatError(ValueError):
    """A data file of an agent that does not describe a policy this module can rebuild."""


# --- spaces -------------------------------------------------------------------------------


def _number(value: float) -> float | str:
    return value if math.isfinite(value) else ("inf" if value > 0 else "-inf" if value < 0 else "nan")


def _from_number(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise AgentFormatError(f"expected a number or 'inf'/'-inf', got {value!r}")
    if isinstance(value, str) and value not in ("inf", "-inf"):
        raise AgentFormatError(f"expected a number or 'inf'/'-inf', got {value!r}")
    return float(value)


def box_to_json(space) -> dict[str, Any]:
    """A gymnasium ``Box`` as JSON: shape, dtype, low, high (flattened)."""
    import gymnasium as gym

    if not isinstance(space, gym.spaces.Box):
        raise AgentFormatError(f"only Box spaces can be saved, got {space}")
    return {"type": "Box", "shape": list(space.shape), "dtype": str(space.dtype),
            "low": [_number(float(v)) for v in space.low.ravel()],
            "high": [_number(float(v)) for v in space.high.ravel()]}


def box_from_json(spec: Any):
    """The ``Box`` of :func:`box_to_json`."""
    import gymnasium as gym

    if not isinstance(spec, dict) or spec.get("type") != "Box":
        raise AgentFormatError(f"expected a Box space ({{'type': 'Box', ...}}), got {spec!r}")
    shape = spec.get("shape")
    if not (isinstance(shape, list) and all(isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in shape)):
        raise AgentFormatError(f"a Box's shape must be a list of sizes, got {shape!r}")
    if spec.get("dtype") not in ("float32", "float64"):
        raise AgentFormatError(f"a Box's dtype must be float32 or float64, got {spec.get('dtype')!r}")
    size = int(np.prod(shape))
    bounds = []
    for key in ("low", "high"):
        values = spec.get(key)
        if not isinstance(values, list) or len(values) != size:
            raise AgentFormatError(f"a Box's {key} must be a list of {size} numbers, got {values!r}")
        bounds.append(np.array([_from_number(v) for v in values], dtype=spec["dtype"]).reshape(shape))
    return gym.spaces.Box(bounds[0], bounds[1], shape=tuple(shape), dtype=spec["dtype"])


# --- the policy ---------------------------------------------------------------------------


def _policy_classes(algo: str) -> dict[str, type]:
    """The SB3 policy classes an agent of ``algo`` may be rebuilt as, by name."""
    import stable_baselines3 as sb3

    algorithm = {"ppo": sb3.PPO, "a2c": sb3.A2C, "sac": sb3.SAC, "td3": sb3.TD3, "ddpg": sb3.DDPG}.get(algo)
    if algorithm is None:
        raise AgentFormatError(f"unknown algorithm {algo!r}")
    mlp = algorithm.policy_aliases["MlpPolicy"]
    return {mlp.__name__: mlp}


def _json_value(key: str, value: Any) -> Any:
    """A policy constructor argument as JSON: classes by name (from the fixed tables), the rest
    plain JSON (numbers, strings, booleans, None, lists, dicts)."""
    import torch

    if isinstance(value, type):
        if issubclass(value, torch.nn.Module) and value.__name__ in ACTIVATIONS and key == "activation_fn":
            return value.__name__
        if key == "optimizer_class" and value.__name__ in OPTIMIZERS:
            return value.__name__
        if key == "features_extractor_class" and value.__name__ in EXTRACTORS:
            return value.__name__
        raise AgentFormatError(f"policy argument {key}={value.__name__} cannot be saved as data "
                               f"(known: {ACTIVATIONS + OPTIMIZERS + EXTRACTORS})")
    json.dumps(value)  # TypeError for anything that is not plain JSON
    return value


def policy_to_json(policy, algo: str) -> dict[str, Any]:
    """What rebuilds ``policy`` (an SB3 ``BasePolicy``): its class name, spaces and constructor
    arguments (``lr_schedule`` left out: an inference policy has no learning rate)."""
    name = type(policy).__name__
    if name not in _policy_classes(algo):
        raise AgentFormatError(f"a {algo.upper()} agent with a {name} cannot be saved as data "
                               f"(known: {sorted(_policy_classes(algo))})")
    params = dict(policy._get_constructor_parameters())
    observation_space, action_space = params.pop("observation_space"), params.pop("action_space")
    params.pop("lr_schedule", None)
    try:
        kwargs = {k: _json_value(k, v) for k, v in params.items()}
    except TypeError as error:
        raise AgentFormatError(f"a policy argument is not plain data: {error}") from None
    return {"format": FORMAT, "algo": algo, "policy_class": name, "observation_space": box_to_json(observation_space),
            "action_space": box_to_json(action_space), "policy_kwargs": kwargs}


def _resolve_kwargs(kwargs: dict[str, Any]) -> dict[str, Any]:
    import torch
    from stable_baselines3.common import torch_layers

    tables = {"activation_fn": (ACTIVATIONS, lambda n: getattr(torch.nn, n)),
              "optimizer_class": (OPTIMIZERS, lambda n: getattr(torch.optim, n)),
              "features_extractor_class": (EXTRACTORS, lambda n: getattr(torch_layers, n))}
    out = dict(kwargs)
    for key, (names, lookup) in tables.items():
        if key in out:
            if out[key] not in names:
                raise AgentFormatError(f"policy_kwargs.{key} must be one of {names}, got {out[key]!r}")
            out[key] = lookup(out[key])
    return out


def save_policy(policy, algo: str, directory: str | Path) -> None:
    """Write :data:`POLICY_SPEC_FILE` and :data:`WEIGHTS_FILE` of an SB3 policy to ``directory``."""
    from safetensors.torch import save_file

    directory = Path(directory)
    spec = policy_to_json(policy, algo)
    state = {k: v.detach().cpu().contiguous() for k, v in policy.state_dict().items()}
    save_file(state, str(directory / WEIGHTS_FILE), metadata={"format": FORMAT, "algo": algo})
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(directory / WEIGHTS_FILE, 0o666 & ~umask)  # safetensors writes 0600; an agent is shared data
    (directory / POLICY_SPEC_FILE).write_text(json.dumps(spec, indent=2))


def read_policy_spec(directory: str | Path) -> dict[str, Any]:
    """``policy.json``, checked (:class:`AgentFormatError` says what is wrong)."""
    path = Path(directory) / POLICY_SPEC_FILE
    try:
        spec = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise AgentFormatError(f"not readable JSON ({error})") from None
    if not isinstance(spec, dict) or spec.get("format") != FORMAT:
        raise AgentFormatError(f"not a {FORMAT} policy description (its 'format' is "
                               f"{spec.get('format') if isinstance(spec, dict) else spec!r})")
    if not isinstance(spec.get("policy_kwargs"), dict):
        raise AgentFormatError("'policy_kwargs' must be an object")
    return spec


def load_policy(directory: str | Path, algo: str):
    """The SB3 policy of ``directory`` (class, spaces and arguments from ``policy.json``, weights
    from ``policy.safetensors``), on the CPU, in evaluation mode. Raises :class:`AgentFormatError`
    (with ``.file``, the file at fault)."""
    from safetensors import SafetensorError
    from safetensors.torch import load_file

    directory = Path(directory)
    try:
        spec = read_policy_spec(directory)
        if spec.get("algo") != algo:
            raise AgentFormatError(f"describes a {spec.get('algo')!r} policy; meta.json says {algo!r}")
        classes = _policy_classes(algo)
        if spec.get("policy_class") not in classes:
            raise AgentFormatError(f"'policy_class' must be one of {sorted(classes)} for {algo.upper()}, "
                                   f"got {spec.get('policy_class')!r}")
        observation_space = box_from_json(spec.get("observation_space"))
        action_space = box_from_json(spec.get("action_space"))
        kwargs = _resolve_kwargs(spec["policy_kwargs"])
        try:
            policy = classes[spec["policy_class"]](observation_space, action_space, lambda _: 0.0, **kwargs)
        except (TypeError, ValueError, AssertionError) as error:
            raise AgentFormatError(f"the policy cannot be built from it ({type(error).__name__}: {error})") from None
    except AgentFormatError as error:
        error.file = directory / POLICY_SPEC_FILE
        raise
    weights = directory / WEIGHTS_FILE
    try:
        state = load_file(str(weights), device="cpu")
        policy.load_state_dict(state, strict=True)
    except (OSError, SafetensorError, RuntimeError, ValueError) as error:
        text = str(error).replace("\n", " ").replace("\t", "")
        failure = AgentFormatError(f"its weights do not fit the policy of {POLICY_SPEC_FILE} "
                                   f"({type(error).__name__}: {text[:400]})")
        failure.file = weights
        raise failure from None
    policy.set_training_mode(False)
    return policy


# --- observation normalisation ------------------------------------------------------------


@dataclass(frozen=True)
class ObservationNormalizer:
    """VecNormalize's observation statistics, frozen: ``clip((obs - mean) / sqrt(var + epsilon),
    -clip_obs, clip_obs)``, the very expression of ``VecNormalize.normalize_obs``."""

    mean: np.ndarray
    var: np.ndarray
    epsilon: float
    clip_obs: float

    def normalize_obs(self, obs: np.ndarray) -> np.ndarray:
        return np.clip((obs - self.mean) / np.sqrt(self.var + self.epsilon), -self.clip_obs, self.clip_obs)


def _floats(values: np.ndarray) -> list[float]:
    return [float(v) for v in np.asarray(values, dtype=np.float64).ravel()]


def normalizer_to_json(vecnorm) -> dict[str, Any]:
    """The statistics of an SB3 ``VecNormalize`` (observation and return) as JSON numbers."""
    out = {"format": FORMAT, "norm_obs": bool(vecnorm.norm_obs), "norm_reward": bool(vecnorm.norm_reward),
           "clip_obs": float(vecnorm.clip_obs), "clip_reward": float(vecnorm.clip_reward),
           "epsilon": float(vecnorm.epsilon), "gamma": float(vecnorm.gamma)}
    if not hasattr(vecnorm.obs_rms, "mean"):
        raise AgentFormatError("only VecNormalize statistics of a Box observation can be saved (no dict observations)")
    out.update(obs_mean=_floats(vecnorm.obs_rms.mean), obs_var=_floats(vecnorm.obs_rms.var),
               obs_count=float(vecnorm.obs_rms.count), ret_mean=_floats(vecnorm.ret_rms.mean),
               ret_var=_floats(vecnorm.ret_rms.var), ret_count=float(vecnorm.ret_rms.count))
    if not all(math.isfinite(v) for v in out["obs_mean"] + out["obs_var"]):
        raise AgentFormatError("the observation statistics are not finite")
    return out


def save_normalizer(vecnorm, directory: str | Path) -> None:
    """Write :data:`NORMALIZER_FILE` of an SB3 ``VecNormalize`` to ``directory``."""
    (Path(directory) / NORMALIZER_FILE).write_text(json.dumps(normalizer_to_json(vecnorm), indent=2))


def load_normalizer(path: str | Path, n_obs: int) -> ObservationNormalizer | None:
    """The frozen observation normalisation of a ``vecnormalize.json`` (None when it was trained
    without observation normalisation); :class:`AgentFormatError` when it is not one, or not of
    ``n_obs`` observations."""
    try:
        spec = json.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise AgentFormatError(f"not readable JSON ({error})") from None
    if not isinstance(spec, dict) or spec.get("format") != FORMAT:
        raise AgentFormatError(f"not {FORMAT} VecNormalize statistics")
    if not isinstance(spec.get("norm_obs"), bool):
        raise AgentFormatError(f"'norm_obs' must be true or false, got {spec.get('norm_obs')!r}")
    if not spec["norm_obs"]:
        return None
    arrays = {}
    for key in ("obs_mean", "obs_var"):
        values = spec.get(key)
        if not (isinstance(values, list) and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                 and math.isfinite(v) for v in values)):
            raise AgentFormatError(f"'{key}' must be a list of finite numbers")
        if len(values) != n_obs:
            raise AgentFormatError(f"statistics of {len(values)} observations; the agent sees {n_obs}")
        arrays[key] = np.array(values, dtype=np.float64)
    if np.any(arrays["obs_var"] < 0):
        raise AgentFormatError("'obs_var' must not be negative")
    scalars = {}
    for key in ("epsilon", "clip_obs"):
        value = spec.get(key)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value > 0):
            raise AgentFormatError(f"'{key}' must be a positive number, got {value!r}")
        scalars[key] = float(value)
    return ObservationNormalizer(arrays["obs_mean"], arrays["obs_var"], scalars["epsilon"], scalars["clip_obs"])
