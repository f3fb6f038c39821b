"""Tasks: reference, observation of the errors, reward terms, success, and what the viewers draw.

One file per task (its config dataclass and its :class:`~tailsitter.envs.tasks.base.Task`,
written once for one aircraft and for many); :mod:`.base` holds the interface and
:mod:`.registry` the registered tasks, from which every id, alias, default airframe and tracking
label is read. Importing this package registers the shipped tasks with Gymnasium; a user's task
registers with :func:`register_task` from the user's own module (README: "Write your own task").

A task never touches MuJoCo. It sees the state as ``(x, z, theta, vx, vz, q)`` (SI, project
frame, :mod:`tailsitter.envs.frames`) and the normalised action effort.
"""

from __future__ import annotations

from dataclasses import fields

from tailsitter.envs.frames import State
from tailsitter.envs.physics.airframes import Airframe
from tailsitter.envs.tasks.base import RewardWeights, Task, Tracking
from tailsitter.envs.tasks.reference import ReferenceGeometry
from tailsitter.envs.tasks.registry import (
    env_aliases,
    env_ids,
    register_task,
    registered_tasks,
    resolve_env_id,
    task_class,
)

# the shipped tasks (each registers itself)
from tailsitter.envs.tasks.hover import HoverConfig, HoverTask  # noqa: E402  isort: skip
from tailsitter.envs.tasks.transition import TransitionConfig, TransitionTask  # noqa: E402  isort: skip
from tailsitter.envs.tasks.recovery import RecoveryConfig, RecoveryTask  # noqa: E402  isort: skip
from tailsitter.envs.tasks.path_following import PathFollowingConfig, PathFollowingTask  # noqa: E402  isort: skip
from tailsitter.envs.tasks.landing import LandingConfig, LandingTask  # noqa: E402  isort: skip


def make_task(name: str | type[Task], airframe: Airframe, **kwargs) -> Task:
    """Build a registered task (by name, alias, id or class) with config fields as keyword arguments."""
    cls = task_class(name)
    known = {f.name for f in fields(cls.config_class)}
    unknown = set(kwargs) - known
    if unknown:
        raise ValueError(f"unknown option(s) {sorted(unknown)} for task {cls.name!r}; expected some of {sorted(known)}")
    return cls(airframe, cls.config_class(**kwargs))


__all__ = [
    "HoverConfig",
    "HoverTask",
    "LandingConfig",
    "LandingTask",
    "PathFollowingConfig",
    "PathFollowingTask",
    "RecoveryConfig",
    "RecoveryTask",
    "ReferenceGeometry",
    "RewardWeights",
    "State",
    "Task",
    "Tracking",
    "TransitionConfig",
    "TransitionTask",
    "env_aliases",
    "env_ids",
    "make_task",
    "register_task",
    "registered_tasks",
    "resolve_env_id",
    "task_class",
]
