"""The built wheel installs as ``tailsitter`` in a clean venv, finds its MJCF, makes an env, and its
compiled plugin loads on its own (``ldd`` resolves ``libmujoco``)."""

from __future__ import annotations

import subprocess
import sys
import sysconfig
import textwrap
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow  # builds the wheel, compiling the plugin (~1 min): `pytest -m slow`, run by `make test`
@pytest.mark.timeout(900)
def test_wheel_installs_in_a_clean_venv_and_makes_an_env(tmp_path):
    wheel_dir = tmp_path / "dist"
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "-w", str(wheel_dir), str(ROOT)],
        check=True,
    )
    (wheel,) = wheel_dir.glob("tailsitter-*.whl")
    with zipfile.ZipFile(wheel) as archive:
        names = set(archive.namelist())
    for agent in ("hover_ppo", "hover_ppo_randomized", "transition_ppo", "recovery_ppo", "recovery_ppo_noise_trained",
                  "path_following_ppo"):
        for name in ("meta.json", "policy.json", "policy.safetensors", "vecnormalize.json"):
            assert f"tailsitter/models/{agent}/{name}" in names, f"{agent}/{name} not in the wheel"
    assert not [n for n in names if n.endswith((".pkl", ".zip"))], "a pickle in the wheel"
    assert "tailsitter/setup.py" not in names, "the build script is installed as tailsitter.setup"
    assert "tailsitter/py.typed" in names, "no PEP 561 marker: type checkers ignore the annotations"
    assert any(n.endswith(".dist-info/licenses/LICENSE") or n.endswith(".dist-info/LICENSE") for n in names)
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    python = venv / "bin" / "python"
    # Dependencies come from this environment's site-packages through a .pth path entry; the
    # editable install's finder (a .pth *inside* that directory) is not executed that way, so
    # only the wheel can provide `tailsitter`.
    site = Path(subprocess.check_output([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], text=True).strip())
    (site / "deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    # ... except mujoco, which a real install puts beside tailsitter, where the compiled plugin's
    # RUNPATH looks for its libmujoco: linked in so that the venv has that layout
    import mujoco

    (site / "mujoco").symlink_to(Path(mujoco.__file__).resolve().parent, target_is_directory=True)
    subprocess.run([str(python), "-m", "pip", "install", "--quiet", "--no-deps", str(wheel)], check=True)
    script = textwrap.dedent(
        """
        import importlib.util, pathlib, sys
        import gymnasium as gym
        import tailsitter
        assert pathlib.Path(tailsitter.__file__).resolve().is_relative_to(pathlib.Path(sys.prefix).resolve()), tailsitter.__file__
        for bare in ("envs", "controllers", "scripts", "assets"):
            assert importlib.util.find_spec(bare) is None, f"bare top-level module {bare!r} installed"
        env = gym.make("TailSitter/Transition-v0")
        obs, info = env.reset(seed=0)
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        print("OK", obs.shape, tailsitter.__file__)
        try:
            import stable_baselines3  # noqa: F401
        except ImportError:
            print("no stable-baselines3: shipped agents not loaded")
        else:  # a shipped agent, by name, from a folder that has no models/ of its own
            from tailsitter.controllers.registry import make_policy
            from tailsitter.controllers.sb3_policy import agent_directory
            assert not pathlib.Path("models").exists()
            assert agent_directory("hover_ppo").resolve().is_relative_to(pathlib.Path(sys.prefix).resolve())
            env = gym.make("TailSitter/Hover-v0")
            policy = make_policy("hover_ppo", env)
            obs, info = env.reset(seed=0)
            action, _ = policy.predict(obs)
            assert action.shape == (2,), action
            print("AGENT", action.tolist())
        """
    )
    result = subprocess.run([str(python), "-c", script], cwd=tmp_path, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    # the compiled plugin finds the mujoco wheel's libmujoco on its own (its RUNPATH): ldd resolves
    # it, and an interpreter that imports nothing else loads the library
    find = "import importlib.util; print(importlib.util.find_spec('tailsitter.envs.physics._aero').origin)"
    library = subprocess.check_output([str(python), "-c", find], cwd=tmp_path, text=True).strip()
    assert Path(library).resolve().is_relative_to(venv.resolve()), library
    ldd = subprocess.run(["ldd", library], capture_output=True, text=True, check=True).stdout
    (line,) = [entry for entry in ldd.splitlines() if "libmujoco" in entry]
    assert "not found" not in line and "/mujoco/libmujoco.so" in line, line
    alone = ("import ctypes, sys; lib = ctypes.CDLL(sys.argv[1]); assert 'mujoco' not in sys.modules; "
             "print(lib.ts_mujoco_header_version())")
    loaded = subprocess.run([str(python), "-I", "-c", alone, library], cwd=tmp_path, capture_output=True, text=True)
    assert loaded.returncode == 0 and loaded.stdout.strip().isdigit(), loaded.stderr
    assert result.stdout.startswith("OK (12,)")
    assert "AGENT" in result.stdout or "no stable-baselines3" in result.stdout
    help_run = subprocess.run([str(venv / "bin" / "tailsitter-record"), "--help"], cwd=tmp_path, capture_output=True,
                              text=True)
    assert help_run.returncode == 0 and "default:" in help_run.stdout, help_run.stderr
