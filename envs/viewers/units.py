"""Unit labels for an airframe's quantities: SI, or normalised units for Hauser's PVTOL (g = 1).

The ``pvtol`` preset is Hauser's normalised PVTOL (m = 1, I = 1, g = 1, dimensionless time), so
its lengths, speeds, forces and times are not metres, m/s, newtons and seconds. Every label a
viewer prints (video text and legend, Rerun plot titles and event lines) takes its unit from
:func:`unit_labels`. Angles are degrees or radians either way.

The :class:`~tailsitter.envs.physics.airframes.Airframe` has no unit field, so the choice is made from
gravity: g = 1 exactly is Hauser's normalisation; any real airframe has g ≈ 9.81 m/s².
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

    def describe(self) -> str:
        """One line saying which units these are."""
        if self.normalised:
            return f"normalised units ({self.length}): Hauser's PVTOL, m = 1, I = 1, g = 1, dimensionless time"
        return "SI units (m, s, N)"


SI = UnitLabels(length="m", time="s", speed="m/s", acceleration="m/s²", force="N", torque="N·m", normalised=False)
NORMALISED = UnitLabels(length="norm.", time="norm.", speed="norm.", acceleration="norm.", force="norm.",
                        torque="norm.", normalised=True)


def unit_labels(airframe) -> UnitLabels:
    """:data:`NORMALISED` for an airframe with g = 1 (Hauser's PVTOL), else :data:`SI`."""
    return NORMALISED if float(airframe.gravity) == 1.0 else SI
