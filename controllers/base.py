"""The policy interface shared by analytic controllers and RL agents.

It is stable-baselines3's ``predict`` signature, so that a benchmark or the recorder treats a
trained SB3 model and a controller from the literature the same way::

    action, state = policy.predict(observation, state=None, episode_start=None, deterministic=True)

``action`` is ``[thrust (N), pitch torque (N·m)]`` in the environment's action units.
``reset()`` is called at the start of every episode. Controllers never import MuJoCo: they see
observations only, decoded through the env's :class:`~tailsitter.envs.layout.ObservationLayout`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np


class Policy(ABC):
    """Base class of every policy: ``predict`` + ``reset``."""

    #: Current mode of a hybrid controller (e.g. Casau's automaton), or None.
    mode: str | None = None

    #: Environment keyword arguments this policy needs (e.g. a shorter control period for a
    #: continuous-time law from a paper). Recorders and benchmarks create the env with them.
    env_kwargs: ClassVar[dict[str, Any]] = {}

    @abstractmethod
    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Action ``[thrust, torque]`` for one observation; ``state`` is passed through."""

    def reset(self) -> None:
        """Forget everything from the previous episode."""

    def reset_if_episode_start(self, episode_start) -> None:
        """``reset()`` when SB3's ``episode_start`` flag (bool or array of bools) is set."""
        if episode_start is not None and bool(np.any(episode_start)):
            self.reset()
