"""Policies by name: ``make_policy("pucci", env)``, what each needs (``policy_requirements``), or a saved SB3 agent by path.

=============  ===================================================================  =====================
name           policy                                                               made for
=============  ===================================================================  =====================
``random``     uniform samples of the env's action space (seeded: ``seed=``)        any env
``pucci``      :class:`~tailsitter.controllers.pucci.PucciController`               Transition (pucci, 4 ms)
``casau``      :class:`~tailsitter.controllers.casau.CasauController` (hybrid)      Hover/Transition/
               (on Landing: its :class:`~tailsitter.controllers.casau_landing.      Recovery/Landing
               CasauLandingController`)                                             (casau)
``consolini``  :class:`~tailsitter.controllers.consolini.ConsoliniController`       PathFollowing (pvtol, 2 ms)
a path         a saved SB3 agent (its folder: ``./my_agent``, ``runs/hover/final``, a
               ``Path``) through :func:`tailsitter.controllers.sb3_policy.load_sb3_policy`
an agent name  a shipped agent (``hover_ppo``, ``recovery_ppo``... : package data,  the env it was
               found from any working directory; the names are                      trained on
               :func:`~tailsitter.controllers.sb3_policy.shipped_agents`; a bare
               name is never a folder of the working directory)
=============  ===================================================================  =====================

What a baseline fits is its class's :attr:`~tailsitter.controllers.base.Policy.requirements` (typed
data: tasks, airframes, control period), read here and nowhere else; :func:`make_policy` refuses an
env outside them. Controllers are imported only when asked for. Keyword arguments go to the
controller's ``from_env`` (the fields of its config: ``PucciConfig``, ``CasauConfig``,
``ConsoliniConfig``). An agent saved as SB3 pickles (``model.zip``) loads only with
``trust_code=True``: unpickling runs any code the file carries.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from tailsitter.controllers.base import EnvRequirements, Policy

POLICY_NAMES = ("random", "pucci", "casau", "consolini")


class RandomPolicy(Policy):
    """Samples the action space uniformly; ``reset()`` does not reseed, so episodes differ.

    Args:
        action_space: the env's action space (thrust [N], torque [N·m] bounds).
        seed: seed of its sampler (None: fresh entropy).
    """

    def __init__(self, action_space, seed: int | None = None):
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0):
            raise ValueError(f"seed of the random policy must be an integer >= 0 or None, got {seed!r}")
        self.action_space = action_space
        self.action_space.seed(None if seed is None else int(seed))

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        """A uniform sample of the action space (the observation is ignored); ``state`` passed through."""
        return np.asarray(self.action_space.sample(), dtype=np.float32), state


def _pucci() -> type[Policy]:
    from tailsitter.controllers.pucci import PucciController

    return PucciController


def _casau() -> type[Policy]:
    from tailsitter.controllers.casau import CasauController

    return CasauController


def _consolini() -> type[Policy]:
    from tailsitter.controllers.consolini import ConsoliniController

    return ConsoliniController


_BASELINES: dict[str, Callable[[], type[Policy]]] = {"pucci": _pucci, "casau": _casau, "consolini": _consolini}
"""The analytic baselines: name -> their class (imported when called)."""


def baseline_class(name: str) -> type[Policy]:
    """The class of the baseline ``name`` (``pucci``, ``casau``, ``consolini``); ``ValueError`` otherwise."""
    if name not in _BASELINES:
        raise ValueError(f"{name!r} is not a baseline; expected one of {sorted(_BASELINES)}")
    return _BASELINES[name]()


def _agent_meta(name_or_path: str | Path) -> dict[str, Any]:
    from tailsitter.controllers.sb3_policy import _read_meta, agent_directory

    return _read_meta(agent_directory(name_or_path))


def policy_requirements(name_or_path: str | Path) -> EnvRequirements:
    """What the named policy fits: a baseline's declared :class:`EnvRequirements`; none for
    ``random`` (it flies any env); for a saved or shipped agent, the task, airframe and control
    period [s] of its ``meta.json`` (None where an older agent did not record it: its loader
    then checks the period against the env it was trained on).

    Raises ``ValueError`` for an unknown name and
    :class:`~tailsitter.controllers.sb3_policy.AgentLoadError` (a ``ValueError``) for an agent whose
    ``meta.json`` cannot be read.
    """
    key = str(name_or_path)
    if key == "random":
        return EnvRequirements()
    if key in _BASELINES:
        return baseline_class(key).requirements
    if not is_model_path(name_or_path):
        raise ValueError(f"unknown policy {key!r}; expected one of {policy_names()} or the path of a saved agent's "
                         f"folder (e.g. ./{key})")
    from tailsitter.envs import ENV_TASKS

    meta = _agent_meta(name_or_path)
    control_dt = meta.get("control_dt", meta.get("env_kwargs", {}).get("control_dt"))  # None: not recorded
    return EnvRequirements(tasks=(ENV_TASKS[meta["env_id"]],), airframes=(str(meta["airframe"]),),
                           control_dt=None if control_dt is None else float(control_dt))


def policy_env_kwargs(name_or_path: str | Path) -> dict[str, Any]:
    """The env keyword arguments the named policy needs, e.g. ``{"airframe": "pucci", "control_dt":
    0.004}`` for ``pucci`` (``policy_requirements(name).env_kwargs()``); ``{}`` for ``random``; for
    a saved or shipped agent, the ``env_kwargs`` it was trained with (its ``meta.json``; ``{}`` if
    that cannot be read: the loader then says why)."""
    key = str(name_or_path)
    if key == "random" or key in _BASELINES:
        return policy_requirements(key).env_kwargs()
    from tailsitter.controllers.sb3_policy import AgentLoadError

    try:
        return dict(_agent_meta(name_or_path).get("env_kwargs", {}))
    except AgentLoadError:
        return {}


def check_fits(name: str, requirements: EnvRequirements, env) -> None:
    """``ValueError`` naming what ``name`` flies when ``env``'s task or airframe is not among its
    ``requirements`` (the one place a baseline's fit is checked)."""
    base = env.unwrapped
    task, airframe = base.task.name, base.airframe.name
    if not requirements.fits(task, airframe):
        tasks = ", ".join(requirements.tasks) or "any task"
        airframes = ", ".join(requirements.airframes) or "any airframe"
        raise ValueError(f"the {name} controller flies {tasks} on {airframes} (its requirements); this env is the "
                         f"{task!r} task on the {airframe!r} airframe. Make the env with e.g. "
                         f"gymnasium.make(..., **policy_env_kwargs({name!r}))")


def is_model_path(name_or_path: str | Path) -> bool:
    """Whether the argument names a saved agent: a path (a ``Path``, or text with a path
    separator: ``./hover_ppo``) or the name of a shipped agent. A bare name is never looked up in
    the working directory, so a folder there cannot stand in for a shipped agent."""
    from tailsitter.controllers.sb3_policy import is_agent_path, shipped_agents

    return is_agent_path(name_or_path) or str(name_or_path) in shipped_agents()


def policy_names() -> list[str]:
    """Every name :func:`make_policy` accepts without a path: baselines, random, shipped agents."""
    from tailsitter.controllers.sb3_policy import shipped_agents

    return [*POLICY_NAMES, *shipped_agents()]


def make_policy(name_or_path: str | Path, env, trust_code: bool = False, **kwargs: Any) -> Policy:
    """The policy called ``name_or_path`` (see the module table), built for ``env``.

    Args:
        name_or_path: a name of :data:`POLICY_NAMES`, a shipped agent's name, or a saved agent.
        env: the env it flies (its observation layout, airframe, control period [s]).
        trust_code: also load an agent saved as SB3 pickles (``model.zip``, ``vecnormalize.pkl``),
            which runs any code they carry: only for files you trust.
        kwargs: ``seed`` for ``random``; a baseline's config fields (e.g. ``altitude_gain`` [1/s]
            for ``pucci``); nothing for an agent.

    Raises ``ValueError`` for an unknown name or a baseline on an env outside its requirements, and
    :class:`~tailsitter.controllers.sb3_policy.AgentLoadError` (a ``ValueError``) naming the file
    of an agent that cannot be loaded or was trained for another env.
    """
    if not isinstance(name_or_path, (str, Path)):
        raise TypeError(f"policy must be a name {POLICY_NAMES} or a model path, got {name_or_path!r}")
    key = str(name_or_path)
    if key == "random":
        return RandomPolicy(env.action_space, **kwargs)
    if key in _BASELINES:
        cls = baseline_class(key)
        check_fits(key, cls.requirements, env)
        task = env.unwrapped.task.name
        if key == "casau" and task == "landing":  # the automaton with its landing law
            from tailsitter.controllers.casau_landing import CasauLandingController

            cls = CasauLandingController
        return cls.from_env(env, **kwargs)
    if is_model_path(name_or_path):
        if kwargs:
            raise ValueError(f"a saved model takes no keyword arguments, got {sorted(kwargs)}")
        from tailsitter.controllers.sb3_policy import load_sb3_policy

        return load_sb3_policy(name_or_path, env, trust_code=trust_code)
    raise ValueError(f"unknown policy {key!r}; expected one of {policy_names()} or the path of a saved agent's folder "
                     f"(e.g. ./{key})")
