"""Lift and drag coefficient models, valid for every angle of attack α in [-π, π).

Each model is a frozen dataclass with one formula, written once and evaluated either on floats
(``model.coefficients(alpha)``, the simulator's per-substep hot path, using :mod:`math`) or on
arrays (``model.coefficients_array(alpha)``, using :mod:`numpy`). α is in radians, in the
convention of :mod:`tailsitter.envs.frames`; coefficients are dimensionless and refer to the
surface's reference area. Forces follow Pucci et al. (2):
``F = ½ ρ |v_a| A [c_L(α) v_a⊥ - c_D(α) v_a]`` (see :func:`aerodynamic_force`).

Sources
- Pucci, Hamel, Morin, Samson, "Nonlinear Control of Aerial Vehicles Subjected to Aerodynamic
  Forces": flat-plate-like model (17), small-angle model (19), smooth rectangle (21), blend (22),
  NACA 0021 parameters (23) fitted to Sheldahl & Klimas (SAND80-2114).
- Casau, Cabecinhas, Silvestre, "Hybrid Control Strategy for the Autonomous Transition Flight of
  a Fixed-Wing Aircraft", Section V: the Beard & McLain stall blend with the paper's constants.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from types import ModuleType
from typing import Protocol, runtime_checkable

import numpy as np

_TWO_PI = 2.0 * math.pi


def _wrap(alpha, xp: ModuleType | None = None):
    """α wrapped to [-π, π); ``%`` works the same on floats and numpy arrays."""
    return (alpha + math.pi) % _TWO_PI - math.pi


@runtime_checkable
class CoefficientModel(Protocol):
    """Anything that maps α [rad] to (c_L, c_D)."""

    def coefficients(self, alpha: float) -> tuple[float, float]: ...

    def coefficients_array(self, alpha: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...


class _Model:
    """Shared front end: a model implements ``_formula(alpha, xp)`` once, for math and numpy."""

    def _formula(self, alpha, xp: ModuleType):  # pragma: no cover - abstract
        raise NotImplementedError

    def coefficients(self, alpha: float) -> tuple[float, float]:
        """(c_L, c_D) at one angle of attack α [rad] (any real; wrapped to [-π, π))."""
        return self._formula(alpha, math)

    def coefficients_array(self, alpha) -> tuple[np.ndarray, np.ndarray]:
        """(c_L, c_D) for an array of angles of attack [rad]."""
        cl, cd = self._formula(np.asarray(alpha, dtype=float), np)
        return np.asarray(cl, dtype=float), np.asarray(cd, dtype=float)

    def derivatives_array(self, alpha, step: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
        """(dc_L/dα, dc_D/dα) [1/rad] by central differences (error ~1e-10 for these models)."""
        a = np.asarray(alpha, dtype=float)
        cl_p, cd_p = self.coefficients_array(a + step)
        cl_m, cd_m = self.coefficients_array(a - step)
        return (cl_p - cl_m) / (2 * step), (cd_p - cd_m) / (2 * step)


@dataclass(frozen=True)
class FlatPlateModel(_Model):
    """Pucci (17): ``c_L = c1 sin 2α``, ``c_D = c0 + 2 c1 sin²α``. Good at large α."""

    c0: float
    c1: float

    def _formula(self, alpha, xp):
        s = xp.sin(alpha)
        return self.c1 * xp.sin(2.0 * alpha), self.c0 + 2.0 * self.c1 * s * s


@dataclass(frozen=True)
class SmallAngleModel(_Model):
    """Pucci (19), thrust along the zero-lift line (δ = 0). Good at small α.

    ``c_L = 0.5 c2² sin 2α / d``, ``c_D = c0 + c2 c3 sin²α / d``, ``d = (c2 - c3) cos²α + c3``;
    near α = 0: ``c_L ≈ c2 α``, ``c_D ≈ c0 + c3 α²``.
    """

    c0: float
    c2: float
    c3: float

    def _formula(self, alpha, xp):
        s, c = xp.sin(alpha), xp.cos(alpha)
        d = (self.c2 - self.c3) * c * c + self.c3
        return 0.5 * self.c2 * self.c2 * xp.sin(2.0 * alpha) / d, self.c0 + self.c2 * self.c3 * s * s / d


def smooth_rectangle(alpha_bar: float, k: float, alpha, xp: ModuleType = np):
    """Pucci (21): ``σ = (1 + tanh(k ᾱ² - k α²)) / (1 + tanh(k ᾱ²))``, α wrapped to [-π, π).

    ≈ 1 for |α| < ᾱ, ≈ 0 beyond; exactly 1 at α = 0.
    """
    a = _wrap(alpha, xp)
    kab2 = k * alpha_bar * alpha_bar
    return (1.0 + xp.tanh(kab2 - k * a * a)) / (1.0 + math.tanh(kab2))


@dataclass(frozen=True)
class BlendedNacaModel(_Model):
    """Pucci (22): the small-angle model (19) blended into the large-angle model (17).

    ``c_L = c_LS σ(ᾱ, k_L, α) + c_LL (1 - σ(ᾱ, k_L, α))`` and the same for c_D with k_D.
    Parameters: c0..c3 (dimensionless), ``alpha_bar`` [rad], ``k_lift``, ``k_drag`` [1/rad²].
    """

    c0: float
    c1: float
    c2: float
    c3: float
    alpha_bar: float
    k_lift: float
    k_drag: float

    @cached_property
    def _sigma_norms(self) -> tuple[float, float]:
        """Denominators ``1 + tanh(k ᾱ²)`` of (21) for k_L and k_D."""
        ab2 = self.alpha_bar * self.alpha_bar
        return 1.0 + math.tanh(self.k_lift * ab2), 1.0 + math.tanh(self.k_drag * ab2)

    @property
    def small_angle(self) -> SmallAngleModel:
        return SmallAngleModel(self.c0, self.c2, self.c3)

    @property
    def large_angle(self) -> FlatPlateModel:
        return FlatPlateModel(self.c0, self.c1)

    def _formula(self, alpha, xp):
        a = (alpha + math.pi) % _TWO_PI - math.pi  # _wrap, inlined: this is the per-substep hot path
        s, c = xp.sin(a), xp.cos(a)
        s2, sin2a = s * s, 2.0 * s * c
        c0, c1, c2, c3 = self.c0, self.c1, self.c2, self.c3
        d = (c2 - c3) * c * c + c3
        cl_small = 0.5 * c2 * c2 * sin2a / d
        cd_small = c0 + c2 * c3 * s2 / d
        cl_large = c1 * sin2a
        cd_large = c0 + 2.0 * c1 * s2
        a2 = a * a
        kl, kd, ab2 = self.k_lift, self.k_drag, self.alpha_bar * self.alpha_bar
        norm_l, norm_d = self._sigma_norms
        sig_l = (1.0 + xp.tanh(kl * (ab2 - a2))) / norm_l
        sig_d = (1.0 + xp.tanh(kd * (ab2 - a2))) / norm_d
        return (
            cl_large + (cl_small - cl_large) * sig_l,
            cd_large + (cd_small - cd_large) * sig_d,
        )


NACA0021_RE160K = BlendedNacaModel(
    c0=14e-3, c1=0.95, c2=5.5, c3=0.3, alpha_bar=math.radians(11.0), k_lift=28.0, k_drag=167.0
)
"""Pucci (23), NACA 0021 at Re = 160e3."""

NACA0021_RE5E6 = BlendedNacaModel(
    c0=0.0078, c1=0.9430, c2=6.3025, c3=0.1378, alpha_bar=math.radians(18.0), k_lift=12.0, k_drag=86.0
)
"""Pucci (23), NACA 0021 at Re = 5e6."""


@dataclass(frozen=True)
class BeardMcLainModel(_Model):
    """The stall blend of Beard & McLain as used by Casau et al. (Section V, Fig. 11).

    ``χ(α) = (1 + e^{-M(α-α0)} + e^{M(α+α0)}) / ((1 + e^{-M(α-α0)})(1 + e^{M(α+α0)}))``,
    ``c_L = (1 - χ)(C_L0 + C_Lα α) + χ 2 sign(α) sin²α cos α``.
    Drag is not given over the whole range by the paper; our explicit choice (stated in the
    README) blends the paper's polar with the Newtonian flat plate that goes with that lift:
    ``c_D = C_D0 + (1 - χ) k (C_L0 + C_Lα α)² + χ 2 |sin α|³``.
    """

    M: float = 8.9372
    alpha0: float = 0.1426
    cl0: float = 0.0
    cl_alpha: float = 5.5370
    cd0: float = 0.0196
    k: float = 0.0112

    def _formula(self, alpha, xp):
        a = (alpha + math.pi) % _TWO_PI - math.pi  # _wrap, inlined (hot path)
        # exp(M(|a| + a0)) overflows only past |a| ~ 79 rad; a is wrapped to [-pi, pi).
        e_minus = xp.exp(-self.M * (a - self.alpha0))
        e_plus = xp.exp(self.M * (a + self.alpha0))
        chi = (1.0 + e_minus + e_plus) / ((1.0 + e_minus) * (1.0 + e_plus))
        s, c = xp.sin(a), xp.cos(a)
        s2 = s * s
        linear = self.cl0 + self.cl_alpha * a
        sign = xp.copysign(1.0, a)
        cl = (1.0 - chi) * linear + chi * 2.0 * sign * s2 * c
        cd = self.cd0 + (1.0 - chi) * self.k * linear * linear + chi * 2.0 * s2 * xp.fabs(s)
        return cl, cd


CASAU_NACA0025 = BeardMcLainModel()
"""Casau et al., Fig. 11 constants (fitted to NACA 0025, Re = 80e3)."""


def aerodynamic_force(
    model: CoefficientModel, half_rho_area: float, v_air_x: float, v_air_z: float, theta: float
) -> tuple[float, float, float, float]:
    """World-frame aerodynamic force of one surface, Pucci (2).

    Args:
        half_rho_area: ``½ ρ A`` [kg/m].
        v_air_x, v_air_z: air-relative velocity of the surface in the world [m/s].
        theta: pitch [rad].

    Returns:
        ``(F_x, F_z, lift, drag)`` [N]; lift along ``v_air`` rotated +90°, drag along ``-v_air``.
    """
    speed = math.hypot(v_air_x, v_air_z)
    if speed == 0.0:
        return 0.0, 0.0, 0.0, 0.0
    alpha = theta - math.atan2(v_air_z, v_air_x)
    cl, cd = model.coefficients(alpha)
    k = half_rho_area * speed
    return k * (-cl * v_air_z - cd * v_air_x), k * (cl * v_air_x - cd * v_air_z), k * speed * cl, k * speed * cd
