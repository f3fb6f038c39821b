"""Simulator, aerodynamics, wind and tasks of tailsitter; Gymnasium registration."""

from __future__ import annotations

ENV_IDS = (
    "TailSitter/Hover-v0",
    "TailSitter/Transition-v0",
    "TailSitter/Recovery-v0",
    "TailSitter/PathFollowing-v0",
)


def register_envs() -> None:
    """Register every tailsitter id with Gymnasium (idempotent)."""
    import gymnasium

    for env_id in ENV_IDS:
        if env_id in gymnasium.registry:
            continue
        task = env_id.split("/")[1].split("-")[0].lower()
        gymnasium.register(
            id=env_id,
            entry_point="tailsitter.envs.env:TailSitterEnv",
            kwargs={"task": {"hover": "hover", "transition": "transition", "recovery": "recovery", "pathfollowing": "path_following"}[task]},
        )
