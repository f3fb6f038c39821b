"""The default layout of a tailsitter Rerun recording: two 3D views framed on the aircraft, the
event log, the controller's mode by name, and the time-series plots titled with their units.

Framing: a 3D view that tracks an entity orbits it at 1.5 times the radius of that entity's
bounding sphere (Rerun's rule, :data:`RERUN_ORBIT_FACTOR`); the aircraft's own bounding sphere
is so small that the eye ends up inside the wing, and without tracking the default eye frames
the whole scene, where a metre-sized aircraft over a long trail is a speck. So each view tracks
an invisible pair of points that rides with the aircraft (``world/aircraft/framing/*``, from
:meth:`Framing.archetypes`) whose bounding sphere gives the wanted distance, and opens with an
explicit eye direction: the ``chase`` view looks from the video's chase camera direction
(:class:`.render.ChaseCamera` azimuth and elevation) at :data:`CHASE_RADII` aircraft radii, the
``side-on`` view along +y at :data:`SIDE_RADII` radii, x to the right and z up, the flight plane
as in the paper figures. A third tab, ``whole flight``, frames the whole flight (Rerun's default
eye): the path flown, drawn 2 points wide at any zoom, and the aircraft at intervals, enlarged
(``world/overview``); the close-up views leave those out.

Plots: each one quantity in one unit (the tracking error's from the task's
:class:`~tailsitter.envs.tasks.base.Tracking`), against the episode's time; the time axis opens
on [-:data:`LEGEND_MARGIN` T, T] for an episode of T seconds, so the legend (top left) sits left
of t = 0, where there is no data, and hides none.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

from tailsitter.envs.viewers.rerun_entities import EVENTS, FRAMING, MODE, OVERVIEW, PLOT_GROUPS, PLOTS, REFERENCE, WORLD
from tailsitter.envs.units import UnitLabels

RERUN_ORBIT_FACTOR = 1.5
"""Rerun's orbit radius of a tracked entity over its bounding-sphere radius (re_view_spatial)."""
CHASE_RADII = 4.0
"""Chase eye distance in aircraft radii (closer than the video's 8: the views are smaller)."""
SIDE_RADII = 6.0
"""Side-on eye distance in aircraft radii: the aircraft with its force and velocity arrows."""
WHOLE_FLIGHT_MARGIN = 0.85
"""The whole-flight view's framing sphere (:func:`whole_flight_framing`) over the flight's
half-extent; Rerun orbits it at :data:`RERUN_ORBIT_FACTOR` times that: the demo's 297 m flight
spans about 80 % of the view's width in the web viewer (1.3: 53 %)."""
WHOLE_FLIGHT_FRAMING = f"{OVERVIEW}/framing"
"""The invisible points the whole-flight view tracks: their bounding sphere spans the flight."""
LEGEND_MARGIN = 0.8
"""The plots' time axis starts this fraction of the episode's duration before t = 0: room for
the legend (~45 % of a plot's width) where no data is."""


@dataclass(frozen=True)
class Framing:
    """Eye offsets (eye position minus the aircraft's centre of mass, world (x, y, z) [m]) of the
    chase and side-on views."""

    chase_offset: tuple[float, float, float]
    side_offset: tuple[float, float, float]

    @classmethod
    def for_aircraft(cls, aircraft_radius: float, chase) -> Framing:
        """From the aircraft's radius [m] and a :class:`.render.ChaseCamera` (its direction, and its
        distance when it has one)."""
        distance = chase.distance if chase.distance is not None else CHASE_RADII * aircraft_radius
        side = (0.0, -SIDE_RADII * aircraft_radius, 0.0)
        return cls(chase_offset=tuple(chase.eye_offset(distance)), side_offset=side)

    def archetypes(self) -> list[tuple[str, object]]:
        """The invisible framing entities (static, children of the aircraft): two points on the
        body y axis (the pitch axis, so the bounding sphere does not change with pitch) at
        ± eye distance / :data:`RERUN_ORBIT_FACTOR`, of zero radius."""
        import rerun as rr

        out = []
        for name, offset in (("chase", self.chase_offset), ("side", self.side_offset)):
            r = math.sqrt(sum(v * v for v in offset)) / RERUN_ORBIT_FACTOR
            out.append((f"{FRAMING}/{name}", rr.Points3D([[0.0, -r, 0.0], [0.0, r, 0.0]], radii=[0.0],
                                                          colors=[[0, 0, 0, 0]])))
        return out


def whole_flight_framing(points, pad: float = 0.0):
    """The whole-flight view's framing entity for a flight through ``points`` ((x, z) [m]):
    two invisible points at (x_c, ±r, z_c), the centre of the flight's box and r =
    :data:`WHOLE_FLIGHT_MARGIN` · (its half-diagonal + ``pad`` [m], e.g. the enlarged aircraft's
    radius), whose bounding sphere the view orbits at :data:`RERUN_ORBIT_FACTOR` · r, side-on."""
    import rerun as rr

    xs, zs = [p[0] for p in points], [p[1] for p in points]
    cx, cz = (min(xs) + max(xs)) / 2, (min(zs) + max(zs)) / 2
    half = math.hypot(max(xs) - min(xs), max(zs) - min(zs)) / 2 + pad
    r = WHOLE_FLIGHT_MARGIN * max(half, 1e-3)
    return rr.Points3D([[cx, -r, cz], [cx, r, cz]], radii=[0.0], colors=[[0, 0, 0, 0]])


