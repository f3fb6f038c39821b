"""Linearisation, trim and LQR helpers for the hover and level controllers of Casau et al. (VI-A).

Everything is in Casau's variables ξ = (u, w, q, θ, x_c, z_c) (see
:mod:`tailsitter.controllers.casau_model`) with the physical inputs μ = (T [N], τ [N·m]):
thrust along the nose and elevator moment, nose-up positive.

LQR convention (python-control ``control.lqr``): the state feedback ``μ̃ = -K ξ̃`` minimises
``J = ∫ (ξ̃ᵀ Q ξ̃ + μ̃ᵀ R μ̃) dt`` for ``dξ̃/dt = A ξ̃ + B μ̃``; ``Q, R`` come from Bryson's rule
(Casau VI-A): ``Q = diag(Δξ_max⁻²)``, ``R = diag(Δμ_max⁻²)``. The paper's polytopic LPV/LMI design
(12) is not implemented: one LQR at each equilibrium.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import control
import numpy as np
from scipy.optimize import least_squares

from .casau_model import NominalModel, TH, U, W


def numerical_jacobians(
    f: Callable[[np.ndarray, np.ndarray], np.ndarray], x0, u0, step: float = 1e-6
) -> tuple[np.ndarray, np.ndarray]:
    """A = ∂f/∂x, B = ∂f/∂u at (x0, u0) by central differences with a relative ``step``."""
    x0 = np.asarray(x0, dtype=float)
    u0 = np.asarray(u0, dtype=float)
    n, m = x0.size, u0.size
    a = np.zeros((n, n))
    b = np.zeros((n, m))
    for i in range(n):
        h = step * max(1.0, abs(x0[i]))
        dx = np.zeros(n)
        dx[i] = h
        a[:, i] = (f(x0 + dx, u0) - f(x0 - dx, u0)) / (2 * h)
    for j in range(m):
        h = step * max(1.0, abs(u0[j]))
        du = np.zeros(m)
        du[j] = h
        b[:, j] = (f(x0, u0 + du) - f(x0, u0 - du)) / (2 * h)
    return a, b


def linearize(model: NominalModel, xi0, mu0) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of Casau's ξ̇ = f(ξ, μ) at (ξ0, μ0); μ = (T [N], τ [N·m]). A is 6×6, B is 6×2."""
    return numerical_jacobians(lambda x, u: model.casau_derivatives(x, u[0], u[1]), xi0, mu0)


@dataclass(frozen=True)
class Trim:
    """An equilibrium (trimming trajectory) in Casau's variables.

    ``xi`` = (u, w, q, θ, x_c, z_c) with x_c = z_c = 0 (the model is translation invariant);
    ``thrust`` [N], ``torque`` [N·m] (elevator); ``speed`` = |v| [m/s]; ``alpha`` [rad].
    """

    xi: np.ndarray
    thrust: float
    torque: float

    @property
    def u(self) -> float:
        return float(self.xi[U])

    @property
    def w(self) -> float:
        return float(self.xi[W])

    @property
    def theta(self) -> float:
        return float(self.xi[TH])

    @property
    def speed(self) -> float:
        return math.hypot(self.u, self.w)

    @property
    def alpha(self) -> float:
        return math.atan2(self.w, self.u)

    @property
    def mu(self) -> np.ndarray:
        return np.array([self.thrust, self.torque])


def hover_trim(model: NominalModel) -> Trim:
    """Hover: θ = π/2, v = 0, thrust = m g / efficiency, torque = 0."""
    xi = np.array([0.0, 0.0, 0.0, math.pi / 2, 0.0, 0.0])
    thrust = model.thrust_for(model.gravity)
    return Trim(xi, thrust, model.torque_for(0.0, xi))


def level_trim(model: NominalModel, theta: float | None = None, speed: float | None = None) -> Trim:
    """Level flight (horizontal velocity, q = 0) at a given pitch θ [rad] or a given speed [m/s].

    Solves the two force equations for (speed, T) or (θ, T); the elevator moment then cancels the
    passive moment. Raises ``ValueError`` when neither or both are given, or when no trim exists.
    """
    if (theta is None) == (speed is None):
        raise ValueError("level_trim needs exactly one of theta [rad] or speed [m/s]")

    def xi_of(th: float, v: float) -> np.ndarray:
        # horizontal world velocity (v, 0): u = v cos θ, w = -v·b = v sin θ
        return np.array([v * math.cos(th), v * math.sin(th), 0.0, th, 0.0, 0.0])

    def residual(p):
        th, v = (theta, p[0]) if theta is not None else (p[0], speed)
        d = model.casau_derivatives(xi_of(th, v), p[1], 0.0)
        return [d[U] / model.gravity, d[W] / model.gravity]

    weight = model.mass * model.gravity
    if theta is not None:
        if not (0.0 < theta < math.radians(60.0)):
            raise ValueError(f"level trim pitch must be in (0, 60°) rad, got {theta}")
        guesses = [(v, 0.3 * weight) for v in (8.0, 12.0, 16.0, 25.0)]
        bounds = ([0.5, 0.0], [200.0, 20 * weight])
    else:
        if not (speed > 0 and math.isfinite(speed)):
            raise ValueError(f"level trim speed must be positive and finite, got {speed}")
        guesses = [(math.radians(a), 0.3 * weight) for a in (3.0, 8.0, 15.0, 30.0)]
        bounds = ([math.radians(-10.0), 0.0], [math.radians(80.0), 20 * weight])
    best = None
    for guess in guesses:
        sol = least_squares(residual, guess, bounds=bounds, xtol=1e-14, ftol=1e-14, gtol=1e-14)
        if best is None or sol.cost < best.cost:
            best = sol
    if best.cost > 1e-16:
        raise ValueError(f"no level trim found (theta={theta}, speed={speed}); residual {math.sqrt(2 * best.cost)}")
    th, v = (theta, best.x[0]) if theta is not None else (best.x[0], speed)
    xi = xi_of(th, v)
    return Trim(xi, float(best.x[1]), model.torque_for(0.0, xi))


