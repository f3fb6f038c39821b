"""Casau et al.'s reference maneuvers (Section V) and the reference trajectory v*(t) by inversion of the nominal model (8)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from tailsitter.controllers.casau_model import NominalModel, U, W


def smooth_step(s: float) -> tuple[float, float, float]:
    """g(s) = 1 - e^{-s}(1 + s) for s ≥ 0 (0 before), and its first two derivatives (s dimensionless)."""
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    e = math.exp(-s)
    return 1.0 - e * (1.0 + s), s * e, (1.0 - s) * e


@dataclass(frozen=True)
class Maneuver:
    """Casau Section V: ``a*(t) = a0 + (a∞ - a0) e^{-Φ(t-t_a)} (e^{Φ(t-t_a)} - Φ(t-t_a) - 1)``.

    Defaults are Fig. 7's hover-to-level maneuver; ``u_inf`` [m/s] and ``theta_inf`` [rad] of
    ``None`` mean "the level trim of the model" (filled in by the controller: :meth:`completed`).

    Attributes:
        u0, u_inf: initial and final forward body velocity u* [m/s] (> 0, Proposition 4).
        phi_u: Φ_u [1/s]; t_u: start of the u* maneuver [s].
        theta0, theta_inf: initial and final pitch θ* [rad].
        phi_theta: Φ_θ [1/s]; t_theta: start of the θ* maneuver [s].
    """

    u0: float = 1.0
    u_inf: float | None = None
    phi_u: float = 1.0
    t_u: float = 0.0
    theta0: float = math.pi / 2
    theta_inf: float | None = None
    phi_theta: float = 0.7
    t_theta: float = 0.1

    def __post_init__(self) -> None:
        for name in ("phi_u", "phi_theta"):
            if not (getattr(self, name) > 0 and math.isfinite(getattr(self, name))):
                raise ValueError(f"maneuver {name} must be a positive rate [1/s], got {getattr(self, name)}")
        if self.u0 <= 0 or (self.u_inf is not None and self.u_inf <= 0):
            raise ValueError("the maneuver needs u*(t) > 0 (Proposition 4): u0 and u_inf must be positive")

    def completed(self, u_inf: float, theta_inf: float) -> Maneuver:
        """This maneuver with its unset end point taken from ``u_inf`` [m/s], ``theta_inf`` [rad]."""
        return Maneuver(
            u0=self.u0, u_inf=u_inf if self.u_inf is None else self.u_inf, phi_u=self.phi_u, t_u=self.t_u,
            theta0=self.theta0, theta_inf=theta_inf if self.theta_inf is None else self.theta_inf,
            phi_theta=self.phi_theta, t_theta=self.t_theta,
        )

    def u(self, t: float) -> tuple[float, float]:
        """(u*, u̇*) [m/s, m/s²] at maneuver time t [s]."""
        g0, g1, _ = smooth_step(self.phi_u * (t - self.t_u))
        du = self.u_inf - self.u0
        return self.u0 + du * g0, du * self.phi_u * g1

    def theta(self, t: float) -> tuple[float, float, float]:
        """(θ*, q* = θ̇*, q̇* = θ̈*) [rad, rad/s, rad/s²] at maneuver time t [s]."""
        g0, g1, g2 = smooth_step(self.phi_theta * (t - self.t_theta))
        d = self.theta_inf - self.theta0
        return self.theta0 + d * g0, d * self.phi_theta * g1, d * self.phi_theta**2 * g2


class ReferenceTrajectory:
    """v*(t) = (ξ*(t), T*(t), τ*(t)) by inversion of the nominal model (8) along a maneuver.

    w*(t) integrates ẇ = h_w(u*, w, q*, θ*) from ``w0`` [m/s]; T* = m (u̇* - h_u)/η (η the
    slipstream thrust efficiency), τ* = I θ̈* - M_passive (elevator moment). After ``horizon``
    seconds the reference holds its final value.
    """

    def __init__(self, model: NominalModel, maneuver: Maneuver, w0: float = 0.0, horizon: float = 30.0):
        if maneuver.u_inf is None or maneuver.theta_inf is None:
            raise ValueError("maneuver u_inf and theta_inf must be set before building a reference")
        self.model = model
        self.maneuver = maneuver
        self.horizon = float(horizon)

        def rhs(t, y):
            u, _ = maneuver.u(t)
            th, q, _ = maneuver.theta(t)
            return [model.h_uw(u, y[0], q, th)[1]]

        sol = solve_ivp(rhs, (0.0, self.horizon), [float(w0)], dense_output=True, max_step=0.05, rtol=1e-8, atol=1e-10)
        if not sol.success:
            raise ValueError(f"reference inversion failed: {sol.message}")
        self._w = sol.sol

    def __call__(self, t: float) -> tuple[np.ndarray, float, float]:
        """(ξ* = (u*, w*, q*, θ*, 0, 0), T* [N], τ* [N·m]) at maneuver time t [s]."""
        t = min(max(t, 0.0), self.horizon)
        u, du = self.maneuver.u(t)
        th, q, dq = self.maneuver.theta(t)
        w = float(self._w(t)[0])
        hu, _ = self.model.h_uw(u, w, q, th)
        xi = np.array([u, w, q, th, 0.0, 0.0])
        return xi, self.model.thrust_for(du - hu), self.model.torque_for(dq, xi)

    def pitch_acceleration(self, t: float) -> float:
        """q̇* = θ̈* [rad/s²] at maneuver time t [s] (held after the horizon)."""
        return self.maneuver.theta(min(max(t, 0.0), self.horizon))[2]

    def alpha(self, t: float) -> float:
        """α*(t) = atan2(w*, u*) [rad] at maneuver time t [s]."""
        xi, _, _ = self(t)
        return math.atan2(xi[W], xi[U])
