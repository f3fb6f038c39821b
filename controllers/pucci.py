"""Pucci et al.'s thrust-direction velocity controller (34) with the smooth switch μ_τ (33), and its rate loop.

Pucci, Hamel, Morin, Samson, "Nonlinear Control of Aerial Vehicles Subjected to Aerodynamic
Forces", Section IV-A. In Pucci's coordinates (:mod:`tailsitter.controllers.spherical_equivalency`)::

    T = F̄_1 + k1 |F_p| ṽ_1                                                           (34a)
    ω = k2 |F_p| ṽ_2 + μτ(|F_p| + F̄_p1) k3 |F_p| F̄_p2 / (|F_p| + F̄_p1)²
                     - μτ(|F_p|) F_pᵀ S F_δ / |F_p|²                                   (34b)

with ṽ = Rᵀ(ẋ - ẋ_r), F (27a) and F_p (27b) computed with the *controller's* model (m̂, k̂_a,
c0..c3, ᾱ, k_L, k_D), F̄ = RᵀF. As in the paper's Section V the feed-forward F_δ is zero.

Our additions (not in the paper), each stated in :class:`PucciConfig`:
- Pucci's ω is a pitch-*rate* command (a backstepping assumption). The torque comes from an inner
  rate loop ``τ = Î_yy (k_ω (ω_cmd - q) + ω̇_ff)``, clipped to ±torque_max; by default ω̇_ff is
  dω_cmd/dt along the motion the controller's model predicts, with the model's acceleration
  corrected by a low-pass estimate of its error against the measured one (see
  ``PucciConfig.rate_feedforward`` and ``feedforward_bias_time``). Without that correction the
  mismatched model predicts an acceleration at the true plant's equilibrium, the feed-forward
  settles at a non-zero ω̇_ff and the rate loop holds ``ω_cmd - q = -ω̇_ff / k_ω`` instead of
  flying ω: the law's equilibrium is not reached (0.022 m/s of final speed error instead of 0.013).
- It needs a fast control loop: ``control_dt <= 5 ms`` (``PucciConfig.max_control_dt``, measured).
- An optional outer altitude loop adds ``-k_z (z - z_ref)`` to the vertical reference velocity
  and ``-k_z (vz - vz_ref)`` to its acceleration (off by default: Pucci controls velocity only).
- No wind estimate: the air velocity is taken equal to the ground velocity (Section V has no wind).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from enum import Enum
from typing import Any, ClassVar

import numpy as np

from tailsitter.controllers.base import EnvRequirements, Policy
from tailsitter.controllers.spherical_equivalency import (
    PucciModel,
    aerodynamic_force,
    forces,
    from_project,
    mu_tau,
    rotation,
    vector_from_project,
)
from tailsitter.envs.layout import ObservationLayout
from tailsitter.envs.physics.aero import BlendedNacaModel
from tailsitter.envs.physics.airframes import Airframe

_FEEDFORWARD_STEP = 1e-4
"""Time step [s] of the central difference that gives the model-based dω_cmd/dt."""



class RateFeedforward(str, Enum):
    """The feed-forward ω̇_ff of the inner rate loop (a ``str`` enum: ``"model"`` works too)."""

    MODEL = "model"
    """dω_cmd/dt along the motion the controller's model predicts (bias-corrected, see PucciConfig)."""
    DIFFERENCE = "difference"
    """Backward difference of ω_cmd over one control step (amplifies sensor noise by 1/dt)."""
    NONE = "none"
    """No feed-forward: the rate loop's lag makes the ~54 rad/s cruise mode oscillate (measured)."""


