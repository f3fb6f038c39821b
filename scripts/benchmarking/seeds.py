"""Results over training seeds: the runs of one agent config, aggregated with interval estimates.

One config (``hover_ppo``) trained with several seeds gives several agents (``runs``); the
benchmark flies each of them on the same evaluation seeds, so its episodes form a score matrix
``S[r, e]`` (run ``r``, evaluation episode ``e``). Following Agarwal et al. (2021), "Deep RL at the
edge of the statistical precipice" (the ``rliable`` library, whose estimators these are; rliable
itself is not used, see ``pyproject.toml``):

- point estimates over all runs and episodes: the mean for success (a rate), the interquartile
  mean (IQM: the mean of the middle 50 %, ``scipy.stats.trim_mean(x, 0.25)``) for the continuous
  metrics (tracking RMS, settling time, altitude lost), over the episodes where each is defined;
- 95 % intervals by a bootstrap over runs and episodes (percentile method, :data:`BOOTSTRAP_REPS`
  resamples, seeded): the runs are resampled with replacement as whole units (rliable's stratified
  bootstrap, whose strata are tasks: here one task at a time, so it resamples the runs), and the
  evaluation episodes are resampled with replacement too, the same ones for every run drawn (all
  runs fly the same seeds); the interval thus holds both how much the training seed changes the
  result and the episodes' own spread. With 3 runs it is wide, and honestly so;
- each run's own success rate beside them (``success_runs``), so that a seed that failed is seen.

A run is an agent whose ``meta.json`` names its config (``family``) and training seed (``seed``)
(written by ``python -m tailsitter.scripts.train_seeds``); two policies of one family and training
seed (the shipped agent is one of its config's runs) count once.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

BOOTSTRAP_REPS = 2000
BOOTSTRAP_SEED = 0
CONFIDENCE = 0.95
IQM_METRICS = ("tracking_rms", "settling_time", "altitude_lost", "time_to_success")
"""Continuous metrics aggregated by their IQM (over the episodes where they are defined)."""


def iqm(values) -> float:
    """Interquartile mean of the finite values (NaN if none): ``scipy.stats.trim_mean(x, 0.25)``."""
    from scipy import stats

    v = np.asarray(values, dtype=np.float64).ravel()
    v = v[np.isfinite(v)]
    return float(stats.trim_mean(v, 0.25)) if len(v) else math.nan


def _mean(values) -> float:
    v = np.asarray(values, dtype=np.float64).ravel()
    v = v[np.isfinite(v)]
    return float(v.mean()) if len(v) else math.nan


def stratified_bootstrap(scores: np.ndarray, statistic, reps: int = BOOTSTRAP_REPS, seed: int = BOOTSTRAP_SEED,
                         confidence: float = CONFIDENCE) -> tuple[float, float, float]:
    """(point estimate, low, high) of ``statistic`` over ``scores`` ``(runs, episodes)``: runs
    resampled as whole units and episodes resampled jointly for all runs (see the module
    docstring); percentile interval. One run and one episode: no interval (NaN bounds)."""
    s = np.asarray(scores, dtype=np.float64)
    if s.ndim != 2 or s.size == 0:
        raise ValueError(f"scores must be a non-empty (runs, episodes) matrix, got shape {s.shape}")
    point = statistic(s)
    runs, episodes = s.shape
    if runs * episodes < 2:
        return point, math.nan, math.nan
    rng = np.random.default_rng(seed)
    rows = rng.integers(0, runs, size=(reps, runs, 1))
    columns = rng.integers(0, episodes, size=(reps, 1, episodes))
    samples = s[rows, columns]  # (reps, runs, episodes)
    if statistic is _mean and np.isfinite(s).all():
        values = samples.reshape(reps, -1).mean(axis=1)
    else:
        values = np.array([statistic(sample) for sample in samples])
    values = values[np.isfinite(values)]
    if not len(values):
        return point, math.nan, math.nan
    alpha = 100.0 * (1.0 - confidence) / 2.0
    low, high = np.percentile(values, [alpha, 100.0 - alpha])
    return point, float(low), float(high)


def score_matrix(records: list[dict[str, Any]], metric: str) -> tuple[np.ndarray, list[int]]:
    """``(runs, episodes)`` of ``metric`` from the records of one family's runs (keyed by their
    ``training_seed``), over the evaluation seeds every run flew (an interrupted run's missing
    episodes drop those seeds from all); the runs' training seeds, in order."""
    by_run: dict[int, dict[int, float]] = {}
    for r in records:
        by_run.setdefault(int(r["training_seed"]), {})[int(r["seed"])] = float(r.get(metric, math.nan))
    runs = sorted(by_run)
    common = sorted(set.intersection(*(set(v) for v in by_run.values()))) if by_run else []
    return np.array([[by_run[k][e] for e in common] for k in runs], dtype=np.float64).reshape(len(runs), len(common)), runs


def aggregate_runs(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (task, family, sweep, value) of the records that belong to a family (with
    ``family`` and ``training_seed``): runs, episodes per run, success (mean) and the IQM of
    :data:`IQM_METRICS`, each with its bootstrap 95 % interval, and each run's success."""
    groups: dict[tuple, dict[tuple[int, int], dict]] = {}
    for r in records:
        family = r.get("family") or ""
        if not family:
            continue
        key = (r["task"], family, r["sweep"], r["value"])
        groups.setdefault(key, {}).setdefault((int(r["training_seed"]), int(r["seed"])), r)  # one per run and seed
    rows = []
    for (task, family, sweep, value), unique in groups.items():
        recs = list(unique.values())
        success, runs = score_matrix(recs, "success")
        row: dict[str, Any] = {"task": task, "family": family, "sweep": sweep, "value": value,
                               "runs": len(runs), "training_seeds": " ".join(str(k) for k in runs),
                               "episodes_per_run": success.shape[1],
                               "seeds": (f"{min(int(r['seed']) for r in recs)}.."
                                         f"{max(int(r['seed']) for r in recs)}")}
        point, lo, hi = stratified_bootstrap(success, _mean)
        row.update(success=point, success_lo=lo, success_hi=hi)
        row["success_runs"] = " ".join(f"{v:.3f}" for v in success.mean(axis=1))
        for metric in IQM_METRICS:
            if not any(metric in r for r in recs):
                continue
            scores, _ = score_matrix(recs, metric)
            point, lo, hi = stratified_bootstrap(scores, iqm)
            row.update({f"{metric}_iqm": point, f"{metric}_iqm_lo": lo, f"{metric}_iqm_hi": hi,
                        f"{metric}_n": int(np.isfinite(scores).sum())})
        rows.append(row)
    return rows


def intervals_separate(a: dict[str, Any], b: dict[str, Any], key: str = "success") -> bool:
    """Whether two rows' 95 % intervals of ``key`` do not overlap (the only robustness claims the
    documentation states)."""
    lo_a, hi_a, lo_b, hi_b = (float(x.get(f"{key}_{s}", math.nan)) for x in (a, b) for s in ("lo", "hi"))
    if not all(math.isfinite(v) for v in (lo_a, hi_a, lo_b, hi_b)):
        return False
    return hi_a < lo_b or hi_b < lo_a
