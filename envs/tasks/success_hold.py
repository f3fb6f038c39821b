"""Success that must be held: a task's goal counts as achieved only once it has held for a stated time.

A task with a ``success_hold`` [s] option keeps in its episode memory ``settling_time``: the
instant [s] from which its goal (the instantaneous condition: near the point, level at the target
speed, on the path...) has held without a break, NaN while it does not hold. ``is_success`` is the
goal held for at least ``success_hold``; at the end of an episode ``settling_time`` is the time the
aircraft settled for good (NaN when it was not settled at the end), which the benchmark reports
(the tasks list it in their :attr:`~tailsitter.envs.tasks.Task.metrics`).

Written once with ``xp`` (floats for one aircraft, arrays for many), like the tasks.
"""

from __future__ import annotations

import math

SETTLING_KEY = "settling_time"
"""The episode-memory entry: the instant the goal began to hold without a break [s] (NaN: not holding)."""
SETTLING_METRIC = {SETTLING_KEY: ("settling time (goal held from then to the end)", "time")}
"""A task's :attr:`~tailsitter.envs.tasks.Task.metrics` entry for it."""
HOLD_TOLERANCE = 1e-9
"""Slack [s] on the held time: the control steps' clock is a sum of floats."""


def start_hold(xp, s) -> dict:
    """The memory at an episode's start: not settled (the goal is judged from the first step on)."""
    return {SETTLING_KEY: 0.0 * s.x + math.nan}


def update_hold(xp, t, goal, ep: dict) -> dict:
    """``settling_time`` after a step at time ``t`` [s] where the goal is ``goal`` (bool or bool array)."""
    since = ep[SETTLING_KEY]
    return {SETTLING_KEY: xp.where(goal, xp.where(xp.isnan(since), t, since), math.nan)}


def held(xp, t, goal, ep: dict, hold: float):
    """The goal holds now and has held for at least ``hold`` [s] (``hold = 0``: the goal now)."""
    return goal & (t - ep[SETTLING_KEY] >= hold - HOLD_TOLERANCE)


def check_hold(config) -> None:
    """``config.success_hold`` is a number of seconds >= 0 (``ValueError`` naming the config otherwise;
    its type is checked with the config's other fields)."""
    hold = config.success_hold
    if not (math.isfinite(hold) and hold >= 0):
        raise ValueError(f"{type(config).__name__}.success_hold must be a number of seconds >= 0, got {hold!r}")