@dataclass(frozen=True)
class AccelerationBias:
    """Low-pass estimate b of the error of the model's acceleration, ``b = H(ẍ_model) - s H(ẋ)``.

    ``H(s) = 1 / (T s + 1)²``: two first-order stages of time constant T [s] (forward Euler at the
    control period dt [s]); ``s H(ẋ)`` is the second velocity stage's rate ``(z1 - z2) / (T - dt)``
    (exact on a velocity ramp), so the velocity's sensor noise reaches b through a band-pass
    instead of a difference quotient. Vectors in Pucci's (i0, j0) [m/s, m/s²].
    """

    dt: float
    time_constant: float
    velocity: tuple[np.ndarray, np.ndarray]  # (z1, z2) [m/s]
    acceleration: tuple[np.ndarray, np.ndarray]  # (y1, y2) [m/s²]

    @classmethod
    def start(cls, xdot: np.ndarray, dt: float, time_constant: float) -> AccelerationBias:
        """At rest at the first observed velocity ``xdot`` [m/s] (b = 0); ``dt`` < ``time_constant`` [s]."""
        if not (0 < dt < time_constant):
            raise ValueError(f"need 0 < dt < time_constant, got {dt} s, {time_constant} s")
        v = np.asarray(xdot, dtype=float)
        return cls(float(dt), float(time_constant), (v.copy(), v.copy()), (np.zeros(2), np.zeros(2)))

    @property
    def bias(self) -> np.ndarray:
        """b [m/s²]: filtered model acceleration minus filtered measured acceleration."""
        z1, z2 = self.velocity
        return self.acceleration[1] - (z1 - z2) / (self.time_constant - self.dt)

    def step(self, xdot: np.ndarray, xddot_model: np.ndarray) -> AccelerationBias:
        """The filter one control period later: ``xdot`` [m/s], the velocity observed at the period's
        end, and ``xddot_model`` [m/s²], the model's acceleration predicted at its start."""
        a = self.dt / self.time_constant
        (z1, z2), (y1, y2) = self.velocity, self.acceleration
        z1n, y1n = z1 + a * (xdot - z1), y1 + a * (xddot_model - y1)
        return AccelerationBias(self.dt, self.time_constant, (z1n, z2 + a * (z1n - z2)), (y1n, y2 + a * (y1n - y2)))


REQUIRED_ENTRIES = ("z", "cos_theta", "sin_theta", "vx", "vz", "q", "vx_error", "vz_error", "z_error", "ax_ref", "az_ref")


