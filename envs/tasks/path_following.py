"""Path following (Consolini et al.): follow a closed path, traversing it (``TailSitter/PathFollowing-v0``)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from tailsitter.envs.frames import HOVER_PITCH
from tailsitter.envs.tasks.base import RewardWeights, Task, Tracking
from tailsitter.envs.tasks.path_presets import make_path
from tailsitter.envs.tasks.reference import PATH_POINTS, ReferenceGeometry
from tailsitter.envs.tasks.registry import register_task
from tailsitter.envs.tasks.success_hold import SETTLING_METRIC, check_hold, held, start_hold, update_hold
from tailsitter.envs.tasks.roll_manifold import RollDynamicsManifold, manifold_start_state


STARTS = ("manifold", "paper", "rest")
MANIFOLD_NOISE = {"offset": 0.1, "heading": 0.1}
"""The default start's uniform half-widths: offset [m, normalised on the PVTOL] around
``start_offset`` (-0.05: from 0.15 outside the path to 0.05 inside) along the path's normal and
heading error [rad] of the start velocity (±5.7°). Chosen as the region where Consolini's law
still succeeds: on 30 episodes (seeds 20000-20029) it succeeded in 87 % with these widths, 100 %
with ±0.05 / ±0.05 and 17 % with ±0.3 / ±0.5 (a start inside the circle or turned away from the
path loses the energy to traverse it, the aircraft swings about the lowest point, Remark 3.11; one
far outside crashes); a larger energy margin did not help (17 % at 0.5 and at 1.0)."""
PAPER_NOISE = {"offset": 0.02}
"""Consolini et al.'s start: 3-7 cm outside the path (``start_offset`` -0.05 ± 0.02), on the manifold."""


