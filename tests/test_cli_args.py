"""Command-line tools: bad arguments are argparse errors (exit 2, no traceback), checked before
anything flies; outputs are never overwritten silently; ``--help`` explains every option with its
default; console scripts exit 0 on success."""

from __future__ import annotations

import argparse
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import pytest

import tailsitter  # noqa: F401
from tailsitter.envs import ENV_ALIASES, ENV_IDS, resolve_env_id
from tailsitter.scripts import benchmark as bench
from tailsitter.scripts import demo as demo_script
from tailsitter.scripts import record as record_script
from tailsitter.scripts import reproduce_casau, reproduce_consolini, reproduce_papers, reproduce_pucci
from tailsitter.scripts.benchmarking import backends as bench_backends

train_script = pytest.importorskip("tailsitter.scripts.train")

BIN = Path(sys.executable).parent


def _no_flight(*args, **kwargs):
    raise AssertionError("a simulation started although the arguments were bad")


@pytest.fixture
def grounded(monkeypatch):
    """Any attempt to fly (benchmark episode, recorded flight, demo, training) fails the test."""
    monkeypatch.setattr(bench_backends, "fly_group", _no_flight)
    monkeypatch.setattr(record_script, "fly", _no_flight)
    monkeypatch.setattr(train_script, "train", _no_flight)


def _usage_error(capsys, main, argv) -> str:
    """Run ``main(argv)``; it must exit with status 2 and an argparse ``error:`` line; returns stderr."""
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    err = capsys.readouterr().err
    assert exit_info.value.code == 2, err
    assert "error:" in err and "Traceback" not in err, err
    return err


# --- one table of env ids and aliases ----------------------------------------------------------


def test_one_alias_table_resolves_ids_and_aliases():
    for env_id in ENV_IDS:
        assert resolve_env_id(env_id) == env_id
    for alias, env_id in ENV_ALIASES.items():
        assert resolve_env_id(alias) == env_id and env_id in ENV_IDS
    assert resolve_env_id("Hover") == "TailSitter/Hover-v0"
    with pytest.raises(ValueError, match="hover"):  # the message lists what would be accepted
        resolve_env_id("cruise")


def test_record_accepts_the_aliases_train_accepts(grounded, tmp_path):
    parser = record_script.build_parser()
    for alias, env_id in ENV_ALIASES.items():
        assert parser.parse_args([alias]).env_id == env_id
        assert train_script.build_parser().parse_args(["--env", alias]).env == env_id
    assert bench.build_parser().parse_args(["--tasks", "pathfollowing", "TailSitter/Hover-v0"]).tasks == [
        "path_following", "hover"]


@pytest.mark.parametrize("name", ["record", "train", "benchmark"])
def test_unknown_env_is_a_usage_error(name, grounded, capsys, tmp_path):
    argv = {"record": ["cruise", "--rrd", str(tmp_path / "a.rrd")],
            "train": ["--env", "cruise", "--out", str(tmp_path / "run")],
            "benchmark": ["--tasks", "cruise", "--out", str(tmp_path / "b")]}[name]
    main = {"record": record_script.main, "train": train_script.main, "benchmark": bench.main}[name]
    err = _usage_error(capsys, main, argv)
    assert "cruise" in err and "hover" in err


# --- numbers out of range -----------------------------------------------------------------------


@pytest.mark.parametrize("argv", [["--seed", "-1"], ["--episodes", "0"], ["--episodes", "x"], ["--width", "0"],
                                  ["--max-fps", "0"], ["--max-fps", "nan"]])
def test_record_rejects_bad_numbers(argv, grounded, capsys, tmp_path):
    _usage_error(capsys, record_script.main, ["hover", "--rrd", str(tmp_path / "a.rrd"), *argv])


@pytest.mark.parametrize("argv", [["--seed", "-1"], ["--episodes", "0"], ["--sweep-episodes", "0"]])
def test_benchmark_rejects_bad_numbers(argv, grounded, capsys, tmp_path):
    _usage_error(capsys, bench.main, ["--tasks", "hover", "--out", str(tmp_path / "b"), *argv])


