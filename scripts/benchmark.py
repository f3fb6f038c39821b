"""``tailsitter-benchmark``: every task x policy, K episodes with the same seeds, flight-control metrics.

Example::

    tailsitter-benchmark --tasks hover transition --episodes 20 --agents models/hover_ppo models/transition_ppo \
        --sweep wind mass aero noise --out results/benchmark

Fairness: episode ``k`` of every policy resets the env with ``seed = base_seed + k``. The env
derives the initial state, the wind's generator and the sensor noise's generator from that seed
(``envs/env.py``), and the random floor is re-seeded with it, so all policies meet the same
initial states, gusts and noise samples. Policies are built once per task from the NOMINAL env
(default airframe, calm air, no noise) and fly the perturbed env of a sweep: a model-mismatch
sweep is a real mismatch.

Metrics per episode (SI): success (``info["is_success"]`` at the last step of an episode that was
not terminated), failure (terminated: ground crash, flight envelope or divergence), time to
success (first instant from which ``is_success`` holds to the end), altitude lost
(``max(z0 - z)``, >= 0), tracking error (the task's ``info["tracking_error"]``: RMS and max),
control effort (applied thrust and torque: RMS and time integral of the magnitude), compute time
per action (wall clock of ``predict``), return. Aggregates: Wilson 95 % intervals for rates,
Student-t 95 % intervals for means (over the episodes where the metric is defined).
Outputs in ``--out``: ``benchmark.md``, ``summary.csv``, ``episodes.csv``, ``<task>_metrics.png``
and, with ``--sweep``, ``sweep_<task>_<sweep>.png``.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import tailsitter  # noqa: F401  (registers the env ids)
from tailsitter.controllers.base import Policy

TASK_IDS = {
    "hover": "TailSitter/Hover-v0",
    "transition": "TailSitter/Transition-v0",
    "recovery": "TailSitter/Recovery-v0",
    "path_following": "TailSitter/PathFollowing-v0",
}
BASELINES = ("pucci", "casau", "consolini")
SWEEPS = ("wind", "mass", "aero", "noise")
Z95 = 1.959963984540054

# --- the random floor ------------------------------------------------------------------------


class RandomPolicy(Policy):
    """Uniform random actions in the env's bounds; :meth:`seed` makes an episode reproducible."""

    def __init__(self, action_space):
        self.low = np.asarray(action_space.low, dtype=np.float64)
        self.high = np.asarray(action_space.high, dtype=np.float64)
        self.rng = np.random.default_rng(0)

    def seed(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return self.rng.uniform(self.low, self.high), state


# --- perturbed models ------------------------------------------------------------------------


@dataclass(frozen=True)
class ScaledCoefficients:
    """A coefficient model with c_L and c_D multiplied by constants (model-mismatch sweeps)."""

    base: Any
    lift_scale: float = 1.0
    drag_scale: float = 1.0

    def coefficients(self, alpha: float) -> tuple[float, float]:
        cl, cd = self.base.coefficients(alpha)
        return self.lift_scale * cl, self.drag_scale * cd

    def coefficients_array(self, alpha):
        cl, cd = self.base.coefficients_array(alpha)
        return self.lift_scale * cl, self.drag_scale * cd


def scaled_airframe(airframe, mass_scale: float = 1.0, aero_scale: float = 1.0):
    """``airframe`` with its mass (and inertia, same density) and aerodynamic coefficients scaled."""
    if not (mass_scale > 0 and aero_scale >= 0):
        raise ValueError(f"need mass_scale > 0 and aero_scale >= 0, got {mass_scale}, {aero_scale}")
    surfaces = tuple(
        replace(s, coefficients=ScaledCoefficients(s.coefficients, aero_scale, aero_scale)) for s in airframe.surfaces
    ) if aero_scale != 1.0 else airframe.surfaces
    return airframe.with_changes(mass=airframe.mass * mass_scale, inertia_yy=airframe.inertia_yy * mass_scale,
                                 surfaces=surfaces)


@dataclass(frozen=True)
class Condition:
    """One flight condition: the nominal one or a point of a robustness sweep."""

    sweep: str = "nominal"
    value: float = 0.0
    env_kwargs: dict = field(default_factory=dict)
    mass_scale: float = 1.0
    aero_scale: float = 1.0


SWEEP_VALUES = {
    "wind": (0.0, 2.5, 5.0, 7.5, 10.0),  # one-cosine gust amplitude [m/s]
    "mass": (0.8, 0.9, 1.0, 1.1, 1.2),  # true mass / nominal mass
    "aero": (0.6, 0.8, 1.0, 1.2, 1.4),  # true c_L, c_D / nominal
    "noise": (0.0, 1.0, 2.0, 5.0, 10.0),  # multiple of Casau's sensor noise
}
SWEEP_LABELS = {
    "wind": "gust amplitude [m/s]",
    "mass": "mass scale (true / nominal)",
    "aero": "aerodynamic coefficient scale (true / nominal)",
    "noise": "sensor noise (multiple of Casau VII-A)",
}
GUST_START = 1.0  # [s]
GUST_DURATION = 1.0  # [s]


def sweep_conditions(sweep: str, gust_direction: tuple[float, float] = (0.0, 1.0), values=None) -> list[Condition]:
    """The conditions of one sweep (``wind``, ``mass``, ``aero``, ``noise``)."""
    if sweep not in SWEEPS:
        raise ValueError(f"unknown sweep {sweep!r}; expected some of {SWEEPS}")
    out = []
    for v in values or SWEEP_VALUES[sweep]:
        v = float(v)
        if sweep == "wind":
            wind = {"type": "gust", "amplitude": v, "direction": tuple(gust_direction), "start": GUST_START,
                    "duration": GUST_DURATION} if v else None
            out.append(Condition("wind", v, {"wind": wind}))
        elif sweep == "mass":
            out.append(Condition("mass", v, mass_scale=v))
        elif sweep == "aero":
            out.append(Condition("aero", v, aero_scale=v))
        else:
            from tailsitter.envs.env import SENSOR_NOISE_PRESETS

            base = SENSOR_NOISE_PRESETS["casau"]
            noise = {k: v * getattr(base, k) for k in ("position", "velocity", "pitch", "pitch_rate")}
            out.append(Condition("noise", v, {"sensor_noise": noise}))
    return out


def make_env(task: str, condition: Condition = Condition(), **policy_env_kwargs):
    """The env of ``task`` flown under ``condition`` (true airframe perturbed as it says).

    A swept gust blows on top of the task's default wind (Hover: light Dryden turbulence).
    ``policy_env_kwargs``: what the policy needs of the env (e.g. Pucci's ``control_dt``).
    """
    env_id = TASK_IDS[task]
    kwargs = {**policy_env_kwargs, **condition.env_kwargs}
    if kwargs.get("wind") is not None:
        default = getattr(gym.make(env_id).unwrapped.task, "default_wind", None)
        if default is not None:
            kwargs["wind"] = {"type": "sum", "components": [default, kwargs["wind"]]}
    elif "wind" in kwargs:
        del kwargs["wind"]  # amplitude 0: the task's default wind
    if condition.mass_scale != 1.0 or condition.aero_scale != 1.0:
        nominal = gym.make(env_id, **policy_env_kwargs).unwrapped.airframe
        kwargs["airframe"] = scaled_airframe(nominal, condition.mass_scale, condition.aero_scale)
    return gym.make(env_id, **kwargs)


# --- policies --------------------------------------------------------------------------------


def baseline_env_kwargs(name: str) -> dict[str, Any]:
    """What a baseline needs of the env (``registry.policy_env_kwargs``; e.g. Pucci: ``control_dt``)."""
    try:
        from tailsitter.controllers.registry import policy_env_kwargs
    except ImportError:
        return {}
    try:
        return dict(policy_env_kwargs(name))
    except (ImportError, AttributeError, ValueError):
        return {}



def make_baseline(name: str, env) -> tuple[Policy | None, str]:
    """(policy, note): the policy from ``controllers/registry.py``, or None and why it was skipped."""
    try:
        from tailsitter.controllers.registry import make_policy
    except ImportError as error:
        return None, f"controllers/registry.py not available: {error}"
    try:
        # task-specific choices are the controller's own (e.g. Casau's automaton drives to hover on
        # the hover and recovery tasks: CasauController.from_env)
        return make_policy(name, env), "registry"
    except (ImportError, ValueError, TypeError, NotImplementedError, KeyError, AttributeError) as error:
        return None, f"{type(error).__name__}: {error}"


def agent_env_id(path: str | Path) -> str | None:
    meta = Path(path) / "meta.json"
    if Path(path).suffix == ".zip":
        meta = Path(path).parent / "meta.json"
    return json.loads(meta.read_text()).get("env_id") if meta.is_file() else None


@dataclass
class Entry:
    """A policy and the env keyword arguments it flies with (its control period, if it needs one)."""

    policy: Policy
    env_kwargs: dict[str, Any] = field(default_factory=dict)


def build_policies(task: str, baselines, agents, notes: list[str]) -> dict[str, Entry]:
    """Policies that apply to ``task``, built from its nominal env; skipped ones get a note."""
    from tailsitter.controllers.sb3_policy import load_sb3_policy

    entries: dict[str, Entry] = {}
    for name in baselines:
        kwargs = baseline_env_kwargs(name)
        try:
            env = make_env(task, **kwargs)
        except ValueError as error:  # e.g. consolini's pvtol airframe has no wing for the transition task
            notes.append(f"{task}: skipped baseline {name!r} ({error})")
            continue
        policy, note = make_baseline(name, env)
        env.close()
        if policy is None:
            notes.append(f"{task}: skipped baseline {name!r} ({note})")
        else:
            default_airframe = gym.make(TASK_IDS[task]).unwrapped.airframe.name
            own = kwargs.get("airframe")
            label = name
            if own is not None and getattr(own, "name", own) != default_airframe:
                label = f"{name} [{getattr(own, 'name', own)} airframe]"  # not the task's default aircraft
            entries[label] = Entry(policy, kwargs)
            if kwargs:
                notes.append(f"{task}: {name} flies with {kwargs} (what the controller needs)")
    env = make_env(task)
    for path in agents:
        env_id = agent_env_id(path)
        if env_id != TASK_IDS[task]:
            continue
        try:
            policy = load_sb3_policy(path, env)
        except (ValueError, ImportError) as error:
            notes.append(f"{task}: skipped agent {path} ({error})")
            continue
        entries[Path(path).stem if Path(path).suffix == ".zip" else Path(path).name] = Entry(policy)
    entries["random"] = Entry(RandomPolicy(env.unwrapped.action_space))
    env.close()
    return entries


# --- one episode -----------------------------------------------------------------------------

METRICS = (
    "success", "failure", "crashed", "time_to_success", "altitude_lost", "tracking_rms", "tracking_max",
    "thrust_rms", "torque_rms", "thrust_integral", "torque_integral", "compute_ms", "compute_ms_max",
    "return", "duration",
)
RATE_METRICS = ("success", "failure", "crashed")
TIMING_METRICS = ("compute_ms", "compute_ms_max")


def run_episode(env, policy: Policy, seed: int, record: bool = False) -> tuple[dict[str, float], np.ndarray | None]:
    """Fly one episode from ``env.reset(seed=seed)``; returns (metrics, trajectory or None).

    The trajectory rows are ``t, x, z, theta, vx, vz, q, thrust, torque, reward`` (true state, SI).
    """
    base = env.unwrapped
    obs, info = env.reset(seed=seed)
    policy.reset()
    if hasattr(policy, "seed"):
        policy.seed(seed)
    dt = base.dt
    z0 = base.state["z"]
    min_z = z0
    rows = []
    err2 = err_max = thrust2 = torque2 = thrust_int = torque_int = ret = 0.0
    compute = []
    success_since = None
    steps = 0
    terminated = truncated = False
    crashed = False
    while not (terminated or truncated):
        start = time.perf_counter()
        action, _ = policy.predict(obs, deterministic=True)
        compute.append(time.perf_counter() - start)
        obs, reward, terminated, truncated, info = env.step(action)
        steps += 1
        s = base.state
        min_z = min(min_z, s["z"])
        e = float(info["tracking_error"])
        err2 += e * e
        err_max = max(err_max, e)
        thrust, torque = float(info["thrust"]), float(info["torque"])
        thrust2 += thrust * thrust
        torque2 += torque * torque
        thrust_int += abs(thrust) * dt
        torque_int += abs(torque) * dt
        ret += float(reward)
        crashed = crashed or bool(info.get("crashed", False))
        if info["is_success"]:
            if success_since is None:
                success_since = float(info["time"])
        else:
            success_since = None
        if record:
            rows.append((info["time"], s["x"], s["z"], s["theta"], s["vx"], s["vz"], s["q"], thrust, torque, reward))
    success = bool(info["is_success"]) and not terminated
    metrics = {
        "success": float(success),
        "failure": float(terminated),
        "crashed": float(crashed),
        "time_to_success": success_since if success else math.nan,
        "altitude_lost": max(0.0, z0 - min_z),
        "tracking_rms": math.sqrt(err2 / steps),
        "tracking_max": err_max,
        "thrust_rms": math.sqrt(thrust2 / steps),
        "torque_rms": math.sqrt(torque2 / steps),
        "thrust_integral": thrust_int,
        "torque_integral": torque_int,
        "compute_ms": 1e3 * float(np.mean(compute)),
        "compute_ms_max": 1e3 * float(np.max(compute)),
        "return": ret,
        "duration": steps * dt,
    }
    return metrics, (np.array(rows, dtype=np.float64) if record else None)


# --- statistics ------------------------------------------------------------------------------


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion."""
    if n <= 0:
        return math.nan, math.nan
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def t_interval(values) -> tuple[float, float, float, int]:
    """(mean, low, high, n) with a Student-t 95 % interval over the finite values."""
    from scipy import stats

    v = np.asarray([x for x in values if math.isfinite(x)], dtype=np.float64)
    n = len(v)
    if n == 0:
        return math.nan, math.nan, math.nan, 0
    mean = float(v.mean())
    if n == 1:
        return mean, math.nan, math.nan, 1
    half = float(stats.t.ppf(0.975, n - 1) * v.std(ddof=1) / math.sqrt(n))
    return mean, mean - half, mean + half, n


def summarise(episodes: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (task, policy, sweep, value): rates with Wilson, means with t intervals."""
    groups: dict[tuple, list[dict]] = {}
    for e in episodes:
        groups.setdefault((e["task"], e["policy"], e["sweep"], e["value"]), []).append(e)
    rows = []
    for (task, policy, sweep, value), eps in groups.items():
        row: dict[str, Any] = {"task": task, "policy": policy, "sweep": sweep, "value": value, "episodes": len(eps)}
        for m in METRICS:
            values = [e[m] for e in eps]
            if m in RATE_METRICS:
                k = int(sum(values))
                lo, hi = wilson_interval(k, len(eps))
                row.update({m: k / len(eps), f"{m}_lo": lo, f"{m}_hi": hi})
            else:
                mean, lo, hi, n = t_interval(values)
                row.update({m: mean, f"{m}_lo": lo, f"{m}_hi": hi, f"{m}_n": n})
        rows.append(row)
    return rows


# --- outputs ---------------------------------------------------------------------------------

TABLE_COLUMNS = (
    ("success", "success", "{:.0%}"),
    ("failure", "failure", "{:.0%}"),
    ("time_to_success", "t success [s]", "{:.2f}"),
    ("altitude_lost", "alt. lost [m]", "{:.2f}"),
    ("tracking_rms", "track RMS", "{:.3g}"),
    ("tracking_max", "track max", "{:.3g}"),
    ("thrust_rms", "T RMS [N]", "{:.3g}"),
    ("torque_rms", "τ RMS [N·m]", "{:.3g}"),
    ("thrust_integral", "∫|T|dt [N·s]", "{:.4g}"),
    ("torque_integral", "∫|τ|dt [N·m·s]", "{:.3g}"),
    ("compute_ms", "compute [ms]", "{:.3f}"),
)
TRACKING_UNITS = {"hover": "position error [m]", "transition": "velocity error [m/s]",
                  "recovery": "speed [m/s]", "path_following": "distance to path"}


def _cell(row: dict, key: str, fmt: str) -> str:
    value = row[key]
    if not (isinstance(value, float) and math.isfinite(value)):
        return "–"
    text = fmt.format(value)
    lo, hi = row.get(f"{key}_lo", math.nan), row.get(f"{key}_hi", math.nan)
    if math.isfinite(lo) and math.isfinite(hi):
        text += f" [{fmt.format(lo)}, {fmt.format(hi)}]"
    n = row.get(f"{key}_n")
    if n is not None and n != row["episodes"]:
        text += f" (n={n})"
    return text


def markdown_table(rows: list[dict], notes: list[str], episodes: int, seed: int) -> str:
    lines = [
        "# Benchmark",
        "",
        f"{episodes} episodes per task and policy, seeds {seed}..{seed + episodes - 1} (same initial states, "
        "wind and sensor noise for every policy). Rates: Wilson 95 % interval; means: Student-t 95 % "
        "interval over the episodes where the metric is defined (n given when fewer than all). "
        "Tracking error is the task's `info['tracking_error']`: "
        + ", ".join(f"{k}: {v}" for k, v in TRACKING_UNITS.items()) + ". Compute time is wall clock on a shared machine.",
        "",
    ]
    nominal = [r for r in rows if r["sweep"] == "nominal"]
    for task in dict.fromkeys(r["task"] for r in nominal):
        lines += [f"## {task} ({TASK_IDS[task]})", ""]
        lines.append("| policy | " + " | ".join(h for _, h, _ in TABLE_COLUMNS) + " |")
        lines.append("|---|" + "---|" * len(TABLE_COLUMNS))
        for r in (r for r in nominal if r["task"] == task):
            lines.append(f"| {r['policy']} | " + " | ".join(_cell(r, k, f) for k, _, f in TABLE_COLUMNS) + " |")
        lines.append("")
    sweeps = [r for r in rows if r["sweep"] != "nominal"]
    if sweeps:
        lines += ["## Robustness sweeps (success rate)", ""]
        for (task, sweep) in dict.fromkeys((r["task"], r["sweep"]) for r in sweeps):
            sel = [r for r in sweeps if r["task"] == task and r["sweep"] == sweep]
            values = sorted(dict.fromkeys(r["value"] for r in sel))
            lines += [f"### {task}: {SWEEP_LABELS[sweep]}", "",
                      "| policy | " + " | ".join(f"{v:g}" for v in values) + " |", "|---|" + "---|" * len(values)]
            for policy in dict.fromkeys(r["policy"] for r in sel):
                by_value = {r["value"]: r for r in sel if r["policy"] == policy}
                lines.append(f"| {policy} | " + " | ".join(
                    f"{by_value[v]['success']:.0%}" if v in by_value else "–" for v in values) + " |")
            lines.append("")
    if notes:
        lines += ["## Notes", ""] + [f"- {n}" for n in notes] + [""]
    return "\n".join(lines)


def write_csv(path: Path, rows: list[dict]) -> None:
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=keys)
        writer.writeheader()
        writer.writerows(rows)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


