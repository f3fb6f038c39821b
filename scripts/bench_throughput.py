"""Throughput of env.step against a bare ``mj_step`` loop, side by side in one run.

Both loops use the same compiled model and timestep; the env is created with
``gymnasium.make`` as users get it (with Gymnasium's default wrappers). Throughput is counted in
physics substeps per second; the printed ratio is env / bare (1.0 = no overhead at all). Trials
are interleaved and the median ratio is reported, because absolute times on a shared machine
are noisy.

    python -m tailsitter.scripts.bench_throughput [--steps 2000] [--trials 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import mujoco
import numpy as np

import tailsitter  # noqa: F401

CASES = (
    ("TailSitter/Transition-v0", "pucci"),
    ("TailSitter/Hover-v0", "casau"),
    ("TailSitter/PathFollowing-v0", "pvtol"),
)


def _bare_rate(model: mujoco.MjModel, qpos, qvel, substeps: int) -> float:
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    data.qvel[:] = qvel
    step = mujoco.mj_step
    t0 = time.perf_counter()
    for _ in range(substeps):
        step(model, data)
    return substeps / (time.perf_counter() - t0)


def _env_rate(env, action, steps: int, frame_skip: int) -> float:
    env.reset(seed=0)
    step = env.step
    t0 = time.perf_counter()
    done = 0
    for _ in range(steps):
        _, _, terminated, truncated, _ = step(action)
        done += 1
        if terminated or truncated:
            env.reset(seed=0)
    return done * frame_skip / (time.perf_counter() - t0)


def measure(env_id: str, airframe: str, steps: int, trials: int) -> dict:
    env = gym.make(env_id, airframe=airframe)
    env.reset(seed=0)
    sim = env.unwrapped.sim
    a = env.unwrapped.airframe
    action = np.array([min(a.weight, a.thrust_max), 0.0], dtype=np.float32)
    qpos, qvel = sim.data.qpos.copy(), sim.data.qvel.copy()
    ratios, env_rates, bare_rates = [], [], []
    for _ in range(trials):
        bare = _bare_rate(sim.model, qpos, qvel, steps * sim.frame_skip)
        rate = _env_rate(env, action, steps, sim.frame_skip)
        bare_rates.append(bare)
        env_rates.append(rate)
        ratios.append(rate / bare)
    env.close()
    return {
        "env_id": env_id,
        "airframe": airframe,
        "frame_skip": sim.frame_skip,
        "bare_substeps_per_s": statistics.median(bare_rates),
        "env_substeps_per_s": statistics.median(env_rates),
        "ratio": statistics.median(ratios),
        "ratio_min": min(ratios),
        "ratio_max": max(ratios),
    }


def main(argv: list[str] | None = None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000, help="env steps per trial")
    parser.add_argument("--trials", type=int, default=5)
    args = parser.parse_args(argv)
    results = []
    print(f"{'env id':30s} {'airframe':8s} {'skip':>4s} {'bare [substeps/s]':>18s} {'env [substeps/s]':>17s} {'ratio':>6s}  (min-max)")
    for env_id, airframe in CASES:
        r = measure(env_id, airframe, args.steps, args.trials)
        results.append(r)
        print(
            f"{r['env_id']:30s} {r['airframe']:8s} {r['frame_skip']:4d} {r['bare_substeps_per_s']:18,.0f} "
            f"{r['env_substeps_per_s']:17,.0f} {r['ratio']:6.2f}  ({r['ratio_min']:.2f}-{r['ratio_max']:.2f})"
        )
    return results


if __name__ == "__main__":
    main()
