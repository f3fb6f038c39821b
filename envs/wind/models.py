"""Wind models: the interface, constant wind, the one-cosine gust, sums, and how the compiled step sees them.

Frame: the project's world frame (:mod:`tailsitter.envs.frames`), x forward (horizontal), z up.
A wind model returns the air's velocity ``(wx, wz)`` [m/s] in that frame; the simulator subtracts
it from the aircraft's velocity to get the air-relative velocity.

Contract used by the simulator (``envs/sim.py``), whose aerodynamics run compiled inside
MuJoCo's step (no Python per substep):

- ``reset(rng)`` is called at every ``env.reset`` with the env's seeded ``numpy.random.Generator``;
  a model that needs randomness takes exactly one integer from it and seeds its own generator, so
  an episode is reproducible bit for bit and does not depend on who else draws from ``rng``.
- ``plugin_wind()`` says how the model reaches the compiled code (:class:`PluginWind`): a
  constant, one-cosine gusts (exact functions of time, evaluated at every integrator stage), and
  the rest, *sampled*: ``velocity(t, x, z)`` is called once per control step, at the step's end
  time ``t`` [s] (non-decreasing within an episode), and the compiled code interpolates linearly
  between consecutive samples (or holds them). Dryden turbulence is sampled; its exact
  discretisation runs at the control period.
- ``is_constant`` is True only if ``velocity`` never changes.

Models compose with ``+`` (:class:`SumWind`). :func:`make_wind` builds a model from a spec
(``None``, a preset name, a dict or a model).
"""

from __future__ import annotations

import ctypes
import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, ClassVar

import numpy as np

from tailsitter.envs.physics import native_aero

_ZERO: tuple[float, float] = (0.0, 0.0)


def _finite(name: str, value: Any) -> float:
    """``value`` as a float, or ValueError if it is not a finite real number."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a finite real number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be a finite real number, got {value!r}")
    return value


def _positive(name: str, value: Any, unit: str) -> float:
    value = _finite(name, value)
    if value <= 0.0:
        raise ValueError(f"{name} must be a positive number of {unit}, got {value!r}")
    return value


class WindModel(ABC):
    """A wind field ``(wx, wz)`` [m/s] in the world frame (x forward, z up) as a function of
    simulation time ``t`` [s] and position ``(x, z)`` [m]."""

    is_constant: ClassVar[bool] = False
    """True only if :meth:`velocity` never changes (the simulator may then cache it)."""

    def reset(self, rng: np.random.Generator) -> None:  # noqa: B027 - deterministic models need nothing
        """Start a new episode. ``rng`` is the env's seeded generator; deterministic models ignore it."""

    @abstractmethod
    def velocity(self, t: float, x: float, z: float) -> tuple[float, float]:
        """Wind ``(wx, wz)`` [m/s] at time ``t`` [s] and position ``(x, z)`` [m], world frame."""

    def plugin_wind(self) -> PluginWind:
        """How the compiled aerodynamics see this model; by default it is sampled once per control step."""
        return PluginWind(sampled=(self,))

    def __add__(self, other: object) -> WindModel:
        if isinstance(other, WindModel):
            return SumWind(self, other)
        return NotImplemented

    def __radd__(self, other: object) -> WindModel:
        # Lets ``sum([w1, w2, ...])`` work (it starts from the integer 0).
        if isinstance(other, int) and not isinstance(other, bool) and other == 0:
            return self
        return NotImplemented


@dataclass(frozen=True, eq=True)
class ConstantWind(WindModel):
    """Uniform, steady wind ``(vx, vz)`` [m/s], world frame. ``ConstantWind()`` is calm air."""

    vx: float = 0.0
    vz: float = 0.0
    _v: tuple[float, float] = field(init=False, repr=False, compare=False)

    is_constant: ClassVar[bool] = True

    def __post_init__(self) -> None:
        vx = _finite("ConstantWind.vx [m/s]", self.vx)
        vz = _finite("ConstantWind.vz [m/s]", self.vz)
        object.__setattr__(self, "vx", vx)
        object.__setattr__(self, "vz", vz)
        object.__setattr__(self, "_v", (vx, vz))

    def velocity(self, t: float, x: float, z: float) -> tuple[float, float]:
        return self._v

    def plugin_wind(self) -> PluginWind:
        return PluginWind(constant=self._v)


def _unit_direction(direction: Any) -> tuple[float, float]:
    """An angle [rad, from +x towards +z] or a 2-vector (normalised) -> unit vector (dx, dz)."""
    if isinstance(direction, (int, float, np.integer, np.floating)) and not isinstance(direction, bool):
        angle = _finite("OneCosineGust.direction (angle [rad])", direction)
        return math.cos(angle), math.sin(angle)
    if isinstance(direction, (str, bytes)) or not isinstance(direction, (Sequence, np.ndarray)):
        raise ValueError(
            f"OneCosineGust.direction must be an angle [rad] from +x towards +z or a 2-vector (dx, dz), got {direction!r}"
        )
    if len(direction) != 2:
        raise ValueError(f"OneCosineGust.direction as a vector must have 2 entries (dx, dz), got {direction!r}")
    dx = _finite("OneCosineGust.direction[0]", direction[0])
    dz = _finite("OneCosineGust.direction[1]", direction[1])
    norm = math.hypot(dx, dz)
    if norm == 0.0:
        raise ValueError("OneCosineGust.direction must not be the zero vector")
    return dx / norm, dz / norm