@pytest.mark.parametrize("argv", [["--timesteps", "0"], ["--n-envs", "0"], ["--seed", "-1"], ["--eval-freq", "0"],
                                  ["--eval-episodes", "0"], ["--checkpoint-freq", "0"], ["--timesteps", "1e3"]])
def test_train_rejects_bad_numbers(argv, grounded, capsys, tmp_path):
    _usage_error(capsys, train_script.main, ["--env", "hover", "--out", str(tmp_path / "run"), *argv])


def test_demo_and_reproduce_reject_bad_numbers(capsys, tmp_path):
    _usage_error(capsys, demo_script.main, ["--seed", "-1", "--out", str(tmp_path)])
    _usage_error(capsys, reproduce_casau.main, ["--seed", "-1", "--out", str(tmp_path)])
    _usage_error(capsys, reproduce_pucci.main, ["--control-dt", "0", "--out", str(tmp_path)])
    _usage_error(capsys, reproduce_consolini.main, ["--duration-scale", "-1", "--out", str(tmp_path)])


# --- outputs: writable, checked first, never overwritten silently -----------------------------------


@pytest.fixture
def blocker(tmp_path):
    """A regular file: any path below it cannot be created (whoever runs the test, root included)."""
    path = tmp_path / "a_file"
    path.write_text("not a folder")
    return path


def test_unwritable_outputs_are_usage_errors_before_any_flight(grounded, capsys, blocker, monkeypatch):
    monkeypatch.setattr(demo_script, "_fly_demo", _no_flight)
    monkeypatch.setattr(reproduce_papers, "_run_steps", _no_flight)
    cases = [
        (record_script.main, ["hover", "--rrd", str(blocker / "x.rrd")]),
        (record_script.main, ["hover", "--mp4", str(blocker / "x.mp4")]),
        (bench.main, ["--tasks", "hover", "--out", str(blocker / "results")]),
        (train_script.main, ["--env", "hover", "--out", str(blocker / "run")]),
        (train_script.main, ["--env", "hover", "--out", str(blocker.parent / "run"), "--export", str(blocker / "agent")]),
        (demo_script.main, ["--out", str(blocker / "demo")]),
        (reproduce_papers.main, ["--out", str(blocker / "papers")]),
    ]
    for main, argv in cases:
        err = _usage_error(capsys, main, argv)
        assert str(blocker) in err, err


def test_existing_outputs_need_overwrite(grounded, capsys, tmp_path, monkeypatch):
    rrd, mp4 = tmp_path / "old.rrd", tmp_path / "old.mp4"
    rrd.write_bytes(b"old")
    mp4.write_bytes(b"old")
    results = tmp_path / "results"
    results.mkdir()
    (results / "benchmark.md").write_text("old")
    run = tmp_path / "run"
    (run / "final").mkdir(parents=True)
    demo_out = tmp_path / "demo"
    demo_out.mkdir()
    (demo_out / "transition.rrd").write_bytes(b"old")
    for main, argv in [(record_script.main, ["hover", "--rrd", str(rrd)]),
                       (record_script.main, ["hover", "--mp4", str(mp4)]),
                       (bench.main, ["--tasks", "hover", "--out", str(results)]),
                       (train_script.main, ["--env", "hover", "--out", str(run)]),
                       (demo_script.main, ["--out", str(demo_out)])]:
        err = _usage_error(capsys, main, argv)
        assert "--overwrite" in err, err
    assert rrd.read_bytes() == b"old" and mp4.read_bytes() == b"old"
    assert (results / "benchmark.md").read_text() == "old" and (run / "final").is_dir()
    # with --overwrite the checks pass and the flight starts (here: the grounded stand-in)
    with pytest.raises(AssertionError, match="simulation started"):
        record_script.main(["hover", "--rrd", str(rrd), "--overwrite", "--no-progress"])
    with pytest.raises(AssertionError, match="simulation started"):
        bench.main(["--tasks", "hover", "--baselines", "--agents", "--out", str(results), "--overwrite",
                    "--no-progress"])


