"""Consolini's floor against the control period: the zero-order hold of the law (23), measured.

Flies each path (circle, spline, Cassini oval) in ``TailSitter/PathFollowing-v0`` with
Consolini's controller at several control periods (the physics step divides each: the env's
default, RK4 at the control period for periods up to 5 ms) and prints the floor: the largest
distance to the path after the transient (t > 4), as ``reproduce_consolini`` reports it at 2 ms.
The paper's continuous-time law reaches below 1e-4 (``reproduce_consolini`` integrates it with
``solve_ivp``: 2.8e-7 / 2.9e-6 / 1.4e-6).

    python -m tailsitter.scripts.reproduce_consolini_period [--periods 0.002 0.001 0.0005 0.00025]
"""

from __future__ import annotations

import argparse
import time

from tailsitter.scripts.reproduce_consolini import DURATION, fly_env, summarise

TARGET = 1e-4
"""The paper's precision (its figures show the distance below 1e-4 after the transient)."""


def floors(periods, paths=("circle", "spline", "cassini"), offset=-0.05, margin=0.1) -> dict:
    """``{(path, period): max distance after t = 4}``."""
    out = {}
    for period in periods:
        for name in paths:
            run = fly_env(name, DURATION[name], offset, margin, 1.0, 1.0, control_dt=period)
            out[(name, period)] = summarise(run)["max_d_late"]
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tailsitter.scripts.reproduce_consolini_period",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--periods", type=float, nargs="+", default=[0.004, 0.002, 0.001, 0.0005, 0.00025],
                        help="control periods [normalised time]")
    parser.add_argument("--paths", nargs="+", default=["circle", "spline", "cassini"])
    args = parser.parse_args(argv)
    start = time.perf_counter()
    result = floors(args.periods, args.paths)
    print("| control period | " + " | ".join(args.paths) + " | all below 1e-4 |")
    print("|---|" + "---|" * (len(args.paths) + 1))
    for period in args.periods:
        values = [result[(name, period)] for name in args.paths]
        print(f"| {period * 1e3:g} ms | " + " | ".join(f"{v:.1e}" for v in values)
              + f" | {'yes' if max(values) < TARGET else 'no'} |")
    print(f"({time.perf_counter() - start:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
