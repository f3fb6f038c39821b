"""The benchmark's tables: ``benchmark.md``, ``summary.csv``, ``episodes.csv`` (as episodes end), unit labels."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

from tailsitter.scripts import cli
from tailsitter.scripts.benchmarking.conditions import SWEEP_LABELS
from tailsitter.scripts.benchmarking.episodes import TIMING_METRICS, episode_fields, task_metrics
from tailsitter.scripts.benchmarking.policies import TASK_IDS

TABLE_COLUMNS = (
    # (metric, header, unit kind (cli.UNIT_LABELS) or a fixed unit, format)
    ("success", "success", None, "{:.0%}"),
    ("failure", "failure", None, "{:.0%}"),
    ("time_to_success", "t success", "time", "{:.2f}"),
    ("altitude_lost", "alt. lost", "length", "{:.2f}"),
    ("tracking_rms", "track RMS", None, "{:.3g}"),
    ("tracking_max", "track max", None, "{:.3g}"),
    ("thrust_rms", "T RMS", "force", "{:.3g}"),
    ("torque_rms", "τ RMS", "torque", "{:.3g}"),
    ("thrust_integral", "∫|T|dt", "impulse", "{:.4g}"),
    ("torque_integral", "∫|τ|dt", "torque_impulse", "{:.3g}"),
    ("compute_ms", "compute", "=ms", "{:.3f}"),  # wall clock: milliseconds on any airframe
)


def tracking(task: str) -> tuple[str, str]:
    """What ``info["tracking_error"]`` measures on ``task`` and its quantity (the task's own ``tracking``)."""
    from tailsitter.envs.tasks import task_class

    facts = task_class(task).tracking
    return facts.label, facts.quantity


def task_units(rows: list[dict], task: str) -> str:
    """The unit system of a task's rows: ``"SI"``, ``"normalised"`` or ``"SI+normalised"``."""
    systems = dict.fromkeys(u for r in rows if r["task"] == task for u in str(r.get("units", "SI")).split("+"))
    return "+".join(systems) or "SI"


def unit_label(kind: str | None, units: str) -> str:
    """``" [m]"``, ``" [norm.]"``, ``" [m or norm.]"``... for a unit kind in a unit system; ``""`` for none."""
    if kind is None:
        return ""
    if kind.startswith("="):
        return f" [{kind[1:]}]"
    labels = list(dict.fromkeys(cli.UNIT_LABELS[u][kind] for u in units.split("+")))
    return f" [{' or '.join(labels)}]"


def task_columns(task: str) -> tuple[tuple[str, str, str, str], ...]:
    """The table columns of a task's own metrics (:func:`.episodes.task_metrics`), after the common ones."""
    return tuple((key, label, quantity, "{:.3g}") for key, (label, quantity) in task_metrics([task]).items())


def column_labels(task: str, units: str) -> dict[str, str]:
    """Metric -> header with its unit, for one task in one unit system."""
    labels = {key: header + unit_label(kind, units) for key, header, kind, _ in TABLE_COLUMNS + task_columns(task)}
    what, kind = tracking(task)
    labels["tracking_rms"] = f"tracking RMS, {what}{unit_label(kind, units)}"
    labels["tracking_max"] = f"tracking max, {what}{unit_label(kind, units)}"
    return labels


def _cell(row: dict, key: str, fmt: str, n_key: str = "episodes") -> str:
    """``value [low, high]`` (``(n=...)`` when defined in fewer episodes than the row's); no
    interval for wall-clock metrics (the aircraft of a batch share one timing: not independent
    samples) nor where it would print as the value itself."""
    value = row.get(key, math.nan)
    if not (isinstance(value, float) and math.isfinite(value)):
        return "–"
    text = fmt.format(value)
    lo, hi = row.get(f"{key}_lo", math.nan), row.get(f"{key}_hi", math.nan)
    if key not in TIMING_METRICS and math.isfinite(lo) and math.isfinite(hi):
        bounds = (fmt.format(lo), fmt.format(hi))
        if bounds != (text, text):
            text += f" [{bounds[0]}, {bounds[1]}]"
    n = row.get(f"{key}_n")
    if n is not None and n != row.get(n_key):
        text += f" (n={n})"
    return text


def _percent(row: dict, key: str = "success") -> str:
    """``90 % [60, 98]``: a rate and its interval in percent."""
    value = row.get(key, math.nan)
    if not math.isfinite(value):
        return "–"
    lo, hi = row.get(f"{key}_lo", math.nan), row.get(f"{key}_hi", math.nan)
    text = f"{100 * value:.0f} %"
    if math.isfinite(lo) and math.isfinite(hi):
        text += f" [{100 * lo:.0f}, {100 * hi:.0f}]"
    return text


def markdown_table(rows: list[dict], notes: list[str], episodes: int, seed: int, seed_rows: list[dict] | None = None,
                   sweep_episodes: int | None = None) -> str:
    """``benchmark.md``: a table per task (nominal conditions), the results over training seeds,
    the sweeps' success rates and altitude lost (with n), notes."""
    k = sweep_episodes or episodes
    lines = [
        "# Benchmark",
        "",
        f"{episodes} episodes per task and policy, evaluation seeds {seed}..{seed + episodes - 1}"
        + (f" (sweeps: {k} per point, seeds {seed}..{seed + k - 1})" if any(r["sweep"] != "nominal" for r in rows) else "")
        + " (same initial states, wind and sensor noise for every policy). Rates: Wilson 95 % interval; means: "
        "Student-t 95 % interval over the episodes where the metric is defined (n given when fewer than all; – when "
        "none), clipped at 0 for metrics that cannot be negative. "
        "Tracking error is the task's `info['tracking_error']`: "
        + ", ".join(f"{task}: {tracking(task)[0]}" for task in dict.fromkeys(r["task"] for r in rows))
        + ". Compute time is wall clock on a shared "
        "machine, per action (a batched predict's time divided by the aircraft it served, torch on one thread; "
        "no interval: the aircraft of a batch share their timings). "
        "Units: SI; the `pvtol` airframe is Hauser's normalised PVTOL (m = 1, I = 1, g = 1, "
        "dimensionless time), its quantities are in normalised units (norm.).",
        "",
    ]
    nominal = [r for r in rows if r["sweep"] == "nominal"]
    for task in dict.fromkeys(r["task"] for r in nominal):
        units = task_units(nominal, task)
        labels = column_labels(task, units)
        heading = f"## {task} ({TASK_IDS[task]})"
        if "normalised" in units:
            heading += ", normalised units (pvtol: m = 1, I = 1, g = 1, dimensionless time)"
        lines += [heading, ""]
        columns = TABLE_COLUMNS + task_columns(task)
        lines.append("| policy | " + " | ".join(labels[k] for k, _, _, _ in columns) + " |")
        lines.append("|---|" + "---|" * len(columns))
        for r in (r for r in nominal if r["task"] == task):
            lines.append(f"| {r['policy']} | " + " | ".join(_cell(r, k, f) for k, _, _, f in columns) + " |")
        lines.append("")
    if seed_rows:
        lines += seed_table(seed_rows)
    sweeps = [r for r in rows if r["sweep"] != "nominal"]
    if sweeps:
        lines += ["## Robustness sweeps", "",
                  "Success rate (Wilson 95 % interval) and altitude lost (mean, Student-t 95 % interval) at each "
                  "sweep point; n episodes per point.", ""]
        for (task, sweep) in dict.fromkeys((r["task"], r["sweep"]) for r in sweeps):
            sel = [r for r in sweeps if r["task"] == task and r["sweep"] == sweep]
            values = sorted(dict.fromkeys(r["value"] for r in sel))
            counts = sorted({int(r["episodes"]) for r in sel})
            n_text = f"n = {counts[0]} per point" if len(counts) == 1 else f"n = {counts[0]}–{counts[-1]} per point"
            header = "| policy | " + " | ".join(f"{v:g}" for v in values) + " |"
            for title, cell in (("success", lambda r: _percent(r) + ("" if len(counts) == 1 else f" (n={r['episodes']})")),
                                ("altitude lost" + unit_label("length", task_units(sel, task)),
                                 lambda r: _cell(r, "altitude_lost", "{:.2f}"))):
                lines += [f"### {task}: {SWEEP_LABELS[sweep]}: {title} ({n_text})", "", header,
                          "|---|" + "---|" * len(values)]
                for policy in dict.fromkeys(r["policy"] for r in sel):
                    by_value = {r["value"]: r for r in sel if r["policy"] == policy}
                    lines.append(f"| {policy} | " + " | ".join(
                        cell(by_value[v]) if v in by_value else "–" for v in values) + " |")
                lines.append("")
    if notes:
        lines += ["## Notes", ""] + [f"- {n}" for n in notes] + [""]
    return "\n".join(lines)


def seed_table(seed_rows: list[dict]) -> list[str]:
    """The results over training seeds (:func:`.seeds.aggregate_runs`), nominal conditions first."""
    lines = ["## Over training seeds", "",
             "Each config's runs (one agent per training seed) on the same evaluation episodes: success over all "
             "runs and episodes, the IQM (interquartile mean) of the continuous metrics, each with a 95 % bootstrap "
             "interval over runs and episodes (runs resampled as units, as rliable's stratified bootstrap does for "
             "one task, and the episodes resampled alike for all; Agarwal et al. 2021), and each run's own "
             "success rate.", "",
             "| task | config | condition | runs (training seeds) | episodes per run | success | each run's success "
             "| tracking RMS, IQM | settling time, IQM [s] | altitude lost, IQM |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    ordered = sorted(seed_rows, key=lambda r: (r["task"], r["family"], r["sweep"] != "nominal", r["sweep"], r["value"]))
    for r in ordered:
        condition = "nominal" if r["sweep"] == "nominal" else f"{r['sweep']} {r['value']:g}"
        each = " / ".join(f"{100 * float(v):.0f} %" for v in str(r["success_runs"]).split())
        lines.append(f"| {r['task']} | {r['family']} | {condition} | {r['runs']} ({r['training_seeds']}) | "
                     f"{r['episodes_per_run']} | {_percent(r)} | {each} | "
                     + " | ".join(_iqm_cell(r, m) for m in ("tracking_rms", "settling_time", "altitude_lost")) + " |")
    return lines + [""]


def _iqm_cell(row: dict, metric: str) -> str:
    value = row.get(f"{metric}_iqm", math.nan)
    if not (isinstance(value, float) and math.isfinite(value)):
        return "–"
    lo, hi = row.get(f"{metric}_iqm_lo", math.nan), row.get(f"{metric}_iqm_hi", math.nan)
    text = f"{value:.3g}"
    if math.isfinite(lo) and math.isfinite(hi):
        text += f" [{lo:.3g}, {hi:.3g}]"
    n, total = row.get(f"{metric}_n"), int(row["runs"]) * int(row["episodes_per_run"])
    return text + (f" (n={n})" if n is not None and n != total else "")


def write_csv(path: Path, rows: list[dict], fields=None) -> None:
    """``rows`` as CSV (columns: ``fields``, or every key in order of appearance), written under a
    temporary name and renamed when complete."""
    from tailsitter.envs.viewers.output_files import write_atomically

    keys = list(fields) if fields is not None else list(dict.fromkeys(k for r in rows for k in r))

    def write(tmp: Path) -> None:
        with tmp.open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=keys)
            writer.writeheader()
            writer.writerows(rows)

    write_atomically(path, write)


class EpisodeLog:
    """``episodes.csv``, one row appended and flushed to disk as each episode ends, under its
    temporary name (:attr:`writing`, ``episodes.incomplete-<pid>.csv``) until :meth:`close` gives it
    its final name; a killed run leaves the rows flown under the temporary name."""

    def __init__(self, path: Path):
        from tailsitter.envs.viewers.output_files import OutputFile

        self.path = Path(path)
        self._output = OutputFile(self.path)
        self.writing = self._output.temporary
        self._file = self.writing.open("w", newline="")
        self.fields = episode_fields()
        self._writer = csv.DictWriter(self._file, fieldnames=self.fields)
        self._writer.writeheader()
        self._file.flush()
        self.rows = 0

    def write(self, record: dict[str, Any]) -> None:
        self._writer.writerow({k: record.get(k, "") for k in self.fields})
        self._file.flush()
        self.rows += 1

    def close(self) -> None:
        if not self._file.closed:
            self._file.close()
            self._output.commit()
