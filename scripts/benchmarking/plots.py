"""The benchmark's plots (matplotlib): nominal metrics per task with 95 % intervals; curves over each sweep."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tailsitter.scripts import figures
from tailsitter.scripts.benchmarking.conditions import SWEEP_LABELS
from tailsitter.scripts.benchmarking.episodes import TIMING_METRICS
from tailsitter.scripts.benchmarking.policies import TASK_IDS
from tailsitter.scripts.benchmarking.report import column_labels, task_units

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


FLOOR = "random"
"""The random floor's label: on the metrics where it is far off the others' scale (its tracking
error, torque...), its bar is cut at the axis' top and its value written on it."""


def axis_top(values: np.ndarray, err: np.ndarray, defined: np.ndarray, floor: np.ndarray) -> float | None:
    """The y-axis top that shows every policy but the floor at its scale: None (matplotlib's own)
    unless the floor's bar is over 3x the others' highest (interval included)."""
    others = defined & ~floor
    if not others.any() or not (defined & floor).any():
        return None
    top = float(np.max(values[others] + err[1, others]))
    highest = float(np.max(values[defined & floor]))
    return 1.25 * top if top > 0 and highest > 3.0 * top else None


def task_figure(task: str, rows: list[dict]):
    """Bar charts of the nominal metrics of one task with their 95 % intervals (a matplotlib figure).
    The random floor's bar is cut where it would dwarf the others (:func:`axis_top`), its value written."""
    plt = figures.pyplot()
    sel = [r for r in rows if r["task"] == task and r["sweep"] == "nominal"]
    names = [r["policy"] for r in sel]
    fig, axes = plt.subplots(2, 4, figsize=(14, 6))
    labels = column_labels(task, task_units(sel, task))
    x = np.arange(len(sel))
    colours = np.array([f"C{i % 10}" for i in range(len(sel))], dtype=object)
    floor = np.array([name == FLOOR for name in names], dtype=bool)
    for ax, metric in zip(axes.flat, PLOT_METRICS):
        values, err, defined = bar_data(sel, metric)
        if metric in TIMING_METRICS:  # no interval: the aircraft of a batch share their timings
            err = np.zeros_like(err)
        ax.bar(x[defined], values[defined], yerr=err[:, defined], capsize=3, color=list(colours[defined]))
        top = axis_top(values, err, defined, floor)
        if top is not None:
            ax.set_ylim(0.0, top)
            for i in np.flatnonzero(defined & floor & (values > top)):
                ax.text(i, 0.97 * top, f"{values[i]:.3g}\n(cut)", ha="center", va="top", fontsize=7, color="white",
                        fontweight="bold")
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
    return figures.save(task_figure(task, rows), path)


def plot_sweep(path: Path, task: str, sweep: str, rows: list[dict]) -> Path:
    """``sweep_<task>_<sweep>.png``: :func:`sweep_figure` saved to ``path``."""
    return figures.save(sweep_figure(task, sweep, rows), path)


