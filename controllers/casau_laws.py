"""Casau et al.'s nonlinear laws: the transition tracking law (14) and the recovery backstepping law (26), with their gains."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tailsitter.controllers.casau_model import TH, NominalModel, Q, U, casau_to_world_state
from tailsitter.envs.frames import wrap_angle


@dataclass(frozen=True)
class TransitionGains:
    """Casau (14), Section VII-A: k_θ [1/s²], k_u [1/s], k_q [s]."""

    k_theta: float = 10.0
    k_u: float = 10.0
    k_q: float = 1.0


@dataclass(frozen=True)
class RecoveryGains:
    """Casau (26), Section VII-A.

    The recovery gains' names in VII-A are read as k_u → k_z, k_w → k_x, λ_u → λ_z, λ_w → λ_x (in
    hover the body u axis is vertical and w horizontal; λ_x ∈ (0, π/2) [rad], λ_z ∈ (0, 1)).

    Attributes:
        gamma1 [rad·s³/m²], gamma2 [s²/rad]: Γ1, Γ2 of the Lyapunov function; k_Theta [rad/s]: k_Θ;
        k_q [1/s]; k_z [s/m], k_x [rad·s/m]: velocity gains of (26a), (26c); lambda_z [-], lambda_x
        [rad]: saturation levels of (26a), (26c).
    """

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


def transition_law(
    model: NominalModel, gains: TransitionGains, xi: np.ndarray, xi_ref: np.ndarray, thrust_ref: float,
    pitch_acceleration_ref: float,
) -> tuple[float, float]:
    """Casau (14): ``τ_u = τ_u* - k_u ũ``, ``τ_q = τ_q* - k_θ (θ̃ + k_q q̃)`` as (thrust [N], elevator moment [N·m]).

    Args:
        xi, xi_ref: Casau state ξ and its reference ξ*(t) (u, w [m/s], q [rad/s], θ [rad], x_c, z_c [m]).
        thrust_ref: T*(t) [N]; pitch_acceleration_ref: q̇*(t) [rad/s²].
    """
    u_err = xi[U] - xi_ref[U]
    th_err = wrap_angle(xi[TH] - xi_ref[TH])
    q_err = xi[Q] - xi_ref[Q]
    thrust = thrust_ref + model.thrust_for(-gains.k_u * u_err)
    tau_q = pitch_acceleration_ref - gains.k_theta * (th_err + gains.k_q * q_err)
    return thrust, model.torque_for(tau_q, xi)


def recovery_targets(
    model: NominalModel, gains: RecoveryGains, world_state: np.ndarray, thrust_hint: float | None = None
) -> tuple[float, float, float, float]:
    """(τ_u [m/s²], q* [rad/s], Θ̃ [rad], Θ* [rad]) of (26a), (26c), (26d) at a project-frame state.

    Args:
        world_state: ``(x, z, theta, vx, vz, q)`` [m, m, rad, m/s, m/s, rad/s] (project frame).
        thrust_hint: thrust [N] for the model's ẍ in Θ̇*; None: the thrust of (26a).

    σ(s) = tanh(s); the removable singularities of (26d) are evaluated in closed form.
    """
    g = model.gravity
    k = gains
    _, _, theta, vx, vz, _ = world_state
    x_dot, z_dot = vx, -vz  # NED velocities
    big_theta = wrap_angle(theta - math.pi / 2)
    s_x = k.k_x * x_dot / k.lambda_x
    theta_star = k.lambda_x * math.tanh(s_x)
    tau_u = g / math.cos(theta_star) * (1.0 + k.lambda_z * math.tanh(k.k_z * z_dot / k.lambda_z))
    # Θ̇* = k_x sech²(s_x) ẍ, ẍ from the nominal model with the thrust of (26a)
    thrust = model.thrust_for(tau_u) if thrust_hint is None else thrust_hint
    x_ddot = model.world_derivatives(world_state, thrust, 0.0)[3]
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


def recovery_law(model: NominalModel, gains: RecoveryGains, xi: np.ndarray, last_torque: float) -> tuple[float, float]:
    """Casau (26): τ_u from (26a), ``τ_q = q̇* - k_q (q - q*) - sin(Θ̃)/Γ2`` (26b), as (thrust [N], moment [N·m]).

    Args:
        xi: Casau state ξ (u, w [m/s], q [rad/s], θ [rad], x_c, z_c [m]).
        last_torque: the previous step's elevator moment [N·m]: q̇* is the derivative of q* along
            the nominal flow with it.
    """
    s = np.array(casau_to_world_state(xi))
    tau_u, q_star, err, _ = recovery_targets(model, gains, s)
    thrust = model.thrust_for(tau_u)
    ds = model.world_derivatives(s, thrust, last_torque)
    h = 1e-4
    q_plus = recovery_targets(model, gains, s + h * ds)[1]
    q_minus = recovery_targets(model, gains, s - h * ds)[1]
    q_star_dot = (q_plus - q_minus) / (2 * h)
    tau_q = q_star_dot - gains.k_q * (xi[Q] - q_star) - math.sin(err) / gains.gamma2
    return thrust, model.torque_for(tau_q, xi)
