"""Where the benchmark flies: ``local`` (one group after the other here) or ``ray`` (a Ray task per group).

A group is up to :data:`CHUNK_AIRCRAFT` episodes of one (task, policy, sweep point), flown as a
batch of aircraft; more episodes than that are split into groups of consecutive seeds flown one
after the other (:func:`plan_groups`), so a large benchmark finishes episodes progressively and an
interrupt keeps every group that ended. Both backends run the same
:func:`~tailsitter.scripts.benchmarking.episodes.fly_group` on the same groups and return the
records in the groups' order (episodes by seed), so the same seeds give the same tables on either
(to the last digit; the wall-clock compute times aside).

A local Ray (no ``--ray-address``) is started for the run only (``ray.init(address="local")``,
never a cluster that happens to run here) with every server on the loopback address (Ray's own
single-machine switch, ``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0``, which makes Ray use 127.0.0.1 as
the node's address) and with token authentication on (``RAY_AUTH_MODE=token``) under a fresh
token of this run (``RAY_AUTH_TOKEN``, in the environment of this process and the ones Ray starts,
never written to disk); it refuses ``RAY_AUTH_MODE=disabled`` unless ``allow_no_auth``.
"""

from __future__ import annotations

import importlib.util
import logging
import os
import secrets
import signal
import socket
import threading
from collections.abc import Callable
from dataclasses import replace
from typing import Any

from tailsitter.scripts.benchmarking.conditions import Condition, sweep_conditions
from tailsitter.scripts.benchmarking.episodes import Group, GroupResult, fly_group
from tailsitter.scripts.benchmarking.policies import BASELINES, TASK_IDS, select_policies

BACKENDS = ("local", "ray")
CHUNK_AIRCRAFT = 50
"""The most aircraft flown as one batch by default (``--batch-aircraft``): K episodes of a (task,
policy, condition) beyond it are flown as batches of consecutive seeds one after the other
(aircraft ``i`` of a batch starting at seed ``s`` is reset with ``s + i``, as in one batch of K).
Every row of up to 50 episodes (the documented runs' size) is one batch, as before. Measured here,
beside other work (load 5 on 2 cores): 100 aircraft of Casau on Hover took 34 s, 40 took 10 s, 20
took 6 s.
Rows of more episodes than that are not bit for bit those of one batch of K: on Hover, 50 episodes
flown as batches of 20, 20, 10 gave the same records for Casau and the random floor except one
crash of the random floor (seed 38: tracking_max 1 ulp apart, the contact step of a simulation of
another size, see :data:`.episodes.FLEET_THREADS`), and for hover_ppo one episode (seed 48) whose
metrics differ: its batched network call rounds in float32 differently with another batch size,
and the flight grows the ulp."""


def chunked(group: Group, size: int = CHUNK_AIRCRAFT) -> list[Group]:
    """``group`` as groups of at most ``size`` aircraft of consecutive seeds (the same ``index``)."""
    if size < 1:
        raise ValueError(f"chunk size must be >= 1, got {size}")
    return [replace(group, episodes=min(size, group.episodes - start), seed=group.seed + start)
            for start in range(0, group.episodes, size)]


def plan_groups(tasks, baselines=BASELINES, agents=(), episodes: int = 20, seed: int = 0, sweeps=(),
                sweep_episodes: int | None = None, gust_direction=(0.0, 1.0), chunk: int | None = None,
                trust_code: bool = False) -> tuple[list[Group], list[str]]:
    """(every group to fly, one line per (task, policy) skipped): each task x fitting policy x
    condition (nominal, then the sweeps' points), in the order the tables list them, split into
    groups of at most ``chunk`` aircraft (default :data:`CHUNK_AIRCRAFT`; :func:`chunked`). ``trust_code``: agents saved as
    pickles may be loaded (their code runs)."""
    groups: list[Group] = []
    skipped: list[str] = []
    rows = 0  # a table row's index, shared by its chunks
    conditions = [(Condition(), episodes)] + [
        (c, sweep_episodes or episodes) for s in sweeps for c in sweep_conditions(s, gust_direction)]
    for task in tasks:
        if task not in TASK_IDS:
            raise ValueError(f"unknown task {task!r}; expected some of {sorted(TASK_IDS)}")
        specs, lines = select_policies(task, baselines, agents)
        if trust_code:
            specs = [replace(spec, trust_code=True) for spec in specs]
        skipped += lines
        for condition, k in conditions:
            for spec in specs:
                groups += chunked(Group(rows, task, spec, condition, k, seed), chunk or CHUNK_AIRCRAFT)
                rows += 1
    return groups, skipped


