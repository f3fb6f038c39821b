"""Tests of Consolini et al.'s path-following controller (23), in its own terms and flown in
``TailSitter/PathFollowing-v0`` with the ``pvtol`` airframe.

Flight scenario (all three paths): start at the lowest point of the symmetry axis (s = θ0),
5 cm OUTSIDE the path (signed distance -0.05, right of travel), roll and roll rate on the virtual
constraint, tangential speed giving the energy H = H̄ + 0.1 (H̄ - H_min) (10 % above the
separatrix, Lemma 3.12). Control period 0.002 (at the default 0.02 the spline and the oval
fail: speeds reach 10 and the non-Lipschitz finite-time laws need a fast loop).
The inputs the paper's design needs are far beyond the preset's bounds (thrust in [0, 4],
|torque| <= 4): thrust down to -24 (reversed) and up to 86, torque up to 99 on the spline. The
env tests therefore fly the pvtol preset with bounds thrust in [-40, 120], |torque| <= 120.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import tailsitter  # noqa: F401  (registers the env ids)
from tailsitter.controllers.consolini import (
    ConsoliniConfig,
    ConsoliniController,
    RollDynamicsManifold,
    manifold_start_state,
)
from tailsitter.envs.frames import pitch_to_pvtol_roll
from tailsitter.envs.physics.airframes import get_airframe
from tailsitter.envs.tasks.path_presets import PATH_NAMES, make_path
from tailsitter.scripts.reproduce_consolini import fly_env

START_OFFSET = -0.05
ENERGY_MARGIN = 0.1
CONTROL_DT = 0.002


def test_pvtol_preset_bounds_fit_the_controller():
    """Measured need on the three paths: thrust -23.8 .. 86.1, |torque| <= 98.5 (see the flights below)."""
    af = get_airframe("pvtol")
    assert af.thrust_min <= -30.0 and af.thrust_max >= 100.0 and af.torque_max >= 110.0


# --- the design in its own terms ------------------------------------------------------------------


@pytest.mark.parametrize("name", PATH_NAMES)
def test_virtual_constraint_properties(name):
    path = make_path(name)
    m = RollDynamicsManifold(path, mu_over_eps=1.0, gravity=1.0)
    L = path.length
    assert path.satisfies_curvature_condition(1.0)  # Assumption 1 (ii), (3)
    assert m.delta0 == pytest.approx(math.sqrt((2 * math.pi / L) ** 2 + 1.0))  # (14)
    assert m.f(m.theta0)[0] == pytest.approx(0.0, abs=1e-9)  # f(θ0) = 0
    assert m.f(m.theta0 + L / 2)[0] == pytest.approx(0.0, abs=1e-9)  # Lemma 3.10
    u = np.linspace(0.05, L / 2 - 0.05, 40)
    odd = m.f(m.theta0 + u) + m.f(m.theta0 - u)
    assert np.max(np.abs((odd + np.pi) % (2 * np.pi) - np.pi)) < 1e-8  # property (ii): f odd about θ0
    # f' of (13) is the derivative of f of (15)
    for s in np.linspace(0.1, L - 0.1, 23) + 0.0123:
        g = path.geometry_at(s)
        _, f1, _ = m.constraint(s, g[4], g[5], g[6])
        h = 1e-6
        df = (m.f(s + h)[0] - m.f(s - h)[0]) / (2 * h)
        assert df == pytest.approx(f1, abs=1e-5)
    # Lemma 3.9: M and V are L-periodic (their integrands have zero mean) only with (14)-(16).
    if name == "spline":
        # f'' and φ2 jump at the spline knots: the trapezoidal tables converge only ~h^1.3 there.
        assert abs(m.M_defect) < 0.01 and abs(m.V_defect) < 2e-3 * (m.H_max - m.H_min)
        fine = RollDynamicsManifold(path, mu_over_eps=1.0, gravity=1.0, n_table=16384)
        assert abs(fine.M_defect) < abs(m.M_defect) / 4 and abs(fine.V_defect) < abs(m.V_defect) / 4
    else:
        assert abs(m.M_defect) < 1e-9 and abs(m.V_defect) < 1e-9 * (m.H_max - m.H_min)
    # Remark 3.7: the denominator of (19) on Γ2* is φ' - δ0 < 0.
    assert path.max_abs_curvature() < m.delta0
    # The separatrix H = H̄ touches ds/dt = 0 at the maximum of V (an unstable equilibrium, Lemma
    # 3.10): the top of the symmetry axis for the circle and the spline; for the Cassini oval the
    # lowest point θ0 (the oval's dimple), with the top a lower local maximum (measured V = 10.72
    # against H̄ = 13.50).
    top, bottom = m.theta0 + L / 2, m.theta0
    peak, other = (bottom, top) if name == "cassini" else (top, bottom)
    tol = 1e-3 * (m.H_max - m.H_min)
    assert float(m.V(peak)) == pytest.approx(m.H_max, abs=tol)
    assert float(m.V(other)) < m.H_max - 100 * tol
    assert float(m.separatrix_speed(peak)) < 0.01 < float(m.separatrix_speed(other))


def test_config_from_airframe_and_bad_input():
    cfg = ConsoliniConfig.from_airframe("pvtol", path="spline")
    assert (cfg.mu, cfg.eps, cfg.gravity, cfg.mass) == (1.0, 1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="torque_force_coupling"):
        ConsoliniConfig.from_airframe("casau")
    with pytest.raises(ValueError):
        ConsoliniConfig(k1=0.0)
    with pytest.raises(ValueError, match="unknown path"):
        ConsoliniController(ConsoliniConfig(path="ellipse"))
    # μ/ε too small for the spline: curvature condition (3) fails
    with pytest.raises(ValueError, match="curvature condition"):
        ConsoliniController(ConsoliniConfig(path="spline", mu=0.2))
    ctl = ConsoliniController()
    good = np.zeros(ctl.layout.size)
    good[ctl.layout.index("z")] = -1.0
    good[ctl.layout.index("sin_theta")] = 1.0
    action, state = ctl.predict(good, state="passthrough")
    assert action.shape == (2,) and np.all(np.isfinite(action)) and state == "passthrough"
    with pytest.raises(ValueError, match="shape"):
        ctl.predict(good[:-1])
    bad = good.copy()
    bad[ctl.layout.index("vx")] = np.nan
    with pytest.raises(ValueError, match="vx"):
        ctl.predict(bad)


def test_episode_start_resets_warm_start():
    ctl = ConsoliniController()
    obs = np.zeros(ctl.layout.size)
    obs[ctl.layout.index("z")] = -1.0
    obs[ctl.layout.index("sin_theta")] = 1.0
    ctl.predict(obs)
    assert ctl._s_guess is not None
    # a truthy episode_start forgets the previous episode's projection before projecting again
    obs2 = obs.copy()
    obs2[ctl.layout.index("x")], obs2[ctl.layout.index("z")] = -1.0, 0.0  # far from the last s
    ctl.predict(obs2, episode_start=np.array([True]))
    assert ctl.diagnostics.eta[2] == pytest.approx(math.pi, abs=1e-9)  # global search: s of (-1, 0)
    ctl.reset()
    assert ctl._s_guess is None


def test_on_manifold_inputs_match_hauser_dynamics():
    """On Γ2* the commanded (u1, u2) make (1) produce s̈ = φ1 + φ2 η4² (21), d̈ = 0, and the roll
    acceleration f'' η4² + f' s̈ (the constraint is invariant)."""
    ctl = ConsoliniController(ConsoliniConfig(path="cassini"))
    m, path = ctl.manifold, ctl.path
    for s in (0.3, 4.0, 9.1, 15.0, 20.2):
        x, z, tx, tz, phi, kap, dkap = path.geometry_at(s)
        f, f1, f2 = m.constraint(s, phi, kap, dkap)
        eta4 = 1.7
        u1, u2 = ctl.hauser_inputs(x, eta4 * tx, z, eta4 * tz, f, f1 * eta4, warm_start=False)
        ax = -u1 * math.sin(f) + u2 * math.cos(f)
        az = -1.0 + u1 * math.cos(f) + u2 * math.sin(f)
        sdd = ax * tx + az * tz
        phi1 = math.sin(f) / (kap - m.delta0)  # (21) with μ/ε = g = 1
        phi2 = (math.sin(f - phi) * kap - f2) / (kap - m.delta0)
        # abs 2e-3: the ~1e-10 arc-length table error in s (hence e1) passes through the |·|^(1/3)
        # terms of (9) and (20) (1e-10^(1/3) ~ 5e-4)
        assert sdd == pytest.approx(phi1 + phi2 * eta4**2, abs=2e-3)
        assert ax * -tz + az * tx == pytest.approx(kap * eta4**2, abs=2e-3)  # centripetal: d̈ = 0
        assert u2 == pytest.approx(f2 * eta4**2 + f1 * sdd, abs=2e-3)  # μ = 1: θ̈ = u2


