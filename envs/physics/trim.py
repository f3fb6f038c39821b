"""Level-flight trim of an airframe: the pitch, thrust and torque that hold a speed at constant altitude.

Solved on the plant's own equations (:func:`tailsitter.envs.physics.wrench.state_derivative`, the
compiled aerodynamics): with the world velocity ``(V, 0)`` in calm air and no pitch rate, the
accelerations ``(dvx/dt, dvz/dt, dq/dt)`` vanish. Units SI, frames of :mod:`tailsitter.envs.frames`
(θ from the horizontal, nose-up positive).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from tailsitter.envs.physics.airframes import Airframe
from tailsitter.envs.physics.wrench import state_derivative


@dataclass(frozen=True)
class LevelTrim:
    """Steady level flight at ``speed`` [m/s]: pitch ``theta`` [rad] (= α in calm air), ``thrust``
    [N] along the nose, ``torque`` [N·m] (the pitch moment that balances the aerodynamic one)."""

    speed: float
    theta: float
    thrust: float
    torque: float


def _newton(residual, u: np.ndarray, iterations: int = 50) -> np.ndarray | None:
    """A root of ``residual`` (3 equations, 3 unknowns) by Newton's method with a central-difference
    Jacobian and step halving; None when it does not converge to 1e-12."""
    r = residual(u)
    for _ in range(iterations):
        if np.max(np.abs(r)) < 1e-12:
            return u
        h = 1e-7
        jacobian = np.column_stack([(residual(u + h * e) - residual(u - h * e)) / (2 * h) for e in np.eye(3)])
        try:
            step = np.linalg.solve(jacobian, -r)
        except np.linalg.LinAlgError:
            return None
        for _ in range(30):  # halve the step until the residual decreases
            trial = u + step
            r_trial = residual(trial)
            if np.all(np.isfinite(r_trial)) and np.linalg.norm(r_trial) < np.linalg.norm(r):
                break
            step = 0.5 * step
        else:
            return None
        u, r = trial, r_trial
    return u if np.max(np.abs(r)) < 1e-12 else None


@lru_cache(maxsize=32)
def level_trim(airframe: Airframe, speed: float) -> LevelTrim:
    """The level-flight trim of ``airframe`` at ``speed`` [m/s] (cached).

    Raises:
        ValueError: the airframe has no lifting surfaces, or no trim within its thrust and torque
            bounds (and |θ| < 60°) holds that speed.
    """
    if not airframe.surfaces:
        raise ValueError(f"airframe {airframe.name!r} has no lifting surfaces: it has no level-flight trim")
    if not (math.isfinite(speed) and speed > 0):
        raise ValueError(f"trim speed must be a positive number of m/s, got {speed!r}")
    scale = np.array([1.0, airframe.weight, max(airframe.torque_max, 1e-3)])

    def residual(u):
        theta, thrust, torque = u * scale
        d = state_derivative(airframe, np.array([0.0, 0.0, theta, speed, 0.0, 0.0]), thrust, torque)
        return np.array([d[3] / airframe.gravity, d[4] / airframe.gravity,
                         d[5] * airframe.inertia_yy / scale[2]])

    best = None
    for theta0 in np.radians([5.0, 10.0, 20.0, 40.0]):  # the low-α branch first
        u = _newton(residual, np.array([theta0, 0.3, 0.0]))
        if u is not None:
            best = u * scale
            break
    if best is None:
        raise ValueError(f"airframe {airframe.name!r}: no level-flight trim found at {speed} m/s")
    theta, thrust, torque = (float(v) for v in best)
    if not (abs(theta) < math.radians(60.0) and airframe.thrust_min <= thrust <= airframe.thrust_max
            and abs(torque) <= airframe.torque_max):
        raise ValueError(f"airframe {airframe.name!r}: the level trim at {speed} m/s (θ = {math.degrees(theta):.1f}°, "
                         f"T = {thrust:.2f} N, τ = {torque:.3f} N·m) is outside its bounds")
    return LevelTrim(float(speed), theta, thrust, torque)
