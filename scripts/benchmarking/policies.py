"""Who flies what in the benchmark: requirements, fitting (task, policy) pairs, unique labels, policy batches."""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tailsitter.controllers.base import EnvRequirements, Policy
from tailsitter.controllers.batch import PolicyBatch
from tailsitter.controllers.registry import (
    POLICY_NAMES,
    RandomPolicy,
    make_policy,
    policy_env_kwargs,
    policy_requirements,
)
from tailsitter.envs import DEFAULT_AIRFRAMES, TASK_IDS

BASELINES = tuple(name for name in POLICY_NAMES if name != "random")
"""The analytic baselines of the policy registry (``controllers/registry.py``)."""
RANDOM = "random"
"""The random floor: uniform actions in the env's bounds, seeded per episode."""


@dataclass(frozen=True)
class PolicySpec:
    """One policy of the benchmark, as data (a Ray task carries it to its worker).

    Attributes:
        label: its unique name in the tables.
        name: a registry name (``casau``, ``random``...), a shipped agent's name or a saved agent's path.
        env_kwargs: what it needs of the env (airframe, control period [s]...).
        airframe: the name of the airframe it flies.
        trust_code: an agent saved as pickles may be loaded (``--trust-agent-code``: its code runs).
        family: the agent config it is a training run of (``meta.json``'s ``family``, written by
            ``tailsitter.scripts.train_seeds``; ``""``: none), ``training_seed`` its seed: the
            benchmark aggregates a family's runs (:mod:`.seeds`).
    """

    label: str
    name: str
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    airframe: str = ""
    trust_code: bool = False
    family: str = ""
    training_seed: int | None = None


def agent_run(agent) -> tuple[str, int | None]:
    """``(family, training seed)`` of a saved agent from its ``meta.json`` (``("", None)`` when it
    names no family: an agent trained on its own)."""
    import json

    from tailsitter.controllers.sb3_policy import META_FILE, AgentLoadError, agent_directory

    try:
        meta = json.loads((agent_directory(agent) / META_FILE).read_text())
    except (AgentLoadError, OSError, ValueError):
        return "", None
    family, seed = meta.get("family"), meta.get("seed")
    if not isinstance(family, str) or not family or isinstance(seed, bool) or not isinstance(seed, int):
        return "", None
    return family, seed


def run_labels(agents) -> list[str]:
    """The agents' labels: ``<family>@<training seed>`` for a training run of a family given by its
    path (unique among them), else :func:`agent_labels`' (a shipped agent keeps its name)."""
    from tailsitter.controllers.sb3_policy import is_agent_path

    labels = agent_labels(agents)
    runs = [agent_run(a) if is_agent_path(a) else ("", None) for a in agents]
    named = [f"{family}@{seed}" if family else label for (family, seed), label in zip(runs, labels)]
    return named if len(set(named)) == len(named) and not set(named) & {*BASELINES, RANDOM} else labels


def _describe(req: EnvRequirements) -> str:
    """``"it fits hover, recovery on the casau airframe"``."""
    tasks = ", ".join(req.tasks) or "any task"
    airframes = ", ".join(req.airframes) or "any"
    return f"it fits {tasks} on the {airframes} airframe" + ("s" if len(req.airframes) > 1 else "")


def agent_labels(agents, reserved=(*BASELINES, RANDOM)) -> list[str]:
    """A unique, short label per agent: its folder name, with as many parent folders as it takes
    to tell two agents apart (``a/hover_ppo``, ``b/hover_ppo``); ``agent <name>`` where the name
    is a baseline's. The same path twice is an error."""
    parts = []
    for agent in agents:
        path = Path(str(agent))
        parts.append(path.parent.parts if path.name == "model.zip" else path.parts)
    depth = [1] * len(parts)
    while True:
        labels = ["/".join(p[-d:]) for p, d in zip(parts, depth)]
        clash = [i for i, label in enumerate(labels) if labels.count(label) > 1 and depth[i] < len(parts[i])]
        if not clash:
            break
        for i in clash:
            depth[i] += 1
    if len(set(labels)) != len(labels):
        raise ValueError(f"agents given twice: {sorted({x for x in labels if labels.count(x) > 1})}")
    return [f"agent {label}" if label in reserved else label for label in labels]


def select_policies(task: str, baselines=BASELINES, agents=()) -> tuple[list[PolicySpec], list[str]]:
    """(the policies that fly ``task``, one line per (task, policy) skipped and why).

    A baseline flies the tasks and airframes it declares (``registry.policy_requirements``), on its
    own airframe if it names one (labelled ``name [airframe airframe]`` where that is not the
    task's default), else on the task's; an agent flies the task it was trained on; the random
    floor flies every task.
    """
    default = DEFAULT_AIRFRAMES[task]
    specs, skipped = [], []
    for name in baselines:
        req = policy_requirements(name)
        kwargs = policy_env_kwargs(name)
        airframe = str(kwargs.get("airframe", default))
        if not req.fits(task, airframe):
            skipped.append(f"{task}: skipped {name} ({_describe(req)})")
            continue
        label = name if airframe == default else f"{name} [{airframe} airframe]"
        specs.append(PolicySpec(label, name, kwargs, airframe))
    for agent, label in zip(agents, run_labels(agents)):
        req, kwargs = policy_requirements(agent), policy_env_kwargs(agent)
        airframe = str(kwargs.get("airframe", req.airframes[0]))
        if not req.fits(task, airframe):
            skipped.append(f"{task}: skipped agent {label} (trained on {TASK_IDS[req.tasks[0]]}, not this task)")
            continue
        family, training_seed = agent_run(agent)
        specs.append(PolicySpec(label, str(agent), kwargs, airframe, family=family, training_seed=training_seed))
    specs.append(PolicySpec(RANDOM, RANDOM, {}, default))
    return specs, skipped


_PROTOTYPES: dict[tuple[str, str, str, bool], Policy] = {}


def prototype(task: str, name: str, env_kwargs: dict[str, Any], trust_code: bool = False) -> Policy:
    """The policy ``name`` built on the NOMINAL env of ``task`` (task defaults plus what the policy
    needs, ``env_kwargs``), once per process; batches fly copies of it, never it."""
    import gymnasium as gym

    key = (task, name, repr(sorted(env_kwargs.items())), trust_code)
    if key not in _PROTOTYPES:
        env = gym.make(TASK_IDS[task], **env_kwargs)
        try:
            _PROTOTYPES[key] = make_policy(name, env, trust_code=trust_code) if trust_code else make_policy(name, env)
        finally:
            env.close()
    return _PROTOTYPES[key]


def policy_batch(task: str, spec: PolicySpec, venv, seed: int) -> PolicyBatch:
    """One policy per aircraft of ``venv`` (K episodes of ``task``): fresh copies of the policy
    built on the nominal env (so a mass or aerodynamic sweep is a mismatch for it); an agent's one
    network serves all; the random floor of aircraft ``i`` is seeded ``seed + i``.

    Raises what the registry raises for a policy that cannot be built for the env (``ValueError``...).
    """
    n = venv.num_envs
    if spec.name == RANDOM:
        space = venv.unwrapped.single_action_space
        return PolicyBatch([RandomPolicy(copy.deepcopy(space), seed=seed + i) for i in range(n)])
    proto = prototype(task, spec.name, spec.env_kwargs, spec.trust_code)
    if hasattr(proto, "predict_batch"):  # an SB3 agent: stateless, one network call for the batch
        return PolicyBatch([proto] * n)
    return PolicyBatch([copy.deepcopy(proto) for _ in range(n)])
