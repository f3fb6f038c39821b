"""The preset paths: a circle, Consolini et al.'s periodic cubic spline (Section 5.1) and Cassini oval (5.2)."""

from __future__ import annotations

import math

import numpy as np

from tailsitter.envs.tasks.paths import Path, Projection
from tailsitter.envs.xp import ARRAYS, FLOATS


def _sqrt_derivs(q, q1, q2, q3, xp):
    """w = sqrt(q) and dw/dt, d²w/dt², d³w/dt³ from q and its derivatives."""
    w = xp.sqrt(q)
    w1 = q1 / (2 * w)
    w2 = q2 / (2 * w) - q1 * q1 / (4 * w**3)
    w3 = q3 / (2 * w) - q2 * w1 / (2 * w * w) - q1 * q2 / (2 * w**3) + 3 * q1 * q1 * w1 / (4 * w**4)
    return w, w1, w2, w3


class Circle(Path):
    """Circle of radius r [m] about ``center``, counter-clockwise; σ̂(t) = c + r(cos(t/r), sin(t/r)).

    t is already arc length (T = L = 2πr); s = 0 at the right-most point, θ0 = 3L/4 (bottom).
    Curvature 1/r everywhere.
    """

    name = "circle"

    def __init__(self, radius: float = 1.0, center: tuple[float, float] = (0.0, 0.0)) -> None:
        if not (radius > 0 and math.isfinite(radius)):
            raise ValueError(f"Circle radius must be positive and finite [m], got {radius}")
        cx, cz = (float(c) for c in center)
        if not (math.isfinite(cx) and math.isfinite(cz)):
            raise ValueError(f"Circle center must be finite, got {center}")
        self.radius = float(radius)
        self.center = (cx, cz)
        self.period = 2 * math.pi * self.radius
        self._t_symmetry = 0.75 * self.period
        self.symmetry_axis_x = cx
        super().__init__()

    def _t_at(self, xp, s):
        return xp.mod(s, self.period)  # t is arc length

    def closest(self, xp, x, z, s_guess=None) -> Projection:
        """The closest point in closed form (radial; ``s_guess`` is not needed): the same point as
        the general Newton iteration, to rounding. At the centre every point is closest: s = 0."""
        r, (cx, cz) = self.radius, self.center
        ex, ez = x - cx, z - cz
        phi = xp.mod(xp.atan2(ez, ex), 2 * math.pi)
        c, s = xp.cos(phi), xp.sin(phi)
        return Projection(s=xp.mod(r * phi, self.period), point=(cx + r * c, cz + r * s), tangent=(-s, c),
                          normal=(-c, -s), curvature=1.0 / r + 0.0 * phi, signed_distance=r - xp.hypot(ex, ez))

    def _s_at(self, xp, t):
        return xp.mod(t, self.period)

    def _derivs(self, t, xp):
        r = self.radius
        c, s = xp.cos(t / r), xp.sin(t / r)
        return (self.center[0] + r * c, self.center[1] + r * s, -s, c, -c / r, -s / r, s / r**2, -c / r**2)


class PeriodicCubicSpline(Path):
    """Periodic cubic spline through ``points`` (closed, counter-clockwise), Consolini Section 5.1.

    Parametrisation: uniform knots t = 0, 1, ..., n (T = n) with periodic end conditions
    (C² everywhere; curvature is continuous, dκ/ds jumps at the knots). With the paper's points
    this gives L = 22.068 and max curvature 0.728 (paper: L = 22.06, max curvature < 0.75);
    chord-length knots give L = 22.067 but max curvature 0.666, centripetal L = 22.027.
    s = 0 at the first point. The default points are symmetric about x = 0; θ0 is the arc
    length of the lowest point on that axis, (0, -2).
    """

    name = "spline"

    def __init__(self, points=((4.0, 0.0), (0.0, 4.0), (-4.0, 0.0), (0.0, -2.0))) -> None:
        from scipy.interpolate import CubicSpline

        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 3 or not np.all(np.isfinite(pts)):
            raise ValueError(f"PeriodicCubicSpline needs >= 3 finite (x, z) points, got {points!r}")
        n = pts.shape[0]
        area2 = float(np.sum(pts[:, 0] * np.roll(pts[:, 1], -1) - np.roll(pts[:, 0], -1) * pts[:, 1]))
        if area2 <= 0:
            raise ValueError("PeriodicCubicSpline points must go round counter-clockwise")
        self.points = pts
        cs = CubicSpline(np.arange(n + 1, dtype=float), np.vstack([pts, pts[:1]]), bc_type="periodic")
        coef = np.asarray(cs.c)  # (4, n, 2): coefficient of (t - k)^(3 - i), i = 0..3, per dimension
        columns = [coef[i, :, dim] for dim in range(2) for i in range(4)]  # a0, b0, c0, d0, a1, ...
        self._n = n
        # per piece k: Python lists for floats, arrays for arrays (tailsitter.envs.xp)
        self._coef_tables = {FLOATS.name: [c.tolist() for c in columns], ARRAYS.name: columns}
        self.period = float(n)
        axis_x = 0.5 * (pts[:, 0].min() + pts[:, 0].max())
        on_axis = np.flatnonzero(np.abs(pts[:, 0] - axis_x) < 1e-12)
        self.symmetry_axis_x = float(axis_x)
        self._t_symmetry = float(on_axis[np.argmin(pts[on_axis, 1])]) if on_axis.size else 0.0
        super().__init__()

    def _derivs(self, t, xp):
        n = self._n
        tm = xp.mod(t, n)
        k = xp.index(tm, n)
        u = tm - k
        a0, b0, c0, d0, a1, b1, c1, d1 = [c[k] for c in self._coef_tables[xp.name]]
        x = ((a0 * u + b0) * u + c0) * u + d0
        z = ((a1 * u + b1) * u + c1) * u + d1
        return (x, z, (3 * a0 * u + 2 * b0) * u + c0, (3 * a1 * u + 2 * b1) * u + c1,
                6 * a0 * u + 2 * b0, 6 * a1 * u + 2 * b1, 6 * a0 + 0 * u, 6 * a1 + 0 * u)


