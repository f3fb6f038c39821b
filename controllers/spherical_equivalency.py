"""Pucci et al.'s spherical equivalency, (11)-(15), (27), (32), (33), in Pucci's own coordinates.

Coordinates (Pucci Section II-A): inertial axes ``(i0, j0)`` with ``i0`` pointing *down* (along
gravity) and ``j0`` horizontal forward; vectors here are ``(p1, p2)`` coordinate pairs in that basis.
The body axis ``i`` is at angle θ_p from ``i0`` (``θ_p = 0``: ``i`` down, thrust ``-T i`` up), the
thrust is ``-T i``, ``j = S i`` with ``S = R(π/2)``. Gravity is ``m g e1``. The basis is a proper
rotation of the project's (x forward, z up), so angles and rates keep their sign:
``(p1, p2) = (-z, x)``, ``θ_p = θ - π/2`` (:func:`from_project`, which goes through
:mod:`tailsitter.envs.frames`). With δ = 0, Pucci's α (4) equals the project's α.

Aerodynamics (2) in coordinates: ``F_a = k_a |ẋ_a| [c_L(α) S - c_D(α) I] ẋ_a``, ``k_a = ρ Σ / 2``.
The decomposition (12) writes it as ``k_a |ẋ_a| [c̄_L S - c̄_D I] ẋ_a - λ k_a |ẋ_a|² R e1`` with
``c̄_L = c_L - λ sin(α+δ)``, ``c̄_D = c_D + λ cos(α+δ)`` (11) and λ from (15).

Coefficient derivatives are analytic for Pucci's models (17), (19), (22) (:func:`coefficient_jet`)
and central differences (``derivatives_array``) for any other :class:`CoefficientModel`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tailsitter.envs.frames import pitch_to_pucci, world_to_pucci, wrap_angle, wrap_angle_array
from tailsitter.envs.physics.aero import BlendedNacaModel, CoefficientModel, FlatPlateModel, SmallAngleModel

S = np.array([[0.0, -1.0], [1.0, 0.0]])
"""Pucci's unitary skew-symmetric matrix S = R(π/2)."""


def rotation(theta_p: float) -> np.ndarray:
    """R(θ_p) for Pucci's orientation θ_p [rad]: its columns are the coordinates of the body axes i, j in (i0, j0)."""
    c, s = math.cos(theta_p), math.sin(theta_p)
    return np.array([[c, -s], [s, c]])


# --- coefficients and their first two derivatives ------------------------------------------------


@dataclass(frozen=True)
class CoefficientJet:
    """c_L, c_D and their first and second derivatives w.r.t. α [1/rad, 1/rad²], same shape as α."""

    cl: np.ndarray
    dcl: np.ndarray
    d2cl: np.ndarray
    cd: np.ndarray
    dcd: np.ndarray
    d2cd: np.ndarray


def _quotient(n, dn, d2n, d, dd, d2d):
    """(n/d, (n/d)', (n/d)'') from the jets of n and d."""
    q = n / d
    dq = (dn - q * dd) / d
    d2q = (d2n - 2.0 * dq * dd - q * d2d) / d
    return q, dq, d2q


def _flat_plate_jet(a, c0, c1):
    s2a, c2a = np.sin(2 * a), np.cos(2 * a)
    # c_D = c0 + 2 c1 sin²α = c0 + c1 (1 - cos 2α)
    return (c1 * s2a, 2 * c1 * c2a, -4 * c1 * s2a, c0 + c1 * (1 - c2a), 2 * c1 * s2a, 4 * c1 * c2a)


def _small_angle_jet(a, c0, c2, c3):
    s2a, c2a = np.sin(2 * a), np.cos(2 * a)
    # d = (c2 - c3) cos²α + c3 = c3 + (c2 - c3)(1 + cos 2α)/2
    d = c3 + 0.5 * (c2 - c3) * (1 + c2a)
    dd = -(c2 - c3) * s2a
    d2d = -2 * (c2 - c3) * c2a
    nl = 0.5 * c2 * c2
    cl = _quotient(nl * s2a, 2 * nl * c2a, -4 * nl * s2a, d, dd, d2d)
    nd = 0.5 * c2 * c3  # c2 c3 sin²α = nd (1 - cos 2α)
    cd = _quotient(nd * (1 - c2a), 2 * nd * s2a, 4 * nd * c2a, d, dd, d2d)
    return cl[0], cl[1], cl[2], c0 + cd[0], cd[1], cd[2]