def plot_titles(units: UnitLabels, tracking_title: str | None = None) -> dict[str, str]:
    """Title of each plot group, with the airframe's units; ``tracking_title``: the task's
    tracking error with its unit (``"velocity error [m/s]"``)."""
    u = units
    return {
        "angles_deg": "angles [deg]",
        "speed": f"speed [{u.speed}]",
        "altitude": f"altitude [{u.length}]",
        "thrust": f"thrust [{u.force}]",
        "torque": f"pitch torque [{u.torque}]",
        "aero": f"lift / drag [{u.force}]",
        "wind": f"wind [{u.speed}]",
        "reward": "reward (total and terms)",
        "tracking_error": tracking_title or ("tracking error [norm.]" if u.normalised else "tracking error"),
    }


def grid_spacing(aircraft_radius: float) -> float:
    """Line-grid spacing: the power of ten at or above the aircraft's diameter [m]."""
    return 10.0 ** math.ceil(math.log10(max(2.0 * aircraft_radius, 1e-3)))


def tracking_eye(look_at: tuple[float, float, float], offset: Iterable[float], entity: str):
    """An orbital eye at ``look_at + offset`` [m] looking at ``look_at``, z up, following ``entity``."""
    import rerun.blueprint as rrb

    offset = tuple(float(v) for v in offset)
    position = tuple(a + b for a, b in zip(look_at, offset))
    return rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital, position=position, look_target=look_at,
                             eye_up=(0.0, 0.0, 1.0), tracking_entity=entity)


def make_blueprint(*, look_at: tuple[float, float, float], framing: Framing, aircraft_radius: float,
                   units: UnitLabels, with_mode: bool = False, plot_groups: Iterable[str] = PLOT_GROUPS,
                   timeline: str = "episode 000", tracking_title: str | None = None,
                   episode_duration: float | None = None):
    """The blueprint for a recording whose aircraft starts at ``look_at`` (world x, y, z) [m].

    ``framing``: the two tracking views' eyes; ``aircraft_radius`` [m] sets the grid; ``with_mode``
    adds the controller-mode timeline; ``plot_groups``: the ``plots/*`` groups that exist;
    ``timeline``: the one the time panel opens on (the first episode's); ``tracking_title``: the
    tracking-error plot's title; ``episode_duration`` [s]: the plots' time axis opens on
    [-:data:`LEGEND_MARGIN` T, T] (None: Rerun's default range).
    """
    import rerun as rr
    import rerun.blueprint as rrb

    spacing = grid_spacing(aircraft_radius)

    def grid():
        return rrb.LineGrid3D(visible=True, spacing=spacing, plane=rr.components.Plane3D.XY)

    close_up = ["+ $origin/**", f"- {OVERVIEW}/**"]
    chase = rrb.Spatial3DView(origin=WORLD, name="chase (follows the aircraft)", line_grid=grid(), contents=close_up,
                              eye_controls=tracking_eye(look_at, framing.chase_offset, f"{FRAMING}/chase"))
    side = rrb.Spatial3DView(origin=WORLD, name="side-on (x right, z up)", line_grid=grid(), contents=close_up,
                             eye_controls=tracking_eye(look_at, framing.side_offset, f"{FRAMING}/side"))
    whole = rrb.Spatial3DView(origin=WORLD, name="whole flight", line_grid=grid(),
                              contents=[f"+ {OVERVIEW}/**", f"+ {REFERENCE}/**"],
                              eye_controls=tracking_eye(look_at, framing.side_offset, WHOLE_FLIGHT_FRAMING))
    titles = plot_titles(units, tracking_title)
    axis = None
    if episode_duration is not None and math.isfinite(episode_duration) and episode_duration > 0:
        axis = rrb.TimeAxis(view_range=rr.TimeRange(
            start=rr.TimeRangeBoundary.absolute(seconds=-LEGEND_MARGIN * episode_duration),
            end=rr.TimeRangeBoundary.absolute(seconds=episode_duration)))
    legend = rrb.PlotLegend(rrb.components.Corner2D.LeftTop, visible=True)
    plots = [rrb.TimeSeriesView(origin=f"{PLOTS}/{g}", name=titles[g], axis_x=axis, plot_legend=legend)
             for g in plot_groups]
    right: list = [rrb.Grid(*plots, grid_columns=2)]
    if with_mode:
        right.append(rrb.StateTimelineView(origin=MODE, name="controller mode"))
    left = rrb.Vertical(rrb.Horizontal(chase, rrb.Tabs(side, whole)), rrb.TextLogView(origin=EVENTS, name="events"),
                        row_shares=[5, 1])
    return rrb.Blueprint(
        rrb.Horizontal(left, rrb.Vertical(*right, row_shares=[6, 1][: len(right)]), column_shares=[3, 2]),
        rrb.TimePanel(timeline=timeline),
        rrb.SelectionPanel(state="collapsed"),
        rrb.BlueprintPanel(state="collapsed"),
    )
