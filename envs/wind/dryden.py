"""Dryden turbulence (MIL-F-8785C): low-altitude parameters and the exact discretisation of the forming filters."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tailsitter.envs.wind.models import _ZERO, WindModel, _positive

FT = 0.3048
"""One foot [m]."""

KNOT = 1852.0 / 3600.0
"""One knot [m/s]."""

LOW_ALTITUDE_W20: dict[str, float] = {"light": 15.0 * KNOT, "moderate": 30.0 * KNOT, "severe": 45.0 * KNOT}
"""MIL-F-8785C §3.7.3.3 wind speeds at 20 ft (W20) for light / moderate / severe low-altitude
turbulence: 15, 30, 45 kt, here in m/s."""


# --- Dryden turbulence ----------------------------------------------------------------------------


@dataclass(frozen=True)
class DrydenParameters:
    """Parameters of :class:`DrydenTurbulence` (all > 0, SI).

    Attributes:
        sigma_u: RMS of the longitudinal gust u [m/s].
        sigma_w: RMS of the vertical gust w [m/s].
        length_u: scale length L_u [m].
        length_w: scale length L_w [m].
        airspeed: mean airspeed V [m/s] that converts the frozen spatial field to time (Taylor).
        dt: discretisation step [s] (the physics step).
    """

    sigma_u: float
    sigma_w: float
    length_u: float
    length_w: float
    airspeed: float
    dt: float

    def __post_init__(self) -> None:
        for name, unit in (
            ("sigma_u", "m/s"),
            ("sigma_w", "m/s"),
            ("length_u", "m"),
            ("length_w", "m"),
            ("airspeed", "m/s"),
            ("dt", "s"),
        ):
            object.__setattr__(self, name, _positive(f"DrydenTurbulence.{name}", getattr(self, name), unit))


def mil_f_8785c_low_altitude(altitude: float, w20: float) -> tuple[float, float, float, float]:
    """MIL-F-8785C low-altitude (h < 1000 ft) Dryden intensities and scale lengths.

    With h in feet (the spec's unit): ``L_w = h``, ``L_u = h / (0.177 + 0.000823 h)^1.2``,
    ``σ_w = 0.1 W20``, ``σ_u = σ_w / (0.177 + 0.000823 h)^0.4`` (also MIL-HDBK-1797).

    Args:
        altitude: height above ground h [m], in (0, 304.8]. Below 10 ft (3.048 m) it is raised to
            10 ft (our choice: the spec's model is for 10 ft < h < 1000 ft, and L_w = h would vanish
            near the ground).
        w20: mean wind speed at 20 ft = 6.1 m above ground [m/s], > 0 (see :data:`LOW_ALTITUDE_W20`).

    Returns:
        ``(sigma_u, sigma_w, length_u, length_w)`` in m/s, m/s, m, m.
    """
    altitude = _positive("altitude", altitude, "m")
    w20 = _positive("w20 (wind speed at 6 m)", w20, "m/s")
    if altitude > 1000.0 * FT:
        raise ValueError(
            f"altitude must be at most 304.8 m (1000 ft) for the MIL-F-8785C low-altitude model, got {altitude} m; "
            "pass sigma_u, sigma_w, length_u, length_w explicitly for higher altitudes"
        )
    h_ft = max(altitude / FT, 10.0)
    k = 0.177 + 0.000823 * h_ft
    sigma_w = 0.1 * w20
    sigma_u = sigma_w / k**0.4
    length_w = h_ft * FT
    length_u = h_ft / k**1.2 * FT
    return sigma_u, sigma_w, length_u, length_w


def _scaled_exp_moment(n: int, x: float) -> float:
    """``∫_0^1 s^n e^{-x s} ds`` for x ≥ 0, as the positive series
    ``e^{-x} Σ_k x^k / ((n+1)(n+2)…(n+k+1))`` (no cancellation; used for x ≤ 2)."""
    term = 1.0 / (n + 1)
    total = term
    k = 0
    while term > 1e-18 * total:
        k += 1
        term *= x / (n + k + 1)
        total += term
    return math.exp(-x) * total


_Matrix2 = tuple[tuple[float, float], tuple[float, float]]


def dryden_vertical_discretisation(h: float) -> tuple[_Matrix2, tuple[float, float, float]]:
    """Exact discretisation of the normalised second-order Dryden vertical filter.

    With a = V/L_w, the filter ``H_w(s) = σ_w √a (a + √3 s)/(s + a)²`` driven by unit white noise is
    realised by a state ζ = (ζ1, ζ2) whose stationary covariance is the identity and whose output is
    ``w = σ_w (ζ1 + √3 ζ2)/2``. Over one step of non-dimensional length ``h = a·dt``,
    ``ζ_{k+1} = Φ ζ_k + L n_k`` with n_k ~ N(0, I₂) and

    ``Φ = e^{-h} [[1 + h, h], [-h, 1 - h]]``,  ``L Lᵀ = Q = ∫_0^dt e^{Aτ} B Bᵀ e^{Aᵀτ} dτ``.

    Q is computed from moments of e^{-2hs} (no cancellation) for h ≤ 1, and as ``I − Φ Φᵀ``
    (stationarity) for h > 1.

    Returns:
        ``(Φ, (l11, l21, l22))``, the lower-triangular Cholesky factor of Q.
    """
    e = math.exp(-h)
    phi = (((1.0 + h) * e, h * e), (-h * e, (1.0 - h) * e))
    if h <= 1.0:
        j0, j1, j2 = (_scaled_exp_moment(n, 2.0 * h) for n in range(3))
        q11 = 4.0 * h**3 * j2
        q12 = 4.0 * h**2 * (j1 - h * j2)
        q22 = 4.0 * h * (j0 - 2.0 * h * j1 + h * h * j2)
    else:
        (p11, p12), (p21, p22) = phi
        q11 = 1.0 - (p11 * p11 + p12 * p12)
        q12 = -(p11 * p21 + p12 * p22)
        q22 = 1.0 - (p21 * p21 + p22 * p22)
    l11 = math.sqrt(q11)
    l21 = q12 / l11
    l22 = math.sqrt(max(q22 - l21 * l21, 0.0))
    return phi, (l11, l21, l22)


@dataclass(frozen=True)
class DrydenFilter:
    """The exact discretisation of the two forming filters at one step ``dt``, written once for one
    aircraft (floats) and many (arrays: the vector env's bank, :mod:`tailsitter.envs.wind.batch`).

    With unit normals ``n1, n2, n3`` per step: ``ξ' = φ_u ξ + g_u n1`` (u = σ_u ξ) and
    ``ζ' = Φ ζ + L (n2, n3)`` (w = σ_w (ζ1 + √3 ζ2)/2), Φ and L from
    :func:`dryden_vertical_discretisation`. Each episode draws one seed from the env's generator,
    then its own stream: 3 normals for the stationary start, then blocks of :attr:`block` normals,
    3 per step.
    """

    phi_u: float
    gain_u: float
    f11: float
    f12: float
    f21: float
    f22: float
    l11: float
    l21: float
    l22: float
    out_u: float
    out_w1: float
    out_w2: float
    inv_dt: float
    block: int = 3 * 1024

    @classmethod
    def of(cls, p: DrydenParameters) -> DrydenFilter:
        """The filter's exact discretisation at the control period of ``p`` (its ``dt``)."""
        h_u = p.airspeed * p.dt / p.length_u
        ((f11, f12), (f21, f22)), (l11, l21, l22) = dryden_vertical_discretisation(p.airspeed * p.dt / p.length_w)
        return cls(math.exp(-h_u), math.sqrt(-math.expm1(-2.0 * h_u)), f11, f12, f21, f22, l11, l21, l22,
                   p.sigma_u, 0.5 * p.sigma_w, 0.5 * math.sqrt(3.0) * p.sigma_w, 1.0 / p.dt)

    def step(self, xi, z1, z2, n1, n2, n3):
        """One step of the filter states (floats or arrays): ``(ξ, ζ1, ζ2)`` at the next step."""
        return (self.phi_u * xi + self.gain_u * n1,
                self.f11 * z1 + self.f12 * z2 + self.l11 * n2,
                self.f21 * z1 + self.f22 * z2 + self.l21 * n2 + self.l22 * n3)

    def output(self, xi, z1, z2):
        """The gust ``(u, w)`` [m/s] of the filter states."""
        return self.out_u * xi, self.out_w1 * z1 + self.out_w2 * z2

    def steps_at(self, t):
        """The step whose value holds at time ``t`` [s]: floor(t/dt), with a 1e-6-step tolerance for
        rounding in ``t`` (a float or a numpy array)."""
        return (t * self.inv_dt + 1e-6) // 1

    def episode(self, rng: np.random.Generator) -> tuple[np.random.Generator, np.ndarray, np.ndarray]:
        """An episode's own generator (one draw from ``rng`` seeds it), its stationary start
        ``(ξ, ζ1, ζ2)`` and its first block of normals."""
        own = np.random.default_rng(int(rng.integers(0, 2**63 - 1)))
        start = own.standard_normal(3)
        return own, start, own.standard_normal(self.block)


class DrydenTurbulence(WindModel):
    """Dryden turbulence, MIL-F-8785C §3.7.2 / MIL-HDBK-1797 forming filters, in the time domain.

    Longitudinal gust u along world +x, first-order filter::

        H_u(s) = σ_u √(2 L_u/(π V)) / (1 + (L_u/V) s)

    vertical gust w along world +z, second-order filter::

        H_w(s) = σ_w √(L_w/(π V)) (1 + √3 (L_w/V) s) / (1 + (L_w/V) s)²

    (the spec's forms, for white noise of unit spectral density in the spec's one-sided convention
    ``Var = ∫_0^∞ Φ(ω) dω``; equivalently ``σ_u √(2a_u)/(s + a_u)`` and
    ``σ_w √a_w (a_w + √3 s)/(s + a_w)²`` for unit-intensity white noise, E n(t) n(t') = δ(t − t'),
    with a = V/L). The stationary statistics are ``Var u = σ_u²``, ``Var w = σ_w²``,
    ``R_u(τ) = σ_u² e^{-Vτ/L_u}`` and ``R_w(τ) = σ_w² e^{-Vτ/L_w} (1 − Vτ/(2 L_w))``.

    Discretisation at ``dt``, exact in distribution (no Euler error whatever V dt / L is):
    u_{k+1} = φ u_k + σ_u √(1 − φ²) n_k with φ = e^{-V dt/L_u}; w as in
    :func:`dryden_vertical_discretisation`. Each episode starts from the stationary distribution.

    The field is uniform in space (``x, z`` are ignored) and is sampled in time with the fixed
    airspeed V (Taylor's frozen-field hypothesis); the components are applied in world axes, not in
    the aircraft's wind axes, which the spec assumes: a simplification for a planar tail-sitter
    whose flight path changes by 90° between hover and level flight. Choose V as the nominal
    airspeed of the manoeuvre; at small V the correlation time L/V becomes long. In hover (airspeed
    ≈ 0) Taylor's hypothesis has no meaning: V is then the speed of a mean wind carrying the frozen
    field past the aircraft, a convection speed of the user's choosing (the Hover task's default
    is 5 m/s at a fixed 20 m altitude: correlation times L_u/V = 23 s, L_w/V = 4 s), and the
    altitude is fixed at the given one, not the aircraft's.

    ``velocity(t, ...)`` advances the filter by whole steps of ``dt`` up to ``t``: the value at
    ``t`` is that of step ``floor(t/dt)`` (with a 1e-6-step tolerance for rounding in ``t``). So
    the sequence depends only on the seed, not on how often ``velocity`` is called.
    """

    def __init__(self, sigma_u: float, sigma_w: float, length_u: float, length_w: float, airspeed: float, dt: float):
        self.params = DrydenParameters(sigma_u, sigma_w, length_u, length_w, airspeed, dt)
        self.filter = DrydenFilter.of(self.params)
        self._rng: np.random.Generator | None = None
        self._t_last = math.inf  # velocity() before reset() fails through the "time went back" check
        self._n = 0
        self._xi = self._z1 = self._z2 = 0.0
        self._noise: list[float] = []
        self._i = 0
        self._out = _ZERO

    @classmethod
    def low_altitude(cls, altitude: float, w20: float, airspeed: float, dt: float) -> DrydenTurbulence:
        """MIL-F-8785C low-altitude turbulence (:func:`mil_f_8785c_low_altitude`).

        Args:
            altitude: height above ground [m], in (0, 304.8].
            w20: wind speed at 6 m (20 ft) [m/s]; 7.7 / 15.4 / 23.2 m/s for light / moderate / severe.
            airspeed: mean airspeed V [m/s].
            dt: discretisation step [s].
        """
        sigma_u, sigma_w, length_u, length_w = mil_f_8785c_low_altitude(altitude, w20)
        return cls(sigma_u, sigma_w, length_u, length_w, airspeed, dt)

    def __repr__(self) -> str:
        p = self.params
        return (
            f"DrydenTurbulence(sigma_u={p.sigma_u!r}, sigma_w={p.sigma_w!r}, length_u={p.length_u!r}, "
            f"length_w={p.length_w!r}, airspeed={p.airspeed!r}, dt={p.dt!r})"
        )

    def reset(self, rng: np.random.Generator) -> None:
        """Seed the turbulence from one draw of ``rng`` and start from the stationary distribution."""
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"DrydenTurbulence.reset expects a numpy.random.Generator, got {type(rng).__name__}")
        self._rng, start, block = self.filter.episode(rng)
        self._xi, self._z1, self._z2 = start.tolist()
        self._noise = block.tolist()
        self._i = 0
        self._n = 0
        self._t_last = -math.inf
        self._out = self.filter.output(self._xi, self._z1, self._z2)

    def velocity(self, t: float, x: float, z: float) -> tuple[float, float]:
        if t < self._t_last:
            self._time_went_back(t)
        self._t_last = t
        n = int(self.filter.steps_at(t))
        if n > self._n:
            self._advance(n)
        return self._out

    def _time_went_back(self, t: float) -> None:
        if self._rng is None:
            raise RuntimeError("DrydenTurbulence.velocity called before reset(rng)")
        raise ValueError(
            f"DrydenTurbulence.velocity: time went back from t = {self._t_last!r} s to t = {t!r} s; "
            "t must be non-decreasing within an episode (call reset(rng) to start a new one)"
        )

    def _advance(self, n: int) -> None:
        """Advance the filter state from step ``self._n`` to step ``n``."""
        step, block = self.filter.step, self.filter.block
        xi, z1, z2 = self._xi, self._z1, self._z2
        noise, i = self._noise, self._i
        for _ in range(n - self._n):
            if i == block:
                noise = self._noise = self._rng.standard_normal(block).tolist()
                i = 0
            xi, z1, z2 = step(xi, z1, z2, noise[i], noise[i + 1], noise[i + 2])
            i += 3
        self._xi, self._z1, self._z2 = xi, z1, z2
        self._i = i
        self._n = n
        self._out = self.filter.output(xi, z1, z2)
