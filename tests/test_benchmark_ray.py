"""tailsitter-benchmark --backend ray: a real local Ray gives the local backend's table; the local
Ray it starts listens on loopback only and refuses a request without its token; a SIGTERMed Ray
run writes its tables and leaves no process behind; its arguments are checked."""

from __future__ import annotations

import csv
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tailsitter.scripts import benchmark as bench
from tailsitter.scripts.benchmarking import backends
from tailsitter.scripts.benchmarking.episodes import TIMING_METRICS

pytestmark = pytest.mark.slow  # a Ray cluster per test module (~3 min): `pytest -m slow`, run by `make test`

pytest.importorskip("ray")

ARGS = ["--tasks", "hover", "--baselines", "casau", "--agents", "--episodes", "2", "--seed", "4", "--no-progress"]
LOOPBACK = ("127.0.0.1", "[::ffff:127.0.0.1]", "[::1]")


@pytest.fixture(scope="module")
def local_ray():
    """The local Ray the benchmark starts (backends.start_ray), once for this module's tests."""
    handler = signal.getsignal(signal.SIGTERM)
    started = backends.start_ray(None)
    import ray

    yield ray
    backends.stop_ray(started)
    signal.signal(signal.SIGTERM, handler)  # ray.init installs its own


def _timeless(records):
    """Records without the wall-clock metrics (NaN, an undefined metric, as None: NaN != NaN)."""
    return [{k: None if v != v else v for k, v in r.items() if k not in TIMING_METRICS} for r in records]


def _rows(path):
    """summary.csv without the wall-clock columns (compute_ms and its interval)."""
    with path.open() as f:
        return [{k: v for k, v in r.items() if not k.startswith("compute_")} for r in csv.DictReader(f)]


def test_ray_backend_gives_the_same_table_as_the_local_backend(local_ray, tmp_path, monkeypatch):
    """2 rows (hover x casau, random) of 2 episodes: one batch each locally, and on Ray as batches of
    one aircraft (seeds 4 | 5, four Ray tasks): the same records and table (the random floor
    crashes: contact steps too)."""
    local = bench.run([*ARGS, "--out", str(tmp_path / "local")])
    chunks, _ = backends.plan_groups(["hover"], ["casau"], (), 2, 4, chunk=1)
    assert [(g.index, g.seed, g.episodes) for g in chunks] == [(0, 4, 1), (0, 5, 1), (1, 4, 1), (1, 5, 1)]
    monkeypatch.setattr(backends, "CHUNK_AIRCRAFT", 1)
    ray_run = bench.run([*ARGS, "--backend", "ray", "--out", str(tmp_path / "ray")])
    assert local_ray.is_initialized()  # a Ray the benchmark did not start is left running
    assert len(local["records"]) == len(ray_run["records"]) == 4
    reference = _timeless(local["records"])
    assert any(r["crashed"] for r in reference)
    assert _timeless(ray_run["records"]) == reference  # every episode, in the same order
    summary_local, summary_ray = _rows(tmp_path / "local" / "summary.csv"), _rows(tmp_path / "ray" / "summary.csv")
    assert summary_local == summary_ray and len(summary_local) == 2
    assert {r["policy"] for r in summary_ray} == {"casau", "random"}


def _descendants(pid: int) -> set[int]:
    """Every process under ``pid`` (from /proc)."""
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(entry.name))
    found, stack = set(), [pid]
    while stack:
        for child in children.get(stack.pop(), []):
            if child not in found:
                found.add(child)
                stack.append(child)
    return found


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_text().replace("\0", " ")
    except OSError:
        return ""


def _listeners(pids: set[int]) -> list[tuple[str, str]]:
    """(local address, process) of every TCP socket the processes ``pids`` listen on (``ss -ltnp``)."""
    out = subprocess.run(["ss", "-ltnpH"], capture_output=True, text=True, check=True).stdout
    found = []
    for line in out.splitlines():
        fields = line.split()
        if any(f"pid={pid}," in fields[-1] for pid in pids):
            found.append((fields[3].rsplit(":", 1)[0], fields[-1]))
    return found


@pytest.mark.skipif(shutil.which("ss") is None, reason="needs ss (iproute2)")
def test_the_local_ray_listens_on_loopback_only(local_ray):
    @local_ray.remote
    def worker_pid():
        return os.getpid()

    assert local_ray.get(worker_pid.remote()) in _descendants(os.getpid())  # a worker is up, and ours
    listeners = _listeners(_descendants(os.getpid()) | {os.getpid()})
    names = {process.split('"')[1] for _, process in listeners}
    assert {"gcs_server", "raylet"} <= names, listeners
    assert all(address in LOOPBACK for address, _ in listeners), listeners  # nothing on 0.0.0.0, ::, or the LAN


