"""Coefficient models of ``envs/aero.py`` (compiled, ``envs/native/aero_model.h``) against
Pucci et al. (17), (19), (21), (22), (23) and Casau's Beard–McLain blend.

The reference formulas are re-typed from the papers in ``tests/reference_model.py``,
independently of the implementation.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from reference_model import DEG, ref_17, ref_19, ref_21, ref_22, ref_beard_mclain, ref_surface_force, ref_wrap

from tailsitter.envs.physics import aero
from tailsitter.envs.physics.aero import (
    CASAU_NACA0025,
    NACA0021_RE5E6,
    NACA0021_RE160K,
    BeardMcLainModel,
    BlendedNacaModel,
    FlatPlateModel,
    SmallAngleModel,
)
from tailsitter.envs.physics.airframes import Airframe, Geometry, LiftingSurface
from tailsitter.envs.physics.wrench import surface_forces

# Pucci (23): (c0, c1, c2, c3, alpha_bar [deg], k_L, k_D) at Re = 160e3 and Re = 5e6.
PARAMS_23 = {
    "re160k": (14e-3, 0.95, 5.5, 0.3, 11.0, 28.0, 167.0),
    "re5e6": (0.0078, 0.9430, 6.3025, 0.1378, 18.0, 12.0, 86.0),
}
MODELS_23 = {"re160k": NACA0021_RE160K, "re5e6": NACA0021_RE5E6}

CHOSEN_ALPHAS_DEG = [0.0, 11.0, -11.0, 45.0, -45.0, 90.0, -90.0, 135.0, -135.0, 180.0, -180.0, 4.0, -17.0, 18.0]


# --- point values ------------------------------------------------------------------------------


@pytest.mark.parametrize("alpha_deg", CHOSEN_ALPHAS_DEG)
def test_flat_plate_17(alpha_deg):
    m = FlatPlateModel(c0=0.014, c1=0.95)
    a = alpha_deg * DEG
    assert m.coefficients(a) == pytest.approx(ref_17(a, 0.014, 0.95), abs=1e-14)


@pytest.mark.parametrize("alpha_deg", CHOSEN_ALPHAS_DEG)
def test_small_angle_19(alpha_deg):
    m = SmallAngleModel(c0=0.014, c2=5.5, c3=0.3)
    a = alpha_deg * DEG
    assert m.coefficients(a) == pytest.approx(ref_19(a, 0.014, 5.5, 0.3), abs=1e-13)


@pytest.mark.parametrize("alpha_deg", CHOSEN_ALPHAS_DEG + [200.0, -200.0, 371.0, -725.0])
@pytest.mark.parametrize("k", [28.0, 167.0, 12.0])
def test_smooth_rectangle_21_inside_the_blend(alpha_deg, k):
    """(21) as the blend weight: σ = (c_L - c_LL)/(c_LS - c_LL) wherever the two parts differ."""
    ab = 11 * DEG
    a = alpha_deg * DEG
    m = BlendedNacaModel(0.014, 0.95, 5.5, 0.3, ab, k, k)
    cl, _ = m.coefficients(a)
    cls, _ = ref_19(ref_wrap(a), 0.014, 5.5, 0.3)
    cll, _ = ref_17(ref_wrap(a), 0.014, 0.95)
    if abs(cls - cll) > 1e-3:
        assert (cl - cll) / (cls - cll) == pytest.approx(ref_21(ab, k, a), abs=1e-10)


def test_smooth_rectangle_shape():
    """σ(0) = 1 exactly: the blend is (19) at α = 0; far outside ᾱ it is (17)."""
    ab = 11 * DEG
    m = BlendedNacaModel(0.014, 0.95, 5.5, 0.3, ab, 167.0, 167.0)
    assert m.coefficients(0.0) == ref_19(0.0, 0.014, 5.5, 0.3)
    assert m.coefficients(30 * DEG) == pytest.approx(ref_17(30 * DEG, 0.014, 0.95), abs=1e-6)
    assert ref_21(ab, 167.0, ab) == pytest.approx(1 / (1 + math.tanh(167 * ab * ab)), rel=1e-14)


@pytest.mark.parametrize("which", sorted(PARAMS_23))
@pytest.mark.parametrize("alpha_deg", CHOSEN_ALPHAS_DEG + [190.0, -190.0, 360.0 + 11.0, -360.0 - 45.0, 3 * 360.0 + 135.0])
def test_blended_22_with_23(which, alpha_deg):
    m = MODELS_23[which]
    a = alpha_deg * DEG
    cl, cd = m.coefficients(a)
    c0, c1, c2, c3, ab, kl, kd = PARAMS_23[which]
    rcl, rcd = ref_22(a, c0, c1, c2, c3, ab * DEG, kl, kd)
    assert cl == pytest.approx(rcl, abs=1e-12)
    assert cd == pytest.approx(rcd, abs=1e-12)


@pytest.mark.parametrize("which", sorted(PARAMS_23))
def test_parameters_23(which):
    c0, c1, c2, c3, ab, kl, kd = PARAMS_23[which]
    m = MODELS_23[which]
    assert (m.c0, m.c1, m.c2, m.c3, m.k_lift, m.k_drag) == (c0, c1, c2, c3, kl, kd)
    assert m.alpha_bar == pytest.approx(ab * DEG, rel=1e-15)
    assert m.small_angle == SmallAngleModel(c0, c2, c3)
    assert m.large_angle == FlatPlateModel(c0, c1)


def test_blend_limits():
    """Inside the small-α region (22) is close to (19); far outside it is (17).

    k_L = 28 is a soft blend: σ_L(2°) = 0.992, so c_L(2°) is 0.5 % below (19); k_D = 167 is sharp.
    """
    m = NACA0021_RE160K
    a = 2 * DEG
    cl, cd = m.coefficients(a)
    rcl, rcd = ref_19(a, 0.014, 5.5, 0.3)
    assert cl == pytest.approx(rcl, rel=1e-2)
    assert cd == pytest.approx(rcd, rel=1e-4)
    a = 60 * DEG
    assert m.coefficients(a) == pytest.approx(ref_17(a, 0.014, 0.95), rel=1e-9)


# --- symmetry, positivity, continuity on dense grids ------------------------------------------------

ALL_MODELS = {
    "flat_plate": FlatPlateModel(0.014, 0.95),
    "small_angle": SmallAngleModel(0.014, 5.5, 0.3),
    "re160k": NACA0021_RE160K,
    "re5e6": NACA0021_RE5E6,
    "controller_sec5": BlendedNacaModel(0.02, 0.9, 5.0, 0.5, 10 * DEG, 28.0, 167.0),
    "beard_mclain": CASAU_NACA0025,
}

GRID = np.linspace(-math.pi, math.pi, 200_001)[1:-1]  # open interval; ±π checked separately


@pytest.mark.parametrize("name", sorted(ALL_MODELS))
def test_odd_lift_even_positive_drag(name):
    m = ALL_MODELS[name]
    cl, cd = m.coefficients_array(GRID)
    cl_m, cd_m = m.coefficients_array(-GRID)
    np.testing.assert_allclose(cl_m, -cl, rtol=0, atol=1e-12)
    np.testing.assert_allclose(cd_m, cd, rtol=0, atol=1e-12)
    assert np.min(cd) > 0
    # the minimum drag is the zero-lift drag c0 (or C_D0), at α = 0
    c0 = getattr(m, "c0", getattr(m, "cd0", None))
    assert np.min(cd) == pytest.approx(c0, rel=1e-6)


@pytest.mark.parametrize("name", sorted(ALL_MODELS))
def test_continuous_including_across_pi(name):
    """Consecutive samples on a grid of step h differ by at most max|c'| h (+ slack); also across ±π."""
    m = ALL_MODELS[name]
    a = np.linspace(-3 * math.pi, 3 * math.pi, 600_001)  # crosses ±π and ±3π
    h = a[1] - a[0]
    cl, cd = m.coefficients_array(a)
    dcl, dcd = m.derivatives_array(a)
    for c, dc in ((cl, dcl), (cd, dcd)):
        jumps = np.abs(np.diff(c))
        bound = 1.5 * np.maximum(np.abs(dc[1:]), np.abs(dc[:-1])) * h + 1e-9
        assert np.all(jumps <= bound), f"max excess {np.max(jumps - bound)}"
    # across the wrap point, from both sides
    eps = 1e-9
    lo = m.coefficients(math.pi - eps)
    hi = m.coefficients(-math.pi + eps)
    assert lo == pytest.approx(hi, abs=1e-7)


