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

from tailsitter.controllers.casau import MODES, CasauController
from tailsitter.controllers.casau_model import NominalModel, world_to_casau_state
from tailsitter.controllers.lqr import level_trim
from tailsitter.envs.physics.airframes import CASAU, Airframe
from tailsitter.scripts import figures

PAPER_LEVEL_TRIM = {"u": 13.4, "w": 2.4, "theta_deg": 10.0}
"""Casau VII-A level equilibrium (u ≈ 13.4 m/s, w ≈ 2.4 m/s, θ ≈ 10°)."""

TORQUE_MAX = CASAU.torque_max
"""Elevator-moment bound of the runs [N·m]: the ``casau`` preset's 4 N·m (ours: the paper assumes
full authority). Measured margins (RK4 5 ms, 20 ms control, Casau's sensor noise, seed 0):
with 2 N·m run 1 locks into a tail-first dive (the stabiliser's passive moment at > 15 m/s
exceeds 2 N·m) and leaves the 40 m/s envelope, the unbounded law peaks at 3.16 N·m; run 2's
gust 1 s into the transition peaks at 2.26 N·m, but with the gust 2, 2.5, 3 or 4 s in the recovery
leaves the envelope at 4 N·m: 3 s in (recovery from 11.2 m/s, the stabiliser's nose-down moment
up to 6.1 N·m) it fails at 4.25 N·m and works from 4.5 N·m, its dive then peaking at 39.0 m/s
of the 40 allowed (37.8 at 5 N·m, 36.0 at 8, 35.9 at 16); 2 s in works at 4.5 N·m, 4 s in at
5 N·m. With the X -> R guard off, the transition law alone rides out the 2 and 3 s gusts at
4 N·m (‖ξ - ξ*‖ up to 7.6 and 11.9) and reaches level flight."""

GUST_DELAY = 1.0
"""Gust start after the transition starts [s] (our choice; the paper says 'during the transition').

Margin of the X -> R guard (measured as above, with the guard off): the 10 m/s gust pushes
‖ξ - ξ*‖ to 2.35 against ε = 2 (0.71 without the gust); the peak grows about 0.31 per m/s of
gust and crosses ε near 9 m/s (2.01 at 9 m/s, 1.70 at 8 m/s). A gust 0.5 s in, while the nose is
still up, gives 0.77 and no recovery."""


@dataclass(frozen=True)
class RunSpec:
    """One scenario: env id, initial state, duration [s], gust start [s] or None, gust amplitude [m/s] (upwards)."""

    name: str
    env_id: str
    initial_state: dict
    duration: float
    gust_start: float | None = None
    gust_amplitude: float = 10.0


def casau_airframe(torque_max: float = TORQUE_MAX) -> Airframe:
    """The ``casau`` preset with the elevator-moment bound ``torque_max`` [N·m] (the plant's, which
    the controller reads: ``CasauController.torque_bound``)."""
    if not (math.isfinite(torque_max) and torque_max > 0):
        raise ValueError(f"torque_max must be a positive number of N·m, got {torque_max}")
    return CASAU if torque_max == CASAU.torque_max else CASAU.with_changes(torque_max=torque_max)


def run_specs(hover_dwell: float = 2.0, altitude: float = 100.0, duration: float = 45.0,
              gust_delay: float = GUST_DELAY, gust_amplitude: float = 10.0) -> dict[int, RunSpec]:
    """Runs 1 and 2 at ``altitude`` [m] for ``duration`` [s]. In run 2 the transition starts after
    ``hover_dwell`` [s] of settled hover and the gust of ``gust_amplitude`` [m/s] ``gust_delay`` [s] later."""
    hover = {"x": 0.0, "z": altitude, "theta": math.pi / 2, "vx": 0.0, "vz": 0.0, "q": 0.0}
    upside_down = {**hover, "theta": -3 * math.pi / 4}
    return {
        1: RunSpec("run 1: recovery from θ0 = -3π/4", "TailSitter/Recovery-v0", upside_down, duration),
        2: RunSpec("run 2: gust during the transition", "TailSitter/Transition-v0", hover, duration,
                   gust_start=hover_dwell + 0.02 + gust_delay, gust_amplitude=gust_amplitude),
    }