def sweep_figure(task: str, sweep: str, rows: list[dict]):
    """Success rate, tracking RMS and altitude lost against the sweep parameter, per policy.

    Overlapping intervals stay readable: each policy's points are shifted sideways a little (a
    fraction of the spacing of the sweep's values) and drawn with error bars, not shaded bands;
    the random floor is left out of the tracking and altitude panels where it would set their scale."""
    plt = figures.pyplot()
    sel = [r for r in rows if r["task"] == task and r["sweep"] == sweep]
    labels = column_labels(task, task_units(sel, task))
    counts = sorted({int(r["episodes"]) for r in sel})
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.3))
    policies = list(dict.fromkeys(r["policy"] for r in sel))
    values = sorted({float(r["value"]) for r in sel})
    spacing = float(np.min(np.diff(values))) if len(values) > 1 else 1.0
    width = 0.5 * spacing  # all policies' points of one sweep value within half the spacing
    for i, policy in enumerate(policies):
        pts = sorted((r for r in sel if r["policy"] == policy), key=lambda r: r["value"])
        shift = (i - (len(policies) - 1) / 2) * (width / max(len(policies), 1))
        x = np.array([r["value"] for r in pts], dtype=float) + shift
        for ax, metric in zip(axes, ("success", "tracking_rms", "altitude_lost")):
            if policy == FLOOR and metric != "success" and len(policies) > 1:
                continue
            y = np.array([r[metric] for r in pts], dtype=float)  # NaN (undefined) leaves a gap
            lo = np.array([r[f"{metric}_lo"] for r in pts], dtype=float)
            hi = np.array([r[f"{metric}_hi"] for r in pts], dtype=float)
            err = np.vstack([np.where(np.isfinite(lo), y - lo, 0.0), np.where(np.isfinite(hi), hi - y, 0.0)])
            ax.errorbar(x, y, yerr=np.maximum(np.nan_to_num(err), 0.0), fmt="o-", color=f"C{i % 10}", label=policy,
                        capsize=3, markersize=4, linewidth=1.2, elinewidth=1.0, alpha=0.9)
    titles = ("success rate (Wilson 95 %)", labels["tracking_rms"] + " (95 %)", labels["altitude_lost"] + " (95 %)")
    for ax, title in zip(axes, titles):
        ax.set_xlabel(SWEEP_LABELS[sweep])
        ax.set_xticks(values)
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
    axes[0].set_ylim(-0.05, 1.05)
    axes[0].legend(fontsize=8)
    n_text = f"n = {counts[0]} episodes per point" if len(counts) == 1 else f"n = {counts[0]}–{counts[-1]} per point"
    floor = " (random floor: success panel only)" if FLOOR in policies and len(policies) > 1 else ""
    fig.suptitle(f"{TASK_IDS[task]}: {SWEEP_LABELS[sweep]}, {n_text}{floor}")
    fig.tight_layout()
    return fig


def plot_seeds(path: Path, task: str, seed_rows: list[dict], rows: list[dict]) -> Path:
    """``seeds_<task>.png``: :func:`seeds_figure` saved to ``path``."""
    return figures.save(seeds_figure(task, seed_rows, rows), path)


def seeds_figure(task: str, seed_rows: list[dict], rows: list[dict]):
    """Nominal success per config over its training seeds (each run a dot, the aggregate with its
    bootstrap interval over runs and episodes) beside the other policies' (Wilson intervals)."""
    plt = figures.pyplot()
    families = [r for r in seed_rows if r["task"] == task and r["sweep"] == "nominal"]
    members = {r["policy"] for r in rows if r["task"] == task and r.get("family")}
    others = [r for r in rows if r["task"] == task and r["sweep"] == "nominal" and r["policy"] not in members
              and r["policy"] != FLOOR]
    fig, ax = plt.subplots(figsize=(max(6.0, 1.3 * (len(families) + len(others)) + 2), 4))
    labels = []
    for i, r in enumerate(families):
        runs = [float(v) for v in str(r["success_runs"]).split()]
        ax.scatter(np.full(len(runs), i) + np.linspace(-0.12, 0.12, len(runs)), runs, color="0.45", s=16, zorder=3,
                   label="one training seed" if i == 0 else None)
        ax.errorbar([i], [r["success"]], yerr=[[r["success"] - r["success_lo"]], [r["success_hi"] - r["success"]]],
                    fmt="D", color=f"C{i % 10}", capsize=5, markersize=7, zorder=4)
        labels.append(f"{r['family']}\n({r['runs']} seeds)")
    for j, r in enumerate(others, start=len(families)):
        ax.errorbar([j], [r["success"]], yerr=[[r["success"] - r["success_lo"]], [r["success_hi"] - r["success"]]],
                    fmt="s", color="k", capsize=5, markersize=6)
        labels.append(r["policy"])
    ax.set_xticks(range(len(labels)), labels, fontsize=8)
    ax.set_ylim(-0.05, 1.05)
    ax.set_ylabel("success rate")
    ax.grid(axis="y", alpha=0.3)
    if families:
        ax.legend(fontsize=8, loc="lower right")
    n = families[0]["episodes_per_run"] if families else (others[0]["episodes"] if others else 0)
    ax.set_title(f"{TASK_IDS[task]}: {n} evaluation episodes per policy and seed\n(95 %: bootstrap over training "
                 "seeds and episodes; single agents and baselines: Wilson)", fontsize=9)
    fig.tight_layout()
    return fig
