"""The registered tasks: every id, alias, default airframe and tracking label is read from here.

:func:`register_task` checks a :class:`~tailsitter.envs.tasks.base.Task` subclass (its facts,
and one evaluation of its per-step methods on floats and on arrays at its default start), then
registers its ``env_id`` with Gymnasium for ``gymnasium.make`` and ``gymnasium.make_vec``
(``vectorization_mode="vector_entry_point"``). The shipped tasks register themselves when
:mod:`tailsitter.envs.tasks` is imported; a user's task registers from the user's module::

    from tailsitter.envs.tasks import HoverTask, register_task

    class SlowHover(HoverTask):
        name = "slow_hover"
        env_id = "MyLab/SlowHover-v0"
        def reward_terms(self, xp, t, s, ep, effort):
            terms = super().reward_terms(xp, t, s, ep, effort)
            terms["velocity"] = 3 * terms["velocity"]
            return terms

    register_task(SlowHover)

Bad facts raise at registration (``TypeError``/``ValueError`` naming the fact), not in an episode.
"""

from __future__ import annotations

import dataclasses
import importlib
import re
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

import numpy as np

from tailsitter.envs.frames import State
from tailsitter.envs.layout import STATE_NAMES
from tailsitter.envs.tasks.base import STATE_KEYS, Task, Tracking

_TASKS: dict[str, type[Task]] = {}
"""Registered task classes by name, in registration order."""

_SHIPPED: set[str] = set()
"""Names of the tasks that ship with tailsitter (a user's task may not take them)."""

_NAME = re.compile(r"^[a-z][a-z0-9_]*$")
_ENV_ID = re.compile(r"^(?:[\w:.-]+/)?[\w:.-]+-v\d+$")
_REQUIRED = ("observation", "tracking_error", "reward_terms", "is_success", "default_state")

ENTRY_POINT = "tailsitter.envs.env:make_env"
VECTOR_ENTRY_POINT = "tailsitter.envs.vector_env:make_vector_env"


def _fact(task_class: type, name: str) -> Any:
    if not hasattr(task_class, name):
        raise ValueError(f"task {task_class.__name__} has no {name!r}: set it as a class attribute "
                         "(see tailsitter.envs.tasks.base.Task)")
    return getattr(task_class, name)


def _check_facts(task_class: type[Task]) -> None:
    if not (isinstance(task_class, type) and issubclass(task_class, Task)):
        raise TypeError(f"register_task needs a subclass of tailsitter.envs.tasks.Task, got {task_class!r}")
    label = task_class.__name__
    name = _fact(task_class, "name")
    if not isinstance(name, str) or not _NAME.match(name):
        raise ValueError(f"task {label}: name must be a lower-case identifier (letters, digits, _), got {name!r}")
    env_id = _fact(task_class, "env_id")
    if not isinstance(env_id, str) or not _ENV_ID.match(env_id):
        raise ValueError(f"task {label}: env_id must be a Gymnasium id such as 'MyLab/MyTask-v0', got {env_id!r}")
    config_class = _fact(task_class, "config_class")
    if not dataclasses.is_dataclass(config_class) or not isinstance(config_class, type):
        raise TypeError(f"task {label}: config_class must be a dataclass (its fields are the env's options), "
                        f"got {config_class!r}")
    if "duration" not in {f.name for f in dataclasses.fields(config_class)}:
        raise ValueError(f"task {label}: config_class {config_class.__name__} needs a 'duration' field [s]")
    from tailsitter.envs.physics.airframes import get_airframe

    get_airframe(_fact(task_class, "default_airframe"))  # ValueError naming the presets
    names = _fact(task_class, "observation_names")
    if not isinstance(names, tuple) or not all(isinstance(n, str) and n for n in names):
        raise ValueError(f"task {label}: observation_names must be a tuple of names, got {names!r}")
    clash = sorted(set(names) & set(STATE_NAMES)) or sorted({n for n in names if names.count(n) > 1})
    if clash:
        raise ValueError(f"task {label}: observation_names {clash} repeat the state block {STATE_NAMES} or "
                         "each other")
    if not isinstance(_fact(task_class, "tracking"), Tracking):
        raise TypeError(f"task {label}: tracking must be a Tracking(label, quantity), got {task_class.tracking!r}")
    missing = [m for m in _REQUIRED if getattr(task_class, m) is getattr(Task, m)]
    if missing:
        raise TypeError(f"task {label} does not define {missing} (see tailsitter.envs.tasks.base.Task)")
    metrics = task_class.metrics
    if not isinstance(metrics, dict) or not all(
            isinstance(k, str) and isinstance(v, tuple) and len(v) == 2 and isinstance(v[0], str) for k, v in metrics.items()):
        raise ValueError(f"task {label}: metrics must be a dict {{episode key: (label, quantity)}}, got {metrics!r}")
    for key, (_, quantity) in metrics.items():
        Tracking(key, quantity)  # the quantity is known
    aliases = task_class.aliases
    if not isinstance(aliases, tuple) or not all(isinstance(a, str) and _NAME.match(a) for a in aliases):
        raise ValueError(f"task {label}: aliases must be a tuple of lower-case identifiers, got {aliases!r}")


