"""What a rendered frame shows on top of the model, for the video and the live window alike.

:class:`FlightOverlay` follows one env's episodes (told of every reset and step) and gives, at
any instant, the :class:`~.render.Overlay` of that instant: the arrows of
:func:`.flight_scene.flight_vectors`, the path flown (trail), the task's reference
(:meth:`~tailsitter.envs.env.TailSitterEnv.reference_geometry`), a status line (episode number,
time in the episode, speed, pitch, α, thrust/weight, the controller's mode) and the colour legend
with the arrow scales, in the airframe's units (:mod:`tailsitter.envs.units`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from tailsitter.envs.tasks.reference import ReferenceGeometry
from tailsitter.envs.units import unit_labels
from tailsitter.envs.viewers.flight_scene import COLORS, LEGEND, ArrowScales, arrow_kinds, flight_vectors
from tailsitter.envs.viewers.render import Overlay


class FlightOverlay:
    """The decorations of one env's frames.

    Args:
        env: a tailsitter env (wrapped or not).
        force_scale [m/N], velocity_scale [s]: arrow lengths (default :meth:`.ArrowScales.for_airframe`,
            the Rerun recording's too).
        trail_points: at most this many segments of the trail are drawn.
        legend: add the colour legend to :meth:`overlay`.
        mode_fn: returns the controller's mode (shown in the status line) or None.
    """

    def __init__(self, env, *, force_scale: float | None = None, velocity_scale: float | None = None,
                 trail_points: int = 300, legend: bool = True, mode_fn: Callable[[], str | None] | None = None):
        self.base = env.unwrapped
        self.sim = self.base.sim
        af = self.base.airframe
        self.weight = af.weight
        self.scales = ArrowScales.for_airframe(af, force_scale, velocity_scale)
        self.units = unit_labels(af)
        self.trail_points = int(trail_points)
        if self.trail_points < 1:
            raise ValueError(f"trail_points must be >= 1, got {trail_points!r}")
        self.legend = bool(legend)
        self.mode_fn = mode_fn
        self.episode = -1  # the episode shown (0 from the first reset on)
        self._trail: list[tuple[float, float]] = []
        self._reference = ReferenceGeometry()

    def on_reset(self) -> None:
        """A new episode: its trail starts where the aircraft is; the task's reference of it."""
        self.episode += 1
        x, z = self.sim.state_tuple()[:2]
        self._trail = [(x, z)]
        self._reference = self.base.reference_geometry()

    def on_step(self) -> None:
        """One control step flown: the trail grows."""
        x, z = self.sim.state_tuple()[:2]
        self._trail.append((x, z))

    def legend_entries(self) -> tuple[list[tuple[str, tuple]], tuple[str, ...]]:
        """The legend's (label, colour) rows for what this airframe and task draw, and its
        footer: the arrow scales in the airframe's units."""
        kinds = arrow_kinds(self.base.airframe, self.base.reference_values())
        if "reference" not in kinds and (self._reference.points or self._reference.polylines):
            kinds.append("reference")
        kinds.append("trail")
        u = self.units
        force, speed = 1.0 / self.scales.force, 1.0 / self.scales.velocity
        if u.normalised:
            footer = ("arrow of length 1 =", f"{force:.3g} force or", f"{speed:.3g} speed", "(normalised units)")
        else:
            footer = (f"arrow of 1 {u.length} =", f"{force:.3g} {u.force} or", f"{speed:.3g} {u.speed}")
        return [(LEGEND[k], COLORS[k]) for k in kinds], footer

    def status(self) -> str:
        """The status line of the current instant."""
        sim = self.sim
        _x, _z, th, vx, vz, _ = sim.state_tuple()
        u = self.units
        text = (f"episode {max(self.episode, 0)}   t {sim.time:5.2f} {u.time}   V {math.hypot(vx, vz):5.1f} {u.speed}   "
                f"pitch {math.degrees(th):6.1f} deg")
        forces = sim.surface_forces() if self.base.airframe.surfaces else []
        if forces:
            text += f"   alpha {math.degrees(forces[0].alpha):6.1f} deg"
        text += f"   T/W {sim.applied_thrust / self.weight:4.2f}"
        mode = self.mode_fn() if self.mode_fn is not None else None
        if mode is not None:
            text += f"   mode {mode}"
        return text

    def overlay(self) -> Overlay:
        """The decorations of the current instant."""
        overlay = Overlay()
        vectors = flight_vectors(self.sim, self.scales, self.base.reference_values())
        for name, arrows in vectors.items():
            overlay.arrows.extend((o, v, COLORS[name]) for o, v in arrows)
        if not self._trail:  # before the first reset
            self._trail = [tuple(self.sim.state_tuple()[:2])]
        stride = max(1, math.ceil(len(self._trail) / self.trail_points))
        trail = self._trail[::stride]
        if trail[-1] != self._trail[-1]:
            trail.append(self._trail[-1])
        overlay.polylines.append((trail, COLORS["trail"]))
        ref = COLORS["reference"]
        overlay.points.extend((tuple(p), ref) for _, p in self._reference.points)
        overlay.polylines.extend(([tuple(p) for p in line], ref) for _, line in self._reference.polylines)
        overlay.text = self.status()
        if self.legend:
            overlay.legend, overlay.legend_footer = self.legend_entries()
        return overlay