def test_the_local_ray_refuses_a_request_without_its_token(local_ray):
    import grpc
    from ray.core.generated import gcs_service_pb2, gcs_service_pb2_grpc

    assert backends.token_authentication()
    address = local_ray._private.worker.global_worker.node.gcs_address
    assert address.startswith("127.0.0.1:"), address
    stub = gcs_service_pb2_grpc.NodeInfoGcsServiceStub(grpc.insecure_channel(address))
    request = gcs_service_pb2.GetAllNodeInfoRequest()
    with pytest.raises(grpc.RpcError) as refused:
        stub.GetAllNodeInfo(request, timeout=10)
    assert refused.value.code() == grpc.StatusCode.UNAUTHENTICATED
    with pytest.raises(grpc.RpcError) as wrong:
        stub.GetAllNodeInfo(request, timeout=10, metadata=(("authorization", "Bearer " + "0" * 64),))
    assert wrong.value.code() == grpc.StatusCode.UNAUTHENTICATED
    token = os.environ["RAY_AUTH_TOKEN"]  # this run's own token (never written to disk)
    reply = stub.GetAllNodeInfo(request, timeout=10, metadata=(("authorization", f"Bearer {token}"),))
    assert len(reply.node_info_list) == 1


@pytest.mark.parametrize("when", ["starting", "flying"])
def test_a_sigterm_ends_the_ray_run_with_its_tables_and_no_process_left(when, tmp_path):
    """SIGTERM while Ray starts (nothing written yet) or while the groups fly (the tables of the
    finished episodes written): exit 143, no traceback, and after Ray's own shutdown no process of
    the run (gcs_server, raylet, agents, workers) is left."""
    out = tmp_path / "results"
    process = subprocess.Popen(
        [str(Path(sys.executable).parent / "tailsitter-benchmark"), "--tasks", "hover", "--baselines", "casau",
         "--agents", "--episodes", "2", "--sweep", "wind", "--backend", "ray", "--out", str(out),
         "--no-progress"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    started: set[int] = set()
    # a worker's process title names the task it runs: ray::IDLE while Ray starts, then the groups
    marker = "ray::" if when == "starting" else "ray::_fly_group_in_worker"
    deadline = time.monotonic() + 180
    try:
        while time.monotonic() < deadline and not any(marker in _cmdline(pid) for pid in started):
            started |= _descendants(process.pid)
            assert process.poll() is None, process.communicate()
            time.sleep(0.1)
        started |= _descendants(process.pid)
        process.send_signal(signal.SIGTERM)
        _, stderr = process.communicate(timeout=120)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 143, stderr
    assert "Traceback" not in stderr and "terminated (SIGTERM)" in stderr
    if when == "flying":
        assert "interrupted after" in (out / "benchmark.md").read_text() and (out / "summary.csv").is_file()
    else:
        assert not out.exists()
    assert len(started) >= 3  # gcs_server, raylet, agents, workers
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and any(Path(f"/proc/{pid}").exists() for pid in started):
        time.sleep(0.5)
    alive = {pid: _cmdline(pid)[:80] for pid in started if Path(f"/proc/{pid}").exists()}
    assert not alive, alive


def test_ray_auth_mode_disabled_is_refused_unless_allowed(monkeypatch, capsys, tmp_path):
    monkeypatch.setenv("RAY_AUTH_MODE", "disabled")
    with pytest.raises(SystemExit) as info:
        bench._checked_args(bench.build_parser(), ["--tasks", "hover", "--agents", "--backend", "ray",
                                                   "--out", str(tmp_path / "b")])
    err = capsys.readouterr().err
    assert info.value.code == 2 and "RAY_AUTH_MODE=disabled" in err and "--ray-allow-no-auth" in err
    bench._checked_args(bench.build_parser(), ["--tasks", "hover", "--agents", "--backend", "ray",
                                               "--ray-allow-no-auth", "--out", str(tmp_path / "b")])
    assert not (tmp_path / "b").exists()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("argv, message", [
    (["--ray-address", "auto"], "--ray-address needs --backend ray"),
    (["--ray-allow-no-auth"], "--ray-allow-no-auth needs --backend ray"),
    (["--backend", "ray", "--ray-address", "not an address"], "is not a Ray address"),
    (["--backend", "ray", "--ray-address", "127.0.0.1:{port}"], "no Ray cluster listening at 127.0.0.1"),
    (["--backend", "cloud"], "invalid choice: 'cloud'"),
])
def test_ray_arguments_are_checked_before_anything_flies(argv, message, monkeypatch, capsys, tmp_path):
    def no_flight(*args, **kwargs):
        raise AssertionError("flew although the arguments were bad")

    monkeypatch.setattr(backends, "fly_group", no_flight)
    monkeypatch.setattr(backends, "start_ray", no_flight)
    argv = [a.format(port=_free_port()) for a in argv]
    with pytest.raises(SystemExit) as exit_info:
        bench.main(["--tasks", "hover", "--agents", "--out", str(tmp_path / "b"), *argv])
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and "error:" in err and message in err and "Traceback" not in err, err
