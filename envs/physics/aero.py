"""Lift and drag coefficient models, valid for every angle of attack α in [-π, π).

Each model is a frozen dataclass of its parameters; its formula is compiled, written once in
``envs/physics/native/aero_model.h`` and shared with the MuJoCo plugin that flies it. Evaluate it on
floats (``model.coefficients(alpha)``) or arrays (``model.coefficients_array(alpha)``). α is in
radians, in the convention of :mod:`tailsitter.envs.frames`; coefficients are dimensionless and
refer to the surface's reference area. Forces follow Pucci et al. (2):
``F = ½ ρ |v_a| A [c_L(α) v_a⊥ - c_D(α) v_a]`` (:mod:`tailsitter.envs.physics.wrench`).

Sources
- Pucci, Hamel, Morin, Samson, "Nonlinear Control of Aerial Vehicles Subjected to Aerodynamic
  Forces", CDC 2013: flat-plate-like model (17), small-angle model (19), smooth rectangle (21),
  blend (22), NACA 0021 parameters (23) fitted to Sheldahl & Klimas (SAND80-2114).
- Casau, Cabecinhas, Silvestre, "Hybrid Control Strategy for the Autonomous Transition Flight of
  a Fixed-Wing Aircraft", IEEE TCST 2013, Section V: the Beard & McLain stall blend with the
  paper's constants.
"""

from __future__ import annotations

import ctypes
import math
from dataclasses import astuple, dataclass
from functools import cached_property
from typing import ClassVar, Protocol, runtime_checkable

import numpy as np

from tailsitter.envs.physics import native_aero