def _check_result(label: str, what: str, value, xp_name: str, n: int) -> None:
    """A per-step result is a finite real (floats) or a real array of shape () or (n,) (arrays)."""
    array = np.asarray(value)
    ok_shape = array.shape == () if xp_name == "floats" else array.shape in ((), (n,))
    if not ok_shape or array.dtype.kind not in "biuf":
        expected = "a real number" if xp_name == "floats" else f"a real number or an array of shape ({n},)"
        raise ValueError(f"task {label}: {what} must be {expected} on {xp_name}, got {value!r}")


def _check_evaluation(task_class: type[Task]) -> None:
    """Build the task on its default airframe and evaluate every per-step method at its default
    start, on floats and on arrays of 2 aircraft; wrong lengths, shapes or types raise here."""
    from tailsitter.envs.physics.airframes import get_airframe
    from tailsitter.envs.xp import ARRAYS, FLOATS

    label = task_class.__name__
    task = task_class(get_airframe(task_class.default_airframe))
    start = task.default_state()
    if not isinstance(start, dict) or set(start) != set(STATE_KEYS):
        raise ValueError(f"task {label}: default_state() must return a dict with the keys {STATE_KEYS}, got {start!r}")
    floats = State(*(float(start[k]) for k in STATE_KEYS))
    n = 2
    for xp, s, t in ((FLOATS, floats, 0.0), (ARRAYS, State(*(np.full(n, v) for v in floats)), np.zeros(n))):
        ep = task.start_episode(xp, s)
        if not isinstance(ep, dict):
            raise TypeError(f"task {label}: start_episode() must return a dict, got {ep!r}")
        for key, value in ep.items():
            _check_result(label, f"start_episode()[{key!r}]", value, xp.name, n)
        ep = task.update_episode(xp, t + 0.02, s, ep)
        if not isinstance(ep, dict):
            raise TypeError(f"task {label}: update_episode() must return a dict, got {ep!r}")
        missing = sorted(set(task.metrics) - set(ep))
        if missing:
            raise ValueError(f"task {label}: metrics {missing} are not in the episode memory {sorted(ep)}")
        block = tuple(task.observation(xp, t, s, ep))
        if len(block) != len(task.observation_names):
            raise ValueError(f"task {label}: observation() returned {len(block)} values for the "
                             f"{len(task.observation_names)} observation_names {task.observation_names}")
        for name, value in zip(task.observation_names, block):
            _check_result(label, f"observation entry {name!r}", value, xp.name, n)
        terms = task.reward_terms(xp, t, s, ep, 0.0 * t)
        if not isinstance(terms, dict) or not terms:
            raise TypeError(f"task {label}: reward_terms() must return a non-empty dict of named terms, got {terms!r}")
        for key, value in terms.items():
            if not isinstance(key, str) or key == "crash":
                raise ValueError(f"task {label}: reward term names must be strings other than 'crash' "
                                 f"(the env's own), got {key!r}")
            _check_result(label, f"reward term {key!r}", value, xp.name, n)
        for what in ("tracking_error", "is_success", "is_finished"):
            _check_result(label, f"{what}()", getattr(task, what)(xp, t, s, ep), xp.name, n)


def register_task(task_class: type[Task], *, replace: bool = False) -> type[Task]:
    """Register ``task_class`` (a :class:`~tailsitter.envs.tasks.base.Task` subclass) and its
    Gymnasium id; returns the class (so it also works as a decorator).

    Args:
        task_class: the task; its facts and per-step methods are checked now.
        replace: allow a user's task to replace an earlier registration of the same name or
            id (e.g. when a notebook cell runs again). A shipped task's name or id cannot be taken.

    Raises:
        TypeError, ValueError: a missing or malformed fact, or a per-step method that returns
            the wrong number, shape or type of values; a name, alias or id already taken.
    """
    _check_facts(task_class)
    import gymnasium

    name, env_id = task_class.name, task_class.env_id
    previous = _TASKS.get(name)
    if previous is task_class:
        return task_class
    taken = {n: c for n, c in _TASKS.items() if c.env_id == env_id or n == name
             or name in c.aliases or n in task_class.aliases or set(c.aliases) & set(task_class.aliases)}
    for other_name, other in taken.items():
        if other_name in _SHIPPED:
            raise ValueError(f"task {task_class.__name__}: name {name!r}, id {env_id!r} or aliases "
                             f"{task_class.aliases} clash with the shipped task {other_name!r} ({other.env_id}); "
                             "choose your own (e.g. 'my_' + name and a namespace of your own: 'MyLab/...-v0')")
        if not replace:
            raise ValueError(f"task {task_class.__name__}: name {name!r}, id {env_id!r} or aliases clash with the "
                             f"registered task {other_name!r} ({other.env_id}); pass replace=True to replace it")
    if env_id in gymnasium.registry and not any(c.env_id == env_id for c in taken.values()):
        raise ValueError(f"task {task_class.__name__}: the Gymnasium id {env_id!r} is already registered by "
                         "another package; choose another env_id")
    _check_evaluation(task_class)
    for other_name, other in taken.items():
        del _TASKS[other_name]
        gymnasium.registry.pop(other.env_id, None)
    _TASKS[name] = task_class
    if task_class.__module__.startswith("tailsitter."):
        _SHIPPED.add(name)
    # disable_env_checker: Gymnasium's PassiveEnvChecker marks its first reset as checked before
    # the env's reset runs, so a refused first reset (bad options) left every later step raising
    # TypeError while the simulation advanced (Gymnasium 1.4). Every id passes gymnasium's full
    # check_env instead (tests/test_env.py); gymnasium.make(id, disable_env_checker=False) adds it.
    # order_enforce: the env itself refuses a step before reset (RuntimeError) and after its
    # episode ended; without the wrapper a step is one Python call less.
    gymnasium.register(id=env_id, entry_point=ENTRY_POINT, vector_entry_point=VECTOR_ENTRY_POINT,
                       kwargs={"task": name}, disable_env_checker=True, order_enforce=False)
    return task_class


