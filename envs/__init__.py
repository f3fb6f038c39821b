"""Simulator, aerodynamics, wind and tasks of tailsitter; the Gymnasium ids.

Every id, alias and default airframe is read from the registered tasks
(:mod:`tailsitter.envs.tasks.registry`); importing this package registers the shipped ones, and
a task a user registers later is in every table from then on: :data:`ENV_IDS` (the ids),
:data:`ENV_TASKS` (id -> task name), :data:`ENV_ALIASES` (command-line alias -> id).
"""

from __future__ import annotations

from tailsitter.envs.tasks import register_task, registered_tasks, resolve_env_id, task_class
from tailsitter.envs.tasks.registry import DEFAULT_AIRFRAMES, ENV_ALIASES, ENV_IDS, ENV_TASKS, TASK_IDS


def register_envs() -> None:
    """Register every shipped id with Gymnasium (done by importing :mod:`tailsitter.envs.tasks`; idempotent)."""
    import tailsitter.envs.tasks  # noqa: F401


__all__ = ["DEFAULT_AIRFRAMES", "ENV_ALIASES", "ENV_IDS", "ENV_TASKS", "TASK_IDS", "register_envs", "register_task",
           "registered_tasks", "resolve_env_id", "task_class"]
