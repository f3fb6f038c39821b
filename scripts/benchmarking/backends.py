"""Where the benchmark flies: ``local`` (one group after the other here) or ``ray`` (a Ray task per group).

A group is K episodes of one (task, policy, sweep point), flown as a batch of K aircraft. Both
backends run the same :func:`~tailsitter.scripts.benchmarking.episodes.fly_group` on the same
groups and return the records in the groups' order (episodes by seed), so the same seeds give the
same tables on either (to the last digit; the wall-clock compute times aside).
"""

from __future__ import annotations

import logging
import socket
from collections.abc import Callable
from typing import Any

from tailsitter.scripts.benchmarking.conditions import Condition, sweep_conditions
from tailsitter.scripts.benchmarking.episodes import Group, GroupResult, fly_group
from tailsitter.scripts.benchmarking.policies import BASELINES, TASK_IDS, select_policies

BACKENDS = ("local", "ray")


def plan_groups(tasks, baselines=BASELINES, agents=(), episodes: int = 20, seed: int = 0, sweeps=(),
                sweep_episodes: int | None = None, gust_direction=(0.0, 1.0)) -> tuple[list[Group], list[str]]:
    """(every group to fly, one line per (task, policy) skipped): each task x fitting policy x
    condition (nominal, then the sweeps' points), in the order the tables list them."""
    groups: list[Group] = []
    skipped: list[str] = []
    conditions = [(Condition(), episodes)] + [
        (c, sweep_episodes or episodes) for s in sweeps for c in sweep_conditions(s, gust_direction)]
    for task in tasks:
        if task not in TASK_IDS:
            raise ValueError(f"unknown task {task!r}; expected some of {sorted(TASK_IDS)}")
        specs, lines = select_policies(task, baselines, agents)
        skipped += lines
        for condition, k in conditions:
            for spec in specs:
                groups.append(Group(len(groups), task, spec, condition, k, seed))
    return groups, skipped


def run_local(groups: list[Group], on_record: Callable[[dict[str, Any]], None] | None = None) -> list[GroupResult]:
    """Fly the groups one after the other on this machine (each a vector env of K aircraft);
    ``on_record`` sees each episode as it ends."""
    return [fly_group(group, on_record) for group in groups]


def _fly_group_in_worker(group: Group) -> GroupResult:
    """A Ray task's body: one group, on the one CPU Ray gives it (as locally: ``FLEET_THREADS``)."""
    return fly_group(group)


def ray_problem(address: str | None) -> str | None:
    """Why ``--backend ray`` cannot work here (Ray not installed; nothing listening at the host and
    port of ``address``, checked in 5 s, since Ray itself waits minutes), or None."""
    try:
        import ray  # noqa: F401
    except ImportError:
        return "--backend ray needs Ray: pip install 'tailsitter[ray]'"
    if address is None or address == "auto":
        return None
    hostport = address.split("://", 1)[-1].rstrip("/")
    host, sep, port = hostport.rpartition(":")
    if not sep or not host or not port.isdigit():
        return f"--ray-address {address!r} is not a Ray address (host:port, ray://host:port or auto)"
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=5.0):
            pass
    except OSError as error:
        return (f"--ray-address: no Ray cluster listening at {host}:{port} ({error.strerror or error}); start one "
                "(`ray start --head`) or leave --ray-address out to start a local Ray for this run")
    return None


def start_ray(address: str | None) -> bool:
    """Join the Ray cluster at ``address`` or, without one, start a local Ray on this machine (a
    single node, no dashboard; Ray joins instead the cluster that ``RAY_ADDRESS`` or a running
    ``ray start`` names); True if this call started or joined it (:func:`stop_ray` then ends or
    leaves it)."""
    import ray

    if ray.is_initialized():
        return False
    ray.init(address=address, include_dashboard=False, log_to_driver=False, logging_level=logging.WARNING)
    return True


def stop_ray(started: bool) -> None:
    """End what :func:`start_ray` started."""
    if started:
        import ray

        ray.shutdown()


def run_ray(groups: list[Group], on_record: Callable[[dict[str, Any]], None] | None = None) -> list[GroupResult]:
    """Fly each group as a Ray task (one CPU each) on the Ray that :func:`start_ray` joined; the
    records of a group reach ``on_record`` when its task returns (in the order tasks finish).
    The workers import ``tailsitter`` (installed there) and read agents from the paths given.
    On ``KeyboardInterrupt`` the tasks still running are cancelled; the results returned so far
    have been passed to ``on_record``."""
    import ray

    remote = ray.remote(num_cpus=1, max_retries=0)(_fly_group_in_worker)
    pending = {remote.remote(group): group for group in groups}
    results: dict[int, GroupResult] = {}
    try:
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                group = pending.pop(ref)
                result = ray.get(ref)
                results[group.index] = result
                for record in result.records:
                    if on_record is not None:
                        on_record(record)
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)
    return [results[i] for i in sorted(results)]
