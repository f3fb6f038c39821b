"""Path following (Consolini et al.): follow a closed path, traversing it (``TailSitter/PathFollowing-v0``)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from tailsitter.envs.frames import HOVER_PITCH
from tailsitter.envs.tasks.base import RewardWeights, Task, Tracking
from tailsitter.envs.tasks.path_presets import make_path
from tailsitter.envs.tasks.reference import PATH_POINTS, ReferenceGeometry
from tailsitter.envs.tasks.registry import register_task
from tailsitter.envs.tasks.roll_manifold import RollDynamicsManifold, manifold_start_state


@dataclass(frozen=True)
class PathFollowingConfig:
    """Follow a closed planar path (Consolini et al.): ``circle``, ``spline`` or ``cassini``.

    The path is centred at ``(0, altitude)``. The aircraft starts at the path point
    ``start_progress`` (fraction of the length; None: the path's θ0, its lowest point on the
    symmetry axis), offset along the normal by ``start_offset`` [m] (positive: left of travel,
    i.e. inside these counter-clockwise paths), and

    - ``start="manifold"`` (default when the airframe has Hauser's torque-force coupling, i.e.
      the PVTOL): flying on the roll-dynamics manifold with the energy ``start_energy_margin``
      above the separatrix (:func:`tailsitter.envs.tasks.roll_manifold.manifold_start_state`), the
      paper's setting, from which the whole path can be traversed;
    - ``start="rest"``: hovering at rest (below the separatrix: Consolini's controller then
      oscillates about the lowest point instead of traversing, Remark 3.11).

    Success: within ``success_distance`` of the path after one full lap.
    """

    path: str = "circle"
    altitude: float = 10.0
    duration: float = 40.0
    start: str | None = None
    start_progress: float | None = None
    start_offset: float = -0.05
    start_energy_margin: float = 0.1
    reset_noise: dict = field(default_factory=lambda: {"offset": 0.02})
    success_distance: float = 0.1
    weights: RewardWeights = RewardWeights(position=1.0, velocity=0.2)
    progress_weight: float = 0.1  # per m/s of speed along the path
    progress_speed_cap: float = 2.0  # [m/s] speed beyond which progress earns no more reward
    progress_direction: int = 0
    """0: speed along the path in either direction earns progress (a swing about the lowest
    point earns it too); +1: only travel in the path's direction (increasing arc length, the
    direction of the manifold start and of Consolini's controller) earns it, and travel against
    it costs as much; -1: the reverse."""


def progress_reward(xp, config: PathFollowingConfig, path_speed):
    """The progress term for ``path_speed`` ds/dt [m/s]: ``progress_weight`` times the speed along
    the path, capped at ``progress_speed_cap``, in the config's direction (``xp``: floats or arrays)."""
    cap = config.progress_speed_cap
    if config.progress_direction == 0:
        return config.progress_weight * xp.minimum(xp.abs(path_speed), cap)
    return config.progress_weight * xp.clip(config.progress_direction * path_speed, -cap, cap)


