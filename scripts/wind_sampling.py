"""Dryden turbulence advanced once per control step: what it changes against per-substep sampling.

The compiled aerodynamics read the wind at every integrator stage, but Dryden turbulence is a
random process advanced in Python. The env advances it once per control step (its exact
discretisation at the control period) and the plugin interpolates linearly in time between
consecutive samples (``turbulence="linear"``, default) or holds them (``"hold"``). This script
compares, at the physics substeps, the wind the aircraft sees in three ways:

- *per substep*: the exact discretisation at the physics step (the reference: exact in
  distribution at that rate);
- *linear*: exact samples every control period, linearly interpolated;
- *hold*: the same samples held for a control period.

It reports, for the Hover default (light turbulence at 20 m, V = 5 m/s) and a harsher case
(moderate, 10 m, V = 20 m/s):

- the variance at the substeps relative to the specification's σ², exactly (the exact
  discretisation has the process's autocorrelation ρ at the sample times, so linear
  interpolation at fraction f of a period has variance σ² [(1-f)² + f² + 2 f (1-f) ρ(Δ)]; held
  samples keep σ²);
- the share of σ² above the control period's Nyquist frequency in the analytic spectrum (what
  any once-per-control-step sampling cannot represent);
- the power spectral densities (Welch, simulated) against the analytic Dryden spectra, in a plot.

    python -m tailsitter.scripts.wind_sampling [--out docs/wind_sampling.png]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
from scipy.signal import welch

from tailsitter.envs.wind import LOW_ALTITUDE_W20, DrydenTurbulence
from tailsitter.scripts import figures
from tailsitter.scripts import cli

CONTROL_DT = 0.02
PHYSICS_DT = 0.005
CASES = {
    "Hover default: light, 20 m, V = 5 m/s": (20.0, LOW_ALTITUDE_W20["light"], 5.0),
    "moderate, 10 m, V = 20 m/s": (10.0, LOW_ALTITUDE_W20["moderate"], 20.0),
}


def series(altitude: float, w20: float, airspeed: float, dt: float, n: int, seed: int) -> np.ndarray:
    """n samples (u, w) [m/s] of the exact discretisation at step dt."""
    model = DrydenTurbulence.low_altitude(altitude, w20, airspeed, dt)
    model.reset(np.random.default_rng(seed))
    return np.array([model.velocity(k * dt, 0.0, 0.0) for k in range(n)])


def resample(samples: np.ndarray, ratio: int, mode: str) -> np.ndarray:
    """Control-rate samples onto the substep grid: linear interpolation or hold."""
    coarse_t = np.arange(len(samples))
    fine_t = np.arange((len(samples) - 1) * ratio) / ratio
    if mode == "hold":
        return samples[np.floor(fine_t).astype(int)]
    return np.column_stack([np.interp(fine_t, coarse_t, samples[:, i]) for i in range(2)])


def dryden_psd(f: np.ndarray, sigma: float, length: float, airspeed: float, vertical: bool) -> np.ndarray:
    """One-sided PSD [(m/s)²/Hz] of the Dryden u or w component at frequency f [Hz]."""
    w = 2 * math.pi * f
    a = airspeed / length
    if not vertical:
        return 4 * sigma**2 * a / (a**2 + w**2)  # ∫_0^∞ df = σ²
    return 2 * sigma**2 * a * (a**2 + 3 * w**2) / (a**2 + w**2) ** 2


def autocorrelation(tau: float, length: float, airspeed: float, vertical: bool) -> float:
    """Dryden ρ(τ) = R(τ)/σ² of u (exponential) or w (exponential times (1 - Vτ/(2L)))."""
    x = airspeed * tau / length
    return math.exp(-x) * (1.0 - 0.5 * x) if vertical else math.exp(-x)


def interpolated_variance(rho: float, ratio: int) -> float:
    """Mean variance / σ² over the substeps of a period, linear interpolation between samples."""
    fractions = np.arange(ratio) / ratio
    return float(np.mean((1 - fractions) ** 2 + fractions**2 + 2 * fractions * (1 - fractions) * rho))


def share_above(f0: float, sigma: float, length: float, airspeed: float, vertical: bool) -> float:
    """Share of σ² of the analytic spectrum above f0 [Hz]."""
    from scipy.integrate import quad

    return quad(lambda f: dryden_psd(np.array(f), sigma, length, airspeed, vertical), f0, np.inf, limit=200)[0] / sigma**2


def analyse(n_control: int = 100_000, seed: int = 0) -> dict:
    ratio = int(round(CONTROL_DT / PHYSICS_DT))
    results = {}
    for name, (altitude, w20, airspeed) in CASES.items():
        p = DrydenTurbulence.low_altitude(altitude, w20, airspeed, PHYSICS_DT).params
        fine = series(altitude, w20, airspeed, PHYSICS_DT, n_control * ratio, seed)
        coarse = series(altitude, w20, airspeed, CONTROL_DT, n_control, seed + 1)
        ways = {"per substep": fine, "linear": resample(coarse, ratio, "linear"), "hold": resample(coarse, ratio, "hold")}
        rho = [autocorrelation(CONTROL_DT, length, p.airspeed, vertical)
               for length, vertical in ((p.length_u, False), (p.length_w, True))]
        entry = {
            "params": p,
            "variance": {"per substep": (1.0, 1.0), "hold": (1.0, 1.0),
                         "linear": tuple(interpolated_variance(r, ratio) for r in rho)},
            "above_nyquist": tuple(share_above(0.5 / CONTROL_DT, sigma, length, p.airspeed, vertical)
                                   for sigma, length, vertical in ((p.sigma_u, p.length_u, False),
                                                                   (p.sigma_w, p.length_w, True))),
            "psd": {},
        }
        for way, x in ways.items():
            f, pu = welch(x[:, 0], fs=1 / PHYSICS_DT, nperseg=8192)
            _, pw = welch(x[:, 1], fs=1 / PHYSICS_DT, nperseg=8192)
            entry["psd"][way] = (f, pu, pw)
        results[name] = entry
    return results


def plot(results: dict, out: Path) -> Path:
    plt = figures.pyplot()

    fig, axes = plt.subplots(len(results), 2, figsize=(11, 4 * len(results)), squeeze=False)
    for row, (name, entry) in enumerate(results.items()):
        p = entry["params"]
        for col, (label, sigma, length, vertical) in enumerate(
            (("u (longitudinal)", p.sigma_u, p.length_u, False), ("w (vertical)", p.sigma_w, p.length_w, True))
        ):
            ax = axes[row, col]
            for way, (f, pu, pw) in entry["psd"].items():
                ax.loglog(f[1:], (pw if vertical else pu)[1:], label=way, lw=1)
            f = entry["psd"]["per substep"][0][1:]
            ax.loglog(f, dryden_psd(f, sigma, length, p.airspeed, vertical), "k--", lw=1, label="Dryden (analytic)")
            ax.axvline(0.5 / CONTROL_DT, color="grey", lw=0.8, ls=":")
            ax.set_title(f"{name}: {label}", fontsize=9)
            ax.set_xlabel("frequency [Hz]")
            ax.set_ylabel("PSD [(m/s)²/Hz]")
            ax.legend(fontsize=8)
    fig.suptitle(f"Dryden wind at {PHYSICS_DT * 1e3:g} ms substeps; control period {CONTROL_DT * 1e3:g} ms "
                 "(dotted: its Nyquist frequency)")
    return figures.save(fig, out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tailsitter.scripts.wind_sampling", description=__doc__.splitlines()[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    cli.add_version(parser)
    parser.add_argument("--out", type=Path, default=Path("out/wind_sampling.png"), help="the PSD plot")
    parser.add_argument("--steps", type=int, default=100_000, help="control steps simulated per case")
    args = parser.parse_args(argv)
    if args.steps < 1000:
        parser.error("--steps must be >= 1000")
    results = analyse(args.steps)
    for name, entry in results.items():
        print(name)
        for way, (vu, vw) in entry["variance"].items():
            print(f"  {way:12s} Var u / σ_u² = {vu:.5f}   Var w / σ_w² = {vw:.5f}   (exact)")
        au, aw = entry["above_nyquist"]
        print(f"  share of σ² above {0.5 / CONTROL_DT:g} Hz (control Nyquist): u {au:.2e}, w {aw:.2e}")
    print(f"plot: {plot(results, args.out)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