@pytest.mark.parametrize("which", sorted(MODELS_23))
def test_taylor_limits_19_22(which):
    """Near α = 0: c_L ≈ c2 α, c_D ≈ c0 + c3 α² (second-order Taylor expansion of (19))."""
    c0, _c1, c2, c3, *_ = PARAMS_23[which]
    for m in (SmallAngleModel(c0, c2, c3), MODELS_23[which]):
        for a in (1e-3, -1e-3, 1e-2, -1e-2):
            cl, cd = m.coefficients(a)
            # remainders are O(α³) for c_L and O(α⁴) for c_D; σ = 1 - O(α²) for the blend
            assert cl == pytest.approx(c2 * a, abs=20 * abs(a) ** 3 * c2 * (1 + c2 / c3))
            assert cd - c0 == pytest.approx(c3 * a * a, abs=20 * a**4 * c2 * (1 + c2 / c3) + 1e-15)


@pytest.mark.parametrize("name", sorted(ALL_MODELS))
def test_scalar_and_array_paths_agree(name):
    m = ALL_MODELS[name]
    alphas = np.concatenate([np.linspace(-7.0, 7.0, 401), np.array(CHOSEN_ALPHAS_DEG) * DEG])
    cl, cd = m.coefficients_array(alphas)
    for i, a in enumerate(alphas):
        sl, sd = m.coefficients(float(a))
        assert sl == pytest.approx(cl[i], abs=1e-12)
        assert sd == pytest.approx(cd[i], abs=1e-12)
    assert isinstance(m.coefficients(0.3)[0], float)