def run_local(groups: list[Group], on_record: Callable[[dict[str, Any]], None] | None = None) -> list[GroupResult]:
    """Fly the groups one after the other on this machine (each a vector env of K aircraft);
    ``on_record`` sees each episode as it ends."""
    return [fly_group(group, on_record) for group in groups]


def _fly_group_in_worker(group: Group) -> GroupResult:
    """A Ray task's body: one group, on the one CPU Ray gives it (as locally: ``FLEET_THREADS``)."""
    return fly_group(group)


def ray_problem(address: str | None, allow_no_auth: bool = False) -> str | None:
    """Why ``--backend ray`` cannot work here (Ray not installed; ``RAY_AUTH_MODE=disabled`` for a
    local Ray without ``allow_no_auth``; nothing listening at the host and port of ``address``,
    checked in 5 s, since Ray itself waits minutes), or None. Ray is not imported here."""
    if importlib.util.find_spec("ray") is None:
        return "--backend ray needs Ray: pip install 'tailsitter[ray]'"
    if address is None and os.environ.get("RAY_AUTH_MODE", "").lower() == "disabled" and not allow_no_auth:
        return ("--backend ray: RAY_AUTH_MODE=disabled would start a local Ray whose servers take requests from "
                "anyone who reaches them; unset it (token authentication), or pass --ray-allow-no-auth")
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


NO_CRASH_HANDLER = "RAY_DISABLE_FAILURE_SIGNAL_HANDLER"
"""Set before ``ray`` is first imported (Ray reads it then): Ray's C++ crash handler otherwise
takes SIGTERM (a stack dump, then an abort: exit -6) before the tool's own handler, which
finalises the outputs (exit 143)."""

LOCAL_RAY_ENV = {"RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0", "RAY_AUTH_MODE": "token"}
"""The environment of a local Ray: its single-machine mode (the node's address is 127.0.0.1, so
every server binds to loopback) and token authentication."""

_saved_env: dict[str, str | None] = {}
_keeper: dict[str, Any] = {}


class _QuietSigtermWarning(logging.Filter):
    def filter(self, record: logging.LogRecord) -> bool:
        return "SIGTERM handler is not set" not in record.getMessage()


def _init_in_keeper_thread(init_kwargs: dict[str, Any]) -> list[int]:
    """``ray.init`` in a thread that then waits until :func:`stop_ray` (the processes ray.init
    starts die with the THREAD that started them, Linux's PR_SET_PDEATHSIG), so that ray.init
    neither replaces this process's SIGTERM handler nor is interrupted half-way: a SIGINT or SIGTERM
    meanwhile is deferred and returned (Ray's C++ crash handler is off: :data:`NO_CRASH_HANDLER`)."""
    import ray

    deferred: list[int] = []
    main = threading.current_thread() is threading.main_thread()
    previous = {}
    if main:
        for signum in (signal.SIGINT, signal.SIGTERM):
            previous[signum] = signal.signal(signum, lambda number, frame: deferred.append(number))
    ready, release, failure = threading.Event(), threading.Event(), []
    quiet = _QuietSigtermWarning()
    logging.getLogger("ray._private.worker").addFilter(quiet)

    def keeper() -> None:
        try:
            ray.init(**init_kwargs)
        except BaseException as error:  # handed to the caller
            failure.append(error)
        ready.set()
        release.wait()

    thread = threading.Thread(target=keeper, name="ray-keeper", daemon=True)
    thread.start()
    try:
        while not ready.wait(0.1):
            pass
    finally:
        logging.getLogger("ray._private.worker").removeFilter(quiet)
        for signum, handler in previous.items():
            signal.signal(signum, handler)
    if failure:
        release.set()
        raise failure[0]
    _keeper["release"] = release
    return deferred


