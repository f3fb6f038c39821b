"""Casau, Cabecinhas, Silvestre: hybrid hover / transition / level / recovery controller.

The hybrid automaton of Section IV (Fig. 5) with four modes and the edges
(H, X), (X, L), (L, X), (X, H), (H, R), (X, R), (L, R), (R, H):

- ``hover`` (H) and ``level`` (L): LQR at the hover and level equilibria with integrator states
  (Section VI-A; :mod:`tailsitter.controllers.lqr`). Hover integrates the x and z position errors,
  level integrates the altitude and forward-speed errors.
- ``transition`` (X): the tracking law (14) ``τ_u = τ_u* - k_u ũ``, ``τ_q = τ_q* - k_θ(θ̃ + k_q q̃)``
  around the reference maneuver u*(t), θ*(t) of Section V, whose w*(t) and inputs come from
  inverting the nominal model (8).
- ``recovery`` (R): the backstepping law (26) with the gains of Section VII-A.

Units and frames: the controller works in Casau's variables ξ = (u, w, q, θ, x_c, z_c) (body
velocities along the nose and towards the belly, NED position), converted from the observation
in ONE place (:func:`tailsitter.controllers.casau_model.world_to_casau_state`). The paper's
specific inputs τ_u = T_eff/m [m/s²] and τ_q [rad/s²] become the action
``[thrust (N), elevator moment (N·m)]`` through the nominal model, which cancels the passive
pitching moment of the stabiliser (``torque = I τ_q - M_passive(ξ)``) and the slipstream drag.

Choices the paper leaves open (ours, stated once here):

- Guard sets are balls in a scaled Euclidean norm of the error (ũ, w̃, q̃, θ̃) only (not of the
  inputs, not of the position); the scales and radii are in :class:`GuardConfig`. ε = 2 (paper)
  is the transition tracking-error radius in SI units (m/s, rad/s, rad).
- The transition starts when the hover controller has held the state inside the lower hover
  ball for ``hover_dwell`` seconds and the error to v*(0) is below ε0; ε0 covers the 1 m/s
  between hover (u = 0) and the maneuver's u0 = 1 m/s (Fig. 7).
- u∞ and θ∞ of the maneuver are our model's level trim (θ = 10°).
- σ(s) = tanh(s); the removable singularities of (26d) are evaluated in closed form; q̇* is the
  derivative of q* along the nominal model.
- The recovery gains' names in VII-A are read as k_u → k_z, k_w → k_x, λ_u → λ_z, λ_w → λ_x
  (in hover the body u axis is vertical and w horizontal; λ_x ∈ (0, π/2), λ_z ∈ (0, 1)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from tailsitter.envs.physics.airframes import Airframe, get_airframe
from tailsitter.envs.frames import wrap_angle
from tailsitter.envs.layout import ObservationLayout
from .base import Policy
from .casau_model import Q, TH, U, W, XC, ZC, NominalModel, casau_to_world_state, world_to_casau_state
from .lqr import LinearRegulator, Trim, design_regulator, hover_trim, level_trim

HOVER, TRANSITION, LEVEL, RECOVERY = "hover", "transition", "level", "recovery"
MODES = (HOVER, TRANSITION, LEVEL, RECOVERY)
EDGES = frozenset({
    (HOVER, TRANSITION), (TRANSITION, LEVEL), (LEVEL, TRANSITION), (TRANSITION, HOVER),
    (HOVER, RECOVERY), (TRANSITION, RECOVERY), (LEVEL, RECOVERY), (RECOVERY, HOVER),
})
"""The automaton's edges, Section IV-2."""


# --- reference maneuvers (Section V) -----------------------------------------------------------


def _smooth_step(s: float) -> tuple[float, float, float]:
    """g(s) = 1 - e^{-s}(1 + s) for s ≥ 0 (0 before), and its first two derivatives."""
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    e = math.exp(-s)
    return 1.0 - e * (1.0 + s), s * e, (1.0 - s) * e