@pytest.mark.parametrize("name", sorted(ALL_MODELS))
def test_derivatives_array_against_wider_stencil(name):
    m = ALL_MODELS[name]
    a = np.linspace(-math.pi + 0.01, math.pi - 0.01, 2001)
    dcl, dcd = m.derivatives_array(a)
    h = 1e-4  # fourth-order five-point stencil
    cl = [m.coefficients_array(a + k * h) for k in (-2, -1, 1, 2)]
    ref_l = (cl[0][0] - 8 * cl[1][0] + 8 * cl[2][0] - cl[3][0]) / (12 * h)
    ref_d = (cl[0][1] - 8 * cl[1][1] + 8 * cl[2][1] - cl[3][1]) / (12 * h)
    np.testing.assert_allclose(dcl, ref_l, atol=2e-5 * (1 + np.max(np.abs(ref_l))))
    np.testing.assert_allclose(dcd, ref_d, atol=2e-5 * (1 + np.max(np.abs(ref_d))))


def test_protocol():
    for m in ALL_MODELS.values():
        assert isinstance(m, aero.CoefficientModel)


# --- Beard-McLain (Casau Section V) ------------------------------------------------------------


def ref_beard_mclain_cl(a):
    return ref_beard_mclain(a)[0]


def test_beard_mclain_at_10_deg():
    a = 10 * DEG
    ref = ref_beard_mclain_cl(a)
    assert ref == pytest.approx(0.427, abs=5e-4)  # the value quoted in the project notes
    cl, cd = BeardMcLainModel().coefficients(a)
    assert cl == pytest.approx(ref, abs=1e-12)
    chi = 1 - (cl - 2 * math.sin(a) ** 2 * math.cos(a)) / (5.5370 * a - 2 * math.sin(a) ** 2 * math.cos(a))
    lin = 5.5370 * a
    assert cd == pytest.approx(0.0196 + (1 - chi) * 0.0112 * lin**2 + chi * 2 * math.sin(a) ** 3, abs=1e-12)