def test_an_empty_existing_results_folder_is_fine(grounded, tmp_path):
    (tmp_path / "results").mkdir()
    with pytest.raises(AssertionError, match="simulation started"):
        bench.main(["--tasks", "hover", "--baselines", "--agents", "--out", str(tmp_path / "results"), "--no-progress"])


# --- bad policies and agents ----------------------------------------------------------------------


def test_record_unknown_policy_and_corrupted_agent_are_usage_errors(grounded, capsys, tmp_path):
    err = _usage_error(capsys, record_script.main, ["hover", "--policy", "nope", "--rrd", str(tmp_path / "a.rrd")])
    assert "nope" in err and "hover_ppo" in err  # the message lists the names that exist
    agent = tmp_path / "broken"
    shutil.copytree(Path(tailsitter.__file__).parent / "models" / "hover_ppo", agent)
    (agent / "policy.safetensors").write_bytes(b"\x08\x00 truncated")
    for main, argv in [(record_script.main, ["hover", "--policy", str(agent), "--rrd", str(tmp_path / "b.rrd")]),
                       (bench.main, ["--tasks", "hover", "--agents", str(agent), "--out", str(tmp_path / "results")])]:
        err = _usage_error(capsys, main, argv)
        assert "policy.safetensors" in err and "Traceback" not in err
    err = _usage_error(capsys, bench.main, ["--tasks", "hover", "--agents", str(tmp_path / "missing"),
                                            "--out", str(tmp_path / "results")])
    assert "missing" in err


def test_record_bad_env_kwarg_is_a_usage_error(grounded, capsys, tmp_path):
    for argv in (["--env-kwarg", "novalue"], ["--airframe", "zeppelin"], ["--env-kwarg", "control_dt=-1"]):
        _usage_error(capsys, record_script.main, ["hover", "--rrd", str(tmp_path / "a.rrd"), *argv])


# --- Rerun viewer targets ---------------------------------------------------------------------------


