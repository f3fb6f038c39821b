"""tailsitter-benchmark: outputs, batched = one env at a time, fair seeds, who flies what, statistics at any K."""

from __future__ import annotations

import copy
import csv
import json
import math
import shutil
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import tailsitter  # noqa: F401
from tailsitter.controllers.registry import RandomPolicy, make_policy
from tailsitter.controllers.rollout import true_states
from tailsitter.scripts import benchmark as bench
from tailsitter.scripts.benchmarking import backends, conditions, episodes, plots, policies, report, statistics
from tailsitter.scripts.benchmarking.conditions import Condition, condition_env_kwargs, sweep_conditions
from tailsitter.scripts.benchmarking.episodes import METRICS, TIMING_METRICS, Group, fly_group


@pytest.fixture(scope="module")
def agent_dir(tmp_path_factory):
    """An SB3 hover agent given by path, as a user's own: a copy of the shipped ``hover_ppo`` in a
    folder named ``final`` (training one here took 106 s of the suite)."""
    pytest.importorskip("stable_baselines3")
    from tailsitter.controllers.sb3_policy import agent_directory

    folder = Path(shutil.copytree(agent_directory("hover_ppo"), tmp_path_factory.mktemp("agent") / "final"))
    meta_path = folder / "meta.json"  # a run of its own, not one of a config's training seeds
    meta = json.loads(meta_path.read_text())
    meta.pop("family", None)
    meta_path.write_text(json.dumps(meta))
    return folder


@pytest.mark.slow  # the whole benchmark end to end (~1-2 min): `pytest -m slow`, run by `make test`
def test_two_episode_benchmark_writes_table_csv_and_plots(tmp_path, agent_dir):
    result = bench.run(["--tasks", "hover", "transition", "--episodes", "2", "--agents", str(agent_dir),
                         "--baselines", "casau", "--sweep", "mass", "--sweep-episodes", "1", "--out", str(tmp_path),
                         "--no-progress"])
    md = (tmp_path / "benchmark.md").read_text()
    assert "## hover (TailSitter/Hover-v0)" in md and "## transition (TailSitter/Transition-v0)" in md
    assert "| random |" in md and "| final |" in md  # the floor and the agent (named by its directory)
    with (tmp_path / "summary.csv").open() as f:
        rows = list(csv.DictReader(f))
    nominal = [r for r in rows if r["sweep"] == "nominal"]
    assert {"random", "final", "casau"} <= {r["policy"] for r in nominal if r["task"] == "hover"}
    assert all(r["episodes"] == "2" for r in nominal)
    with (tmp_path / "episodes.csv").open() as f:
        flown = list(csv.DictReader(f))
    assert len([e for e in flown if e["sweep"] == "nominal"]) == 2 * len(nominal)
    # the mass sweep: 5 points x policies x 1 episode, and its curve
    assert {float(r["value"]) for r in rows if r["sweep"] == "mass"} == set(conditions.SWEEP_VALUES["mass"])
    for name in ("hover_metrics.png", "transition_metrics.png", "sweep_hover_mass.png", "sweep_transition_mass.png"):
        assert (tmp_path / name).stat().st_size > 10_000, name
    # the agent trained on hover is not flown on transition, and the run says so
    assert "final" not in {r["policy"] for r in nominal if r["task"] == "transition"}
    assert "transition: skipped agent final (trained on TailSitter/Hover-v0, not this task)" in result["notes"]
    assert len(result["plots"]) == 4


# --- the batch flies as single envs ------------------------------------------------------------------


