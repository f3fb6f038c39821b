"""Results over training seeds: IQM, the stratified bootstrap, the runs of a config in the benchmark."""

from __future__ import annotations

import csv
import json
import math
import shutil

import numpy as np
import pytest

from tailsitter.scripts.benchmarking import plots, report, seeds


def test_iqm_is_the_mean_of_the_middle_half():
    assert seeds.iqm([1, 2, 3, 4, 5, 6, 7, 100]) == pytest.approx(np.mean([3, 4, 5, 6]))
    assert seeds.iqm([1.0, math.nan, 3.0, 5.0, 7.0]) == pytest.approx(np.mean([3.0, 5.0]))  # NaN: not defined
    assert math.isnan(seeds.iqm([math.nan]))


def test_the_bootstrap_interval_holds_the_spread_between_runs():
    rng = np.random.default_rng(1)
    # 3 runs of very different skill on the same 200 episodes: the interval is wide (the runs), and
    # narrower when every run is the same agent (the episodes only)
    skills = np.array([0.5, 0.8, 0.95])[:, None]
    varied = (rng.random((3, 200)) < skills).astype(float)
    same = (rng.random((1, 200)) < 0.75).astype(float).repeat(3, axis=0)
    mean_v, lo_v, hi_v = seeds.stratified_bootstrap(varied, seeds._mean)
    mean_s, lo_s, hi_s = seeds.stratified_bootstrap(same, seeds._mean)
    assert lo_v <= mean_v <= hi_v and lo_s <= mean_s <= hi_s
    assert hi_v - lo_v > 2.0 * (hi_s - lo_s)
    assert lo_v < 0.6 and hi_v > 0.85  # about the range of the runs' own rates
    # the episodes' own spread: about the binomial interval of 200 episodes
    assert hi_s - lo_s == pytest.approx(2 * 1.96 * math.sqrt(0.75 * 0.25 / 200), rel=0.3)
    # seeded: the same numbers every time
    assert seeds.stratified_bootstrap(varied, seeds._mean) == (mean_v, lo_v, hi_v)
    _, lo, hi = seeds.stratified_bootstrap(np.array([[1.0]]), seeds._mean)
    assert math.isnan(lo) and math.isnan(hi)
    with pytest.raises(ValueError, match="runs, episodes"):
        seeds.stratified_bootstrap(np.zeros(3), seeds._mean)


def _records(family, training_seed, successes, task="hover", sweep="nominal", value=0.0, policy=None):
    return [{"task": task, "policy": policy or f"{family}@{training_seed}", "family": family,
             "training_seed": training_seed, "sweep": sweep, "value": value, "seed": 40000 + i, "success": float(ok),
             "tracking_rms": 0.1 + 0.01 * i, "altitude_lost": 0.0, "settling_time": 2.0 if ok else math.nan}
            for i, ok in enumerate(successes)]


def test_aggregate_runs_counts_each_training_seed_once_and_keeps_each_runs_rate():
    records = (_records("hover_ppo", 1, [1, 1, 1, 0]) + _records("hover_ppo", 2, [1, 0, 0, 0])
               + _records("hover_ppo", 1, [1, 1, 1, 0], policy="hover_ppo")  # the shipped copy of run 1
               + _records("", 0, [1, 1, 1, 1], policy="casau"))
    (row,) = seeds.aggregate_runs(records)
    assert row["runs"] == 2 and row["episodes_per_run"] == 4 and row["training_seeds"] == "1 2"
    assert row["success"] == pytest.approx(4 / 8)
    assert row["success_runs"] == "0.750 0.250"
    assert row["settling_time_iqm"] == pytest.approx(2.0) and row["settling_time_n"] == 4
    assert row["seeds"] == "40000..40003"
    lines = report.seed_table([row])
    assert any("| hover | hover_ppo | nominal | 2 (1 2) | 4 | 50 % [" in line and "75 % / 25 %" in line
               for line in lines)


def test_intervals_separate_only_when_they_do_not_overlap():
    a = {"success_lo": 0.1, "success_hi": 0.3}
    assert seeds.intervals_separate(a, {"success_lo": 0.4, "success_hi": 0.6})
    assert not seeds.intervals_separate(a, {"success_lo": 0.25, "success_hi": 0.6})
    assert not seeds.intervals_separate(a, {"success_lo": math.nan, "success_hi": 0.6})


