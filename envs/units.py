"""Unit labels for an airframe's quantities: SI, or normalised units for Hauser's PVTOL (g = 1).

The ``pvtol`` preset is Hauser's normalised PVTOL (m = 1, I = 1, g = 1, dimensionless time), so
its lengths, speeds, forces and times are not metres, m/s, newtons and seconds. Every label a
viewer prints (video text and legend, Rerun plot titles and event lines) takes its unit from
:func:`unit_labels`. Angles are degrees or radians either way.

The choice is the airframe's :attr:`~tailsitter.envs.physics.airframes.Airframe.normalised_units`.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class UnitLabels:
    """Unit strings of one airframe's quantities (what goes inside ``[...]`` after a name)."""

    length: str
    time: str
    speed: str
    acceleration: str
    force: str
    torque: str
    normalised: bool
    angle: str = "rad"

    def of(self, quantity: str) -> str:
        """The unit of a quantity by name (one of :data:`QUANTITIES`)."""
        if quantity not in QUANTITIES:
            raise ValueError(f"unknown quantity {quantity!r}; expected one of {QUANTITIES}")
        return getattr(self, quantity)

    def describe(self) -> str:
        """One line saying which units these are."""
        if self.normalised:
            return f"normalised units ({self.length}): Hauser's PVTOL, m = 1, I = 1, g = 1, dimensionless time"
        return "SI units (m, s, N)"


QUANTITIES = ("length", "time", "speed", "acceleration", "force", "torque", "angle")
"""The kinds of quantity a unit label exists for (a task's tracking error is one of them)."""

SI = UnitLabels(length="m", time="s", speed="m/s", acceleration="m/s²", force="N", torque="N·m", normalised=False)
NORMALISED = UnitLabels(length="norm.", time="norm.", speed="norm.", acceleration="norm.", force="norm.",
                        torque="norm.", normalised=True)


def unit_labels(airframe) -> UnitLabels:
    """:data:`NORMALISED` for an airframe in normalised units (Hauser's PVTOL), else :data:`SI`."""
    return NORMALISED if airframe.normalised_units else SI
