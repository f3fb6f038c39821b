"""The training curve of a ``tailsitter-train`` run: episode returns of the workers (their
monitor files) and the deterministic evaluations, as ``training_curve.png``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tailsitter.scripts import figures


def read_monitor(directory: Path) -> np.ndarray:
    """Episodes of every worker's ``*.monitor.csv`` as rows ``(return, length, wall time)``, by wall time."""
    rows = []
    for path in sorted(Path(directory).glob("*.monitor.csv")):
        with path.open() as f:
            f.readline()  # '#{"t_start": ...}'
            header = f.readline().strip().split(",")
            i_r, i_l, i_t = header.index("r"), header.index("l"), header.index("t")
            for line in f:
                cells = line.strip().split(",")
                if len(cells) == len(header):
                    rows.append((float(cells[i_r]), float(cells[i_l]), float(cells[i_t])))
    rows.sort(key=lambda r: r[2])
    return np.array(rows, dtype=np.float64).reshape(-1, 3)


def plot_training_curve(out: Path, title: str) -> Path:
    """``training_curve.png``: episode return of the workers and the deterministic evaluations."""
    plt = figures.pyplot()

    fig, (ax_r, ax_s) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    episodes = read_monitor(out / "monitor")
    if len(episodes):
        steps = np.cumsum(episodes[:, 1])
        ret = episodes[:, 0]
        ax_r.plot(steps, ret, ".", ms=2, alpha=0.3, color="tab:gray", label="training episodes")
        w = max(1, len(ret) // 50)
        smooth = np.convolve(ret, np.ones(w) / w, mode="valid")
        ax_r.plot(steps[w - 1:], smooth, color="tab:blue", label=f"training, mean of {w}")
    evaluations = out / "eval" / "evaluations.npz"
    if evaluations.is_file():
        data = np.load(evaluations)
        t, r = data["timesteps"], data["results"]
        ax_r.errorbar(t, r.mean(axis=1), yerr=r.std(axis=1), color="tab:red", capsize=2, label="evaluation (deterministic)")
        if "successes" in data and data["successes"].size:
            ax_s.plot(t, data["successes"].mean(axis=1), "o-", color="tab:green")
    ax_r.set_ylabel("episode return")
    ax_r.legend(loc="lower right", fontsize=8)
    ax_r.set_title(title)
    ax_s.set_ylabel("evaluation success rate")
    ax_s.set_ylim(-0.05, 1.05)
    ax_s.set_xlabel("environment steps")
    for ax in (ax_r, ax_s):
        ax.grid(alpha=0.3)
    return figures.save(fig, out / "training_curve.png", dpi=120)
