"""tailsitter-benchmark: outputs, statistics, fair and reproducible episodes."""

from __future__ import annotations

import csv
import math
import shutil
from pathlib import Path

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
    result = bench.run(["--tasks", "hover", "transition", "--episodes", "2", "--agents", str(agent_dir),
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


def test_scaled_airframe_scales_mass_inertia_and_aerodynamic_forces():
    from tailsitter.envs.physics.wrench import aerodynamic_wrench

    base = gym.make("TailSitter/Transition-v0").unwrapped.airframe
    changed = bench.scaled_airframe(base, mass_scale=1.2, aero_scale=0.5)
    assert changed.mass == pytest.approx(1.2 * base.mass) and changed.inertia_yy == pytest.approx(1.2 * base.inertia_yy)
    assert changed.thrust_max == base.thrust_max
    states = [[0, 10, a, 15.0, 1.0, 0.3] for a in (0.1, 0.5, 2.0)]
    np.testing.assert_allclose(np.array(aerodynamic_wrench(changed, states)), 0.5 * np.array(aerodynamic_wrench(base, states)),
                               rtol=1e-12)
    env = bench.make_env("transition", bench.Condition("aero", 0.5, aero_scale=0.5))
    assert env.unwrapped.airframe.surfaces[0].area == pytest.approx(0.5 * base.surfaces[0].area)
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


# --- statistics and plots at every episode count ---------------------------------------------------


def _synthetic_records(k: int, seed: int = 0) -> list[dict]:
    """k episodes each of four policies: always, never, half successful, and undefined metrics."""
    rng = np.random.default_rng(seed + k)
    records = []
    for policy, successes in (("always", k), ("never", 0), ("half", k // 2), ("lucky", 1)):
        for i in range(k):
            ok = i < successes
            metrics = {m: float(rng.uniform(0.0, 2.0)) for m in bench.METRICS}
            metrics.update(success=float(ok), failure=float(not ok), crashed=float(not ok),
                           time_to_success=float(rng.uniform(0, 5)) if ok else math.nan,
                           altitude_lost=0.0 if i else float(rng.uniform(0, 3)),  # skewed: t interval < 0
                           **{"return": float(rng.normal(0, 100))})
            for sweep, value in (("nominal", 0.0), ("mass", 0.9), ("mass", 1.1)):
                records.append({"task": "hover", "policy": policy, "airframe": "casau", "units": "SI",
                                "sweep": sweep, "value": value, "seed": i, **metrics})
    return records


@pytest.mark.parametrize("k", range(1, 13))
def test_statistics_and_plots_work_at_every_episode_count(k, tmp_path):
    from scipy import stats

    rows = bench.summarise(_synthetic_records(k))
    for r in rows:
        for m in bench.RATE_METRICS:
            ci = stats.binomtest(round(r[m] * k), k).proportion_ci(method="wilson")
            assert (r[f"{m}_lo"], r[f"{m}_hi"]) == pytest.approx((ci.low, ci.high), abs=1e-12)
        for m in bench.METRICS:
            v, lo, hi = r[m], r[f"{m}_lo"], r[f"{m}_hi"]
            if math.isfinite(lo):
                assert lo <= v <= hi, (k, r["policy"], m, lo, v, hi)
            if m in bench.NON_NEGATIVE_METRICS and math.isfinite(lo):
                assert lo >= 0.0, (m, lo)
    import matplotlib.pyplot as plt

    for fig in (bench.task_figure("hover", rows), bench.sweep_figure("hover", "mass", rows)):
        plt.close(fig)  # built (error bars checked by matplotlib) and laid out; saving costs 1 s more
    if k in (1, 12):
        assert bench.plot_task(tmp_path / "t.png", "hover", rows).stat().st_size > 10_000
        assert bench.plot_sweep(tmp_path / "s.png", "hover", "mass", rows).stat().st_size > 10_000


def test_error_bars_are_never_negative_and_undefined_metrics_are_missing():
    rows = bench.summarise(_synthetic_records(3))
    sel = [r for r in rows if r["sweep"] == "nominal"]
    for metric in bench.PLOT_METRICS:
        values, err, defined = bench.bar_data(sel, metric)
        assert np.all(err >= 0), metric
        assert np.array_equal(defined, np.isfinite([r[metric] for r in sel]))
    fig = bench.task_figure("hover", sel)
    ax = fig.axes[bench.PLOT_METRICS.index("time_to_success")]
    never = [r["policy"] for r in sel].index("never")
    heights = [p.get_height() for p in ax.patches]
    assert len(heights) == len(sel) - 1  # no bar at all (not a zero bar) for the policy that never succeeded
    assert any(t.get_text() == "n/a" for t in ax.texts)
    assert never not in [round(p.get_x() + p.get_width() / 2) for p in ax.patches]
    md = bench.markdown_table(rows, [], 3, 0)
    line = next(x for x in md.splitlines() if x.startswith("| never |"))
    cells = [c.strip() for c in line.split("|")]
    assert cells[2].startswith("0%") and cells[4] == "–"  # t success is undefined, shown as missing


def test_pvtol_quantities_are_labelled_as_normalised_units(tmp_path):
    records = [{**r, "task": "path_following", "airframe": "pvtol", "units": "normalised"}
               for r in _synthetic_records(2) if r["sweep"] == "nominal"]
    rows = bench.summarise(records)
    assert all(r["units"] == "normalised" for r in rows)
    md = bench.markdown_table(rows, [], 2, 0)
    section = md.split("## path_following")[1]
    header = next(x for x in section.splitlines() if x.startswith("| policy |"))
    assert "normalised units" in section.splitlines()[0]
    assert "[m]" not in header and "[N]" not in header and "[s]" not in header and "[N·m]" not in header
    assert "alt. lost [norm.]" in header and "T RMS [norm.]" in header
    assert "compute [ms]" in header  # wall clock stays in milliseconds
    bench.write_csv(tmp_path / "summary.csv", rows)
    with (tmp_path / "summary.csv").open() as f:
        assert {r["units"] for r in csv.DictReader(f)} == {"normalised"}
    hover = bench.markdown_table(bench.summarise(_synthetic_records(2)), [], 2, 0)
    assert "alt. lost [m]" in hover and "T RMS [N]" in hover


def test_two_agents_with_the_same_folder_name_get_different_labels(tmp_path):
    pytest.importorskip("stable_baselines3")
    shipped = Path(tailsitter.__file__).parent / "models" / "hover_ppo"
    a = shutil.copytree(shipped, tmp_path / "a" / "hover_ppo")
    b = shutil.copytree(shipped, tmp_path / "b" / "hover_ppo")
    notes = []
    policies = bench.build_policies("hover", (), [str(a), str(b), "hover_ppo"], notes)
    assert len(policies) == 4, list(policies)  # three agents and the random floor
    assert len(set(policies)) == 4
    assert bench.agent_labels([str(a), str(b)]) == ["a/hover_ppo", "b/hover_ppo"]
    assert bench.agent_labels(["runs/x/final", "runs/y/final", "casau"]) == ["x/final", "y/final", "agent casau"]


def test_interrupted_benchmark_keeps_every_episode_and_exits_130(tmp_path, monkeypatch, capsys):
    real = bench.run_episode
    calls = []

    def interrupted_at_the_third(*args, **kwargs):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(bench, "run_episode", interrupted_at_the_third)
    out = tmp_path / "results"
    code = bench.main(["--tasks", "hover", "--baselines", "--agents", "--episodes", "5", "--out", str(out),
                       "--no-progress"])
    captured = capsys.readouterr()
    assert code == 130 and "Traceback" not in captured.err
    assert "interrupted" in captured.err.lower()
    with (out / "episodes.csv").open() as f:
        episodes = list(csv.DictReader(f))
    assert [int(e["seed"]) for e in episodes] == [0, 1]
    assert "interrupted after 2 episodes" in (out / "benchmark.md").read_text()
    with (out / "summary.csv").open() as f:
        assert [r["episodes"] for r in csv.DictReader(f)] == ["2"]


def test_episode_rows_are_on_disk_as_soon_as_each_episode_ends(tmp_path, monkeypatch):
    real = bench.run_episode
    seen = []

    def spy(env, policy, seed, record=False):
        with (tmp_path / "results" / "episodes.csv").open() as f:
            seen.append(len(list(csv.DictReader(f))))
        return real(env, policy, seed, record)

    monkeypatch.setattr(bench, "run_episode", spy)
    assert bench.main(["--tasks", "hover", "--baselines", "--agents", "--episodes", "3", "--out",
                       str(tmp_path / "results"), "--no-progress"]) == 0
    assert seen == [0, 1, 2]


def test_noise_sweep_scales_the_casau_sensor_noise():
    conditions = bench.sweep_conditions("noise")
    assert [c.value for c in conditions] == list(bench.SWEEP_VALUES["noise"])
    five = next(c for c in conditions if c.value == 5.0)
    assert five.env_kwargs["sensor_noise"]["velocity"] == pytest.approx(0.5)  # 5 x Casau's 0.1 m/s
    assert five.env_kwargs["sensor_noise"]["pitch"] == pytest.approx(5 * math.radians(0.1))
    env = bench.make_env("hover", five)
    obs, _ = env.reset(seed=0)
    assert np.all(np.isfinite(obs))