def _sigma_jet(a, alpha_bar, k):
    """Pucci (21) and its derivatives (α already wrapped)."""
    den = 1.0 + math.tanh(k * alpha_bar * alpha_bar)
    t = np.tanh(k * (alpha_bar * alpha_bar - a * a))
    sech2 = 1.0 - t * t
    du = -2.0 * k * a
    d2u = -2.0 * k
    return (1.0 + t) / den, sech2 * du / den, (sech2 * d2u - 2.0 * t * sech2 * du * du) / den


def _blend(small, large, sig):
    """(22) for one coefficient: large + (small - large) σ, with derivatives."""
    (fs, dfs, d2fs), (fl, dfl, d2fl), (s, ds, d2s) = small, large, sig
    diff, ddiff, d2diff = fs - fl, dfs - dfl, d2fs - d2fl
    return (
        fl + diff * s,
        dfl + ddiff * s + diff * ds,
        d2fl + d2diff * s + 2 * ddiff * ds + diff * d2s,
    )


def coefficient_jet(model: CoefficientModel, alpha: float | np.ndarray) -> CoefficientJet:
    """c_L, c_D and two derivatives at α [rad]; analytic for (17), (19), (22), numerical otherwise."""
    a = wrap_angle_array(alpha)
    if isinstance(model, FlatPlateModel):
        out = _flat_plate_jet(a, model.c0, model.c1)
    elif isinstance(model, SmallAngleModel):
        out = _small_angle_jet(a, model.c0, model.c2, model.c3)
    elif isinstance(model, BlendedNacaModel):
        sm = _small_angle_jet(a, model.c0, model.c2, model.c3)
        lg = _flat_plate_jet(a, model.c0, model.c1)
        sl = _sigma_jet(a, model.alpha_bar, model.k_lift)
        sd = _sigma_jet(a, model.alpha_bar, model.k_drag)
        cl = _blend(sm[:3], lg[:3], sl)
        cd = _blend(sm[3:], lg[3:], sd)
        out = (*cl, *cd)
    else:
        cl, cd = model.coefficients_array(a)
        dcl, dcd = model.derivatives_array(a)
        h = 1e-4
        cl_p, cd_p = model.coefficients_array(a + h)
        cl_m, cd_m = model.coefficients_array(a - h)
        out = (cl, dcl, (cl_p - 2 * cl + cl_m) / h**2, cd, dcd, (cd_p - 2 * cd + cd_m) / h**2)
    return CoefficientJet(*(np.asarray(x, dtype=float) for x in out))


# --- (11), (15) -------------------------------------------------------------------------------------


def lambda_(alpha: float | np.ndarray, model: CoefficientModel, delta: float = 0.0):
    """Pucci (15): ``λ(α) = c_L'(α) cos(α+δ) + c_D'(α) sin(α+δ)`` (dimensionless) at α [rad] (float or
    array), δ [rad] the zero-lift line to the thrust."""
    j = coefficient_jet(model, alpha)
    ad = np.asarray(alpha, dtype=float) + delta
    return j.dcl * np.cos(ad) + j.dcd * np.sin(ad)


def lambda_derivative(alpha: float | np.ndarray, model: CoefficientModel, delta: float = 0.0):
    """dλ/dα [1/rad] of (15) at α [rad], δ [rad]."""
    j = coefficient_jet(model, alpha)
    ad = np.asarray(alpha, dtype=float) + delta
    c, s = np.cos(ad), np.sin(ad)
    return j.d2cl * c - j.dcl * s + j.d2cd * s + j.dcd * c


