"""A user's own task, defined here (outside the package) with the public API, flown through everything:
gymnasium.make and make_vec (the same flights), the viewers (its reference drawn), tailsitter-train
and tailsitter-benchmark; and the errors a bad task gets at registration."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import tailsitter  # noqa: F401
from tailsitter.envs.tasks import HoverTask, ReferenceGeometry, RewardWeights, Task, Tracking, register_task


@dataclass(frozen=True)
class ClimbConfig:
    """Climb ``climb`` metres from hover and hold the new altitude."""

    altitude: float = 10.0
    climb: float = 5.0
    duration: float = 4.0
    reset_noise: dict = field(default_factory=lambda: {"z": 0.5, "vz": 0.3})
    weights: RewardWeights = RewardWeights(position=0.2)


class ClimbTask(Task):
    """A task written from scratch: climb to the start altitude + ``climb`` and hold it."""

    name = "climb"
    env_id = "TestLab/Climb-v0"
    config_class = ClimbConfig
    default_airframe = "casau"
    observation_names = ("z_error",)
    tracking = Tracking("altitude error", "length")

    def default_state(self):
        return {"x": 0.0, "z": self.config.altitude, "theta": math.pi / 2, "vx": 0.0, "vz": 0.0, "q": 0.0}

    def start_episode(self, xp, s):
        return {"z_ref": s.z + self.config.climb}

    def observation(self, xp, t, s, ep):
        return (s.z - ep["z_ref"],)

    def tracking_error(self, xp, t, s, ep):
        return xp.abs(s.z - ep["z_ref"])

    def reward_terms(self, xp, t, s, ep, effort):
        w = self.config.weights
        return {"alive": w.alive, "altitude": -w.position * self.tracking_error(xp, t, s, ep),
                "attitude": -w.attitude * xp.abs(xp.wrap_angle(s.theta - math.pi / 2)), "effort": -w.effort * effort}

    def is_success(self, xp, t, s, ep):
        return (self.tracking_error(xp, t, s, ep) < 0.5) & (xp.abs(s.vz) < 0.5)

    def reference_geometry(self, start, ep, control_dt):
        return ReferenceGeometry(points=(("target", (start.x, float(ep["z_ref"]))),))

    def reference_values(self, t, ep):
        return {"z": float(ep["z_ref"])}


class GentleHover(HoverTask):
    """A shipped task with one reward term changed: pitch rate costs too."""

    name = "gentle_hover"
    env_id = "TestLab/GentleHover-v0"

    def reward_terms(self, xp, t, s, ep, effort):
        terms = super().reward_terms(xp, t, s, ep, effort)
        terms["pitch_rate"] = -0.05 * xp.abs(s.q)
        return terms


register_task(ClimbTask)
register_task(GentleHover)

CASES = ["TestLab/Climb-v0", "TestLab/GentleHover-v0"]


def _hover_actions(venv_or_env, n, steps, seed=0):
    af = venv_or_env.unwrapped.airframe
    rng = np.random.default_rng(seed)
    return [np.column_stack([rng.uniform(0.9, 1.15, n) * af.weight, rng.uniform(-0.2, 0.2, n)]) for _ in range(steps)]


@pytest.mark.parametrize("env_id", CASES)
def test_a_user_task_is_a_gymnasium_env_that_passes_the_checkers(env_id):
    from gymnasium.utils.env_checker import check_env

    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=0)
    assert env.unwrapped.observation_layout.names[-1] == ("z_error" if "Climb" in env_id else "theta_error")
    _, reward, _, _, info = env.step(np.array([16.0, 0.0], dtype=np.float32))
    assert reward == pytest.approx(sum(info["reward_terms"].values()), abs=1e-12)
    if "Gentle" in env_id:
        assert "pitch_rate" in info["reward_terms"]


@pytest.mark.parametrize("env_id", CASES)
def test_a_user_task_flies_the_same_in_the_single_and_the_vector_env(env_id):
    n, steps = 3, 400
    kwargs = {"sensor_noise": "casau", "wind": {"type": "gust", "amplitude": 3.0, "direction": (1, 0), "start": 1,
                                                "duration": 1}}
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    singles = [gym.make(env_id, **kwargs) for _ in range(n)]
    obs, _ = venv.reset(seed=5)
    for i, env in enumerate(singles):
        np.testing.assert_allclose(obs[i], env.reset(seed=5 + i)[0], rtol=0, atol=1e-12)
    done = [False] * n
    ended = 0
    for action in _hover_actions(venv, n, steps):
        obs, rewards, terminated, truncated, info = venv.step(action)
        for i, env in enumerate(singles):
            if done[i]:
                o, r, te, tr = env.reset()[0], 0.0, False, False
            else:
                o, r, te, tr, _ = env.step(action[i])
            done[i] = te or tr
            ended += done[i]
            np.testing.assert_allclose(obs[i], o, rtol=0, atol=1e-12)
            assert rewards[i] == pytest.approx(r, abs=1e-12) and (terminated[i], truncated[i]) == (te, tr)
    assert ended >= n  # the premise: episodes ended and restarted (4 s and 10 s episodes, 8 s flown)


def test_the_viewers_draw_a_user_tasks_reference(tmp_path):
    from tailsitter.envs.viewers.recording import RerunRecorder
    from tailsitter.envs.viewers.video import VideoRecorder

    env = VideoRecorder(RerunRecorder(gym.make("TestLab/Climb-v0"), tmp_path / "climb.rrd"), tmp_path / "climb.mp4",
                        width=160, height=96)
    env.reset(seed=0)
    base = env.unwrapped
    (name, (x, z)), = base.reference_geometry().points
    assert name == "target" and z == pytest.approx(base.start_state.z + 5.0)
    assert base.reference_values() == {"z": pytest.approx(z)}
    for action in _hover_actions(env, 1, 20):
        env.step(action[0])
    env.close()
    assert (tmp_path / "climb.mp4").stat().st_size > 1000
    rerun_chunk = pytest.importorskip("rerun.chunk")
    points = [chunk.to_record_batch().column("Points3D:positions").to_pylist()
              for chunk in rerun_chunk.RrdReader(tmp_path / "climb.rrd").stream().collect().stream()
              if chunk.entity_path == "/world/reference/target"]
    assert np.allclose(points[0][0][0], [x, 0.0, z], atol=1e-5)


def test_tailsitter_train_and_benchmark_take_a_user_task(tmp_path):
    pytest.importorskip("stable_baselines3")
    from tailsitter.scripts import benchmark, train

    agent = tmp_path / "climb_ppo"
    assert train.main(["--env", "TestLab/Climb-v0", "--timesteps", "4096", "--n-envs", "16", "--n-steps", "64",
                       "--eval-freq", "4096", "--eval-episodes", "2", "--out", str(tmp_path / "run"), "--export",
                       str(agent), "--export-which", "final", "--no-progress", "--seed", "3"]) == 0
    meta = json.loads((agent / "meta.json").read_text())
    assert meta["env_id"].endswith("TestLab/Climb-v0")
    out = tmp_path / "bench"
    assert benchmark.main(["--tasks", "climb", "--episodes", "3", "--agents", str(agent), "--out", str(out),
                           "--no-progress"]) == 0
    rows = list(csv.DictReader((out / "summary.csv").open()))
    assert {r["policy"] for r in rows if r["task"] == "climb"} >= {"random"} and len(rows) >= 2
    assert "altitude error" in (out / "benchmark.md").read_text()


def test_a_user_task_module_is_imported_by_module_colon_id(tmp_path):
    """`tailsitter-train --env module:Id` imports the user's module in a fresh process (Gymnasium's form)."""
    module = tmp_path / "my_lab_tasks.py"
    module.write_text(Path(__file__).read_text().split("register_task(ClimbTask)")[0].replace(
        "TestLab/Climb-v0", "MyLab/Climb-v0") + "register_task(ClimbTask)\n")
    code = ("import gymnasium as gym, tailsitter\nfrom tailsitter.envs import resolve_env_id\n"
            "env_id = resolve_env_id('my_lab_tasks:MyLab/Climb-v0')\n"
            "env = gym.make(env_id); obs, _ = env.reset(seed=0); print(env_id, obs.shape)")
    result = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=120,
                            env={**__import__("os").environ, "PYTHONPATH": str(tmp_path)})
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["MyLab/Climb-v0", "(8,)"]


# --- bad tasks: a clear error at registration ------------------------------------------------------


def _variant(**attributes):
    return type("Bad", (ClimbTask,), {"name": "bad_climb", "env_id": "TestLab/BadClimb-v0", **attributes})


@pytest.mark.parametrize("attributes, error, match", [
    ({"name": "Hover Task"}, ValueError, "name must be a lower-case identifier"),
    ({"env_id": "no version"}, ValueError, "env_id must be a Gymnasium id"),
    ({"default_airframe": "cessna"}, ValueError, "unknown airframe 'cessna'"),
    ({"observation_names": ("x",)}, ValueError, "repeat the state block"),
    ({"tracking": ("altitude", "m")}, TypeError, "tracking must be a Tracking"),
    ({"observation": lambda self, xp, t, s, ep: (s.z, s.x)}, ValueError, "returned 2 values for the 1"),
    ({"reward_terms": lambda self, xp, t, s, ep, effort: {"altitude": np.zeros(5)}}, ValueError,
     "reward term 'altitude' must be"),
    ({"reward_terms": lambda self, xp, t, s, ep, effort: {"crash": 0.0}}, ValueError, "other than 'crash'"),
    ({"metrics": {"nope": ("a metric", "length")}}, ValueError, "not in the episode memory"),
])
def test_a_bad_task_is_refused_at_registration(attributes, error, match):
    with pytest.raises(error, match=match):
        register_task(_variant(**attributes))


def test_a_task_without_a_required_method_or_fact_is_refused():
    class NoSuccess(Task):
        name, env_id, config_class, default_airframe = "no_success", "TestLab/NoSuccess-v0", ClimbConfig, "casau"
        observation_names, tracking = ("z_error",), Tracking("altitude error", "length")
        default_state = ClimbTask.default_state
        observation, tracking_error, reward_terms = ClimbTask.observation, ClimbTask.tracking_error, ClimbTask.reward_terms

    with pytest.raises(TypeError, match=r"does not define \['is_success'\]"):
        register_task(NoSuccess)
    with pytest.raises(ValueError, match="has no 'env_id'"):
        register_task(type("NoId", (Task,), {"name": "no_id"}))


def test_a_shipped_name_or_id_cannot_be_taken():
    with pytest.raises(ValueError, match="clash with the shipped task 'hover'"):
        register_task(_variant(name="hover"))
    with pytest.raises(ValueError, match="clash with the shipped task 'landing'"):
        register_task(_variant(env_id="TailSitter/Landing-v0"))
    with pytest.raises(ValueError, match="clash with the registered task 'climb'"):
        register_task(_variant(name="climb"))
    register_task(_variant(name="climb"), replace=True)  # a notebook cell run again
    register_task(ClimbTask, replace=True)
    assert gym.make("TestLab/Climb-v0").unwrapped.task.__class__ is ClimbTask
