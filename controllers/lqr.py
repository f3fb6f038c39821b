"""Casau et al.'s hover and level regulators (VI-A): linearisation, trims, Bryson weights, LQR with integral action.

Everything is in Casau's variables ξ = (u, w, q, θ, x_c, z_c) (see
:mod:`tailsitter.controllers.casau_model`) with the physical inputs μ = (T [N], τ [N·m]):
thrust along the nose and elevator moment, nose-up positive.

LQR convention (python-control ``control.lqr``): the state feedback ``μ̃ = -K [ξ̃; z]`` minimises
``J = ∫ ([ξ̃; z]ᵀ Q [ξ̃; z] + μ̃ᵀ R μ̃) dt`` for ``dξ̃/dt = A ξ̃ + B μ̃`` with the integrator states
``ż = C ξ̃`` (``control.lqr(A, B, Q, R, integral_action=C)``); ``Q, R`` come from Bryson's rule
(Casau VI-A): ``Q = diag(Δ_max⁻²)``, ``R = diag(Δμ_max⁻²)``. The paper's polytopic LPV/LMI design
(12) is not implemented: one LQR at each equilibrium.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import control
import numpy as np
from scipy.optimize import least_squares

from tailsitter.controllers.casau_model import TH, XC, ZC, NominalModel, Q, U, W
from tailsitter.envs.frames import wrap_angle


def numerical_jacobians(
    f: Callable[[np.ndarray, np.ndarray], np.ndarray], x0: np.ndarray, u0: np.ndarray, step: float = 1e-6
) -> tuple[np.ndarray, np.ndarray]:
    """A = ∂f/∂x, B = ∂f/∂u at (x0, u0) by central differences with a relative ``step`` (dimensionless).

    Units are those of f, x and u (e.g. A [1/s] and B [(unit of x)/(s · unit of u)] for ẋ = f).
    """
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


def linearize(model: NominalModel, xi0: np.ndarray, mu0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of Casau's ξ̇ = f(ξ, μ) at (ξ0, μ0): ξ0 in SI (m/s, rad/s, rad, m), μ0 = (T [N], τ [N·m]).

    A is 6×6, B is 6×2 (SI per second, per N and per N·m).
    """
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
        """Forward body velocity [m/s]."""
        return float(self.xi[U])

    @property
    def w(self) -> float:
        """Body velocity towards the belly [m/s]."""
        return float(self.xi[W])

    @property
    def theta(self) -> float:
        """Pitch θ [rad]."""
        return float(self.xi[TH])

    @property
    def speed(self) -> float:
        """|v| [m/s]."""
        return math.hypot(self.u, self.w)

    @property
    def alpha(self) -> float:
        """Angle of attack [rad]."""
        return math.atan2(self.w, self.u)

    @property
    def mu(self) -> np.ndarray:
        """Inputs (T [N], τ [N·m])."""
        return np.array([self.thrust, self.torque])


def hover_trim(model: NominalModel) -> Trim:
    """Hover: θ = π/2, v = 0, thrust = m g / efficiency [N], torque = 0 (the passive moment's)."""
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

    weight = model.airframe.weight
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
    """Bryson's rule (Casau VI-A): ``diag(Δ_max⁻²)``; every Δ_max (in its state's or input's unit) must be positive."""
    d = np.asarray(max_deviations, dtype=float)
    if d.ndim != 1 or not np.all(np.isfinite(d)) or np.any(d <= 0):
        raise ValueError(f"Bryson maximum deviations must be positive finite numbers, got {max_deviations}")
    return np.diag(d**-2)


@dataclass(frozen=True)
class RegulatorWeights:
    """Bryson maximum deviations of one LQR (Section VI-A), and its integrators.

    Attributes:
        states: indices into ξ of the regulated states (``U, W, Q, TH, XC, ZC`` of casau_model).
        state_max: their maximum deviations [m/s, m/s, rad/s, rad, m, m as the states].
        integrated: indices into ξ whose error is integrated (in that order after the states).
        integral_max: maximum deviations of the integrals [unit of the state · s].
        input_max: thrust [N], elevator moment [N·m].
        integral_limit: anti-windup clamp of each integrator [unit of the state · s] (empty: none).
    """

    states: tuple[int, ...]
    state_max: tuple[float, ...]
    integrated: tuple[int, ...]
    integral_max: tuple[float, ...]
    input_max: tuple[float, float]
    integral_limit: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        if len(self.state_max) != len(self.states) or len(self.integral_max) != len(self.integrated):
            raise ValueError("RegulatorWeights: one maximum deviation per regulated state and per integrator")
        if self.integral_limit and len(self.integral_limit) != len(self.integrated):
            raise ValueError("RegulatorWeights: one integral_limit per integrator (or none)")
        if not set(self.integrated) <= set(self.states):
            raise ValueError(f"RegulatorWeights: integrated states {self.integrated} must be regulated {self.states}")