PLOT_METRICS = ("success", "failure", "time_to_success", "altitude_lost", "tracking_rms", "thrust_rms",
                "torque_rms", "compute_ms")


def plot_task(path: Path, task: str, rows: list[dict]) -> Path:
    """Bar charts of the nominal metrics of one task, with their 95 % intervals."""
    plt = _pyplot()
    sel = [r for r in rows if r["task"] == task and r["sweep"] == "nominal"]
    names = [r["policy"] for r in sel]
    fig, axes = plt.subplots(2, 4, figsize=(14, 6))
    labels = {k: h for k, h, _ in TABLE_COLUMNS}
    labels["tracking_rms"] = f"tracking RMS, {TRACKING_UNITS[task]}"
    for ax, metric in zip(axes.flat, PLOT_METRICS):
        values = np.array([r[metric] for r in sel], dtype=float)
        lo = np.array([r[f"{metric}_lo"] for r in sel], dtype=float)
        hi = np.array([r[f"{metric}_hi"] for r in sel], dtype=float)
        err = np.vstack([np.where(np.isfinite(lo), values - lo, 0), np.where(np.isfinite(hi), hi - values, 0)])
        ax.bar(range(len(sel)), np.nan_to_num(values), yerr=np.nan_to_num(err), capsize=3,
               color=[f"C{i}" for i in range(len(sel))])
        ax.set_xticks(range(len(sel)), names, rotation=30, ha="right", fontsize=8)
        ax.set_title(labels.get(metric, metric), fontsize=9)
        ax.grid(axis="y", alpha=0.3)
    fig.suptitle(f"{TASK_IDS[task]}: {sel[0]['episodes'] if sel else 0} episodes per policy (95 % intervals)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_sweep(path: Path, task: str, sweep: str, rows: list[dict]) -> Path:
    """Success rate, tracking RMS and altitude lost against the sweep parameter, per policy."""
    plt = _pyplot()
    sel = [r for r in rows if r["task"] == task and r["sweep"] == sweep]
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    for i, policy in enumerate(dict.fromkeys(r["policy"] for r in sel)):
        pts = sorted((r for r in sel if r["policy"] == policy), key=lambda r: r["value"])
        x = np.array([r["value"] for r in pts])
        for ax, metric in zip(axes, ("success", "tracking_rms", "altitude_lost")):
            y = np.array([r[metric] for r in pts], dtype=float)
            lo = np.array([r[f"{metric}_lo"] for r in pts], dtype=float)
            hi = np.array([r[f"{metric}_hi"] for r in pts], dtype=float)
            ax.plot(x, y, "o-", color=f"C{i}", label=policy)
            ax.fill_between(x, lo, hi, color=f"C{i}", alpha=0.15)
    for ax, title in zip(axes, ("success rate (Wilson 95 %)", f"tracking RMS, {TRACKING_UNITS[task]}",
                                "altitude lost [m]")):
        ax.set_xlabel(SWEEP_LABELS[sweep])
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
    axes[0].set_ylim(-0.05, 1.05)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"{TASK_IDS[task]}: {SWEEP_LABELS[sweep]}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# --- driver ----------------------------------------------------------------------------------


def run_benchmark(tasks, baselines=BASELINES, agents=(), episodes: int = 20, seed: int = 0, sweeps=(),
                  sweep_episodes: int | None = None, gust_direction=(0.0, 1.0), progress: bool = True,
                  notes: list[str] | None = None) -> list[dict[str, Any]]:
    """Per-episode records of every task x policy x condition."""
    from tqdm import tqdm

    notes = notes if notes is not None else []
    records = []
    for task in tasks:
        if task not in TASK_IDS:
            raise ValueError(f"unknown task {task!r}; expected some of {sorted(TASK_IDS)}")
        policies = build_policies(task, baselines, agents, notes)
        conditions = [(Condition(), episodes)] + [
            (c, sweep_episodes or episodes) for s in sweeps for c in sweep_conditions(s, gust_direction)
        ]
        total = len(policies) * sum(k for _, k in conditions)
        bar = tqdm(total=total, desc=f"benchmark {task}", unit="ep", disable=not progress, dynamic_ncols=True)
        for condition, k in conditions:
            for name, entry in policies.items():
                env = make_env(task, condition, **entry.env_kwargs)
                for i in range(k):
                    try:
                        metrics, _ = run_episode(env, entry.policy, seed + i)
                    except (ValueError, RuntimeError) as error:
                        notes.append(f"{task}/{name}/{condition.sweep}={condition.value:g}: episode {seed + i} "
                                     f"stopped: {type(error).__name__}: {error}")
                        break
                    records.append({"task": task, "policy": name, "sweep": condition.sweep,
                                    "value": condition.value, "seed": seed + i, **metrics})
                    bar.update(1)
                env.close()
        bar.close()
    return records


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(prog="tailsitter-benchmark", description=__doc__.split("\n")[0])
    parser.add_argument("--tasks", nargs="+", default=["hover", "transition"], choices=sorted(TASK_IDS))
    parser.add_argument("--baselines", nargs="*", default=list(BASELINES), help="registry names (pucci casau consolini)")
    parser.add_argument("--agents", nargs="*", default=None,
                        help="saved agent directories (default: every models/*/ with a meta.json)")
    parser.add_argument("--episodes", "-K", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--sweep", nargs="*", default=[], choices=SWEEPS)
    parser.add_argument("--sweep-episodes", type=int, help="episodes per sweep point (default: --episodes)")
    parser.add_argument("--gust-direction", type=float, nargs=2, default=(0.0, 1.0), metavar=("DX", "DZ"),
                        help="world direction of the swept gust (default: up, as Casau run 2)")
    parser.add_argument("--out", default="results/benchmark")
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        raise ValueError(f"--episodes must be >= 1, got {args.episodes}")

    agents = args.agents
    if agents is None:
        agents = sorted(str(p.parent) for p in Path("models").glob("*/meta.json"))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    notes: list[str] = []
    start = time.perf_counter()
    records = run_benchmark(args.tasks, args.baselines, agents, args.episodes, args.seed, args.sweep,
                            args.sweep_episodes, tuple(args.gust_direction), not args.no_progress, notes)
    rows = summarise(records)
    write_csv(out / "episodes.csv", records)
    write_csv(out / "summary.csv", rows)
    (out / "benchmark.md").write_text(markdown_table(rows, notes, args.episodes, args.seed))
    plots = [plot_task(out / f"{task}_metrics.png", task, rows) for task in dict.fromkeys(r["task"] for r in rows)]
    plots += [plot_sweep(out / f"sweep_{task}_{sweep}.png", task, sweep, rows)
              for task, sweep in dict.fromkeys((r["task"], r["sweep"]) for r in rows if r["sweep"] != "nominal")]
    for n in notes:
        print("note:", n)
    print(f"benchmark: {len(records)} episodes in {time.perf_counter() - start:.1f} s -> {out / 'benchmark.md'}, "
          f"{out / 'summary.csv'}, {len(plots)} plots")
    return {"rows": rows, "records": records, "notes": notes, "plots": [str(p) for p in plots], "out": str(out)}


if __name__ == "__main__":
    main()