def bryson(max_deviations: Sequence[float]) -> np.ndarray:
    """Bryson's rule (Casau VI-A): ``diag(Δ_max⁻²)``; every Δ_max must be positive."""
    d = np.asarray(max_deviations, dtype=float)
    if d.ndim != 1 or not np.all(np.isfinite(d)) or np.any(d <= 0):
        raise ValueError(f"Bryson maximum deviations must be positive finite numbers, got {max_deviations}")
    return np.diag(d**-2)


def augment_with_integrators(a: np.ndarray, b: np.ndarray, c_int: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Append integrator states ``ż_i = C_int ξ̃`` to (A, B): returns the augmented (A, B)."""
    n, m = b.shape
    k = c_int.shape[0]
    a_aug = np.zeros((n + k, n + k))
    a_aug[:n, :n] = a
    a_aug[n:, :n] = c_int
    b_aug = np.vstack([b, np.zeros((k, m))])
    return a_aug, b_aug


def lqr_gain(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """K of ``μ̃ = -K ξ̃`` minimising ``∫ ξ̃ᵀQξ̃ + μ̃ᵀRμ̃ dt`` (``control.lqr``); checks stability."""
    k, _, poles = control.lqr(a, b, q, r)
    if not np.all(np.real(poles) < 0):
        raise ValueError(f"LQR closed loop is not stable: poles {poles}")
    return np.asarray(k)


@dataclass(frozen=True)
class LinearRegulator:
    """A trim, the rows of ξ it feeds back, its integrators, and the gain.

    ``states``: indices into ξ of the regulated states; ``integrated``: indices into ξ whose error
    is integrated (in that order after the regulated states); ``gain``: K, shape
    (2, len(states) + len(integrated)).
    """

    trim: Trim
    states: tuple[int, ...]
    integrated: tuple[int, ...]
    gain: np.ndarray
    poles: np.ndarray


def design_regulator(
    model: NominalModel,
    trim: Trim,
    states: Sequence[int],
    state_max: Sequence[float],
    integrated: Sequence[int],
    integral_max: Sequence[float],
    input_max: Sequence[float],
) -> LinearRegulator:
    """LQR at ``trim`` on the ξ rows ``states`` plus integrators of the ξ rows ``integrated``.

    ``state_max``, ``integral_max`` [units of the state · s], ``input_max`` [N, N·m]: Bryson
    maximum deviations. Raises ``ValueError`` when the pair is not controllable.
    """
    a_full, b_full = linearize(model, trim.xi, trim.mu)
    idx = list(states)
    a = a_full[np.ix_(idx, idx)]
    b = b_full[idx, :]
    # Rows not regulated (e.g. x_c) must not feed back into the regulated ones.
    others = [i for i in range(a_full.shape[0]) if i not in idx]
    if others and np.max(np.abs(a_full[np.ix_(idx, others)])) > 1e-9:
        raise ValueError(f"regulated states {idx} depend on the omitted states {others}")
    c_int = np.zeros((len(integrated), len(idx)))
    for row, i in enumerate(integrated):
        c_int[row, idx.index(i)] = 1.0
    a_aug, b_aug = augment_with_integrators(a, b, c_int)
    ctrb = control.ctrb(a_aug, b_aug)
    if np.linalg.matrix_rank(ctrb) < a_aug.shape[0]:
        raise ValueError("the linearised system with its integrators is not controllable")
    q = bryson(list(state_max) + list(integral_max))
    r = bryson(input_max)
    k = lqr_gain(a_aug, b_aug, q, r)
    poles = np.linalg.eigvals(a_aug - b_aug @ k)
    return LinearRegulator(trim, tuple(idx), tuple(integrated), k, poles)


__all__ = [
    "LinearRegulator", "Trim", "augment_with_integrators", "bryson", "design_regulator", "hover_trim",
    "level_trim", "linearize", "lqr_gain", "numerical_jacobians",
]
