"""Pucci et al. (11)-(16), (27), (29)/(32), (33): spherical equivalency in Pucci's coordinates."""

from __future__ import annotations

import math

import numpy as np
import pytest
from reference_model import ref_surface_force

from tailsitter.controllers.spherical_equivalency import (
    PucciModel,
    S,
    aerodynamic_force,
    angle_of_attack,
    cbar_derivatives,
    cbar_drag,
    cbar_lift,
    coefficient_jet,
    forces,
    from_project,
    lambda_,
    lambda_derivative,
    mu_tau,
    rotation,
    transformed_thrust,
    vector_from_project,
)
from tailsitter.envs import frames
from tailsitter.envs.physics import aero
from tailsitter.envs.physics.aero import (
    NACA0021_RE5E6,
    NACA0021_RE160K,
    BlendedNacaModel,
    FlatPlateModel,
    SmallAngleModel,
)

DEG = math.pi / 180
ALPHAS = np.linspace(-math.pi, math.pi, 3601)[:-1]
CONTROLLER_MODEL = BlendedNacaModel(0.02, 0.9, 5.0, 0.5, 10 * DEG, 28.0, 167.0)
PLANT = PucciModel(mass=10.0, k_a=0.646, coefficients=NACA0021_RE160K)


# --- analytic derivatives -----------------------------------------------------------------------


def _formulas_17_19(model, a):
    """(17) or (19) written with numpy, so that they take complex arguments (the complex step)."""
    if isinstance(model, FlatPlateModel):
        return model.c1 * np.sin(2 * a), model.c0 + 2 * model.c1 * np.sin(a) ** 2
    den = (model.c2 - model.c3) * np.cos(a) ** 2 + model.c3
    return 0.5 * model.c2**2 * np.sin(2 * a) / den, model.c0 + model.c2 * model.c3 * np.sin(a) ** 2 / den


def _complex_step(model, a, h=1e-30):
    """Exact-to-rounding first derivative of the un-wrapped formulas (17), (19)."""
    cl, cd = _formulas_17_19(model, a + 1j * h)
    return np.imag(cl) / h, np.imag(cd) / h


