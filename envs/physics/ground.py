"""How deep an aircraft's collision geoms reach into the ground (z = 0) at a given pose.

A start whose airframe is inside the ground would be thrown out by the contact solver on the
first step (a violent, unphysical kick); the envs refuse such starts with this measure. The pose
is the model's own ``qpos``: x, z [m] of the body frame (the centre of mass), pitch θ [rad]
(project frame, world x forward, z up). Evaluated by MuJoCo's own collision detection on a
private ``MjData``: kinematics and collision only, no dynamics, the env's data untouched.
"""

from __future__ import annotations

import mujoco
import numpy as np

PENETRATION_TOLERANCE = 1e-3
"""Depth [m] up to which a start counts as resting on the ground rather than inside it."""


class GroundClearance:
    """Penetration depth of one single-aircraft model's collision geoms into the ground plane."""

    def __init__(self, model: mujoco.MjModel):
        if model.nq != 3:
            raise ValueError(f"expected a single-aircraft model (qpos = x, z, theta), got nq = {model.nq}")
        self.model = model
        self._data = mujoco.MjData(model)

    def depth(self, z: float, theta: float) -> float:
        """Deepest penetration [m] (>= 0) with the centre of mass at altitude ``z`` [m] and pitch
        ``theta`` [rad]; 0 when the airframe is clear of the ground."""
        data = self._data
        data.qpos[:] = (0.0, z, theta)  # the ground is a plane: x does not matter
        mujoco.mj_kinematics(self.model, data)
        mujoco.mj_collision(self.model, data)
        if data.ncon == 0:
            return 0.0
        return max(0.0, -float(np.min(data.contact.dist[: data.ncon])))

    def deepest(self, z: float, thetas) -> tuple[float, float]:
        """``(depth [m], theta [rad])``: the deepest penetration at altitude ``z`` over ``thetas``."""
        return max((self.depth(z, float(th)), float(th)) for th in thetas)

    def check_start(self, z: float, theta: float) -> None:
        """``ValueError`` when a start at altitude ``z`` [m], pitch ``theta`` [rad] is inside the ground."""
        depth = self.depth(z, theta)
        if depth > PENETRATION_TOLERANCE:
            raise ValueError(f"initial state z = {z!r} m, theta = {theta!r} rad puts the airframe {depth:.3f} m "
                             f"into the ground (z is its centre of mass; at this pitch it reaches {z + depth:.3f} m "
                             "below it)")

    def check_start_bounds(self, task: str, z: float, theta_low: float, theta_high: float) -> None:
        """``ValueError`` when some start of a task's distribution, down to altitude ``z`` [m] with
        pitch in [``theta_low``, ``theta_high``] [rad], is inside the ground (33 pitches checked)."""
        depth, theta = self.deepest(z, np.linspace(theta_low, theta_high, 33))
        if depth > PENETRATION_TOLERANCE:
            raise ValueError(f"{task}: starts reach down to z = {z:.3f} m (the altitude less any reset_noise['z']), "
                             f"where the airframe at pitch {theta:.3f} rad is {depth:.3f} m into the ground; "
                             "raise the altitude or lower reset_noise['z']")
