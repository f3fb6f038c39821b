"""The task reference the viewers draw and plot, read from the tasks in this one place.

The viewers (Rerun logger, video) know no task: they draw the shapes of
:func:`reference_geometry` and plot the values of :func:`reference_values`. This module is the
only viewer code that reads a task's own attributes (``target``, ``z_ref``, ``reference(t)``,
``path``, ``origin``); a task it does not know has no reference drawn or plotted.

Units: positions in the airframe's length unit (m; normalised for ``pvtol``), speeds in its
speed unit, angles in radians. World frame, flight plane y = 0, as (x, z).

=================  ===========================================  ==============================
task               shapes (per episode)                          values (at time t)
=================  ===========================================  ==============================
hover              point ``target``                              ``theta`` (π/2), ``z``
transition         polyline ``altitude``: z_ref from the start   ``vx``, ``vz``, ``z``
                   to where the reference velocity ends
recovery           –                                             ``theta`` (π/2), ``vx``, ``vz`` (0)
path_following     closed polyline ``path`` (401 points)         –
=================  ===========================================  ==============================
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tailsitter.envs.frames import HOVER_PITCH

Vec2 = tuple[float, float]
PATH_POINTS = 401


@dataclass(frozen=True)
class ReferenceGeometry:
    """Named shapes of one episode's reference, world (x, z) [m].

    ``points``: (name, (x, z)); ``polylines``: (name, array of shape (n, 2)), a closed one
    repeats its first point at the end.
    """

    points: tuple[tuple[str, Vec2], ...] = ()
    polylines: tuple[tuple[str, np.ndarray], ...] = ()


def reference_geometry(task, start: Vec2, control_dt: float) -> ReferenceGeometry:
    """The shapes to draw for the episode that starts at ``start`` (x, z) [m] (call after the
    env's reset; ``control_dt`` [s] is the step of the transition's distance integral)."""
    name = getattr(task, "name", None)
    if name == "hover":
        tx, tz = task.target
        return ReferenceGeometry(points=(("target", (float(tx), float(tz))),))
    if name == "transition":
        # z_ref over the distance the reference velocity covers in the episode
        ts = np.arange(0.0, task.duration + 1e-9, control_dt)
        x_end = start[0] + float(sum(task.reference(float(t))[0] for t in ts) * control_dt)
        line = np.array([[start[0], task.z_ref], [x_end, task.z_ref]], dtype=float)
        return ReferenceGeometry(polylines=(("altitude", line),))
    if name == "path_following":
        s = np.linspace(0.0, task.path.length, PATH_POINTS)
        points = np.asarray(task.path.point(s), dtype=float) + np.asarray(task.origin, dtype=float)
        return ReferenceGeometry(polylines=(("path", points),))
    return ReferenceGeometry()


def reference_values(task, t: float) -> dict[str, float]:
    """Reference of state variables at time ``t`` [s], by the state's name (``theta`` [rad],
    ``vx``, ``vz`` [m/s], ``z`` [m]); the viewers plot each beside that variable. The keys of a
    task do not change with ``t``."""
    name = getattr(task, "name", None)
    if name == "hover":
        return {"theta": HOVER_PITCH, "z": float(task.target[1])}
    if name == "transition":
        vx, vz, _, _ = task.reference(t)
        return {"vx": float(vx), "vz": float(vz), "z": float(task.z_ref)}
    if name == "recovery":
        return {"theta": HOVER_PITCH, "vx": 0.0, "vz": 0.0}
    return {}
