"""Policies flying a batch of aircraft: one policy per sub-env of a vector env, predicted together.

A :class:`PolicyBatch` holds one policy per aircraft (analytic controllers keep per-episode state:
Casau's automaton mode, Pucci's last rate command) and predicts ``(N, obs)`` observations at once:
in one network call for SB3 agents (:meth:`SB3Policy.predict_batch`), in numpy for the random
floor, and in a loop over aircraft for the analytic controllers, whose laws are scalar. Each
policy is reset when its sub-env starts an episode (SB3's ``episode_start`` flags, as SB3 passes
them).
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np

from tailsitter.controllers.base import Policy
from tailsitter.controllers.registry import RandomPolicy, make_policy


class PolicyBatch:
    """``N`` policies, one per aircraft, behind one batched ``predict``."""

    def __init__(self, policies: list[Policy]):
        if not policies:
            raise ValueError("a PolicyBatch needs at least one policy")
        self.policies = list(policies)
        self.n = len(self.policies)
        first = self.policies[0]
        self._batched = hasattr(first, "predict_batch")  # an SB3 agent: the same network for all
        self.name = getattr(first, "name", type(first).__name__)

    @classmethod
    def make(cls, name: str, venv, **kwargs: Any) -> PolicyBatch:
        """The policy ``name`` (a baseline, ``random`` or an agent: see :func:`make_policy`) for every
        sub-env of ``venv``, made for ``venv.unwrapped.sub_env()``, the env one sub-env is. A seeded
        random floor draws sub-env i's actions as a single env's floor seeded ``seed + i`` would."""
        single = venv.unwrapped.sub_env()
        if name == "random":
            seed = kwargs.pop("seed", None)
            return cls([RandomPolicy(copy.deepcopy(single.action_space), seed=None if seed is None else seed + i)
                        for i in range(venv.num_envs)])
        return cls.from_prototype(make_policy(name, single, **kwargs), venv.num_envs)

    @classmethod
    def from_prototype(cls, policy: Policy, n: int) -> PolicyBatch:
        """``n`` copies of ``policy`` (fresh from ``reset()``): deep copies of a stateful controller
        (cheaper than building each: Casau's regulators take about a second), the policy itself for
        a stateless SB3 agent."""
        if hasattr(policy, "predict_batch"):  # stateless: one loaded agent serves every aircraft
            return cls([policy] * n)
        policy.reset()
        return cls([policy] + [copy.deepcopy(policy) for _ in range(n - 1)])

    @property
    def modes(self) -> list[str | None]:
        """Each policy's current mode (hybrid controllers), or None."""
        return [p.mode for p in self.policies]

    def reset(self) -> None:
        """Reset every aircraft's policy (a new episode for all)."""
        for p in self.policies:
            p.reset()

    def predict(self, observations: np.ndarray, state: Any = None, episode_start: np.ndarray | None = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """Actions ``(N, 2)`` [thrust N, torque N·m] for observations ``(N, obs)``."""
        obs = np.asarray(observations, dtype=np.float64)
        if obs.ndim != 2 or obs.shape[0] != self.n:
            raise ValueError(f"observations must have shape ({self.n}, obs), got {obs.shape}")
        starts = np.zeros(self.n, dtype=bool) if episode_start is None else np.asarray(episode_start, dtype=bool)
        if starts.shape != (self.n,):
            raise ValueError(f"episode_start must have shape ({self.n},), got {starts.shape}")
        for i in np.flatnonzero(starts):
            self.policies[i].reset()
        if self._batched:
            return self.policies[0].predict_batch(obs, deterministic=deterministic), state
        actions = np.empty((self.n, 2))
        for i, (policy, row) in enumerate(zip(self.policies, obs)):
            actions[i], _ = policy.predict(row, deterministic=deterministic)
        return actions, state