def test_continuous_time_solve_ivp_circle():
    """Controller (23) on Consolini (1) integrated by scipy (no sampling): finite-time convergence."""
    from scipy.integrate import solve_ivp

    ctl = ConsoliniController(ConsoliniConfig(path="circle"))
    st = manifold_start_state(ctl.manifold, offset=START_OFFSET, energy_margin=ENERGY_MARGIN)
    x0 = [st["x"], st["vx"], st["z"], st["vz"], pitch_to_pvtol_roll(st["theta"]), st["q"]]

    def rhs(t, x):
        u1, u2 = ctl.hauser_inputs(*x, warm_start=False)
        return [x[1], -u1 * math.sin(x[4]) + u2 * math.cos(x[4]), x[3],
                -1.0 + u1 * math.cos(x[4]) + u2 * math.sin(x[4]), x[5], u2]

    sol = solve_ivp(rhs, (0.0, 6.0), x0, rtol=1e-6, atol=1e-9, t_eval=np.linspace(3.0, 6.0, 61))
    assert sol.status == 0
    for x in sol.y.T:
        ctl.hauser_inputs(*x, warm_start=False)
        d = ctl.diagnostics
        assert abs(d.xi[0]) < 1e-5 and abs(d.e[0]) < 1e-5  # on Γ2* after the transient
        assert d.eta[3] > 0.5  # traversing counter-clockwise