@dataclass(frozen=True)
class PathFollowingConfig:
    """Follow a closed planar path (Consolini et al.): ``circle``, ``spline`` or ``cassini``.

    The path is centred at ``(0, altitude)``. The aircraft starts at the path point
    ``start_progress`` (fraction of the length; None: the path's θ0, its lowest point on the
    symmetry axis), offset along the normal by ``start_offset`` [m] (positive: left of travel,
    i.e. inside these counter-clockwise paths), and

    - ``start="manifold"`` (default when the airframe has Hauser's torque-force coupling, i.e.
      the PVTOL): flying along the path with the roll-dynamics manifold's speed, roll and roll rate
      at that point, the energy ``start_energy_margin`` above the separatrix
      (:func:`tailsitter.envs.tasks.roll_manifold.manifold_start_state`), from which the whole path
      can be traversed, with the offset drawn within ``reset_noise["offset"]`` of ``start_offset``
      and the velocity turned by a heading error drawn within ``reset_noise["heading"]`` [rad]
      (default :data:`MANIFOLD_NOISE`: from 0.15 outside the path to 0.05 inside, and ±0.1 rad);
    - ``start="paper"``: the same on the manifold, as Consolini et al. fly it: 3-7 cm outside
      the path (``reset_noise`` default :data:`PAPER_NOISE`), heading along it;
    - ``start="rest"``: hovering at rest (below the separatrix: Consolini's controller then
      oscillates about the lowest point instead of traversing, Remark 3.11).

    Goal: within ``success_distance`` of the path after one full lap; success: the goal held for
    the last ``success_hold`` (:mod:`~tailsitter.envs.tasks.success_hold`).
    """

    path: str = "circle"
    altitude: float = 10.0
    duration: float = 40.0
    start: str | None = None
    start_progress: float | None = None
    start_offset: float = -0.05
    start_energy_margin: float = 0.1
    reset_noise: dict | None = None
    success_distance: float = 0.1
    success_hold: float = 5.0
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
    ``rate`` and ``path_speed``, ``laps``, the signed number of laps travelled since the start, and
    ``settling_time`` [s], from which the goal has held (NaN: not holding).
    """

    name = "path_following"
    env_id = "TailSitter/PathFollowing-v0"
    aliases = ("pathfollowing",)
    config_class = PathFollowingConfig
    default_airframe = "pvtol"
    tracking = Tracking("distance to path", "length")
    reset_noise_keys = ("offset", "heading")
    metrics = SETTLING_METRIC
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
        if not isinstance(start, str) or start not in STARTS:
            raise ValueError(f"PathFollowingConfig.start must be one of {STARTS}, got {config.start!r}")
        if config.progress_direction not in (-1, 0, 1) or isinstance(config.progress_direction, bool):
            raise ValueError(f"PathFollowingConfig.progress_direction must be -1, 0 or +1, got {config.progress_direction!r}")
        if start != "rest" and not airframe.torque_force_coupling > 0:
            raise ValueError(
                f"start={start!r} (on the roll-dynamics manifold) needs Hauser's torque-force coupling (airframe "
                f"'pvtol'); {airframe.name!r} has none: use start='rest'"
            )
        noise = config.reset_noise
        if noise is None:
            noise = dict(MANIFOLD_NOISE if start == "manifold" else PAPER_NOISE)
        if start == "rest" and isinstance(noise, dict) and "heading" in noise:
            raise ValueError("PathFollowingConfig.reset_noise: 'heading' needs a start in flight "
                             "(start='manifold'); start='rest' hovers")
        super().__init__(airframe, replace(config, start=start, reset_noise=noise))
        check_hold(self.config)
        self.path = make_path(self.config.path)
        self.origin = (0.0, float(self.config.altitude))
        self._manifold = None
        if start != "rest":  # manifold or paper: in flight on the roll-dynamics manifold
            mu_over_eps = (1.0 / airframe.inertia_yy) / (airframe.torque_force_coupling / airframe.mass)
            self._manifold = RollDynamicsManifold(self.path, mu_over_eps, airframe.gravity)

    # --- starts ------------------------------------------------------------------------------------

    def default_state(self):
        return self._start_state(self.config.start_offset)

    def _start_state(self, offset: float, heading: float = 0.0) -> dict[str, float]:
        """The start ``offset`` off the path, its velocity turned by ``heading`` [rad] (nose-up positive)."""
        c = self.config
        s0 = self.path.theta0 if c.start_progress is None else c.start_progress * self.path.length
        if self._manifold is not None:
            state = manifold_start_state(self._manifold, s0, offset, c.start_energy_margin, self.origin)
            ch, sh = math.cos(heading), math.sin(heading)
            vx, vz = state["vx"], state["vz"]
            return {**state, "vx": ch * vx - sh * vz, "vz": sh * vx + ch * vz}
        px, pz = self.path.point(s0)
        nx, nz = self.path.normal(s0)
        return {"x": self.origin[0] + px + offset * nx, "z": self.origin[1] + pz + offset * nz,
                "theta": HOVER_PITCH, "vx": 0.0, "vz": 0.0, "q": 0.0}

    def sample_initial_state(self, rng):
        noise = self.config.reset_noise
        scale, turn = noise.get("offset", 0.0), noise.get("heading", 0.0)
        offset = self.config.start_offset + float(rng.uniform(-scale, scale))  # drawn first, as before headings
        heading = float(rng.uniform(-turn, turn)) if "heading" in noise else 0.0
        return self._start_state(offset, heading)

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
        return {**self._memory(s, self._project(xp, s.x, s.z, None), 0.0 * s.x),  # a global search
                **start_hold(xp, s)}

    def update_episode(self, xp, t, s, ep):
        p = self._project(xp, s.x, s.z, ep["s"])
        length = self.path.length
        half = 0.5 * length
        ds = xp.mod(p.s - ep["s"] + half, length) - half
        ep_new = self._memory(s, p, ep["laps"] + ds / length)
        return {**ep_new, **update_hold(xp, t, self.goal(xp, t, s, ep_new), ep)}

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

    def goal(self, xp, t, s, ep):
        """One full lap done and within ``success_distance`` of the path at this instant."""
        return (xp.abs(ep["laps"]) >= 1.0) & (xp.abs(ep["distance"]) < self.config.success_distance)

    def is_success(self, xp, t, s, ep):
        return held(xp, t, self.goal(xp, t, s, ep), ep, self.config.success_hold)

    def reference_geometry(self, start, ep, control_dt):
        s = np.linspace(0.0, self.path.length, PATH_POINTS)
        return ReferenceGeometry(polylines=(("path", self.path.point(s) + np.asarray(self.origin)),))


register_task(PathFollowingTask)