def _reference_episode(env, policy, seed: int) -> dict[str, float]:
    """The metrics of one episode of a SINGLE env, in a plain loop written apart from the benchmark's
    (the one-env-at-a-time benchmark it replaces)."""
    base = env.unwrapped
    obs, info = env.reset(seed=seed)
    policy.reset()
    z0 = min_z = base.state["z"]
    err2 = err_max = thrust2 = torque2 = thrust_int = torque_int = ret = 0.0
    since, steps, terminated, truncated, crashed = None, 0, False, False, False
    while not (terminated or truncated):
        action, _ = policy.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, info = env.step(action)
        steps += 1
        min_z = min(min_z, base.state["z"])
        e, thrust, torque = float(info["tracking_error"]), float(info["thrust"]), float(info["torque"])
        err2, err_max = err2 + e * e, max(err_max, e)
        thrust2, torque2 = thrust2 + thrust * thrust, torque2 + torque * torque
        thrust_int, torque_int = thrust_int + abs(thrust) * base.dt, torque_int + abs(torque) * base.dt
        ret += float(reward)
        crashed = crashed or bool(info["crashed"])
        since = (since if since is not None else float(info["time"])) if info["is_success"] else None
    success = bool(info["is_success"]) and not terminated
    return {"success": float(success), "failure": float(terminated), "crashed": float(crashed),
            "time_to_success": since if success else math.nan, "altitude_lost": max(0.0, z0 - min_z),
            "tracking_rms": math.sqrt(err2 / steps), "tracking_max": err_max, "thrust_rms": math.sqrt(thrust2 / steps),
            "torque_rms": math.sqrt(torque2 / steps), "thrust_integral": thrust_int, "torque_integral": torque_int,
            "return": ret, "duration": steps * base.dt}


def _assert_same(batched: list[dict], reference: list[dict], rel: float, skip=()) -> None:
    for b, r in zip(batched, reference, strict=True):
        for m in METRICS:
            if m in TIMING_METRICS or m in skip:
                continue
            if math.isnan(r[m]):
                assert math.isnan(b[m]), (m, b[m])
            else:
                assert b[m] == pytest.approx(r[m], rel=rel, abs=1e-12), (m, b["seed"], b[m], r[m])


def _spec(task: str, name: str) -> policies.PolicySpec:
    specs, _ = policies.select_policies(task, (name,) if name in policies.BASELINES else (),
                                        () if name in policies.BASELINES or name == "random" else (name,))
    return specs[0]


@pytest.mark.parametrize("condition", [Condition(), sweep_conditions("wind")[-1], sweep_conditions("noise")[3]],
                         ids=["nominal", "gust 10 m/s", "noise x5"])
def test_batched_episodes_equal_one_env_at_a_time_for_the_same_seeds(condition):
    """K aircraft in one vector env give each episode's metrics as the single env seeded base + k
    (casau's LQR and the random floor; Dryden turbulence, a gust, sensor noise)."""
    k, seed = 3, 11
    for name in ("casau", "random"):
        spec = _spec("hover", name)
        result = fly_group(Group(0, "hover", spec, condition, k, seed))
        assert [r["seed"] for r in result.records] == [seed, seed + 1, seed + 2] and not result.notes
        env = gym.make("TailSitter/Hover-v0", **condition_env_kwargs("hover", condition, spec.env_kwargs))
        reference = []
        for i in range(k):
            policy = (RandomPolicy(copy.deepcopy(env.action_space), seed=seed + i) if name == "random"
                      else make_policy(name, env))
            reference.append(_reference_episode(env, policy, seed + i))
        _assert_same(result.records, reference, rel=1e-12)  # measured: equal to 1.6e-16
        if name == "random":  # random episodes end at different steps: later steps were ignored
            assert len({r["duration"] for r in result.records}) > 1


def test_an_agent_in_one_network_call_flies_as_one_env_at_a_time(agent_dir):
    """An SB3 agent predicts the K aircraft in one call: float32 rounding of a batched matrix product
    differs from a single row's (measured 2e-7 relative on the shipped hover_ppo), nothing else."""
    spec = _spec("hover", str(agent_dir))
    result = fly_group(Group(0, "hover", spec, Condition(), 2, 3))
    env = gym.make("TailSitter/Hover-v0", **spec.env_kwargs)
    policy = make_policy(str(agent_dir), env)
    _assert_same(result.records, [_reference_episode(env, policy, 3 + i) for i in range(2)], rel=1e-5)


