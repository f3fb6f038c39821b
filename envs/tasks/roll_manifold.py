"""The roll-dynamics manifold of the PVTOL on a closed path (Consolini et al., Section 3).

On the path-following manifold Γ1* the PVTOL's roll dynamics reduce to (10); the virtual
constraint η1 = f(η3) (15), with δ0 (14) and K (16), defines the roll-dynamics manifold Γ2* (11),
on which the motion along the path is a conservative system (21) with energy
``H = ½ M(s) ṡ² + V(s)`` (Section 3.6). A start above the separatrix H = H̄ (Lemma 3.12)
traverses the whole path; below it the aircraft oscillates about the lowest point.

This is a property of the plant (μ/ε, g) and the path, not of one controller: the
PathFollowing task uses it for its default start, :mod:`tailsitter.controllers.consolini` for
its virtual constraint. Positions are in the path's frame (world x, z minus the path origin).
"""

from __future__ import annotations

import math

import numpy as np

from tailsitter.envs.frames import pvtol_roll_to_pitch, wrap_angle
from tailsitter.envs.tasks.path_presets import make_path
from tailsitter.envs.tasks.paths import Path


class RollDynamicsManifold:
    """The virtual constraint η1 = f(η3) of Consolini Section 3.4 and the motion on Γ2* (21).

    δ0 (14) makes [λ]_{2π} L-periodic, K (16) makes f odd about θ0, f (15) solves (13):
    ``f' = (μ/ε) cos(f - φ) + φ' - δ0``. Phase-plane functions M, V of Section 3.6 are tabulated
    on 4096 arc lengths (trapezoidal cumulative integrals).
    """

    def __init__(self, path: str | Path, mu_over_eps: float, gravity: float, n_table: int = 4096) -> None:
        self.path = make_path(path)
        if not (mu_over_eps > 0 and math.isfinite(mu_over_eps)):
            raise ValueError(f"mu_over_eps must be positive and finite, got {mu_over_eps}")
        if not (gravity > 0 and math.isfinite(gravity)):
            raise ValueError(f"gravity must be positive and finite, got {gravity}")
        self.mu_over_eps = float(mu_over_eps)
        self.gravity = float(gravity)
        L = self.path.length
        self.delta0 = self.path.curvature_limit(self.mu_over_eps)  # (14)
        self.max_curvature = self.path.max_abs_curvature()
        if not self.max_curvature < self.delta0:
            raise ValueError(
                f"path {self.path.name!r} violates Consolini's curvature condition (3): max |κ| = "
                f"{self.max_curvature:.4f} >= sqrt((2π/L)² + (μ/ε)²) = {self.delta0:.4f}"
            )
        self.theta0 = self.path.theta0
        self.K = (L / math.pi) * math.atan(L * self.delta0 / (2 * math.pi) - self.mu_over_eps * L / (2 * math.pi)) \
            + self.theta0  # (16)
        # Phase-plane tables, (21) and Section 3.6.
        s = np.arange(n_table + 1) * (L / n_table)
        phi1, phi2 = np.empty_like(s), np.empty_like(s)
        for i, si in enumerate(s):
            _, _, _, _, phi, kap, dkap = self.path.geometry_at(si)
            f, _f1, f2 = self.constraint(si, phi, kap, dkap)
            den = kap - self.delta0
            phi1[i] = self.mu_over_eps * self.gravity * math.sin(f) / den
            phi2[i] = (self.mu_over_eps * math.sin(f - phi) * kap - f2) / den
        h = L / n_table
        int_phi2 = np.concatenate([[0.0], np.cumsum(0.5 * h * (phi2[1:] + phi2[:-1]))])
        M = np.exp(-2.0 * int_phi2)
        V = -np.concatenate([[0.0], np.cumsum(0.5 * h * (phi1[1:] * M[1:] + phi1[:-1] * M[:-1]))])
        self.table_s, self.table_M, self.table_V = s, M, V
        self.table_phi1, self.table_phi2 = phi1, phi2
        self.H_max = float(V.max())  # H̄ of Lemma 3.12
        self.H_min = float(V.min())
        #: Periodicity defects (Lemma 3.9: both vanish exactly); a check of f, δ0, K.
        self.M_defect = float(M[-1] - M[0])
        self.V_defect = float(V[-1] - V[0])

    def constraint(self, s: float, phi: float, kappa: float, dkappa: float) -> tuple[float, float, float]:
        """(f, f', f'') at arc length s, given φ(s), φ'(s) = κ, φ''(s) = κ'. f in [-π, π).

        (15): f = [φ - π/2 + 2 arctan((1/δ0)((2π/L) tan((π/L)(K - s)) + μ/ε))]_{2π};
        (13): f' = (μ/ε) cos λ + φ' - δ0 with λ = f - φ; f'' = -(μ/ε) sin λ λ' + φ''.
        """
        L = self.path.length
        me = self.mu_over_eps
        lam = -0.5 * math.pi + 2.0 * math.atan(
            ((2 * math.pi / L) * math.tan((math.pi / L) * (self.K - s)) + me) / self.delta0
        )
        f = wrap_angle(phi + lam)
        dlam = me * math.cos(lam) - self.delta0
        return f, dlam + kappa, -me * math.sin(lam) * dlam + dkappa

    def f(self, s) -> np.ndarray:
        """Roll angle on Γ2* [rad], vectorised over arc lengths."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        out = np.empty_like(s)
        for i, si in enumerate(s):
            g = self.path.geometry_at(si)
            out[i] = self.constraint(si, g[4], g[5], g[6])[0]
        return out

    def V(self, s) -> np.ndarray:
        return np.interp(np.mod(s, self.path.length), self.table_s, self.table_V)

    def M(self, s) -> np.ndarray:
        return np.interp(np.mod(s, self.path.length), self.table_s, self.table_M)

    def energy(self, s, speed) -> np.ndarray:
        """H(η3, η4) = ½ M η4² + V (Section 3.6)."""
        return 0.5 * self.M(s) * np.asarray(speed) ** 2 + self.V(s)

    def separatrix_speed(self, s) -> np.ndarray:
        """Smallest |η4| at s with H > H̄ (region R±, Corollary 3.14): the PVTOL traverses."""
        return np.sqrt(np.maximum(2.0 * (self.H_max - self.V(s)) / self.M(s), 0.0))


def manifold_start_state(manifold: RollDynamicsManifold, s0: float | None = None, offset: float = 0.05,
                         energy_margin: float = 0.1, origin: tuple[float, float] = (0.0, 0.0)) -> dict[str, float]:
    """A start near Γ2* inside R+ (project frame, for ``env.reset(options={"state": ...})``).

    Position σ(s0) + offset·n̂(s0) (offset positive = left of travel; default s0 = θ0, the lowest
    point on the symmetry axis, where f = 0: hover attitude), velocity tangent with the speed
    ds/dt that puts the energy at H = H̄ + energy_margin·(H̄ - H_min) (above the separatrix,
    Lemma 3.12), roll on the constraint f(s0) and roll rate f'(s0)·ds/dt (so e = 0; only
    ξ1 = offset is off the manifold).
    """
    if not energy_margin > 0:
        raise ValueError(f"energy_margin must be > 0 to start above the separatrix, got {energy_margin}")
    path = manifold.path
    s0 = manifold.theta0 if s0 is None else float(s0) % path.length
    H = manifold.H_max + energy_margin * (manifold.H_max - manifold.H_min)
    speed = math.sqrt(2.0 * (H - float(manifold.V(s0))) / float(manifold.M(s0)))
    x, z, tx, tz, phi, kap, dkap = path.geometry_at(s0)
    f, f1, _ = manifold.constraint(s0, phi, kap, dkap)
    v = speed * (1.0 - kap * offset)  # so that η4 = v / (1 - κ d) = speed
    return {
        "x": origin[0] + x - offset * tz,
        "z": origin[1] + z + offset * tx,
        "theta": pvtol_roll_to_pitch(f),
        "vx": v * tx,
        "vz": v * tz,
        "q": f1 * speed,
    }
