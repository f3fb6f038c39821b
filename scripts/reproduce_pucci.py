"""Reproduce Pucci et al. Section V-A / Fig. 5: hover-to-cruise transition with the controller (34).

Flies ``TailSitter/Transition-v0`` with the ``pucci`` airframe (start vertical at rest, horizontal
ramp of 2 m/s² to 20 m/s), plots the quantities of Fig. 5 in Pucci's convention (degrees) and
prints the paper's reported figures beside ours::

    python -m tailsitter.scripts.reproduce_pucci --out out/pucci/

Two departures from the paper, both stated in :mod:`tailsitter.controllers.pucci`: the pitch-rate
command is followed by an inner rate loop (the paper takes ω as the input; its model-based
feed-forward is bias-corrected so that the loop flies ω and the flight ends at the law's own
equilibrium), and the control period is the controller's 0.004 s
(``PucciController.requirements.control_dt``) with the preset's ±500 N·m of pitch torque, because
the law's ~54 rad/s cruise mode is destabilised by a 0.02 s sample-and-hold and the ~12 rad/s
burst needs more than ±200 N·m.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from tailsitter.scripts import figures

PAPER = {
    "theta_end_deg": -86.0,  # "converges towards -90°"; Fig. 5 ends near -86°
    "alpha_end_deg": 4.0,
    "thrust_to_weight_t0": 0.9,
    "omega_burst": 12.0,  # rad/s, near t ≈ 8 s
    "burst_time": 8.0,
}
"""Numbers read from Pucci Section V / Fig. 5 (and the project's reading notes)."""

DEFAULT_CONTROL_DT = 0.004
"""The controller's control period [s] (``PucciController.requirements.control_dt``, checked by the tests)."""
DEFAULT_TORQUE_MAX: float | None = None  # the preset's ±500 N·m (±300 suffices, ±200 does not)


def fly_section_v(
    control_dt: float = DEFAULT_CONTROL_DT,
    torque_max: float | None = DEFAULT_TORQUE_MAX,
    config=None,
    duration: float | None = None,
) -> dict[str, np.ndarray | bool | float]:
    """Fly the Section V scenario; return time series (SI, Pucci's convention where named ``_p``).

    Args:
        control_dt: control period [s] (the env's physics step is the largest <= 5 ms dividing it: 4 ms at 4 ms).
        torque_max: pitch-torque bound [N·m] replacing the preset's; None keeps the preset's.
        config: :class:`~tailsitter.controllers.pucci.PucciConfig` (default Section V).
        duration: episode length [s] (default: the task's 20 s).
    """
    import gymnasium as gym

    import tailsitter  # noqa: F401  (registers the ids)
    from tailsitter.controllers.pucci import PucciController
    from tailsitter.envs.frames import pitch_to_pucci, world_to_pucci
    from tailsitter.envs.physics.airframes import PUCCI

    airframe = PUCCI if torque_max is None else PUCCI.with_changes(torque_max=torque_max)
    kwargs = {} if duration is None else {"duration": duration}
    # start="paper": the paper's scenario, in calm air (the task's default start is wide, in turbulence)
    env = gym.make("TailSitter/Transition-v0", airframe=airframe, control_dt=control_dt, start="paper", **kwargs)
    ctrl = PucciController.from_env(env, config)
    start = {"x": 0.0, "z": 100.0, "theta": math.pi / 2, "vx": 0.0, "vz": 0.0, "q": 0.0}
    obs, info = env.reset(seed=0, options={"state": start})
    z0 = env.unwrapped.state["z"]
    names = (
        "t", "theta_p", "alpha", "omega_cmd", "q", "thrust", "thrust_cmd", "torque", "F_p_norm", "mu",
        "v_p1", "v_p2", "vref_p1", "vref_p2", "z", "vx", "vz",
    )
    rows = []
    terminated = truncated = False
    episode_start = True
    while not (terminated or truncated):
        t = env.unwrapped.time
        action, _ = ctrl.predict(obs, episode_start=episode_start)
        episode_start = False
        c = ctrl.last
        s = env.unwrapped.state  # the state the action was computed from, at time t
        v_p = world_to_pucci(s["vx"], s["vz"])
        obs, _, terminated, truncated, info = env.step(action)
        rows.append(
            (t, pitch_to_pucci(s["theta"]), c.alpha, c.omega_cmd, s["q"], info["thrust"], c.thrust, info["torque"],
             c.F_p_norm, c.mu_attitude, v_p[0], v_p[1], c.reference_velocity[0], c.reference_velocity[1],
             s["z"], s["vx"], s["vz"])
        )
    env.close()
    data = {n: np.array([r[i] for r in rows]) for i, n in enumerate(names)}
    data.update(
        terminated=bool(terminated), crashed=bool(info["crashed"]), success=bool(info["is_success"]),
        z0=float(z0), weight=airframe.weight, theta_end=float(env.unwrapped.state["theta"]),
        alpha_end=float(info["alpha"]), vx_end=float(env.unwrapped.state["vx"]), vz_end=float(env.unwrapped.state["vz"]),
        z_end=float(env.unwrapped.state["z"]), control_dt=control_dt,
    )
    return data


def summary(d: dict) -> dict[str, float]:
    """The figures the paper reports, measured on a flight from :func:`fly_section_v`."""
    t = d["t"]
    i = int(np.argmax(np.abs(d["omega_cmd"])))
    return {
        "theta_end_deg": math.degrees(d["theta_end"] - math.pi / 2),
        "alpha_end_deg": math.degrees(d["alpha_end"]),
        "thrust_to_weight_t0": float(d["thrust"][0] / d["weight"]),
        "omega_burst": float(abs(d["omega_cmd"][i])),
        "burst_time": float(t[i]),
        "max_thrust_to_weight": float(np.max(d["thrust"]) / d["weight"]),
        "speed_error_end": math.hypot(d["vx_end"] - d["vref_p2"][-1], d["vz_end"] + d["vref_p1"][-1]),
        "altitude_min_change": float(np.min(d["z"]) - d["z0"]),
        "altitude_end_change": float(d["z_end"] - d["z0"]),
    }


def plot_fig5(d: dict, path: Path) -> None:
    """Fig. 5's six panels, Pucci's convention (i0 down, j0 forward; θ_p = 0 thrust up), degrees."""
    plt = figures.pyplot()

    t = d["t"]
    fig, ax = plt.subplots(6, 1, figsize=(8, 13), sharex=True)
    ax[0].plot(t, d["vref_p1"], label=r"$\dot x_{r,1}$ (down)")
    ax[0].plot(t, d["vref_p2"], label=r"$\dot x_{r,2}$ (forward)")
    ax[0].set_ylabel("ref. velocity [m/s]")
    ax[1].plot(t, d["v_p1"] - d["vref_p1"], label=r"$\tilde{\dot x}_1$")
    ax[1].plot(t, d["v_p2"] - d["vref_p2"], label=r"$\tilde{\dot x}_2$")
    ax[1].set_ylabel("velocity error [m/s]")
    at_rest = np.hypot(d["v_p1"], d["v_p2"]) < 1e-9  # α undefined without airspeed
    ax[2].plot(t, np.where(at_rest, np.nan, np.degrees(d["alpha"])))
    ax[2].set_ylabel(r"$\alpha$ [deg]")
    ax[3].plot(t, d["omega_cmd"], label=r"$\omega$ commanded")
    ax[3].plot(t, d["q"], lw=0.8, label=r"$q$ flown")
    ax[3].set_ylabel("ang. velocity [rad/s]")
    ax[4].plot(t, d["thrust"] / d["weight"])
    ax[4].set_ylabel("T / (m g)")
    ax[5].plot(t, np.degrees(d["theta_p"]))
    ax[5].set_ylabel(r"$\theta$ (Pucci) [deg]")
    ax[5].set_xlabel("t [s]")
    for a in ax:
        a.grid(alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(loc="best", fontsize=8)
    fig.suptitle(f"Pucci et al. Fig. 5 scenario in TailSitter/Transition-v0 (control dt {d['control_dt']} s)")
    figures.save(fig, path)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (every option with its meaning and default)."""
    from tailsitter.scripts import cli

    parser = argparse.ArgumentParser(prog="python -m tailsitter.scripts.reproduce_pucci",
                                     description=__doc__.splitlines()[0], formatter_class=cli.HelpFormatter)

    cli.add_version(parser)
    parser.add_argument("--out", type=Path, default=Path("out/pucci"), help="output folder for PNGs")
    parser.add_argument("--control-dt", type=cli.positive_float, default=DEFAULT_CONTROL_DT, help="control period [s]")
    parser.add_argument("--torque-max", type=cli.positive_float, default=DEFAULT_TORQUE_MAX,
                        help="pitch torque bound [N·m] (default: the pucci preset's)")
    parser.add_argument("--altitude-gain", type=cli.non_negative_float, default=0.0,
                        help="outer altitude loop k_z [1/s] (0 = off)")
    return parser


def main(argv: list[str] | None = None) -> int:
    from tailsitter.scripts import cli

    parser = build_parser()
    args = cli.parse_args_with_out_dir(parser, argv)
    from tailsitter.controllers.pucci import PucciConfig

    if not (args.control_dt > 0 and (args.torque_max is None or args.torque_max > 0) and args.altitude_gain >= 0):
        parser.error("--control-dt and --torque-max must be positive, --altitude-gain >= 0")
    d = fly_section_v(args.control_dt, args.torque_max, PucciConfig(altitude_gain=args.altitude_gain))
    path = args.out / "pucci_fig5.png"
    plot_fig5(d, path)
    s = summary(d)
    print(f"{'quantity':28s} {'paper':>10s} {'ours':>10s}")
    for key, label in (
        ("theta_end_deg", "θ_end (Pucci) [deg]"),
        ("alpha_end_deg", "α_end [deg]"),
        ("thrust_to_weight_t0", "T(0)/(m g)"),
        ("omega_burst", "max |ω_cmd| [rad/s]"),
        ("burst_time", "  at t [s]"),
    ):
        print(f"{label:28s} {PAPER[key]:10.2f} {s[key]:10.2f}")
    for key in ("max_thrust_to_weight", "speed_error_end", "altitude_min_change", "altitude_end_change"):
        print(f"{key:28s} {'-':>10s} {s[key]:10.3f}")
    print(f"crashed={d['crashed']} terminated={d['terminated']} success={d['success']}; wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
