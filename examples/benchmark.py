"""A small benchmark: Casau's controller, the shipped hover_ppo agent and the random floor on the
same seeded Hover episodes, with a mass sweep; tables and plots in out/example_benchmark.

    python examples/benchmark.py [--episodes 5] [--sweep-episodes 2] [--out out/example_benchmark]

The same as `tailsitter-benchmark --tasks hover --baselines casau --agents hover_ppo --episodes 5
--sweep mass --sweep-episodes 2` (the agent needs the rl extra).
"""

import argparse

from tailsitter.scripts import benchmark

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--episodes", type=int, default=5, help="seeded episodes per policy")
parser.add_argument("--sweep-episodes", type=int, default=2, help="episodes per policy and mass")
parser.add_argument("--out", default="out/example_benchmark")
args = parser.parse_args()

benchmark.run(["--tasks", "hover", "--baselines", "casau", "--agents", "hover_ppo",
               "--episodes", str(args.episodes), "--sweep", "mass", "--sweep-episodes", str(args.sweep_episodes),
               "--out", args.out, "--overwrite", "--no-progress"])
print(open(f"{args.out}/benchmark.md").read())