@pytest.mark.parametrize("model", [FlatPlateModel(0.014, 0.95), SmallAngleModel(0.014, 5.5, 0.3)])
def test_jet_first_derivative_exact(model):
    j = coefficient_jet(model, ALPHAS)
    dcl, dcd = _complex_step(model, ALPHAS)
    np.testing.assert_allclose(j.dcl, dcl, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(j.dcd, dcd, rtol=1e-12, atol=1e-12)
    # second derivative: complex step of the analytic first derivative's defining formula is not
    # available, so a central difference of the (exact) first derivatives
    h = 1e-5
    jp, jm = coefficient_jet(model, ALPHAS + h), coefficient_jet(model, ALPHAS - h)
    scale = 1 + np.max(np.abs(j.d2cl))
    np.testing.assert_allclose(j.d2cl, (jp.dcl - jm.dcl) / (2 * h), atol=1e-6 * scale)
    np.testing.assert_allclose(j.d2cd, (jp.dcd - jm.dcd) / (2 * h), atol=1e-6 * (1 + np.max(np.abs(j.d2cd))))


@pytest.mark.parametrize("model", [NACA0021_RE160K, NACA0021_RE5E6, CONTROLLER_MODEL, aero.CASAU_NACA0025])
def test_jet_matches_finite_differences(model):
    a = np.linspace(-3.1, 3.1, 6001)
    j = coefficient_jet(model, a)
    cl, cd = model.coefficients_array(a)
    np.testing.assert_allclose(j.cl, cl, atol=1e-13)
    np.testing.assert_allclose(j.cd, cd, atol=1e-13)
    dcl, dcd = model.derivatives_array(a)
    np.testing.assert_allclose(j.dcl, dcl, atol=1e-6)
    np.testing.assert_allclose(j.dcd, dcd, atol=1e-6)
    if not isinstance(model, aero.BeardMcLainModel):  # its jet is finite differences already
        h = 1e-6
        jp, jm = coefficient_jet(model, a + h), coefficient_jet(model, a - h)
        np.testing.assert_allclose(j.d2cl, (jp.dcl - jm.dcl) / (2 * h), atol=1e-4)
        np.testing.assert_allclose(j.d2cd, (jp.dcd - jm.dcd) / (2 * h), atol=1e-4)


# --- Proposition 1, Lemma 1 ----------------------------------------------------------------------


@pytest.mark.parametrize("delta", [0.0, 0.1, -0.3, 0.7])
def test_proposition_1_flat_plate_17(delta):
    c0, c1 = 0.014, 0.95
    m = FlatPlateModel(c0, c1)
    lam = lambda_(ALPHAS, m, delta)
    np.testing.assert_allclose(lam, 2 * c1 * np.cos(ALPHAS - delta), atol=1e-9)
    np.testing.assert_allclose(cbar_lift(ALPHAS, m, delta), -c1 * math.sin(2 * delta), atol=1e-9)
    np.testing.assert_allclose(cbar_drag(ALPHAS, m, delta), c0 + 2 * c1 * math.cos(delta) ** 2, atol=1e-9)
    dl, dd = cbar_derivatives(ALPHAS, m, delta)
    np.testing.assert_allclose(dl, 0.0, atol=1e-9)
    np.testing.assert_allclose(dd, 0.0, atol=1e-9)
    # (18): T_p = T + 2 c1 k_a |v_a|² cos(α - δ)
    assert transformed_thrust(50.0, float(lam[100]), 0.646, 12.0) == pytest.approx(
        50.0 + 2 * c1 * 0.646 * 144 * math.cos(ALPHAS[100] - delta), rel=1e-12
    )


@pytest.mark.parametrize("c0, c2, c3", [(0.014, 5.5, 0.3), (0.0078, 6.3025, 0.1378), (0.02, 5.0, 0.5)])
def test_proposition_1_small_angle_19(c0, c2, c3):
    m = SmallAngleModel(c0, c2, c3)
    lam = lambda_(ALPHAS, m)
    np.testing.assert_allclose(lam, c2**2 * np.cos(ALPHAS) / ((c2 - c3) * np.cos(ALPHAS) ** 2 + c3), atol=1e-9)
    np.testing.assert_allclose(cbar_lift(ALPHAS, m), 0.0, atol=1e-9)
    np.testing.assert_allclose(cbar_drag(ALPHAS, m), c0 + c2, atol=1e-9)


@pytest.mark.parametrize(
    "model, delta", [(FlatPlateModel(0.014, 0.95), 0.3), (FlatPlateModel(0.0, 1.2), 0.0), (SmallAngleModel(0.014, 5.5, 0.3), 0.0)]
)
def test_condition_16(model, delta):
    """(16): (c_D'' - 2 c_L') sin(α+δ) + (c_L'' + 2 c_D') cos(α+δ) = 0 for (17), (19)."""
    j = coefficient_jet(model, ALPHAS)
    ad = ALPHAS + delta
    lhs = (j.d2cd - 2 * j.dcl) * np.sin(ad) + (j.d2cl + 2 * j.dcd) * np.cos(ad)
    np.testing.assert_allclose(lhs, 0.0, atol=1e-9)
    # ... and the blended model violates it (otherwise F_p would be θ-independent everywhere)
    jb = coefficient_jet(NACA0021_RE160K, ALPHAS)
    lhs_b = (jb.d2cd - 2 * jb.dcl) * np.sin(ALPHAS) + (jb.d2cl + 2 * jb.dcd) * np.cos(ALPHAS)
    assert np.max(np.abs(lhs_b)) > 10


def test_lambda_derivative_consistent():
    for m in (NACA0021_RE160K, SmallAngleModel(0.014, 5.5, 0.3)):
        a = np.linspace(-3, 3, 601)
        h = 1e-6
        np.testing.assert_allclose(
            lambda_derivative(a, m), (lambda_(a + h, m) - lambda_(a - h, m)) / (2 * h), atol=1e-4
        )


# --- the decomposition (12), forces (27) -----------------------------------------------------------


def _random_states(n, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield rng.normal(0, 12, 2), rng.uniform(-math.pi, math.pi), rng.normal(0, 3, 2)


@pytest.mark.parametrize("model", [NACA0021_RE160K, NACA0021_RE5E6, FlatPlateModel(0.014, 0.95), aero.CASAU_NACA0025])
@pytest.mark.parametrize("delta", [0.0, 0.2])
def test_decomposition_12_reproduces_2(model, delta):
    """k_a|v|[c̄_L S - c̄_D I]ẋ_a - λ k_a |v|² i equals (2) for any λ, and for λ from (15)."""
    ka = 0.646
    pm = PucciModel(10.0, ka, model, delta=delta)
    rng = np.random.default_rng(1)
    for xa, th, _ in _random_states(300):
        alpha = angle_of_attack(th, xa, delta)
        V = float(np.linalg.norm(xa))
        F_a = aerodynamic_force(pm, xa, th)
        cl, cd = model.coefficients(alpha)
        ref = ka * V * (cl * (S @ xa) - cd * xa)
        np.testing.assert_allclose(F_a, ref, atol=1e-12 * (1 + V * V))
        i_axis = rotation(th)[:, 0]
        for lam in (float(lambda_(alpha, model, delta)), rng.normal(0, 3)):
            cbl = cbar_lift(alpha, model, delta, lam=lam)
            cbd = cbar_drag(alpha, model, delta, lam=lam)
            dec = ka * V * (cbl * (S @ xa) - cbd * xa) - lam * ka * V * V * i_axis
            np.testing.assert_allclose(dec, F_a, atol=1e-11 * (1 + V * V))


def test_equation_5_and_4():
    """(5): body components of ẋ_a are |v|(-cos(α+δ), sin(α+δ)); α from (4)."""
    for xa, th, _ in _random_states(200, seed=2):
        for delta in (0.0, 0.4):
            alpha = angle_of_attack(th, xa, delta)
            va = rotation(th).T @ xa
            V = np.linalg.norm(xa)
            np.testing.assert_allclose(va, V * np.array([-math.cos(alpha + delta), math.sin(alpha + delta)]), atol=1e-12 * V)


def test_forces_27_and_thrust_14b():
    """F - T i = F_p - T_p i (13a) vs (7a); F (27a) = mg e1 + (2) - m ẍ_r."""
    for xa, th, ar in _random_states(200, seed=3):
        f = forces(PLANT, xa, th, ar)
        i_axis = rotation(th)[:, 0]
        F_ref = PLANT.mass * (9.81 * np.array([1.0, 0.0]) - ar) + aerodynamic_force(PLANT, xa, th)
        np.testing.assert_allclose(f.F, F_ref, atol=1e-11)
        T = 77.0
        Tp = transformed_thrust(T, f.lam, PLANT.k_a, f.speed)
        np.testing.assert_allclose(f.F - T * i_axis, f.F_p - Tp * i_axis, atol=1e-10)
        np.testing.assert_allclose(f.F_body, rotation(th).T @ f.F, atol=1e-12)
        np.testing.assert_allclose(f.F_body[1], f.F_p_body[1], atol=1e-10)  # they differ along i only


def test_zero_airspeed():
    f = forces(PLANT, [0.0, 0.0], 0.0, [0.0, 2.0])
    np.testing.assert_allclose(f.F, [98.1, -20.0])
    np.testing.assert_allclose(f.F_p, f.F)
    assert f.k == 1.0 and f.speed == 0.0


def _alpha_to_theta_p(alpha, xa, delta=0.0):
    return alpha + math.atan2(xa[1], xa[0]) - math.pi + delta


@pytest.mark.parametrize(
    "model, lo_deg, hi_deg, bound, raw_factor",
    [
        # measured max |f_p(α) - f_p(mid)| / |f_p(mid)|: Re 160e3: ±2° 1.6 %, ±4° 7.2 %, 40°..140° 1.3e-9;
        # Re 5e6: ±2° 0.5 %, 40°..140° 0.5 %. The raw force varies 3.5 % (±2°) and 76 % (40°..140°).
        # Within ±4° F_p is NOT better than F: the soft lift blend (k_L = 28) makes λ vary there.
        (NACA0021_RE160K, -2, 2, 0.02, 2.0),
        (NACA0021_RE160K, -4, 4, 0.08, None),
        (NACA0021_RE160K, 40, 140, 1e-8, 1e6),
        (NACA0021_RE160K, -140, -40, 1e-8, 1e6),
        (NACA0021_RE5E6, -2, 2, 0.01, 4.0),
        (NACA0021_RE5E6, 40, 140, 0.01, 50.0),
        (CONTROLLER_MODEL, -2, 2, 0.025, 1.4),  # measured 2.1 %, raw 3.5 %
    ],
)
def test_blended_F_p_almost_theta_independent_away_from_stall(model, lo_deg, hi_deg, bound, raw_factor):
    """Variation of the aerodynamic part f_p of F_p over θ, relative to |f_p|, at 20 m/s level flight,
    compared with the variation of the untransformed aerodynamic force (raw_factor times larger)."""
    pm = PucciModel(10.0, 0.646, model)
    xa = np.array([0.0, 20.0])  # level flight forward
    alphas = np.linspace(lo_deg, hi_deg, 201) * DEG
    base = pm.mass * 9.81 * np.array([1.0, 0.0])
    fp = np.array([forces(pm, xa, _alpha_to_theta_p(a, xa), [0, 0]).F_p - base for a in alphas])
    fa = np.array([forces(pm, xa, _alpha_to_theta_p(a, xa), [0, 0]).F - base for a in alphas])
    mid = fp[len(alphas) // 2]
    rel = np.max(np.linalg.norm(fp - mid, axis=1)) / np.linalg.norm(mid)
    assert rel < bound
    rel_raw = np.max(np.linalg.norm(fa - fa[len(alphas) // 2], axis=1)) / np.linalg.norm(mid)
    if raw_factor is not None:
        assert rel_raw > raw_factor * rel


def test_F_p_depends_on_theta_in_stall():
    """Near ᾱ (stall) the blended model is not spherically equivalent: F_p changes by > |f_p|."""
    xa = np.array([0.0, 20.0])
    f = [forces(PLANT, xa, _alpha_to_theta_p(a * DEG, xa), [0, 0]).F_p for a in (5.0, 15.0)]
    assert np.linalg.norm(f[1] - f[0]) > 0.646 * 400 * 1.0


# --- the gain k: (32) against (29) -------------------------------------------------------------------


def _k_29(pm, xa, th, ar, h=1e-6):
    def unit(t):
        fp = forces(pm, xa, t, ar).F_p
        return fp / np.linalg.norm(fp)

    d_unit = (unit(th + h) - unit(th - h)) / (2 * h)
    f = forces(pm, xa, th, ar)
    Fpb = f.F_p_body
    return 1.0 / (1.0 + float(Fpb @ S @ rotation(th).T @ d_unit) / np.linalg.norm(f.F_p))


@pytest.mark.parametrize("model", [NACA0021_RE160K, CONTROLLER_MODEL, SmallAngleModel(0.014, 5.5, 0.3)])
def test_gain_32_equals_29(model):
    pm = PucciModel(9.0, 0.51, model)
    n = 0
    for xa, th, ar in _random_states(300, seed=4):
        f = forces(pm, xa, th, ar)
        k29 = _k_29(pm, xa, th, ar)
        if abs(k29) > 50:  # near a pole of k the finite difference is meaningless
            continue
        assert f.k == pytest.approx(k29, rel=1e-5, abs=1e-6)
        n += 1
    assert n > 250
    if isinstance(model, SmallAngleModel):  # F_p θ-independent: k ≡ 1
        assert all(forces(pm, xa, th, ar).k == pytest.approx(1.0, abs=1e-9) for xa, th, ar in _random_states(50))


def test_theorem_1_direction_locally_constant_at_equilibrium():
    """(25), (40): at F̄_p2 = 0, ∂θ(F_p/|F_p|) = 0 and ∂θ F_p ∥ i; hence k = 1."""
    from scipy.optimize import brentq

    xa = np.array([0.0, 20.0])
    g = lambda th: forces(PLANT, xa, th, [0, 0]).F_p_body[1]  # noqa: E731
    th_e = brentq(g, -math.pi / 2 - 0.3, -math.pi / 2 + 0.3, xtol=1e-14)
    f = forces(PLANT, xa, th_e, [0, 0])
    assert f.k == pytest.approx(1.0, abs=1e-9)
    h = 1e-6
    dF = (forces(PLANT, xa, th_e + h, [0, 0]).F_p - forces(PLANT, xa, th_e - h, [0, 0]).F_p) / (2 * h)
    assert abs((rotation(th_e).T @ dF)[1]) < 1e-5 * np.linalg.norm(dF) + 1e-6
    # the true plant's cruise equilibrium at 20 m/s: θ_p ≈ -86°, α ≈ 4° (Pucci Section V, Fig. 5)
    assert math.degrees(th_e) == pytest.approx(-86.0, abs=1.0)
    assert math.degrees(f.alpha) == pytest.approx(4.0, abs=1.0)


# --- μ_τ (33) ------------------------------------------------------------------------------------------


def test_mu_tau():
    tau = 80.0
    assert mu_tau(0.0, tau) == 0.0
    assert mu_tau(tau, tau) == 1.0
    assert mu_tau(tau + 1e-9, tau) == 1.0
    assert mu_tau(1e3, tau) == 1.0
    assert mu_tau(tau / 2, tau) == pytest.approx(math.sin(math.pi / 8), rel=1e-15)
    s = np.linspace(0, 2 * tau, 200_001)
    m = mu_tau(s, tau)
    assert np.all(np.diff(m) >= -1e-15)  # monotone
    # continuous: slope max is π/τ · s/τ·cos(...) <= π/τ; no jump bigger than that slope allows
    assert np.max(np.abs(np.diff(m))) <= math.pi / tau * (s[1] - s[0]) * 1.01
    assert np.all((m >= 0) & (m <= 1))
    with pytest.raises(ValueError):
        mu_tau(1.0, 0.0)
    with pytest.raises(ValueError):
        mu_tau(1.0, float("nan"))


# --- frames ---------------------------------------------------------------------------------------------


def test_project_conversion():
    # hover: θ = π/2 -> θ_p = 0, i = i0 (down), thrust -T i up
    _xdot, th_p = from_project(0.0, 0.0, math.pi / 2)
    assert th_p == pytest.approx(0.0, abs=1e-15)
    np.testing.assert_allclose(rotation(th_p)[:, 0], [1.0, 0.0], atol=1e-15)
    # gravity (0, -g) in the world is +g e1 in Pucci's coordinates
    np.testing.assert_allclose(vector_from_project(0.0, -9.81), [9.81, 0.0])
    # forward flight -> +j0
    np.testing.assert_allclose(from_project(20.0, 0.0, 0.0)[0], [0.0, 20.0])
    assert from_project(20.0, 0.0, 0.0)[1] == pytest.approx(-math.pi / 2)


def test_alpha_and_force_agree_with_project_frame():
    """Pucci's (4) with δ = 0 is the project's α; Pucci's (2) maps to the project-frame force."""
    rng = np.random.default_rng(5)
    for _ in range(300):
        vx, vz = rng.normal(0, 10, 2)
        th = rng.uniform(-4, 4)
        xa, th_p = from_project(vx, vz, th)
        a_p = angle_of_attack(th_p, xa)
        a_w = frames.angle_of_attack(th, vx, vz)
        assert frames.wrap_angle(a_p - a_w) == pytest.approx(0.0, abs=1e-12)
        lx, lz, dx, dz, _, _ = ref_surface_force(1.292, 0.646 / (0.5 * 1.292), 0.0, NACA0021_RE160K, th, vx, vz, 0.0,
                                                 0.0, 0.0)
        fx, fz = lx + dx, lz + dz
        np.testing.assert_allclose(aerodynamic_force(PLANT, xa, th_p), vector_from_project(fx, fz), atol=1e-10)
        # the thrust direction -i is the project's nose
        nose = frames.nose_axis(th)
        np.testing.assert_allclose(-rotation(th_p)[:, 0], vector_from_project(*nose), atol=1e-12)


def test_bad_parameters():
    with pytest.raises(ValueError):
        PucciModel(0.0, 0.6, NACA0021_RE160K)
    with pytest.raises(ValueError):
        PucciModel(10.0, -1.0, NACA0021_RE160K)
    with pytest.raises(ValueError):
        PucciModel(10.0, 0.6, NACA0021_RE160K, delta=float("inf"))