def cbar_lift(alpha: float | np.ndarray, model: CoefficientModel, delta: float = 0.0, lam=None):
    """Pucci (11a): ``c̄_L = c_L - λ sin(α+δ)`` (dimensionless) at α, δ [rad]; λ from (15) unless given."""
    lam = lambda_(alpha, model, delta) if lam is None else lam
    cl, _ = model.coefficients_array(alpha)
    return cl - lam * np.sin(np.asarray(alpha, dtype=float) + delta)


def cbar_drag(alpha: float | np.ndarray, model: CoefficientModel, delta: float = 0.0, lam=None):
    """Pucci (11b): ``c̄_D = c_D + λ cos(α+δ)`` (dimensionless) at α, δ [rad]; λ from (15) unless given."""
    lam = lambda_(alpha, model, delta) if lam is None else lam
    _, cd = model.coefficients_array(alpha)
    return cd + lam * np.cos(np.asarray(alpha, dtype=float) + delta)


def cbar_derivatives(alpha: float | np.ndarray, model: CoefficientModel, delta: float = 0.0):
    """(dc̄_L/dα, dc̄_D/dα) [1/rad] at α, δ [rad] with λ from (15) (the proof of Lemma 1, (36))."""
    j = coefficient_jet(model, alpha)
    ad = np.asarray(alpha, dtype=float) + delta
    c, s = np.cos(ad), np.sin(ad)
    lam = j.dcl * c + j.dcd * s
    dlam = j.d2cl * c - j.dcl * s + j.d2cd * s + j.dcd * c
    return j.dcl - dlam * s - lam * c, j.dcd + dlam * c - lam * s


# --- forces in Pucci's coordinates -------------------------------------------------------------------


def angle_of_attack(theta_p: float, xdot_a: np.ndarray, delta: float = 0.0) -> float:
    """Pucci (4): ``α = θ_p - γ + π - δ`` [rad], ``γ = angle(i0, v_a)``, wrapped to [-π, π), for the
    orientation θ_p [rad], the air velocity ẋ_a [m/s] in (i0, j0) and δ [rad]."""
    gamma = math.atan2(xdot_a[1], xdot_a[0])
    return wrap_angle(theta_p - gamma + math.pi - delta)