@dataclass(frozen=True)
class Maneuver:
    """Casau Section V: ``a*(t) = a0 + (a∞ - a0) e^{-Φ(t-t_a)} (e^{Φ(t-t_a)} - Φ(t-t_a) - 1)``.

    Defaults are Fig. 7's hover-to-level maneuver; ``u_inf`` [m/s] and ``theta_inf`` [rad] of
    ``None`` mean "the level trim of the model" (filled in by the controller). Times in s, rates
    in 1/s, angles in rad.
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

    def u(self, t: float) -> tuple[float, float]:
        """(u*, u̇*) [m/s, m/s²] at maneuver time t [s]."""
        g0, g1, _ = _smooth_step(self.phi_u * (t - self.t_u))
        du = self.u_inf - self.u0
        return self.u0 + du * g0, du * self.phi_u * g1

    def theta(self, t: float) -> tuple[float, float, float]:
        """(θ*, q* = θ̇*, q̇* = θ̈*) [rad, rad/s, rad/s²] at maneuver time t [s]."""
        g0, g1, g2 = _smooth_step(self.phi_theta * (t - self.t_theta))
        d = self.theta_inf - self.theta0
        return self.theta0 + d * g0, d * self.phi_theta * g1, d * self.phi_theta**2 * g2


class ReferenceTrajectory:
    """v*(t) = (ξ*(t), T*(t), τ*(t)) by inversion of the nominal model (8) along a maneuver.

    w*(t) integrates ẇ = h_w(u*, w, q*, θ*) from ``w0``; T* = m (u̇* - h_u)/η (η the slipstream
    thrust efficiency), τ* = I θ̈* - M_passive (elevator moment). After ``horizon`` seconds the
    reference holds its final value.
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

    def alpha(self, t: float) -> float:
        """α*(t) = atan2(w*, u*) [rad]."""
        xi, _, _ = self(t)
        return math.atan2(xi[W], xi[U])


# --- configuration ---------------------------------------------------------------------------


@dataclass(frozen=True)
class TransitionGains:
    """Casau (14), Section VII-A: k_θ [1/s²], k_u [1/s], k_q [s]."""

    k_theta: float = 10.0
    k_u: float = 10.0
    k_q: float = 1.0


@dataclass(frozen=True)
class RecoveryGains:
    """Casau (26), Section VII-A (see the module docstring for the name mapping)."""

    gamma1: float = 0.001
    gamma2: float = 30.0
    k_Theta: float = 0.1
    k_q: float = 2.0
    k_z: float = 1.0
    k_x: float = 0.1
    lambda_z: float = 0.5
    lambda_x: float = math.pi / 4

    def __post_init__(self) -> None:
        if not (0 < self.lambda_x < math.pi / 2 and 0 < self.lambda_z < 1):
            raise ValueError(f"need λ_x in (0, π/2) and λ_z in (0, 1) (Lemma 8), got {self.lambda_x}, {self.lambda_z}")
        for name in ("gamma1", "gamma2", "k_Theta", "k_q", "k_z", "k_x"):
            if not getattr(self, name) > 0:
                raise ValueError(f"recovery gain {name} must be positive, got {getattr(self, name)}")


@dataclass(frozen=True)
class RegulatorWeights:
    """Bryson maximum deviations of one LQR (Section VI-A): states in the order of ``states``."""

    states: tuple[int, ...]
    state_max: tuple[float, ...]
    integrated: tuple[int, ...]
    integral_max: tuple[float, ...]
    input_max: tuple[float, float]  # thrust [N], elevator moment [N·m]
    integral_limit: tuple[float, ...] = ()  # anti-windup clamp of each integrator [unit · s]


HOVER_WEIGHTS = RegulatorWeights(
    states=(U, W, Q, TH, XC, ZC),
    state_max=(1.0, 1.0, 0.5, math.radians(5.0), 1.0, 1.0),
    integrated=(XC, ZC),
    integral_max=(3.0, 3.0),
    input_max=(4.0, 0.3),
    integral_limit=(5.0, 5.0),
)
LEVEL_WEIGHTS = RegulatorWeights(
    states=(U, W, Q, TH, ZC),
    state_max=(1.0, 1.0, 0.5, math.radians(5.0), 1.0),
    integrated=(ZC, U),
    integral_max=(3.0, 3.0),
    input_max=(2.0, 0.3),
    integral_limit=(5.0, 5.0),
)


