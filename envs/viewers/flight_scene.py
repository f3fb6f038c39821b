"""What every viewer draws of a flight: the force and velocity arrows at their points, their
colours (the one palette of the Rerun logger and the video) and their scales.

Everything is in the flight plane y = 0, as world (x, z) pairs: positions in the airframe's
length unit (m, or normalised for ``pvtol``, see :mod:`.units`). An arrow's drawn length is its
quantity times its scale: forces times ``ArrowScales.force`` [m/N], velocities times
``ArrowScales.velocity`` [s].
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

Vec2 = tuple[float, float]
RGBA = tuple[float, float, float, float]
Arrow = tuple[Vec2, Vec2]
"""(origin [m], drawn vector [m]) in world (x, z)."""

COLORS: dict[str, RGBA] = {
    "thrust": (1.0, 0.55, 0.0, 1.0),
    "weight": (0.25, 0.25, 0.25, 1.0),
    "lift": (0.12, 0.67, 0.24, 1.0),
    "drag": (0.82, 0.16, 0.16, 1.0),
    "wind": (0.0, 0.7, 0.86, 1.0),
    "velocity": (0.16, 0.31, 0.9, 1.0),
    "reference": (0.78, 0.0, 0.78, 1.0),
    "trail": (0.35, 0.35, 0.78, 1.0),
}
"""RGBA in [0, 1] of each kind of thing drawn; ``reference`` is every task reference (point,
line, velocity arrow)."""

COLOR_NAMES: dict[str, str] = {
    "thrust": "orange",
    "weight": "dark grey",
    "lift": "green",
    "drag": "red",
    "wind": "cyan",
    "velocity": "blue",
    "reference": "magenta",
    "trail": "slate blue",
}
"""The name of each colour, for legends drawn as text (the live window's)."""

LEGEND: dict[str, str] = {
    "thrust": "thrust",
    "weight": "weight",
    "lift": "lift",
    "drag": "drag",
    "wind": "wind",
    "velocity": "velocity",
    "reference": "reference",
    "trail": "path flown",
}
"""Legend text of each colour, in legend order."""


def line_radius(aircraft_radius: float) -> float:
    """Radius [m] of a drawn arrow shaft: 2 % of the aircraft's radius (trails, reference lines
    and points are drawn at fixed multiples of it), so every airframe looks the same."""
    return 0.02 * aircraft_radius


def rgb8(name: str) -> tuple[int, int, int]:
    """``COLORS[name]`` as 0-255 integers (Rerun's colours)."""
    r, g, b, _ = COLORS[name]
    return round(255 * r), round(255 * g), round(255 * b)


@dataclass(frozen=True)
class ArrowScales:
    """Drawn arrow length per unit of quantity: ``force`` [m/N], ``velocity`` [m per m/s = s]."""

    force: float
    velocity: float

    def __post_init__(self) -> None:
        for name in ("force", "velocity"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name}_scale must be a positive finite number, got {value!r}")

    @classmethod
    def for_airframe(cls, airframe, force: float | None = None, velocity: float | None = None) -> ArrowScales:
        """Given scales, or the defaults: the weight is one aircraft length L (the larger of
        fuselage length and wing span, at least 0.1), and 10 speed units are L."""
        length = max(airframe.geometry.fuselage_length, airframe.geometry.wing_span, 0.1)
        return cls(force=float(force) if force is not None else length / airframe.weight,
                   velocity=float(velocity) if velocity is not None else length / 10.0)


def arrow_kinds(airframe, reference: Mapping[str, float] | None = None) -> list[str]:
    """The kinds of arrow :func:`flight_vectors` draws for ``airframe`` (``lift``/``drag`` only with
    lifting surfaces; ``reference`` only with a velocity reference), in legend order."""
    kinds = ["thrust", "weight"] + (["lift", "drag"] if airframe.surfaces else []) + ["wind", "velocity"]
    if reference is not None and "vx" in reference and "vz" in reference:
        kinds.append("reference")
    return kinds


def flight_vectors(sim, scales: ArrowScales, reference: Mapping[str, float] | None = None) -> dict[str, list[Arrow]]:
    """The arrows of the current instant, name (a :data:`COLORS` key) -> [(origin, vector)].

    ``thrust`` at the propeller (``nose_x`` along the nose), along the nose: what the actuator
    applies (``sim.actuator_outputs()``: the command for ideal actuators, lagging it otherwise); ``weight`` at the
    centre of mass; ``lift`` and ``drag`` of each lifting surface at its aerodynamic centre
    (world-frame forces of ``sim.surface_forces()``); ``wind`` and ``velocity`` (inertial) at the
    centre of mass. With ``reference`` (:func:`.reference_geometry.reference_values`) holding
    ``vx`` and ``vz``, ``reference`` is the reference velocity at the centre of mass.
    Every kind is present (an airframe without surfaces has empty ``lift``/``drag`` lists).
    """
    x, z, th, vx, vz, _ = sim.state_tuple()
    c, s = math.cos(th), math.sin(th)
    af = sim.airframe
    thrust = sim.actuator_outputs()[0]
    fs, vs = scales.force, scales.velocity
    nose = af.geometry.nose_x
    forces = sim.surface_forces() if af.surfaces else []
    wx, wz = sim.wind_velocity()
    out = {
        "thrust": [((x + nose * c, z + nose * s), (fs * thrust * c, fs * thrust * s))],
        "weight": [((x, z), (0.0, -fs * af.weight))],
        "lift": [(f.point, (fs * f.lift[0], fs * f.lift[1])) for f in forces],
        "drag": [(f.point, (fs * f.drag[0], fs * f.drag[1])) for f in forces],
        "wind": [((x, z), (vs * wx, vs * wz))],
        "velocity": [((x, z), (vs * vx, vs * vz))],
    }
    if reference is not None and "vx" in reference and "vz" in reference:
        out["reference"] = [((x, z), (vs * reference["vx"], vs * reference["vz"]))]
    return out
