"""Path following (Consolini et al.): follow a closed path, traversing it (config, task, batch)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from tailsitter.envs.frames import HOVER_PITCH
from tailsitter.envs.physics.airframes import Airframe
from tailsitter.envs.tasks.base import RewardWeights, State, Task, TaskBatch

# --- Path following --------------------------------------------------------------------------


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


def progress_reward(config: PathFollowingConfig, path_speed):
    """The progress term for ``path_speed`` ds/dt [m/s] (a float or an array): ``progress_weight``
    times the speed along the path, capped at ``progress_speed_cap``, in the config's direction."""
    cap = config.progress_speed_cap
    if config.progress_direction == 0:
        return config.progress_weight * np.minimum(np.abs(path_speed), cap)
    return config.progress_weight * np.clip(config.progress_direction * path_speed, -cap, cap)


class PathFollowingTask(Task):
    """``TailSitter/PathFollowing-v0``: follow a closed path, traversing it.

    Task block: ``path_distance`` (signed distance to the closest point, positive to the left
    of travel) [m], ``path_distance_rate`` [m/s], ``path_progress`` (arc length / length, in
    [0, 1)), ``path_speed`` (ds/dt) [m/s], ``path_tangent_cos``, ``path_tangent_sin`` (unit
    tangent at the closest point).
    """

    name = "path_following"
    reset_noise_keys = ("offset",)
    observation_names = (
        "path_distance",
        "path_distance_rate",
        "path_progress",
        "path_speed",
        "path_tangent_cos",
        "path_tangent_sin",
    )

    def __init__(self, airframe: Airframe, config: PathFollowingConfig | None = None):
        from tailsitter.envs.tasks.paths import make_path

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
        self.origin = (0.0, self.config.altitude)
        self._manifold = None
        if start == "manifold":
            from tailsitter.envs.tasks.roll_manifold import RollDynamicsManifold

            mu_over_eps = (1.0 / airframe.inertia_yy) / (airframe.torque_force_coupling / airframe.mass)
            self._manifold = RollDynamicsManifold(self.path, mu_over_eps, airframe.gravity)
        self._s_guess: float | None = None
        self._laps = 0.0
        self._last_s: float | None = None
        self._projection = None
        self._projected_state = None

    def default_state(self):
        return self._start_state(self.config.start_offset)

    def _start_state(self, offset: float) -> dict[str, float]:
        c = self.config
        s0 = self.path.theta0 if c.start_progress is None else c.start_progress * self.path.length
        if self._manifold is not None:
            from tailsitter.envs.tasks.roll_manifold import manifold_start_state

            return manifold_start_state(self._manifold, s0, offset, c.start_energy_margin, self.origin)
        px, pz = self.path.point(s0)
        nx, nz = self.path.normal(s0)
        return {
            "x": self.origin[0] + px + offset * nx,
            "z": self.origin[1] + pz + offset * nz,
            "theta": HOVER_PITCH,
            "vx": 0.0,
            "vz": 0.0,
            "q": 0.0,
        }

    def sample_initial_state(self, rng):
        scale = self.config.reset_noise.get("offset", 0.0)
        return self._start_state(self.config.start_offset + float(rng.uniform(-scale, scale)))

    def start_bounds(self):
        scale = self.config.reset_noise.get("offset", 0.0)
        offsets = self.config.start_offset + np.linspace(-scale, scale, 33)
        return min(self._start_state(float(o))["z"] for o in offsets), HOVER_PITCH, HOVER_PITCH

    def reset(self, state):
        self._s_guess = None
        self._last_s = None
        self._laps = 0.0
        self._projection = None
        self._project(state)

    def _project(self, state: State):
        p = self.path.project(state.x - self.origin[0], state.z - self.origin[1], self._s_guess)
        self._s_guess = p.s
        if self._last_s is not None:
            ds = p.s - self._last_s
            half = 0.5 * self.path.length
            ds = (ds + half) % self.path.length - half
            self._laps += ds / self.path.length
        self._last_s = p.s
        self._projection = p
        self._projected_state = state
        return p

    def observation(self, t, state):
        p = self._projection
        if state is not self._projected_state:  # a measured (noisy) state: project its own position
            p = self.path.project(state.x - self.origin[0], state.z - self.origin[1], p.s)
        tx, tz = p.tangent
        nx, nz = p.normal
        vx, vz = state.vx, state.vz
        # ds/dt of the closest point: v·t / (1 - κ d) (Frenet frame, d positive to the left).
        denom = 1.0 - p.curvature * p.signed_distance
        path_speed = (vx * tx + vz * tz) / denom if abs(denom) > 1e-9 else 0.0
        return [p.signed_distance, vx * nx + vz * nz, p.s / self.path.length, path_speed, tx, tz]

    def advance(self, state: State) -> None:
        """Update the projection after a step (called once per control step)."""
        self._project(state)

    @property
    def laps(self) -> float:
        """Signed number of laps travelled since reset."""
        return self._laps

    def tracking_error(self, t, state):
        return abs(self._projection.signed_distance)

    def reward_terms(self, t, state, effort):
        w = self.config.weights
        obs = self.observation(t, state)
        return {
            "alive": w.alive,
            "position": -w.position * abs(obs[0]),
            "velocity": -w.velocity * abs(obs[1]),
            "progress": float(progress_reward(self.config, obs[3])),
            "effort": -w.effort * effort,
        }

    def is_success(self, t, state):
        return abs(self._laps) >= 1.0 and self.tracking_error(t, state) < self.config.success_distance