@dataclass(frozen=True)
class PucciConfig:
    """Controller parameters; defaults are Pucci Section V's mismatched controller model and gains.

    Attributes:
        mass: m̂ [kg]; k_a: k̂_a = ρΣ/2 [kg/m]; c0..c3: coefficients of (22) (dimensionless);
        alpha_bar [rad], k_lift, k_drag [1/rad²]: blend (21); Section V gives no k_L, k_D for the
            controller, we use the plant's (28, 167). delta [rad]: zero-lift line to thrust (0).
        gravity [m/s²].
        k1 [s/m], k2 [rad/(N·m)], k3 [rad/s], tau [N]: gains of (34) and (33).
        rate_gain: k_ω [1/s] of the inner rate loop; None = 0.5 / dt, i.e. a sampled rate-error
            contraction of 1 - k_ω dt = 0.5 per control step (no overshoot, stable for k_ω dt < 2).
        rate_feedforward: :class:`RateFeedforward` (or its value as a string): ``MODEL``
            (default), dω_cmd/dt along the motion predicted by the controller's model
            (backstepping); ``DIFFERENCE``, backward difference of ω_cmd; ``NONE``.
        feedforward_bias_time: T_b [s] of the low-pass estimate b of the error of the model's
            acceleration (:class:`AccelerationBias`, ``1 / (T_b s + 1)²``); ``MODEL`` predicts
            along ``ẍ_model - b``, so that at the true plant's equilibrium ω̇_ff -> 0 and the rate
            loop flies ω_cmd (ours). None: no correction (the mismatched model's acceleration as
            it is; the former default). Must exceed the control period.
        inertia_yy: Î_yy [kg·m²] of the rate loop; None takes the airframe's.
        altitude_gain: k_z [1/s] of the optional outer altitude loop (0 = off, Pucci's law).

    Sampling requirement (measured, see tests/test_controller_pucci.py): with these gains the
    cruise closed loop (ω as input, linearised at 20 m/s) has poles -3.8 ± 53.6j rad/s
    (ζ ≈ 0.07), because |F_p| ≈ 1000 N in cruise makes k2 |F_p| ≈ 24 rad/s per m/s. A 0.02 s
    sample-and-hold destabilises it even with perfect rate tracking; 0.005 s and below work.
    The ~12 rad/s burst near t ≈ 8 s needs about ±300 N·m with I_yy = 1 (±200 fails).
        max_control_dt: the controller refuses an env whose control period is longer than this
            [s] (default 5 ms, from the measurement above); ``math.inf`` to fly it anyway.
    """

    mass: float = 9.0
    k_a: float = 0.51
    c0: float = 0.02
    c1: float = 0.9
    c2: float = 5.0
    c3: float = 0.5
    alpha_bar: float = math.radians(10.0)
    k_lift: float = 28.0
    k_drag: float = 167.0
    delta: float = 0.0
    gravity: float = 9.81
    k1: float = 0.1529
    k2: float = 0.0234
    k3: float = 6.0
    tau: float = 80.0
    rate_gain: float | None = None
    rate_feedforward: RateFeedforward = RateFeedforward.MODEL
    feedforward_bias_time: float | None = 0.5
    inertia_yy: float | None = None
    altitude_gain: float = 0.0
    max_control_dt: float = 0.005

    def __post_init__(self) -> None:
        try:
            object.__setattr__(self, "rate_feedforward", RateFeedforward(self.rate_feedforward))
        except ValueError:
            raise ValueError(
                f"rate_feedforward must be one of {[f.value for f in RateFeedforward]}, got {self.rate_feedforward!r}"
            ) from None
        b = self.feedforward_bias_time
        if b is not None and not (isinstance(b, (int, float)) and math.isfinite(b) and b > 0):
            raise ValueError(f"PucciConfig.feedforward_bias_time must be a positive number of seconds or None, got {b!r}")
        if self.rate_gain is not None and not (math.isfinite(self.rate_gain) and self.rate_gain > 0):
            raise ValueError(f"PucciConfig.rate_gain must be positive (or None), got {self.rate_gain}")
        for name in ("mass", "gravity", "k1", "k2", "k3", "tau"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"PucciConfig.{name} must be positive and finite, got {v}")
        for name in ("k_a", "altitude_gain"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"PucciConfig.{name} must be >= 0 and finite, got {v}")
        if self.inertia_yy is not None and not (math.isfinite(self.inertia_yy) and self.inertia_yy > 0):
            raise ValueError(f"PucciConfig.inertia_yy must be positive (or None), got {self.inertia_yy}")

    def model(self) -> PucciModel:
        """The controller's (estimated) plant model."""
        coeffs = BlendedNacaModel(self.c0, self.c1, self.c2, self.c3, self.alpha_bar, self.k_lift, self.k_drag)
        return PucciModel(self.mass, self.k_a, coeffs, delta=self.delta, gravity=self.gravity)


@dataclass
class PucciCommand:
    """One evaluation of (34) and the rate loop (Pucci coordinates, SI)."""

    thrust: float  # T of (34a) before clipping [N]
    omega_cmd: float  # ω of (34b) [rad/s]
    torque: float  # rate-loop torque before clipping [N·m]
    omega_dot: float  # feed-forward dω_cmd/dt [rad/s²]
    acceleration_model: np.ndarray  # ẍ the controller's model predicts with the clipped thrust [m/s²], (i0, j0)
    theta_p: float  # Pucci orientation [rad]
    alpha: float  # controller's α [rad]
    v_tilde: np.ndarray  # Rᵀ(ẋ - ẋ_r) [m/s]
    F_p_norm: float  # |F_p| [N]
    F_p_body: np.ndarray  # F̄_p [N]
    mu_attitude: float  # μτ(|F_p| + F̄_p1)
    reference_velocity: np.ndarray  # ẋ_r [m/s]
    velocity: np.ndarray  # ẋ [m/s], the observed velocity in (i0, j0)


