"""Observation layouts: which entry of an observation vector is which quantity.

Every observation is ``[state block | task block]``, float64. The state block is the same for
every task (project frame, :mod:`tailsitter.envs.frames`):

=====  ===========  ===============================  ==========
index  name         meaning                          unit
=====  ===========  ===============================  ==========
0      x            position, forward                m
1      z            position, up (altitude)          m
2      cos_theta    cos of pitch θ                   -
3      sin_theta    sin of pitch θ (θ = π/2: hover)  -
4      vx           world velocity, forward          m/s
5      vz           world velocity, up               m/s
6      q            pitch rate, nose-up positive     rad/s
=====  ===========  ===============================  ==========

The task block lists the task's reference errors; each task documents it
(:mod:`tailsitter.envs.tasks`). With ``sensor_noise`` on, the whole observation is computed
from the noisy measured state; ``env.unwrapped.state`` is always the true one.
Policies decode observations through a layout, never by magic slices.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

STATE_NAMES: tuple[str, ...] = ("x", "z", "cos_theta", "sin_theta", "vx", "vz", "q")


@dataclass(frozen=True)
class ObservationLayout:
    """Names of the entries of an observation vector, in order."""

    names: tuple[str, ...]

    def __post_init__(self) -> None:
        if len(set(self.names)) != len(self.names):
            raise ValueError(f"duplicate names in observation layout {self.names}")

    @classmethod
    def with_task(cls, task_names: tuple[str, ...]) -> ObservationLayout:
        """The state block followed by a task's observation names."""
        return cls(STATE_NAMES + tuple(task_names))

    @property
    def size(self) -> int:
        """Number of observation entries."""
        return len(self.names)

    def index(self, name: str) -> int:
        """Index of ``name``; ``ValueError`` naming the known entries otherwise."""
        try:
            return self.names.index(name)
        except ValueError:
            raise ValueError(f"unknown observation entry {name!r}; this layout has {self.names}") from None

    def check(self, observation) -> np.ndarray:
        """Return ``observation`` as a float array after checking its shape and finiteness."""
        obs = np.asarray(observation, dtype=float)
        if obs.shape != (self.size,):
            raise ValueError(
                f"observation must have shape ({self.size},) with entries {self.names}, got shape {obs.shape}"
            )
        if not np.all(np.isfinite(obs)):
            bad = [self.names[i] for i in np.flatnonzero(~np.isfinite(obs))]
            raise ValueError(f"observation has non-finite entries {bad}")
        return obs

    def decode(self, observation) -> dict[str, float]:
        """Observation -> ``{name: value}`` plus ``theta`` = atan2(sin_theta, cos_theta) [rad]."""
        obs = self.check(observation)
        out = dict(zip(self.names, obs.tolist()))
        out["theta"] = math.atan2(out["sin_theta"], out["cos_theta"])
        return out
