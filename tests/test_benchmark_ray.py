"""tailsitter-benchmark --backend ray: a real local Ray gives the local backend's table; its arguments are checked."""

from __future__ import annotations

import csv
import socket

import pytest

from tailsitter.scripts import benchmark as bench
from tailsitter.scripts.benchmarking import backends
from tailsitter.scripts.benchmarking.episodes import TIMING_METRICS

pytest.importorskip("ray")

ARGS = ["--tasks", "hover", "recovery", "--baselines", "casau", "--agents", "--episodes", "2", "--seed", "4",
        "--no-progress"]


def _rows(path):
    """summary.csv without the wall-clock columns (compute_ms and its interval)."""
    with path.open() as f:
        return [{k: v for k, v in r.items() if not k.startswith("compute_")} for r in csv.DictReader(f)]


def test_ray_backend_gives_the_same_table_as_the_local_backend(tmp_path):
    """4 groups (hover, recovery x casau, random) as 4 Ray tasks on a local Ray of this machine."""
    local = bench.run([*ARGS, "--out", str(tmp_path / "local")])
    ray_run = bench.run([*ARGS, "--backend", "ray", "--out", str(tmp_path / "ray")])
    import ray

    assert not ray.is_initialized()  # the Ray it started is stopped
    assert len(local["records"]) == len(ray_run["records"]) == 8
    timeless = [[{k: None if v != v else v for k, v in r.items() if k not in TIMING_METRICS} for r in run["records"]]
                for run in (local, ray_run)]  # (NaN, an undefined metric, as None: NaN != NaN)
    assert timeless[0] == timeless[1]  # every episode, in the same order
    summary_local, summary_ray = _rows(tmp_path / "local" / "summary.csv"), _rows(tmp_path / "ray" / "summary.csv")
    assert summary_local == summary_ray and len(summary_local) == 4
    assert {r["policy"] for r in summary_ray} == {"casau", "random"}
    with (tmp_path / "ray" / "episodes.csv").open() as f:
        assert len(list(csv.DictReader(f))) == 8


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("argv, message", [
    (["--ray-address", "auto"], "--ray-address needs --backend ray"),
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
