"""Reproduce the three papers' simulation sections in the environment, with their figures.

Runs, in order, each writing PNGs under ``--out`` and printing the paper's reported figures
beside ours:

- ``reproduce_pucci``: Pucci et al. Section V-A (Fig. 5), hover to 20 m/s on ``pucci``;
- ``reproduce_casau``: Casau et al. Section VII runs 1 and 2 (Figs. 13, 14) on ``casau``;
- ``reproduce_consolini``: Consolini et al. Section 5 (Figs. 3, 5, 7) on ``pvtol``;
- ``plot_aerodynamics`` (when the Sheldahl & Klimas tables are found): Pucci Figs. 2–4.

    python -m tailsitter.scripts.reproduce_papers [--out out/papers]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/papers"), help="output folder")
    parser.add_argument("--only", choices=("pucci", "casau", "consolini", "aerodynamics"), action="append",
                        help="run only these (repeatable)")
    args = parser.parse_args(argv)
    from . import plot_aerodynamics, reproduce_casau, reproduce_consolini, reproduce_pucci

    steps = {
        "pucci": lambda: reproduce_pucci.main(["--out", str(args.out / "pucci")]),
        "casau": lambda: reproduce_casau.main(["--out", str(args.out / "casau")]),
        "consolini": lambda: reproduce_consolini.main(["--out", str(args.out / "consolini")]),
        "aerodynamics": lambda: plot_aerodynamics.main(["--out", str(args.out / "aerodynamics")]),
    }
    for name in args.only or list(steps):
        print(f"\n=== {name} " + "=" * (70 - len(name)))
        start = time.perf_counter()
        try:
            steps[name]()
        except SystemExit as error:  # plot_aerodynamics exits when the airfoil tables are not found
            if name != "aerodynamics":
                raise
            print(f"skipped ({error}): the Sheldahl & Klimas tables are not shipped; pass their folder to "
                  "python -m tailsitter.scripts.plot_aerodynamics --data-dir")
        print(f"({name}: {time.perf_counter() - start:.1f} s)")


if __name__ == "__main__":
    main()
