"""Pucci et al. Figs. 2-4: models (17), (19), (22) with the parameters (23) vs NACA 0021 data.

Data: Sheldahl & Klimas (SAND80-2114) tables ``naca0021_re160k.csv`` and ``naca0021_re5e6.csv``
(columns ``alpha_deg,cl,cd``, α = 0..180°), shipped with the package in
``tailsitter/assets/airfoils/`` (sources and citation there), or read from ``--data-dir``. Writes
``aero_full.png`` (0..180°) and ``aero_small_alpha.png`` (0..25°) to ``--out`` and prints the
RMS error of each model over the whole table and over α <= 20°::

    python -m tailsitter.scripts.plot_aerodynamics --out out/aero/
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import numpy as np

from tailsitter.envs.physics.aero import NACA0021_RE5E6, NACA0021_RE160K, BlendedNacaModel
from tailsitter.scripts import figures


def shipped_data_dir() -> Path:
    """The folder of the airfoil tables shipped with the package (``tailsitter/assets/airfoils``)."""
    import importlib.resources

    return Path(str(importlib.resources.files("tailsitter.assets") / "airfoils"))


DEFAULT_DATA_DIR = shipped_data_dir()
CASES = {"Re = 160e3": ("naca0021_re160k.csv", NACA0021_RE160K), "Re = 5e6": ("naca0021_re5e6.csv", NACA0021_RE5E6)}


def read_table(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(alpha [rad], c_L, c_D) from a ``alpha_deg,cl,cd`` CSV."""
    with open(path, newline="") as f:
        rows = [(float(r["alpha_deg"]), float(r["cl"]), float(r["cd"])) for r in csv.DictReader(f)]
    if not rows:
        raise ValueError(f"{path}: no rows; expected columns alpha_deg,cl,cd")
    a = np.array(rows)
    return np.radians(a[:, 0]), a[:, 1], a[:, 2]


def airfoil_table(name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(alpha [rad], c_L, c_D) of a shipped table by file name, e.g. ``"naca0021_re160k.csv"``."""
    path = DEFAULT_DATA_DIR / name
    if not path.is_file():
        shipped = sorted(p.name for p in DEFAULT_DATA_DIR.glob("*.csv"))
        raise ValueError(f"no shipped airfoil table {name!r}; shipped: {', '.join(shipped)}")
    return read_table(path)


def models_of(m: BlendedNacaModel) -> dict[str, object]:
    """Pucci's three models of one parameter set: (17) large-α, (19) small-α, (22) their blend."""
    return {"(17) large α": m.large_angle, "(19) small α": m.small_angle, "(22) blend": m}


def rms_errors(data_dir: Path = DEFAULT_DATA_DIR) -> dict[tuple[str, str], dict[str, float]]:
    """RMS of (model - data) for c_L and c_D (dimensionless), over every tabulated α (0..180°) and
    over α <= 20°, per (case, model)."""
    out = {}
    for case, (fname, model) in CASES.items():
        alpha, cl, cd = read_table(data_dir / fname)
        small = alpha <= math.radians(20.0)
        for name, m in models_of(model).items():
            mcl, mcd = m.coefficients_array(alpha)
            out[(case, name)] = {
                "cl_all": float(np.sqrt(np.mean((mcl - cl) ** 2))),
                "cd_all": float(np.sqrt(np.mean((mcd - cd) ** 2))),
                "cl_small": float(np.sqrt(np.mean((mcl[small] - cl[small]) ** 2))),
                "cd_small": float(np.sqrt(np.mean((mcd[small] - cd[small]) ** 2))),
            }
    return out


def plot(data_dir: Path, out: Path, max_alpha_deg: float, name: str) -> Path:
    """``out/name``: c_L and c_D of the three models against the tables, α from 0 to ``max_alpha_deg`` [deg]."""
    plt = figures.pyplot()

    fig, ax = plt.subplots(2, 2, figsize=(11, 7.5), sharex=True)
    grid = np.linspace(0.0, math.radians(max_alpha_deg), 1000)
    styles = {"(17) large α": ":", "(19) small α": "--", "(22) blend": "-"}
    for j, (case, (fname, model)) in enumerate(CASES.items()):
        alpha, cl, cd = read_table(data_dir / fname)
        keep = alpha <= math.radians(max_alpha_deg) + 1e-12
        for i, (coef, label) in enumerate(((cl, "c_L"), (cd, "c_D"))):
            a = ax[i, j]
            a.plot(np.degrees(alpha[keep]), coef[keep], "ko", ms=3.5, label="Sheldahl & Klimas")
            for mname, m in models_of(model).items():
                mc = m.coefficients_array(grid)[i]
                a.plot(np.degrees(grid), mc, styles[mname], label=mname)
            a.set_ylabel(f"${label[0]}_{label[2]}$")
            a.set_title(f"NACA 0021, {case}")
            a.grid(alpha=0.3)
            if max_alpha_deg <= 30 and i == 1:
                a.set_ylim(0, 0.6)
            elif max_alpha_deg > 30:  # (19) leaves the axes (|c_L| up to ~20 near 90°)
                a.set_ylim((-1.6, 1.6) if i == 0 else (0.0, 2.6))
        ax[1, j].set_xlabel("α [deg]")
    ax[0, 0].legend(fontsize=8)
    fig.suptitle("Pucci et al. (17), (19), (22) with parameters (23) vs Sheldahl & Klimas")
    return figures.save(fig, out / name)


def main(argv: list[str] | None = None) -> int:
    """Write both figures, print the RMS table; the exit status (0 done, 2 bad arguments)."""
    from tailsitter.scripts import cli

    parser = argparse.ArgumentParser(prog="python -m tailsitter.scripts.plot_aerodynamics", description=__doc__.splitlines()[0], formatter_class=cli.HelpFormatter)

    cli.add_version(parser)
    parser.add_argument("--out", type=Path, default=Path("out/aero"), help="output folder for PNGs")
    parser.add_argument("--data-dir", type=Path, default=DEFAULT_DATA_DIR,
                        help="folder with the airfoil CSVs (default: the tables shipped with the package)")
    args = parser.parse_args(argv)
    for fname, _ in CASES.values():
        if not (args.data_dir / fname).is_file():
            parser.error(f"{args.data_dir / fname} not found (pass --data-dir)")
    paths = [plot(args.data_dir, args.out, 180.0, "aero_full.png"), plot(args.data_dir, args.out, 25.0, "aero_small_alpha.png")]
    print(f"{'case':12s} {'model':14s} {'RMS c_L':>9s} {'RMS c_D':>9s} {'RMS c_L<=20°':>13s} {'RMS c_D<=20°':>13s}")
    for (case, name), e in rms_errors(args.data_dir).items():
        print(f"{case:12s} {name:14s} {e['cl_all']:9.4f} {e['cd_all']:9.4f} {e['cl_small']:13.4f} {e['cd_small']:13.4f}")
    print("wrote", *paths)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
