"""Scaling of the native vector env: aggregate aircraft-substeps per second against one aircraft.

For N = 1, 16, 64, 256, 1024 aircraft, ``gymnasium.make_vec(id, num_envs=N)`` (tasks, rewards,
observations and ``info`` included) is stepped with a vectorised hover law that keeps the
aircraft flying (its own time is not counted), and compared with a bare airborne ``mj_step`` loop
of the single-aircraft model (restarted every 200 substeps), side by side in the same run:
ratio = (N × substeps / env wall time) ÷ (bare substeps / its wall time). Wall time, because the
vector env runs its batch on every CPU (the bare loop on one). Median of interleaved trials; a
plot is written.

    python -m tailsitter.scripts.bench_scaling [--ids hover transition] [--sizes 1 16 64 256 1024] [--out docs/scaling.png]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
from tqdm import tqdm

import tailsitter  # noqa: F401
from tailsitter.envs import resolve_env_id
from tailsitter.envs.physics.fleet import default_threads
from tailsitter.scripts import figures
from tailsitter.scripts import cli

RESTART_EVERY = 200


def hover_law(obs: np.ndarray, airframe, layout) -> np.ndarray:
    """A vectorised PD hover law: thrust holds the altitude it sees, torque holds the pitch upright."""
    c, s = obs[:, layout.index("cos_theta")], obs[:, layout.index("sin_theta")]
    theta = np.arctan2(s, c)
    vx, vz, q = obs[:, layout.index("vx")], obs[:, layout.index("vz")], obs[:, layout.index("q")]
    z_err = obs[:, layout.index("z_error")] if "z_error" in layout.names else np.zeros(len(obs))
    g = airframe.gravity
    thrust = airframe.mass * (g - 1.0 * g / 9.81 * z_err - 1.5 * vz) / np.maximum(s, 0.3)
    torque = airframe.inertia_yy * (25.0 * (np.pi / 2 + 0.05 * vx - theta) - 8.0 * q)
    return np.column_stack([np.clip(thrust, airframe.thrust_min, airframe.thrust_max),
                            np.clip(torque, -airframe.torque_max, airframe.torque_max)])


def bare_rate(model: mujoco.MjModel, airframe, substeps: int) -> float:
    """Substeps per wall second of a bare airborne mj_step loop of one aircraft."""
    data = mujoco.MjData(model)
    chunks = max(1, substeps // RESTART_EVERY)
    start = time.perf_counter()
    for _ in range(chunks):
        mujoco.mj_resetData(model, data)
        data.qpos[:] = (0.0, 100.0, 1.5)
        data.userdata[:] = (min(airframe.weight, airframe.thrust_max), 0.0)
        mujoco.mj_step(model, data, RESTART_EVERY)
    return chunks * RESTART_EVERY / (time.perf_counter() - start)


def env_rate(venv, steps: int) -> tuple[float, int]:
    """Aircraft-substeps per wall second of ``venv.step`` (the law's time excluded), and episodes ended."""
    unwrapped = venv.unwrapped
    obs, _ = venv.reset(seed=0)
    elapsed, ended = 0.0, 0
    for _ in range(steps):
        action = hover_law(obs, unwrapped.airframe, unwrapped.observation_layout)
        start = time.perf_counter()
        obs, _, terminated, truncated, _ = venv.step(action)
        elapsed += time.perf_counter() - start
        ended += int((terminated | truncated).sum())
    return venv.num_envs * steps * unwrapped.config.frame_skip / elapsed, ended


def measure(env_id: str, sizes, trials: int, budget: int) -> list[dict]:
    rows = []
    for n in tqdm(sizes, desc=env_id, leave=False):
        venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
        single = venv.unwrapped.sub_env()
        steps = max(30, budget // (n * single.sim.frame_skip))
        ratios, ended = [], 0
        for _ in range(trials):
            bare = bare_rate(single.sim.model, single.airframe, 20 * RESTART_EVERY)
            rate, e = env_rate(venv, steps)
            ratios.append(rate / bare)
            ended += e
        venv.close()
        rows.append({"env_id": env_id, "n": n, "ratio": statistics.median(ratios), "low": min(ratios),
                     "high": max(ratios), "ended": ended, "nsim": venv.unwrapped.fleet.nsim})
    return rows


def plot(rows: list[dict], out: Path) -> Path:
    plt = figures.pyplot()

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for env_id in dict.fromkeys(r["env_id"] for r in rows):
        mine = [r for r in rows if r["env_id"] == env_id]
        n = [r["n"] for r in mine]
        ax.errorbar(n, [r["ratio"] for r in mine],
                    yerr=[[r["ratio"] - r["low"] for r in mine], [r["high"] - r["ratio"] for r in mine]],
                    marker="o", capsize=3, label=env_id)
    ax.axhline(1.0, color="grey", lw=0.8, ls=":")
    ax.axhline(3.0, color="red", lw=0.8, ls="--", label="target at N = 64")
    ax.set_xscale("log")
    ax.set_xlabel("aircraft N (make_vec num_envs)")
    ax.set_ylabel("aircraft-substeps/s ÷ bare one-aircraft mj_step")
    ax.set_title(f"Native vector env on {default_threads()} CPU threads (tasks included)")
    ax.legend(fontsize=8)
    return figures.save(fig, out)


RUN_TIME = "takes about 35 s at the defaults (measured on this 2-core machine when idle, 15 Dec 2026)"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tailsitter.scripts.bench_scaling", description=__doc__.splitlines()[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    cli.add_version(parser)
    parser.add_argument("--ids", nargs="+", default=["hover", "transition"], help="env ids or aliases")
    parser.add_argument("--sizes", nargs="+", type=int, default=[1, 16, 64, 256, 1024], help="numbers of aircraft")
    parser.add_argument("--trials", type=int, default=3, help="interleaved trials per size (median reported)")
    parser.add_argument("--budget", type=int, default=60_000, help="aircraft-substeps per trial")
    parser.add_argument("--out", type=Path, default=Path("out/scaling.png"), help="the plot")
    args = parser.parse_args(argv)
    try:
        ids = [resolve_env_id(name) for name in args.ids]
    except ValueError as exc:
        parser.error(str(exc))
    if min(args.sizes) < 1 or args.trials < 1 or args.budget < 1:
        parser.error("--sizes, --trials and --budget must be >= 1")
    cli.announce_run_time(parser.prog, RUN_TIME)
    rows = [row for env_id in ids for row in measure(env_id, args.sizes, args.trials, args.budget)]
    print(f"{'env id':28s} {'N':>5s} {'batch sims':>10s} {'ratio':>6s}  (min-max)   episodes ended")
    for r in rows:
        print(f"{r['env_id']:28s} {r['n']:5d} {r['nsim']:10d} {r['ratio']:6.2f}  ({r['low']:.2f}-{r['high']:.2f})  {r['ended']}")
    print(f"plot: {plot(rows, args.out)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