class PathFollowingBatch(TaskBatch):
    """:class:`PathFollowingTask` for ``n`` aircraft: each keeps its projection on the path and its laps."""

    def __init__(self, task: PathFollowingTask, n: int):
        super().__init__(task, n)
        self.path = task.path
        self.origin = task.origin
        self.s = np.zeros(self.n)
        self.laps = np.zeros(self.n)
        self.distance = np.zeros(self.n)
        self.curvature = np.zeros(self.n)
        self.tangent = np.zeros((self.n, 2))
        self.normal = np.zeros((self.n, 2))

    def reset(self, ids, states):
        for i, state in zip(np.asarray(ids).tolist(), states):  # a global search, as the scalar reset
            p = self.path.project(state[0] - self.origin[0], state[1] - self.origin[1], None)
            self.s[i], self.laps[i], self.distance[i], self.curvature[i] = p.s, 0.0, p.signed_distance, p.curvature
            self.tangent[i], self.normal[i] = p.tangent, p.normal

    def _project(self, states, s_guess):
        return self.path.project_many(states[:, 0] - self.origin[0], states[:, 1] - self.origin[1], s_guess)

    def advance(self, states):
        p = self._project(states, self.s)
        length = self.path.length
        half = 0.5 * length
        ds = np.mod(p["s"] - self.s + half, length) - half
        self.laps += ds / length
        self.s, self.distance, self.curvature = p["s"], p["signed_distance"], p["curvature"]
        self.tangent, self.normal = p["tangent"], p["normal"]

    def _frenet(self, states, measured: bool):
        """(distance, tangent, normal, curvature, s): the true states' projection, or that of
        ``measured`` (noisy) states, warm-started at it."""
        if not measured:
            return self.distance, self.tangent, self.normal, self.curvature, self.s
        p = self._project(states, self.s)
        return p["signed_distance"], p["tangent"], p["normal"], p["curvature"], p["s"]

    def observation(self, t, states, measured: bool = False):
        d, tangent, normal, curvature, s = self._frenet(states, measured)
        vx, vz = states[:, 3], states[:, 4]
        denom = 1.0 - curvature * d
        along = vx * tangent[:, 0] + vz * tangent[:, 1]
        safe = np.abs(denom) > 1e-9
        path_speed = np.where(safe, along / np.where(safe, denom, 1.0), 0.0)
        return np.column_stack([d, vx * normal[:, 0] + vz * normal[:, 1], s / self.path.length, path_speed,
                                tangent[:, 0], tangent[:, 1]])

    def tracking_error(self, t, states):
        return np.abs(self.distance)

    def reward_terms(self, t, states, effort):
        w = self.config.weights
        obs = self.observation(t, states)
        return {
            "alive": np.full(self.n, w.alive),
            "position": -w.position * np.abs(obs[:, 0]),
            "velocity": -w.velocity * np.abs(obs[:, 1]),
            "progress": progress_reward(self.config, obs[:, 3]),
            "effort": -w.effort * effort,
        }

    def is_success(self, t, states):
        return (np.abs(self.laps) >= 1.0) & (self.tracking_error(t, states) < self.config.success_distance)


PathFollowingTask.batch_class = PathFollowingBatch