@dataclass(frozen=True)
class GuardConfig:
    """Guard sets (Section IV-5) as balls of ``‖(ũ/s_u, w̃/s_w, q̃/s_q, θ̃/s_θ)‖₂``.

    ``scales``: (s_u [m/s], s_w [m/s], s_q [rad/s], s_θ [rad]) of the hover and level balls;
    hover_low/high = h, h̄; level_low/high = l, l̄ (dimensionless, low < high: hysteresis);
    ``epsilon0`` and ``epsilon`` (transition start and tracking radii) use SI units (scales 1).
    ``hover_dwell`` [s]: time inside the lower hover ball before a transition may start.
    """

    scales: tuple[float, float, float, float] = (1.0, 1.0, 0.5, math.radians(10.0))
    hover_low: float = 1.0
    hover_high: float = 4.0
    level_low: float = 1.0
    level_high: float = 4.0
    epsilon0: float = 1.5
    epsilon: float = 2.0
    hover_dwell: float = 2.0

    def __post_init__(self) -> None:
        if not (0 < self.hover_low < self.hover_high and 0 < self.level_low < self.level_high):
            raise ValueError("guard radii need 0 < low < high (hysteresis) for hover and level")
        if not (0 < self.epsilon0 < self.epsilon):
            raise ValueError(f"need 0 < epsilon0 < epsilon, got {self.epsilon0}, {self.epsilon}")
        if any(not s > 0 for s in self.scales) or len(self.scales) != 4:
            raise ValueError(f"guard scales must be four positive numbers, got {self.scales}")


@dataclass(frozen=True)
class CasauConfig:
    """Everything the hybrid controller needs.

    ``dt`` [s]: control period (the controller's clock); ``level_pitch`` [rad]: θ of the level
    trim (paper: 10°); ``target``: the mode the automaton drives to (``"level"`` or ``"hover"``,
    changeable in flight with :meth:`CasauController.set_target`); ``back_maneuver``: the level ->
    hover maneuver (None: ours, see :class:`CasauController`); ``position_error_limit`` [m]: on
    the Hover task the hover regulator tracks the task's hover point (from ``x_error``,
    ``z_error``) with the error limited to this (our addition; elsewhere, as in the paper, the
    regulators hold the position where their mode was entered).
    """

    airframe: Airframe
    dt: float = 0.02
    level_pitch: float = math.radians(10.0)
    target: str = LEVEL
    maneuver: Maneuver = field(default_factory=Maneuver)
    back_maneuver: Maneuver | None = None
    transition: TransitionGains = field(default_factory=TransitionGains)
    recovery: RecoveryGains = field(default_factory=RecoveryGains)
    guards: GuardConfig = field(default_factory=GuardConfig)
    hover_weights: RegulatorWeights = HOVER_WEIGHTS
    level_weights: RegulatorWeights = LEVEL_WEIGHTS
    initial_mode: str | None = None  # None: chosen from the first observation
    position_error_limit: float = 2.0

    def __post_init__(self) -> None:
        if not (self.position_error_limit > 0 and math.isfinite(self.position_error_limit)):
            raise ValueError(f"position_error_limit must be a positive number of metres, got {self.position_error_limit}")
        if not (self.dt > 0 and math.isfinite(self.dt)):
            raise ValueError(f"dt must be a positive number of seconds, got {self.dt}")
        if self.target not in (LEVEL, HOVER):
            raise ValueError(f"target must be 'level' or 'hover', got {self.target!r}")
        if self.initial_mode is not None and self.initial_mode not in MODES:
            raise ValueError(f"initial_mode must be one of {MODES} or None, got {self.initial_mode!r}")


# --- the controller ---------------------------------------------------------------------------


