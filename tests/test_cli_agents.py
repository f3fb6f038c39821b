"""Loading a saved agent: data files that cannot run code; one clear error naming the bad file;
agents for another airframe, task or control period are refused; shipped agents are found by name
from any folder (and only they: a bare name is never a folder of the working directory); a pickled
agent's code does not run without ``trust_code``; plain stable-baselines3 loads the shipped agents
as the README shows."""

from __future__ import annotations

import base64
import json
import pickle
import re
import shutil
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import tailsitter  # noqa: E402
from tailsitter.controllers.registry import make_policy, policy_env_kwargs, policy_requirements  # noqa: E402
from tailsitter.controllers.sb3_policy import (  # noqa: E402
    AgentLoadError,
    agent_directory,
    load_agent_files,
    load_sb3_policy,
    shipped_agents,
)

SHIPPED = Path(tailsitter.__file__).parent / "models"
ROOT = Path(tailsitter.__file__).parent
DATA_FILES = ("meta.json", "policy.json", "policy.safetensors", "vecnormalize.json")


@pytest.fixture
def agent(tmp_path):
    """A private copy of the shipped hover agent, to damage."""
    return Path(shutil.copytree(SHIPPED / "hover_ppo", tmp_path / "hover_copy"))


@pytest.fixture(scope="module")
def hover_env():
    return gym.make("TailSitter/Hover-v0")


def _refused(path, env, file_name: str, **kwargs) -> str:
    with pytest.raises(AgentLoadError) as info:
        load_sb3_policy(path, env, **kwargs)
    message = str(info.value)
    assert file_name in message, message
    assert isinstance(info.value, ValueError)  # callers that catch ValueError keep working
    return message


def test_shipped_agents_are_data_files_only():
    for name, directory in shipped_agents().items():
        files = sorted(p.name for p in directory.iterdir())
        assert files == sorted(DATA_FILES), (name, files)  # no model.zip, no vecnormalize.pkl


def test_missing_files_are_named(agent, hover_env, tmp_path):
    message = _refused(tmp_path / "nowhere", hover_env, "nowhere")
    assert "hover_ppo" in message  # says which shipped agents exist
    for name in DATA_FILES:
        damaged = Path(shutil.copytree(agent, tmp_path / f"without_{name}"))
        (damaged / name).unlink()
        _refused(damaged, hover_env, name)


