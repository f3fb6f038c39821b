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
per action (wall clock of ``predict``), return. Aggregates: Wilson 95 % intervals for rates
(``scipy.stats.binomtest(k, n).proportion_ci(method="wilson")``), Student-t 95 % intervals for
means over the episodes where the metric is defined, clipped at 0 for metrics that cannot be
negative; a metric defined in no episode is missing ("–", no bar), never zero. Units: SI, except
on the ``pvtol`` airframe (Hauser's normalised PVTOL, g = 1), whose rows are labelled normalised
(``units`` column; "norm." in the table headers and plots).
Outputs in ``--out``: ``benchmark.md``, ``summary.csv``, ``episodes.csv`` (a row appended as each
episode ends, so an interrupted run keeps every episode it flew), ``<task>_metrics.png`` and, with
``--sweep``, ``sweep_<task>_<sweep>.png``. Exit status: 0 done, 2 bad arguments, 130 interrupted
(the outputs then cover the episodes flown).
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import tailsitter  # noqa: F401  (registers the env ids)
from tailsitter.controllers.base import Policy
from tailsitter.envs import ENV_TASKS, resolve_env_id
from tailsitter.scripts import cli

TASK_IDS = {task: env_id for env_id, task in ENV_TASKS.items()}
BASELINES = ("pucci", "casau", "consolini")
SWEEPS = ("wind", "mass", "aero", "noise")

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


def scaled_airframe(airframe, mass_scale: float = 1.0, aero_scale: float = 1.0):
    """``airframe`` with its mass (and inertia, same density) and every aerodynamic force scaled
    (:meth:`Airframe.with_aero_scale`: lift, drag and slipstream drag times ``aero_scale``)."""
    if not (mass_scale > 0 and aero_scale > 0):
        raise ValueError(f"need mass_scale > 0 and aero_scale > 0, got {mass_scale}, {aero_scale}")
    scaled = airframe.with_aero_scale(aero_scale) if aero_scale != 1.0 else airframe
    return scaled.with_changes(mass=airframe.mass * mass_scale, inertia_yy=airframe.inertia_yy * mass_scale)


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
            from tailsitter.envs.sensors import SENSOR_NOISE_PRESETS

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


def agent_labels(agents, reserved=(*BASELINES, "random")) -> list[str]:
    """A unique, short label per agent: its folder name, with as many parent folders as it takes
    to tell two agents apart (``a/hover_ppo``, ``b/hover_ppo``); ``agent <name>`` where the name
    is a baseline's. The same path twice is an error (:func:`run` refuses it first)."""
    parts = []
    for agent in agents:
        path = Path(str(agent))
        parts.append(path.parent.parts if path.name == "model.zip" else path.parts)
    depth = [1] * len(parts)
    while True:
        labels = ["/".join(p[-d:]) for p, d in zip(parts, depth)]
        clash = [i for i, label in enumerate(labels) if labels.count(label) > 1 and depth[i] < len(parts[i])]
        if not clash:
            break
        for i in clash:
            depth[i] += 1
    if len(set(labels)) != len(labels):
        raise ValueError(f"agents given twice: {sorted({x for x in labels if labels.count(x) > 1})}")
    return [f"agent {label}" if label in reserved else label for label in labels]


@dataclass
class Entry:
    """A policy and the env keyword arguments it flies with (its control period, if it needs one)."""

    policy: Policy
    env_kwargs: dict[str, Any] = field(default_factory=dict)


def build_policies(task: str, baselines, agents, notes: list[str]) -> dict[str, Entry]:
    """Policies that apply to ``task``, built from its nominal env; skipped ones get a note.

    ``agents``: saved agents (folders, ``model.zip`` files or shipped names); those trained on
    another task are left out. Every policy gets a unique label.
    """
    from tailsitter.controllers.sb3_policy import AgentLoadError, _read_meta, agent_directory, load_sb3_policy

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
    for path, label in zip(agents, agent_labels(agents)):
        try:
            meta = _read_meta(agent_directory(path))
        except AgentLoadError as error:
            notes.append(f"{task}: skipped agent {path} ({error})")
            continue
        if meta["env_id"] != TASK_IDS[task]:
            continue
        kwargs = dict(meta.get("env_kwargs", {}))
        env = make_env(task, **kwargs)
        try:
            policy = load_sb3_policy(path, env)
        except (ValueError, ImportError) as error:
            notes.append(f"{task}: skipped agent {path} ({error})")
            continue
        finally:
            env.close()
        entries[label] = Entry(policy, kwargs)
    env = make_env(task)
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
NON_NEGATIVE_METRICS = tuple(m for m in METRICS if m != "return")
"""Metrics that cannot be negative: their intervals are clipped at 0."""
EPISODE_FIELDS = ("task", "policy", "airframe", "units", "sweep", "value", "seed", *METRICS)
"""The columns of ``episodes.csv`` (one row per episode, written as it ends)."""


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


def wilson_interval(successes: int, n: int) -> tuple[float, float]:
    """Wilson score 95 % interval of a binomial proportion (scipy's ``binomtest``), inside [0, 1]."""
    if n <= 0:
        return math.nan, math.nan
    from scipy import stats

    ci = stats.binomtest(int(successes), int(n)).proportion_ci(confidence_level=0.95, method="wilson")
    p = successes / n
    # the closed form is off by ~1e-16 at p = 0 and p = 1; the interval must contain p
    return min(max(0.0, float(ci.low)), p), max(min(1.0, float(ci.high)), p)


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
    """One row per (task, policy, sweep, value): rates with Wilson, means with t intervals
    (clipped at 0 for :data:`NON_NEGATIVE_METRICS`); ``airframe`` and ``units`` of its episodes."""
    groups: dict[tuple, list[dict]] = {}
    for e in episodes:
        groups.setdefault((e["task"], e["policy"], e["sweep"], e["value"]), []).append(e)
    rows = []
    for (task, policy, sweep, value), eps in groups.items():
        row: dict[str, Any] = {"task": task, "policy": policy,
                               "airframe": "+".join(dict.fromkeys(str(e.get("airframe", "")) for e in eps)),
                               "units": "+".join(dict.fromkeys(str(e.get("units", "SI")) for e in eps)),
                               "sweep": sweep, "value": value, "episodes": len(eps)}
        for m in METRICS:
            values = [e[m] for e in eps]
            if m in RATE_METRICS:
                k = int(sum(values))
                lo, hi = wilson_interval(k, len(eps))
                row.update({m: k / len(eps), f"{m}_lo": lo, f"{m}_hi": hi})
            else:
                mean, lo, hi, n = t_interval(values)
                if m in NON_NEGATIVE_METRICS and math.isfinite(lo):
                    lo = max(0.0, lo)
                row.update({m: mean, f"{m}_lo": lo, f"{m}_hi": hi, f"{m}_n": n})
        rows.append(row)
    return rows


# --- outputs ---------------------------------------------------------------------------------

TABLE_COLUMNS = (
    # (metric, header, unit kind (cli.UNIT_LABELS) or a fixed unit, format)
    ("success", "success", None, "{:.0%}"),
    ("failure", "failure", None, "{:.0%}"),
    ("time_to_success", "t success", "time", "{:.2f}"),
    ("altitude_lost", "alt. lost", "length", "{:.2f}"),
    ("tracking_rms", "track RMS", None, "{:.3g}"),
    ("tracking_max", "track max", None, "{:.3g}"),
    ("thrust_rms", "T RMS", "force", "{:.3g}"),
    ("torque_rms", "τ RMS", "torque", "{:.3g}"),
    ("thrust_integral", "∫|T|dt", "impulse", "{:.4g}"),
    ("torque_integral", "∫|τ|dt", "torque_impulse", "{:.3g}"),
    ("compute_ms", "compute", "=ms", "{:.3f}"),  # wall clock: milliseconds on any airframe
)
TRACKING = {"hover": ("position error", "length"), "transition": ("velocity error", "speed"),
            "recovery": ("speed", "speed"), "path_following": ("distance to path", "length")}
"""What ``info["tracking_error"]`` measures per task, and its unit kind."""


def task_units(rows: list[dict], task: str) -> str:
    """The unit system of a task's rows: ``"SI"``, ``"normalised"`` or ``"SI+normalised"``."""
    systems = dict.fromkeys(u for r in rows if r["task"] == task for u in str(r.get("units", "SI")).split("+"))
    return "+".join(systems) or "SI"


def unit_label(kind: str | None, units: str) -> str:
    """``" [m]"``, ``" [norm.]"``, ``" [m or norm.]"``... for a unit kind in a unit system; ``""`` for none."""
    if kind is None:
        return ""
    if kind.startswith("="):
        return f" [{kind[1:]}]"
    labels = list(dict.fromkeys(cli.UNIT_LABELS[u][kind] for u in units.split("+")))
    return f" [{' or '.join(labels)}]"


def column_labels(task: str, units: str) -> dict[str, str]:
    """Metric -> header with its unit, for one task in one unit system."""
    labels = {key: header + unit_label(kind, units) for key, header, kind, _ in TABLE_COLUMNS}
    what, kind = TRACKING[task]
    labels["tracking_rms"] = f"tracking RMS, {what}{unit_label(kind, units)}"
    labels["tracking_max"] = f"tracking max, {what}{unit_label(kind, units)}"
    return labels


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
    """``benchmark.md``: a table per task (nominal conditions), the sweeps' success rates, notes."""
    lines = [
        "# Benchmark",
        "",
        f"{episodes} episodes per task and policy, seeds {seed}..{seed + episodes - 1} (same initial states, "
        "wind and sensor noise for every policy). Rates: Wilson 95 % interval; means: Student-t 95 % "
        "interval over the episodes where the metric is defined (n given when fewer than all; – when none), "
        "clipped at 0 for metrics that cannot be negative. "
        "Tracking error is the task's `info['tracking_error']`: "
        + ", ".join(f"{k}: {v[0]}" for k, v in TRACKING.items()) + ". Compute time is wall clock on a shared "
        "machine. Units: SI; the `pvtol` airframe is Hauser's normalised PVTOL (m = 1, I = 1, g = 1, "
        "dimensionless time), its quantities are in normalised units (norm.).",
        "",
    ]
    nominal = [r for r in rows if r["sweep"] == "nominal"]
    for task in dict.fromkeys(r["task"] for r in nominal):
        units = task_units(nominal, task)
        labels = column_labels(task, units)
        heading = f"## {task} ({TASK_IDS[task]})"
        if "normalised" in units:
            heading += ", normalised units (pvtol: m = 1, I = 1, g = 1, dimensionless time)"
        lines += [heading, ""]
        lines.append("| policy | " + " | ".join(labels[k] for k, _, _, _ in TABLE_COLUMNS) + " |")
        lines.append("|---|" + "---|" * len(TABLE_COLUMNS))
        for r in (r for r in nominal if r["task"] == task):
            lines.append(f"| {r['policy']} | " + " | ".join(_cell(r, k, f) for k, _, _, f in TABLE_COLUMNS) + " |")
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


def write_csv(path: Path, rows: list[dict], fields=None) -> None:
    """``rows`` as CSV (columns: ``fields``, or every key in order of appearance)."""
    keys = list(fields) if fields is not None else list(dict.fromkeys(k for r in rows for k in r))
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=keys)
        writer.writeheader()
        writer.writerows(rows)