@runtime_checkable
class CoefficientModel(Protocol):
    """Anything that maps α [rad] to (c_L, c_D). The simulator flies the compiled models below."""

    def coefficients(self, alpha: float) -> tuple[float, float]: ...

    def coefficients_array(self, alpha: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...


class _CompiledModel:
    """Shared front end of a compiled model: ``KIND`` and the dataclass fields as parameters."""

    KIND: ClassVar[int]

    @property
    def native(self) -> tuple[int, tuple[float, ...]]:
        """``(kind, parameters)`` of the compiled formula (``envs/physics/native/aero_model.h``)."""
        return self.KIND, tuple(float(v) for v in astuple(self))

    def __post_init__(self) -> None:
        kind, params = self.native
        native_aero.check_model(kind, params)  # ValueError naming the bad parameter

    def __getstate__(self) -> dict:
        """Pickle and copy without the cached ctypes buffers (rebuilt on first use)."""
        return {k: v for k, v in self.__dict__.items() if k != "_scalar_call"}

    @cached_property
    def _scalar_call(self) -> tuple[int, int, ctypes.Array]:
        kind, params = self.native
        p = (ctypes.c_double * native_aero.MODEL_NPARAM)(*params)
        return kind, p, (ctypes.c_double * 2)()

    def coefficients(self, alpha: float) -> tuple[float, float]:
        """(c_L, c_D) at one angle of attack α [rad] (any real; wrapped to [-π, π))."""
        kind, p, out = self._scalar_call
        native_aero.LIBRARY.ts_coefficients_one(kind, p, float(alpha), out)
        return out[0], out[1]

    def coefficients_array(self, alpha) -> tuple[np.ndarray, np.ndarray]:
        """(c_L, c_D) for an array of angles of attack [rad] (same shape)."""
        kind, params = self.native
        return native_aero.coefficients(kind, params, alpha)

    def derivatives_array(self, alpha, step: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
        """(dc_L/dα, dc_D/dα) [1/rad] by central differences (error ~1e-10 for these models)."""
        a = np.asarray(alpha, dtype=float)
        cl_p, cd_p = self.coefficients_array(a + step)
        cl_m, cd_m = self.coefficients_array(a - step)
        return (cl_p - cl_m) / (2 * step), (cd_p - cd_m) / (2 * step)


@dataclass(frozen=True)
class BlendedNacaModel(_CompiledModel):
    """Pucci (22): the small-angle model (19) blended into the large-angle model (17).

    ``c_L = c_LS σ(ᾱ, k_L, α) + c_LL (1 - σ(ᾱ, k_L, α))`` and the same for c_D with k_D, where
    ``σ = (1 + tanh(k ᾱ² - k α²)) / (1 + tanh(k ᾱ²))`` is the smooth rectangle (21).
    Parameters: c0..c3 (dimensionless), ``alpha_bar`` [rad], ``k_lift``, ``k_drag`` [1/rad²].
    """

    KIND: ClassVar[int] = 1
    c0: float
    c1: float
    c2: float
    c3: float
    alpha_bar: float
    k_lift: float
    k_drag: float

    @property
    def small_angle(self) -> SmallAngleModel:
        """Its small-angle part (19)."""
        return SmallAngleModel(self.c0, self.c2, self.c3)

    @property
    def large_angle(self) -> FlatPlateModel:
        """Its large-angle part (17)."""
        return FlatPlateModel(self.c0, self.c1)


@dataclass(frozen=True)
class BeardMcLainModel(_CompiledModel):
    """The stall blend of Beard & McLain as used by Casau et al. (Section V, Fig. 11).

    ``χ(α) = (1 + e^{-M(α-α0)} + e^{M(α+α0)}) / ((1 + e^{-M(α-α0)})(1 + e^{M(α+α0)}))``,
    ``c_L = (1 - χ)(C_L0 + C_Lα α) + χ 2 sign(α) sin²α cos α``.
    Drag is not given over the whole range by the paper; our explicit choice (stated in the
    README) blends the paper's polar with the Newtonian flat plate that goes with that lift:
    ``c_D = C_D0 + (1 - χ) k (C_L0 + C_Lα α)² + χ 2 |sin α|³``.
    Parameters: ``M`` [1/rad], ``alpha0`` [rad], ``cl0``, ``cl_alpha`` [1/rad], ``cd0``, ``k``.
    """

    KIND: ClassVar[int] = 2
    M: float = 8.9372
    alpha0: float = 0.1426
    cl0: float = 0.0
    cl_alpha: float = 5.5370
    cd0: float = 0.0196
    k: float = 0.0112


@dataclass(frozen=True)
class FlatPlateModel(_CompiledModel):
    """Pucci (17): ``c_L = c1 sin 2α``, ``c_D = c0 + 2 c1 sin²α``. Good at large α."""

    KIND: ClassVar[int] = 3
    c0: float
    c1: float


@dataclass(frozen=True)
class SmallAngleModel(_CompiledModel):
    """Pucci (19), thrust along the zero-lift line (δ = 0). Good at small α.

    ``c_L = 0.5 c2² sin 2α / d``, ``c_D = c0 + c2 c3 sin²α / d``, ``d = (c2 - c3) cos²α + c3``;
    near α = 0: ``c_L ≈ c2 α``, ``c_D ≈ c0 + c3 α²``.
    """

    KIND: ClassVar[int] = 4
    c0: float
    c2: float
    c3: float


NACA0021_RE160K = BlendedNacaModel(
    c0=14e-3, c1=0.95, c2=5.5, c3=0.3, alpha_bar=math.radians(11.0), k_lift=28.0, k_drag=167.0
)
"""Pucci (23), NACA 0021 at Re = 160e3."""

NACA0021_RE5E6 = BlendedNacaModel(
    c0=0.0078, c1=0.9430, c2=6.3025, c3=0.1378, alpha_bar=math.radians(18.0), k_lift=12.0, k_drag=86.0
)
"""Pucci (23), NACA 0021 at Re = 5e6."""

CASAU_NACA0025 = BeardMcLainModel()
"""Casau et al., Fig. 11 constants (fitted to NACA 0025, Re = 80e3)."""
