"""Stops that keep what was done, with real signals on the console scripts: SIGINT and SIGTERM
finalise every output (exit 130 / 143): the benchmark's tables of the finished episodes, a Rerun
recording that ``rerun rrd verify`` accepts and a playable video, both named ``.partial``; a
SIGKILLed run leaves no file under its final name (only ``.incomplete-<pid>`` ones)."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tailsitter.scripts import cli

BIN = Path(sys.executable).parent


def _start(argv: list[str]) -> subprocess.Popen:
    return subprocess.Popen([str(BIN / argv[0]), *argv[1:]], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))  # jobs may inherit SIG_IGN


def _wait_for(process: subprocess.Popen, ready, timeout: float = 180.0) -> None:
    deadline = time.monotonic() + timeout
    while not ready():
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, "the run did not get going in time"
        time.sleep(0.1)


def _stop(process: subprocess.Popen, signum: int) -> tuple[int, str]:
    process.send_signal(signum)
    try:
        _, stderr = process.communicate(timeout=120)
    finally:
        if process.poll() is None:
            process.kill()
    return process.returncode, stderr


def _incomplete(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*") if "incomplete" in p.name)


def _rows(path: Path) -> int:
    with path.open() as f:
        return len(list(csv.DictReader(f)))


@pytest.mark.parametrize("signum, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_stopped_benchmark_writes_the_tables_of_the_finished_episodes(signum, status, tmp_path):
    out = tmp_path / "results"
    process = _start(["tailsitter-benchmark", "--tasks", "hover", "--baselines", "casau", "--agents", "--episodes",
                      "2", "--sweep", "wind", "mass", "aero", "noise", "--out", str(out), "--no-progress"])

    def three_episodes() -> bool:
        writing = list(out.glob("episodes.incomplete-*.csv"))
        return bool(writing) and _rows(writing[0]) >= 3

    _wait_for(process, three_episodes)
    code, stderr = _stop(process, signum)
    assert code == status, stderr
    assert "Traceback" not in stderr and ("terminated (SIGTERM)" if status == 143 else "interrupted") in stderr
    kept = _rows(out / "episodes.csv")
    assert kept >= 3
    assert f"interrupted after {kept} episodes" in (out / "benchmark.md").read_text()
    with (out / "summary.csv").open() as f:
        assert sum(int(r["episodes"]) for r in csv.DictReader(f)) == kept
    assert not _incomplete(out)


def _recording(tmp_path: Path) -> tuple[subprocess.Popen, Path, Path]:
    """A long recorded flight (Recovery, 30 s of flight, with video), stopped once the video has frames."""
    rrd, mp4 = tmp_path / "flight.rrd", tmp_path / "flight.mp4"
    process = _start(["tailsitter-record", "recovery", "--policy", "casau", "--rrd", str(rrd), "--mp4", str(mp4),
                      "--width", "160", "--height", "96", "--no-progress"])

    def flying() -> bool:  # the video's encoder buffers its frames; the recording shows the flight going on
        return (any(tmp_path.glob("flight.incomplete-*.mp4"))
                and any(p.stat().st_size > 150_000 for p in tmp_path.glob("flight.incomplete-*.rrd")))

    _wait_for(process, flying)
    return process, rrd, mp4


def _frames(path: Path) -> int:
    import imageio.v2 as imageio

    with imageio.get_reader(str(path)) as reader:
        return sum(1 for _ in reader)


def test_sigterm_finalises_the_recording_and_the_video_as_partial(tmp_path):
    process, rrd, mp4 = _recording(tmp_path)
    code, stderr = _stop(process, signal.SIGTERM)
    assert code == 143, stderr
    assert "Traceback" not in stderr and "flight.partial.rrd" in stderr and "flight.partial.mp4" in stderr
    assert not rrd.exists() and not mp4.exists()  # nothing under the final names: the flight did not end
    partial_rrd, partial_mp4 = tmp_path / "flight.partial.rrd", tmp_path / "flight.partial.mp4"
    verify = subprocess.run([str(BIN / "rerun"), "rrd", "verify", str(partial_rrd)], capture_output=True, text=True,
                            timeout=120)
    assert verify.returncode == 0, verify.stderr  # closed properly: its footer is there
    assert 0 < _frames(partial_mp4) < 750  # what was recorded (30 s at 25 fps would be 750 frames)
    assert not _incomplete(tmp_path)


def test_sigkill_leaves_no_file_under_a_final_name(tmp_path):
    process, rrd, mp4 = _recording(tmp_path)
    code, _ = _stop(process, signal.SIGKILL)
    assert code == -signal.SIGKILL
    assert not rrd.exists() and not mp4.exists()
    assert not list(tmp_path.glob("*.partial.*"))
    left = _incomplete(tmp_path)
    assert {p.suffix for p in left} == {".rrd", ".mp4"}, left  # named as what they are: incomplete


def test_sigterm_keeps_the_training_run(tmp_path):
    out = tmp_path / "run"
    process = _start(["tailsitter-train", "--env", "hover", "--vec-env", "native", "--n-envs", "8", "--timesteps",
                      "10000000", "--checkpoint-freq", "2048", "--eval-freq", "1000000", "--no-progress",
                      "--out", str(out)])
    _wait_for(process, lambda: (out / "checkpoints").is_dir() and any((out / "checkpoints").iterdir()))
    code, stderr = _stop(process, signal.SIGTERM)
    assert code == 143, stderr
    assert "Traceback" not in stderr
    import gymnasium as gym

    from tailsitter.controllers.sb3_policy import load_sb3_policy

    policy = load_sb3_policy(out / "interrupted", gym.make("TailSitter/Hover-v0"))
    assert policy.meta["interrupted"] is True and policy.meta["timesteps"] >= 2048
    assert (out / "training_curve.png").is_file() and (out / "monitor" / "vector.monitor.csv").is_file()
    assert not _incomplete(out)


class _StopsAfter:
    """A policy that hovers, then raises KeyboardInterrupt (as Ctrl-C would) at its ``n``-th action."""

    def __init__(self, env, n: int):
        self.weight, self.n, self.calls = env.unwrapped.airframe.weight, n, 0

    def reset(self):
        pass

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        import numpy as np

        self.calls += 1
        if self.calls == self.n:
            raise KeyboardInterrupt
        return np.array([self.weight, 0.0]), state


def test_the_python_recorders_keep_an_interrupted_flight_as_partial(tmp_path):
    import gymnasium as gym

    import tailsitter  # noqa: F401
    from tailsitter.controllers.recorded_flights import record_rerun, record_video

    for record, name in ((record_rerun, "flight.rrd"), (record_video, "flight.mp4")):
        env = gym.make("TailSitter/Hover-v0")
        with pytest.raises(KeyboardInterrupt):
            record(env, _StopsAfter(env, 40), tmp_path / name)
        env.close()
        stem, suffix = name.split(".")
        assert not (tmp_path / name).exists() and (tmp_path / f"{stem}.partial.{suffix}").is_file()
    assert _frames(tmp_path / "flight.partial.mp4") >= 10  # 40 steps at 2 steps per frame
    assert not _incomplete(tmp_path)


@pytest.mark.parametrize("signum, error", [(signal.SIGINT, KeyboardInterrupt), (signal.SIGTERM, cli.Terminated)])
def test_a_signal_inside_a_held_block_waits_for_its_end(signum, error):
    """The benchmark writes an episode's row and keeps its record inside ``held()``: a stop signal
    arriving between the two (the race that once left 3 rows beside 'interrupted after 4') waits."""
    done = []
    with cli.stop_signals() as stop:
        with pytest.raises(error):
            with stop.held():
                os.kill(os.getpid(), signum)
                time.sleep(0.05)  # the handler has run by now: it must not have raised here
                done.append("row")
                done.append("record")
        assert done == ["row", "record"] and stop.received == signum
        with stop.held():  # a second signal is only counted, as before
            os.kill(os.getpid(), signum)
            time.sleep(0.05)
        assert stop.ignored == 1
