"""Simulator, aerodynamics, wind and tasks of tailsitter; Gymnasium registration."""

from __future__ import annotations

ENV_IDS = (
    "TailSitter/Hover-v0",
    "TailSitter/Transition-v0",
    "TailSitter/Recovery-v0",
    "TailSitter/PathFollowing-v0",
)

ENV_TASKS = {
    "TailSitter/Hover-v0": "hover",
    "TailSitter/Transition-v0": "transition",
    "TailSitter/Recovery-v0": "recovery",
    "TailSitter/PathFollowing-v0": "path_following",
}
"""The task (``env.unwrapped.task.name``) of each id."""

ENV_ALIASES = {
    **{task: env_id for env_id, task in ENV_TASKS.items()},
    "pathfollowing": "TailSitter/PathFollowing-v0",
}
"""Short names the command-line tools accept for each id (the one table every CLI uses)."""


def resolve_env_id(name: str) -> str:
    """``"hover"`` (any case) -> ``"TailSitter/Hover-v0"``; a full id passes through.

    Raises ``ValueError`` listing the ids and aliases for anything else.
    """
    if isinstance(name, str):
        if name in ENV_TASKS:
            return name
        key = name.strip().lower().replace("-", "_")
        if key in ENV_ALIASES:
            return ENV_ALIASES[key]
    raise ValueError(f"unknown env {name!r}; expected an id ({', '.join(ENV_IDS)}) "
                     f"or an alias ({', '.join(ENV_ALIASES)})")


def register_envs() -> None:
    """Register every tailsitter id with Gymnasium (idempotent)."""
    import gymnasium

    for env_id in ENV_IDS:
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point="tailsitter.envs.env:make_env",
            vector_entry_point="tailsitter.envs.vector_env:make_vector_env",
            kwargs={"task": ENV_TASKS[env_id]},
        )
