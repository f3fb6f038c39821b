"""Per-aircraft randomisation for robustness sweeps and domain-randomised training.

At each reset, an env (single or vector: sub-env i seeded s + i draws what a single env seeded
s + i draws) draws its aircraft's mass, pitch inertia, aerodynamic scale, a steady wind and an
offset of the start state from a :class:`Randomization`, with a generator of its own (seeded
from the env's seed, so that the rest of the episode — start state, turbulence, sensor noise —
is exactly the un-randomised one's). The values drawn are reported in ``info["randomization"]``
at reset.

The actuators' time constants and delay (:mod:`tailsitter.envs.physics.actuators`) are drawn only
when their range is given (after every other draw, so that giving them changes nothing else), as
absolute values replacing the airframe's own.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import numpy as np

from tailsitter.envs.checks import finite
from tailsitter.envs.physics.actuators import Actuators
from tailsitter.envs.physics.native_aero import MAX_DELAY

_STATE_KEYS = ("x", "z", "theta", "vx", "vz", "q")
_ACTUATOR_KEYS = ("thrust_lag", "pitch_lag", "delay")

MAX_FACTOR = 100.0
"""Largest mass, inertia or aerodynamic factor [-] (beyond it the forces and info overflow long
before anything meaningful is simulated)."""
MAX_WIND = 100.0
"""Largest |steady wind| drawn [m/s]."""
MAX_START_WIDTH = 1e4
"""Largest start half-width (SI); the start must lie in the envelope anyway."""


def _range(name: str, value) -> tuple[float, float]:
    try:
        low, high = value
    except (TypeError, ValueError):
        raise ValueError(f"Randomization.{name} must be a (low, high) pair, got {value!r}") from None
    low, high = finite(f"Randomization.{name}[0]", low), finite(f"Randomization.{name}[1]", high)
    if low > high:
        raise ValueError(f"Randomization.{name} must have low <= high, got {value!r}")
    return low, high


@dataclass(frozen=True)
class Randomization:
    """Uniform ranges ``(low, high)`` drawn per aircraft at each reset.

    Attributes:
        mass: factor on the airframe's mass [-] (> 0).
        inertia: factor on its pitch inertia [-] (> 0).
        aero_scale: factor on every aerodynamic force [-] (> 0).
        wind_x, wind_z: a steady wind added to the task's wind [m/s], world frame.
        start: half-widths added uniformly to the start state, by key of ``x, z, theta, vx, vz,
            q`` [SI].
        thrust_lag, pitch_lag: time constants of the actuators [s] (``None``: the airframe's).
        delay: the actuators' pure delay, whole physics steps drawn uniformly in ``[low, high]``
            (``None``: the airframe's).
    """

    mass: tuple[float, float] = (1.0, 1.0)
    inertia: tuple[float, float] = (1.0, 1.0)
    aero_scale: tuple[float, float] = (1.0, 1.0)
    wind_x: tuple[float, float] = (0.0, 0.0)
    wind_z: tuple[float, float] = (0.0, 0.0)
    start: dict = field(default_factory=dict)
    thrust_lag: tuple[float, float] | None = None
    pitch_lag: tuple[float, float] | None = None
    delay: tuple[int, int] | None = None

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name == "start" or (f.name in _ACTUATOR_KEYS and getattr(self, f.name) is None):
                continue
            if f.name in _ACTUATOR_KEYS:
                low, high = _range(f.name, getattr(self, f.name))
                limit = 10.0 if f.name != "delay" else MAX_DELAY
                if not 0 <= low <= high <= limit or (f.name == "delay" and (low != int(low) or high != int(high))):
                    what = "time constants [s]" if f.name != "delay" else "whole physics steps"
                    raise ValueError(f"Randomization.{f.name} must be {what} in [0, {limit}], got {(low, high)}")
                object.__setattr__(self, f.name, (low, high) if f.name != "delay" else (int(low), int(high)))
                continue
            low, high = _range(f.name, getattr(self, f.name))
            if f.name in ("mass", "inertia", "aero_scale") and not (low > 0 and high <= MAX_FACTOR):
                raise ValueError(f"Randomization.{f.name} factors must be in (0, {MAX_FACTOR:g}], got {(low, high)}")
            if f.name in ("wind_x", "wind_z") and not max(abs(low), abs(high)) <= MAX_WIND:
                raise ValueError(f"Randomization.{f.name} must be within ±{MAX_WIND:g} m/s, got {(low, high)}")
            object.__setattr__(self, f.name, (low, high))
        if not isinstance(self.start, dict) or set(self.start) - set(_STATE_KEYS):
            raise ValueError(f"Randomization.start must be a dict with keys among {_STATE_KEYS}, got {self.start!r}")
        for key, width in self.start.items():
            if not 0 <= finite(f"Randomization.start[{key!r}]", width) <= MAX_START_WIDTH:
                raise ValueError(f"Randomization.start[{key!r}] must be a half-width in [0, {MAX_START_WIDTH:g}], "
                                 f"got {width!r}")

    @property
    def active(self) -> bool:
        """Whether anything differs from the nominal aircraft."""
        return self != Randomization()

    def draw(self, rng: np.random.Generator) -> dict[str, float]:
        """One aircraft's values: mass, inertia, aero_scale (factors), wind_x, wind_z [m/s] and
        the start offsets ``start_<key>``."""
        out = {name: float(rng.uniform(*getattr(self, name))) for name in ("mass", "inertia", "aero_scale",
                                                                            "wind_x", "wind_z")}
        for key in _STATE_KEYS:
            width = float(self.start.get(key, 0.0))
            out[f"start_{key}"] = float(rng.uniform(-width, width)) if width > 0 else 0.0
        for key in self.actuator_keys:  # last: giving them changes no other draw
            low, high = getattr(self, key)
            out[key] = float(rng.integers(low, high + 1)) if key == "delay" else float(rng.uniform(low, high))
        return out

    @property
    def actuator_keys(self) -> tuple[str, ...]:
        """The actuator values drawn (those whose range is given)."""
        return tuple(k for k in _ACTUATOR_KEYS if getattr(self, k) is not None)

    def nominal_values(self, actuators: Actuators) -> dict[str, float]:
        """The values :meth:`draw` returns for an un-randomised aircraft whose actuators are ``actuators``."""
        return {**self.nominal(), **{k: float(getattr(actuators, k)) for k in self.actuator_keys}}

    @staticmethod
    def actuators(base: Actuators, drawn: dict[str, float]) -> Actuators:
        """``base`` with the actuator values of a draw (those it holds)."""
        changes = {k: (int(drawn[k]) if k == "delay" else drawn[k]) for k in _ACTUATOR_KEYS if k in drawn}
        return replace(base, **changes) if changes else base

    @staticmethod
    def nominal() -> dict[str, float]:
        """The values of an un-randomised aircraft."""
        return {"mass": 1.0, "inertia": 1.0, "aero_scale": 1.0, "wind_x": 0.0, "wind_z": 0.0,
                **{f"start_{k}": 0.0 for k in _STATE_KEYS}}


def make_randomization(spec) -> Randomization:
    """``None`` | a dict of :class:`Randomization` fields | a :class:`Randomization`."""
    if spec is None:
        return Randomization()
    if isinstance(spec, Randomization):
        return spec
    if isinstance(spec, dict):
        known = {f.name for f in fields(Randomization)}
        if set(spec) - known:
            raise ValueError(f"unknown randomization keys {sorted(set(spec) - known)}; expected some of {sorted(known)}")
        return Randomization(**spec)
    raise ValueError(f"randomization must be None, a dict or a Randomization, got {spec!r}")


def randomization_rng(seed: int | None) -> np.random.Generator:
    """The randomisation generator of a sub-env seeded ``seed``: a stream of its own, so that the
    env's other draws are those of an un-randomised env."""
    return np.random.default_rng(None if seed is None else [int(seed), 0x7A11])