class EpisodeLog:
    """``episodes.csv``, one row appended and flushed to disk as each episode ends."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self._file = self.path.open("w", newline="")
        self._writer = csv.DictWriter(self._file, fieldnames=EPISODE_FIELDS)
        self._writer.writeheader()
        self._file.flush()
        self.rows = 0

    def write(self, record: dict[str, Any]) -> None:
        self._writer.writerow({k: record.get(k, "") for k in EPISODE_FIELDS})
        self._file.flush()
        self.rows += 1

    def close(self) -> None:
        self._file.close()


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


PLOT_METRICS = ("success", "failure", "time_to_success", "altitude_lost", "tracking_rms", "thrust_rms",
                "torque_rms", "compute_ms")


def bar_data(sel: list[dict], metric: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(values, 2 x n error bar lengths >= 0, defined) of one metric over the rows ``sel``.

    An undefined value (no episode defines it, e.g. time to success of a policy that never
    succeeds) is ``defined = False`` and gets no bar; a missing interval bound gets no error bar.
    """
    values = np.array([r[metric] for r in sel], dtype=float)
    lo = np.array([r[f"{metric}_lo"] for r in sel], dtype=float)
    hi = np.array([r[f"{metric}_hi"] for r in sel], dtype=float)
    defined = np.isfinite(values)
    below = np.where(defined & np.isfinite(lo), values - lo, 0.0)
    above = np.where(defined & np.isfinite(hi), hi - values, 0.0)
    return values, np.maximum(np.vstack([below, above]), 0.0), defined