@pytest.mark.parametrize("name", DATA_FILES)
def test_truncated_files_are_named(name, agent, hover_env):
    data = (agent / name).read_bytes()
    (agent / name).write_bytes(data[: len(data) // 2])
    _refused(agent, hover_env, name)


def test_mismatched_files_are_named(agent, hover_env, tmp_path):
    transition = SHIPPED / "transition_ppo"
    other = Path(shutil.copytree(agent, tmp_path / "mixed_stats"))
    shutil.copy(transition / "vecnormalize.json", other / "vecnormalize.json")  # 10 entries, the agent sees 8
    _refused(other, hover_env, "vecnormalize.json")
    other = Path(shutil.copytree(agent, tmp_path / "mixed_weights"))
    shutil.copy(transition / "policy.safetensors", other / "policy.safetensors")
    _refused(other, hover_env, "policy.safetensors")
    other = Path(shutil.copytree(agent, tmp_path / "mixed_policy"))
    shutil.copy(transition / "policy.json", other / "policy.json")
    _refused(other, hover_env, "policy")
    other = Path(shutil.copytree(agent, tmp_path / "wrong_algo"))
    meta = json.loads((other / "meta.json").read_text())
    (other / "meta.json").write_text(json.dumps({**meta, "algo": "sac"}))  # a PPO policy said to be SAC
    _refused(other, hover_env, "policy.json")
    spec = json.loads((agent / "policy.json").read_text())
    for key, value in (("policy_class", "os.system"), ("policy_kwargs", {"activation_fn": "builtins.eval"}),
                       ("observation_space", {"type": "Box", "shape": [8], "dtype": "object"})):
        other = Path(shutil.copytree(agent, tmp_path / f"policy_{key}"))
        (other / "policy.json").write_text(json.dumps({**spec, key: value}))
        assert key in _refused(other, hover_env, "policy.json")
    for i, (key, value) in enumerate((("algo", "dqn"), ("action_bounds", [[0.0], [1.0]]), ("observation_names", "x"),
                                      ("env_id", "TailSitter/Cruise-v0"), ("control_dt", True),
                                      ("action_bounds", [[True, 0], [1, 1]]))):
        other = Path(shutil.copytree(agent, tmp_path / f"bad_{i}_{key}"))
        (other / "meta.json").write_text(json.dumps({**meta, key: value}))
        message = _refused(other, hover_env, "meta.json")
        assert key in message


def test_control_dt_true_in_meta_json_is_not_read_as_one_second(agent):
    """``true`` is a JSON boolean, not 1 s: refused, naming the key (it was read as 1 s)."""
    meta = json.loads((agent / "meta.json").read_text())
    (agent / "meta.json").write_text(json.dumps({**meta, "control_dt": True}))
    with pytest.raises(AgentLoadError, match="control_dt"):
        policy_requirements(agent)


def test_agent_for_another_airframe_task_or_control_period_is_refused(agent):
    assert "airframe" in _refused(agent, gym.make("TailSitter/Hover-v0", airframe="pucci"), "meta.json")
    assert "task" in _refused(agent, gym.make("TailSitter/Recovery-v0"), "meta.json")
    assert "control period" in _refused(agent, gym.make("TailSitter/Hover-v0", control_dt=0.01), "meta.json")
    transition = gym.make("TailSitter/Transition-v0", airframe="casau")  # same airframe, other task
    assert "task" in _refused(agent, transition, "meta.json")


def test_shipped_agents_are_found_by_name_from_any_folder(tmp_path, monkeypatch, hover_env):
    monkeypatch.chdir(tmp_path)
    assert set(shipped_agents()) == {"hover_ppo", "hover_ppo_randomized", "transition_ppo", "recovery_ppo",
                                     "recovery_ppo_noise_trained", "path_following_ppo"}
    assert agent_directory("hover_ppo") == SHIPPED / "hover_ppo"
    policy = make_policy("hover_ppo", hover_env)
    obs, _ = hover_env.reset(seed=0)
    action, _ = policy.predict(obs)
    assert action.shape == (2,) and np.all(np.isfinite(action))
    assert policy_env_kwargs("transition_ppo") == {}  # what the agent was trained with
    with pytest.raises(AgentLoadError, match="hover_ppo"):
        agent_directory("hover_pp")


# --- untrusted agents ---------------------------------------------------------------------------


class _CreatesFile:
    """Unpickled, it opens (creates) a file: the payload of a crafted agent."""

    def __init__(self, path: Path):
        self.path = str(path)

    def __reduce__(self):
        return open, (self.path, "w")


def crafted_agents(tmp_path: Path) -> tuple[dict[str, Path], Path]:
    """Agent folders whose pickles would create ``marker`` when unpickled: an SB3 ``model.zip``
    (the payload in its ``data``, as SB3 serialises classes) and a ``vecnormalize.pkl`` next to
    the data files of the shipped hover agent."""
    marker = tmp_path / "code_ran"
    payload = pickle.dumps(_CreatesFile(marker))
    zipped = Path(shutil.copytree(SHIPPED / "hover_ppo", tmp_path / "crafted_zip"))
    for name in ("policy.json", "policy.safetensors", "vecnormalize.json"):
        (zipped / name).unlink()
    data = {"policy_class": {":type:": "<class 'abc.ABCMeta'>", ":serialized:": base64.b64encode(payload).decode()}}
    with zipfile.ZipFile(zipped / "model.zip", "w") as archive:
        archive.writestr("data", json.dumps(data))
    (zipped / "vecnormalize.pkl").write_bytes(payload)
    stats = Path(shutil.copytree(SHIPPED / "hover_ppo", tmp_path / "crafted_stats"))
    (stats / "vecnormalize.json").unlink()
    (stats / "vecnormalize.pkl").write_bytes(payload)
    return {"model.zip": zipped, "vecnormalize.pkl": stats}, marker


def test_a_crafted_pickle_does_not_run_without_the_opt_in(tmp_path, hover_env, capsys):
    from tailsitter.scripts import benchmark as bench
    from tailsitter.scripts import record as record_script

    agents, marker = crafted_agents(tmp_path)
    for file_name, folder in agents.items():
        message = _refused(folder, hover_env, file_name)
        assert "trust_code=True" in message and "--trust-agent-code" in message
        with pytest.raises(AgentLoadError):
            make_policy(str(folder), hover_env)
        for main, argv in ((bench.main, ["--tasks", "hover", "--baselines", "--agents", str(folder),
                                         "--out", str(tmp_path / "bench")]),
                           (record_script.main, ["hover", "--policy", str(folder), "--rrd", str(tmp_path / "r.rrd")])):
            with pytest.raises(SystemExit) as info:
                main(argv)
            err = capsys.readouterr().err
            assert info.value.code == 2 and "--trust-agent-code" in err and "Traceback" not in err, err
        assert not marker.exists(), f"the crafted {file_name} ran its code"
    assert not (tmp_path / "bench").exists() and not (tmp_path / "r.rrd").exists()
    # the payload is real: with the opt-in, unpickling runs it
    with pytest.raises(AgentLoadError):
        load_agent_files(agents["vecnormalize.pkl"], trust_code=True)
    assert marker.exists()


def test_a_folder_named_like_a_shipped_agent_does_not_shadow_it(tmp_path, monkeypatch, capsys):
    """A bare name is a shipped agent's; a folder of the working directory is reached only as a
    path. The benchmark's default --agents (the shipped names) never loads ./hover_ppo."""
    from tailsitter.scripts import benchmark as bench

    agents, marker = crafted_agents(tmp_path)
    work = tmp_path / "work"
    work.mkdir()
    shutil.copytree(agents["model.zip"], work / "hover_ppo")
    shutil.copytree(SHIPPED / "transition_ppo", work / "my_agent")
    monkeypatch.chdir(work)
    assert agent_directory("hover_ppo") == SHIPPED / "hover_ppo"
    with pytest.raises(AgentLoadError, match=re.escape("./my_agent")):
        agent_directory("my_agent")  # says how to give it
    assert agent_directory("./my_agent") == Path("my_agent")
    bench._checked_args(bench.build_parser(), ["--tasks", "hover", "--out", str(tmp_path / "b")])
    assert not marker.exists()
    with pytest.raises(SystemExit):  # as a path, the crafted folder is refused, its code not run
        bench._checked_args(bench.build_parser(), ["--tasks", "hover", "--agents", "./hover_ppo",
                                                   "--out", str(tmp_path / "b")])
    assert "--trust-agent-code" in capsys.readouterr().err and not marker.exists()


def _pickled_copy_of_the_shipped_hover_agent(directory: Path) -> Path:
    """The shipped hover agent saved as SB3 itself saves (PPO.save, VecNormalize.save): a user's
    own pickled agent."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from tailsitter.scripts.rl_configs import get_config
    from tailsitter.scripts.train_envs import make_training_env

    policy, normalizer, meta, source = load_agent_files("hover_ppo")
    config = get_config("hover", "ppo")
    venv = VecNormalize(DummyVecEnv([lambda: make_training_env(config)]), training=False, norm_reward=False)
    stats = json.loads((source / "vecnormalize.json").read_text())
    venv.obs_rms.mean, venv.obs_rms.var = np.array(stats["obs_mean"]), np.array(stats["obs_var"])
    venv.clip_obs, venv.epsilon = stats["clip_obs"], stats["epsilon"]
    model = PPO("MlpPolicy", venv, device="cpu", policy_kwargs={"net_arch": {"pi": [64, 64], "vf": [64, 64]},
                                                                 "log_std_init": -0.5})
    model.policy.load_state_dict(policy.state_dict())
    directory.mkdir()
    model.save(directory / "model.zip")
    venv.save(str(directory / "vecnormalize.pkl"))
    shutil.copy(source / "meta.json", directory / "meta.json")
    return directory


def test_a_trusted_pickled_agent_loads_with_the_opt_in_and_converts_to_the_same_actions(tmp_path, hover_env):
    from tailsitter.scripts import convert_agent

    pickled = _pickled_copy_of_the_shipped_hover_agent(tmp_path / "pickled")
    _refused(pickled, hover_env, "model.zip")  # no opt-in
    trusted = load_sb3_policy(pickled, hover_env, trust_code=True)
    shipped = load_sb3_policy("hover_ppo", hover_env)
    obs, _ = hover_env.reset(seed=3)
    observations = [obs]
    for _ in range(30):
        obs, *_ = hover_env.step(shipped.predict(obs)[0])
        observations.append(obs)
    observations = np.array(observations)
    np.testing.assert_array_equal(trusted.predict_batch(observations), shipped.predict_batch(observations))
    with pytest.raises(SystemExit) as info:  # the converter unpickles: it needs the opt-in too
        convert_agent.main([str(pickled), str(tmp_path / "converted")])
    assert info.value.code == 2 and not (tmp_path / "converted").exists()
    assert convert_agent.main([str(pickled), str(tmp_path / "converted"), "--trust-agent-code",
                               "--check-episodes", "1"]) == 0
    converted = load_sb3_policy(tmp_path / "converted", hover_env)
    np.testing.assert_array_equal(converted.predict_batch(observations), shipped.predict_batch(observations))
    assert sorted(p.name for p in (tmp_path / "converted").iterdir()) == sorted(DATA_FILES)


def test_plain_sb3_loading_as_in_the_readme_gives_the_same_action(hover_env):
    """The README's recipe, run as it is written there: SB3's own policy and VecNormalize rebuilt
    from the data files, flying the training wrappers."""
    readme = (ROOT / "README.md").read_text()
    match = re.search(r"Plain stable-baselines3 loads the model too.*?```python\n(.*?)```", readme, re.S)
    assert match, "the README's plain-SB3 snippet is gone"
    namespace: dict = {}
    exec(compile(match.group(1), "README.md", "exec"), namespace)  # noqa: S102  (our own README)
    venv, policy_sb3 = namespace["venv"], namespace["policy"]
    venv.seed(4)
    obs = venv.reset()
    normalised, _ = policy_sb3.predict(obs, deterministic=True)
    wrapped = venv.venv.envs[0]  # RescaleAction: its action() maps [-1, 1] to N, N·m
    policy = load_sb3_policy("hover_ppo", hover_env)
    obs_raw, _ = hover_env.reset(seed=4)  # the same start as the vector env's (seed 4)
    action, _ = policy.predict(obs_raw)
    np.testing.assert_allclose(action, wrapped.action(np.clip(normalised[0], -1, 1)), rtol=0, atol=1e-4)