def registered_tasks() -> dict[str, type[Task]]:
    """Every registered task class by name (shipped first, then the user's, in registration order)."""
    return dict(_TASKS)


def task_class(name: str | type[Task]) -> type[Task]:
    """A registered task class by name, alias or env id (a class passes through)."""
    if isinstance(name, type) and issubclass(name, Task):
        return name
    if isinstance(name, str):
        key = name.strip()
        for cls in _TASKS.values():
            if key == cls.env_id:
                return cls
        key = key.lower().replace("-", "_")
        for cls in _TASKS.values():
            if key == cls.name or key in cls.aliases:
                return cls
    raise ValueError(f"unknown task {name!r}; expected one of {sorted(_TASKS)} (or their ids: "
                     f"{', '.join(c.env_id for c in _TASKS.values())}), or a Task subclass")


def env_ids() -> tuple[str, ...]:
    """The Gymnasium ids of the registered tasks."""
    return tuple(c.env_id for c in _TASKS.values())


def env_aliases() -> dict[str, str]:
    """Command-line alias -> env id: each task's name and its ``aliases``."""
    out = {}
    for cls in _TASKS.values():
        for alias in (cls.name, *cls.aliases):
            out[alias] = cls.env_id
    return out


def resolve_env_id(name: str) -> str:
    """``"hover"`` (any case) -> ``"TailSitter/Hover-v0"``; a registered id passes through;
    ``"module:MyLab/MyTask-v0"`` imports ``module`` first (Gymnasium's own form for an id whose
    package must be imported: the module registers the task).

    Raises ``ValueError`` listing the ids and aliases for anything else, ``ImportError`` for a
    module that cannot be imported.
    """
    if isinstance(name, str) and ":" in name:
        module, _, name = name.partition(":")
        importlib.import_module(module.strip())
    try:
        return task_class(name).env_id
    except ValueError:
        pass
    raise ValueError(f"unknown env {name!r}; expected an id ({', '.join(env_ids())}) "
                     f"or an alias ({', '.join(env_aliases())})")


class _LiveIds(Sequence):
    """The registered tasks' ids, read at each use (a task registered later is in it)."""

    def __getitem__(self, index):
        return env_ids()[index]

    def __len__(self) -> int:
        return len(_TASKS)

    def __repr__(self) -> str:
        return repr(env_ids())


class _LiveTable(Mapping):
    """A table derived from the registered tasks, read at each use."""

    def __init__(self, build, doc: str):
        self._build = build
        self.__doc__ = doc

    def __getitem__(self, key):
        return self._build()[key]

    def __iter__(self) -> Iterator:
        return iter(self._build())

    def __len__(self) -> int:
        return len(self._build())

    def __repr__(self) -> str:
        return repr(self._build())


ENV_IDS: Sequence[str] = _LiveIds()
"""The Gymnasium ids of the registered tasks."""

ENV_TASKS: Mapping[str, str] = _LiveTable(lambda: {c.env_id: n for n, c in _TASKS.items()},
                                          "Env id -> task name (``env.unwrapped.task.name``).")
ENV_ALIASES: Mapping[str, str] = _LiveTable(env_aliases, "Command-line alias -> env id.")
TASK_IDS: Mapping[str, str] = _LiveTable(lambda: {n: c.env_id for n, c in _TASKS.items()}, "Task name -> env id.")
DEFAULT_AIRFRAMES: Mapping[str, str] = _LiveTable(lambda: {n: c.default_airframe for n, c in _TASKS.items()},
                                                  "Task name -> the airframe it flies by default.")
