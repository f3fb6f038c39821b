"""Tasks: reference, observation of the errors, reward terms, success and task-specific limits.

One file per task (config dataclass, the scalar task of one env, the batch of N for the vector
env); :mod:`.base` holds the interface. A task never touches MuJoCo. It sees the state as
``(x, z, theta, vx, vz, q)`` (SI, project frame, :mod:`tailsitter.envs.frames`) and the
normalised action. The same aircraft and simulator serve every task;
:class:`tailsitter.envs.env.TailSitterEnv` combines them.

Reward: every task returns named terms whose sum is the reward (``info["reward_terms"]``):
``alive`` (+1 per step while flying), minus weighted tracking errors, minus control effort
``w_effort · |a - a_hover|²`` with ``a`` the action scaled to [-1, 1] by the airframe's bounds.
"""

from __future__ import annotations

from dataclasses import fields

from tailsitter.envs.physics.airframes import Airframe
from tailsitter.envs.tasks.base import RewardWeights, State, Task, TaskBatch
from tailsitter.envs.tasks.hover import HoverBatch, HoverConfig, HoverTask
from tailsitter.envs.tasks.path_following import PathFollowingBatch, PathFollowingConfig, PathFollowingTask
from tailsitter.envs.tasks.recovery import RecoveryBatch, RecoveryConfig, RecoveryTask
from tailsitter.envs.tasks.transition import TransitionBatch, TransitionConfig, TransitionTask

TASKS = {"hover": (HoverTask, HoverConfig), "transition": (TransitionTask, TransitionConfig),
         "recovery": (RecoveryTask, RecoveryConfig), "path_following": (PathFollowingTask, PathFollowingConfig)}


def make_task(name: str, airframe: Airframe, **kwargs) -> Task:
    """Build a task by name with config fields as keyword arguments."""
    try:
        task_cls, config_cls = TASKS[name]
    except KeyError:
        raise ValueError(f"unknown task {name!r}; expected one of {sorted(TASKS)}") from None
    known = {f.name for f in fields(config_cls)}
    unknown = set(kwargs) - known
    if unknown:
        raise ValueError(f"unknown option(s) {sorted(unknown)} for task {name!r}; expected some of {sorted(known)}")
    return task_cls(airframe, config_cls(**kwargs))


__all__ = [
    "TASKS",
    "HoverBatch",
    "HoverConfig",
    "HoverTask",
    "PathFollowingBatch",
    "PathFollowingConfig",
    "PathFollowingTask",
    "RecoveryBatch",
    "RecoveryConfig",
    "RecoveryTask",
    "RewardWeights",
    "State",
    "Task",
    "TaskBatch",
    "TransitionBatch",
    "TransitionConfig",
    "TransitionTask",
    "make_task",
]
