"""Casau's moment command as a surface elevator's deflection: (4) inverted at the current state.

Casau designs the laws with "the aerodynamic torque considered directly as an input, but the
corresponding actuator deflections calculated with (4)". With ``elevator="surface"`` the env's
pitch action is that deflection; :func:`deflection_for_moment` finds it from the compiled
elevator moment (:func:`tailsitter.envs.physics.wrench.elevator_moment`) at the measured state
and the commanded thrust, in calm air (the controller does not know the wind): the deflection in
``[-δ_max, δ_max]`` whose moment is nearest the command, refined linearly between the two
nearest of 81 deflections. When the air cannot give the moment (low thrust and airspeed, or a
stalled tail), it is the deflection that gives the most of it: the authority is the air's.
"""

from __future__ import annotations

import numpy as np

from tailsitter.envs.physics.airframes import Airframe
from tailsitter.envs.physics.wrench import elevator_moment

GRID = 81
"""Deflections tried across [-δ_max, δ_max]."""


def deflection_for_moment(airframe: Airframe, state, thrust: float, moment: float) -> float:
    """The deflection [rad] whose elevator moment [N·m] at ``state`` (x, z, theta, vx, vz, q) and
    ``thrust`` [N] is nearest ``moment`` [N·m]."""
    limit = float(airframe.elevator.max_deflection)
    grid = np.linspace(-limit, limit, GRID)
    moments = elevator_moment(airframe, np.broadcast_to(np.asarray(state, dtype=float), (GRID, 6)), grid,
                              thrust=thrust)
    miss = moments - moment
    crossing = np.flatnonzero(np.sign(miss[:-1]) * np.sign(miss[1:]) <= 0)
    if len(crossing):  # the crossing nearest zero deflection, linear in between
        k = crossing[np.argmin(np.abs(grid[crossing]))]
        a, b = miss[k], miss[k + 1]
        return float(grid[k] if a == b else grid[k] + (grid[k + 1] - grid[k]) * a / (a - b))
    return float(grid[np.argmin(np.abs(miss))])
