"""Consolini, Maggiore, Nielsen & Tosques, "Path following for the PVTOL aircraft": controller (23).

Transverse feedback linearisation of Hauser's PVTOL (1) about the path-following manifold
Γ1* (4), finite-time stabilisation of the transversal double integrator (9), the virtual
constraint η1 = f(η3) (15) defining the roll-dynamics manifold Γ2* (11) with δ0 (14) and K (16),
and the finite-time tangential controller (19)–(20) (with k2^(1/2) in ψ as in (23); (20) prints
k2^(1/3), which is not the time-scaled Bhat–Bernstein law, see NOTES).

Coordinates (6), computed by the numerical projection of Section 5.1 (:meth:`Path.project`)::

    η1 = x5 (roll), η2 = x6, η3 = s (arc length of the closest point), η4 = ds/dt,
    ξ1 = signed distance d (positive to the left of travel), ξ2 = dd/dt.

With the Frenet frame (t̂, n̂) of the closest point, curvature κ and κ' = dκ/ds, the plant gives
``dd/dt = n̂·ẏ``, ``ds/dt = t̂·ẏ / (1 - κ d)`` (27) and

    d̈ = n̂·ÿ - κ η4 (t̂·ẏ),        s̈ (1 - κ d) = t̂·ÿ + 2 κ η4 ξ2 + κ' η4² d.

The feedback transformation (7) asks for ξ̈1 = v⊥ and η̈3 = v∥; solving the two lines above for
the acceleration ÿ and then ÿ + g ẑ = u1 (-sin x5, cos x5) + ε u2 (cos x5, sin x5) for (u1, u2)
is exactly (7) with γ = the signed distance (|dγ| = 1, as Section 2 assumes) and π = the
closest-point projection. On Γ1* the roll dynamics reduce to (10).

The controller is local (Theorem 4.1): it needs the centre of mass near the path, the roll near
f(η3) and the tangential state (η3, η4) above the separatrix H = H̄ of Lemma 3.12 (region R+ of
Corollary 3.14); :class:`RollDynamicsManifold` computes that boundary and
:func:`manifold_start_state` builds such a start. Starting at rest the aircraft oscillates
about the lowest point of the path instead of traversing it (Remark 3.11).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from tailsitter.controllers.base import EnvRequirements, Policy
from tailsitter.envs.frames import pitch_to_pvtol_roll, wrap_angle
from tailsitter.envs.layout import STATE_NAMES, ObservationLayout
from tailsitter.envs.physics.airframes import Airframe, get_airframe
from tailsitter.envs.tasks import PathFollowingTask
from tailsitter.envs.tasks.path_presets import make_path
from tailsitter.envs.tasks.paths import Path
from tailsitter.envs.tasks.roll_manifold import RollDynamicsManifold, manifold_start_state  # noqa: F401 (re-exported)

PATH_FOLLOWING_TASK_NAMES = PathFollowingTask.observation_names
"""Task block of ``TailSitter/PathFollowing-v0`` (used only to build a default layout)."""


def _spow(x: float, p: float) -> float:
    """sgn(x) |x|^p."""
    return math.copysign(abs(x) ** p, x) if x != 0.0 else 0.0


@dataclass(frozen=True)
class ConsoliniConfig:
    """Parameters of controller (23) in Hauser's normalised PVTOL units.

    Attributes:
        path: ``"circle" | "spline" | "cassini"`` or a :class:`Path` (path frame).
        origin: world (x, z) [m] of the path frame's origin (the task centres its path at
            ``(0, altitude)``; :meth:`ConsoliniController.from_env` reads it from the task).
        mu: μ of (1), θ̈ = μ u2, i.e. 1 / I_yy [1/(kg·m²)].
        eps: ε of (1), the acceleration per unit torque along (cos x5, sin x5):
            ``torque_force_coupling / mass``.
        gravity: g [m/s²] (1 in Hauser's normalisation).
        mass: m [kg]; thrust = m u1.
        k1: gain of the transversal law (9) (> 0; smaller = faster and stiffer).
        k2: gain of the tangential law (20)/(23) (> 0; settling time ∝ k2^(1/3)).

    The paper gives no k1, k2. Defaults k1 = 1, k2 = 1: in the scaled variables (k1 ξ) and time
    (t / k2^(1/3)) both laws are then Bhat & Bernstein's unit-gain laws; a 5 cm offset settles
    in about 2 time units (≈ 0.3 of a lap on the unit circle) and the commands stay within the
    ``pvtol`` bounds on all three paths.

    max_control_dt: :meth:`ConsoliniController.from_env` refuses an env with a longer control
    period (default 0.002, measured: at 0.02 the spline and the Cassini oval are not traversed,
    0.3 and 0.65 laps, and at 0.005 the spline still fails; the finite-time laws are not
    Lipschitz and a zero-order hold makes them chatter). ``math.inf`` to fly it anyway.
    """

    path: str | Path = "circle"
    origin: tuple[float, float] = (0.0, 0.0)
    mu: float = 1.0
    eps: float = 1.0
    gravity: float = 1.0
    mass: float = 1.0
    k1: float = 1.0
    k2: float = 1.0
    max_control_dt: float = 0.002

    def __post_init__(self) -> None:
        for name in ("mu", "eps", "gravity", "mass", "k1", "k2"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"ConsoliniConfig.{name} must be positive and finite, got {value!r}")
        if len(self.origin) != 2 or not all(math.isfinite(float(v)) for v in self.origin):
            raise ValueError(f"ConsoliniConfig.origin must be a finite (x, z) pair, got {self.origin!r}")

    @classmethod
    def from_airframe(cls, airframe: str | Airframe, path: str | Path = "circle", **kwargs) -> ConsoliniConfig:
        """μ = 1/I_yy, ε = torque_force_coupling / m, g and m from the airframe (a preset's name or an
        :class:`Airframe`); ``path`` and ``kwargs`` are the other fields."""
        a = get_airframe(airframe)
        if not a.torque_force_coupling > 0:
            raise ValueError(
                f"airframe {a.name!r} has torque_force_coupling = {a.torque_force_coupling}; Consolini's "
                "controller needs Hauser's ε > 0 (use airframe='pvtol')"
            )
        return cls(path=path, mu=1.0 / a.inertia_yy, eps=a.torque_force_coupling / a.mass,
                   gravity=a.gravity, mass=a.mass, **kwargs)

    @property
    def mu_over_eps(self) -> float:
        """μ/ε, the one ratio the roll dynamics (10) depend on (normalised units: 1 for ``pvtol``)."""
        return self.mu / self.eps


@dataclass
class ConsoliniDiagnostics:
    """Internal variables of the last :meth:`ConsoliniController.hauser_inputs` call."""

    eta: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    xi: tuple[float, float] = (0.0, 0.0)
    e: tuple[float, float] = (0.0, 0.0)
    v_par: float = 0.0
    v_perp: float = 0.0
    f: float = 0.0
    denominator: float = 0.0
    in_domain: bool = True


class ConsoliniController(Policy):
    """Path-following controller (23) as a :class:`Policy` for ``TailSitter/PathFollowing-v0``.

    ``predict`` decodes ``x, z, theta, vx, vz, q`` through the env's observation layout, computes
    its own projection of (x, z) on the path (warm-started from the previous step), and returns
    ``[thrust, torque]`` unclipped (the env clips and reports it).
    """

    #: Hauser's PVTOL on Consolini's paths; the finite-time laws need a 2 ms control period
    #: (see ConsoliniConfig.max_control_dt).
    requirements: ClassVar[EnvRequirements] = EnvRequirements(
        tasks=("path_following",), airframes=("pvtol",), control_dt=0.002
    )

    def __init__(self, config: ConsoliniConfig | None = None, layout: ObservationLayout | None = None) -> None:
        self.config = config or ConsoliniConfig()
        self.layout = layout or ObservationLayout.with_task(PATH_FOLLOWING_TASK_NAMES)
        for name in STATE_NAMES:
            self.layout.index(name)  # ValueError if the layout lacks a state entry
        c = self.config
        self.path = make_path(c.path)
        self.manifold = RollDynamicsManifold(self.path, c.mu_over_eps, c.gravity)
        self.diagnostics = ConsoliniDiagnostics()
        self._s_guess: float | None = None

    @classmethod
    def from_env(cls, env, **config_kwargs) -> ConsoliniController:
        """Build from a ``PathFollowing`` env: its airframe, path, path origin and layout."""
        env = env.unwrapped
        task = env.task
        kwargs = {"path": task.path, "origin": tuple(float(v) for v in task.origin)}
        kwargs.update(config_kwargs)
        config = ConsoliniConfig.from_airframe(env.airframe, **kwargs)
        if env.dt > config.max_control_dt + 1e-12:
            raise ValueError(
                f"Consolini's finite-time laws need a control period <= {config.max_control_dt} (the path is not "
                f"traversed at 0.02); this env steps every {env.dt}. Make it with e.g. "
                "gymnasium.make('TailSitter/PathFollowing-v0', control_dt=0.002), or set max_control_dt"
            )
        return cls(config, env.observation_layout)

    def reset(self) -> None:
        """Forget the previous episode (the projection's warm start, the diagnostics)."""
        self._s_guess = None
        self.diagnostics = ConsoliniDiagnostics()

    # --- the control law in Hauser's coordinates ------------------------------------------------

    def hauser_inputs(self, x1: float, x2: float, x3: float, x4: float, x5: float, x6: float,
                      warm_start: bool = True) -> tuple[float, float]:
        """(u1, u2) of (23) for Hauser's state (1): (x1, x3) position in the path frame and (x2, x4) its
        velocity, x5 roll [rad] (0: thrust up), x6 roll rate [rad per time unit]; normalised units
        (g = 1) for ``pvtol``, else SI. ``warm_start``: start the projection from the previous s."""
        c = self.config
        me, g = c.mu_over_eps, c.gravity
        proj = self.path.project(x1, x3, self._s_guess if warm_start else None)
        self._s_guess = proj.s
        s, d = proj.s, proj.signed_distance
        _, _, tx, tz, phi, kap, dkap = self.path.geometry_at(s)
        nx, nz = -tz, tx
        vt = tx * x2 + tz * x4
        xi2 = nx * x2 + nz * x4
        scale = 1.0 - kap * d
        # (27) is singular at the centre of curvature (1 - κ d = 0). The controller is local; far
        # outside its domain it keeps returning finite commands (diagnostics.in_domain = False).
        in_domain = scale > 0.05
        scale = max(scale, 0.05)
        eta4 = vt / scale  # (27)
        xi1 = d
        # Transversal law (9).
        k1 = c.k1
        phi_xi = k1 * xi1 + (2.0 / 3.0) * _spow(k1 * xi2, 1.5)
        v_perp = -(_spow(k1 * xi2, 0.5) + _spow(phi_xi, 1.0 / 3.0)) / k1
        # Virtual constraint (13)-(16) and tangential law (18)-(20), (23).
        f, f1, f2 = self.manifold.constraint(s, phi, kap, dkap)
        eta1, eta2 = x5, x6
        e1 = wrap_angle(eta1 - f)  # rotational error, R mod 2π
        e2 = eta2 - f1 * eta4
        k2 = c.k2
        psi = e1 + (2.0 / 3.0) * math.sqrt(k2) * _spow(e2, 1.5)  # (23): k2^(1/2), not (20)'s k2^(1/3)
        w = -(_spow(k2 * e2, 0.5) + k2 ** (1.0 / 3.0) * _spow(math.sin(psi), 1.0 / 3.0)) / k2
        beta = me * (g * math.sin(eta1) + (math.sin(eta1 - phi) * kap - f2 / me) * eta4**2)  # (18)
        den = f1 - me * math.cos(eta1 - phi)
        # On Γ2* den = φ' - δ0 < 0 (Remark 3.7); it can vanish only far from Γ2*.
        if abs(den) < 1e-3:
            in_domain = False
            den = math.copysign(1e-3, den)
        v_par = (beta - w) / den  # (19)
        # Feedback transformation (7): acceleration with d̈ = v⊥ and s̈ = v∥, then (u1, u2).
        a_n = v_perp + kap * eta4 * vt
        a_t = v_par * scale - 2.0 * kap * eta4 * xi2 - dkap * eta4**2 * d
        fx = a_t * tx + a_n * nx
        fz = a_t * tz + a_n * nz + g
        sx, cx = math.sin(x5), math.cos(x5)
        u1 = -sx * fx + cx * fz
        u2 = (cx * fx + sx * fz) / c.eps
        self.diagnostics = ConsoliniDiagnostics(
            eta=(eta1, eta2, s, eta4), xi=(xi1, xi2), e=(e1, e2), v_par=v_par, v_perp=v_perp, f=f,
            denominator=den, in_domain=in_domain,
        )
        return u1, u2

    # --- Policy --------------------------------------------------------------------------------

    def predict(self, observation: np.ndarray, state: Any = None, episode_start: np.ndarray | None = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """``[thrust m u1, torque u2]`` (the airframe's units: normalised for ``pvtol``), unclipped."""
        self.reset_if_episode_start(episode_start)
        o = self.layout.decode(observation)  # ValueError on wrong shape / non-finite entries
        c = self.config
        # The ONE conversion to Hauser's PVTOL (Consolini (1)), see envs/frames.py:
        # x1 = x - x_origin (horizontal), x3 = z - z_origin (up), x2 = vx, x4 = vz,
        # x5 = θ - π/2 (roll, 0 = thrust up), x6 = q; thrust = m u1 [N], torque = u2 [N·m]
        # (θ̈ = τ / I = μ u2 with μ = 1/I; the coupling force ε_air τ / m = ε u2, ε = ε_air / m).
        x5 = pitch_to_pvtol_roll(o["theta"])
        u1, u2 = self.hauser_inputs(o["x"] - c.origin[0], o["vx"], o["z"] - c.origin[1], o["vz"], x5, o["q"])
        return np.array([c.mass * u1, u2], dtype=np.float64), state

