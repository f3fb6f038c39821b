"""tailsitter-train: short runs (SB3's DummyVecEnv, and the native vector env through SB3VecEnv)
save agents that fly single envs through the Policy interface."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import tailsitter  # noqa: F401
from tailsitter.controllers.sb3_policy import load_sb3_policy
from tailsitter.scripts import train as train_script
from tailsitter.scripts.rl_configs import CONFIGS, get_config


@pytest.fixture(scope="module")
def hover_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("hover_ppo")
    code = train_script.main([
        "--env", "hover", "--algo", "ppo", "--vec-env", "dummy", "--timesteps", "2048", "--eval-freq", "1024",
        "--eval-episodes", "1",
        "--checkpoint-freq", "1024", "--no-progress", "--out", str(out), "--export", str(out / "exported"),
    ])
    assert code == 0  # the console script's exit status: sys.exit(main())
    return out, json.loads((out / "final" / "meta.json").read_text())


def test_short_run_writes_agent_curve_and_checkpoints(hover_run):
    out, record = hover_run
    assert record["timesteps"] >= 2048
    for sub in ("final", "best", "exported"):
        names = sorted(p.name for p in (out / sub).iterdir())
        # data files only: nothing that is unpickled (runs code) when loaded
        assert names == ["meta.json", "policy.json", "policy.safetensors", "vecnormalize.json"], (sub, names)
    checkpoints = sorted((out / "checkpoints").iterdir(), key=lambda p: int(p.name.split("_")[1]))
    # an agent folder every 1024 steps (16 steps of 64 workers)
    assert [p.name for p in checkpoints] == [f"ppo_{1024 * k}_steps" for k in range(1, 9)], checkpoints
    load_sb3_policy(checkpoints[0], gym.make("TailSitter/Hover-v0"))
    assert (out / "eval" / "evaluations.npz").is_file()
    # every output has its final name: no temporary file or folder is left
    leftovers = [p for p in out.rglob("*") if "incomplete" in p.name or "replaced" in p.name]
    assert not leftovers, leftovers
    assert sorted(p.name for p in (out / "monitor").iterdir()) == sorted(f"worker{i}.monitor.csv" for i in range(64))
    curve = out / "training_curve.png"
    assert curve.is_file() and curve.stat().st_size > 10_000
    meta = json.loads((out / "final" / "meta.json").read_text())
    assert meta["algo"] == "ppo" and meta["env_id"] == "TailSitter/Hover-v0"
    assert meta["wall_time_s"] > 0


def test_loaded_agent_acts_in_physical_units_within_bounds(hover_run):
    out, _ = hover_run
    env = gym.make("TailSitter/Hover-v0")
    policy = load_sb3_policy(out / "exported", env)
    low, high = env.action_space.low, env.action_space.high
    obs, _ = env.reset(seed=3)
    policy.reset()
    thrusts = []
    for _ in range(50):
        action, state = policy.predict(obs)
        assert state is None
        assert action.shape == (2,) and np.all(np.isfinite(action))
        assert np.all(action >= low) and np.all(action <= high)
        thrusts.append(action[0])
        obs, _, terminated, truncated, info = env.step(action)
        assert not info["action_clipped"]
        if terminated or truncated:
            obs, _ = env.reset(seed=4)
    # physical units: a thrust in newtons of the order of the weight, not a number in [-1, 1]
    assert max(thrusts) > 1.5


def test_policy_applies_the_training_pipeline_exactly(hover_run):
    """Raw obs -> policy == wrapped obs -> VecNormalize -> model -> RescaleAction, for the same state."""
    out, _ = hover_run
    agent = out / "final"
    meta = json.loads((agent / "meta.json").read_text())
    config = get_config("hover", "ppo").with_changes(drop_observations=tuple(meta["drop_observations"]))
    raw = gym.make("TailSitter/Hover-v0")
    wrapped = train_script.make_training_env(config)
    policy = load_sb3_policy(agent, raw)
    obs_raw, _ = raw.reset(seed=11)
    obs_agent, _ = wrapped.reset(seed=11)
    assert obs_agent.shape == (raw.observation_space.shape[0] - len(meta["drop_observations"]),)
    for _ in range(20):
        expected_normalised, _ = policy.model.predict(
            policy._normalizer.normalize_obs(obs_agent).astype(np.float32), deterministic=True)
        rescale = wrapped.env  # Monitor(RescaleAction(...)): the wrapper the agent trained through
        assert isinstance(rescale, gym.wrappers.RescaleAction)
        expected = rescale.action(np.clip(expected_normalised, -1, 1))
        action, _ = policy.predict(obs_raw)
        np.testing.assert_allclose(action, expected, rtol=0, atol=1e-5)
        obs_raw, *_ = raw.step(action)
        obs_agent, *_ = wrapped.step(np.clip(expected_normalised, -1, 1))
        np.testing.assert_array_equal(obs_raw[policy._kept], obs_agent)


def test_loader_refuses_an_agent_for_another_env(hover_run):
    out, _ = hover_run
    with pytest.raises(ValueError, match="task"):
        load_sb3_policy(out / "final", gym.make("TailSitter/Transition-v0"))
    with pytest.raises(ValueError, match="not a saved agent"):
        load_sb3_policy(out / "eval", gym.make("TailSitter/Hover-v0"))


def test_sac_short_run(tmp_path):
    config = get_config("hover", "sac").with_changes(
        total_timesteps=600, eval_freq=600, eval_episodes=1, checkpoint_freq=600,
        hyperparams={**get_config("hover", "sac").hyperparams, "learning_starts": 200, "buffer_size": 1000},
    )
    record = train_script.train(config, tmp_path, seed=1, progress=False)
    assert record["algo"] == "sac"
    env = gym.make("TailSitter/Hover-v0")
    policy = load_sb3_policy(tmp_path / "final", env)
    obs, _ = env.reset(seed=0)
    action, _ = policy.predict(obs)
    assert action.shape == (2,) and np.all(action >= env.action_space.low) and np.all(action <= env.action_space.high)


def test_every_env_id_has_ppo_and_sac_configs():
    from tailsitter.envs import ENV_IDS

    for env_id in ENV_IDS:
        for algo in ("ppo", "sac", "td3"):
            config = get_config(env_id, algo)
            env = gym.make(env_id)
            names = env.unwrapped.observation_layout.names
            assert set(config.drop_observations) <= set(names)
    # a user's task (a test file may have registered one) flies the generic configs
    package_ids = [env_id for env_id in ENV_IDS if env_id.startswith("TailSitter/")]
    assert {key[0] for key in CONFIGS} == set(package_ids)
    assert len(CONFIGS) == 2 * len(package_ids)
    with pytest.raises(ValueError, match="unknown env"):
        get_config("cruise", "ppo")
    with pytest.raises(ValueError, match="unknown algorithm"):
        get_config("hover", "dqn")


def test_agent_keeps_its_trained_action_bounds_in_a_stronger_airframe(hover_run):
    out, _ = hover_run
    casau = gym.make("TailSitter/Hover-v0").unwrapped.airframe
    stronger = gym.make("TailSitter/Hover-v0", airframe=casau.with_changes(torque_max=2 * casau.torque_max))
    policy = load_sb3_policy(out / "final", stronger)
    assert policy.meta["narrower_than_env"]
    obs, _ = stronger.reset(seed=0)
    for _ in range(30):
        action, _ = policy.predict(obs)
        assert abs(action[1]) <= casau.torque_max + 1e-6
        obs, *_ = stronger.step(action)
    weaker = gym.make("TailSitter/Hover-v0", airframe=casau.with_changes(torque_max=0.5 * casau.torque_max))
    with pytest.raises(ValueError, match="wider than the env"):
        load_sb3_policy(out / "final", weaker)


def test_meta_records_task_and_control_period(hover_run):
    _, record = hover_run
    assert record["task"] == "hover" and record["control_dt"] == pytest.approx(0.02)
    assert record["airframe"] == "casau"


def test_run_returns_the_record_and_refuses_to_overwrite(hover_run, capsys):
    out, _ = hover_run
    with pytest.raises(SystemExit) as info:
        train_script.run(["--env", "hover", "--out", str(out), "--no-progress"])
    assert info.value.code == 2 and "--overwrite" in capsys.readouterr().err
    with pytest.raises(SystemExit):  # the export folder is checked as well
        train_script.run(["--env", "hover", "--out", str(out / "new"), "--export", str(out / "exported")])


def test_interrupted_training_exits_130_without_traceback(tmp_path, monkeypatch, capsys):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(train_script, "train", interrupted)
    assert train_script.main(["--env", "hover", "--out", str(tmp_path / "run"), "--no-progress"]) == 130
    err = capsys.readouterr().err
    assert "interrupted" in err and "Traceback" not in err


@pytest.fixture(scope="module")
def native_run(tmp_path_factory):
    """PPO on 8 aircraft of the native vector env, through the command line."""
    out = tmp_path_factory.mktemp("hover_ppo_native")
    code = train_script.main([
        "--env", "hover", "--n-envs", "8", "--n-steps", "256", "--timesteps", "2048", "--eval-freq", "1024",
        "--eval-episodes", "2",
        "--checkpoint-freq", "1024", "--no-progress", "--out", str(out),
    ])
    assert code == 0
    return out, json.loads((out / "final" / "meta.json").read_text())


def test_native_run_records_its_vectorisation(native_run):
    out, record = native_run
    vec = record["vectorization"]
    assert vec["vec_env"] == "native" and vec["n_envs"] == 8 and record["config"]["n_envs"] == 8
    assert vec["stack"].startswith("VecNormalize > VecMonitor > SB3VecEnv >")
    assert vec["stack"].endswith("KeepObservationEntries > TailSitterVectorEnv")
    assert "SameStep" not in vec["autoreset"] and vec["nthread"] >= 1
    assert vec["eval"].endswith("TailSitterVectorEnv")
    # --n-steps per worker: one rollout of 256 x 8
    assert record["config"]["hyperparams"]["n_steps"] == 256 and record["timesteps"] == 2048
    assert 0 < record["env_step_time_s"] < record["wall_time_s"]
    assert (out / "monitor" / "vector.monitor.csv").is_file()
    assert (out / "eval" / "evaluations.npz").is_file() and (out / "best" / "policy.safetensors").is_file()
    assert np.load(out / "eval" / "evaluations.npz")["results"].shape == (2, 2)  # 2 evaluations x 2 episodes


def test_native_agent_flies_a_single_env_as_it_flew_the_vector_env(native_run):
    """The loader's single-env pipeline and the vector pipeline the agent trained on act alike."""
    from stable_baselines3.common.vec_env import VecNormalize

    from tailsitter.scripts.train_envs import make_native_vec_env

    out, _ = native_run
    agent = out / "final"
    single = gym.make("TailSitter/Hover-v0")
    policy = load_sb3_policy(agent, single)
    # the spaces of the single-env pipeline: plain SB3 loads the model on it (README's recipe)
    pipeline = train_script.make_training_env(get_config("hover", "ppo"))
    assert policy.model.observation_space == pipeline.observation_space
    assert policy.model.action_space == pipeline.action_space
    stats = json.loads((agent / "vecnormalize.json").read_text())
    vector = VecNormalize(make_native_vec_env(get_config("hover", "ppo"), 1), training=False, norm_reward=False,
                          clip_obs=stats["clip_obs"], epsilon=stats["epsilon"])
    vector.obs_rms.mean, vector.obs_rms.var = np.array(stats["obs_mean"]), np.array(stats["obs_var"])
    vector.seed(21)
    obs_vector = vector.reset()
    obs_single, _ = single.reset(seed=21)
    kept = policy._kept
    for _ in range(40):
        normalised, _ = policy.model.predict(obs_vector, deterministic=True)
        action, _ = policy.predict(obs_single)
        raw = vector.get_original_obs()
        np.testing.assert_allclose(raw[0], obs_single[kept], rtol=0, atol=1e-9)
        np.testing.assert_allclose(action, vector.venv.venv.vector_env.actions(np.clip(normalised, -1, 1))[0],
                                   rtol=0, atol=1e-5)
        obs_vector, _, done, _ = vector.step(np.clip(normalised, -1, 1))
        obs_single, _, terminated, truncated, _ = single.step(action)
        assert bool(done[0]) == (terminated or truncated)
        if done[0]:
            break


