"""Policies by name: ``make_policy("pucci", env)``, or a saved SB3 agent by path.

=============  ===================================================================  =====================
name           policy                                                               made for
=============  ===================================================================  =====================
``random``     uniform samples of the env's action space (seeded: ``seed=``)        any env
``pucci``      :class:`~tailsitter.controllers.pucci.PucciController`               Transition (pucci)
``casau``      :class:`~tailsitter.controllers.casau.CasauController` (hybrid)      Hover/Transition/
                                                                                    Recovery (casau)
``consolini``  :class:`~tailsitter.controllers.consolini.ConsoliniController`       PathFollowing (pvtol)
a path         a saved SB3 agent (its directory or ``model.zip``) through
               :func:`tailsitter.controllers.sb3_policy.load_sb3_policy`
an agent name  a shipped agent (``hover_ppo``, ``hover_sac``, ``transition_ppo``:   the env it was
               package data, found from any working directory)                      trained on
=============  ===================================================================  =====================

Controllers are imported only when asked for. Keyword arguments go to the controller's
``from_env`` (for ``pucci``: the fields of ``PucciConfig``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .base import Policy

POLICY_NAMES = ("random", "pucci", "casau", "consolini")


class RandomPolicy(Policy):
    """Samples the action space uniformly; ``reset()`` does not reseed, so episodes differ."""

    def __init__(self, action_space, seed: int | None = None):
        self.action_space = action_space
        self.action_space.seed(seed)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return np.asarray(self.action_space.sample(), dtype=np.float32), state


def _pucci(env, **kwargs):
    from .pucci import PucciConfig, PucciController

    return PucciController.from_env(env, PucciConfig(**kwargs) if kwargs else None)


def _casau(env, **kwargs):
    from .casau import CasauController

    return CasauController.from_env(env, **kwargs)


def _consolini(env, **kwargs):
    from .consolini import ConsoliniController

    if not hasattr(env.unwrapped.task, "path"):
        raise ValueError(f"the consolini controller follows a path: use TailSitter/PathFollowing-v0, not the "
                         f"{env.unwrapped.task.name!r} task")
    return ConsoliniController.from_env(env, **kwargs)


def _random(env, seed: int | None = None):
    return RandomPolicy(env.action_space, seed=seed)


_FACTORIES = {"random": _random, "pucci": _pucci, "casau": _casau, "consolini": _consolini}


_CLASSES = {
    "pucci": ("tailsitter.controllers.pucci", "PucciController"),
    "casau": ("tailsitter.controllers.casau", "CasauController"),
    "consolini": ("tailsitter.controllers.consolini", "ConsoliniController"),
}


def policy_env_kwargs(name_or_path: str | Path) -> dict[str, Any]:
    """The env keyword arguments the named policy needs (:attr:`Policy.env_kwargs`), e.g.
    ``{"control_dt": 0.004}`` for ``pucci``; ``{}`` for ``random``; for a saved or shipped agent,
    the ``env_kwargs`` it was trained with (its ``meta.json``; ``{}`` if that cannot be read: the
    loader then says why)."""
    key = str(name_or_path)
    if key in _FACTORIES:
        if key not in _CLASSES:
            return {}
        import importlib

        module, cls = _CLASSES[key]
        return dict(getattr(importlib.import_module(module), cls).env_kwargs)
    from .sb3_policy import AgentLoadError, _read_meta, agent_directory

    try:
        return dict(_read_meta(agent_directory(key)).get("env_kwargs", {}))
    except AgentLoadError:
        return {}


def is_model_path(name_or_path: str | Path) -> bool:
    """Whether the argument names a saved agent (an existing path, anything ending in ``.zip`` or
    with a path separator, or the name of a shipped agent)."""
    from .sb3_policy import shipped_agents

    text = str(name_or_path)
    return text.endswith(".zip") or Path(text).exists() or "/" in text or text in shipped_agents()


def policy_names() -> list[str]:
    """Every name :func:`make_policy` accepts without a path: baselines, random, shipped agents."""
    from .sb3_policy import shipped_agents

    return [*POLICY_NAMES, *shipped_agents()]


def make_policy(name_or_path: str | Path, env, **kwargs: Any) -> Policy:
    """The policy called ``name_or_path`` (see the module table), built for ``env``.

    Raises ``ValueError`` for an unknown name, and
    :class:`~tailsitter.controllers.sb3_policy.AgentLoadError` (a ``ValueError``) naming the file
    of an agent that cannot be loaded or was trained for another env.
    """
    if not isinstance(name_or_path, (str, Path)):
        raise ValueError(f"policy must be a name {POLICY_NAMES} or a model path, got {name_or_path!r}")
    key = str(name_or_path)
    if key in _FACTORIES:
        return _FACTORIES[key](env, **kwargs)
    if is_model_path(key):
        if kwargs:
            raise ValueError(f"a saved model takes no keyword arguments, got {sorted(kwargs)}")
        from .sb3_policy import load_sb3_policy

        return load_sb3_policy(key, env)
    raise ValueError(f"unknown policy {key!r}; expected one of {policy_names()} or a saved agent's folder or model.zip")