def task_figure(task: str, rows: list[dict]):
    """Bar charts of the nominal metrics of one task with their 95 % intervals (a matplotlib figure)."""
    plt = _pyplot()
    sel = [r for r in rows if r["task"] == task and r["sweep"] == "nominal"]
    names = [r["policy"] for r in sel]
    fig, axes = plt.subplots(2, 4, figsize=(14, 6))
    labels = column_labels(task, task_units(sel, task))
    x = np.arange(len(sel))
    colours = np.array([f"C{i % 10}" for i in range(len(sel))], dtype=object)
    for ax, metric in zip(axes.flat, PLOT_METRICS):
        values, err, defined = bar_data(sel, metric)
        ax.bar(x[defined], values[defined], yerr=err[:, defined], capsize=3, color=list(colours[defined]))
        for i in np.flatnonzero(~defined):
            ax.text(i, 0.0, "n/a", ha="center", va="bottom", fontsize=8, color="0.4")
        ax.set_xticks(x, names, rotation=30, ha="right", fontsize=8)
        ax.set_xlim(-0.6, len(sel) - 0.4)
        ax.set_title(labels.get(metric, metric), fontsize=9)
        ax.grid(axis="y", alpha=0.3)
    fig.suptitle(f"{TASK_IDS[task]}: {sel[0]['episodes'] if sel else 0} episodes per policy (95 % intervals; "
                 "n/a: not defined in any episode)")
    fig.tight_layout()
    return fig


