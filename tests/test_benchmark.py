"""tailsitter-benchmark: outputs, statistics, fair and reproducible episodes."""

from __future__ import annotations

import csv
import math

import gymnasium as gym
import numpy as np
import pytest

import tailsitter  # noqa: F401
from tailsitter.scripts import benchmark as bench


@pytest.fixture(scope="module")
def agent_dir(tmp_path_factory):
    """A tiny PPO hover agent (one update), so that the benchmark has an SB3 policy to run."""
    pytest.importorskip("stable_baselines3")
    from tailsitter.scripts.rl_configs import get_config
    from tailsitter.scripts.train import train

    out = tmp_path_factory.mktemp("agent")
    config = get_config("hover", "ppo").with_changes(total_timesteps=512, eval_freq=512, eval_episodes=1,
                                                     checkpoint_freq=512)
    config = config.with_changes(hyperparams={**config.hyperparams, "n_steps": 256, "batch_size": 64})
    train(config, out, seed=0, progress=False)
    return out / "final"


def test_two_episode_benchmark_writes_table_csv_and_plots(tmp_path, agent_dir):
    result = bench.main(["--tasks", "hover", "transition", "--episodes", "2", "--agents", str(agent_dir),
                         "--sweep", "mass", "--sweep-episodes", "1", "--out", str(tmp_path), "--no-progress"])
    md = (tmp_path / "benchmark.md").read_text()
    assert "## hover (TailSitter/Hover-v0)" in md and "## transition (TailSitter/Transition-v0)" in md
    assert "| random |" in md and "| final |" in md  # the floor and the agent (named by its directory)
    with (tmp_path / "summary.csv").open() as f:
        rows = list(csv.DictReader(f))
    nominal = [r for r in rows if r["sweep"] == "nominal"]
    hover_policies = {r["policy"] for r in nominal if r["task"] == "hover"}
    assert {"random", "final"} <= hover_policies
    assert all(r["episodes"] == "2" for r in nominal)
    with (tmp_path / "episodes.csv").open() as f:
        episodes = list(csv.DictReader(f))
    assert len([e for e in episodes if e["sweep"] == "nominal"]) == 2 * len(nominal)
    # the mass sweep: 5 points x policies x 1 episode, and its curve
    assert {float(r["value"]) for r in rows if r["sweep"] == "mass"} == set(bench.SWEEP_VALUES["mass"])
    for name in ("hover_metrics.png", "transition_metrics.png", "sweep_hover_mass.png", "sweep_transition_mass.png"):
        assert (tmp_path / name).stat().st_size > 10_000, name
    # the agent trained on hover is not run on transition
    assert "final" not in {r["policy"] for r in nominal if r["task"] == "transition"}
    assert len(result["plots"]) == 4


def _policies(task, agent_dir):
    notes = []
    policies = bench.build_policies(task, bench.BASELINES, [str(agent_dir)], notes)
    return policies


@pytest.mark.parametrize("task", ["hover", "transition"])
def test_identical_seeds_give_identical_episodes_for_every_policy(task, agent_dir):
    policies = _policies(task, agent_dir)
    assert "random" in policies
    for name, entry in policies.items():
        env, policy = bench.make_env(task, **entry.env_kwargs), entry.policy
        _, first = bench.run_episode(env, policy, seed=5, record=True)
        _, again = bench.run_episode(env, policy, seed=5, record=True)
        _, other = bench.run_episode(env, policy, seed=6, record=True)
        assert first.shape[0] > 1 and first.shape[1] == 10
        assert np.array_equal(first, again), f"{name}: same seed, different trajectory"
        assert not np.array_equal(first[:1], other[:1]), f"{name}: another seed gives the same start"


def test_every_policy_meets_the_same_initial_state_and_wind(agent_dir):
    """Fairness: after any policy's episode, the seed alone fixes the next initial state and wind."""
    policies = _policies("hover", agent_dir)
    env = bench.make_env("hover")  # Hover flies in seeded Dryden turbulence
    starts = set()
    for i, entry in enumerate(policies.values()):
        bench.run_episode(env, entry.policy, seed=100 + i)  # a different history before each reset
        env.reset(seed=9)
        starts.add((tuple(env.unwrapped.state.values()), env.unwrapped.sim.wind_velocity()))
    assert len(starts) == 1
    env.reset(seed=10)
    assert (tuple(env.unwrapped.state.values()), env.unwrapped.sim.wind_velocity()) not in starts


def test_wilson_interval_matches_the_closed_form():
    lo, hi = bench.wilson_interval(5, 10)
    assert lo == pytest.approx(0.2366, abs=1e-4) and hi == pytest.approx(0.7634, abs=1e-4)
    lo, hi = bench.wilson_interval(0, 20)
    assert lo == 0.0 and hi == pytest.approx(0.1611, abs=1e-4)
    assert all(math.isnan(v) for v in bench.wilson_interval(0, 0))


def test_t_interval_skips_undefined_values():
    mean, lo, hi, n = bench.t_interval([1.0, 2.0, 3.0, math.nan])
    assert n == 3 and mean == pytest.approx(2.0)
    assert hi - mean == pytest.approx(4.302653 * 1.0 / math.sqrt(3), rel=1e-5)  # t(0.975, 2) s / sqrt(n)


def test_scaled_airframe_scales_mass_inertia_and_coefficients():
    base = gym.make("TailSitter/Transition-v0").unwrapped.airframe
    changed = bench.scaled_airframe(base, mass_scale=1.2, aero_scale=0.5)
    assert changed.mass == pytest.approx(1.2 * base.mass) and changed.inertia_yy == pytest.approx(1.2 * base.inertia_yy)
    assert changed.thrust_max == base.thrust_max
    for a in (0.1, 0.5, 2.0):
        cl, cd = base.surfaces[0].coefficients.coefficients(a)
        cl2, cd2 = changed.surfaces[0].coefficients.coefficients(a)
        assert (cl2, cd2) == pytest.approx((0.5 * cl, 0.5 * cd))
    env = bench.make_env("transition", bench.Condition("aero", 0.5, aero_scale=0.5))
    assert env.unwrapped.airframe.surfaces[0].coefficients.lift_scale == 0.5
    with pytest.raises(ValueError):
        bench.scaled_airframe(base, mass_scale=0.0)


def test_wind_sweep_adds_the_gust_to_the_task_wind():
    conditions = bench.sweep_conditions("wind")
    assert [c.value for c in conditions] == list(bench.SWEEP_VALUES["wind"])
    env = bench.make_env("hover", conditions[-1])
    env.reset(seed=0)
    calm_task = bench.make_env("transition", conditions[-1])
    calm_task.reset(seed=0)
    # at the gust's peak the transition env (calm by default) sees exactly the gust amplitude, upwards
    peak = bench.GUST_START + 0.5 * bench.GUST_DURATION
    wx, wz = calm_task.unwrapped.wind.velocity(peak, 0.0, 0.0)
    assert (wx, wz) == pytest.approx((0.0, 10.0))
    with pytest.raises(ValueError, match="unknown sweep"):
        bench.sweep_conditions("temperature")


def test_mismatch_sweeps_scale_the_airframe_the_policy_flies():
    """A baseline that brings its own airframe (registry env kwargs) gets THAT airframe perturbed."""
    casau = gym.make("TailSitter/Hover-v0").unwrapped.airframe
    env = bench.make_env("transition", bench.Condition("mass", 1.2, mass_scale=1.2), airframe="casau")
    assert env.unwrapped.airframe.mass == pytest.approx(1.2 * casau.mass)
    assert env.unwrapped.airframe.torque_max == casau.torque_max