class CasauController(Policy):
    """Casau et al.'s hybrid automaton as a :class:`Policy`.

    ``mode`` is the current mode (``hover``, ``transition``, ``level``, ``recovery``);
    ``mode_history`` lists ``(time [s], mode)`` at every switch (the first entry at t = 0).
    """

    #: the controller's trims, guards and gains are designed for the casau airframe
    env_kwargs = {"airframe": "casau"}

    def __init__(self, config: CasauConfig, layout: ObservationLayout):
        for name in ("x", "z", "cos_theta", "sin_theta", "vx", "vz", "q"):
            layout.index(name)  # ValueError if the layout lacks the state block
        self.config = config
        self.layout = layout
        self.model = NominalModel(config.airframe)
        af = config.airframe
        self.thrust_bounds = (af.thrust_min, af.thrust_max)
        self.torque_bound = af.torque_max
        self.hover_trim: Trim = hover_trim(self.model)
        self.level_trim: Trim = level_trim(self.model, theta=config.level_pitch)
        self.hover_lqr = self._design(self.hover_trim, config.hover_weights)
        self.level_lqr = self._design(self.level_trim, config.level_weights)
        m = config.maneuver
        self.maneuver = Maneuver(
            u0=m.u0, u_inf=self.level_trim.u if m.u_inf is None else m.u_inf, phi_u=m.phi_u, t_u=m.t_u,
            theta0=m.theta0, theta_inf=self.level_trim.theta if m.theta_inf is None else m.theta_inf,
            phi_theta=m.phi_theta, t_theta=m.t_theta,
        )
        self.reference_to_level = ReferenceTrajectory(self.model, self.maneuver, w0=0.0)
        # Level -> hover (Section V: "a pitch up maneuver at constant forward speed"; the speed is
        # brought down to u = 1 m/s only once the nose is nearly up). Default parameters are ours.
        back = config.back_maneuver or Maneuver(
            u0=self.level_trim.u, u_inf=1.0, phi_u=1.0, t_u=3.0,
            theta0=self.level_trim.theta, theta_inf=math.pi / 2, phi_theta=0.7, t_theta=0.0,
        )
        self.reference_to_hover = ReferenceTrajectory(self.model, back, w0=self.level_trim.w)
        self.reset()

    @classmethod
    def from_env(cls, env, **overrides) -> "CasauController":
        """Build from a tailsitter env (reads its airframe, control period and observation layout).

        The automaton drives to hover on the Hover and Recovery tasks and to level flight
        otherwise, unless ``target`` is given (Casau's run 1 recovers and goes on to level).
        """
        base = getattr(env, "unwrapped", env)
        task = getattr(getattr(base, "task", None), "name", None)
        overrides.setdefault("target", HOVER if task in ("hover", "recovery") else LEVEL)
        config = CasauConfig(airframe=get_airframe(base.airframe), dt=float(base.dt), **overrides)
        return cls(config, base.observation_layout)

    def _design(self, trim: Trim, w: RegulatorWeights) -> LinearRegulator:
        return design_regulator(self.model, trim, w.states, w.state_max, w.integrated, w.integral_max, w.input_max)

    # --- episode state ----------------------------------------------------------------------

    def reset(self) -> None:
        self.target = self.config.target
        self.time = 0.0
        self.mode: str | None = None
        self.mode_history: list[tuple[float, str]] = []
        self._mode_entry_time = 0.0
        self._mode_entry_xi: np.ndarray | None = None
        self._integrals = np.zeros(0)
        self._hover_settled_since: float | None = None
        self._reference: ReferenceTrajectory | None = None
        self._last_torque = 0.0
        self.last_tracking_error = 0.0
        self._task_x_ref: float | None = None
        self._task_z_ref: float | None = None

    def _switch(self, mode: str, xi: np.ndarray) -> None:
        if self.mode is not None and (self.mode, mode) not in EDGES:
            raise RuntimeError(f"internal: ({self.mode}, {mode}) is not an edge of the automaton")
        self.mode = mode
        self.mode_history.append((self.time, mode))
        self._mode_entry_time = self.time
        self._mode_entry_xi = xi.copy()
        if mode == HOVER:
            self._integrals = np.zeros(len(self.config.hover_weights.integrated))
            self._hover_settled_since = None
        elif mode == LEVEL:
            self._integrals = np.zeros(len(self.config.level_weights.integrated))
        elif mode == TRANSITION:
            self._reference = self.reference_to_level if self._going_to_level() else self.reference_to_hover

    def _going_to_level(self) -> bool:
        return self.target == LEVEL

    def set_target(self, target: str) -> None:
        """Drive the automaton to ``"level"`` or back to ``"hover"`` (Fig. 5's L -> X -> H branch)."""
        if target not in (LEVEL, HOVER):
            raise ValueError(f"target must be 'level' or 'hover', got {target!r}")
        self.target = target

    # --- guards ------------------------------------------------------------------------------

    def _scaled_distance(self, xi: np.ndarray, xi_ref: np.ndarray) -> float:
        s = self.config.guards.scales
        e = (
            (xi[U] - xi_ref[U]) / s[0],
            (xi[W] - xi_ref[W]) / s[1],
            (xi[Q] - xi_ref[Q]) / s[2],
            wrap_angle(xi[TH] - xi_ref[TH]) / s[3],
        )
        return math.sqrt(sum(v * v for v in e))

    @staticmethod
    def _si_distance(xi: np.ndarray, xi_ref: np.ndarray) -> float:
        e = (xi[U] - xi_ref[U], xi[W] - xi_ref[W], xi[Q] - xi_ref[Q], wrap_angle(xi[TH] - xi_ref[TH]))
        return math.sqrt(sum(v * v for v in e))

    def hover_distance(self, xi: np.ndarray) -> float:
        return self._scaled_distance(xi, self.hover_trim.xi)

    def level_distance(self, xi: np.ndarray) -> float:
        return self._scaled_distance(xi, self.level_trim.xi)

    def _update_mode(self, xi: np.ndarray) -> None:
        g = self.config.guards
        if self.mode is None:
            initial = self.config.initial_mode
            if initial is None:
                if self.hover_distance(xi) <= g.hover_high:
                    initial = HOVER
                elif self.level_distance(xi) <= g.level_high:
                    initial = LEVEL
                else:
                    initial = RECOVERY
            self._switch(initial, xi)
            return
        if self.mode == RECOVERY:
            if self.hover_distance(xi) <= g.hover_low:
                self._switch(HOVER, xi)
        elif self.mode == HOVER:
            d = self.hover_distance(xi)
            if d > g.hover_high:
                self._switch(RECOVERY, xi)
                return
            if d <= g.hover_low:
                if self._hover_settled_since is None:
                    self._hover_settled_since = self.time
            else:
                self._hover_settled_since = None
            settled = self._hover_settled_since is not None and self.time - self._hover_settled_since >= g.hover_dwell
            if self._going_to_level() and settled:
                xi0, _, _ = self.reference_to_level(0.0)
                if self._si_distance(xi, xi0) <= g.epsilon0:
                    self._switch(TRANSITION, xi)
        elif self.mode == TRANSITION:
            xi_ref, _, _ = self._reference(self.time - self._mode_entry_time)
            err = self._si_distance(xi, xi_ref)
            self.last_tracking_error = err
            if err > g.epsilon:
                self._switch(RECOVERY, xi)
            elif self._going_to_level() and self.level_distance(xi) <= g.level_low:
                self._switch(LEVEL, xi)
            elif not self._going_to_level() and self.hover_distance(xi) <= g.hover_low:
                self._switch(HOVER, xi)
        elif self.mode == LEVEL:
            if self.level_distance(xi) > g.level_high:
                self._switch(RECOVERY, xi)
            elif not self._going_to_level():
                xi0, _, _ = self.reference_to_hover(0.0)
                if self._si_distance(xi, xi0) <= g.epsilon0:
                    self._switch(TRANSITION, xi)

    # --- mode controllers --------------------------------------------------------------------

    def _regulator(self, xi: np.ndarray, lqr: LinearRegulator, weights: RegulatorWeights, ref: np.ndarray):
        """μ = μ_eq - K ξ̃ with integrators of the ``integrated`` rows (anti-windup clamped)."""
        err = xi - ref
        err[TH] = wrap_angle(err[TH])
        e_int = np.array([err[i] for i in weights.integrated])
        self._integrals = self._integrals + e_int * self.config.dt
        if weights.integral_limit:
            lim = np.asarray(weights.integral_limit)
            self._integrals = np.clip(self._integrals, -lim, lim)
        x_tilde = np.concatenate([[err[i] for i in weights.states], self._integrals])
        mu = lqr.trim.mu - lqr.gain @ x_tilde
        return float(mu[0]), float(mu[1])

    def _position_reference(self, xi: np.ndarray, index: int, task_ref: float | None) -> float:
        """The task's reference where there is one, else the position at mode entry; the error
        is limited to ``position_error_limit`` so that a far reference is approached at the LQR's
        design point instead of saturating it (our addition: the paper holds the entry point)."""
        if task_ref is None:
            return float(self._mode_entry_xi[index])
        limit = self.config.position_error_limit
        return float(xi[index] + min(max(task_ref - xi[index], -limit), limit))

    def _hover(self, xi: np.ndarray) -> tuple[float, float]:
        ref = self.hover_trim.xi.copy()
        ref[XC] = self._position_reference(xi, XC, self._task_x_ref)
        ref[ZC] = self._position_reference(xi, ZC, self._task_z_ref)
        return self._regulator(xi, self.hover_lqr, self.config.hover_weights, ref)

    def _level(self, xi: np.ndarray) -> tuple[float, float]:
        ref = self.level_trim.xi.copy()
        ref[ZC] = self._mode_entry_xi[ZC]
        return self._regulator(xi, self.level_lqr, self.config.level_weights, ref)

    def _transition(self, xi: np.ndarray) -> tuple[float, float]:
        """Casau (14): τ_u = τ_u* - k_u ũ, τ_q = τ_q* - k_θ (θ̃ + k_q q̃)."""
        k = self.config.transition
        xi_ref, thrust_ref, _ = self._reference(self.time - self._mode_entry_time)
        t = self.time - self._mode_entry_time
        _, _, dq_ref = self._reference.maneuver.theta(min(max(t, 0.0), self._reference.horizon))
        u_err = xi[U] - xi_ref[U]
        th_err = wrap_angle(xi[TH] - xi_ref[TH])
        q_err = xi[Q] - xi_ref[Q]
        thrust = thrust_ref + self.model.thrust_for(-k.k_u * u_err)
        tau_q = dq_ref - k.k_theta * (th_err + k.k_q * q_err)
        return thrust, self.model.torque_for(tau_q, xi)

    def _recovery_targets(self, world_state, thrust_hint: float | None = None) -> tuple[float, float, float, float]:
        """(τ_u [m/s²], q* [rad/s], Θ̃ [rad], Θ* [rad]) of (26a), (26c), (26d) at a project-frame state."""
        g = self.model.gravity
        k = self.config.recovery
        _, _, theta, vx, vz, q = world_state
        x_dot, z_dot = vx, -vz  # NED velocities
        big_theta = wrap_angle(theta - math.pi / 2)
        s_x = k.k_x * x_dot / k.lambda_x
        theta_star = k.lambda_x * math.tanh(s_x)
        tau_u = g / math.cos(theta_star) * (1.0 + k.lambda_z * math.tanh(k.k_z * z_dot / k.lambda_z))
        # Θ̇* = k_x sech²(s_x) ẍ, ẍ from the nominal model with the thrust of (26a)
        thrust = self.model.thrust_for(tau_u) if thrust_hint is None else thrust_hint
        x_ddot = self.model.world_derivatives(world_state, thrust, 0.0)[3]
        theta_star_dot = k.k_x * x_ddot / math.cosh(s_x) ** 2
        err = wrap_angle(big_theta - theta_star)
        half = 0.5 * err
        cos_half = math.cos(half)
        if abs(cos_half) < 1e-6:  # Θ̃ = π: the measure-zero set outside the basin (Prop. 9)
            cos_half = math.copysign(1e-6, cos_half if cos_half != 0 else 1.0)
        mid = theta_star + half  # (Θ + Θ*)/2
        # (sin Θ - sin Θ*)/sin Θ̃ = cos(mid)/cos(Θ̃/2); (cos Θ - cos Θ*)/sin Θ̃ = -sin(mid)/cos(Θ̃/2)
        q_star = (
            k.gamma1 * tau_u * (x_dot * math.cos(mid) - z_dot * math.sin(mid)) / cos_half
            - k.k_Theta * math.sin(err) / (1.0 + math.cos(err)) ** 2
            + theta_star_dot
        )
        return tau_u, q_star, err, theta_star

    def _recovery(self, xi: np.ndarray) -> tuple[float, float]:
        """Casau (26): τ_u from (26a), τ_q = q̇* - k_q (q - q*) - sin(Θ̃)/Γ2 (26b)."""
        k = self.config.recovery
        s = np.array(casau_to_world_state(xi))
        tau_u, q_star, err, _ = self._recovery_targets(s)
        thrust = self.model.thrust_for(tau_u)
        # q̇*: derivative of q* along the nominal flow (torque of the previous step)
        ds = self.model.world_derivatives(s, thrust, self._last_torque)
        h = 1e-4
        q_plus = self._recovery_targets(s + h * ds)[1]
        q_minus = self._recovery_targets(s - h * ds)[1]
        q_star_dot = (q_plus - q_minus) / (2 * h)
        tau_q = q_star_dot - k.k_q * (xi[Q] - q_star) - math.sin(err) / k.gamma2
        return thrust, self.model.torque_for(tau_q, xi)

    def current_reference(self) -> tuple[float, float, float, float] | None:
        """(u*, w*, q*, θ*) of the transition reference at the controller's clock, or None outside transition."""
        if self.mode != TRANSITION or self._reference is None:
            return None
        xi, _, _ = self._reference(self.time - self._mode_entry_time)
        return float(xi[U]), float(xi[W]), float(xi[Q]), float(xi[TH])

    # --- Policy interface --------------------------------------------------------------------

    def control(self, xi: np.ndarray) -> np.ndarray:
        """One control step from Casau's state ξ: update the mode, then ``[thrust, torque]`` (clipped)."""
        self._update_mode(xi)
        law = {HOVER: self._hover, LEVEL: self._level, TRANSITION: self._transition, RECOVERY: self._recovery}[self.mode]
        thrust, torque = law(xi)
        thrust = min(max(thrust, self.thrust_bounds[0]), self.thrust_bounds[1])
        torque = min(max(torque, -self.torque_bound), self.torque_bound)
        self._last_torque = torque
        self.time += self.config.dt
        return np.array([thrust, torque], dtype=np.float32)

    def predict(self, observation, state: Any = None, episode_start=None, deterministic: bool = True):
        """``[thrust (N), elevator moment (N·m)]`` for one observation (shape ``(layout.size,)``)."""
        self.reset_if_episode_start(episode_start)
        obs = self.layout.decode(observation)  # ValueError on wrong shape / non-finite entries
        xi = world_to_casau_state(obs["x"], obs["z"], obs["theta"], obs["vx"], obs["vz"], obs["q"])
        # The Hover task's hover point, in Casau's NED coordinates (x_c = x, z_c = -z). Elsewhere
        # (Transition, Recovery) the regulators hold the point where their mode was entered, as in
        # the paper: its run 2 hovers wherever the recovery ended before retrying the transition.
        hover_task = "x_error" in obs and "z_error" in obs
        self._task_x_ref = obs["x"] - obs["x_error"] if hover_task else None
        self._task_z_ref = -(obs["z"] - obs["z_error"]) if hover_task else None
        return self.control(xi), state
