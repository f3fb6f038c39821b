"""The one episode loop: a batch of policies flies a vector env (or one env as a batch of one); observers watch.

Every tool that flies episodes goes through :func:`fly_batch`: the benchmark (K aircraft of a
native vector env, one episode each), the recorder and the video (one env, wrapped in its
recorders, seen by :func:`fly` as a batch of one through Gymnasium's ``SyncVectorEnv``) and the
command lines. What a tool wants to know of a flight is an :class:`Observer`: its hooks see the
reset, every step and each aircraft's end. :class:`EpisodeOutcome` is the observer that the
recorders and ``tailsitter-record`` summarise episodes with.

Semantics: sub-env ``i`` flies ONE episode, from ``reset(seed=seed)`` (seed ``seed + i``) to its
first termination or truncation; with the next-step autoreset of Gymnasium 1.x the vector env
goes on stepping an aircraft that has ended, and those steps are not shown to observers (``live``
is False for them). The loop stops when every aircraft has ended.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Sequence
from typing import Any, NamedTuple

import numpy as np

from tailsitter.controllers.batch import PolicyBatch

END_REASONS = ("crashed", "out_of_envelope", "diverged", "finished")
"""The ``info`` flags that explain a termination, in the order they are reported (``finished``: the
task's own end, e.g. a landing that has settled, or a touchdown outside its limits)."""


class Step(NamedTuple):
    """One control step of every aircraft of a batch (arrays with one row per aircraft).

    Attributes:
        live: ``(N,)`` bool: the aircraft is still in its first episode at this step (its last
            step included); rows that are not live belong to an episode nobody watches.
        actions: ``(N, 2)`` commanded [thrust N, torque N·m].
        observations: ``(N, obs)`` after the step.
        rewards, terminated, truncated: ``(N,)``, as the vector env returns them.
        info: the vector env's info (a dict of ``(N, ...)`` arrays with ``_key`` masks).
        compute_s: wall clock of the batched ``predict`` that chose ``actions`` [s].
    """

    live: np.ndarray
    actions: np.ndarray
    observations: np.ndarray
    rewards: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    info: dict
    compute_s: float


class Observer:
    """Watches a batched rollout; every hook does nothing unless overridden."""

    def start(self, venv, observations: np.ndarray, info: dict) -> None:
        """After ``venv.reset``: ``observations`` ``(N, obs)`` and the reset ``info``."""

    def step(self, venv, step: Step) -> None:
        """After each ``venv.step`` (see :class:`Step`)."""

    def end(self, venv, i: int) -> None:
        """Aircraft ``i`` has ended its episode (its last step was the latest :meth:`step`)."""


def fly_batch(venv, policy, seed: int | Sequence[int | None] | None, observers: Iterable[Observer] = ()) -> np.ndarray:
    """Fly one episode on every sub-env of ``venv``; returns the steps of each ``(N,)``.

    Args:
        venv: a Gymnasium vector env with next-step (or same-step) autoreset, e.g.
            ``gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")``.
        policy: a :class:`~tailsitter.controllers.batch.PolicyBatch` (or anything with its
            batched ``predict(observations (N, obs), episode_start=(N,))``); each aircraft's
            policy is reset at the first step (``episode_start``).
        seed: ``reset(seed=...)``: an int seeds sub-env ``i`` with ``seed + i``; a list, one seed
            per sub-env; None, unseeded.
        observers: see :class:`Observer`; called in the order given.

    A ``KeyboardInterrupt`` (or a policy's error) propagates; the observers have then seen every
    aircraft that ended before it.
    """
    observers = list(observers)
    obs, info = venv.reset(seed=seed)
    n = venv.num_envs
    for o in observers:
        o.start(venv, obs, info)
    live = np.ones(n, dtype=bool)
    starts = np.ones(n, dtype=bool)
    steps = np.zeros(n, dtype=np.int64)
    while live.any():
        t0 = time.perf_counter()
        actions, _ = policy.predict(obs, episode_start=starts, deterministic=True)
        compute = time.perf_counter() - t0
        obs, rewards, terminated, truncated, info = venv.step(actions)
        steps[live] += 1
        step = Step(live.copy(), np.asarray(actions), obs, rewards, terminated, truncated, info, compute)
        for o in observers:
            o.step(venv, step)
        ended = live & (terminated | truncated)
        live &= ~ended
        for i in np.flatnonzero(ended).tolist():
            for o in observers:
                o.end(venv, i)
        starts = terminated | truncated
    return steps


class _Resettable:
    """A policy-like object without ``reset`` (e.g. a bare SB3 model) given a no-op one."""

    def __init__(self, policy: Any):
        self.policy = policy

    def __getattr__(self, name: str) -> Any:
        return getattr(self.policy, name)

    def reset(self) -> None:
        """Nothing to forget."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return self.policy.predict(observation, deterministic=deterministic)


def as_batch(policy: Any) -> PolicyBatch:
    """``policy`` as a batch of one (a :class:`PolicyBatch` passes through)."""
    if isinstance(policy, PolicyBatch):
        return policy
    return PolicyBatch([policy if hasattr(policy, "reset") else _Resettable(policy)])


def one_env_batch(env):
    """``env`` (any wrapper, recorders included) seen as a vector env of one, without copying or
    closing it: Gymnasium's ``SyncVectorEnv`` with next-step autoreset."""
    from gymnasium.vector import AutoresetMode, SyncVectorEnv

    return SyncVectorEnv([lambda: env], autoreset_mode=AutoresetMode.NEXT_STEP)


def fly(env, policy, episodes: int, seed: int | None = 0, observers: Iterable[Observer] = ()) -> None:
    """Fly ``episodes`` episodes of one env through :func:`fly_batch`; episode ``k`` is reset
    with seed ``seed + k`` (``None``: unseeded). Observers see each episode as a batch of one
    (``start`` ... ``end(venv, 0)``)."""
    if isinstance(episodes, bool) or not isinstance(episodes, (int, np.integer)) or episodes < 1:
        raise ValueError(f"episodes must be an integer >= 1, got {episodes!r}")
    venv, batch, observers = one_env_batch(env), as_batch(policy), list(observers)
    for k in range(int(episodes)):
        fly_batch(venv, batch, None if seed is None else seed + k, observers)


def true_states(venv) -> np.ndarray:
    """``(N, 6)`` true states ``(x, z, theta, vx, vz, q)`` [SI; θ wrapped to [-π, π)] of the
    aircraft of a tailsitter vector env or of a ``SyncVectorEnv`` of tailsitter envs."""
    base = venv.unwrapped
    if hasattr(base, "fleet"):
        states = base.fleet.states()
        states[:, 2] = np.mod(states[:, 2] + math.pi, 2.0 * math.pi) - math.pi
        return states
    keys = ("x", "z", "theta", "vx", "vz", "q")
    return np.array([[e.unwrapped.state[k] for k in keys] for e in base.envs], dtype=np.float64)


def control_dt(venv) -> float:
    """The control period [s] of a tailsitter vector env or of a ``SyncVectorEnv`` of one."""
    base = venv.unwrapped
    return float(base.dt if hasattr(base, "fleet") else base.envs[0].unwrapped.dt)


def end_reason(info: dict, i: int, terminated: bool) -> str:
    """``"time limit"`` or ``"terminated (crashed, ...)"`` for row ``i`` of a vector ``info``."""
    if not terminated:
        return "time limit"
    reasons = [k for k in END_REASONS if k in info and bool(info[k][i])]
    return "terminated (" + ", ".join(reasons or ["failure"]) + ")"


class EpisodeOutcome(Observer):
    """What each watched episode did; :attr:`episodes` gets one dict per ended episode, in the
    order they end: ``steps``, ``return``, ``terminated``, ``truncated``, ``reason``,
    ``is_success`` (at the last step), ``time`` [s], ``start_state`` and ``end_state`` (true
    ``(x, z, theta, vx, vz, q)``, SI), ``max_thrust`` [N] and ``mean_tracking_error`` (the task's
    unit). ``on_end(episode)`` is called as each one ends."""

    def __init__(self, on_end=None):
        self.episodes: list[dict[str, Any]] = []
        self.on_end = on_end

    def start(self, venv, observations, info):
        n = venv.num_envs
        self._start = true_states(venv)
        self._return = np.zeros(n)
        self._steps = np.zeros(n, dtype=np.int64)
        self._max_thrust = np.zeros(n)
        self._errors = np.zeros(n)
        self._last: Step | None = None

    def step(self, venv, step):
        live = step.live
        self._return[live] += step.rewards[live]
        self._steps[live] += 1
        self._max_thrust[live] = np.fmax(self._max_thrust[live], step.info["thrust"][live])
        self._errors[live] += step.info["tracking_error"][live]
        self._last = step

    def end(self, venv, i):
        s = self._last
        terminated = bool(s.terminated[i])
        episode = {
            "steps": int(self._steps[i]), "return": float(self._return[i]), "terminated": terminated,
            "truncated": bool(s.truncated[i]), "reason": end_reason(s.info, i, terminated),
            "is_success": bool(s.info["is_success"][i]), "time": float(s.info["time"][i]),
            "start_state": self._start[i].copy(), "end_state": true_states(venv)[i],
            "max_thrust": float(self._max_thrust[i]),
            "mean_tracking_error": float(self._errors[i] / self._steps[i]) if self._steps[i] else math.nan,
        }
        self.episodes.append(episode)
        if self.on_end is not None:
            self.on_end(episode)
