"""The benchmark's plots (matplotlib): nominal metrics per task with 95 % intervals; curves over each sweep."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tailsitter.scripts import figures
from tailsitter.scripts.benchmarking.conditions import SWEEP_LABELS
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


def task_figure(task: str, rows: list[dict]):
    """Bar charts of the nominal metrics of one task with their 95 % intervals (a matplotlib figure)."""
    plt = figures.pyplot()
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
    return figures.save(task_figure(task, rows), path)


def plot_sweep(path: Path, task: str, sweep: str, rows: list[dict]) -> Path:
    """``sweep_<task>_<sweep>.png``: :func:`sweep_figure` saved to ``path``."""
    return figures.save(sweep_figure(task, sweep, rows), path)


def sweep_figure(task: str, sweep: str, rows: list[dict]):
    """Success rate, tracking RMS and altitude lost against the sweep parameter, per policy."""
    plt = figures.pyplot()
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