def plot_task(path: Path, task: str, rows: list[dict]) -> Path:
    """``<task>_metrics.png``: :func:`task_figure` saved to ``path``."""
    plt = _pyplot()
    fig = task_figure(task, rows)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_sweep(path: Path, task: str, sweep: str, rows: list[dict]) -> Path:
    """``sweep_<task>_<sweep>.png``: :func:`sweep_figure` saved to ``path``."""
    plt = _pyplot()
    fig = sweep_figure(task, sweep, rows)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def sweep_figure(task: str, sweep: str, rows: list[dict]):
    """Success rate, tracking RMS and altitude lost against the sweep parameter, per policy."""
    plt = _pyplot()
    sel = [r for r in rows if r["task"] == task and r["sweep"] == sweep]
    labels = column_labels(task, task_units(sel, task))
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    for i, policy in enumerate(dict.fromkeys(r["policy"] for r in sel)):
        pts = sorted((r for r in sel if r["policy"] == policy), key=lambda r: r["value"])
        x = np.array([r["value"] for r in pts])
        for ax, metric in zip(axes, ("success", "tracking_rms", "altitude_lost")):
            y = np.array([r[metric] for r in pts], dtype=float)  # NaN (undefined) leaves a gap
            lo = np.array([r[f"{metric}_lo"] for r in pts], dtype=float)
            hi = np.array([r[f"{metric}_hi"] for r in pts], dtype=float)
            ax.plot(x, y, "o-", color=f"C{i % 10}", label=policy)
            ax.fill_between(x, lo, hi, color=f"C{i % 10}", alpha=0.15)
    for ax, title in zip(axes, ("success rate (Wilson 95 %)", labels["tracking_rms"], labels["altitude_lost"])):
        ax.set_xlabel(SWEEP_LABELS[sweep])
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
    axes[0].set_ylim(-0.05, 1.05)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"{TASK_IDS[task]}: {SWEEP_LABELS[sweep]}")
    fig.tight_layout()
    return fig


# --- driver ----------------------------------------------------------------------------------