@pytest.mark.parametrize("sweep, value", [("mass", 1.2), ("aero", 0.6)])
def test_mismatch_sweeps_change_the_aircraft_not_the_policy(sweep, value):
    """A mass or aerodynamic sweep point flies the policy built for the NOMINAL aircraft on the
    changed one: as a single env with the scaled airframe flown by the nominal controller."""
    condition = next(c for c in sweep_conditions(sweep) if c.value == value)
    spec = _spec("hover", "casau")
    venv = episodes.make_group_env(Group(0, "hover", spec, condition, 2, 0))
    _, info = venv.reset(seed=0)
    drawn = info["randomization"]
    assert venv.unwrapped.airframe.mass == gym.make("TailSitter/Hover-v0").unwrapped.airframe.mass  # nominal
    if sweep == "mass":
        assert np.all(drawn["mass"] == value) and np.all(drawn["inertia"] == value) and np.all(drawn["aero_scale"] == 1)
    else:
        assert np.all(drawn["aero_scale"] == value) and np.all(drawn["mass"] == 1)
    result = fly_group(Group(0, "hover", spec, condition, 2, 0))
    nominal_env = gym.make("TailSitter/Hover-v0", **spec.env_kwargs)
    nominal = nominal_env.unwrapped.airframe
    true = (nominal.with_changes(mass=value * nominal.mass, inertia_yy=value * nominal.inertia_yy) if sweep == "mass"
            else nominal.with_aero_scale(value))
    env = gym.make("TailSitter/Hover-v0", **{**spec.env_kwargs, "airframe": true})
    reference = [_reference_episode(env, make_policy("casau", nominal_env), i) for i in range(2)]
    # the reward's effort term is relative to the nominal hover thrust in the vector env, to the
    # true one in the single env: the return differs (1.5e-3 at mass 1.2), the flight does not
    _assert_same(result.records, reference, rel=1e-9, skip=("return",))


def test_same_seeds_give_the_same_records_and_a_batch_of_more_aircraft_extends_it():
    spec = _spec("hover", "casau")
    first = fly_group(Group(0, "hover", spec, Condition(), 2, 5)).records
    again = fly_group(Group(0, "hover", spec, Condition(), 3, 5)).records
    # NaN (a metric the episode does not define: no settling time) as None, which compares equal
    strip = [{k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in r.items()
              if k not in TIMING_METRICS} for r in first + again]
    assert strip[:2] == strip[2:4]  # seeds 5, 6 alike in a batch of 2 and of 3
    assert strip[4]["seed"] == 7 and strip[4] != {**strip[3], "seed": 7}


def test_a_group_is_one_simulation_of_k_aircraft_whatever_the_machine(monkeypatch):
    """The grouping of aircraft into MuJoCo simulations changes a crash step at 1e-15: it is pinned."""
    monkeypatch.setattr("os.sched_getaffinity", lambda pid: set(range(8)), raising=False)
    venv = episodes.make_group_env(Group(0, "hover", _spec("hover", "random"), Condition(), 4, 0))
    assert (venv.unwrapped.fleet.nsim, venv.unwrapped.fleet.per) == (1, 4)


def test_every_policy_meets_the_same_initial_states():
    """Fairness: a group's aircraft k starts as the single env seeded base + k, whatever the policy
    (its wind and noise too: the equality of whole episodes above)."""
    specs, _ = policies.select_policies("hover", ("casau",), ())
    starts = set()
    for spec in specs:
        venv = episodes.make_group_env(Group(0, "hover", spec, Condition(), 3, 9))
        venv.reset(seed=9)
        starts.add(true_states(venv).tobytes())
        env = gym.make("TailSitter/Hover-v0", **spec.env_kwargs)
        env.reset(seed=10)
        assert np.array_equal(list(env.unwrapped.state.values()), true_states(venv)[1])
    assert len(starts) == 1 and len(specs) == 2


# --- who flies what -----------------------------------------------------------------------------


FITS = {"hover": {"casau"}, "transition": {"pucci", "casau"}, "recovery": {"casau"}, "path_following": {"consolini"}}
"""Who flies what: each baseline's declared requirements (registry.policy_requirements)."""


def test_every_baseline_flies_only_what_it_fits():
    from tailsitter.controllers.registry import policy_requirements
    from tailsitter.envs import DEFAULT_AIRFRAMES

    for task, expected in FITS.items():
        specs, skipped = policies.select_policies(task, policies.BASELINES, ("hover_ppo",))
        assert {s.name for s in specs} == expected | {"random"} | ({"hover_ppo"} if task == "hover" else set())
        for spec in specs:
            if spec.name in policies.BASELINES:
                assert policy_requirements(spec.name).fits(task, spec.airframe)
        assert len(skipped) == len(policies.BASELINES) - len(expected) + (task != "hover")
    casau = {s.label: s for s in policies.select_policies("transition", ("casau",), ())[0]}
    assert casau["casau [casau airframe]"].airframe == "casau" != DEFAULT_AIRFRAMES["transition"]


