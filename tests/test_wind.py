"""Tests of the wind models (envs/wind.py).

Statistical tolerances: every Dryden statistic below is estimated from one long seeded run, and
its tolerance is 4 standard errors computed from the *theoretical* autocorrelation ρ_j of the
process (Bartlett's formulas for a stationary Gaussian sequence of N samples):

- sample mean:          Var ≈ σ²/N · Σ_j ρ_j
- sample variance s²:   Var(s²)/σ⁴ ≈ 2/N · Σ_j ρ_j²   ->  SE(s)/σ ≈ ½ √(2/N Σ_j ρ_j²)
- sample autocorrelation r_k:  Var ≈ 1/N · Σ_j (ρ_j² + ρ_{j+k}ρ_{j−k} − 4ρ_kρ_jρ_{j−k} + 2ρ_j²ρ_k²)

Σ_j ρ_j² ≈ (correlation time)/dt, so these are the "number of independent samples" N·dt/(L/V)
made exact. With the seeds fixed the tests are deterministic; a wrong σ, L or discretisation by
more than ~4 SE (1–2 %) fails them.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from tailsitter.envs.frames import world_to_casau
from tailsitter.envs.wind import (
    CASAU_GUST_START,
    FT,
    LOW_ALTITUDE_W20,
    ConstantWind,
    DrydenTurbulence,
    OneCosineGust,
    SumWind,
    WindModel,
    dryden_vertical_discretisation,
    make_wind,
    mil_f_8785c_low_altitude,
)

# --- constant ------------------------------------------------------------------------------------


def test_constant_wind_is_constant_everywhere():
    w = ConstantWind(3.0, -1.5)
    w.reset(np.random.default_rng(0))
    assert w.is_constant
    for t, x, z in [(0.0, 0.0, 0.0), (12.3, -40.0, 100.0), (1e6, 1.0, -1.0)]:
        assert w.velocity(t, x, z) == (3.0, -1.5)
    assert ConstantWind().velocity(0.0, 0.0, 0.0) == (0.0, 0.0)


# --- one-cosine gust -----------------------------------------------------------------------------


def test_gust_profile_zero_outside_peak_at_mid_duration():
    g = OneCosineGust(amplitude=8.0, direction=0.0, start=2.0, duration=0.5)
    assert not g.is_constant
    for t in (0.0, 1.999, 2.5 + 1e-9, 3.0, 100.0):
        assert g.velocity(t, 0.0, 0.0) == (0.0, 0.0)
    assert g.velocity(2.0, 0.0, 0.0) == (0.0, 0.0)  # 1 - cos(0) = 0 at the start
    wx_end, _ = g.velocity(2.5, 0.0, 0.0)
    assert abs(wx_end) < 1e-14  # 1 - cos(2π) at the end
    wx, wz = g.velocity(2.25, 0.0, 0.0)
    assert wx == pytest.approx(8.0, rel=1e-15) and abs(wz) < 1e-15
    # quarter duration: amplitude/2 · (1 − cos(π/2)) = amplitude/2; symmetric about the peak
    assert g.velocity(2.125, 0.0, 0.0)[0] == pytest.approx(4.0, rel=1e-14)
    assert g.velocity(2.1, 0.0, 0.0)[0] == pytest.approx(g.velocity(2.4, 0.0, 0.0)[0], rel=1e-12)
    # the peak is the maximum of the profile
    samples = [g.velocity(2.0 + k * 0.5 / 1000, 0.0, 0.0)[0] for k in range(1001)]
    assert max(samples) == pytest.approx(8.0, rel=1e-12)
    assert int(np.argmax(samples)) == 500


def test_gust_direction_angle_and_vector():
    up_angle = OneCosineGust(10.0, math.pi / 2, 0.0, 1.0)
    up_vector = OneCosineGust(10.0, (0.0, 5.0), 0.0, 1.0)
    for g in (up_angle, up_vector):
        wx, wz = g.velocity(0.5, 0.0, 0.0)
        assert abs(wx) < 1e-14 and wz == pytest.approx(10.0, rel=1e-15)
    diagonal = OneCosineGust(5.0, (3.0, -4.0), 0.0, 1.0)
    assert diagonal.direction == pytest.approx((0.6, -0.8), rel=1e-15)
    assert diagonal.velocity(0.5, 0.0, 0.0) == pytest.approx((3.0, -4.0), rel=1e-14)
    angle = OneCosineGust(2.0, math.radians(30.0), 0.0, 1.0)
    assert angle.velocity(0.5, 0.0, 0.0) == pytest.approx((2.0 * math.cos(math.pi / 6), 1.0), rel=1e-14)
    backwards = OneCosineGust(-2.0, 0.0, 0.0, 1.0)
    assert backwards.velocity(0.5, 0.0, 0.0)[0] == pytest.approx(-2.0, rel=1e-15)
    assert OneCosineGust(1.0, np.array([0.0, 2.0]), 0.0, 1.0).direction == (0.0, 1.0)


def test_casau_gust_preset_is_10_m_s_upwards_for_1_s():
    g = make_wind("casau_gust")
    assert isinstance(g, OneCosineGust)
    assert (g.amplitude, g.duration, g.start) == (10.0, 1.0, CASAU_GUST_START)
    # the paper's direction: the NED −z axis (frames.py is the one place for Casau's convention)
    assert world_to_casau(*g.direction) == (0.0, -1.0)
    wx, wz = g.velocity(CASAU_GUST_START + 0.5, 0.0, 0.0)
    assert wx == 0.0 and wz == pytest.approx(10.0, rel=1e-15)
    assert g.velocity(CASAU_GUST_START - 1e-6, 0.0, 0.0) == (0.0, 0.0)
    assert g.velocity(CASAU_GUST_START + 1.0 + 1e-6, 0.0, 0.0) == (0.0, 0.0)


# --- sums ----------------------------------------------------------------------------------------


def test_sum_wind_adds_components():
    c = ConstantWind(2.0, 0.5)
    g = OneCosineGust(4.0, (1.0, 1.0), 1.0, 2.0)
    s = c + g
    assert isinstance(s, SumWind) and not s.is_constant
    for t in (0.0, 1.3, 2.0, 2.7, 5.0):
        gx, gz = g.velocity(t, 1.0, 2.0)
        assert s.velocity(t, 1.0, 2.0) == pytest.approx((2.0 + gx, 0.5 + gz), rel=1e-15, abs=1e-15)
    assert s.velocity(2.0, 0.0, 0.0) == pytest.approx((2.0 + 4.0 / math.sqrt(2), 0.5 + 4.0 / math.sqrt(2)), rel=1e-14)
    # nesting flattens; sums of constants are constant; sum() works
    nested = s + ConstantWind(-2.0, -0.5)
    assert len(nested.components) == 3
    assert nested.velocity(2.0, 0.0, 0.0) == pytest.approx(g.velocity(2.0, 0.0, 0.0), abs=1e-15)
    assert (ConstantWind(1.0, 0.0) + ConstantWind(0.0, 1.0)).is_constant
    total = sum([ConstantWind(1.0, 2.0), ConstantWind(3.0, 4.0)])
    assert total.velocity(0.0, 0.0, 0.0) == (4.0, 6.0)
    with pytest.raises(TypeError):
        ConstantWind() + 1.0


def test_sum_of_two_dryden_components_are_independent_and_reproducible():
    light = {"type": "dryden", "altitude": 20.0, "w20": "light", "airspeed": 10.0}
    s = make_wind({"type": "sum", "components": [light, light]}, dt=0.01)
    a, b = s.components
    s.reset(np.random.default_rng(5))
    first = [(a.velocity(k * 0.01, 0, 0), b.velocity(k * 0.01, 0, 0)) for k in range(50)]
    assert all(ua != ub for ua, ub in first)
    s.reset(np.random.default_rng(5))
    assert [(a.velocity(k * 0.01, 0, 0), b.velocity(k * 0.01, 0, 0)) for k in range(50)] == first


# --- Dryden: reproducibility and time handling ---------------------------------------------------


def _dryden(**overrides) -> DrydenTurbulence:
    params = dict(sigma_u=1.5, sigma_w=1.0, length_u=2.0, length_w=2.0, airspeed=10.0, dt=0.01)
    params.update(overrides)
    return DrydenTurbulence(**params)


def _sequence(model: WindModel, seed: int, steps: int, dt: float) -> list[tuple[float, float]]:
    model.reset(np.random.default_rng(seed))
    return [model.velocity(k * dt, 0.0, 0.0) for k in range(steps)]


def test_dryden_same_seed_identical_different_seed_different():
    d = _dryden()
    a = _sequence(d, 123, 5000, 0.01)  # crosses several refills of the noise buffer
    b = _sequence(_dryden(), 123, 5000, 0.01)
    again = _sequence(d, 123, 5000, 0.01)  # reset really restarts the episode
    assert a == b == again
    c = _sequence(d, 124, 5000, 0.01)
    assert all(x != y for x, y in zip(a, c))


def test_dryden_takes_exactly_one_draw_from_the_env_rng():
    env_rng, reference = np.random.default_rng(7), np.random.default_rng(7)
    _dryden().reset(env_rng)
    reference.integers(0, 2**63 - 1)
    assert env_rng.standard_normal(4).tolist() == reference.standard_normal(4).tolist()


def test_dryden_value_depends_on_whole_steps_not_on_call_pattern():
    dt = 0.002
    d = _dryden(dt=dt)
    every_step = _sequence(d, 9, 1001, dt)
    d.reset(np.random.default_rng(9))
    assert d.velocity(1000 * dt, 0.0, 0.0) == every_step[1000]  # jumping ahead = stepping
    d.reset(np.random.default_rng(9))
    assert d.velocity(0.0, 0.0, 0.0) == every_step[0]
    assert d.velocity(0.5 * dt, 0.0, 0.0) == every_step[0]  # held within a step
    assert d.velocity(1.999 * dt, 0.0, 0.0) == every_step[1]
    # time accumulated by repeated addition (as a simulator does) lands on the same steps, although
    # with dt = 0.01 the sum falls a hair short of k·dt for most k (e.g. 0.01 + 0.01 + ... )
    d = _dryden(dt=0.01)
    every_step = _sequence(d, 9, 1001, 0.01)
    d.reset(np.random.default_rng(9))
    t, accumulated, short = 0.0, [], 0
    for k in range(1001):
        accumulated.append(d.velocity(t, 0.0, 0.0))
        short += t / 0.01 < k
        t += 0.01
    assert short > 100
    assert accumulated == every_step


def test_dryden_time_going_back_raises_and_needs_reset():
    d = _dryden()
    with pytest.raises(RuntimeError, match="before reset"):
        d.velocity(0.0, 0.0, 0.0)
    d.reset(np.random.default_rng(0))
    d.velocity(1.0, 0.0, 0.0)
    d.velocity(1.0, 0.0, 0.0)  # same time is fine
    with pytest.raises(ValueError, match="time went back"):
        d.velocity(0.999, 0.0, 0.0)
    d.reset(np.random.default_rng(0))
    d.velocity(0.0, 0.0, 0.0)
    assert not d.is_constant


# --- Dryden: discretisation ----------------------------------------------------------------------


@pytest.mark.parametrize("h", [1e-5, 2e-3, 0.05, 0.5, 1.0, 2.5])
def test_vertical_discretisation_matches_van_loan(h):
    """Φ and the noise covariance against Van Loan's matrix-exponential method (a = 1, dt = h)."""
    a_mat = np.array([[0.0, 1.0], [-1.0, -2.0]])  # s² + 2a s + a² with a = 1 (controllable form)
    b_mat = np.array([[0.0], [1.0]])
    m = np.zeros((4, 4))
    m[:2, :2], m[:2, 2:], m[2:, 2:] = -a_mat, b_mat @ b_mat.T, a_mat.T
    e = expm(m * h)
    phi = e[2:, 2:].T
    q = phi @ e[:2, 2:]
    scale = np.diag([2.0, 2.0])  # normalisation to unit stationary covariance: 1/√P = (2a^{3/2}, 2√a)
    phi_n = scale @ phi @ np.linalg.inv(scale)
    q_n = scale @ q @ scale
    phi_w, (l11, l21, l22) = dryden_vertical_discretisation(h)
    chol = np.array([[l11, 0.0], [l21, l22]])
    np.testing.assert_allclose(np.array(phi_w), phi_n, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(chol @ chol.T, q_n, rtol=1e-9 if h > 1 else 1e-12)
    # stationarity: the unit covariance is preserved by one step
    np.testing.assert_allclose(phi_n @ phi_n.T + chol @ chol.T, np.eye(2), atol=1e-14)


# --- Dryden: statistics --------------------------------------------------------------------------


def _rho_u(lags: np.ndarray, h: float) -> np.ndarray:
    """Theoretical autocorrelation of u at integer lags (h = V dt / L_u)."""
    return np.exp(-h * np.abs(lags))


def _rho_w(lags: np.ndarray, h: float) -> np.ndarray:
    """Theoretical autocorrelation of w at integer lags (h = V dt / L_w)."""
    x = h * np.abs(lags)
    return np.exp(-x) * (1.0 - 0.5 * x)


def _se(rho, n: int, h: float, lag: int = 0) -> dict[str, float]:
    """Bartlett standard errors of the mean (per σ), std (relative) and r_lag for N = n samples."""
    span = int(60.0 / h) + 4 * lag + 10
    j = np.arange(-span, span + 1)
    r = rho(j, h)
    rk = rho(np.array([lag]), h)[0]
    r_plus, r_minus = rho(j + lag, h), rho(j - lag, h)
    var_r = np.sum(r**2 + r_plus * r_minus - 4.0 * rk * r * r_minus + 2.0 * r**2 * rk**2) / n
    return {"mean": math.sqrt(np.sum(r) / n), "std": 0.5 * math.sqrt(2.0 * np.sum(r**2) / n), "acf": math.sqrt(var_r)}


def _acf(x: np.ndarray, lag: int) -> float:
    x = x - x.mean()
    return float(np.dot(x[:-lag], x[lag:]) / np.dot(x, x))


@pytest.fixture(scope="module")
def fine_run():
    """400 000 steps, V dt / L = 0.05: correlation time L/V = 20 steps, 20 000 correlation times."""
    d = _dryden(sigma_u=1.5, sigma_w=0.8, length_u=2.0, length_w=2.0, airspeed=10.0, dt=0.01)
    seq = np.array(_sequence(d, 1, 400_000, 0.01))
    return d, seq[:, 0], seq[:, 1]


def test_dryden_mean_and_std_match_sigma(fine_run):
    d, u, w = fine_run
    n, h = len(u), 0.05
    se_u, se_w = _se(_rho_u, n, h), _se(_rho_w, n, h)
    # SE(std)/σ is ~0.5 % for u and ~0.4 % for w here
    assert se_u["std"] < 0.006 and se_w["std"] < 0.005
    assert abs(u.mean()) < 4 * se_u["mean"] * d.params.sigma_u
    assert abs(w.mean()) < 4 * se_w["mean"] * d.params.sigma_w
    assert u.std() == pytest.approx(d.params.sigma_u, rel=4 * se_u["std"])
    assert w.std() == pytest.approx(d.params.sigma_w, rel=4 * se_w["std"])
    # u and w are independent: zero-lag cross-correlation within 4 SE (SE² = Σ ρ_u ρ_w / N)
    j = np.arange(-2000, 2001)
    se_cross = math.sqrt(np.sum(_rho_u(j, h) * _rho_w(j, h)) / n)
    assert abs(np.corrcoef(u, w)[0, 1]) < 4 * se_cross


@pytest.mark.parametrize("lag_steps", [10, 20, 40])
def test_dryden_autocorrelation_matches_theory(fine_run, lag_steps):
    """ρ_u(τ) = exp(−Vτ/L_u), ρ_w(τ) = exp(−Vτ/L_w)(1 − Vτ/(2 L_w)) at τ = L/(2V), L/V, 2L/V."""
    _, u, w = fine_run
    n, h = len(u), 0.05
    expected_u = math.exp(-h * lag_steps)
    expected_w = math.exp(-h * lag_steps) * (1.0 - 0.5 * h * lag_steps)
    assert _acf(u, lag_steps) == pytest.approx(expected_u, abs=4 * _se(_rho_u, n, h, lag_steps)["acf"])
    assert _acf(w, lag_steps) == pytest.approx(expected_w, abs=4 * _se(_rho_w, n, h, lag_steps)["acf"])


def test_dryden_exact_at_coarse_steps():
    """V dt / L = 0.5: the exact discretisation keeps σ and ρ(dt); explicit Euler would give
    σ_u² too large by 1/(1 − h/2) = 4/3, i.e. σ_u 15 % too large, far outside the 4-SE band."""
    d = _dryden(sigma_u=2.0, sigma_w=3.0, length_u=4.0, length_w=4.0, airspeed=10.0, dt=0.2)
    seq = np.array(_sequence(d, 77, 100_000, 0.2))
    u, w = seq[:, 0], seq[:, 1]
    n, h = len(u), 0.5
    se_u, se_w = _se(_rho_u, n, h, 1), _se(_rho_w, n, h, 1)
    assert u.std() == pytest.approx(2.0, rel=4 * se_u["std"])
    assert w.std() == pytest.approx(3.0, rel=4 * se_w["std"])
    assert _acf(u, 1) == pytest.approx(math.exp(-0.5), abs=4 * se_u["acf"])
    assert _acf(w, 1) == pytest.approx(math.exp(-0.5) * 0.75, abs=4 * se_w["acf"])


# --- MIL-F-8785C low-altitude parameters ---------------------------------------------------------


def test_low_altitude_parameters():
    # h = 100 ft: 0.177 + 0.0823 = 0.2593; σ_u/σ_w = 0.2593^-0.4 = 1.7158; L_u = 100/0.2593^1.2 ft = 505.17 ft
    sigma_u, sigma_w, length_u, length_w = mil_f_8785c_low_altitude(100 * FT, 10.0)
    assert sigma_w == pytest.approx(1.0, rel=1e-15)
    assert sigma_u == pytest.approx(1.7158, rel=1e-4)
    assert length_u == pytest.approx(505.17 * 0.3048, rel=1e-4)
    assert length_w == pytest.approx(30.48, rel=1e-12)
    # at 1000 ft the low-altitude model meets the medium-altitude one: σ_u = σ_w, L_u = L_w = 1000 ft
    sigma_u, sigma_w, length_u, length_w = mil_f_8785c_low_altitude(304.8, 10.0)
    assert sigma_u == pytest.approx(sigma_w, rel=1e-12) and length_u == pytest.approx(length_w, rel=1e-12)
    assert length_w == pytest.approx(304.8, rel=1e-12)
    # below 10 ft the parameters are those of 10 ft
    assert mil_f_8785c_low_altitude(1.0, 10.0) == mil_f_8785c_low_altitude(3.048, 10.0)
    d = DrydenTurbulence.low_altitude(100 * FT, 10.0, airspeed=12.0, dt=0.002)
    assert d.params.sigma_u == pytest.approx(1.7158, rel=1e-4) and d.params.airspeed == 12.0
    assert LOW_ALTITUDE_W20["moderate"] == pytest.approx(15.433, rel=1e-4)  # 30 kt
    with pytest.raises(ValueError, match="304.8"):
        mil_f_8785c_low_altitude(400.0, 10.0)


# --- make_wind -----------------------------------------------------------------------------------


def test_make_wind_specs():
    assert make_wind(None) == ConstantWind() == make_wind("calm")
    g = OneCosineGust(1.0, 0.0, 0.0, 1.0)
    assert make_wind(g) is g
    assert make_wind({"type": "constant", "vx": 3}) == ConstantWind(3.0, 0.0)
    assert make_wind({"type": "gust", "amplitude": 1.0, "direction": [0, 1], "start": 0.0, "duration": 1.0}) == OneCosineGust(
        1.0, (0.0, 1.0), 0.0, 1.0
    )
    explicit = make_wind(
        {"type": "dryden", "sigma_u": 1, "sigma_w": 2, "length_u": 3, "length_w": 4, "airspeed": 5, "dt": 0.01}
    )
    assert isinstance(explicit, DrydenTurbulence) and explicit.params.length_w == 4.0
    low = make_wind({"type": "dryden", "altitude": 30.48, "w20": "severe", "airspeed": 15.0}, dt=0.002)
    assert low.params.dt == 0.002 and low.params.sigma_w == pytest.approx(0.1 * LOW_ALTITUDE_W20["severe"])
    s = make_wind({"type": "sum", "components": [{"type": "constant", "vz": 1.0}, "casau_gust"]})
    assert s.velocity(CASAU_GUST_START + 0.5, 0.0, 0.0) == pytest.approx((0.0, 11.0))


@pytest.mark.parametrize(
    "spec, message",
    [
        ("hurricane", "known presets"),
        ({"vx": 1.0}, "needs 'type'"),
        ({"type": "tornado"}, "needs 'type'"),
        ({"type": "constant", "vy": 1.0}, "accepted"),
        ({"type": "gust", "amplitude": 1.0, "start": 0.0, "duration": 1.0}, "missing keys"),
        ({"type": "dryden", "altitude": 10.0, "w20": 5.0, "airspeed": 10.0}, "exactly the keys"),
        ({"type": "dryden", "altitude": 10.0, "w20": "breezy", "airspeed": 10.0, "dt": 0.01}, "unknown turbulence level"),
        ({"type": "sum", "components": []}, "non-empty"),
        ({"type": "sum", "components": ["calm", "nope"]}, "known presets"),
        (3.0, "wind spec must be"),
    ],
)
def test_make_wind_rejects_bad_specs(spec, message):
    with pytest.raises(ValueError, match=message):
        make_wind(spec)


# --- validation ----------------------------------------------------------------------------------

_GOOD_GUST = dict(amplitude=10.0, direction=0.0, start=1.0, duration=1.0)
_GOOD_DRYDEN = dict(sigma_u=1.0, sigma_w=1.0, length_u=10.0, length_w=10.0, airspeed=10.0, dt=0.002)


@pytest.mark.parametrize(
    "build",
    [
        lambda: ConstantWind(math.nan, 0.0),
        lambda: ConstantWind(0.0, math.inf),
        lambda: ConstantWind("3", 0.0),
        lambda: OneCosineGust(**{**_GOOD_GUST, "duration": 0.0}),
        lambda: OneCosineGust(**{**_GOOD_GUST, "duration": -1.0}),
        lambda: OneCosineGust(**{**_GOOD_GUST, "amplitude": math.nan}),
        lambda: OneCosineGust(**{**_GOOD_GUST, "amplitude": True}),
        lambda: OneCosineGust(**{**_GOOD_GUST, "start": math.inf}),
        lambda: OneCosineGust(**{**_GOOD_GUST, "direction": (0.0, 0.0)}),
        lambda: OneCosineGust(**{**_GOOD_GUST, "direction": (1.0, 0.0, 0.0)}),
        lambda: OneCosineGust(**{**_GOOD_GUST, "direction": "up"}),
        lambda: OneCosineGust(**{**_GOOD_GUST, "direction": (1.0, math.nan)}),
        *[lambda k=k: DrydenTurbulence(**{**_GOOD_DRYDEN, k: 0.0}) for k in _GOOD_DRYDEN],
        *[lambda k=k: DrydenTurbulence(**{**_GOOD_DRYDEN, k: -1.0}) for k in _GOOD_DRYDEN],
        *[lambda k=k: DrydenTurbulence(**{**_GOOD_DRYDEN, k: math.nan}) for k in _GOOD_DRYDEN],
        lambda: DrydenTurbulence.low_altitude(-5.0, 10.0, 10.0, 0.002),
        lambda: DrydenTurbulence.low_altitude(10.0, 0.0, 10.0, 0.002),
        lambda: DrydenTurbulence(**_GOOD_DRYDEN).reset(np.random.RandomState(0)),
        lambda: SumWind(),
        lambda: SumWind(ConstantWind(), (1.0, 2.0)),
    ],
)
def test_bad_inputs_raise_value_error(build):
    with pytest.raises(ValueError):
        build()


def test_validation_messages_name_the_parameter():
    with pytest.raises(ValueError, match=r"duration must be a positive number of s"):
        OneCosineGust(1.0, 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match=r"DrydenTurbulence.length_w must be a positive number of m"):
        DrydenTurbulence(**{**_GOOD_DRYDEN, "length_w": -2.0})
    with pytest.raises(ValueError, match=r"zero vector"):
        OneCosineGust(1.0, (0, 0), 0.0, 1.0)


def test_deeply_nested_sum_wind_is_a_clear_error_not_a_recursion_error():
    """A 3000-deep nested ``sum`` raised RecursionError (in make_wind and in gymnasium.make)."""
    import gymnasium as gym

    import tailsitter  # noqa: F401
    from tailsitter.envs.wind.specs import MAX_SUM_DEPTH

    def nested(depth):
        spec = {"type": "constant", "vx": 1.0}
        for _ in range(depth):
            spec = {"type": "sum", "components": [spec]}
        return spec

    for build in (make_wind, lambda spec: gym.make("TailSitter/Hover-v0", wind=spec)):
        with pytest.raises(ValueError, match="'sum' specs nested more than"):
            build(nested(3000))
    wind = make_wind(nested(MAX_SUM_DEPTH))  # as deep as allowed: one constant wind inside
    assert wind.velocity(0.0, 0.0, 0.0) == pytest.approx((1.0, 0.0))