def run_benchmark(tasks, baselines=BASELINES, agents=(), episodes: int = 20, seed: int = 0, sweeps=(),
                  sweep_episodes: int | None = None, gust_direction=(0.0, 1.0), progress: bool = True,
                  notes: list[str] | None = None, on_record=None) -> list[dict[str, Any]]:
    """Per-episode records of every task x policy x condition.

    ``on_record(record)`` is called as each episode ends (the CLI appends it to ``episodes.csv``),
    so a ``KeyboardInterrupt`` that escapes from here loses no finished episode.
    """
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
        try:
            for condition, k in conditions:
                for name, entry in policies.items():
                    env = make_env(task, condition, **entry.env_kwargs)
                    airframe = env.unwrapped.airframe
                    try:
                        for i in range(k):
                            try:
                                metrics, _ = run_episode(env, entry.policy, seed + i)
                            except (ValueError, RuntimeError) as error:
                                notes.append(f"{task}/{name}/{condition.sweep}={condition.value:g}: episode "
                                             f"{seed + i} stopped: {type(error).__name__}: {error}")
                                break
                            record = {"task": task, "policy": name, "airframe": airframe.name,
                                      "units": cli.unit_system(airframe), "sweep": condition.sweep,
                                      "value": condition.value, "seed": seed + i, **metrics}
                            records.append(record)
                            if on_record is not None:
                                on_record(record)
                            bar.update(1)
                    finally:
                        env.close()
        finally:
            bar.close()
    return records


OUTPUT_PATTERNS = ("benchmark.md", "summary.csv", "episodes.csv", "*_metrics.png", "sweep_*.png")
"""The files a benchmark writes in ``--out`` (removed first under ``--overwrite``)."""


def _task_name(text: str) -> str:
    """argparse type of ``--tasks``: a task name, env id or alias -> the task name."""
    try:
        return ENV_TASKS[resolve_env_id(text)]
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def build_parser() -> argparse.ArgumentParser:
    """The ``tailsitter-benchmark`` argument parser (every option with its meaning and default)."""
    p = argparse.ArgumentParser(prog="tailsitter-benchmark", description=__doc__.split("\n")[0],
                                formatter_class=cli.HelpFormatter,
                                epilog="Exit status: 0 done, 2 bad arguments, 130 interrupted (Ctrl-C: the outputs "
                                       "cover every episode flown).")
    p.add_argument("--tasks", nargs="+", type=_task_name, default=["hover", "transition"],
                   help="tasks to fly (names, env ids or aliases: " + ", ".join(TASK_IDS) + ")")
    p.add_argument("--baselines", nargs="*", default=list(BASELINES), choices=BASELINES,
                   help="baseline controllers (registry names; each flies the tasks it applies to)")
    p.add_argument("--agents", nargs="*", default=None,
                   help="saved agents: folders, model.zip files or shipped names (default: every shipped agent, "
                        "tailsitter/models/*); each flies the task it was trained on")
    p.add_argument("--episodes", "-K", type=cli.positive_int, default=20, help="episodes per task and policy")
    p.add_argument("--seed", type=cli.non_negative_int, default=0, help="episode k is reset with seed + k")
    p.add_argument("--sweep", nargs="*", default=[], choices=SWEEPS, help="robustness sweeps to run")
    p.add_argument("--sweep-episodes", type=cli.positive_int, help="episodes per sweep point (default: --episodes)")
    p.add_argument("--gust-direction", type=float, nargs=2, default=(0.0, 1.0), metavar=("DX", "DZ"),
                   help="world direction of the swept gust (up, as Casau run 2)")
    p.add_argument("--out", default="results/benchmark", help="output folder")
    p.add_argument("--overwrite", action="store_true", help="replace the results in a non-empty --out folder")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def _check_agents(parser: argparse.ArgumentParser, agents: list[str], explicit: bool) -> list[str]:
    """Load every agent's files before anything flies (a broken agent is a usage error)."""
    from tailsitter.controllers.sb3_policy import AgentLoadError, agent_directory, load_agent_files

    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        if explicit and agents:
            parser.error("--agents needs stable-baselines3 (pip install 'tailsitter[rl]')")
        return []
    seen: dict[Path, str] = {}
    for agent in agents:
        try:
            directory = agent_directory(agent).resolve()
            load_agent_files(agent)
        except AgentLoadError as error:
            parser.error(f"--agents: {error}")
        if directory in seen:
            parser.error(f"--agents: {agent} and {seen[directory]} are the same agent")
        seen[directory] = agent
    return list(agents)


