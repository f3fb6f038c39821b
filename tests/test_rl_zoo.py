"""Outside RL libraries: rl-zoo3 trains every task from the shipped hyper-parameters
(``tailsitter.scripts.rl_zoo_hyperparams``) on the env's normalized actions."""

from __future__ import annotations

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("rl_zoo3")

import tailsitter  # noqa: E402, F401
from tailsitter.scripts.rl_configs import AGENT_CONFIGS  # noqa: E402
from tailsitter.scripts.rl_zoo_hyperparams import TASK_AGENTS, hyperparams  # noqa: E402


def test_every_task_has_an_entry_with_the_shipped_configs_update():
    assert set(hyperparams) == {AGENT_CONFIGS[n].env_id for n in TASK_AGENTS}
    for name in TASK_AGENTS:
        config, entry = AGENT_CONFIGS[name], hyperparams[AGENT_CONFIGS[name].env_id]
        assert entry["n_steps"] * entry["n_envs"] >= config.hyperparams["n_steps"] * config.n_envs
        assert entry["batch_size"] == config.hyperparams["batch_size"]
        assert entry["n_timesteps"] == config.total_timesteps


@pytest.mark.parametrize("name", TASK_AGENTS)
def test_each_entry_builds_the_env_rl_zoo_flies_with_actions_in_the_unit_box(name):
    """rl-zoo3's own wrapper parsing, on the env made with the entry's env_kwargs: the agent sees
    [-1, 1]^2 and its 0 is a hover (thrust near the weight, no torque), so a Gaussian around 0 flies."""
    from rl_zoo3.utils import get_wrapper_class

    entry = hyperparams[AGENT_CONFIGS[name].env_id]
    env = gym.make(AGENT_CONFIGS[name].env_id, **entry["env_kwargs"])
    wrapper = get_wrapper_class(dict(entry))
    env = wrapper(env) if wrapper is not None else env
    assert np.array_equal(env.action_space.low, [-1, -1]) and np.array_equal(env.action_space.high, [1, 1])
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(2, dtype=np.float32))
    bounds = AGENT_CONFIGS[name].action_bounds
    # 0 is the hover thrust (action_space="normalized"), or the centre of PathFollowing's narrower box
    # ([-4, 8]: 2, the PVTOL weighing 1), with no torque
    centre = env.unwrapped.airframe.weight if bounds is None else 0.5 * (bounds[0][0] + bounds[1][0])
    assert info["thrust"] == pytest.approx(centre, rel=1e-6)
    assert abs(info["torque"]) < 1e-6 * env.unwrapped.airframe.torque_max
    names = env.unwrapped.observation_layout.names
    assert env.observation_space.shape == (len(names) - len(AGENT_CONFIGS[name].drop_observations),)


def test_rl_zoo_trains_hover_from_the_command_line(tmp_path):
    """``python -m rl_zoo3.train --gym-packages tailsitter ...`` as a user runs it (a short run)."""
    command = [sys.executable, "-m", "rl_zoo3.train", "--gym-packages", "tailsitter", "--algo", "ppo",
               "--env", "TailSitter/Hover-v0", "--conf-file", "tailsitter.scripts.rl_zoo_hyperparams",
               "-n", "256", "-params", "n_steps:64", "n_envs:2", "batch_size:64", "n_epochs:1",
               "--eval-freq", "-1", "-f", str(tmp_path), "--seed", "0", "--log-interval", "-1"]
    done = subprocess.run(command, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    (run,) = (tmp_path / "ppo").iterdir()
    assert (run / "TailSitter-Hover-v0.zip").is_file()
    assert (run / "TailSitter-Hover-v0" / "vecnormalize.pkl").is_file()
    assert "action_space: normalized" in (run / "TailSitter-Hover-v0" / "config.yml").read_text()
