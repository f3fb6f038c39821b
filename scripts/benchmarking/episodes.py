"""One group of the benchmark: K episodes of a (task, policy, condition) as one vector env of K aircraft; metrics.

Fairness: aircraft ``i`` of every group is sub-env ``i`` reset with ``seed = base_seed + i``; it
flies exactly as ``gymnasium.make(id)`` reset with that seed (initial state, wind, sensor noise:
``tests/test_vector_env.py``), so every policy meets the same initial states, gusts and noise
samples. Each aircraft is measured over its first episode only (later ones, from the vector
env's next-step autoreset, are ignored: :mod:`tailsitter.controllers.rollout`).

Metrics per episode (SI; Hauser's normalised units on the ``pvtol`` airframe): ``success``
(``info["is_success"]`` at the last step of an episode that did not fail), ``failure``
(terminated by a crash, the flight envelope or divergence; a task that ends its own episode,
``info["finished"]``, a landing, does not fail), ``crashed``, ``time_to_success`` [s] (first
instant from which ``is_success`` holds to the end; NaN without success), ``altitude_lost`` [m]
(``max(z0 - z)`` of the true state, >= 0), ``tracking_rms``/``tracking_max`` (the task's
``info["tracking_error"]``, its unit), ``thrust_rms`` [N], ``torque_rms`` [N·m],
``thrust_integral`` [N·s], ``torque_integral`` [N·m·s] (applied actions), ``compute_ms``/
``compute_ms_max`` [ms] (wall clock of the batched ``predict`` divided by the aircraft it
served: the cost of one action), ``return`` and ``duration`` [s]; and each task's own :attr:`~tailsitter.envs.tasks.Task.metrics`
(Landing's ``balloon``, ``time_to_hover``, ``touchdown_speed``, ``pad_distance``), read from its
episode memory at the episode's end (NaN where the task has no such metric).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from tailsitter.controllers.rollout import Observer, control_dt, fly_batch, true_states
from tailsitter.envs.physics.airframes import get_airframe
from tailsitter.scripts import cli
from tailsitter.scripts.benchmarking.conditions import Condition, condition_env_kwargs
from tailsitter.scripts.benchmarking.policies import TASK_IDS, PolicySpec, policy_batch

METRICS = (
    "success", "failure", "crashed", "time_to_success", "altitude_lost", "tracking_rms", "tracking_max",
    "thrust_rms", "torque_rms", "thrust_integral", "torque_integral", "compute_ms", "compute_ms_max",
    "return", "duration",
)
RATE_METRICS = ("success", "failure", "crashed")
TIMING_METRICS = ("compute_ms", "compute_ms_max")
"""Wall-clock metrics: they differ from run to run; every other metric is a function of the seeds."""
NON_NEGATIVE_METRICS = tuple(m for m in METRICS if m != "return")
"""Metrics that cannot be negative: their intervals are clipped at 0."""
EPISODE_FIELDS = ("task", "policy", "family", "training_seed", "airframe", "units", "sweep", "value", "seed",
                  *METRICS)
"""The columns of ``episodes.csv`` (one row per episode, written as it ends) before the tasks' own
metrics (:func:`task_metrics`)."""


def task_metrics(tasks=None) -> dict[str, tuple[str, str]]:
    """The tasks' own metrics ``{key: (label, quantity)}``, of ``tasks`` (names) or of every
    registered task, in registration order (the extra columns of the tables)."""
    from tailsitter.envs.tasks import registered_tasks, task_class

    classes = registered_tasks().values() if tasks is None else [task_class(t) for t in tasks]
    out: dict[str, tuple[str, str]] = {}
    for cls in classes:
        out.update(cls.metrics)
    return out


def episode_fields(tasks=None) -> tuple[str, ...]:
    """The columns of ``episodes.csv`` for a run flying ``tasks``: :data:`EPISODE_FIELDS` and the
    tasks' own metrics."""
    return EPISODE_FIELDS + tuple(task_metrics(tasks))
FLEET_THREADS = 1
"""Threads of a group's MuJoCo batch, which also fix how its K aircraft are grouped into
simulations (:func:`tailsitter.envs.physics.fleet.fleet_layout`). In a step with ground contact
(a crash) MuJoCo's solver result depends on that grouping to ~1e-15, so it is pinned: one
simulation of K aircraft on every machine and backend, and the same seeds give the same tables
to the last digit. (Measured on this 2-core machine, 20 aircraft of Hover, medians of 3
interleaved runs beside another busy process: 1 thread / 2 threads, Casau 1.11 / 1.17 s,
hover_ppo 0.90 / 0.92 s, the random floor 0.46 / 0.50 s: the policies, not the physics, cost.)"""