def run(spec: RunSpec, seed: int = 0, torque_max: float = TORQUE_MAX, sensor_noise="casau", **overrides) -> dict:
    """Fly one run with :class:`CasauController`; returns arrays by name plus the mode history.

    Args:
        spec: the scenario; seed: the env's seed (sensor noise); torque_max: the airframe's
            elevator-moment bound [N·m]; sensor_noise: the env's ``sensor_noise``.
        overrides: :class:`~tailsitter.controllers.casau.CasauConfig` fields (e.g. ``guards``).
    """
    import gymnasium as gym

    import tailsitter  # noqa: F401  (registers the ids)
    from tailsitter.envs.wind import OneCosineGust

    wind = None
    if spec.gust_start is not None:
        wind = OneCosineGust(amplitude=spec.gust_amplitude, direction=(0.0, 1.0), start=spec.gust_start, duration=1.0)
    kwargs = {"altitude": spec.initial_state["z"], "duration": spec.duration}
    env = gym.make(spec.env_id, airframe=casau_airframe(torque_max), sensor_noise=sensor_noise, wind=wind, **kwargs)
    try:
        # both runs end in level flight, holding the altitude where it was entered (the paper's
        # regulators; the Transition task's altitude loop, ours, is off in these reproductions)
        policy = CasauController.from_env(env, **{"target": "level", "altitude_error_limit": None, **overrides})
        obs, info = env.reset(seed=seed, options={"state": spec.initial_state})
        rows, modes, refs, errors = [], [], [], []
        start = True
        while True:
            s = env.unwrapped.state
            in_transition = policy.mode == "transition" and not start  # the guard is checked in this step
            action, _ = policy.predict(obs, episode_start=start)
            start = False
            xi = world_to_casau_state(s["x"], s["z"], s["theta"], s["vx"], s["vz"], s["q"])
            ref = policy.current_reference()
            refs.append(ref if ref is not None else (np.nan,) * 4)
            obs, _, terminated, truncated, info = env.step(action)
            rows.append((info["time"] - env.unwrapped.dt, s["x"], s["z"], xi[0], xi[1], s["q"], s["theta"],
                         info["thrust"], info["torque"], info["wind"][1]))
            modes.append(policy.mode)
            errors.append(policy.last_tracking_error if in_transition else np.nan)
            if terminated or truncated:
                break
        data = np.array(rows)
        names = ("t", "x", "z", "u", "w", "q", "theta", "thrust", "torque", "wind_z")
        out = {n: data[:, i] for i, n in enumerate(names)}
        out["mode"] = np.array(modes)
        out["reference"] = np.array(refs, dtype=float)
        out["tracking_error"] = np.array(errors)  # ‖ξ - ξ*(t)‖ (SI) the X -> R guard saw, NaN outside transition
        out["crashed"] = bool(info["crashed"])
        out["out_of_envelope"] = bool(info["out_of_envelope"])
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
    plt = figures.pyplot()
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
    figures.save(fig, path)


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

    cli.add_version(parser)
    parser.add_argument("--out", type=Path, default=Path("out/casau"), help="output folder for the PNGs")
    parser.add_argument("--seed", type=cli.non_negative_int, default=0, help="env seed (sensor noise)")
    parser.add_argument("--duration", type=cli.positive_float, default=45.0, help="length of each run [s]")
    parser.add_argument("--torque-max", type=cli.positive_float, default=TORQUE_MAX, help="elevator moment bound [N·m]")
    parser.add_argument("--runs", type=int, nargs="+", default=[1, 2], choices=[1, 2], help="which of Casau's runs")
    parser.add_argument("--gust-delay", type=cli.non_negative_float, default=GUST_DELAY,
                        help="run 2: gust start after the transition starts [s]")
    return parser


def main(argv=None) -> int:
    from tailsitter.scripts import cli

    parser = build_parser()
    args = cli.parse_args_with_out_dir(parser, argv)
    for line in trim_table():
        print(line)
    paper_sequences = {
        1: ["recovery", "hover", "transition", "level"],
        2: ["hover", "transition", "recovery", "hover", "transition", "level"],
    }
    specs = run_specs(duration=args.duration, gust_delay=args.gust_delay)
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
        print(f"  max |τ| = {np.max(np.abs(result['torque'])):.2f} N·m (bound {args.torque_max:g}), "
              f"max T = {np.max(result['thrust']):.1f} N, left the envelope: {result['out_of_envelope']}")
        if np.any(np.isfinite(result["tracking_error"])):
            print(f"  max ‖ξ - ξ*‖ in transition: {np.nanmax(result['tracking_error']):.3f} (ε = 2; recovery above)")
        print(f"  wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