@dataclass(frozen=True, eq=True)
class OneCosineGust(WindModel):
    """Discrete one-cosine gust (MIL-F-8785C §3.7.4), uniform in space, as a function of time.

    ``v(t) = amplitude/2 · (1 − cos(2π (t − start)/duration))`` for ``start ≤ t ≤ start + duration``,
    else 0, along the unit vector ``direction``. The peak, ``amplitude``, is reached at
    ``t = start + duration/2``. :meth:`velocity` is the compiled formula that the plugin evaluates
    at every integrator stage (``ts_gust_add``, ``envs/physics/native/plugin_state.h``), on the
    row :attr:`plugin_row` that the simulator writes into the plugin state.

    Attributes:
        amplitude: peak gust speed [m/s] (a negative value blows against ``direction``).
        direction: given as an angle [rad] from +x towards +z, or a 2-vector (dx, dz) in the world
            frame; stored as the normalised vector.
        start: time the gust begins [s].
        duration: length of the gust [s] (> 0).
    """

    amplitude: float
    direction: float | tuple[float, float]
    start: float
    duration: float
    plugin_row: tuple[float, ...] = field(init=False, repr=False, compare=False)
    """The gust as the plugin reads it: :data:`native_aero.GUST_STRIDE` slots (amplitude_x,
    amplitude_z [m/s], start [s], duration [s]), packed by the compiled code."""

    def __post_init__(self) -> None:
        amplitude = _finite("OneCosineGust.amplitude [m/s]", self.amplitude)
        start = _finite("OneCosineGust.start [s]", self.start)
        duration = _positive("OneCosineGust.duration", self.duration, "s")
        dx, dz = _unit_direction(self.direction)
        for name, value in (("amplitude", amplitude), ("direction", (dx, dz)), ("start", start), ("duration", duration)):
            object.__setattr__(self, name, value)
        row = native_aero.gust_row(amplitude, (dx, dz), start, duration)
        object.__setattr__(self, "plugin_row", tuple(row.tolist()))

    def __getstate__(self) -> dict:
        """Pickle and copy without the cached ctypes buffers (rebuilt on first use)."""
        return {k: v for k, v in self.__dict__.items() if k != "_compiled_call"}

    @cached_property
    def _compiled_call(self) -> tuple[ctypes.Array, ctypes.Array]:
        return (ctypes.c_double * len(self.plugin_row))(*self.plugin_row), (ctypes.c_double * 2)()

    def velocity(self, t: float, x: float, z: float) -> tuple[float, float]:
        row, out = self._compiled_call
        native_aero.LIBRARY.ts_gust_at(row, float(t), out)
        return out[0], out[1]

    def plugin_wind(self) -> PluginWind:
        return PluginWind(gusts=(self,))


class SumWind(WindModel):
    """Sum of wind models (e.g. a mean wind plus turbulence plus a gust). Nested sums are flattened.

    ``reset`` resets the components in order with the same ``rng`` (each random component takes
    its own draw from it, so two Dryden components are independent).
    """

    def __init__(self, *models: WindModel):
        if not models:
            raise ValueError("SumWind needs at least one WindModel")
        flat: list[WindModel] = []
        for m in models:
            if isinstance(m, SumWind):
                flat.extend(m.components)
            elif isinstance(m, WindModel):
                flat.append(m)
            else:
                raise ValueError(f"SumWind components must be WindModel instances, got {m!r}")
        self.components: tuple[WindModel, ...] = tuple(flat)
        self.is_constant = all(m.is_constant for m in flat)
        self._velocities = tuple(m.velocity for m in flat)

    def __repr__(self) -> str:
        return "SumWind(" + ", ".join(repr(m) for m in self.components) + ")"

    def reset(self, rng: np.random.Generator) -> None:
        for m in self.components:
            m.reset(rng)

    def velocity(self, t: float, x: float, z: float) -> tuple[float, float]:
        wx = wz = 0.0
        for v in self._velocities:
            a, b = v(t, x, z)
            wx += a
            wz += b
        return wx, wz

    def plugin_wind(self) -> PluginWind:
        total = PluginWind()
        for m in self.components:
            total = total + m.plugin_wind()
        return total


@dataclass(frozen=True)
class PluginWind:
    """A wind model as the compiled aerodynamics see it (``envs/physics/native/plugin_state.h``).

    Attributes:
        constant: steady part ``(wx, wz)`` [m/s].
        gusts: one-cosine gusts, evaluated exactly at every integrator stage.
        sampled: models evaluated once per control step (``velocity(t, x, z)`` at the step's end
            time) and interpolated linearly (or held) between samples by the compiled code.
    """

    constant: tuple[float, float] = _ZERO
    gusts: tuple[OneCosineGust, ...] = ()
    sampled: tuple[WindModel, ...] = ()

    def __add__(self, other: PluginWind) -> PluginWind:
        return PluginWind(
            (self.constant[0] + other.constant[0], self.constant[1] + other.constant[1]),
            self.gusts + other.gusts,
            self.sampled + other.sampled,
        )

    def limit_gusts(self, max_gusts: int) -> PluginWind:
        """The same wind with at most ``max_gusts`` exact gusts; the others are sampled."""
        if len(self.gusts) <= max_gusts:
            return self
        return PluginWind(self.constant, self.gusts[:max_gusts], self.sampled + self.gusts[max_gusts:])