def test_the_cli_prints_one_line_per_skipped_task_and_policy(tmp_path, monkeypatch, capsys):
    flown = []
    monkeypatch.setattr(backends, "fly_group", lambda group, on_record=None: flown.append(group) or
                        episodes.GroupResult(group, [], []))
    assert bench.main(["--tasks", *FITS, "--agents", "hover_ppo", "--episodes", "1", "--out", str(tmp_path / "b"),
                       "--no-progress"]) == 0
    lines = [x for x in capsys.readouterr().out.splitlines() if x.startswith("skip: ")]
    pairs = [(task, name) for task in FITS for name in (*policies.BASELINES, "hover_ppo")
             if name not in FITS[task] and not (task == "hover" and name == "hover_ppo")]
    assert len(lines) == len(pairs) == 10
    for task, name in pairs:
        assert sum(x.startswith(f"skip: {task}: skipped ") and f" {name} (" in x for x in lines) == 1, (task, name)
    assert {(g.task, g.policy.name) for g in flown} == {(t, n) for t, names in FITS.items() for n in names} | {
        (t, "random") for t in FITS} | {("hover", "hover_ppo")}
    assert "hover: skipped pucci (it fits transition on the pucci airframe)" in lines[0]


def test_two_agents_with_the_same_folder_name_get_different_labels(tmp_path):
    pytest.importorskip("stable_baselines3")
    shipped = Path(tailsitter.__file__).parent / "models" / "hover_ppo"
    a = shutil.copytree(shipped, tmp_path / "a" / "hover_ppo")
    b = shutil.copytree(shipped, tmp_path / "b" / "hover_ppo")
    specs, _ = policies.select_policies("hover", (), [str(a), str(b), "hover_ppo"])
    assert [s.label for s in specs] == ["a/hover_ppo", "b/hover_ppo", "hover_ppo", "random"]
    assert policies.agent_labels([str(a), str(b)]) == ["a/hover_ppo", "b/hover_ppo"]
    assert policies.agent_labels(["runs/x/final", "runs/y/final", "casau"]) == ["x/final", "y/final", "agent casau"]


# --- conditions ---------------------------------------------------------------------------------


def test_wind_sweep_adds_the_gust_to_the_task_wind_read_from_the_task():
    wind = sweep_conditions("wind")
    assert [c.value for c in wind] == list(conditions.SWEEP_VALUES["wind"])
    hover = condition_env_kwargs("hover", wind[-1])["wind"]
    assert hover["type"] == "sum" and hover["components"][0]["type"] == "dryden"  # HoverTask.default_wind
    assert "wind" not in condition_env_kwargs("hover", wind[0])  # amplitude 0: the task's own wind
    env = gym.make("TailSitter/Transition-v0", **condition_env_kwargs("transition", wind[-1]))
    env.reset(seed=0)
    # at the gust's peak the transition env (calm by default) sees exactly the gust amplitude, upwards
    peak = conditions.GUST_START + 0.5 * conditions.GUST_DURATION
    assert env.unwrapped.wind.velocity(peak, 0.0, 0.0) == pytest.approx((0.0, 10.0))
    with pytest.raises(ValueError, match="unknown sweep"):
        sweep_conditions("temperature")


def test_noise_sweep_scales_the_casau_sensor_noise():
    noise = sweep_conditions("noise")
    assert [c.value for c in noise] == list(conditions.SWEEP_VALUES["noise"])
    five = next(c for c in noise if c.value == 5.0)
    assert five.sensor_noise["velocity"] == pytest.approx(0.5)  # 5 x Casau's 0.1 m/s
    assert five.sensor_noise["pitch"] == pytest.approx(5 * math.radians(0.1))
    venv = episodes.make_group_env(Group(0, "hover", _spec("hover", "random"), five, 2, 0))
    obs, _ = venv.reset(seed=0)
    assert np.all(np.isfinite(obs)) and venv.unwrapped.config.sensor_noise.velocity == pytest.approx(0.5)


# --- statistics and plots at every episode count ---------------------------------------------------


