"""Agents run torch on one thread wherever the package runs a policy, unless the user says otherwise."""

from __future__ import annotations

import subprocess
import sys

import pytest

pytest.importorskip("stable_baselines3")


def _threads_after_loading(env: dict[str, str] | None = None) -> str:
    code = ("import torch; torch.set_num_threads(2); import gymnasium as gym, tailsitter; "
            "from tailsitter.controllers.registry import make_policy; "
            "make_policy('hover_ppo', gym.make('TailSitter/Hover-v0')); print(torch.get_num_threads())")
    import os

    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                          env={**os.environ, **(env or {})})
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout.strip()


def test_loading_an_agent_puts_torch_on_one_thread():
    assert _threads_after_loading({"TAILSITTER_TORCH_THREADS": ""}) == "1"


def test_the_user_may_say_otherwise():
    assert _threads_after_loading({"TAILSITTER_TORCH_THREADS": "0"}) == "2"  # 0: torch's own setting kept
    assert _threads_after_loading({"TAILSITTER_TORCH_THREADS": "3"}) == "3"


def test_bad_thread_counts_are_refused():
    from tailsitter.controllers.sb3_policy import use_torch_threads

    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError, match="torch threads"):
            use_torch_threads(bad)


def test_the_benchmark_takes_torch_threads():
    from tailsitter.scripts import benchmark as bench

    assert bench.build_parser().parse_args([]).torch_threads == 1
    assert bench.build_parser().parse_args(["--torch-threads", "0"]).torch_threads == 0
