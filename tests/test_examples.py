"""Every script in examples/ runs as a user runs it (a fresh interpreter, its own command line,
outputs in a temporary directory) and prints what it says it does."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

# each script with short arguments, and a pattern its output must show
RUNS = {
    # 6 s: Hover's success is the point held for its last 3 s (success_hold), which 4 s of flight do not give
    "one_env.py": (["--duration", "6"], r"300 steps \(6\.00 s\): success True, RMS position error 0\.\d+ m"),
    "custom_controller.py": (["--episodes", "2"], r"episode 1: 500 steps, success (True|False), return \d+\.\d"),
    "custom_task.py": ([], r"one aircraft: z_error -\d\.\d\d m after 1 s.*\n64 aircraft: mean z_error"),
    "many_aircraft_sb3.py": (["--timesteps", "2048", "--n-envs", "16"],
                             r"trained 2048 steps on 16 aircraft\nevaluation on 10 fresh seeds: return -?\d+\.\d ± \d+\.\d"),
    "benchmark.py": (["--episodes", "1", "--sweep-episodes", "1", "--out", "bench"],
                     r"\| casau \|.*\n\| hover_ppo \|.*\n\| random \|"),
    "recording.py": (["--duration", "1", "--out", "rec"],
                     r"rec/transition\.rrd: 250 steps.*\nrec/transition\.mp4: 26 frames at 25 fps"),
}


def test_every_example_is_run_here():
    assert {p.name for p in EXAMPLES.glob("*.py")} == set(RUNS)


SLOW = {"benchmark.py": "a real benchmark run: 18 episodes, about 20 s on an idle machine"}


@pytest.mark.parametrize("script", [pytest.param(name, marks=pytest.mark.slow) if name in SLOW else name
                                    for name in sorted(RUNS)])
def test_example_runs(script, tmp_path):
    args, expected = RUNS[script]
    result = subprocess.run([sys.executable, str(EXAMPLES / script), *args], cwd=tmp_path,
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-3000:]
    assert re.search(expected, result.stdout), result.stdout
