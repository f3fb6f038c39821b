"""Throughput of ``env.step`` against bare ``mj_step`` loops, side by side in one run.

For every id, made with ``gymnasium.make`` and its defaults (Gymnasium's wrappers included), the
env is stepped with the hover thrust and zero torque, reset when an episode ends. It is compared
with two bare loops that stay airborne (restarted from an airborne state every 200 substeps, so
that ground contact, which makes MuJoCo slower, never enters the reference):

- the *same-model* loop: the env's own compiled model, integrator and timestep, ``mj_step`` with
  the aerodynamics plugin inside; ratio = env substeps/s ÷ bare substeps/s (1 = no overhead);
- a bare semi-implicit Euler 2 ms loop of the same airframe (the old default): ratio in simulated
  seconds per CPU second (accuracy-adjusted speed: what a user's wall clock sees).

CPU time (``time.process_time``) of interleaved trials, median ratio; the fraction of the env's
force evaluations in ground contact is printed too.

    python -m tailsitter.scripts.bench_throughput [--steps 5000] [--trials 7]
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import mujoco
import numpy as np
from tqdm import tqdm

import tailsitter  # noqa: F401
from tailsitter.envs import ENV_IDS
from tailsitter.envs.physics.model import build_model
from tailsitter.scripts import cli

RESTART_EVERY = 200


def bare_seconds_per_substep(model: mujoco.MjModel, airframe, substeps: int) -> float:
    """CPU seconds per substep of a bare airborne ``mj_step`` loop on ``model``."""
    data = mujoco.MjData(model)
    hover = (min(airframe.weight, airframe.thrust_max), 0.0)

    def restart():
        mujoco.mj_resetData(model, data)
        data.qpos[:] = (0.0, 100.0, 1.2)
        data.qvel[:] = (3.0, 0.0, 0.0)
        data.userdata[:] = hover

    chunks = max(1, substeps // RESTART_EVERY)
    start = time.process_time()
    for _ in range(chunks):
        restart()
        mujoco.mj_step(model, data, RESTART_EVERY)
    return (time.process_time() - start) / (chunks * RESTART_EVERY)


def env_seconds_per_step(env, action, steps: int) -> tuple[float, float]:
    """CPU seconds per env step, and the fraction of steps that touched the ground."""
    env.reset(seed=0)
    step = env.step
    sim = env.unwrapped.sim
    contact = 0
    start = time.process_time()
    for _ in range(steps):
        _, _, terminated, truncated, _ = step(action)
        contact += sim.contact_speed > 0.0
        if terminated or truncated:
            env.reset(seed=0)
    return (time.process_time() - start) / steps, contact / steps


def measure(env_id: str, steps: int, trials: int) -> dict:
    env = gym.make(env_id)
    sim = env.unwrapped.sim
    airframe = env.unwrapped.airframe
    euler = build_model(airframe, 0.002, "Euler")
    action = np.array([min(airframe.weight, airframe.thrust_max), 0.0], dtype=np.float32)
    same, accuracy, contact = [], [], []
    for _ in range(trials):
        bare = bare_seconds_per_substep(sim.model, airframe, steps * sim.frame_skip)
        per_step, touched = env_seconds_per_step(env, action, steps)
        bare_euler = bare_seconds_per_substep(euler, airframe, steps * sim.frame_skip)
        same.append(bare * sim.frame_skip / per_step)
        # simulated seconds per CPU second, env / bare Euler 2 ms
        accuracy.append((sim.control_dt / per_step) / (0.002 / bare_euler))
        contact.append(touched)
    env.close()
    return {
        "env_id": env_id,
        "airframe": airframe.name,
        "integrator": sim.integrator,
        "physics_dt": sim.physics_dt,
        "frame_skip": sim.frame_skip,
        "ratio_same_model": statistics.median(same),
        "ratio_same_model_range": (min(same), max(same)),
        "ratio_vs_euler_2ms": statistics.median(accuracy),
        "contact_fraction": statistics.median(contact),
    }


def integrator_costs(airframe_name: str = "casau", substeps: int = 20000, trials: int = 5) -> dict[str, float]:
    """CPU time per simulated second of bare loops, relative to Euler 2 ms (median of trials)."""
    from tailsitter.envs.physics.airframes import get_airframe

    airframe = get_airframe(airframe_name)
    configs = {"Euler 2 ms": ("Euler", 0.002), "Euler 1 ms": ("Euler", 0.001), "RK4 5 ms": ("RK4", 0.005),
               "RK4 4 ms": ("RK4", 0.004), "RK4 2 ms": ("RK4", 0.002)}
    models = {k: build_model(airframe, dt, integ) for k, (integ, dt) in configs.items()}
    samples: dict[str, list[float]] = {k: [] for k in configs}
    for _ in range(trials):
        base = bare_seconds_per_substep(models["Euler 2 ms"], airframe, substeps) / 0.002
        for k, (_, dt) in configs.items():
            samples[k].append(bare_seconds_per_substep(models[k], airframe, substeps) / dt / base)
    return {k: statistics.median(v) for k, v in samples.items()}


RUN_TIME = "takes about 40 s at the defaults (measured on this 2-core machine, Dec 2026; `make bench`)"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tailsitter.scripts.bench_throughput", description=__doc__.splitlines()[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    cli.add_version(parser)
    parser.add_argument("--steps", type=int, default=5000, help="env steps per trial")
    parser.add_argument("--trials", type=int, default=7, help="interleaved trials (median reported)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    if args.steps < 1 or args.trials < 1:
        parser.error("--steps and --trials must be >= 1")
    cli.announce_run_time(parser.prog, RUN_TIME)
    results = [measure(env_id, args.steps, args.trials) for env_id in tqdm(ENV_IDS, desc="ids", leave=False,
                                                                           disable=args.no_progress)]
    print(f"{'env id':30s} {'airframe':8s} {'integrator':10s} {'step':>8s} {'skip':>4s} "
          f"{'env/bare same model':>20s} {'sim-s per CPU-s vs Euler 2 ms':>30s} {'contact':>8s}")
    for r in results:
        lo, hi = r["ratio_same_model_range"]
        print(f"{r['env_id']:30s} {r['airframe']:8s} {r['integrator']:10s} {r['physics_dt'] * 1e3:6.2f}ms "
              f"{r['frame_skip']:4d} {r['ratio_same_model']:12.2f} ({lo:.2f}-{hi:.2f}) {r['ratio_vs_euler_2ms']:30.2f} "
              f"{r['contact_fraction']:8.1%}")
    print("\nbare airborne loops, CPU time per simulated second relative to Euler 2 ms (casau):")
    for name, cost in integrator_costs(trials=args.trials).items():
        print(f"  {name:12s} {cost:5.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
