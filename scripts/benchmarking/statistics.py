"""Benchmark statistics: Wilson intervals (scipy) for rates, Student-t for means, clipped at 0; missing stays so."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from tailsitter.scripts.benchmarking.episodes import METRICS, NON_NEGATIVE_METRICS, RATE_METRICS, task_metrics


def wilson_interval(successes: int, n: int) -> tuple[float, float]:
    """Wilson score 95 % interval of a binomial proportion (scipy's ``binomtest``), inside [0, 1]."""
    if n <= 0:
        return math.nan, math.nan
    from scipy import stats

    ci = stats.binomtest(int(successes), int(n)).proportion_ci(confidence_level=0.95, method="wilson")
    p = successes / n
    # the closed form is off by ~1e-16 at p = 0 and p = 1; the interval must contain p
    return min(max(0.0, float(ci.low)), p), max(min(1.0, float(ci.high)), p)


def t_interval(values) -> tuple[float, float, float, int]:
    """(mean, low, high, n) with a Student-t 95 % interval over the finite values."""
    from scipy import stats

    v = np.asarray([x for x in values if math.isfinite(x)], dtype=np.float64)
    n = len(v)
    if n == 0:
        return math.nan, math.nan, math.nan, 0
    mean = float(v.mean())
    if n == 1:
        return mean, math.nan, math.nan, 1
    half = float(stats.t.ppf(0.975, n - 1) * v.std(ddof=1) / math.sqrt(n))
    return mean, mean - half, mean + half, n


def summarise(episodes: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (task, policy, sweep, value): rates with Wilson, means with t intervals
    (clipped at 0 for :data:`NON_NEGATIVE_METRICS` and the tasks' own metrics, which are magnitudes);
    ``airframe`` and ``units`` of its episodes."""
    groups: dict[tuple, list[dict]] = {}
    for e in episodes:
        groups.setdefault((e["task"], e["policy"], e["sweep"], e["value"]), []).append(e)
    rows = []
    for (task, policy, sweep, value), eps in groups.items():
        row: dict[str, Any] = {"task": task, "policy": policy, "family": str(eps[0].get("family") or ""),
                               "airframe": "+".join(dict.fromkeys(str(e.get("airframe", "")) for e in eps)),
                               "units": "+".join(dict.fromkeys(str(e.get("units", "SI")) for e in eps)),
                               "sweep": sweep, "value": value, "episodes": len(eps)}
        for m in METRICS + tuple(k for k in task_metrics([task]) if any(k in e for e in eps)):
            values = [float(e.get(m, math.nan)) for e in eps]
            if m in RATE_METRICS:
                k = int(sum(values))
                lo, hi = wilson_interval(k, len(eps))
                row.update({m: k / len(eps), f"{m}_lo": lo, f"{m}_hi": hi})
            else:
                mean, lo, hi, n = t_interval(values)
                if (m in NON_NEGATIVE_METRICS or m not in METRICS) and math.isfinite(lo):
                    lo = max(0.0, lo)
                row.update({m: mean, f"{m}_lo": lo, f"{m}_hi": hi, f"{m}_n": n})
        rows.append(row)
    return rows