class PathFollowingTask(Task):
    """``TailSitter/PathFollowing-v0``: follow a closed path, traversing it.

    Task block: ``path_distance`` (signed distance to the closest point, positive to the left
    of travel) [m], ``path_distance_rate`` [m/s], ``path_progress`` (arc length / length, in
    [0, 1)), ``path_speed`` (ds/dt) [m/s], ``path_tangent_cos``, ``path_tangent_sin`` (unit
    tangent at the closest point). Episode memory: the true state's projection (``s``,
    ``distance``, ``curvature``, ``tx``, ``tz``, the projected position ``px``, ``pz``), its
    ``rate`` and ``path_speed``, and ``laps``, the signed number of laps travelled since the start.
    """

    name = "path_following"
    env_id = "TailSitter/PathFollowing-v0"
    aliases = ("pathfollowing",)
    config_class = PathFollowingConfig
    default_airframe = "pvtol"
    tracking = Tracking("distance to path", "length")
    reset_noise_keys = ("offset",)
    observation_names = (
        "path_distance",
        "path_distance_rate",
        "path_progress",
        "path_speed",
        "path_tangent_cos",
        "path_tangent_sin",
    )

    def __init__(self, airframe, config: PathFollowingConfig | None = None):
        config = config or PathFollowingConfig()
        start = config.start or ("manifold" if airframe.torque_force_coupling > 0 else "rest")
        if start not in ("manifold", "rest"):
            raise ValueError(f"PathFollowingConfig.start must be 'manifold' or 'rest', got {config.start!r}")
        if config.progress_direction not in (-1, 0, 1) or isinstance(config.progress_direction, bool):
            raise ValueError(f"PathFollowingConfig.progress_direction must be -1, 0 or +1, got {config.progress_direction!r}")
        if start == "manifold" and not airframe.torque_force_coupling > 0:
            raise ValueError(
                f"start='manifold' needs Hauser's torque-force coupling (airframe 'pvtol'); {airframe.name!r} has none"
            )
        super().__init__(airframe, replace(config, start=start))
        self.path = make_path(self.config.path)
        self.origin = (0.0, float(self.config.altitude))
        self._manifold = None
        if start == "manifold":
            mu_over_eps = (1.0 / airframe.inertia_yy) / (airframe.torque_force_coupling / airframe.mass)
            self._manifold = RollDynamicsManifold(self.path, mu_over_eps, airframe.gravity)

    # --- starts ------------------------------------------------------------------------------------

    def default_state(self):
        return self._start_state(self.config.start_offset)

    def _start_state(self, offset: float) -> dict[str, float]:
        c = self.config
        s0 = self.path.theta0 if c.start_progress is None else c.start_progress * self.path.length
        if self._manifold is not None:
            return manifold_start_state(self._manifold, s0, offset, c.start_energy_margin, self.origin)
        px, pz = self.path.point(s0)
        nx, nz = self.path.normal(s0)
        return {"x": self.origin[0] + px + offset * nx, "z": self.origin[1] + pz + offset * nz,
                "theta": HOVER_PITCH, "vx": 0.0, "vz": 0.0, "q": 0.0}

    def sample_initial_state(self, rng):
        scale = self.config.reset_noise.get("offset", 0.0)
        return self._start_state(self.config.start_offset + float(rng.uniform(-scale, scale)))

    def start_bounds(self):
        scale = self.config.reset_noise.get("offset", 0.0)
        offsets = self.config.start_offset + np.linspace(-scale, scale, 33)
        return min(self._start_state(float(o))["z"] for o in offsets), HOVER_PITCH, HOVER_PITCH

    # --- the projection, the episode's memory ------------------------------------------------------

    def _project(self, xp, x, z, s_guess):
        return self.path.closest(xp, x - self.origin[0], z - self.origin[1], s_guess)

    @staticmethod
    def _rates(s, distance, curvature, tx, tz):
        """``(rate, path_speed)``: the distance's rate v·n [m/s] and ds/dt = v·t / (1 - κ d) of the
        closest point (Frenet frame, d positive to the left; 0 where 1 - κ d vanishes, at a centre
        of curvature: the quotient is written so that it stays finite there)."""
        denom = 1.0 - curvature * distance
        return s.vx * (-tz) + s.vz * tx, (s.vx * tx + s.vz * tz) * denom / (denom * denom + 1e-18)

    def _memory(self, s, p, laps) -> dict:
        tx, tz = p.tangent
        rate, path_speed = self._rates(s, p.signed_distance, p.curvature, tx, tz)
        return {"s": p.s, "distance": p.signed_distance, "curvature": p.curvature, "tx": tx, "tz": tz,
                "px": s.x, "pz": s.z, "rate": rate, "path_speed": path_speed, "laps": laps}

    def start_episode(self, xp, s):
        return self._memory(s, self._project(xp, s.x, s.z, None), 0.0 * s.x)  # a global search

    def update_episode(self, xp, t, s, ep):
        p = self._project(xp, s.x, s.z, ep["s"])
        length = self.path.length
        half = 0.5 * length
        ds = xp.mod(p.s - ep["s"] + half, length) - half
        return self._memory(s, p, ep["laps"] + ds / length)

    # --- every step --------------------------------------------------------------------------------

    def observation(self, xp, t, s, ep):
        if xp.all((s.x == ep["px"]) & (s.z == ep["pz"])):  # the true position: its projection is known
            distance, curvature, tx, tz, arc = ep["distance"], ep["curvature"], ep["tx"], ep["tz"], ep["s"]
        else:  # a measured (noisy) position: its own projection
            p = self._project(xp, s.x, s.z, ep["s"])
            distance, curvature, (tx, tz), arc = p.signed_distance, p.curvature, p.tangent, p.s
        rate, path_speed = self._rates(s, distance, curvature, tx, tz)  # of the measured velocity
        return distance, rate, arc / self.path.length, path_speed, tx, tz

    def tracking_error(self, xp, t, s, ep):
        return xp.abs(ep["distance"])

    def reward_terms(self, xp, t, s, ep, effort):
        w = self.config.weights
        return {
            "alive": w.alive,
            "position": -w.position * xp.abs(ep["distance"]),
            "velocity": -w.velocity * xp.abs(ep["rate"]),
            "progress": progress_reward(xp, self.config, ep["path_speed"]),
            "effort": -w.effort * effort,
        }

    def is_success(self, xp, t, s, ep):
        return (xp.abs(ep["laps"]) >= 1.0) & (xp.abs(ep["distance"]) < self.config.success_distance)

    def reference_geometry(self, start, ep, control_dt):
        s = np.linspace(0.0, self.path.length, PATH_POINTS)
        return ReferenceGeometry(polylines=(("path", self.path.point(s) + np.asarray(self.origin)),))


register_task(PathFollowingTask)