def test_spawn_without_a_display_is_refused_before_flying(grounded, capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    err = _usage_error(capsys, record_script.main, ["hover", "--spawn"])
    assert "display" in err.lower() and "--rrd" in err


def test_connect_without_a_server_is_refused_before_flying(grounded, capsys):
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    err = _usage_error(capsys, record_script.main, ["hover", "--connect", f"rerun+http://127.0.0.1:{port}/proxy"])
    assert f"127.0.0.1:{port}" in err
    err = _usage_error(capsys, record_script.main, ["hover", "--connect", "not a url"])
    assert "not a url" in err


def test_connect_to_a_listening_server_passes_the_check():
    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen(1)
        port = server.getsockname()[1]
        assert record_script.viewer_problem(False, f"rerun+http://127.0.0.1:{port}/proxy") is None
    assert record_script.viewer_problem(False, None) is None


# --- --help -------------------------------------------------------------------------------------------

PARSERS = {
    "tailsitter-record": record_script.build_parser,
    "tailsitter-demo": demo_script.build_parser,
    "tailsitter-benchmark": bench.build_parser,
    "tailsitter-train": train_script.build_parser,
    "tailsitter-reproduce": reproduce_papers.build_parser,
    "reproduce_pucci": reproduce_pucci.build_parser,
    "reproduce_casau": reproduce_casau.build_parser,
    "reproduce_consolini": reproduce_consolini.build_parser,
}


@pytest.mark.parametrize("name", sorted(PARSERS))
def test_help_explains_every_option_and_its_default(name):
    parser = PARSERS[name]()
    if name.startswith("tailsitter-"):
        assert parser.prog == name
    formatter = parser._get_formatter()
    text = parser.format_help()
    for action in parser._actions:
        if isinstance(action, (argparse._HelpAction, argparse._VersionAction)):
            continue
        assert action.help and action.help != argparse.SUPPRESS, f"{name}: {action.dest} has no help"
        shown = formatter._get_help_string(action)
        assert "%(default)" in shown or "default" in shown.lower(), f"{name}: {action.dest} does not show its default"
        for option in action.option_strings:
            assert option in text
    assert "default:" in text


# --- exit status --------------------------------------------------------------------------------------


def test_console_scripts_exit_0_on_success(tmp_path):
    """The installed entry point (``sys.exit(main())``) of a short benchmark exits 0."""
    result = subprocess.run(
        [str(BIN / "tailsitter-benchmark"), "--tasks", "hover", "--baselines", "--agents", "--episodes", "1",
         "--out", str(tmp_path / "b"), "--no-progress"], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "b" / "benchmark.md").is_file()
    result = subprocess.run([str(BIN / "tailsitter-record"), "hover", "--seed", "-1"], capture_output=True,
                            text=True, timeout=300)
    assert result.returncode == 2 and "error:" in result.stderr and "Traceback" not in result.stderr


def test_main_functions_return_exit_codes_and_run_returns_results(tmp_path):
    assert bench.main(["--tasks", "hover", "--baselines", "--agents", "--episodes", "1", "--out",
                       str(tmp_path / "b"), "--no-progress"]) == 0
    result = bench.run(["--tasks", "hover", "--baselines", "--agents", "--episodes", "1", "--out",
                        str(tmp_path / "c"), "--no-progress"])
    assert isinstance(result, dict) and result["records"] and not result["interrupted"]


# --- units in summaries ---------------------------------------------------------------------------


def test_record_summary_of_the_pvtol_airframe_is_in_normalised_units():
    import gymnasium as gym

    from tailsitter.scripts import cli

    assert cli.unit_system(gym.make("TailSitter/PathFollowing-v0").unwrapped.airframe) == "normalised"
    assert cli.unit_system(gym.make("TailSitter/Hover-v0").unwrapped.airframe) == "SI"
    fields = dict(episode=0, seed=0, steps=10, time=0.2, episode_return=1.0, terminated=False, truncated=True,
                  reason="time limit", is_success=False, final_speed=1.0, final_pitch_deg=90.0, altitude_change=0.1,
                  distance=0.2, max_thrust_to_weight=1.0, mean_tracking_error=0.01)
    normalised = record_script.EpisodeSummary(**fields, units="normalised").line()
    assert "m/s" not in normalised and " m," not in normalised and " s," not in normalised
    assert "norm." in normalised and "normalised units" in normalised
    si = record_script.EpisodeSummary(**fields).line()
    assert "1.00 m/s" in si and "+0.10 m" in si and "0.20 s" in si


# --- a rejected argument leaves nothing behind -------------------------------------------------------


@pytest.mark.parametrize("main, argv, names", [
    (lambda a: train_script.main(a), ["--env", "hover", "--tensorboard", "/proc/nope/x"], "--tensorboard"),
    (lambda a: train_script.main(a), ["--env", "hover", "--export", "/proc/nope/agent"], "--export"),
    (lambda a: train_script.main(a), ["--env", "hover", "--n-envs", "2", "--hp", "batch_size=1"], "--hp"),
    (lambda a: record_script.main(a), ["hover", "--policy", "random", "--policy-kwarg", "seed=-1"], "seed"),
    (lambda a: record_script.main(a), ["hover", "--policy", "nope"], "nope"),
    (lambda a: bench.main(a), ["--tasks", "hover", "--agents", "./nowhere"], "nowhere"),
])
def test_a_rejected_argument_is_named_and_leaves_no_file_or_folder(main, argv, names, capsys, tmp_path, monkeypatch):
    """Exit 2 naming the argument, no traceback, and the working directory as it was: no runs/,
    out/record/ or results/ folder (today's defects: a traceback with status 1 after folders were
    made, or an empty out/record/ or runs/ folder)."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(bench_backends, "fly_group", _no_flight)
    monkeypatch.setattr(record_script, "fly", _no_flight)
    monkeypatch.setattr(train_script, "train", _no_flight)
    err = _usage_error(capsys, main, argv)
    assert names in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == [], list(tmp_path.rglob("*"))