@dataclass(frozen=True)
class PucciModel:
    """The parameters a force evaluation needs: plant or controller estimate.

    Attributes: mass [kg], k_a = ρΣ/2 [kg/m], coefficients (c_L, c_D of α), delta = angle between
    zero-lift line and thrust [rad], gravity [m/s²].
    """

    mass: float
    k_a: float
    coefficients: CoefficientModel
    delta: float = 0.0
    gravity: float = 9.81

    def __post_init__(self) -> None:
        for name in ("mass", "gravity"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be positive and finite, got {v}")
        if not (math.isfinite(self.k_a) and self.k_a >= 0):
            raise ValueError(f"k_a must be >= 0 [kg/m], got {self.k_a}")
        if not math.isfinite(self.delta):
            raise ValueError(f"delta must be finite [rad], got {self.delta}")


@dataclass(frozen=True)
class Forces:
    """Everything (34) needs at one state, Pucci coordinates (inertial unless 'body').

    F [N] (27a); F_p [N] (27b); F_body, F_p_body: R^T F, R^T F_p ('F̄', 'F̄_p'); alpha [rad];
    lam (15); cbar_l, cbar_d (11); speed |ẋ_a| [m/s]; k (32).
    """

    F: np.ndarray
    F_p: np.ndarray
    F_body: np.ndarray
    F_p_body: np.ndarray
    alpha: float
    lam: float
    cbar_l: float
    cbar_d: float
    speed: float
    k: float


def aerodynamic_force(model: PucciModel, xdot_a: np.ndarray, theta_p: float) -> np.ndarray:
    """Pucci (2) in inertial coordinates [N]: ``k_a |ẋ_a| [c_L S - c_D I] ẋ_a`` for the air velocity
    ẋ_a [m/s] in (i0, j0) and the orientation θ_p [rad]."""
    xa = np.asarray(xdot_a, dtype=float)
    speed = float(np.hypot(xa[0], xa[1]))
    if speed == 0.0:
        return np.zeros(2)
    alpha = angle_of_attack(theta_p, xa, model.delta)
    cl, cd = model.coefficients.coefficients(alpha)
    return model.k_a * speed * (cl * (S @ xa) - cd * xa)


def forces(model: PucciModel, xdot_a, theta_p: float, a_ref) -> Forces:
    """Apparent force F (27a)/(8), transformed force F_p (27b)/(14a), and the gain k (32).

    Args:
        xdot_a: air velocity ẋ_a [m/s] in (i0, j0).
        theta_p: Pucci's orientation θ_p [rad].
        a_ref: reference acceleration ẍ_r [m/s²] in (i0, j0).
    """
    xa = np.asarray(xdot_a, dtype=float)
    ar = np.asarray(a_ref, dtype=float)
    speed = float(np.hypot(xa[0], xa[1]))
    m, ka, d = model.mass, model.k_a, model.delta
    base = m * model.gravity * np.array([1.0, 0.0]) - m * ar
    R = rotation(theta_p)
    if speed == 0.0:
        # no air velocity: no aerodynamic force, α undefined (reported as 0), λ irrelevant
        F = base.copy()
        Fb = R.T @ F
        return Forces(F, F.copy(), Fb, Fb.copy(), 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
    alpha = angle_of_attack(theta_p, xa, d)
    cl, cd = model.coefficients.coefficients(alpha)
    lam = float(lambda_(alpha, model.coefficients, d))
    cbl = cl - lam * math.sin(alpha + d)
    cbd = cd + lam * math.cos(alpha + d)
    F = base + ka * speed * (cl * (S @ xa) - cd * xa)
    F_p = base + ka * speed * (cbl * (S @ xa) - cbd * xa)
    Fb, Fpb = R.T @ F, R.T @ F_p
    dcbl, dcbd = cbar_derivatives(alpha, model.coefficients, d)
    n2 = float(F_p @ F_p)
    # (32); F̄_2 = F̄_p2 because F and F_p differ along i only
    slope = math.cos(alpha + d) * float(dcbd) - math.sin(alpha + d) * float(dcbl)
    kinv = 1.0 + ka * speed**2 * Fb[1] * slope / n2 if n2 > 0 else math.inf
    return Forces(F, F_p, Fb, Fpb, alpha, lam, float(cbl), float(cbd), speed, 1.0 / kinv)


def transformed_thrust(thrust: float, lam: float, k_a: float, speed: float) -> float:
    """Pucci (14b): ``T_p = T + k_a λ |ẋ_a|²`` [N] from the thrust T [N], λ (dimensionless), k_a [kg/m]
    and the airspeed |ẋ_a| [m/s]."""
    return thrust + k_a * lam * speed * speed


def mu_tau(s: float | np.ndarray, tau: float):
    """Pucci (33): ``sin(π s² / (2 τ²))`` for ``s <= τ``, 1 beyond; τ > 0 (same unit as s: N in (34))."""
    if not (tau > 0 and math.isfinite(tau)):
        raise ValueError(f"tau must be positive and finite, got {tau}")
    s = np.asarray(s, dtype=float)
    out = np.where(s <= tau, np.sin(np.pi * s * s / (2.0 * tau * tau)), 1.0)
    return float(out) if out.ndim == 0 else out


# --- the project frame -> Pucci's, in one place -------------------------------------------------------


def from_project(vx: float, vz: float, theta: float) -> tuple[np.ndarray, float]:
    """Project world velocity (vx forward, vz up) [m/s] and pitch θ [rad] -> (ẋ in (i0, j0), θ_p).

    Vectors transform like positions: ``(p1, p2) = (-z, x)`` (:func:`frames.world_to_pucci`);
    ``θ_p = θ - π/2`` (:func:`frames.pitch_to_pucci`).
    """
    return np.array(world_to_pucci(vx, vz), dtype=float), pitch_to_pucci(theta)


def vector_from_project(ax: float, az: float) -> np.ndarray:
    """Any project world vector (x, z) -> (i0, j0) coordinates (same unit: m/s, m/s², N...)."""
    return np.array(world_to_pucci(ax, az), dtype=float)