class CassiniOval(Path):
    """Cassini oval {(x² + z² + a²)² - 4a²x² = b⁴}, b > a (one loop), Consolini (28).

    σ̂(t) = R(t)(cos t, sin t), R(t) = sqrt(a² cos 2t + sqrt(b⁴ - a⁴ sin² 2t)), T = 2π; s = 0 at
    the right-most point, counter-clockwise. Symmetric about x = 0, θ0 = [-L/4]_L = 3L/4 (bottom).
    With a = 3, b = 3.15: L = 21.518 (paper: 21.518).
    """

    name = "cassini"

    def __init__(self, a: float = 3.0, b: float = 1.05 * 3.0) -> None:
        if not (a > 0 and b > a and math.isfinite(b)):
            raise ValueError(f"CassiniOval needs 0 < a < b (one closed loop), got a={a}, b={b}")
        self.a, self.b = float(a), float(b)
        self.period = 2 * math.pi
        self._t_symmetry = 1.5 * math.pi
        self.symmetry_axis_x = 0.0
        super().__init__()

    def cartesian_residual(self, x, z):
        """γ(x, z) = (x² + z² + a²)² - 4a²x² - b⁴ (zero on the oval), Consolini Section 5.2."""
        a2 = self.a**2
        return (np.asarray(x) ** 2 + np.asarray(z) ** 2 + a2) ** 2 - 4 * a2 * np.asarray(x) ** 2 - self.b**4

    def _derivs(self, t, xp):
        a2, a4, b4 = self.a**2, self.a**4, self.b**4
        c2, s2, c4, s4 = xp.cos(2 * t), xp.sin(2 * t), xp.cos(4 * t), xp.sin(4 * t)
        # q = b⁴ - a⁴ sin² 2t = b⁴ - a⁴/2 + (a⁴/2) cos 4t
        q = b4 - 0.5 * a4 + 0.5 * a4 * c4
        w, w1, w2, w3 = _sqrt_derivs(q, -2 * a4 * s4, -8 * a4 * c4, 32 * a4 * s4, xp)
        u, u1, u2, u3 = a2 * c2 + w, -2 * a2 * s2 + w1, -4 * a2 * c2 + w2, 8 * a2 * s2 + w3
        R, R1, R2, R3 = _sqrt_derivs(u, u1, u2, u3, xp)
        c, s = xp.cos(t), xp.sin(t)
        x = R * c
        z = R * s
        x1 = R1 * c - R * s
        z1 = R1 * s + R * c
        x2 = R2 * c - 2 * R1 * s - R * c
        z2 = R2 * s + 2 * R1 * c - R * s
        x3 = R3 * c - 3 * R2 * s - 3 * R1 * c + R * s
        z3 = R3 * s + 3 * R2 * c - 3 * R1 * s - R * c
        return x, z, x1, z1, x2, z2, x3, z3


PATH_NAMES = ("circle", "spline", "cassini")


def make_path(name: str | Path) -> Path:
    """A preset by name (``circle``: unit circle, ``spline``: Consolini Section 5.1,
    ``cassini``: Consolini Section 5.2) or a :class:`Path` passed through."""
    if isinstance(name, Path):
        return name
    factories = {"circle": Circle, "spline": PeriodicCubicSpline, "cassini": CassiniOval}
    if name not in factories:
        raise ValueError(f"unknown path {name!r}; expected one of {list(PATH_NAMES)} or a Path")
    return factories[name]()
