"""Reproduce Consolini et al. Section 5 (Figs. 3-7 style): path following for the PVTOL.

For the unit circle, the periodic cubic spline (Section 5.1) and the Cassini oval (Section 5.2),
flies controller (23) in ``TailSitter/PathFollowing-v0`` (``pvtol`` airframe, MuJoCo) and, as an
independent check, integrates Consolini (1) in continuous time with scipy's ``solve_ivp``.
Writes PNGs (path + trajectory + the configuration on the roll-dynamics manifold, roll angle,
distance to the path, inputs, the (η3, η4) phase portrait with the separatrix, the curvature
against bound (3)) and prints the paper's reported figures beside ours::

    python -m tailsitter.scripts.reproduce_consolini --out out/consolini/

Start (the paper gives none): the lowest point of the symmetry axis, ``--offset`` (default
-0.05, i.e. 5 cm outside the path), roll on the virtual constraint, energy 10 % above the
separatrix. Departures forced by the design's inputs: control period 0.002 (not 0.02) and the
pvtol bounds widened to thrust in [-40, 120] (reversible) and |torque| <= 120.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from tailsitter.scripts import figures

PAPER = {
    "spline_length": 22.06,
    "spline_max_curvature_below": 0.75,
    "cassini_length": 21.518,
    "cassini_theta0": 16.1385,
}
"""Numbers reported in Consolini Section 5."""

DURATION = {"circle": 12.0, "spline": 20.0, "cassini": 30.0}
CONTROL_DT = 0.002
TRANSIENT = 4.0


def fly_env(name: str, duration: float, offset: float, margin: float, k1: float, k2: float,
            control_dt: float = CONTROL_DT) -> dict:
    """One episode in the env from the roll-dynamics manifold ``offset`` off the path; arrays of the
    observation times ``t``, ``x``, ``z`` (from the path's origin), the env's ``d`` (distance to the
    path), ``progress``, ``speed``, ``roll`` (wrapped), the actions ``thrust``, ``torque``, the
    ``clipped`` flags and the controller's own distance ``own_d`` (its projection, ξ₁)."""
    import gymnasium as gym

    import tailsitter  # noqa: F401
    from tailsitter.controllers.consolini import ConsoliniController, manifold_start_state

    env = gym.make("TailSitter/PathFollowing-v0", airframe="pvtol", path=name,
                   control_dt=control_dt, duration=duration)
    ctl = ConsoliniController.from_env(env, k1=k1, k2=k2)
    st = manifold_start_state(ctl.manifold, offset=offset, energy_margin=margin, origin=ctl.config.origin)
    obs, _ = env.reset(seed=0, options={"state": st})
    lay = env.unwrapped.observation_layout
    rows, first = [], True
    while True:
        action, _ = ctl.predict(obs, episode_start=np.array([first]))
        first = False
        o = lay.decode(obs)
        row = (o["x"] - ctl.config.origin[0], o["z"] - ctl.config.origin[1], o["path_distance"], o["path_progress"],
               o["path_speed"], o["theta"] - math.pi / 2, action[0], action[1])
        own_d = ctl.diagnostics.xi[0]
        obs, _, term, trunc, info = env.step(action)
        rows.append((info["time"] - control_dt, *row, info["action_clipped"], own_d))
        if term or trunc:
            break
    env.close()
    r = np.array(rows, dtype=float)
    keys = ("t", "x", "z", "d", "progress", "speed", "roll", "thrust", "torque", "clipped", "own_d")
    out = {k: r[:, i] for i, k in enumerate(keys)}
    out["roll"] = (out["roll"] + math.pi) % (2 * math.pi) - math.pi
    out["terminated"] = bool(term)
    out["controller"] = ctl
    return out


def integrate_ivp(name: str, duration: float, offset: float, margin: float, k1: float, k2: float) -> dict:
    """Consolini (1) with controller (23) in continuous time (scipy RK45)."""
    from scipy.integrate import solve_ivp

    from tailsitter.controllers.consolini import ConsoliniConfig, ConsoliniController, manifold_start_state
    from tailsitter.envs.frames import pitch_to_pvtol_roll

    ctl = ConsoliniController(ConsoliniConfig.from_airframe("pvtol", path=name, k1=k1, k2=k2))
    st = manifold_start_state(ctl.manifold, offset=offset, energy_margin=margin)
    x0 = [st["x"], st["vx"], st["z"], st["vz"], pitch_to_pvtol_roll(st["theta"]), st["q"]]
    eps, mu, g = ctl.config.eps, ctl.config.mu, ctl.config.gravity

    def rhs(t, x):
        u1, u2 = ctl.hauser_inputs(*x, warm_start=False)
        return [x[1], -u1 * math.sin(x[4]) + eps * u2 * math.cos(x[4]), x[3],
                -g + u1 * math.cos(x[4]) + eps * u2 * math.sin(x[4]), x[5], mu * u2]

    t_eval = np.arange(0.0, duration, 0.01)
    sol = solve_ivp(rhs, (0.0, duration), x0, rtol=1e-6, atol=1e-9, t_eval=t_eval)
    d = np.empty(len(sol.t))
    for i, x in enumerate(sol.y.T):
        ctl.hauser_inputs(*x, warm_start=False)
        d[i] = ctl.diagnostics.xi[0]
    return {"t": sol.t, "x": sol.y[0], "z": sol.y[2], "d": d, "roll": sol.y[4], "status": sol.status}


def summarise(run: dict) -> dict:
    t, p = run["t"], run["progress"]
    late = t > TRANSIENT
    wraps = np.flatnonzero((p[:-1] > 0.9) & (p[1:] < 0.1) & (t[:-1] > TRANSIENT))
    mean_roll = float("nan")
    if len(wraps) >= 2:
        a, b = wraps[0] + 1, wraps[-1] + 1
        mean_roll = float(np.trapezoid(run["roll"][a:b], t[a:b]) / (t[b - 1] - t[a]))
    return {
        "laps": float(np.sum(((np.diff(p) + 0.5) % 1.0) - 0.5)),
        "max_d_late": float(np.max(np.abs(run["d"][late]))),
        "roll_min": float(run["roll"].min()), "roll_max": float(run["roll"].max()), "roll_mean": mean_roll,
        "thrust": (float(run["thrust"].min()), float(run["thrust"].max())),
        "torque_abs": float(np.max(np.abs(run["torque"]))),
        "speed": (float(run["speed"][late].min()), float(run["speed"][late].max())),
        "clipped": float(np.mean(run["clipped"])),
    }


def _draw_aircraft(ax, x, z, roll, size, color="k"):
    """PVTOL glyph: wing along (cos x5, sin x5), thrust arrow along (-sin x5, cos x5)."""
    c, s = math.cos(roll), math.sin(roll)
    ax.plot([x - size * c, x + size * c], [z - size * s, z + size * s], color=color, lw=2)
    ax.arrow(x, z, -0.6 * size * s, 0.6 * size * c, head_width=0.15 * size, color=color, lw=1)


def plot_path(name: str, run: dict, ivp: dict | None, out: Path) -> Path:
    plt = figures.pyplot()

    ctl = run["controller"]
    path, m = ctl.path, ctl.manifold
    s = np.linspace(0, path.length, 800)
    pts = path.point(s)
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.5))
    ax = axes[0]
    ax.plot(pts[:, 0], pts[:, 1], "k--", lw=1, label="path")
    ax.plot(run["x"], run["z"], "C0", lw=1, label="env (MuJoCo)")
    if ivp is not None:
        ax.plot(ivp["x"], ivp["z"], "C3:", lw=1, label="solve_ivp of (1)")
    size = 0.08 * path.length / (2 * math.pi)
    for sk in np.linspace(0, path.length, 13)[:-1]:
        x, z = path.point(sk)
        _draw_aircraft(ax, x, z, float(m.f(sk)[0]), size)
    ax.axvline(path.symmetry_axis_x, color="0.8", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x1 (horizontal)")
    ax.set_ylabel("x3 (up)")
    ax.set_title(f"{name}: trajectory and configuration on Γ2* (roll = f(η3))")
    ax.legend(loc="best", fontsize=8)
    # phase portrait (η3, η4) on Γ2*, Fig. 4 style
    ax = axes[1]
    S = np.linspace(0, path.length, 400)
    V, M = m.V(S), m.M(S)
    span = m.H_max - m.H_min
    for H in m.H_min + span * np.array([0.1, 0.3, 0.5, 0.7, 0.9, 1.0, 1.1, 1.3, 1.6]):
        e4 = np.sqrt(np.maximum(2 * (H - V) / M, 0.0))
        e4[H < V] = np.nan
        style = dict(color="k", lw=2, ls="--") if abs(H - m.H_max) < 1e-12 else dict(color="0.6", lw=0.8)
        ax.plot(S, e4, **style)
        ax.plot(S, -e4, **style)
    late = run["t"] > TRANSIENT
    ax.plot(run["progress"][late] * path.length, run["speed"][late], "C0.", ms=1, label="env, t > 4")
    ax.set_xlabel("η3 = s (arc length)")
    ax.set_ylabel("η4 = ds/dt")
    ax.set_title("phase portrait on Γ2*, separatrix H = H̄ dashed")
    ax.legend(fontsize=8)
    return figures.save(fig, out / f"{name}_path.png")


def plot_time(name: str, run: dict, ivp: dict | None, out: Path) -> Path:
    plt = figures.pyplot()

    t = run["t"]
    fig, axes = plt.subplots(4, 1, figsize=(10, 10), sharex=True)
    axes[0].plot(t, run["roll"], "C0", label="env")
    if ivp is not None:
        axes[0].plot(ivp["t"], ivp["roll"], "C3:", label="solve_ivp")
    axes[0].axhline(0, color="0.7", lw=0.8)
    axes[0].set_ylabel("roll x5 = θ - π/2 [rad]")
    axes[0].legend(fontsize=8)
    axes[1].semilogy(t, np.maximum(np.abs(run["d"]), 1e-12), "C0", label="env")
    if ivp is not None:
        axes[1].semilogy(ivp["t"], np.maximum(np.abs(ivp["d"]), 1e-12), "C3:", label="solve_ivp")
    axes[1].set_ylabel("|distance to path|")
    axes[1].legend(fontsize=8)
    axes[2].plot(t, run["thrust"], "C1", label="thrust u1 m")
    axes[2].plot(t, run["torque"], "C2", label="torque u2")
    for v in (0.0, 4.0, -4.0):
        axes[2].axhline(v, color="0.6", lw=0.8, ls=":")
    axes[2].set_ylabel("inputs (preset bounds dotted)")
    axes[2].legend(fontsize=8)
    axes[3].plot(t, run["speed"], "C0")
    axes[3].set_ylabel("η4 = ds/dt")
    axes[3].set_xlabel("t (normalised)")
    axes[0].set_title(f"{name}: Consolini (23), control period {CONTROL_DT}")
    return figures.save(fig, out / f"{name}_time.png")


def plot_curvature(out: Path) -> Path:
    plt = figures.pyplot()

    from tailsitter.envs.tasks.path_presets import make_path

    fig, ax = plt.subplots(figsize=(8, 4))
    for i, name in enumerate(("circle", "spline", "cassini")):
        p = make_path(name)
        s = np.linspace(0, p.length, 1000)
        ax.plot(s / p.length, p.curvature(s), f"C{i}", label=f"{name} κ")
        ax.axhline(p.curvature_limit(1.0), color=f"C{i}", ls="--", lw=0.8)
    ax.set_xlabel("s / L")
    ax.set_ylabel("curvature φ'")
    ax.set_title("curvature and bound (3) sqrt((2π/L)² + (μ/ε)²), μ/ε = 1 (dashed); Fig. 6(b) style")
    ax.legend(fontsize=8)
    return figures.save(fig, out / "curvature.png")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (every option with its meaning and default)."""
    from tailsitter.scripts import cli

    parser = argparse.ArgumentParser(prog="python -m tailsitter.scripts.reproduce_consolini",
                                     description=__doc__.splitlines()[0], formatter_class=cli.HelpFormatter)

    cli.add_version(parser)
    parser.add_argument("--out", type=Path, default=Path("out/consolini"), help="folder for the PNGs")
    parser.add_argument("--paths", nargs="+", default=["circle", "spline", "cassini"],
                        choices=["circle", "spline", "cassini"], help="paths to fly")
    parser.add_argument("--offset", type=float, default=-0.05,
                        help="start offset along the normal (left +) [normalised length]")
    parser.add_argument("--margin", type=cli.non_negative_float, default=0.1,
                        help="energy above the separatrix / (H̄ - H_min)")
    parser.add_argument("--k1", type=cli.positive_float, default=1.0, help="gain k₁ of (23)")
    parser.add_argument("--k2", type=cli.positive_float, default=1.0, help="gain k₂ of (23)")
    parser.add_argument("--duration-scale", type=cli.positive_float, default=1.0, help="scales the per-path durations")
    parser.add_argument("--no-ivp", action="store_true", help="skip the solve_ivp integration (slow)")
    return parser


def main(argv: list[str] | None = None) -> int:
    from tailsitter.scripts import cli

    parser = build_parser()
    args = cli.parse_args_with_out_dir(parser, argv)

    from tailsitter.controllers.consolini import RollDynamicsManifold
    from tailsitter.envs.tasks.path_presets import make_path

    sp, ca = make_path("spline"), make_path("cassini")
    print("Consolini Section 5           paper        ours")
    print(f"  spline length L              {PAPER['spline_length']:<12} {sp.length:.4f}")
    print(f"  spline max curvature         < {PAPER['spline_max_curvature_below']:<10} {sp.max_abs_curvature():.4f}")
    print(f"  Cassini length L             {PAPER['cassini_length']:<12} {ca.length:.4f}")
    print(f"  Cassini θ0 = 3L/4            {PAPER['cassini_theta0']:<12} {ca.theta0:.4f}")
    for p in (make_path("circle"), sp, ca):
        m = RollDynamicsManifold(p, 1.0, 1.0)
        print(f"  {p.name:8s} (3) holds: max|κ| = {m.max_curvature:.4f} < δ0 = {m.delta0:.4f};  "
              f"K = {m.K:.4f}, H̄ = {m.H_max:.3f}")
    files = [plot_curvature(args.out)]
    print("\nflights (env, control period %.3f; start %+.2f off, energy margin %.2f)" % (CONTROL_DT, args.offset, args.margin))
    for name in args.paths:
        duration = DURATION[name] * args.duration_scale
        run = fly_env(name, duration, args.offset, args.margin, args.k1, args.k2)
        ivp = None if args.no_ivp else integrate_ivp(name, min(duration, 10.0), args.offset, args.margin,
                                                      args.k1, args.k2)
        s = summarise(run)
        print(f"  {name:8s} laps {s['laps']:.2f} in {duration:.0f}; max|d| after t={TRANSIENT:.0f}: {s['max_d_late']:.1e}; "
              f"roll [{s['roll_min']:.2f}, {s['roll_max']:.2f}] mean over laps {s['roll_mean']:+.4f}; "
              f"ds/dt [{s['speed'][0]:.2f}, {s['speed'][1]:.2f}]; thrust [{s['thrust'][0]:.1f}, {s['thrust'][1]:.1f}], "
              f"|torque| <= {s['torque_abs']:.1f}; clipped {100 * s['clipped']:.0f} %"
              + ("" if run["terminated"] is False else "  TERMINATED"))
        if ivp is not None:
            late = ivp["t"] > TRANSIENT
            print(f"           solve_ivp: max|d| after t={TRANSIENT:.0f}: {np.max(np.abs(ivp['d'][late])):.1e} (status {ivp['status']})")
        files += [plot_path(name, run, ivp, args.out), plot_time(name, run, ivp, args.out)]
    print("\nwrote " + ", ".join(str(f) for f in files))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
