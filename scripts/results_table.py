"""The README's results table, from a benchmark's ``summary.csv``.

One row per (task, policy) flown at the nominal condition: success with its Wilson 95 % interval,
the task's tracking error (RMS over the episode, mean over the episodes), settling time and
altitude lost (means), and for every sweep in the file the lowest success rate over its points
(with the point where it falls). Agents are labelled with their training budget and wall time when
their ``meta.json`` is found (shipped agents by name, or a folder). With a ``seeds.csv`` beside the
summary (a benchmark of agents trained with several seeds), each config's runs are one row: its
success over all runs and episodes with the bootstrap interval over runs and episodes, each run's
own rate, and the IQMs (:mod:`tailsitter.scripts.benchmarking.seeds`), in place of a row per run.

    python -m tailsitter.scripts.results_table results/benchmark [--out table.md]
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

from tailsitter.scripts import cli

SWEEP_UNITS = {"wind": "gust {:g} m/s", "mass": "mass ×{:g}", "aero": "aero ×{:g}", "noise": "noise ×{:g}"}


def read_summary(path: Path) -> list[dict]:
    """The rows of a benchmark's ``summary.csv`` (numbers as floats, empty cells as None)."""
    with Path(path).open(newline="") as f:
        rows = list(csv.DictReader(f))
    for row in rows:
        for key, value in row.items():
            if key in ("task", "policy", "family", "airframe", "units", "sweep", "training_seeds", "seeds",
                       "success_runs"):
                continue
            row[key] = float(value) if value not in ("", None) else None
    return rows


def agent_label(policy: str) -> str:
    """``policy`` with its algorithm, budget and training wall time when it is an agent."""
    try:
        from tailsitter.controllers.sb3_policy import agent_directory

        meta = json.loads((agent_directory(policy) / "meta.json").read_text())
    except (ValueError, OSError, json.JSONDecodeError):
        return policy
    steps = meta.get("timesteps") or meta.get("total_timesteps")
    wall = meta.get("run_wall_time_s", meta.get("wall_time_s"))
    parts = [meta.get("algo", "").upper()]
    if steps:
        parts.append(f"{steps / 1e6:.2g} M steps")
    if wall:
        parts.append(f"{wall / 60:.1f} min")
    return f"{policy} ({', '.join(p for p in parts if p)})"


def _percent(row: dict) -> str:
    return f"{row['success']:.0%} [{row['success_lo']:.0%}, {row['success_hi']:.0%}]"


def _tracking(row: dict) -> tuple[str, str]:
    """The label and unit of a row's tracking error: the task's own ``tracking``, in the row's
    units (SI or normalised); a task not registered in this process gets a generic label."""
    from tailsitter.envs.tasks import task_class

    try:
        facts = task_class(row["task"]).tracking
    except ValueError:
        return "tracking error", ""
    systems = str(row.get("units") or "SI").split("+")
    return facts.label, " or ".join(dict.fromkeys(cli.UNIT_LABELS[u].get(facts.quantity, "") for u in systems))


def _number(row: dict, key: str, unit: str = "", digits: str = "{:.3g}") -> str:
    value = row.get(key)
    return "–" if value is None or value != value else digits.format(value) + (f" {unit}" if unit else "")


def _worst(points: list[dict], sweep: str) -> str:
    if not points:
        return "–"
    worst = min(points, key=lambda r: (r["success"], r["value"]))
    return f"{worst['success']:.0%} ({SWEEP_UNITS[sweep].format(worst['value'])})"


def results_table(rows: list[dict], seed_rows: list[dict] | None = None) -> str:
    """The Markdown table (see the module docstring); ``seed_rows``: a ``seeds.csv``'s rows."""
    seed_rows = seed_rows or []
    sweeps = list(dict.fromkeys(r["sweep"] for r in rows if r["sweep"] != "nominal"))
    header = (["task", "policy", "airframe", "success (95 % CI)", "tracking RMS", "settling time", "altitude lost"]
              + [f"{s} sweep: lowest success" for s in sweeps])
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    families = {r["family"] for r in seed_rows}
    done: set[tuple[str, str]] = set()
    for row in rows:
        if row["sweep"] != "nominal":
            continue
        what, unit = _tracking(row)
        family = row.get("family") or ""
        if family in families and row["policy"] != family:  # one row for the config's runs
            if (row["task"], family) in done:
                continue
            done.add((row["task"], family))
            agg = next(r for r in seed_rows if r["task"] == row["task"] and r["family"] == family
                       and r["sweep"] == "nominal")
            each = " / ".join(f"{float(v):.0%}" for v in str(agg["success_runs"]).split())
            cells = [row["task"], f"{family}: {agg['runs']:.0f} training seeds ({each})", row["airframe"],
                     f"{_percent(agg)} of {agg['runs']:.0f} × {agg['episodes_per_run']:.0f}",
                     _number(agg, "tracking_rms_iqm", unit) + " IQM", _number(agg, "settling_time_iqm", "s") + " IQM",
                     _number(agg, "altitude_lost_iqm", "m", "{:.2f}") + " IQM"]
            for sweep in sweeps:
                cells.append(_worst([r for r in seed_rows if r["task"] == row["task"] and r["family"] == family
                                     and r["sweep"] == sweep], sweep))
            lines.append("| " + " | ".join(cells) + " |")
            continue
        rms = "–" if row.get("tracking_rms") is None else f"{row['tracking_rms']:.3g} {unit} ({what})"
        cells = [row["task"], agent_label(row["policy"]), row["airframe"], f"{_percent(row)} of {row['episodes']:.0f}",
                 rms, _number(row, "settling_time", "s"), _number(row, "altitude_lost", "m", "{:.2f}")]
        for sweep in sweeps:
            cells.append(_worst([r for r in rows if r["task"] == row["task"] and r["policy"] == row["policy"]
                                 and r["sweep"] == sweep], sweep))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m tailsitter.scripts.results_table", description=__doc__.split("\n\n")[0],
                                formatter_class=cli.HelpFormatter)
    p.add_argument("results", help="a benchmark's --out folder (with summary.csv) or the summary.csv itself")
    p.add_argument("--out", help="also write the table to this file (default: print only)")
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    path = Path(args.results)
    path = path / "summary.csv" if path.is_dir() else path
    if not path.is_file():
        parser.error(f"{path}: no such file (expected a benchmark's summary.csv or its folder)")
    try:
        rows = read_summary(path)
        if not rows or "success" not in rows[0]:
            raise KeyError("success")
    except (KeyError, ValueError) as error:
        parser.error(f"{path}: not a benchmark summary ({error})")
    seeds = path.with_name("seeds.csv")
    table = results_table(rows, read_summary(seeds) if seeds.is_file() else None)
    print(table, end="")
    if args.out:
        from tailsitter.envs.viewers.output_files import write_text_atomically

        write_text_atomically(args.out, table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