def start_ray(address: str | None, allow_no_auth: bool = False) -> bool:
    """Join the Ray cluster at ``address`` or, without one, start a local Ray for this run (a
    single node on the loopback address, token authentication on with a fresh token, no
    dashboard: see the module docstring); True if this call started or joined it (:func:`stop_ray`
    then ends or leaves it). Raises ``RuntimeError`` when the local Ray would run without token
    authentication and ``allow_no_auth`` is False."""
    import sys

    if "ray" in sys.modules and sys.modules["ray"].is_initialized():
        return False
    _saved_env.setdefault(NO_CRASH_HANDLER, os.environ.get(NO_CRASH_HANDLER))
    os.environ[NO_CRASH_HANDLER] = "1"  # read when ray is first imported
    if address is None:
        keys = list(LOCAL_RAY_ENV) + ["RAY_AUTH_TOKEN"]
        _saved_env.update({k: os.environ.get(k) for k in keys if k not in _saved_env})
        no_auth = os.environ.get("RAY_AUTH_MODE", "").lower() == "disabled" and allow_no_auth
        os.environ.update({k: v for k, v in LOCAL_RAY_ENV.items() if not (no_auth and k == "RAY_AUTH_MODE")})
        if not no_auth and not os.environ.get("RAY_AUTH_TOKEN_PATH"):
            os.environ["RAY_AUTH_TOKEN"] = secrets.token_hex(32)
    from ray._private import ray_constants

    single_machine = ray_constants.ENABLE_RAY_CLUSTER
    if address is None:
        ray_constants.ENABLE_RAY_CLUSTER = False  # read when Ray picks the node's address (ray imported earlier)
    try:
        deferred = _init_in_keeper_thread(dict(address=address or "local", include_dashboard=False,
                                               log_to_driver=False, logging_level=logging.WARNING))
    except BaseException:
        _restore_env()
        raise
    finally:
        ray_constants.ENABLE_RAY_CLUSTER = single_machine
    if deferred:  # SIGINT or SIGTERM while Ray started: stop it again, then act on the signal
        stop_ray(True)
        from tailsitter.scripts.cli import Terminated

        raise Terminated() if deferred[0] == signal.SIGTERM else KeyboardInterrupt()
    if address is None and not allow_no_auth and not token_authentication():
        stop_ray(True)
        raise RuntimeError("the local Ray runs without token authentication (this Ray has none, or it was "
                           "disabled); pass --ray-allow-no-auth to fly on it anyway")
    return True


def token_authentication() -> bool:
    """Whether the Ray this process is connected to checks its token (Ray's ``AuthenticationMode.TOKEN``)."""
    try:
        from ray._raylet import AuthenticationMode, get_authentication_mode
    except ImportError:  # a Ray without token authentication
        return False
    return get_authentication_mode() == AuthenticationMode.TOKEN


def _restore_env() -> None:
    for key, value in _saved_env.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value
    _saved_env.clear()


def stop_ray(started: bool) -> None:
    """End what :func:`start_ray` started (a local Ray's processes stop; a joined cluster is left)."""
    if started:
        import ray

        ray.shutdown()
        release = _keeper.pop("release", None)
        if release is not None:
            release.set()
        _restore_env()


def run_ray(groups: list[Group], on_record: Callable[[dict[str, Any]], None] | None = None) -> list[GroupResult]:
    """Fly each group as a Ray task (one CPU each) on the Ray that :func:`start_ray` joined; the
    records of a group reach ``on_record`` when its task returns (in the order tasks finish).
    The workers import ``tailsitter`` (installed there) and read agents from the paths given.
    On ``KeyboardInterrupt`` the tasks still running are cancelled; the results returned so far
    have been passed to ``on_record``."""
    import ray

    remote = ray.remote(num_cpus=1, max_retries=0)(_fly_group_in_worker)
    pending = {remote.remote(group): position for position, group in enumerate(groups)}
    results: dict[int, GroupResult] = {}
    try:
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                position = pending.pop(ref)
                result = ray.get(ref)
                results[position] = result
                for record in result.records:
                    if on_record is not None:
                        on_record(record)
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)
    return [results[i] for i in sorted(results)]
