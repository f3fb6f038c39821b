"""Tests of tailsitter.envs.tasks.paths and path_presets (Consolini et al. Section 5 paths)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tailsitter.envs.tasks.path_presets import PATH_NAMES, CassiniOval, Circle, PeriodicCubicSpline, make_path
from tailsitter.envs.tasks.paths import Path, Projection


def _wrap_s(ds, L):
    return (np.asarray(ds) + 0.5 * L) % L - 0.5 * L


def _wrap_angle(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


@pytest.fixture(scope="module", params=PATH_NAMES)
def path(request) -> Path:
    return make_path(request.param)


def test_circle_closed_form():
    c = Circle(radius=2.0, center=(1.0, -0.5))
    assert c.length == pytest.approx(4 * math.pi, rel=1e-12)
    s = np.array([0.0, 1.0, 3.3, 12.0])
    ang = s / 2.0
    np.testing.assert_allclose(c.point(s), np.stack([1 + 2 * np.cos(ang), -0.5 + 2 * np.sin(ang)], 1), atol=1e-9)
    np.testing.assert_allclose(c.tangent(s), np.stack([-np.sin(ang), np.cos(ang)], 1), atol=1e-9)
    np.testing.assert_allclose(c.normal(s), np.stack([-np.cos(ang), -np.sin(ang)], 1), atol=1e-9)
    np.testing.assert_allclose(c.curvature(s), 0.5, atol=1e-9)
    np.testing.assert_allclose(c.curvature_derivative(s), 0.0, atol=1e-9)
    np.testing.assert_allclose(_wrap_angle(c.tangent_angle(s) - (ang + np.pi / 2)), 0.0, atol=1e-9)
    assert c.theta0 == pytest.approx(0.75 * c.length)
    # projection of an outside point: radial, distance negative (outside = right of travel)
    p = c.project(1.0 + 3.0 * math.cos(0.4), -0.5 + 3.0 * math.sin(0.4))
    assert p.s == pytest.approx(0.8, abs=1e-9)
    assert p.signed_distance == pytest.approx(-1.0, abs=1e-12)
    assert p.curvature == pytest.approx(0.5)


def test_paper_lengths():
    # Consolini Section 5.1: L = 22.06; Section 5.2: L = 21.518.
    assert PeriodicCubicSpline().length == pytest.approx(22.06, abs=0.01)
    assert CassiniOval().length == pytest.approx(21.518, abs=0.01)
    assert make_path("circle").length == pytest.approx(2 * math.pi)


def test_cassini_points_satisfy_cartesian_equation():
    c = CassiniOval()
    s = np.linspace(0, c.length, 301)
    x, z = c.point(s).T
    # γ has size ~ b⁴ ≈ 98; residual relative to that
    assert np.max(np.abs(c.cartesian_residual(x, z))) < 1e-9 * c.b**4
    assert c.theta0 == pytest.approx(0.75 * c.length, abs=1e-9)  # paper: θ0 = 3L/4 = 16.1385
    assert c.theta0 == pytest.approx(16.1385, abs=1e-3)


def test_spline_passes_through_points_and_curvature_below_paper_bound():
    sp = PeriodicCubicSpline()
    pts = np.array([(4, 0), (0, 4), (-4, 0), (0, -2)], float)
    for i, p in enumerate(pts):
        s = sp.s_of_t(float(i))
        np.testing.assert_allclose(sp.point(s), p, atol=1e-9)
    assert sp.max_abs_curvature() < 0.75  # paper: "maximum curvature is less than 0.75"
    assert sp.max_abs_curvature() > 0.7  # ... and not far below it (uniform knots)
    np.testing.assert_allclose(sp.point(sp.theta0), (0.0, -2.0), atol=1e-9)


def test_unit_speed_and_frenet_consistency(path):
    L = path.length
    s = np.linspace(0.1, L - 0.1, 37) + 0.013  # away from spline knots
    h = 1e-5
    np.testing.assert_allclose(np.linalg.norm(path.tangent(s), axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose((path.point(s + h) - path.point(s - h)) / (2 * h), path.tangent(s), atol=1e-7)
    dT = (path.tangent(s + h) - path.tangent(s - h)) / (2 * h)
    np.testing.assert_allclose(dT, path.curvature(s)[:, None] * path.normal(s), atol=1e-5)
    dk = (path.curvature(s + h) - path.curvature(s - h)) / (2 * h)
    if isinstance(path, PeriodicCubicSpline):  # dκ/ds jumps at the knots: skip samples next to them
        t = path.t_of_s(s)
        keep = np.abs(t - np.round(t)) > 1e-3
        s, dk = s[keep], dk[keep]
    np.testing.assert_allclose(dk, path.curvature_derivative(s), atol=1e-5)
    tan, nor = path.tangent(s), path.normal(s)
    np.testing.assert_allclose(tan[:, 0] * nor[:, 1] - tan[:, 1] * nor[:, 0], 1.0, atol=1e-12)
    # periodic: accepts any real s
    np.testing.assert_allclose(path.point(s + 3 * L), path.point(s), atol=1e-9)
    np.testing.assert_allclose(path.point(s - L), path.point(s), atol=1e-9)
    # total turning of a counter-clockwise Jordan curve is +2π
    ss = np.linspace(0, L, 20001)
    assert np.trapezoid(path.curvature(ss), ss) == pytest.approx(2 * math.pi, abs=1e-6)


def test_symmetry_assumption_1i(path):
    """φ(θ0 + u) = -φ(θ0 - u) (mod 2π), Consolini (2); φ(θ0) = 0, φ(θ0 + L/2) = π."""
    u = np.linspace(0, path.length, 101)
    err = _wrap_angle(path.tangent_angle(path.theta0 + u) + path.tangent_angle(path.theta0 - u))
    assert np.max(np.abs(err)) < 1e-8
    assert abs(_wrap_angle(path.tangent_angle(path.theta0))) < 1e-9
    assert abs(_wrap_angle(path.tangent_angle(path.theta0 + path.length / 2) - math.pi)) < 1e-8
    x_mirror = 2 * path.symmetry_axis_x - path.point(path.theta0 + u)[:, 0]
    np.testing.assert_allclose(x_mirror, path.point(path.theta0 - u)[:, 0], atol=1e-8)


def test_curvature_condition_3(path):
    """Consolini Assumption 1 (ii), (3), for μ/ε = 1: max |κ| < sqrt((2π/L)² + 1)."""
    limit = math.sqrt((2 * math.pi / path.length) ** 2 + 1.0)
    assert path.curvature_limit(1.0) == pytest.approx(limit)
    assert path.max_abs_curvature() < limit
    assert path.satisfies_curvature_condition(1.0)
    # A much smaller μ/ε violates it for the spline and the oval (not for the circle, κ = 2π/L).
    if not isinstance(path, Circle):
        assert not path.satisfies_curvature_condition(0.2)


@pytest.mark.parametrize("warm", [False, True])
def test_projection_recovers_offset_points(path, warm):
    rng = np.random.default_rng(3)
    L = path.length
    kmax = path.max_abs_curvature()
    for s in rng.uniform(-L, 2 * L, 100):
        d = rng.uniform(-0.4, 0.4) / max(kmax, 1.0)
        p = path.point(s) + d * path.normal(s)
        guess = s + rng.uniform(-0.3, 0.3) if warm else None
        proj = path.project(p[0], p[1], s_guess=guess)
        assert isinstance(proj, Projection)
        assert 0 <= proj.s < L
        assert abs(_wrap_s(proj.s - s, L)) < 1e-8
        assert proj.signed_distance == pytest.approx(d, abs=1e-10)
        np.testing.assert_allclose(proj.point, path.point(s), atol=1e-8)
        np.testing.assert_allclose(proj.tangent, path.tangent(s), atol=1e-7)
        np.testing.assert_allclose(proj.normal, path.normal(s), atol=1e-7)
        assert proj.curvature == pytest.approx(float(path.curvature(s)), abs=1e-6)


def test_projection_is_global_minimum(path):
    """Random points near the curve: no sample of the curve is closer than the projection."""
    rng = np.random.default_rng(7)
    ss = np.linspace(0, path.length, 20000, endpoint=False)
    pts = path.point(ss)
    lo, hi = pts.min(0) - 0.5, pts.max(0) + 0.5
    for _ in range(50):
        q = rng.uniform(lo, hi)
        proj = path.project(*q)
        best = np.min(np.linalg.norm(pts - q, axis=1))
        assert abs(proj.signed_distance) <= best + 1e-9
        assert np.linalg.norm(q - proj.point) == pytest.approx(abs(proj.signed_distance), abs=1e-12)


def test_geometry_at_matches_vectorised(path):
    s = 0.37 * path.length
    x, z, tx, tz, phi, k, dk = path.geometry_at(s)
    np.testing.assert_allclose((x, z), path.point(s), atol=1e-12)
    np.testing.assert_allclose((tx, tz), path.tangent(s), atol=1e-12)
    assert phi == pytest.approx(float(path.tangent_angle(s)), abs=1e-12)
    assert k == pytest.approx(float(path.curvature(s)), abs=1e-12)
    assert dk == pytest.approx(float(path.curvature_derivative(s)), abs=1e-12)


def test_bad_input():
    with pytest.raises(ValueError, match="circle"):
        make_path("ellipse")
    with pytest.raises(ValueError):
        Circle(radius=-1)
    with pytest.raises(ValueError):
        CassiniOval(a=3, b=2.9)  # b < a: two loops
    with pytest.raises(ValueError):
        PeriodicCubicSpline(points=((0, 0), (1, 1)))
    with pytest.raises(ValueError, match="counter-clockwise"):
        PeriodicCubicSpline(points=((4, 0), (0, -2), (-4, 0), (0, 4)))
    with pytest.raises(ValueError):
        make_path("circle").project(float("nan"), 0.0)
    with pytest.raises(ValueError):
        make_path("circle").curvature_limit(0.0)
    c = Circle()
    assert make_path(c) is c
