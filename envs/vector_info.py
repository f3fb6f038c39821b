"""The vector env's ``info``: Gymnasium's dict of arrays with ``_key`` masks, and its row edits."""

from __future__ import annotations

import numpy as np


def with_masks(values: dict, mask: np.ndarray) -> dict:
    """``values`` plus a ``_key`` mask for every key (Gymnasium's vector info convention); each
    mask is its own row of one array (independent memory, one allocation)."""
    out = dict(values)
    masks = np.empty((len(values), len(mask)), dtype=bool)
    masks[:] = mask
    for key, row in zip(values, masks):
        out["_" + key] = row
    return out


def copy_info(value):
    """A deep copy of an info dict (arrays copied)."""
    if isinstance(value, dict):
        return {k: copy_info(v) for k, v in value.items()}
    return value.copy() if isinstance(value, np.ndarray) else value


def restrict_masks(info: dict, rows: np.ndarray) -> dict:
    """``info`` with every ``_key`` mask (nested too) limited to ``rows`` (same-step ``final_info``)."""
    for key, value in info.items():
        if isinstance(value, dict):
            restrict_masks(value, rows)
        elif key.startswith("_") and isinstance(value, np.ndarray) and value.dtype == bool:
            info[key] = value & rows
    return info


def merge_rows(info: dict, reset_info: dict, ids: np.ndarray) -> None:
    """Rows ``ids`` of ``info`` become those of ``reset_info`` (next-step or same-step autoreset)."""
    for key, value in reset_info.items():
        if key.startswith("_") or key == "reward_terms":
            continue
        if isinstance(value, dict):
            info[key] = value
            info["_" + key] = reset_info["_" + key]
            continue
        info[key][ids] = value[ids]
    for key in info["reward_terms"]:
        if key.startswith("_"):
            info["reward_terms"][key][ids] = False
        else:
            info["reward_terms"][key][ids] = 0.0


def mark_diverged(bad: np.ndarray, obs: np.ndarray, last_obs: np.ndarray, rewards: np.ndarray,
                  terminated: np.ndarray, truncated: np.ndarray, info: dict, penalty: float) -> None:
    """Diverged sub-envs: the last finite observation, NaN physics, the crash penalty."""
    rewards[bad] = -penalty
    obs[bad] = last_obs[bad]
    terminated[bad], truncated[bad] = True, False
    for key in ("tracking_error", "alpha", "airspeed", "lift", "drag"):
        info[key][bad] = np.nan
    info["wind"][bad] = np.nan
    info["crashed"][bad] = info["out_of_envelope"][bad] = info["is_success"][bad] = False
    info["diverged"][bad] = True
    for key, value in info["reward_terms"].items():
        if not key.startswith("_") and key != "crash":
            info["reward_terms"]["_" + key][bad] = False
            value[bad] = 0.0
    info["reward_terms"]["crash"][bad] = -penalty