@pytest.mark.parametrize("alpha_deg", [1.0, -1.0, 5.0, 8.17, 20.0, 45.0, -60.0, 90.0, 150.0, -170.0])
def test_beard_mclain_lift_formula(alpha_deg):
    a = alpha_deg * DEG
    assert CASAU_NACA0025.coefficients(a)[0] == pytest.approx(ref_beard_mclain_cl(a), abs=1e-12)


def test_beard_mclain_post_stall_is_flat_plate():
    for a in (90 * DEG, 120 * DEG, -100 * DEG, -160 * DEG):  # (1 - χ) C_Lα α < 3e-5 there
        cl, cd = CASAU_NACA0025.coefficients(a)
        assert cl == pytest.approx(2 * math.copysign(1, a) * math.sin(a) ** 2 * math.cos(a), abs=5e-5)
        assert cd == pytest.approx(0.0196 + 2 * abs(math.sin(a)) ** 3, abs=5e-5)


# --- forces --------------------------------------------------------------------------------------

HALF_RHO_A = 0.5 * 1.292 * 1.0
_GEOMETRY = Geometry(1.0, 0.1, 1.0, 0.2, 0.0, 0.0, 0.0, 0.1, 0.5)


def _one_surface(model) -> Airframe:
    return Airframe(name="one", source="test", mass=1.0, inertia_yy=1.0, gravity=9.81, air_density=1.292,
                    surfaces=(LiftingSurface("wing", 1.0, 0.0, model),), thrust_min=0.0, thrust_max=10.0,
                    torque_max=1.0, geometry=_GEOMETRY)