def test_wilson_interval_matches_the_closed_form():
    lo, hi = statistics.wilson_interval(5, 10)
    assert lo == pytest.approx(0.2366, abs=1e-4) and hi == pytest.approx(0.7634, abs=1e-4)
    lo, hi = statistics.wilson_interval(0, 20)
    assert lo == 0.0 and hi == pytest.approx(0.1611, abs=1e-4)
    assert all(math.isnan(v) for v in statistics.wilson_interval(0, 0))


def test_t_interval_skips_undefined_values():
    mean, _lo, hi, n = statistics.t_interval([1.0, 2.0, 3.0, math.nan])
    assert n == 3 and mean == pytest.approx(2.0)
    assert hi - mean == pytest.approx(4.302653 * 1.0 / math.sqrt(3), rel=1e-5)  # t(0.975, 2) s / sqrt(n)


def _synthetic_records(k: int, seed: int = 0) -> list[dict]:
    """k episodes each of four policies: always, never, half successful, and undefined metrics."""
    rng = np.random.default_rng(seed + k)
    records = []
    for policy, successes in (("always", k), ("never", 0), ("half", k // 2), ("lucky", 1)):
        for i in range(k):
            ok = i < successes
            metrics = {m: float(rng.uniform(0.0, 2.0)) for m in METRICS}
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

    rows = statistics.summarise(_synthetic_records(k))
    for r in rows:
        for m in episodes.RATE_METRICS:
            ci = stats.binomtest(round(r[m] * k), k).proportion_ci(method="wilson")
            assert (r[f"{m}_lo"], r[f"{m}_hi"]) == pytest.approx((ci.low, ci.high), abs=1e-12)
        for m in METRICS:
            v, lo, hi = r[m], r[f"{m}_lo"], r[f"{m}_hi"]
            if math.isfinite(lo):
                assert lo <= v <= hi, (k, r["policy"], m, lo, v, hi)
            if m in episodes.NON_NEGATIVE_METRICS and math.isfinite(lo):
                assert lo >= 0.0, (m, lo)
    import matplotlib.pyplot as plt

    for fig in (plots.task_figure("hover", rows), plots.sweep_figure("hover", "mass", rows)):
        plt.close(fig)  # built (error bars checked by matplotlib) and laid out; saving costs 1 s more
    if k in (1, 12):
        assert plots.plot_task(tmp_path / "t.png", "hover", rows).stat().st_size > 10_000
        assert plots.plot_sweep(tmp_path / "s.png", "hover", "mass", rows).stat().st_size > 10_000


def test_error_bars_are_never_negative_and_undefined_metrics_are_missing():
    rows = statistics.summarise(_synthetic_records(3))
    sel = [r for r in rows if r["sweep"] == "nominal"]
    for metric in plots.PLOT_METRICS:
        _values, err, defined = plots.bar_data(sel, metric)
        assert np.all(err >= 0), metric
        assert np.array_equal(defined, np.isfinite([r[metric] for r in sel]))
    fig = plots.task_figure("hover", sel)
    ax = fig.axes[plots.PLOT_METRICS.index("time_to_success")]
    never = [r["policy"] for r in sel].index("never")
    heights = [p.get_height() for p in ax.patches]
    assert len(heights) == len(sel) - 1  # no bar at all (not a zero bar) for the policy that never succeeded
    assert any(t.get_text() == "n/a" for t in ax.texts)
    assert never not in [round(p.get_x() + p.get_width() / 2) for p in ax.patches]
    md = report.markdown_table(rows, [], 3, 0)
    line = next(x for x in md.splitlines() if x.startswith("| never |"))
    cells = [c.strip() for c in line.split("|")]
    assert cells[2].startswith("0%") and cells[4] == "–"  # t success is undefined, shown as missing


def test_pvtol_quantities_are_labelled_as_normalised_units(tmp_path):
    records = [{**r, "task": "path_following", "airframe": "pvtol", "units": "normalised"}
               for r in _synthetic_records(2) if r["sweep"] == "nominal"]
    rows = statistics.summarise(records)
    assert all(r["units"] == "normalised" for r in rows)
    md = report.markdown_table(rows, [], 2, 0)
    section = md.split("## path_following")[1]
    header = next(x for x in section.splitlines() if x.startswith("| policy |"))
    assert "normalised units" in section.splitlines()[0]
    assert "[m]" not in header and "[N]" not in header and "[s]" not in header and "[N·m]" not in header
    assert "alt. lost [norm.]" in header and "T RMS [norm.]" in header
    assert "compute [ms]" in header  # wall clock stays in milliseconds
    report.write_csv(tmp_path / "summary.csv", rows)
    with (tmp_path / "summary.csv").open() as f:
        assert {r["units"] for r in csv.DictReader(f)} == {"normalised"}
    hover = report.markdown_table(statistics.summarise(_synthetic_records(2)), [], 2, 0)
    assert "alt. lost [m]" in hover and "T RMS [N]" in hover


# --- interruption and episodes on disk -------------------------------------------------------------


def _fly_group_calling(monkeypatch, before_each_record):
    """``fly_group`` that calls ``before_each_record(record)`` before the CLI sees each record."""
    real = backends.fly_group

    def spy(group, on_record=None):
        def wrapped(record):
            before_each_record(record)
            on_record(record)

        return real(group, wrapped)

    monkeypatch.setattr(backends, "fly_group", spy)


def test_interrupted_benchmark_keeps_every_episode_and_exits_130(tmp_path, monkeypatch, capsys):
    seen = []

    def interrupt_at_the_third(record):
        seen.append(record)
        if len(seen) == 3:
            raise KeyboardInterrupt

    _fly_group_calling(monkeypatch, interrupt_at_the_third)
    out = tmp_path / "results"
    code = bench.main(["--tasks", "hover", "--baselines", "--agents", "--episodes", "5", "--out", str(out),
                       "--no-progress"])
    captured = capsys.readouterr()
    assert code == 130 and "Traceback" not in captured.err
    assert "interrupted" in captured.err.lower()
    with (out / "episodes.csv").open() as f:
        kept = list(csv.DictReader(f))
    assert [int(e["seed"]) for e in kept] == [int(r["seed"]) for r in seen[:2]]  # the two that ended
    assert "interrupted after 2 episodes" in (out / "benchmark.md").read_text()
    with (out / "summary.csv").open() as f:
        assert [r["episodes"] for r in csv.DictReader(f)] == ["2"]


def test_episode_rows_are_on_disk_as_soon_as_each_episode_ends(tmp_path, monkeypatch):
    """Under the temporary name episodes.incomplete-<pid>.csv while the run lasts (a killed run
    leaves no episodes.csv that reads as complete), renamed episodes.csv when it ends."""
    rows_on_disk = []

    def count(record):
        assert not (tmp_path / "results" / "episodes.csv").exists()
        (writing,) = (tmp_path / "results").glob("episodes.incomplete-*.csv")
        with writing.open() as f:
            rows_on_disk.append(len(list(csv.DictReader(f))))

    _fly_group_calling(monkeypatch, count)
    assert bench.main(["--tasks", "hover", "--baselines", "--agents", "--episodes", "3", "--out",
                       str(tmp_path / "results"), "--no-progress"]) == 0
    assert rows_on_disk == [0, 1, 2]
    assert sorted(p.name for p in (tmp_path / "results").glob("episodes*")) == ["episodes.csv"]


def test_a_large_row_finishes_its_episodes_batch_by_batch(tmp_path, monkeypatch, capsys):
    """6 episodes of a row flown as batches of 2 aircraft: stopped when the third batch starts,
    the 4 episodes of the first two batches are kept (in one batch of 6, none would have ended)."""
    real = backends.fly_group
    batches = []

    def stop_at_the_third(group, on_record=None):
        batches.append((group.seed, group.episodes))
        if len(batches) == 3:
            raise KeyboardInterrupt
        return real(group, on_record)

    monkeypatch.setattr(backends, "fly_group", stop_at_the_third)
    out = tmp_path / "results"
    code = bench.main(["--tasks", "hover", "--baselines", "casau", "--agents", "--episodes", "6", "--batch-aircraft",
                       "2", "--out", str(out), "--no-progress"])
    assert code == 130 and "Traceback" not in capsys.readouterr().err
    assert batches == [(0, 2), (2, 2), (4, 2)]  # consecutive seeds, casau's row first
    with (out / "episodes.csv").open() as f:
        assert [int(e["seed"]) for e in csv.DictReader(f)] == [0, 1, 2, 3]
    with (out / "summary.csv").open() as f:
        assert [(r["policy"], r["episodes"]) for r in csv.DictReader(f)] == [("casau", "4")]
