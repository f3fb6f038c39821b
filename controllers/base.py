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
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np


@dataclass(frozen=True)
class EnvRequirements:
    """What a policy needs of the env it flies, as typed data.

    Attributes:
        tasks: the tasks it flies (``env.unwrapped.task.name``); empty: any.
        airframes: the airframes it flies (names of presets or of their perturbed copies); empty: any.
        control_dt: the control period it needs [s] (a continuous-time law from a paper), or None.
    """

    tasks: tuple[str, ...] = ()
    airframes: tuple[str, ...] = ()
    control_dt: float | None = None

    def fits(self, task: str, airframe: str) -> bool:
        """Whether the policy flies ``task`` (a task name, e.g. ``"hover"``) with ``airframe`` (an airframe's name)."""
        return (not self.tasks or task in self.tasks) and (not self.airframes or airframe in self.airframes)

    def env_kwargs(self) -> dict[str, Any]:
        """The env keyword arguments that give the policy what it needs (its airframe, if it has one,
        and its control period)."""
        out: dict[str, Any] = {}
        if len(self.airframes) == 1:
            out["airframe"] = self.airframes[0]
        if self.control_dt is not None:
            out["control_dt"] = self.control_dt
        return out


class Policy(ABC):
    """Base class of every policy: ``predict`` + ``reset``."""

    #: Current mode of a hybrid controller (e.g. Casau's automaton), or None.
    mode: str | None = None

    #: What this policy needs of the env (tasks, airframes, control period). Recorders and
    #: benchmarks create the env from ``requirements.env_kwargs()`` and fly only what ``fits``.
    requirements: ClassVar[EnvRequirements] = EnvRequirements()

    #: The env keyword arguments of :attr:`requirements` (``requirements.env_kwargs()``, set for
    #: every subclass that declares requirements; kept for callers that pass kwargs on).
    env_kwargs: ClassVar[dict[str, Any]] = {}

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "requirements" in cls.__dict__ and "env_kwargs" not in cls.__dict__:
            cls.env_kwargs = cls.requirements.env_kwargs()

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

    def reset_if_episode_start(self, episode_start: bool | np.ndarray | None) -> None:
        """``reset()`` when SB3's ``episode_start`` flag (bool or array of bools) is set."""
        if episode_start is not None and bool(np.any(episode_start)):
            self.reset()