def _lift_drag_vectors(v_air_x, v_air_z, theta, model=NACA0021_RE160K):
    """Force of one surface at the CoM (compiled), its signed lift and drag along the air velocity."""
    (wing,) = surface_forces(_one_surface(model), (0.0, 0.0, theta, v_air_x, v_air_z, 0.0))
    v = np.array([v_air_x, v_air_z])
    u = v / np.linalg.norm(v)
    u_perp = np.array([-u[1], u[0]])  # v_air rotated +90° in (x, z)
    f = np.array(wing.lift) + np.array(wing.drag)
    lift = float(np.array(wing.lift) @ u_perp)
    drag = float(-np.array(wing.drag) @ u)
    # the reference decomposition, from the paper's formula
    lx, lz, dx, dz, _, _ = ref_surface_force(1.292, 1.0, 0.0, model, theta, v_air_x, v_air_z, 0.0, 0.0, 0.0)
    np.testing.assert_allclose(wing.lift, (lx, lz), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(wing.drag, (dx, dz), rtol=1e-12, atol=1e-12)
    return f, lift, drag, u, u_perp


def test_head_wind_level_flight():
    """Flying forward in still air (air from ahead), level, α = +5°: drag backwards, lift up."""
    V = 15.0
    theta = 5 * DEG
    f, lift, drag, _u, _u_perp = _lift_drag_vectors(V, 0.0, theta)
    cl, cd = NACA0021_RE160K.coefficients(theta)
    assert cl > 0
    assert f[0] == pytest.approx(-HALF_RHO_A * V * V * cd, rel=1e-12)  # backwards
    assert f[1] == pytest.approx(HALF_RHO_A * V * V * cl, rel=1e-12)  # up
    assert lift == pytest.approx(HALF_RHO_A * V * V * cl, rel=1e-12)
    assert drag == pytest.approx(HALF_RHO_A * V * V * cd, rel=1e-12)
    # negative α: lift down
    f, *_ = _lift_drag_vectors(V, 0.0, -5 * DEG)
    assert f[1] < 0 and f[0] < 0


def test_tail_wind():
    """At rest, level, wind from behind (v_air = (-V, 0)): α = -π, drag pushes forward, no lift."""
    V = 8.0
    f, lift, _drag, *_ = _lift_drag_vectors(-V, 0.0, 0.0)
    cd = NACA0021_RE160K.c0
    assert f[0] == pytest.approx(HALF_RHO_A * V * V * cd, rel=1e-9)
    assert abs(f[1]) < 1e-12 * V * V
    assert abs(lift) < 1e-12 * V * V


def test_vertical_descent_in_hover():
    """θ = π/2, v = (0, -V): α = -π (air from the tail), drag straight up, zero lift."""
    V = 6.0
    from tailsitter.envs.frames import angle_of_attack

    assert angle_of_attack(math.pi / 2, 0.0, -V) == pytest.approx(-math.pi, abs=1e-15)
    f, lift, _drag, *_ = _lift_drag_vectors(0.0, -V, math.pi / 2)
    assert f[1] == pytest.approx(HALF_RHO_A * V * V * NACA0021_RE160K.c0, rel=1e-9)
    assert abs(f[0]) < 1e-12
    assert abs(lift) < 1e-12


@pytest.mark.parametrize("name", sorted(ALL_MODELS))
def test_lift_perpendicular_drag_parallel_magnitude(name):
    m = ALL_MODELS[name]
    rng = np.random.default_rng(3)
    for _ in range(200):
        vx, vz = rng.normal(0, 10, size=2)
        theta = rng.uniform(-4, 4)
        f, lift, drag, u, u_perp = _lift_drag_vectors(vx, vz, theta, m)
        V = math.hypot(vx, vz)
        alpha = theta - math.atan2(vz, vx)
        cl, cd = m.coefficients(alpha)
        f_lift = lift * u_perp
        f_drag = -drag * u
        np.testing.assert_allclose(f, f_lift + f_drag, rtol=0, atol=1e-12 * (1 + V * V))
        # lift ⟂ v_air and drag ∥ -v_air, in the decomposition recovered from f alone
        assert float(f @ u_perp) == pytest.approx(lift, abs=1e-12 * (1 + V * V))
        assert float(-f @ u) == pytest.approx(drag, abs=1e-12 * (1 + V * V))
        assert lift == pytest.approx(HALF_RHO_A * V * V * cl, rel=1e-12, abs=1e-14)
        assert drag == pytest.approx(HALF_RHO_A * V * V * cd, rel=1e-12)
        assert drag > 0


def test_zero_airspeed_gives_zero_force():
    (wing,) = surface_forces(_one_surface(NACA0021_RE160K), (0.0, 0.0, 0.3, 0.0, 0.0, 0.0))
    assert (wing.lift, wing.drag, wing.airspeed) == ((0.0, 0.0), (0.0, 0.0), 0.0)


def test_models_without_a_compiled_form_are_refused():
    class Custom:
        def coefficients(self, alpha):
            return 0.0, 0.0

        def coefficients_array(self, alpha):
            return np.zeros_like(alpha), np.zeros_like(alpha)

    with pytest.raises(ValueError, match="no compiled form"):
        LiftingSurface("wing", 1.0, 0.0, Custom())


def test_bad_model_parameters_are_refused_at_construction():
    with pytest.raises(ValueError, match="c2 > 0 and c3 > 0"):
        SmallAngleModel(0.01, -5.0, 0.3)
    with pytest.raises(ValueError, match="not finite"):
        FlatPlateModel(float("nan"), 0.9)
