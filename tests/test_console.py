"""The console scripts: --version everywhere; a missing extra is one error line, exit 2, nothing created."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

import tailsitter
from tailsitter.scripts import console

PYTHON_M = ["bench_integrators", "bench_recording", "bench_scaling", "bench_throughput", "bench_training",
            "convert_agent", "plot_aerodynamics", "wind_sampling", "reproduce_pucci", "reproduce_casau",
            "reproduce_consolini"]


@pytest.mark.parametrize("prog", sorted(console.COMMANDS))
def test_every_console_script_has_version(prog, capsys):
    assert console.run(prog, ["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"{prog} {tailsitter.__version__}"


@pytest.mark.parametrize("name", PYTHON_M)
def test_every_python_m_script_has_version_and_a_consistent_name(name, capsys):
    module = importlib.import_module(f"tailsitter.scripts.{name}")
    with pytest.raises(SystemExit) as exit_:
        module.main(["--version"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out.strip()
    assert out == f"python -m tailsitter.scripts.{name} {tailsitter.__version__}", out


WITHOUT = """
import sys
for name in sys.argv[1].split(","):
    sys.modules[name] = None          # as if the extra were not installed
from tailsitter.scripts import console
sys.exit(console.run(sys.argv[2], sys.argv[3:]))
"""


def run_without(modules: str, prog: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", WITHOUT, modules, prog, *args], capture_output=True, text=True,
                          timeout=300)


def test_train_without_the_rl_extra_says_so_and_creates_nothing(tmp_path):
    out = tmp_path / "runs" / "hover_ppo"
    run = run_without("stable_baselines3", "tailsitter-train", "--env", "hover", "--timesteps", "100", "--out", str(out))
    assert run.returncode == 2, run.stderr
    errors = [line for line in run.stderr.splitlines() if "error:" in line]
    assert len(errors) == 1 and "Traceback" not in run.stderr
    assert "'rl' extra" in errors[0] and "pip install 'tailsitter[rl]'" in errors[0]
    assert errors[0].startswith("tailsitter-train: error:")
    assert not (tmp_path / "runs").exists()


def test_record_needs_the_rl_extra_only_for_an_agent(tmp_path):
    run = run_without("stable_baselines3", "tailsitter-record", "hover", "--policy", "hover_ppo", "--rrd",
                      str(tmp_path / "out" / "a.rrd"))
    assert run.returncode == 2 and "--policy hover_ppo (an SB3 agent) needs the 'rl' extra" in run.stderr
    assert not (tmp_path / "out").exists()
    assert console._record_needs(["hover", "--policy", "casau"]) == []
    assert console._record_needs(["hover", "--policy=./my_agent"]) == [("rl", "--policy ./my_agent (an SB3 agent)")]


def test_benchmark_on_ray_needs_the_ray_extra(tmp_path):
    run = run_without("ray", "tailsitter-benchmark", "--tasks", "hover", "--backend", "ray", "--out",
                      str(tmp_path / "bench"))
    assert run.returncode == 2 and "--backend ray needs the 'ray' extra" in run.stderr
    assert "pip install 'tailsitter[ray]'" in run.stderr and not (tmp_path / "bench").exists()
    assert console._benchmark_needs(["--backend", "local"]) == []
    assert console._benchmark_needs(["--agents", "a", "b", "--backend=ray"]) == [("ray", "--backend ray"),
                                                                                 ("rl", "--agents (SB3 agents)")]


def test_help_is_shown_even_without_an_extra():
    run = run_without("stable_baselines3", "tailsitter-train", "--help")
    assert run.returncode == 0 and "usage: tailsitter-train" in run.stdout