def run(argv: list[str] | None = None) -> dict[str, Any]:
    """``tailsitter-benchmark`` as a Python call: returns rows, records, notes, plots, out and
    ``interrupted`` (True after a Ctrl-C: the outputs then cover the episodes flown).

    Bad arguments (unknown task, bad numbers, a broken agent, an unwritable or non-empty
    ``--out``) exit through argparse (status 2) before anything flies.
    """
    from tailsitter.controllers.sb3_policy import shipped_agents

    parser = build_parser()
    args = parser.parse_args(argv)
    if not all(math.isfinite(v) for v in args.gust_direction) or not any(args.gust_direction):
        parser.error(f"--gust-direction must be a finite non-zero vector, got {tuple(args.gust_direction)}")
    tasks = list(dict.fromkeys(args.tasks))
    explicit = args.agents is not None
    agents = _check_agents(parser, list(args.agents) if explicit else list(shipped_agents()), explicit)
    try:
        agent_labels(agents)
    except ValueError as error:
        parser.error(f"--agents: {error}")
    out = Path(args.out)
    problem = cli.output_dir_problem(out, args.overwrite, "--out")
    if problem:
        parser.error(problem)
    for pattern in OUTPUT_PATTERNS:  # --overwrite: no stale plot of an earlier run stays behind
        for old in out.glob(pattern):
            old.unlink()

    notes: list[str] = []
    if agents:
        from tailsitter.controllers.sb3_policy import _read_meta, agent_directory

        for agent in agents:
            env_id = _read_meta(agent_directory(agent))["env_id"]
            if ENV_TASKS[env_id] not in tasks:
                notes.append(f"agent {agent} not flown: trained on {env_id}, not among --tasks")
    records: list[dict[str, Any]] = []
    log = EpisodeLog(out / "episodes.csv")

    def keep(record: dict[str, Any]) -> None:
        records.append(record)
        log.write(record)

    start = time.perf_counter()
    interrupted = False
    try:
        run_benchmark(tasks, args.baselines, agents, args.episodes, args.seed, args.sweep, args.sweep_episodes,
                      tuple(args.gust_direction), not args.no_progress, notes, on_record=keep)
    except KeyboardInterrupt:
        interrupted = True
        notes.append(f"interrupted after {len(records)} episodes (Ctrl-C); the tables cover those only")
    finally:
        log.close()
    rows = summarise(records)
    write_csv(out / "summary.csv", rows,
              fields=None if rows else ("task", "policy", "airframe", "units", "sweep", "value", "episodes"))
    (out / "benchmark.md").write_text(markdown_table(rows, notes, args.episodes, args.seed))
    plots = [plot_task(out / f"{task}_metrics.png", task, rows) for task in dict.fromkeys(r["task"] for r in rows)]
    plots += [plot_sweep(out / f"sweep_{task}_{sweep}.png", task, sweep, rows)
              for task, sweep in dict.fromkeys((r["task"], r["sweep"]) for r in rows if r["sweep"] != "nominal")]
    for n in notes:
        print("note:", n)
    print(f"benchmark: {len(records)} episodes in {time.perf_counter() - start:.1f} s -> {out / 'benchmark.md'}, "
          f"{out / 'summary.csv'}, {out / 'episodes.csv'}, {len(plots)} plots")
    return {"rows": rows, "records": records, "notes": notes, "plots": [str(p) for p in plots], "out": str(out),
            "interrupted": interrupted}


def main(argv: list[str] | None = None) -> int:
    """Console entry point: the exit status (0 done, 2 bad arguments, 130 interrupted)."""
    try:
        result = run(argv)
    except KeyboardInterrupt:  # while loading agents or writing the outputs
        return cli.report_interrupted("stopped before the results were written")
    if result["interrupted"]:
        return cli.report_interrupted(f"kept {len(result['records'])} episodes in {Path(result['out']) / 'episodes.csv'}"
                                      f"; tables and plots of those in {result['out']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
