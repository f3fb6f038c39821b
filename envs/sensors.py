"""Sensor noise: zero-mean white Gaussian noise on the measured state, and its presets."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from tailsitter.envs.frames import State

MAX_SENSOR_NOISE = 1e6
"""Largest accepted standard deviation (SI): beyond it a measurement carries no information and
noisy observations can overflow to inf."""


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviations of the noise on the measured state.

    Attributes:
        position: on x and z [m].
        velocity: on each world velocity component [m/s].
        pitch: on θ [rad].
        pitch_rate: on q [rad/s].
    """

    position: float = 0.0
    velocity: float = 0.0
    pitch: float = 0.0
    pitch_rate: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
                raise TypeError(f"sensor noise {f.name} must be a real number (standard deviation), got {value!r}")
            if not (math.isfinite(value) and 0 <= value <= MAX_SENSOR_NOISE):
                raise ValueError(
                    f"sensor noise {f.name} must be a standard deviation in [0, {MAX_SENSOR_NOISE:g}] (SI), got {value!r}"
                )

    @property
    def is_zero(self) -> bool:
        """Every standard deviation is zero (measurements are the true state)."""
        return self.position == self.velocity == self.pitch == self.pitch_rate == 0.0

    def measure(self, xp, state, normals) -> State:
        """``state`` (x, z, θ, vx, vz, q) plus this noise scaled from 6 standard normals (θ
        wrapped); written once for one aircraft (``xp`` floats) and many (arrays, ``normals`` six
        columns), :mod:`tailsitter.envs.xp`."""
        x, z, th, vx, vz, q = state
        n0, n1, n2, n3, n4, n5 = normals
        return State(
            x + self.position * n0,
            z + self.position * n1,
            xp.wrap_angle(th + self.pitch * n2),
            vx + self.velocity * n3,
            vz + self.velocity * n4,
            q + self.pitch_rate * n5,
        )


SENSOR_NOISE_PRESETS = {
    # Casau et al., Section VII-A: velocity 0.1 m/s, attitude 0.1 deg, angular velocity 0.05 deg/s.
    "casau": SensorNoise(velocity=0.1, pitch=math.radians(0.1), pitch_rate=math.radians(0.05)),
}


def make_sensor_noise(spec) -> SensorNoise | None:
    """``None`` | ``"casau"`` | dict of :class:`SensorNoise` fields | a :class:`SensorNoise` -> noise
    (``None`` when it is zero)."""
    if spec is None:
        return None
    if isinstance(spec, SensorNoise):
        return None if spec.is_zero else spec
    if isinstance(spec, str):
        if spec not in SENSOR_NOISE_PRESETS:
            raise ValueError(f"unknown sensor_noise preset {spec!r}; expected one of {sorted(SENSOR_NOISE_PRESETS)}")
        return SENSOR_NOISE_PRESETS[spec]
    if isinstance(spec, dict):
        known = {f.name for f in fields(SensorNoise)}
        if set(spec) - known:
            raise ValueError(f"unknown sensor_noise keys {sorted(set(spec) - known)}; expected some of {sorted(known)}")
        return make_sensor_noise(SensorNoise(**spec))
    raise ValueError(f"sensor_noise must be None, a preset name, a dict or a SensorNoise, got {spec!r}")
