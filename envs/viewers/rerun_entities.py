"""The entity tree of a tailsitter Rerun recording: every path the logger writes and what it holds.

Timelines: one per episode, ``episode NNN`` (simulation time since that episode's reset [s]; each
holds its episode only), and ``step`` (a frame counter over the whole recording: the resets and
control steps, all episodes one after the other).

World frame: MuJoCo's, x forward, z up; the flight is in the plane y = 0. Lengths, speeds and
forces are in the airframe's units (SI; normalised for ``pvtol``, see :mod:`.units`).

=================================  ============================================================
``world/aircraft``                 pose (Transform3D), one row per frame
``world/aircraft/geometry/*``      the airframe's MuJoCo geoms (capsule, boxes, cylinder, spheres)
``world/aircraft/framing/*``       invisible points the 3D views track (:class:`.rerun_blueprint.Framing`)
``world/trail/episodeNNN/*``       the path flown in episode NNN: ``chunkNNNN`` line strips, one
                                   per flush, and ``head``, the part since the last flush (cleared
                                   at the next episode's reset)
``world/forces/thrust``            thrust at the propeller, along the nose [force x force scale]
``world/forces/weight``            weight at the centre of mass
``world/forces/lift|drag``         per lifting surface, at its aerodynamic centre
``world/wind``                     wind velocity at the centre of mass [speed x velocity scale]
``world/velocity``                 inertial velocity at the centre of mass
``world/overview/episodeNNN/*``    the whole-flight view of episode NNN: ``path`` (the path flown,
                                   2 UI points wide at any zoom) and ``aircraft/*`` (the aircraft at
                                   intervals, enlarged to be seen over the whole flight; boxes,
                                   capsules, cylinders, ellipsoids); shown in that view only,
                                   logged at the episode's first instant (the whole flight all
                                   through it); ``world/overview/framing``: the invisible points
                                   whose bounding sphere that view orbits (the whole flight)
``world/reference/<name>``         the task's reference shapes (:mod:`.reference_geometry`:
                                   ``target`` point, ``altitude`` line, ``path`` line strip) and
                                   ``velocity``, the reference velocity arrow
``plots/<group>``                  time series (:data:`PLOT_GROUPS`); on the ``step`` timeline a
                                   ``Clear`` at each reset after the first breaks every line
                                   between episodes
``controller/mode``                the controller's mode by name (StateChange; an empty state at
                                   each episode end)
``events``                         episode starts and ends (outcome, return); ``events/mode``:
                                   mode switches; every line starts with its episode number
=================================  ============================================================
"""

from __future__ import annotations

WORLD = "world"
AIRCRAFT = "world/aircraft"
GEOMETRY = "world/aircraft/geometry"
FRAMING = "world/aircraft/framing"
TRAIL = "world/trail"
OVERVIEW = "world/overview"
FORCES = "world/forces"
REFERENCE = "world/reference"
PLOTS = "plots"
MODE = "controller/mode"
EVENTS = "events"
MODE_EVENTS = "events/mode"

ARROW_ENTITIES = {
    "thrust": f"{FORCES}/thrust",
    "weight": f"{FORCES}/weight",
    "lift": f"{FORCES}/lift",
    "drag": f"{FORCES}/drag",
    "wind": f"{WORLD}/wind",
    "velocity": f"{WORLD}/velocity",
    "reference": f"{REFERENCE}/velocity",
}
"""Entity of each kind of :func:`.flight_scene.flight_vectors` arrow."""

PLOT_GROUPS = ("angles_deg", "speed", "altitude", "thrust", "torque", "aero", "wind", "reward", "tracking_error")
"""The ``plots/*`` time series, in the blueprint's order."""