class EpisodeMetrics(Observer):
    """The metrics of every aircraft's episode, accumulated in numpy over the batch;
    ``on_episode(i, metrics)`` is called as aircraft ``i`` ends."""

    def __init__(self, on_episode: Callable[[int, dict[str, float]], None]):
        self.on_episode = on_episode

    def start(self, venv, observations, info):
        n = venv.num_envs
        self.dt = control_dt(venv)
        self.n = n
        self.z0 = true_states(venv)[:, 1]
        self.min_z = self.z0.copy()
        zeros = np.zeros
        self.err2, self.err_max, self.thrust2, self.torque2 = zeros(n), zeros(n), zeros(n), zeros(n)
        self.thrust_int, self.torque_int, self.ret = zeros(n), zeros(n), zeros(n)
        self.compute, self.compute_max = zeros(n), zeros(n)
        self.steps = zeros(n, dtype=np.int64)
        self.crashed = zeros(n, dtype=bool)
        self.success_since = np.full(n, math.nan)
        self.last: Any = None

    def step(self, venv, step):
        live, info = step.live, step.info
        z = true_states(venv)[:, 1]
        self.min_z[live] = np.fmin(self.min_z[live], z[live])
        e = np.asarray(info["tracking_error"], dtype=np.float64)[live]
        self.err2[live] += e * e
        self.err_max[live] = np.fmax(self.err_max[live], e)
        thrust = np.asarray(info["thrust"], dtype=np.float64)[live]
        torque = np.asarray(info["torque"], dtype=np.float64)[live]
        self.thrust2[live] += thrust * thrust
        self.torque2[live] += torque * torque
        self.thrust_int[live] += np.abs(thrust) * self.dt
        self.torque_int[live] += np.abs(torque) * self.dt
        self.ret[live] += np.asarray(step.rewards, dtype=np.float64)[live]
        self.crashed[live] |= np.asarray(info["crashed"], dtype=bool)[live]
        success = np.asarray(info["is_success"], dtype=bool)
        t = np.asarray(info["time"], dtype=np.float64)
        self.success_since[live & ~success] = math.nan
        begins = live & success & np.isnan(self.success_since)
        self.success_since[begins] = t[begins]
        per_action = step.compute_s / self.n
        self.compute[live] += per_action
        self.compute_max[live] = np.maximum(self.compute_max[live], per_action)
        self.steps[live] += 1
        self.last = step

    def end(self, venv, i):
        s, steps = self.last, int(self.steps[i])
        failed = bool(s.terminated[i]) and not bool(s.info["finished"][i])
        success = bool(s.info["is_success"][i]) and not failed
        base = venv.unwrapped
        own = {key: float(base.episode_value(key, i)) for key in base.task.metrics}
        self.on_episode(i, {
            "success": float(success),
            "failure": float(failed),
            "crashed": float(self.crashed[i]),
            "time_to_success": float(self.success_since[i]) if success else math.nan,
            "altitude_lost": max(0.0, float(self.z0[i] - self.min_z[i])),
            "tracking_rms": math.sqrt(self.err2[i] / steps),
            "tracking_max": float(self.err_max[i]),
            "thrust_rms": math.sqrt(self.thrust2[i] / steps),
            "torque_rms": math.sqrt(self.torque2[i] / steps),
            "thrust_integral": float(self.thrust_int[i]),
            "torque_integral": float(self.torque_int[i]),
            "compute_ms": 1e3 * float(self.compute[i]) / steps,
            "compute_ms_max": 1e3 * float(self.compute_max[i]),
            "return": float(self.ret[i]),
            "duration": steps * self.dt,
            **own,
        })


@dataclass(frozen=True)
class Group:
    """K episodes of one (task, policy, condition): one vector env of K aircraft, seeds
    ``seed .. seed + episodes - 1``; ``index`` orders the groups of a benchmark."""

    index: int
    task: str
    policy: PolicySpec
    condition: Condition
    episodes: int
    seed: int


@dataclass
class GroupResult:
    """The records of a group's episodes (sorted by seed) and notes (an episode that stopped)."""

    group: Group
    records: list[dict[str, Any]]
    notes: list[str]


def make_group_env(group: Group):
    """The vector env of ``group``: K aircraft of its task under its condition, made with what its
    policy needs, on :data:`FLEET_THREADS` threads."""
    import gymnasium as gym

    kwargs = condition_env_kwargs(group.task, group.condition, group.policy.env_kwargs)
    return gym.make_vec(TASK_IDS[group.task], num_envs=group.episodes, vectorization_mode="vector_entry_point",
                        nthread=FLEET_THREADS, **kwargs)


def fly_group(group: Group, on_record: Callable[[dict[str, Any]], None] | None = None) -> GroupResult:
    """Fly the K episodes of ``group`` together; ``on_record(record)`` is called as each episode
    ends (the CLI appends it to ``episodes.csv``), so an interrupted group loses no ended episode.

    A policy that raises ``ValueError``/``RuntimeError`` mid-flight stops the group: the episodes
    that ended are kept, and a note says why the others are missing.
    """
    import tailsitter  # noqa: F401  (registers the ids in a fresh Ray worker)

    spec, condition = group.policy, group.condition
    units = cli.unit_system(get_airframe(spec.airframe))
    records: list[dict[str, Any]] = []
    notes: list[str] = []

    def keep(i: int, metrics: dict[str, float]) -> None:
        record = {"task": group.task, "policy": spec.label, "family": spec.family,
                  "training_seed": spec.training_seed if spec.family else "", "airframe": spec.airframe, "units": units,
                  "sweep": condition.sweep, "value": condition.value, "seed": group.seed + i, **metrics}
        records.append(record)
        if on_record is not None:
            on_record(record)

    venv = make_group_env(group)
    try:
        batch = policy_batch(group.task, spec, venv, group.seed)
        fly_batch(venv, batch, group.seed, [EpisodeMetrics(keep)])
    except (ValueError, RuntimeError) as error:
        notes.append(f"{group.task}/{spec.label}/{condition.sweep}={condition.value:g}: stopped after "
                     f"{len(records)} of {group.episodes} episodes: {type(error).__name__}: {error}")
    finally:
        venv.close()
    return GroupResult(group, sorted(records, key=lambda r: r["seed"]), notes)
