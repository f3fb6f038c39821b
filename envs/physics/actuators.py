"""Actuator models of a tail-sitter: what the plugin applies when it is commanded a thrust and a pitch input.

Two channels, thrust [N] and the pitch input (a torque [N·m], or the deflection [rad] of a surface
elevator), each a first-order lag of time constant ``lag`` [s] whose rate is limited to
``rate`` [unit/s], both commanded ``delay`` whole physics steps late:

    dx/dt = clip((u - x) / lag, -rate, rate)      (no lag: dx/dt = ±rate until x = u)

The command is held over a physics step, so the compiled plugin (``envs/physics/native/actuators.h``)
evaluates x(t) in closed form at each integrator stage's own time (0, h/2, h/2, h for RK4): the
actuator adds no integration error of its own, whatever the integrator. An episode's first step
starts the actuators at rest at its command (as if it had been held before the start).

:data:`IDEAL` (no lag, no rate limit, no delay: the output is the command) is the default of every
preset, the papers' idealisation; it costs a few comparisons per force evaluation.
:func:`typical_actuators` gives, per preset, the values we chose for small electric aircraft and
where they come from. The deflection limit of the elevator is its surface's bound
(:class:`tailsitter.envs.physics.airframes.ElevatorSurface`), the torque's the airframe's ``torque_max``:
both are action bounds, applied before the actuator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tailsitter.envs.physics import native_aero
from tailsitter.envs.physics.native_aero import Slots


@dataclass(frozen=True)
class Actuators:
    """The actuators of an airframe.

    Attributes:
        thrust_lag: first-order time constant of thrust [s] (0: none).
        thrust_rate: thrust rate limit [N/s] (``inf``: none).
        pitch_lag: time constant of the pitch input [s] (0: none).
        pitch_rate: rate limit of the pitch input [N·m/s, or rad/s for a surface elevator] (``inf``: none).
        delay: pure delay of both commands [physics steps] (0 .. ``native_aero.MAX_DELAY``).
    """

    thrust_lag: float = 0.0
    thrust_rate: float = math.inf
    pitch_lag: float = 0.0
    pitch_rate: float = math.inf
    delay: int = 0

    def __post_init__(self) -> None:
        for name in ("thrust_lag", "pitch_lag"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                    math.isfinite(value) and 0 <= value <= 10.0):
                raise ValueError(f"Actuators.{name} must be a time constant in [0, 10] s, got {value!r}")
            object.__setattr__(self, name, float(value))
        for name in ("thrust_rate", "pitch_rate"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
                raise ValueError(f"Actuators.{name} must be a positive rate limit (inf: none), got {value!r}")
            object.__setattr__(self, name, float(value))
        d = self.delay
        if isinstance(d, bool) or not isinstance(d, (int, np.integer)) or not 0 <= d <= native_aero.MAX_DELAY:
            raise ValueError(f"Actuators.delay must be a whole number of physics steps in [0, "
                             f"{native_aero.MAX_DELAY}], got {d!r}")
        object.__setattr__(self, "delay", int(d))

    @property
    def ideal(self) -> bool:
        """Whether the output is the command (no lag, no rate limit, no delay)."""
        return self == IDEAL

    def slots(self) -> list[float]:
        """The plugin-state inputs ``[delay, thrust_lag, pitch_lag, thrust_rate, pitch_rate]`` (slots
        :attr:`Slots.ACT_DELAY` ... :attr:`Slots.ACT_RATE`, contiguous)."""
        return [float(self.delay), self.thrust_lag, self.pitch_lag, self.thrust_rate, self.pitch_rate]


IDEAL = Actuators()
"""The ideal actuator: the output is the command (every preset's default)."""

SLOTS = slice(Slots.ACT_DELAY, Slots.ACT_RATE.stop)
"""The plugin-state slots of the actuators' parameters (in :meth:`Actuators.slots` order)."""
assert SLOTS.stop - SLOTS.start == 5 and Slots.ACT_LAG.start == SLOTS.start + 1


def write_actuators(block: np.ndarray, values) -> None:
    """Write the actuators' parameters into plugin-state blocks: ``block`` ``(STATE_SIZE,)`` or
    ``(k, STATE_SIZE)``, ``values`` :meth:`Actuators.slots` rows (``(5,)`` or ``(k, 5)``).
    The ideal actuator is all zeros (the plugin's reset): written as such, so that the block is the
    one the plugin reset."""
    v = np.array(values, dtype=np.float64)
    v[..., 3:5] = np.where(np.isinf(v[..., 3:5]), 0.0, v[..., 3:5])  # no rate limit: 0 in the plugin
    block[..., SLOTS] = v


def make_actuators(spec, airframe=None, default: Actuators = IDEAL) -> Actuators:
    """``None`` (``default``) | ``"ideal"`` | ``"typical"`` (:func:`typical_actuators` of the
    airframe, an :class:`~tailsitter.envs.physics.airframes.Airframe`) | a dict of
    :class:`Actuators` fields | an :class:`Actuators`."""
    if spec is None:
        return default
    if isinstance(spec, Actuators):
        return spec
    if spec == "ideal":
        return IDEAL
    if spec == "typical":
        if airframe is None:
            raise ValueError("actuators='typical' needs the airframe")
        return typical_actuators(airframe.name, surface=getattr(airframe, "elevator", None) is not None)
    if isinstance(spec, dict):
        known = set(Actuators.__dataclass_fields__)
        if set(spec) - known:
            raise ValueError(f"unknown actuator keys {sorted(set(spec) - known)}; expected some of {sorted(known)}")
        return Actuators(**spec)
    raise ValueError(f"actuators must be None, 'ideal', 'typical', a dict or an Actuators, got {spec!r}")


TYPICAL: dict[str, tuple[Actuators, str]] = {
    "pucci": (
        Actuators(thrust_lag=0.05, thrust_rate=1000.0, pitch_lag=0.02, pitch_rate=10000.0),
        "A 10 kg aircraft on one large electric propeller: a 50 ms thrust time constant (the lag of a 30-40 cm "
        "propeller's speed loop, the upper end of the 20-50 ms reported for small electric motors) and "
        "1000 N/s (full thrust, 294 N, in 0.3 s); the pitch torque of an elevator servo at 20 ms and "
        "1e4 N·m/s (±500 N·m in 0.1 s, a servo's 60°/0.1 s across its throw). Our choices, not Pucci's.",
    ),
    "casau": (
        Actuators(thrust_lag=0.03, thrust_rate=200.0, pitch_lag=0.02, pitch_rate=80.0),
        "Casau's 1.64 kg model on a 23 cm propeller: 30 ms thrust time constant (small electric motor and "
        "propeller, 20-50 ms) and 200 N/s (full thrust, 40 N, in 0.2 s); the elevator moment at a hobby "
        "servo's pace: 20 ms and 80 N·m/s (±4 N·m in 0.1 s, 60° per 0.1 s across a 60° throw). Our choices: "
        "Casau models ideal actuators.",
    ),
    "pvtol": (
        Actuators(thrust_lag=0.05, pitch_lag=0.05),
        "Hauser's normalised PVTOL (normalised time): a 0.05 lag on both inputs, no rate limit; an "
        "illustration only (the model has no physical actuator).",
    ),
}
"""Per preset: the typical (non-ideal) actuators and where the numbers come from."""


TYPICAL_SURFACE: dict[str, tuple[Actuators, str]] = {
    "casau": (
        Actuators(thrust_lag=0.03, thrust_rate=200.0, pitch_lag=0.02, pitch_rate=math.radians(60.0) / 0.1),
        "The thrust of TYPICAL['casau']; the elevator's deflection at a hobby servo's 60° per 0.1 s "
        "(10.5 rad/s) with a 20 ms lag.",
    ),
}
"""Per preset with a surface elevator: the typical actuators (the pitch channel in rad, rad/s)."""


def typical_actuators(airframe_name: str, surface: bool = False) -> Actuators:
    """The typical actuators of a preset (:data:`TYPICAL`, or :data:`TYPICAL_SURFACE` when its
    pitch action is a surface elevator's deflection); ``ValueError`` for another airframe."""
    try:
        return (TYPICAL_SURFACE if surface else TYPICAL)[airframe_name][0]
    except KeyError:
        raise ValueError(f"no typical actuators for airframe {airframe_name!r}; presets: {sorted(TYPICAL)}; "
                         "give an Actuators") from None