# --- flown in the environment -----------------------------------------------------------------

DURATION = {"circle": 12.0, "spline": 20.0, "cassini": 30.0}
# max |distance| after the transient: 2-3x the values measured with the RK4 default physics
# (2.6e-4, 3.0e-3, 2.3e-3; with semi-implicit Euler at 2 ms they were 2.4e-3, 8.8e-3, 1.2e-2)
DISTANCE_BOUND = {"circle": 6e-4, "spline": 7e-3, "cassini": 6e-3}
TRANSIENT = 4.0


def _fly(name):
    run = fly_env(name, DURATION[name], START_OFFSET, ENERGY_MARGIN, k1=1.0, k2=1.0, control_dt=CONTROL_DT)
    return run, run["terminated"], run["controller"]


@pytest.fixture(scope="module", params=PATH_NAMES)
def flight(request):
    return request.param, *_fly(request.param)


def test_flight_converges_and_stays_on_path(flight):
    name, r, terminated, _ctl = flight
    t, d = r["t"], r["d"]
    assert not terminated
    assert t[-1] == pytest.approx(DURATION[name], abs=2 * CONTROL_DT)
    assert abs(d[0]) == pytest.approx(abs(START_OFFSET), abs=1e-6)
    assert np.max(np.abs(d[t > TRANSIENT])) < DISTANCE_BOUND[name]
    # the controller's own projection agrees with the env's (same path, same origin)
    np.testing.assert_allclose(r["own_d"], r["d"], atol=1e-9)