def test_the_random_floor_does_not_set_the_scale_of_the_bars():
    values, err = np.array([0.3, 0.5, 13.0]), np.array([[0.1, 0.1, 1.0], [0.1, 0.2, 1.0]])
    defined, floor = np.ones(3, bool), np.array([False, False, True])
    assert plots.axis_top(values, err, defined, floor) == pytest.approx(1.25 * 0.7)
    assert plots.axis_top(np.array([0.3, 0.5, 1.0]), err, defined, floor) is None  # not dwarfing: left alone


def test_compute_time_has_no_interval_and_no_cell_prints_its_value_as_its_bounds():
    row = {"episodes": 50, "compute_ms": 5.057, "compute_ms_lo": 5.057, "compute_ms_hi": 5.057, "compute_ms_n": 50,
           "tracking_rms": 0.25, "tracking_rms_lo": 0.25, "tracking_rms_hi": 0.25, "tracking_rms_n": 50}
    assert report._cell(row, "compute_ms", "{:.3f}") == "5.057"
    assert report._cell(row, "tracking_rms", "{:.3g}") == "0.25"
    row.update(tracking_rms_lo=0.2, tracking_rms_hi=0.3)
    assert report._cell(row, "tracking_rms", "{:.3g}") == "0.25 [0.2, 0.3]"


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    """Two training runs of one family: copies of a tiny agent with their family and seeds in meta.json."""
    pytest.importorskip("stable_baselines3")
    from tailsitter.scripts.rl_configs import get_config
    from tailsitter.scripts.train import train

    root = tmp_path_factory.mktemp("family")
    config = get_config("hover", "ppo").with_changes(total_timesteps=512, eval_freq=512, eval_episodes=1,
                                                     checkpoint_freq=512)
    config = config.with_changes(hyperparams={**config.hyperparams, "n_steps": 256, "batch_size": 64})
    record = train(config, root / "seed_7", seed=7, progress=False, family="tiny_ppo")
    assert record["family"] == "tiny_ppo"
    shutil.copytree(root / "seed_7" / "final", root / "seed_8" / "final")
    meta = json.loads((root / "seed_8" / "final" / "meta.json").read_text())
    (root / "seed_8" / "final" / "meta.json").write_text(json.dumps({**meta, "seed": 8}))
    return [root / "seed_7" / "final", root / "seed_8" / "final"]


def test_the_benchmark_flies_each_run_and_aggregates_them(two_runs, tmp_path):
    from tailsitter.scripts import benchmark as bench

    bench.run(["--tasks", "hover", "--episodes", "3", "--seed", "40000", "--agents", *map(str, two_runs),
               "--baselines", "casau", "--out", str(tmp_path), "--no-progress"])
    with (tmp_path / "summary.csv").open() as f:
        policies = {r["policy"] for r in csv.DictReader(f)}
    assert {"tiny_ppo@7", "tiny_ppo@8", "casau", "random"} == policies
    with (tmp_path / "seeds.csv").open() as f:
        (row,) = list(csv.DictReader(f))
    assert row["family"] == "tiny_ppo" and row["runs"] == "2" and row["episodes_per_run"] == "3"
    assert row["training_seeds"] == "7 8" and row["seeds"] == "40000..40002"
    md = (tmp_path / "benchmark.md").read_text()
    assert "## Over training seeds" in md and "| hover | tiny_ppo | nominal | 2 (7 8) | 3 |" in md
    assert (tmp_path / "seeds_hover.png").stat().st_size > 10_000
    with (tmp_path / "episodes.csv").open() as f:
        flown = list(csv.DictReader(f))
    assert {(e["policy"], e["family"], e["training_seed"]) for e in flown if e["family"]} == {
        ("tiny_ppo@7", "tiny_ppo", "7"), ("tiny_ppo@8", "tiny_ppo", "8")}

    # the tables of several runs' episodes as one run's, without flying (an earlier agent renamed)
    merged = bench.merge([str(tmp_path), "--out", str(tmp_path / "merged"), "--rename", "casau=casau (again)"])
    assert {r["policy"] for r in merged["rows"]} == {"tiny_ppo@7", "tiny_ppo@8", "casau (again)", "random"}
    with (tmp_path / "merged" / "seeds.csv").open() as f, (tmp_path / "seeds.csv").open() as g:
        assert list(csv.DictReader(f)) == list(csv.DictReader(g))