class PucciController(Policy):
    """Pucci's (34) + an inner pitch-rate loop, for ``TailSitter/Transition-v0``-style observations.

    Args:
        layout: the env's observation layout; needs the entries of :data:`REQUIRED_ENTRIES`.
        airframe: bounds (thrust_min, thrust_max, torque_max) and I_yy for the rate loop.
        dt: control period [s].
        config: :class:`PucciConfig` (default: Pucci Section V).
    """

    #: Pucci Section V on its airframe; the gains need <= 5 ms (see PucciConfig): 4 ms, one RK4 step.
    requirements: ClassVar[EnvRequirements] = EnvRequirements(
        tasks=("transition",), airframes=("pucci",), control_dt=0.004
    )

    def __init__(self, layout: ObservationLayout, airframe: Airframe, dt: float, config: PucciConfig | None = None):
        for name in REQUIRED_ENTRIES:
            layout.index(name)  # ValueError naming what is missing
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"control period dt must be positive [s], got {dt}")
        if config is None and airframe.name != "pucci":
            raise ValueError(
                f"the default PucciConfig is Pucci Section V's model of the 10 kg 'pucci' airframe; for airframe "
                f"{airframe.name!r} pass a PucciConfig with its mass, k_a and coefficients"
            )
        config = config or PucciConfig()
        if dt > config.max_control_dt:
            raise ValueError(
                f"Pucci's Section V gains need a control period <= {config.max_control_dt} s (the cruise loop has "
                f"poles near -3.8 ± 53.6j rad/s); this env steps every {dt} s. Make it with e.g. "
                "gymnasium.make('TailSitter/Transition-v0', control_dt=0.004), or set PucciConfig.max_control_dt"
            )
        self.layout = layout
        self.airframe = airframe
        self.dt = float(dt)
        self.config = config
        self._model = self.config.model()
        self._inertia = self.config.inertia_yy if self.config.inertia_yy is not None else airframe.inertia_yy
        self._rate_gain = self.config.rate_gain if self.config.rate_gain is not None else 0.5 / self.dt
        if self._rate_gain * self.dt >= 2.0:
            raise ValueError(
                f"rate_gain * dt = {self._rate_gain * self.dt:.3g} >= 2 makes the sampled rate loop unstable"
            )
        bias_time = self.config.feedforward_bias_time
        if bias_time is not None and bias_time <= self.dt:
            raise ValueError(f"feedforward_bias_time = {bias_time} s must exceed the control period {self.dt} s")
        self.last: PucciCommand | None = None
        self._prev_omega: float | None = None
        self._bias_filter: AccelerationBias | None = None

    @classmethod
    def from_env(cls, env, config: PucciConfig | None = None, **overrides: Any) -> PucciController:
        """Build from a tailsitter env: its observation layout, airframe and control period [s].

        Args:
            config: the controller's parameters (default: Pucci Section V).
            overrides: :class:`PucciConfig` fields replacing those of ``config`` (e.g.
                ``altitude_gain`` [1/s]).
        """
        u = env.unwrapped
        if overrides:
            config = dataclasses.replace(config or PucciConfig(), **overrides)
        return cls(u.observation_layout, u.airframe, u.dt, config)

    def reset(self) -> None:
        """Forget the previous episode (last command, ω_cmd memory, acceleration bias estimate)."""
        self.last = None
        self._prev_omega = None
        self._bias_filter = None

    def _law(self, xdot, theta_p, xdot_r, xddot_r):
        """(34) in Pucci's coordinates: (T, ω, forces, ṽ, |F_p|, μτ(|F_p| + F̄_p1))."""
        c = self.config
        f = forces(self._model, xdot, theta_p, xddot_r)  # no wind estimate: ẋ_a = ẋ
        v_tilde = rotation(theta_p).T @ (xdot - xdot_r)
        n = float(np.linalg.norm(f.F_p))
        s = n + float(f.F_p_body[0])
        mu_s = mu_tau(s, c.tau)
        # μτ(s)/s² -> π/(2τ²) as s -> 0 (well defined everywhere, as (34) intends)
        gain = mu_s / (s * s) if s > 0 else math.pi / (2 * c.tau * c.tau)
        thrust = float(f.F_body[0]) + c.k1 * n * float(v_tilde[0])  # (34a)
        omega = c.k2 * n * float(v_tilde[1]) + gain * c.k3 * n * float(f.F_p_body[1])  # (34b), F_δ = 0
        return thrust, omega, f, v_tilde, n, mu_s

    def _bias_filter_at(self, xdot: np.ndarray) -> AccelerationBias | None:
        """The bias filter updated with the velocity ``xdot`` [m/s, (i0, j0)] observed now (None
        without correction)."""
        t_b = self.config.feedforward_bias_time
        if t_b is None:
            return None
        if self._bias_filter is None or self.last is None:
            return AccelerationBias.start(xdot, self.dt, t_b)
        return self._bias_filter.step(xdot, self.last.acceleration_model)

    def command(self, observation: np.ndarray) -> PucciCommand:
        """Evaluate (34) and the rate loop for one observation (no clipping, no state update).

        Args:
            observation: the env's observation (shape ``(layout.size,)``; SI units of the layout).
        """
        o = self.layout.decode(observation)  # shape / finiteness checked here (ValueError)
        c = self.config
        vx, vz, theta, q = o["vx"], o["vz"], o["theta"], o["q"]
        vx_ref, vz_ref = vx - o["vx_error"], vz - o["vz_error"]
        ax_ref, az_ref = o["ax_ref"], o["az_ref"]
        if c.altitude_gain > 0:  # our outer altitude loop (not Pucci's)
            vz_ref += -c.altitude_gain * o["z_error"]
            az_ref += -c.altitude_gain * o["vz_error"]

        # Project frame -> Pucci's (i0 down, j0 forward; θ_p = θ - π/2), in this one place.
        # Pucci's basis is a proper rotation of the project's, so ω = dθ_p/dt = dθ/dt = q.
        xdot, theta_p = from_project(vx, vz, theta)
        xdot_r = vector_from_project(vx_ref, vz_ref)
        xddot_r = vector_from_project(ax_ref, az_ref)

        thrust, omega, f, v_tilde, n, mu_s = self._law(xdot, theta_p, xdot_r, xddot_r)

        # ẍ from the controller's model with the (clipped) thrust: the feed-forward's prediction,
        # and what the next step's bias estimate compares with the measured acceleration.
        a = self.airframe
        t_applied = min(max(thrust, a.thrust_min), a.thrust_max)
        xddot = np.array([self._model.gravity, 0.0]) + (
            aerodynamic_force(self._model, xdot, theta_p) - t_applied * rotation(theta_p)[:, 0]
        ) / self._model.mass

        omega_dot = 0.0
        if c.rate_feedforward is RateFeedforward.MODEL:
            # dω/dt along the predicted motion: ẍ - b, θ̇ = q, ẋ_r' = ẍ_r, ẍ_r' = 0
            # (piecewise-constant reference acceleration).
            bias_filter = self._bias_filter_at(xdot)
            xddot_ff = xddot if bias_filter is None else xddot - bias_filter.bias
            h = _FEEDFORWARD_STEP
            w_plus = self._law(xdot + h * xddot_ff, theta_p + h * q, xdot_r + h * xddot_r, xddot_r)[1]
            w_minus = self._law(xdot - h * xddot_ff, theta_p - h * q, xdot_r - h * xddot_r, xddot_r)[1]
            omega_dot = (w_plus - w_minus) / (2 * h)
        elif c.rate_feedforward is RateFeedforward.DIFFERENCE and self._prev_omega is not None:
            omega_dot = (omega - self._prev_omega) / self.dt
        torque = self._inertia * (self._rate_gain * (omega - q) + omega_dot)
        return PucciCommand(
            thrust, omega, torque, omega_dot, xddot, theta_p, f.alpha, v_tilde, n, f.F_p_body.copy(), mu_s, xdot_r, xdot
        )

    def predict(self, observation: np.ndarray, state: Any = None, episode_start: np.ndarray | None = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """``[thrust (N), pitch torque (N·m)]`` clipped to the airframe's bounds; ``state`` passed through."""
        self.reset_if_episode_start(episode_start)
        cmd = self.command(observation)
        self._bias_filter = self._bias_filter_at(cmd.velocity)
        self.last = cmd
        self._prev_omega = cmd.omega_cmd
        a = self.airframe
        action = np.array(
            [
                min(max(cmd.thrust, a.thrust_min), a.thrust_max),
                min(max(cmd.torque, -a.torque_max), a.torque_max),
            ],
            dtype=np.float32,
        )
        return action, state
