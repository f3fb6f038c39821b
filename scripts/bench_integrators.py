"""Integrator × physics step: open-loop accuracy against an exact ODE solution, and cost.

Each case flies 5 s open loop (constant thrust and torque) from a given state, in the
simulator (compiled aerodynamics inside ``mj_step``) and with scipy's ``solve_ivp`` (DOP853,
rtol 1e-12) on the same equations (:func:`tailsitter.envs.physics.wrench.state_derivative`). The error is
the final position error divided by the distance flown. The cost is the CPU time per simulated
second, as a ratio to a bare semi-implicit Euler 2 ms ``mj_step`` loop on the same model, timed
side by side in this run (median of interleaved trials). (The equations themselves are checked
against an independent implementation of the papers' formulas in ``tests/test_sim.py``.)

    python -m tailsitter.scripts.bench_integrators [--out docs/integrators.md]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from pathlib import Path

import mujoco
import numpy as np
from scipy.integrate import solve_ivp

from tailsitter.envs.physics.airframes import CASAU, PUCCI, Airframe
from tailsitter.envs.physics.model import build_model
from tailsitter.envs.physics.sim import STATE_KEYS, Simulator
from tailsitter.envs.physics.wrench import state_derivative
from tailsitter.envs.wind import ConstantWind
from tailsitter.scripts import cli

DURATION = 5.0
CONTROL_DT = 0.02
RUN_TIME = ("takes about 21 min at 5 trials (measured on this 2-core machine under load, Dec 2026; the exact "
            "solutions are now computed once per case)")
STEPS = {"1 ms": 0.001, "2 ms": 0.002, "4 ms": 0.004, "5 ms": 0.005, "6.67 ms": 0.02 / 3, "10 ms": 0.01}
INTEGRATORS = ("Euler", "implicitfast", "RK4")


def cases() -> dict[str, tuple[Airframe, list[float], float, float, tuple[float, float]]]:
    """name -> (airframe, state0, thrust [N], torque [N·m], wind [m/s])."""
    out = {}
    for af, speed in ((PUCCI, 20.0), (CASAU, 13.0)):
        out[f"{af.name} glide"] = (af, [0, 500, 0.1, speed, 0, 0], 0.0, 0.0, (0.0, 0.0))
        out[f"{af.name} dive"] = (af, [0, 500, -0.6, speed * math.cos(0.6), -speed * math.sin(0.6), 0], 0.0, 0.0,
                                  (0.0, 0.0))
        out[f"{af.name} powered climb"] = (af, [0, 500, 0.3, speed, 0, 0], 0.6 * af.weight, 0.0, (-3.0, 0.0))
        out[f"{af.name} tumble q0=8"] = (af, [0, 500, 1.0, 5.0, 0, 8.0], 0.3 * af.weight, 0.0, (0.0, 0.0))
    return out


def exact(airframe, state0, thrust, torque, wind) -> np.ndarray:
    """Final state of the same equations integrated by scipy to rtol 1e-12."""

    def rhs(t, y):
        return state_derivative(airframe, y, thrust, torque, wind)

    return solve_ivp(rhs, (0.0, DURATION), state0, method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]


def flown(airframe, state0, thrust, torque, wind, integrator, physics_dt) -> tuple[np.ndarray, float]:
    """Final state of the simulator and the distance flown [m]."""
    sim = Simulator(airframe, ConstantWind(*wind), physics_dt, CONTROL_DT, integrator=integrator)
    sim.reset(dict(zip(STATE_KEYS, state0)), np.random.default_rng(0))
    distance, last = 0.0, np.array(state0[:2], dtype=float)
    for _ in range(int(round(DURATION / CONTROL_DT))):
        if not sim.step(thrust, torque):
            return np.full(6, np.nan), distance
        pos = sim.data.qpos[:2].copy()
        distance += float(np.hypot(*(pos - last)))
        last = pos
    return np.concatenate([sim.data.qpos, sim.data.qvel]), distance


_EXACT: dict[str, np.ndarray] = {}
"""The exact solution of each case, computed once (solve_ivp at rtol 1e-12 is most of the run's time)."""


def relative_errors(physics_dt: float, integrator: str) -> dict[str, float]:
    errors = {}
    for name, (af, s0, thrust, torque, wind) in cases().items():
        if name not in _EXACT:
            _EXACT[name] = exact(af, s0, thrust, torque, wind)
        ref = _EXACT[name]
        ours, distance = flown(af, s0, thrust, torque, wind, integrator, physics_dt)
        errors[name] = float(np.hypot(*(ours[:2] - ref[:2]))) / distance
    return errors


def _loop_time(model, integrator: str, physics_dt: float, steps: int) -> float:
    """CPU time per simulated second of a bare mj_step loop, airborne (restarted every 200 steps)."""
    m = build_model(model, physics_dt, integrator)
    d = mujoco.MjData(m)

    def restart():
        mujoco.mj_resetData(m, d)
        d.qpos[:] = (0.0, 500.0, 0.2)
        d.qvel[:] = (15.0, 0.0, 0.0)
        d.userdata[:] = (0.3 * model.weight, 0.0)

    restart()
    start = time.process_time()
    for _ in range(steps // 200):
        restart()
        mujoco.mj_step(m, d, 200)
    return (time.process_time() - start) / (steps // 200 * 200 * physics_dt)


def costs(airframe: Airframe, trials: int = 5, steps: int = 20000, progress: bool = True) -> dict[tuple[str, str], float]:
    """(integrator, step) -> CPU per simulated second / that of bare Euler 2 ms (median of trials)."""
    from tqdm import tqdm

    samples: dict[tuple[str, str], list[float]] = {}
    for _ in tqdm(range(trials), desc="cost trials", disable=not progress, leave=False):
        base = _loop_time(airframe, "Euler", 0.002, steps)
        for integrator in INTEGRATORS:
            for label, dt in STEPS.items():
                samples.setdefault((integrator, label), []).append(_loop_time(airframe, integrator, dt, steps) / base)
    return {key: statistics.median(v) for key, v in samples.items()}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tailsitter.scripts.bench_integrators", description=__doc__.splitlines()[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    cli.add_version(parser)
    parser.add_argument("--out", type=Path, default=None, help="also write the Markdown table to this file")
    parser.add_argument("--trials", type=int, default=5, help="interleaved timing trials (median)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    if args.trials < 1:
        parser.error("--trials must be >= 1")
    from tqdm import tqdm

    cli.announce_run_time(parser.prog, RUN_TIME)
    names = list(cases())
    cost = costs(PUCCI, trials=args.trials, progress=not args.no_progress)
    lines = [
        "| integrator | step | max error / distance | worst case | CPU per sim. second vs Euler 2 ms | sim. seconds per CPU second vs Euler 2 ms |",
        "|---|---|---|---|---|---|",
    ]
    grid = [(integrator, label, dt) for integrator in INTEGRATORS for label, dt in STEPS.items()]
    for integrator, label, dt in tqdm(grid, desc="accuracy", disable=args.no_progress, leave=False):
        errors = relative_errors(dt, integrator)
        worst = max(names, key=lambda n: errors[n])
        c = cost[(integrator, label)]
        lines.append(f"| {integrator} | {label} | {errors[worst]:.1e} | {worst} | {c:.2f} | {1 / c:.2f} |")
    text = "\n".join(lines)
    print(text)
    if args.out:
        from tailsitter.envs.viewers.output_files import write_text_atomically

        write_text_atomically(args.out, text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
