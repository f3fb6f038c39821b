"""The default layout of a tailsitter Rerun recording: two 3D views framed on the aircraft, the
event log, the controller's mode by name, and the time-series plots titled with their units.

Framing: both 3D views track ``world/aircraft`` and open with an explicit eye, so the aircraft
fills the view from the first frame (Rerun's default eye frames the whole scene, in which a
metre-sized aircraft over a long trail is a speck). The ``chase`` view looks from the video's
chase camera (:class:`.render.ChaseCamera`: same azimuth, elevation and distance); the
``side-on`` view looks along +y from ``side_factor`` times that distance, x to the right and z
up, the flight plane as in the paper figures. A third tab frames the whole flight.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

from .rerun_entities import AIRCRAFT, EVENTS, MODE, PLOTS, PLOT_GROUPS, WORLD
from .units import UnitLabels

SIDE_FACTOR = 3.0
"""Side-on eye distance over the chase distance."""


def plot_titles(units: UnitLabels) -> dict[str, str]:
    """Title of each plot group, with the airframe's units."""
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
        "tracking_error": "tracking error (normalised units)" if u.normalised else "tracking error (the task's: m or m/s)",
    }


def grid_spacing(aircraft_radius: float) -> float:
    """Line-grid spacing: the power of ten at or above the aircraft's diameter [m]."""
    return 10.0 ** math.ceil(math.log10(max(2.0 * aircraft_radius, 1e-3)))


def tracking_eye(look_at: tuple[float, float, float], offset: Iterable[float]):
    """An orbital eye at ``look_at + offset`` [m] looking at ``look_at``, z up, following the aircraft."""
    import rerun.blueprint as rrb

    offset = tuple(float(v) for v in offset)
    position = tuple(a + b for a, b in zip(look_at, offset))
    return rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital, position=position, look_target=look_at,
                             eye_up=(0.0, 0.0, 1.0), tracking_entity=AIRCRAFT)


def make_blueprint(*, look_at: tuple[float, float, float], chase_offset: Iterable[float], aircraft_radius: float,
                   units: UnitLabels, with_mode: bool = False, plot_groups: Iterable[str] = PLOT_GROUPS):
    """The blueprint for a recording whose aircraft starts at ``look_at`` (world x, y, z) [m].

    ``chase_offset``: the chase eye's position minus ``look_at`` [m] (:meth:`.ChaseCamera.eye_offset`);
    ``aircraft_radius`` [m] sets the grid; ``with_mode`` adds the controller-mode timeline;
    ``plot_groups``: the ``plots/*`` groups that exist (a plot without data is left out).
    """
    import rerun as rr
    import rerun.blueprint as rrb

    chase_offset = tuple(float(v) for v in chase_offset)
    distance = math.sqrt(sum(v * v for v in chase_offset))
    spacing = grid_spacing(aircraft_radius)

    def grid():
        return rrb.LineGrid3D(visible=True, spacing=spacing, plane=rr.components.Plane3D.XY)

    chase = rrb.Spatial3DView(origin=WORLD, name="chase (follows the aircraft)", line_grid=grid(),
                              eye_controls=tracking_eye(look_at, chase_offset))
    side = rrb.Spatial3DView(origin=WORLD, name="side-on (x right, z up)", line_grid=grid(),
                             eye_controls=tracking_eye(look_at, (0.0, -SIDE_FACTOR * distance, 0.0)))
    whole = rrb.Spatial3DView(origin=WORLD, name="whole flight", line_grid=grid())
    titles = plot_titles(units)
    plots = [rrb.TimeSeriesView(origin=f"{PLOTS}/{g}", name=titles[g]) for g in plot_groups]
    right: list = [rrb.Grid(*plots, grid_columns=2)]
    if with_mode:
        right.append(rrb.StateTimelineView(origin=MODE, name="controller mode"))
    left = rrb.Vertical(chase, rrb.Tabs(side, whole), rrb.TextLogView(origin=EVENTS, name="events"),
                        row_shares=[3, 3, 1])
    return rrb.Blueprint(
        rrb.Horizontal(left, rrb.Vertical(*right, row_shares=[6, 1][: len(right)]), column_shares=[3, 2]),
        rrb.TimePanel(timeline="sim_time"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.BlueprintPanel(state="collapsed"),
    )