def test_flight_traverses_whole_curve(flight):
    name, r, _, _ctl = flight
    t, progress, speed = r["t"], r["progress"], r["speed"]
    wraps = np.flatnonzero((progress[:-1] > 0.9) & (progress[1:] < 0.1))
    assert len(wraps) >= 1
    assert not np.any((progress[:-1] < 0.1) & (progress[1:] > 0.9))  # never wraps backwards
    late = t > TRANSIENT
    assert np.min(speed[late]) > 0.0  # η4 bounded away from zero (Corollary 3.14)
    laps = np.sum(((np.diff(progress) + 0.5) % 1.0) - 0.5)
    assert laps > {"circle": 3.0, "spline": 2.0, "cassini": 1.5}[name]


def test_flight_roll_bounded_zero_mean_no_full_rotation(flight):
    _name, r, _, ctl = flight
    t, progress, roll = r["t"], r["progress"], r["roll"]
    s = np.linspace(0, ctl.path.length, 2000, endpoint=False)
    f_max = float(np.max(np.abs(ctl.manifold.f(s))))  # max |roll| on Γ2*
    assert np.max(np.abs(roll)) < f_max + 0.05  # G4: bounded by the virtual constraint
    unwrapped = np.unwrap(roll)
    assert np.max(unwrapped) - np.min(unwrapped) < 2 * math.pi  # no full rotation
    assert np.max(np.abs(unwrapped)) < math.pi
    # time average over whole laps after the transient (between the first and last wrap)
    wraps = np.flatnonzero((progress[:-1] > 0.9) & (progress[1:] < 0.1) & (t[:-1] > TRANSIENT))
    assert len(wraps) >= 2, "need two full laps after the transient"
    a, b = wraps[0] + 1, wraps[-1] + 1
    mean_roll = np.trapezoid(roll[a:b], t[a:b]) / (t[b - 1] - t[a])
    assert abs(mean_roll) < 0.02 * f_max  # zero mean to 2 % of the roll amplitude


def test_flight_inputs_within_wide_bounds(flight):
    _name, r, _, _ctl = flight
    assert not np.any(r["clipped"])  # never clipped with the wide bounds
    thrust, torque = r["thrust"], r["torque"]
    # ... and far outside the preset's (thrust in [0, 4], |torque| <= 4) on every path
    assert np.max(np.abs(torque)) > 4.0 and (np.min(thrust) < 0.0 or np.max(thrust) > 4.0)


def test_refuses_a_slow_control_period():
    env = gym.make("TailSitter/PathFollowing-v0", path="circle")  # default control_dt = 0.02
    with pytest.raises(ValueError, match="control period <= 0.002"):
        ConsoliniController.from_env(env)


@pytest.mark.parametrize("start", ["paper", None])
def test_task_starts_are_traversed_from_a_seeded_reset(start):
    """The PathFollowing task's paper start (on the roll-dynamics manifold, 3-7 cm outside the
    circle) and its default (up to 0.15 outside or 0.05 inside, ±0.1 rad of heading), which the
    benchmark flies: the controller completes a lap and stays on the path."""
    kwargs = {} if start is None else {"start": start}
    env = gym.make("TailSitter/PathFollowing-v0", path="circle", control_dt=0.002, duration=9.0, **kwargs)
    ctl = ConsoliniController.from_env(env)
    obs, info = env.reset(seed=5)
    first, distances = True, []
    while True:
        action, _ = ctl.predict(obs, episode_start=first)
        first = False
        obs, _, terminated, truncated, info = env.step(action)
        distances.append(abs(info["tracking_error"]))
        if terminated or truncated:
            break
    assert not terminated and info["is_success"]
    assert env.unwrapped.episode["laps"] > 1.0
    assert max(distances[len(distances) // 2:]) < 0.01
