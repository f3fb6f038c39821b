"""Reproduce Casau et al.'s two simulation runs (Section VII-C, Figs. 13 and 14) in the MuJoCo env.

Run 1: ``TailSitter/Recovery-v0``, start at θ0 = -3π/4 at rest, sensor noise of Section VII-A;
the automaton should go recovery -> hover -> transition -> level.
Run 2: ``TailSitter/Transition-v0`` from hover; a 10 m/s one-cosine gust, upwards (NED -z), 1 s
long, hits 1 s after the transition starts; the automaton should fall back to recovery, then
hover, and retry the transition to level.

Usage: ``python -m tailsitter.scripts.reproduce_casau --out out/casau/`` (PNGs + a printed table).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tailsitter.controllers.casau import CasauController, MODES
from tailsitter.controllers.casau_model import NominalModel, world_to_casau_state
from tailsitter.controllers.lqr import level_trim
from tailsitter.envs.physics.airframes import CASAU, Airframe

PAPER_LEVEL_TRIM = {"u": 13.4, "w": 2.4, "theta_deg": 10.0}
"""Casau VII-A level equilibrium (u ≈ 13.4 m/s, w ≈ 2.4 m/s, θ ≈ 10°)."""

TORQUE_MAX = 4.0
"""Elevator moment bound [N·m] the runs need: with the preset's 2 N·m, run 1 locks into a
tail-first dive (the stabiliser's passive moment at > 15 m/s exceeds 2 N·m) and leaves the
40 m/s envelope; the unbounded law peaks at about 3.3 N·m."""

GUST_DELAY = 1.0
"""Gust start after the transition starts [s] (our choice; the paper says 'during the transition')."""


@dataclass(frozen=True)
class RunSpec:
    """One scenario: env id, initial state, duration [s], gust start [s] or None."""

    name: str
    env_id: str
    initial_state: dict
    duration: float
    gust_start: float | None = None


def casau_airframe(torque_max: float = TORQUE_MAX) -> Airframe:
    """The ``casau`` preset with the elevator-moment bound the runs need."""
    return CASAU.with_changes(torque_max=max(CASAU.torque_max, torque_max))


def run_specs(hover_dwell: float = 2.0, altitude: float = 100.0, duration: float = 45.0) -> dict[int, RunSpec]:
    """Runs 1 and 2. In run 2 the transition starts after ``hover_dwell`` [s] of settled hover."""
    hover = {"x": 0.0, "z": altitude, "theta": math.pi / 2, "vx": 0.0, "vz": 0.0, "q": 0.0}
    upside_down = {**hover, "theta": -3 * math.pi / 4}
    return {
        1: RunSpec("run 1: recovery from θ0 = -3π/4", "TailSitter/Recovery-v0", upside_down, duration),
        2: RunSpec("run 2: gust during the transition", "TailSitter/Transition-v0", hover, duration,
                   gust_start=hover_dwell + 0.02 + GUST_DELAY),
    }


def run(spec: RunSpec, seed: int = 0, torque_max: float = TORQUE_MAX, sensor_noise="casau") -> dict:
    """Fly one run with :class:`CasauController`; returns arrays by name plus the mode history."""
    import gymnasium as gym

    import tailsitter  # noqa: F401  (registers the ids)
    from tailsitter.envs.wind import OneCosineGust

    wind = None
    if spec.gust_start is not None:
        wind = OneCosineGust(amplitude=10.0, direction=(0.0, 1.0), start=spec.gust_start, duration=1.0)
    kwargs = {"altitude": spec.initial_state["z"], "duration": spec.duration}
    env = gym.make(spec.env_id, airframe=casau_airframe(torque_max), sensor_noise=sensor_noise, wind=wind, **kwargs)
    try:
        policy = CasauController.from_env(env, target="level")  # both runs end in level flight
        obs, info = env.reset(seed=seed, options={"state": spec.initial_state})
        rows, modes, refs = [], [], []
        start = True
        while True:
            s = env.unwrapped.state
            action, _ = policy.predict(obs, episode_start=start)
            start = False
            xi = world_to_casau_state(s["x"], s["z"], s["theta"], s["vx"], s["vz"], s["q"])
            ref = policy.current_reference()
            refs.append(ref if ref is not None else (np.nan,) * 4)
            obs, _, terminated, truncated, info = env.step(action)
            rows.append((info["time"] - env.unwrapped.dt, s["x"], s["z"], xi[0], xi[1], s["q"], s["theta"],
                         info["thrust"], info["torque"], info["wind"][1]))
            modes.append(policy.mode)
            if terminated or truncated:
                break
        data = np.array(rows)
        names = ("t", "x", "z", "u", "w", "q", "theta", "thrust", "torque", "wind_z")
        out = {n: data[:, i] for i, n in enumerate(names)}
        out["mode"] = np.array(modes)
        out["reference"] = np.array(refs, dtype=float)
        out["mode_history"] = list(policy.mode_history)
        out["terminated"] = bool(terminated)
        out["level_trim"] = policy.level_trim
        out["final_state"] = dict(env.unwrapped.state)
        return out
    finally:
        env.close()


def mode_sequence(history) -> list[str]:
    return [m for _, m in history]


def time_to_level(history) -> float | None:
    """Time [s] of the last switch to level, or None."""
    times = [t for t, m in history if m == "level"]
    return times[-1] if times else None


def plot_run(result: dict, title: str, path: Path) -> None:
    """Figs. 13/14-style panel: u, w, θ, q, inputs, mode vs time, and the x–z trajectory."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    t = result["t"]
    ref = result["reference"]
    trim = result["level_trim"]
    fig, axes = plt.subplots(4, 2, figsize=(12, 11))
    # θ continuous in time, on the branch where the final value lies in [-180°, 180°)
    theta = np.unwrap(result["theta"])
    theta = theta + (((theta[-1] + math.pi) % (2 * math.pi) - math.pi) - theta[-1])
    panels = [
        (axes[0, 0], result["u"], ref[:, 0], trim.u, "u [m/s]"),
        (axes[0, 1], result["w"], ref[:, 1], trim.w, "w [m/s]"),
        (axes[1, 0], np.degrees(theta), np.degrees(ref[:, 3]), math.degrees(trim.theta), "θ [deg]"),
        (axes[1, 1], np.degrees(result["q"]), np.degrees(ref[:, 2]), 0.0, "q [deg/s]"),
    ]
    for ax, y, yr, y_trim, label in panels:
        ax.plot(t, y, lw=1.0, label="simulated")
        ax.plot(t, yr, "--", lw=1.0, label="transition reference")
        ax.axhline(y_trim, color="0.6", lw=0.8, ls=":", label="level trim")
        ax.set_ylabel(label)
    axes[1, 0].yaxis.set_major_locator(matplotlib.ticker.MultipleLocator(45))
    axes[0, 0].legend(fontsize=7)
    axes[2, 0].plot(t, result["thrust"], lw=1.0)
    axes[2, 0].set_ylabel("thrust T [N]")
    axes[2, 1].plot(t, result["torque"], lw=1.0)
    axes[2, 1].set_ylabel("elevator moment τ [N·m]")
    ax = axes[3, 0]
    level = {m: i for i, m in enumerate(("recovery", "hover", "transition", "level"))}
    ax.step(t, [level[m] for m in result["mode"]], where="post")
    ax.set_yticks(range(4), list(level))
    ax.set_ylabel("mode")
    if np.any(result["wind_z"] != 0):
        ax2 = ax.twinx()
        ax2.plot(t, result["wind_z"], color="tab:red", lw=0.8)
        ax2.set_ylabel("gust (up) [m/s]", color="tab:red")
    for a in axes[:3].ravel().tolist() + [axes[3, 0]]:
        a.set_xlabel("t [s]")
        a.grid(alpha=0.3)
    ax = axes[3, 1]
    colours = {"recovery": "tab:red", "hover": "tab:blue", "transition": "tab:orange", "level": "tab:green"}
    for m in MODES:
        mask = result["mode"] == m
        if np.any(mask):
            ax.scatter(result["x"][mask], result["z"][mask], s=2, color=colours[m], label=m)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=7, markerscale=4)
    ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def trim_table() -> list[str]:
    """Level trim at θ = 10°: the paper, our casau model, and the wing alone."""
    model = NominalModel(CASAU)
    ours = level_trim(model, theta=math.radians(10.0))
    wing_only = level_trim(
        NominalModel(CASAU.with_changes(surfaces=CASAU.surfaces[:1], propeller_disk_area=None)), theta=math.radians(10.0)
    )
    p = PAPER_LEVEL_TRIM
    return [
        "level trim at θ = 10°            u [m/s]  w [m/s]  T [N]   τ [N·m]",
        f"  paper (VII-A)                   {p['u']:6.2f}   {p['w']:6.2f}      -        -",
        f"  our casau (wing + stabiliser)   {ours.u:6.2f}   {ours.w:6.2f}   {ours.thrust:5.2f}   {ours.torque:6.3f}",
        f"  wing only (Beard-McLain)        {wing_only.u:6.2f}   {wing_only.w:6.2f}   {wing_only.thrust:5.2f}   {wing_only.torque:6.3f}",
    ]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (every option with its meaning and default)."""
    from tailsitter.scripts import cli

    parser = argparse.ArgumentParser(prog="python -m tailsitter.scripts.reproduce_casau",
                                     description=__doc__.splitlines()[0], formatter_class=cli.HelpFormatter)
    parser.add_argument("--out", type=Path, default=Path("out/casau"), help="output folder for the PNGs")
    parser.add_argument("--seed", type=cli.non_negative_int, default=0, help="env seed (sensor noise)")
    parser.add_argument("--duration", type=cli.positive_float, default=45.0, help="length of each run [s]")
    parser.add_argument("--torque-max", type=cli.positive_float, default=TORQUE_MAX, help="elevator moment bound [N·m]")
    parser.add_argument("--runs", type=int, nargs="+", default=[1, 2], choices=[1, 2], help="which of Casau's runs")
    return parser


def main(argv=None) -> int:
    from tailsitter.scripts import cli

    parser = build_parser()
    args = parser.parse_args(argv)
    problem = cli.output_dir_problem(args.out, True, "--out")
    if problem:
        parser.error(problem)
    args.out.mkdir(parents=True, exist_ok=True)
    for line in trim_table():
        print(line)
    paper_sequences = {
        1: ["recovery", "hover", "transition", "level"],
        2: ["hover", "transition", "recovery", "hover", "transition", "level"],
    }
    specs = run_specs(duration=args.duration)
    for k in args.runs:
        result = run(specs[k], seed=args.seed, torque_max=args.torque_max)
        path = args.out / f"casau_run{k}.png"
        plot_run(result, f"Casau et al., {specs[k].name} (ours, MuJoCo)", path)
        seq = mode_sequence(result["mode_history"])
        fs = result["final_state"]
        print(f"\n{specs[k].name}")
        print(f"  paper mode sequence: {' -> '.join(paper_sequences[k])}")
        print(f"  our mode sequence:   {' -> '.join(seq)}")
        print("  switch times [s]:    " + ", ".join(f"{m} {t:.2f}" for t, m in result["mode_history"]))
        tl = time_to_level(result["mode_history"])
        print(f"  time to level [s]:   {'never' if tl is None else f'{tl:.2f}'} (paper: not stated)")
        print(f"  final: vx = {fs['vx']:.2f} m/s, vz = {fs['vz']:.2f} m/s, θ = {math.degrees(fs['theta']):.2f}°, "
              f"terminated early: {result['terminated']}")
        print(f"  max |τ| = {np.max(np.abs(result['torque'])):.2f} N·m, max T = {np.max(result['thrust']):.1f} N")
        print(f"  wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
