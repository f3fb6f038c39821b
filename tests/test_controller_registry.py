"""The policy registry: what each baseline declares it fits (typed requirements), env kwargs derived from them, the fit check."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tailsitter  # noqa: F401  (registers the env ids)
from tailsitter.controllers.base import EnvRequirements, Policy
from tailsitter.controllers.registry import (
    POLICY_NAMES,
    baseline_class,
    make_policy,
    policy_env_kwargs,
    policy_requirements,
)
from tailsitter.envs import ENV_TASKS
from tailsitter.envs.physics.airframes import CASAU

TASKS = tuple(ENV_TASKS.values())
AIRFRAMES = ("pucci", "casau", "pvtol")

DECLARED = {
    "pucci": EnvRequirements(tasks=("transition",), airframes=("pucci",), control_dt=0.004),
    "casau": EnvRequirements(tasks=("hover", "transition", "recovery", "landing"), airframes=("casau",),
                             control_dt=0.02),
    "consolini": EnvRequirements(tasks=("path_following",), airframes=("pvtol",), control_dt=0.002),
}


@pytest.mark.parametrize("name", sorted(DECLARED))
def test_each_baseline_declares_its_tasks_airframes_and_control_period(name):
    req = policy_requirements(name)
    assert req == DECLARED[name] and req is baseline_class(name).requirements
    # the env kwargs are derived from the requirements, in one place
    cls = baseline_class(name)
    assert cls.env_kwargs == req.env_kwargs() == policy_env_kwargs(name)
    assert policy_env_kwargs(name) == {"airframe": req.airframes[0], "control_dt": req.control_dt}
    fits = {(t, a) for t in TASKS for a in AIRFRAMES if req.fits(t, a)}
    assert fits == {(t, req.airframes[0]) for t in req.tasks}


def test_random_fits_everything_and_agents_fit_what_they_were_trained_on():
    assert policy_requirements("random") == EnvRequirements() and policy_env_kwargs("random") == {}
    assert all(policy_requirements("random").fits(t, a) for t in TASKS for a in AIRFRAMES)
    from tailsitter.controllers.sb3_policy import _read_meta, agent_directory

    req = policy_requirements("hover_ppo")  # a shipped agent: its meta.json
    meta = _read_meta(agent_directory("hover_ppo"))
    assert req.tasks == ("hover",) and req.airframes == ("casau",)
    assert req.control_dt == meta.get("control_dt", meta["env_kwargs"].get("control_dt"))  # None: not recorded
    with pytest.raises(ValueError, match="unknown policy"):
        policy_requirements("nope")


@pytest.mark.parametrize("name", sorted(DECLARED))
def test_each_baseline_builds_on_every_env_it_fits_and_on_no_other(name):
    """The env made with the baseline's own kwargs for each of its tasks gives a policy whose
    action is inside the env's bounds; on a task it does not fly the registry refuses it."""
    req = policy_requirements(name)
    for env_id, task in ENV_TASKS.items():
        env = gym.make(env_id, **policy_env_kwargs(name)) if task in req.tasks else gym.make(env_id)
        try:
            if task in req.tasks:
                policy = make_policy(name, env)
                assert isinstance(policy, Policy)
                obs, _ = env.reset(seed=0)
                action, _ = policy.predict(obs)
                assert env.unwrapped.dt == pytest.approx(req.control_dt)
                assert action.shape == (2,) and env.action_space.contains(np.asarray(action, dtype=np.float32))
            else:
                with pytest.raises(ValueError, match=f"the {name} controller flies .* this env is the '{task}' task"):
                    make_policy(name, env)
        finally:
            env.close()


def test_a_perturbed_copy_of_an_airframe_keeps_its_name_and_fits():
    """Mass or torque changes (the benchmark's sweeps, Casau's elevator bound) keep the preset's name."""
    env = gym.make("TailSitter/Hover-v0", airframe=CASAU.with_changes(mass=1.2 * CASAU.mass, torque_max=8.0))
    assert make_policy("casau", env).torque_bound == 8.0
    with pytest.raises(ValueError, match="pucci"):
        make_policy("pucci", gym.make("TailSitter/Transition-v0", airframe="casau"))


def test_config_fields_pass_through_and_bad_names_fail():
    env = gym.make("TailSitter/Transition-v0", **policy_env_kwargs("pucci"))
    assert make_policy("pucci", env, altitude_gain=1.0).config.altitude_gain == 1.0
    with pytest.raises(TypeError):
        make_policy("pucci", env, no_such_field=1.0)
    with pytest.raises(TypeError, match="name"):
        make_policy(3, env)
    with pytest.raises(ValueError, match="not a baseline"):
        baseline_class("random")
    assert POLICY_NAMES == ("random", "pucci", "casau", "consolini")
