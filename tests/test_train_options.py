"""tailsitter-train's steering options: --env-kwarg, --train-env-kwarg, --randomization, --hp,
--drop-observations, --tensorboard (parsed, checked, applied to the right env, recorded)."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import tailsitter  # noqa: F401
from tailsitter.controllers.sb3_policy import load_sb3_policy
from tailsitter.scripts import train as train_script
from tailsitter.scripts import train_envs, train_options
from tailsitter.scripts.rl_configs import get_config
from tailsitter.scripts.train_envs import find_adapter, make_vec_env

STEERED = [
    "--env", "hover", "--n-envs", "8", "--timesteps", "2048", "--eval-freq", "2048", "--eval-episodes", "2",
    "--checkpoint-freq", "2048", "--no-progress", "--seed", "1000000",
    "--env-kwarg", "duration=1", "--train-env-kwarg", "sensor_noise=casau",
    "--train-env-kwarg", "weights={'position': 0.4}", "--randomization", "mass=0.8,1.2",
    "--randomization", '{"aero_scale": [0.9, 1.1], "start": {"vx": 0.5}}',
    "--hp", "learning_rate=1e-4", "--hp", "n_steps=64", "--hp", "policy_kwargs={'net_arch': [16, 16]}",
    "--drop-observations", "x", "z", "x_error", "--thrust-range", "5", "30",
]


@pytest.fixture(scope="module")
def steered_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("steered")
    assert train_script.main([*STEERED, "--out", str(out / "run")]) == 0
    return out / "run", json.loads((out / "run" / "final" / "meta.json").read_text())


def test_options_are_recorded_in_meta(steered_run):
    _, meta = steered_run
    assert meta["env_kwargs"] == {"duration": 1}  # the env the agent is for
    assert meta["train_env_kwargs"] == {"sensor_noise": "casau", "weights": {"position": 0.4}}
    assert meta["randomization"] == {"mass": [0.8, 1.2], "aero_scale": [0.9, 1.1], "start": {"vx": 0.5}}
    assert meta["drop_observations"] == ["x", "z", "x_error"]
    # the agent's action box: the thrust given, the torque the env's own (Casau: +-4 N·m)
    assert meta["action_bounds"] == [[5.0, -4.0], [30.0, 4.0]]
    assert meta["config"]["action_bounds"] == [[5.0, -4.0], [30.0, 4.0]]
    assert meta["seed"] == 1000000 and meta["total_timesteps"] == 2048 and meta["wall_time_s"] > 0
    assert meta["command"][0] == "tailsitter-train" and "--randomization" in meta["command"]
    hp = meta["config"]["hyperparams"]
    assert hp["learning_rate"] == 1e-4 and hp["n_steps"] == 64  # per worker, not rescaled
    assert hp["policy_kwargs"] == {"net_arch": [16, 16], "log_std_init": -0.5}  # merged into the config's


def test_hyperparameters_reach_the_model_and_kwargs_the_training_env(steered_run):
    out, meta = steered_run
    env = gym.make("TailSitter/Hover-v0", **meta["env_kwargs"])
    policy = load_sb3_policy(out / "final", env)
    hp = json.loads((out / "final" / "meta.json").read_text())["config"]["hyperparams"]
    assert hp["learning_rate"] == 1e-4 and hp["n_steps"] == 64  # what the algorithm was built with
    assert policy.model.observation_space.shape == (env.observation_space.shape[0] - 3,)
    assert policy.model.mlp_extractor.policy_net[0].out_features == 16
    # duration=1 s: 50 steps per episode of the training env (8 x 256 steps: every worker ended some)
    lines = (out / "monitor" / "vector.monitor.csv").read_text().splitlines()[2:]
    lengths = [int(line.split(",")[1]) for line in lines]
    assert lengths and max(lengths) == 50


def test_the_agent_flies_inside_its_action_bounds_in_the_single_and_the_vector_env(steered_run):
    """[-1, 1] maps onto the narrowed box in training (vector env) and when the agent flies a single env."""
    out, meta = steered_run
    env = gym.make("TailSitter/Hover-v0", **meta["env_kwargs"])
    policy = load_sb3_policy(out / "final", env)
    assert policy.meta["narrower_than_env"]
    config = get_config("hover", "ppo").with_changes(n_envs=2, action_bounds=((5.0, -4.0), (30.0, 4.0)))
    rescale = find_adapter(make_vec_env(config, 0, None)).vector_env
    corners = rescale.actions(np.array([[-1.0, -1.0], [1.0, 1.0]], dtype=np.float32))
    np.testing.assert_allclose(corners, [[5.0, -4.0], [30.0, 4.0]], rtol=1e-6)
    obs, _ = env.reset(seed=3)
    for _ in range(20):
        action, _ = policy.predict(obs)
        assert 5.0 - 1e-4 <= action[0] <= 30.0 + 1e-4 and -4.0 - 1e-6 <= action[1] <= 4.0 + 1e-6
        obs, *_ = env.step(action)


def test_train_only_conditions_apply_to_the_training_env_not_the_evaluation():
    config = get_config("hover", "ppo").with_changes(
        n_envs=4, env_kwargs={"duration": 4}, train_env_kwargs={"sensor_noise": "casau", "weights": {"velocity": 0.3}},
        randomization={"mass": (0.8, 1.2)})
    train_env, eval_env = make_vec_env(config, 7, None), make_vec_env(config, 7, None, training=False)
    trained, evaluated = find_adapter(train_env).vector_env.unwrapped, find_adapter(eval_env).vector_env.unwrapped
    assert trained.randomization.active and not evaluated.randomization.active
    assert trained.config.sensor_noise is not None and evaluated.config.sensor_noise is None
    assert trained.task.config.weights.velocity == 0.3 and trained.task.config.weights.position == 0.1
    assert evaluated.task.config.weights.velocity == 0.1
    assert trained.task.config.duration == evaluated.task.config.duration == 4
    _, info = trained.reset(seed=1)
    masses = info["randomization"]["mass"]
    assert masses.shape == (4,) and len(set(masses.tolist())) == 4 and np.all((masses >= 0.8) & (masses <= 1.2))
    _, info = evaluated.reset(seed=1)
    assert "randomization" not in info


def test_reward_weights_keep_the_task_defaults_for_the_other_terms():
    kwargs = train_envs.with_reward_weights("TailSitter/Transition-v0", {"weights": {"velocity": 0.5}, "x": 1})
    assert kwargs["x"] == 1 and kwargs["weights"].velocity == 0.5 and kwargs["weights"].position == 0.02
    with pytest.raises(ValueError, match="unknown reward terms"):
        train_envs.with_reward_weights("TailSitter/Hover-v0", {"weights": {"speed": 1}})


@pytest.mark.parametrize("text, value", [
    ("3e-4", 3e-4), ("casau", "casau"), ("(0.8, 1.2)", (0.8, 1.2)), ("None", None), ("True", True),
    ("{'type': 'constant', 'vx': 3}", {"type": "constant", "vx": 3}), ("spline", "spline"),
])
def test_values_are_python_literals_or_strings(text, value):
    assert train_options.literal(text) == value


def test_randomization_specs_merge():
    spec = train_options.parse_randomization(["mass=0.8,1.2", "start.vx=0.5", '{"wind_x": [-3, 3], "start": {"q": 0.1}}'])
    assert spec == {"mass": (0.8, 1.2), "start": {"vx": 0.5, "q": 0.1}, "wind_x": (-3, 3)}


@pytest.mark.parametrize("argv, message", [
    (["--algo", "sac", "--n-steps", "64"], "PPO"),  # vectorisation
    (["--vec-env", "threads"], "invalid choice"),
    (["--n-envs", "0"], "expected an integer >= 1"),
    (["--env-kwarg", "duration"], "expected KEY=VALUE"),
    (["--env-kwarg", "bogus=1"], "--env-kwarg: unknown option"),
    (["--env-kwarg", "airframe=nosuch"], "--env-kwarg:"),
    (["--env-kwarg", "duration=1", "--env-kwarg", "duration=2"], "given twice"),
    (["--env-kwarg", "weights={'position': 1}"], "--train-env-kwarg weights"),
    (["--train-env-kwarg", "airframe=pucci"], "defines the env the agent is for"),
    (["--train-env-kwarg", "sensor_noise=loud"], "--train-env-kwarg:"),
    (["--train-env-kwarg", "weights={'speed': 1}"], "unknown reward terms"),
    (["--randomization", "mass=0.8"], "takes a range LO,HI"),
    (["--randomization", "mass=-1,2"], "must be in (0, 100]"),
    (["--randomization", "mass=a,b"], "expected numbers"),
    (["--randomization", "{bad"], "not a JSON object"),
    (["--randomization", '{"gravity": [1, 2]}'], "unknown randomization keys"),
    (["--randomization", "start.vx=0.1,0.2"], "one half-width"),
    (["--randomization", "mass=0.8,1.2", "--vec-env", "dummy"], "native vector env"),
    (["--hp", "learning_rat=1e-4"], "PPO has no hyper-parameter 'learning_rat'; it takes learning_rate"),
    (["--hp", "n_steps=64", "--n-steps", "64"], "n_steps once"),
    (["--hp", "n_steps=0.5"], "integer >= 1"),
    (["--hp", "policy_kwargs=128"], "dict literal"),
    (["--algo", "sac", "--hp", "n_epochs=3"], "SAC has no hyper-parameter 'n_epochs'"),
    (["--drop-observations", "y"], "no entries ['y']"),
    (["--thrust-range", "-1", "20"], "reach outside the env's"),  # Casau's thrust is >= 0
    (["--torque-range", "2", "-2"], "each minimum below its maximum"),
    (["--torque-range", "nan", "2"], "each minimum below its maximum"),
    (["--thrust-range", "5"], "expected 2 arguments"),
    # path_following's config spans thrust [-4, 8]: outside Casau's airframe's [0, 40.2]
    (["--env", "path_following", "--env-kwarg", "airframe=casau"], "the config's action_bounds"),
])
def test_bad_steering_arguments_exit_2_before_training(tmp_path, capsys, argv, message):
    with pytest.raises(SystemExit) as info:
        train_script.run(["--env", "hover", "--out", str(tmp_path / "run"), "--no-progress", *argv])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "error:" in err and message in err, err
    assert not (tmp_path / "run").exists()


def test_hyperparameters_the_algorithm_refuses_exit_2_and_leave_no_run(tmp_path, capsys):
    with pytest.raises(SystemExit) as info:  # PPO asserts batch_size > 1 when it builds
        train_script.run(["--env", "hover", "--n-envs", "2", "--eval-episodes", "1", "--out", str(tmp_path / "run"),
                          "--no-progress", "--hp", "batch_size=1"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "error: --hp: PPO refused the hyper-parameters" in err and "batch_size" in err, err
    assert not (tmp_path / "run").exists()


def test_tensorboard_without_the_package_is_a_usage_error(tmp_path, capsys, monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "tensorboard" else real(name, *a))
    with pytest.raises(SystemExit) as info:
        train_script.run(["--env", "hover", "--out", str(tmp_path / "run"), "--tensorboard", str(tmp_path / "tb")])
    assert info.value.code == 2
    assert "error: --tensorboard needs the tensorboard package" in capsys.readouterr().err
    assert not (tmp_path / "run").exists() and not (tmp_path / "tb").exists()


def test_tensorboard_logs_are_written(tmp_path):
    pytest.importorskip("tensorboard")
    assert train_script.main(["--env", "hover", "--n-envs", "4", "--timesteps", "512", "--hp", "n_steps=64",
                              "--eval-freq", "512", "--eval-episodes", "1", "--no-progress",
                              "--out", str(tmp_path / "run"), "--tensorboard", str(tmp_path / "tb")]) == 0
    assert list((tmp_path / "tb").glob("hover_ppo_*/events.out.tfevents.*"))


def test_every_hyperparameter_name_of_the_config_is_accepted():
    for algo in ("ppo", "sac", "td3"):
        known = set(train_options.algorithm_parameters(algo))
        assert set(get_config("hover", algo).hyperparams) <= known, algo
    assert np.isclose(train_options.parse_hyperparams(["gamma=0.995"], "ppo")["gamma"], 0.995)
