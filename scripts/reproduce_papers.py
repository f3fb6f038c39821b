"""Reproduce the three papers' simulation sections in the environment, with their figures.

Runs, in order, each writing PNGs under ``--out`` and printing the paper's reported figures
beside ours:

- ``reproduce_pucci``: Pucci et al. Section V-A (Fig. 5), hover to 20 m/s on ``pucci``;
- ``reproduce_casau``: Casau et al. Section VII runs 1 and 2 (Figs. 13, 14) on ``casau``;
- ``reproduce_consolini``: Consolini et al. Section 5 (Figs. 3, 5, 7) on ``pvtol``;
- ``plot_aerodynamics``: Pucci Figs. 2–4 against the Sheldahl & Klimas tables shipped with the package.

    python -m tailsitter.scripts.reproduce_papers [--out out/papers]     # or: tailsitter-reproduce
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from tailsitter.scripts import cli

STEPS = ("pucci", "casau", "consolini", "aerodynamics")


def build_parser() -> argparse.ArgumentParser:
    """The ``tailsitter-reproduce`` argument parser (every option with its meaning and default)."""
    p = argparse.ArgumentParser(prog="tailsitter-reproduce", description=__doc__.splitlines()[0],
                                formatter_class=cli.HelpFormatter, epilog=__doc__.split("\n\n", 1)[1])
    cli.add_version(p)
    p.add_argument("--out", type=Path, default=Path("out/papers"), help="output folder (one sub-folder per paper)")
    p.add_argument("--only", choices=STEPS, action="append", help="run only these (repeatable; default: all)")
    p.add_argument("--overwrite", action="store_true", help="replace the figures in a non-empty --out folder")
    return p


def main(argv: list[str] | None = None) -> int:
    """Console entry point: the exit status (0 done, 2 bad arguments, 130 interrupted, 143 terminated)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    problem = cli.output_dir_problem(args.out, args.overwrite, "--out")
    if problem:
        parser.error(problem)
    with cli.stop_signals():
        try:
            _run_steps(args.out, args.only or list(STEPS))
        except KeyboardInterrupt as error:
            return cli.report_interrupted(f"the figures written so far are in {args.out}", error)
    return 0


def _run_steps(out: Path, names: list[str]) -> None:
    """Run the named reproductions, each writing under ``out/<name>``."""
    from tailsitter.scripts import plot_aerodynamics, reproduce_casau, reproduce_consolini, reproduce_pucci

    steps = {
        "pucci": lambda: reproduce_pucci.main(["--out", str(out / "pucci")]),
        "casau": lambda: reproduce_casau.main(["--out", str(out / "casau")]),
        "consolini": lambda: reproduce_consolini.main(["--out", str(out / "consolini")]),
        "aerodynamics": lambda: plot_aerodynamics.main(["--out", str(out / "aerodynamics")]),
    }
    for name in names:
        print(f"\n=== {name} " + "=" * (70 - len(name)))
        start = time.perf_counter()
        steps[name]()
        print(f"({name}: {time.perf_counter() - start:.1f} s)")


if __name__ == "__main__":
    raise SystemExit(main())