HOVER_WEIGHTS = RegulatorWeights(
    states=(U, W, Q, TH, XC, ZC),
    state_max=(1.0, 1.0, 0.5, math.radians(5.0), 1.0, 1.0),
    integrated=(XC, ZC),
    integral_max=(3.0, 3.0),
    input_max=(4.0, 0.3),
    integral_limit=(5.0, 5.0),
)
"""Hover: every state, the x and z position errors integrated (ours, Bryson's rule)."""

LEVEL_WEIGHTS = RegulatorWeights(
    states=(U, W, Q, TH, ZC),
    state_max=(1.0, 1.0, 0.5, math.radians(5.0), 1.0),
    integrated=(ZC, U),
    integral_max=(3.0, 3.0),
    input_max=(2.0, 0.3),
    integral_limit=(5.0, 5.0),
)
"""Level: all but x_c (translation invariant), the altitude and forward-speed errors integrated (ours)."""


@dataclass(frozen=True)
class LinearRegulator:
    """A trim, its weights (regulated rows of ξ, integrators) and the LQR gain K.

    ``gain``: K, shape (2, len(states) + len(integrated)), in N and N·m per unit of each state and
    integral; ``poles``: the closed loop's eigenvalues [1/s] (with the integrators).
    """

    trim: Trim
    weights: RegulatorWeights
    gain: np.ndarray
    poles: np.ndarray

    @property
    def states(self) -> tuple[int, ...]:
        """Indices into ξ of the regulated states."""
        return self.weights.states

    @property
    def integrated(self) -> tuple[int, ...]:
        """Indices into ξ whose error is integrated."""
        return self.weights.integrated

    def command(self, xi: np.ndarray, reference: np.ndarray, integrals: np.ndarray, dt: float) -> tuple[float, float, np.ndarray]:
        """``μ = μ_eq - K [ξ̃; z]`` after one step of the integrators (anti-windup clamped).

        Args:
            xi, reference: Casau states ξ and ξ_ref (SI; the pitch error is wrapped).
            integrals: the integrator states z [unit · s] before this step.
            dt: control period [s].

        Returns:
            (thrust [N], elevator moment [N·m], the integrators after the step).
        """
        err = xi - reference
        err[TH] = wrap_angle(err[TH])
        z = integrals + err[list(self.integrated)] * dt
        if self.weights.integral_limit:
            lim = np.asarray(self.weights.integral_limit)
            z = np.clip(z, -lim, lim)
        mu = self.trim.mu - self.gain @ np.concatenate([err[list(self.states)], z])
        return float(mu[0]), float(mu[1]), z


def design_regulator(model: NominalModel, trim: Trim, weights: RegulatorWeights) -> LinearRegulator:
    """LQR at ``trim`` on the ξ rows ``weights.states`` with integrators of the rows ``weights.integrated``.

    ``control.lqr(A, B, Q, R, integral_action=C)`` with ``C`` selecting the integrated rows, Q and R
    from Bryson's rule. Raises ``ValueError`` when the regulated rows depend on omitted ones, when
    the system with its integrators is not controllable, or when the closed loop is not stable.
    """
    a_full, b_full = linearize(model, trim.xi, trim.mu)
    idx = list(weights.states)
    a = a_full[np.ix_(idx, idx)]
    b = b_full[idx, :]
    # Rows not regulated (e.g. x_c) must not feed back into the regulated ones.
    others = [i for i in range(a_full.shape[0]) if i not in idx]
    if others and np.max(np.abs(a_full[np.ix_(idx, others)])) > 1e-9:
        raise ValueError(f"regulated states {idx} depend on the omitted states {others}")
    c_int = np.zeros((len(weights.integrated), len(idx)))
    for row, i in enumerate(weights.integrated):
        c_int[row, idx.index(i)] = 1.0
    # (A, B) with integrators ż = C ξ̃ is controllable iff (A, B) is and [[A, B], [C, 0]] has full row rank.
    n, k = len(idx), len(weights.integrated)
    pbh = np.block([[a, b], [c_int, np.zeros((k, b.shape[1]))]])
    if np.linalg.matrix_rank(control.ctrb(a, b)) < n or np.linalg.matrix_rank(pbh) < n + k:
        raise ValueError("the linearised system with its integrators is not controllable")
    q = bryson(list(weights.state_max) + list(weights.integral_max))
    r = bryson(weights.input_max)
    gain, _, poles = control.lqr(a, b, q, r, integral_action=c_int)
    if not np.all(np.real(poles) < 0):
        raise ValueError(f"LQR closed loop is not stable: poles {poles}")
    return LinearRegulator(trim, weights, np.asarray(gain), np.asarray(poles))


__all__ = [
    "HOVER_WEIGHTS", "LEVEL_WEIGHTS", "LinearRegulator", "RegulatorWeights", "Trim", "bryson", "design_regulator",
    "hover_trim", "level_trim", "linearize", "numerical_jacobians",
]
