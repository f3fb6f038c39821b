"""What a task asks the viewers to draw: named points and polylines in the flight plane.

Positions are world (x, z) in the airframe's length unit (m; normalised for ``pvtol``), flight
plane y = 0. The viewers draw whatever a task's
:meth:`~tailsitter.envs.tasks.base.Task.reference_geometry` returns and plot its
:meth:`~tailsitter.envs.tasks.base.Task.reference_values`; they know no task.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

Vec2 = tuple[float, float]

PATH_POINTS = 401
"""Points of a drawn closed path."""


@dataclass(frozen=True)
class ReferenceGeometry:
    """Named shapes of one episode's reference, world (x, z).

    ``points``: (name, (x, z)); ``polylines``: (name, array of shape (n, 2)); a closed one
    repeats its first point at the end.
    """

    points: tuple[tuple[str, Vec2], ...] = ()
    polylines: tuple[tuple[str, np.ndarray], ...] = ()
