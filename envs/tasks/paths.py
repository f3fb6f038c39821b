"""Closed planar paths in the world (x, z) plane, parametrised by arc length.

Used by the ``PathFollowing`` task and by Consolini et al.'s path-following controller
(``consolini-pvtol-path-following.txt``); the preset paths are in :mod:`.path_presets`. Every path is a regular Jordan curve traversed
counter-clockwise; all public functions take the **arc length** ``s`` [m] (any real number, taken
modulo the length ``L``) and accept a float or an array:

- ``point(s)`` -> (x, z); ``tangent(s)`` -> unit tangent σ'(s) (direction of travel);
- ``normal(s)`` -> unit normal, the tangent rotated by +90°, i.e. to the LEFT of travel
  (towards the inside of a counter-clockwise curve); it is Consolini's τ = R_{π/2} σ' of (26);
- ``curvature(s)`` -> signed curvature κ = φ' [1/m] (positive when turning left);
- ``curvature_derivative(s)`` -> dκ/ds = φ'' [1/m²] (needed by f'' in Consolini (18));
- ``tangent_angle(s)`` -> φ(s) = atan2(t_z, t_x) in [-π, π) (Consolini's φ, defined mod 2π);
- ``project(x, z, s_guess=None)`` -> :class:`Projection`, the closest point of the path;
  ``closest(xp, x, z, s_guess)`` the same, written once for floats and arrays (:mod:`tailsitter.envs.xp`).

How arc length is computed
--------------------------
Each path has a smooth T-periodic parametrisation σ̂(t) (not unit speed, except the circle)
with closed-form derivatives up to third order. At construction the arc-length function
g(t) = ∫_0^t |σ̂'| dτ (Consolini (25)) is integrated with 8-point Gauss–Legendre on each of
N = 2048 equal t-intervals (error ~1e-13 on these curves), giving L = g(T). Two periodic cubic
Hermite tables are then built, both using the exact derivative at each knot:
s(t) on uniform t-knots (slope |σ̂'(t)|) and its inverse t(s) on uniform s-knots (knots found
by Newton on g(t) = s, slope 1/|σ̂'|). Their interpolation error is below 1e-10 m. Geometry at
arc length s is σ̂ and its derivatives evaluated at t(s), so points lie exactly on the curve.

Projection (Consolini Section 5.1, (24)–(27))
---------------------------------------------
``project`` minimises |p - σ̂(t)|² over t: without ``s_guess``, a global search over 512
precomputed curve samples picks the closest one; with ``s_guess``, the search starts at
t(s_guess). Newton's method on (p - σ̂)·σ̂' = 0 then refines t (steps are limited to one grid
spacing; where the Newton denominator is not positive, a Gauss–Newton step is used instead).
``s = g(t*)`` follows from the table, ``signed_distance = (p - point)·normal`` (Consolini's ξ1 of
(26), positive to the left of travel). A warm start is only a local search: pass ``s_guess``
only when it is known to be close (e.g. the previous control step).

Symmetry (Consolini Assumption 1 (i))
-------------------------------------
All three presets are symmetric about the vertical line x = x_c (``symmetry_axis_x``). The
lowest point on that axis has φ = 0; its arc length is ``theta0``. For the circle and the Cassini
oval s = 0 is the right-most point (t = 0), so θ0 = [-L/4]_L = 3L/4 as in the paper; for the
spline s = 0 is the first interpolation point (4, 0) and θ0 is the arc length of (0, -2)
(not 3L/4, since the spline is not symmetric about the horizontal axis).
Assumption 1 (ii), the curvature condition (3), is :meth:`Path.satisfies_curvature_condition`.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import NamedTuple

import numpy as np

from tailsitter.envs.frames import wrap_angle_array
from tailsitter.envs.xp import ARRAYS, FLOATS

_N_TABLE = 2048
_N_SEARCH = 512
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(8)


class Projection(NamedTuple):
    """Closest point of a path to a query point p = (x, z).

    Attributes:
        s: arc length of the closest point, in [0, L) [m].
        point: the closest point σ(s), world (x, z) [m].
        tangent: unit tangent at s (direction of travel).
        normal: unit normal at s, tangent rotated +90° (left of travel).
        curvature: signed curvature at s [1/m].
        signed_distance: (p - point)·normal [m], positive to the left of travel.
    """

    s: float
    point: tuple[float, float]
    tangent: tuple[float, float]
    normal: tuple[float, float]
    curvature: float
    signed_distance: float


class _PeriodicHermite:
    """Periodic cubic Hermite interpolant on uniform knots: y(u) = slope·u + r(u), r periodic.

    :meth:`evaluate` is written once for floats and arrays (``xp``, :mod:`tailsitter.envs.xp`):
    its tables are Python lists for floats (numpy scalars are slow in plain arithmetic) and
    arrays for arrays.
    """

    def __init__(self, period: float, values: np.ndarray, derivatives: np.ndarray, slope: float) -> None:
        self.period = float(period)
        self.n = len(values)
        self.h = self.period / self.n
        knots = np.arange(self.n) * self.h
        r = np.append(values - slope * knots, values[0])  # residual, periodic
        hdr = self.h * np.append(derivatives - slope, derivatives[0] - slope)
        self.slope = float(slope)
        self._tables = {FLOATS.name: (r.tolist(), hdr.tolist()), ARRAYS.name: (r, hdr)}

    def evaluate(self, xp, u):
        """y(u), u taken modulo the period (a float, or an array)."""
        r, hdr = self._tables[xp.name]
        um = xp.mod(u, self.period)
        x = um / self.h
        k = xp.index(x, self.n)
        tau = x - k
        t1 = 1.0 - tau
        value = ((1 + 2 * tau) * t1 * t1 * xp.take(r, k) + tau * t1 * t1 * xp.take(hdr, k)
                 + tau * tau * (3 - 2 * tau) * xp.take(r, k + 1) + tau * tau * (tau - 1) * xp.take(hdr, k + 1))
        return self.slope * um + value

    def __call__(self, u):
        return self.evaluate(ARRAYS, np.asarray(u, dtype=float))


class Path(ABC):
    """A closed, counter-clockwise, regular planar curve in the world (x, z) plane.

    Subclasses give a T-periodic parametrisation σ̂(t) through :meth:`_derivs`; this class builds
    the arc-length tables and implements everything else in terms of arc length s.
    """

    name: str = "path"
    #: Period T of the raw parameter t.
    period: float
    #: Raw parameter of the symmetry point (lowest point on the symmetry axis, φ = 0).
    _t_symmetry: float
    #: x of the vertical symmetry axis [m].
    symmetry_axis_x: float

    def __init__(self) -> None:
        T = self.period
        h = T / _N_TABLE
        knots = np.arange(_N_TABLE) * h
        # Gauss–Legendre on each interval [t_k, t_k + h].
        nodes = knots[:, None] + 0.5 * h * (_GL_NODES[None, :] + 1.0)
        speed = self._speed(nodes.ravel()).reshape(nodes.shape)
        pieces = 0.5 * h * speed @ _GL_WEIGHTS
        s_knots = np.concatenate([[0.0], np.cumsum(pieces)[:-1]])
        self.length = float(np.sum(pieces))
        if not (self.length > 0 and math.isfinite(self.length)):
            raise ValueError(f"path {self.name!r}: length must be positive and finite, got {self.length}")
        speed_knots = self._speed(knots)
        self._s_of_t = _PeriodicHermite(T, s_knots, speed_knots, self.length / T)
        # Inverse table: t at uniform arc-length knots, by Newton on g(t) = s.
        L = self.length
        s_u = np.arange(_N_TABLE) * (L / _N_TABLE)
        t_u = s_u * (T / L)
        for _ in range(30):
            err = self._s_of_t(t_u) - s_u
            err = np.mod(err + 0.5 * L, L) - 0.5 * L
            t_u = t_u - err / self._speed(t_u)
            if np.max(np.abs(err)) < 1e-13 * L:
                break
        self._t_of_s = _PeriodicHermite(L, np.mod(t_u, T), 1.0 / self._speed(t_u), T / L)
        # Global-search grid.
        search_t = np.arange(_N_SEARCH) * (T / _N_SEARCH)
        self._search_t = {FLOATS.name: search_t.tolist(), ARRAYS.name: search_t}
        x, z = self._derivs(search_t, ARRAYS)[:2]
        self._search_xz = np.stack([x, z], axis=1)
        self.theta0 = float(self._s_of_t(self._t_symmetry)) % L

    # --- parametrisation (subclasses) -----------------------------------------------------------

    @abstractmethod
    def _derivs(self, t, xp):
        """σ̂ and its derivatives at raw parameter t: (x, z, x', z', x'', z'', x''', z''').

        ``xp`` is :data:`~tailsitter.envs.xp.FLOATS` (t a float) or
        :data:`~tailsitter.envs.xp.ARRAYS` (t an array); written once for both.
        """

    def _speed(self, t: np.ndarray) -> np.ndarray:
        d = self._derivs(np.asarray(t, dtype=float), ARRAYS)
        return np.hypot(d[2], d[3])

    def _t_at(self, xp, s):
        """Raw parameter t of arc length s (a float or an array)."""
        return self._t_of_s.evaluate(xp, s)

    def _s_at(self, xp, t):
        """Arc length of raw parameter t, not reduced modulo L."""
        return self._s_of_t.evaluate(xp, t)

    def t_of_s(self, s):
        """Raw parameter t of arc length s (array or float)."""
        return self._t_at(ARRAYS, np.asarray(s, dtype=float))

    def s_of_t(self, t):
        """Arc length s in [0, L) of raw parameter t (Consolini's g(t), (25))."""
        return np.mod(self._s_at(ARRAYS, np.asarray(t, dtype=float)), self.length)

    # --- geometry as functions of arc length ---------------------------------------------------

    def _at(self, s):
        return self._derivs(self.t_of_s(s), ARRAYS)

    def point(self, s) -> np.ndarray:
        """σ(s): world (x, z) [m], shape (2,) or (n, 2)."""
        x, z = self._at(s)[:2]
        return np.stack([x, z], axis=-1)

    def tangent(self, s) -> np.ndarray:
        """Unit tangent σ'(s), shape (2,) or (n, 2)."""
        d = self._at(s)
        v = np.hypot(d[2], d[3])
        return np.stack([d[2] / v, d[3] / v], axis=-1)

    def normal(self, s) -> np.ndarray:
        """Unit normal R_{+90°} σ'(s) (left of travel), shape (2,) or (n, 2)."""
        t = self.tangent(s)
        return np.stack([-t[..., 1], t[..., 0]], axis=-1)

    def tangent_angle(self, s):
        """φ(s) = angle of the tangent from world +x [rad], in [-π, π)."""
        d = self._at(s)
        phi = np.arctan2(d[3], d[2])
        return wrap_angle_array(phi)

    def curvature(self, s):
        """Signed curvature κ(s) = φ'(s) [1/m], positive turning left."""
        d = self._at(s)
        return _curvature(d)

    def curvature_derivative(self, s):
        """dκ/ds = φ''(s) [1/m²]."""
        d = self._at(s)
        return _curvature_derivative(d)

    def geometry_at(self, s: float) -> tuple[float, float, float, float, float, float, float]:
        """Everything at one arc length s (float, fast): (x, z, t_x, t_z, φ, κ, dκ/ds)."""
        t = self._t_at(FLOATS, float(s))
        d = self._derivs(t, FLOATS)
        v = math.hypot(d[2], d[3])
        tx, tz = d[2] / v, d[3] / v
        return d[0], d[1], tx, tz, math.atan2(tz, tx), _curvature(d), _curvature_derivative(d)

    # --- Assumption 1 --------------------------------------------------------------------------

    def max_abs_curvature(self, n: int = 4096) -> float:
        """max |κ| over n equally spaced arc lengths [1/m]."""
        return float(np.max(np.abs(self.curvature(np.arange(n) * (self.length / n)))))

    def curvature_limit(self, mu_over_eps: float) -> float:
        """Right-hand side of Consolini (3): sqrt((2π/L)² + (μ/ε)²) [1/m]."""
        if not (mu_over_eps > 0 and math.isfinite(mu_over_eps)):
            raise ValueError(f"mu_over_eps must be positive and finite, got {mu_over_eps}")
        return math.hypot(2 * math.pi / self.length, mu_over_eps)

    def satisfies_curvature_condition(self, mu_over_eps: float) -> bool:
        """Consolini Assumption 1 (ii), (3): |φ'(s)| < sqrt((2π/L)² + (μ/ε)²) for all s."""
        return self.max_abs_curvature() < self.curvature_limit(mu_over_eps)

    # --- projection ------------------------------------------------------------------------------

    def closest(self, xp, x, z, s_guess=None) -> Projection:
        """Closest point of the path to (x, z) [m], written once for floats and arrays (``xp``;
        each field of the :class:`Projection` is then a float or an array, ``point``, ``tangent``
        and ``normal`` pairs of them). Without ``s_guess``, a global search over the sampled
        curve starts Newton's method; with it, Newton starts at t(s_guess). See the module
        docstring (Section 5.1). The inputs are not checked (:meth:`project` checks them)."""
        T = self.period
        if s_guess is None:
            d2 = ((self._search_xz[:, 0] - np.asarray(x)[..., None]) ** 2
                  + (self._search_xz[:, 1] - np.asarray(z)[..., None]) ** 2)
            t = xp.take(self._search_t[xp.name], np.argmin(d2, axis=-1))
            max_step = T / _N_SEARCH
        else:
            t = self._t_at(xp, s_guess)
            max_step = T / 32
        derivs = self._derivs
        tol = 1e-13 * T
        for _ in range(30):
            d = derivs(t, xp)
            ex, ez = x - d[0], z - d[1]
            grad = ex * d[2] + ez * d[3]  # (p - σ̂)·σ̂' ; zero at the closest point
            speed2 = d[2] * d[2] + d[3] * d[3]
            hess = speed2 - (ex * d[4] + ez * d[5])  # -d/dt of grad; Gauss-Newton where not positive
            step = xp.clip(grad / xp.where(hess > 1e-3 * speed2, hess, speed2), -max_step, max_step)
            done = xp.abs(step) < tol
            if xp.all(done):  # converged: d is at t to within the tolerance
                break
            t = t + xp.where(done, 0.0, step)
        else:
            d = derivs(t, xp)
        t = xp.mod(t, T)
        v = xp.hypot(d[2], d[3])
        tx, tz = d[2] / v, d[3] / v
        return Projection(
            s=xp.mod(self._s_at(xp, t), self.length),
            point=(d[0], d[1]),
            tangent=(tx, tz),
            normal=(-tz, tx),
            curvature=_curvature(d),
            signed_distance=(x - d[0]) * (-tz) + (z - d[1]) * tx,
        )

    def project(self, x: float, z: float, s_guess: float | None = None) -> Projection:
        """:meth:`closest` for one point (floats), its inputs checked (``ValueError`` on NaN or inf)."""
        x, z = float(x), float(z)
        if not (math.isfinite(x) and math.isfinite(z)):
            raise ValueError(f"project needs finite (x, z), got ({x}, {z})")
        if s_guess is not None:
            s_guess = float(s_guess)
            if not math.isfinite(s_guess):
                raise ValueError(f"s_guess must be finite or None, got {s_guess}")
        return self.closest(FLOATS, x, z, s_guess)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, length={self.length:.6g})"


def _curvature(d):
    x1, z1, x2, z2 = d[2], d[3], d[4], d[5]
    v2 = x1 * x1 + z1 * z1
    return (x1 * z2 - z1 * x2) / v2**1.5


def _curvature_derivative(d):
    x1, z1, x2, z2, x3, z3 = d[2], d[3], d[4], d[5], d[6], d[7]
    v2 = x1 * x1 + z1 * z1
    v = v2**0.5
    cross = x1 * z2 - z1 * x2
    dk_dt = (x1 * z3 - z1 * x3) / v2**1.5 - 3.0 * cross * (x1 * x2 + z1 * z2) / v2**2.5
    return dk_dt / v


__all__ = ["Path", "Projection"]