def test_n_envs_keeps_ppo_steps_per_update():
    config = get_config("hover", "ppo")
    assert config.vec_env == "native" and config.n_envs == 64 and config.steps_per_update == 8192
    assert config.with_n_envs(2).hyperparams["n_steps"] == 4096
    assert config.with_n_envs(3).hyperparams["n_steps"] == 2731  # at least 8192 per update
    assert config.with_n_envs(64, n_steps=16).steps_per_update == 1024
    sac = get_config("hover", "sac")
    assert sac.with_n_envs(16).n_envs == 16 and sac.steps_per_update is None
    with pytest.raises(ValueError, match="PPO"):
        sac.with_n_envs(16, n_steps=8)
    with pytest.raises(ValueError, match="vec_env"):
        config.with_changes(vec_env="threads")


def test_bench_training_measures_a_short_native_run(capsys):
    from tailsitter.scripts import bench_training

    record = bench_training.measure("TailSitter/Hover-v0", "native", 16, timesteps=256, progress=False)
    assert record["n_steps"] == 512 and record["timesteps"] == 8192  # one rollout of the config's 8192 steps
    split = record["split_s"]
    assert all(v > 0 for v in split.values()), split  # each timer sits where it should (no negative rest)
    assert record["nthread"] >= 1
    assert 0 < record["adapter_s"]["vector_env_step"] < split["env"]
    table = bench_training.format_table([record])
    assert "| native:16 | 512 | 8192 |" in table
    for argv in (["--setups", "native:0"], ["--setups", "threads:4"], ["--timesteps", "0"]):
        with pytest.raises(SystemExit) as info:
            bench_training.main(argv)
        assert info.value.code == 2
    assert "expected KIND:N" in capsys.readouterr().err
