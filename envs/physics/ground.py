"""How far an aircraft's collision geoms are from the ground (z = 0) at a given pose.

A start whose airframe is inside the ground would be thrown out by the contact solver on the
first step (a violent, unphysical kick); the envs refuse such starts with :meth:`GroundClearance.depth`,
MuJoCo's own collision detection on a private ``MjData`` (kinematics and collision only, the
env's data untouched). :meth:`GroundClearance.clearance` is the same geometry in closed form,
written once for floats and arrays (:mod:`tailsitter.envs.xp`): the height of the aircraft's
lowest point above the ground, what a task that lands reads. The pose is the model's own
``qpos``: x, z [m] of the body frame (the centre of mass), pitch θ [rad] (project frame, world x
forward, z up); a body point (b_x, b_z) is at world height ``z + b_x sin θ + b_z cos θ``.
"""

from __future__ import annotations

import mujoco
import numpy as np

PENETRATION_TOLERANCE = 1e-3
"""Depth [m] up to which a start counts as resting on the ground rather than inside it."""


def _lowest_terms(model: mujoco.MjModel) -> list[tuple]:
    """The aircraft's collision geoms as terms ``(b_x, b_z, radius, half_axes)``: the body x-z
    coordinates of the points whose height decides a geom's lowest point (a sphere's centre, a
    capsule's two segment ends, a box's centre), the radius below them, and for a box the body x-z
    components of its half-axes (their heights add as |h_x sin θ + h_z cos θ|)."""
    centres = []
    body = model.body("aircraft").id
    for g in range(model.ngeom):
        if model.geom_bodyid[g] != body or not model.geom_contype[g]:
            continue
        kind, size, pos = model.geom_type[g], model.geom_size[g], model.geom_pos[g]
        axes = np.empty(9)
        mujoco.mju_quat2Mat(axes, model.geom_quat[g])
        axes = axes.reshape(3, 3)  # columns: the geom's axes in the body frame
        if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
            centres.append((float(pos[0]), float(pos[2]), float(size[0]), ()))
        elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
            half = size[1] * axes[:, 2]
            for sign in (1.0, -1.0):
                centres.append((float(pos[0] + sign * half[0]), float(pos[2] + sign * half[2]), float(size[0]), ()))
        elif kind == mujoco.mjtGeom.mjGEOM_BOX:
            half_axes = tuple((float(size[k] * axes[0, k]), float(size[k] * axes[2, k])) for k in range(3))
            centres.append((float(pos[0]), float(pos[2]), 0.0, half_axes))
        else:
            raise ValueError(f"ground clearance: geom {model.geom(g).name!r} of type {kind} is not a sphere, "
                             "capsule or box")
    return centres


class GroundClearance:
    """Penetration depth of one single-aircraft model's collision geoms into the ground plane,
    and the height of its lowest point above it (:meth:`clearance`)."""

    def __init__(self, model: mujoco.MjModel):
        if model.nq != 3:
            raise ValueError(f"expected a single-aircraft model (qpos = x, z, theta), got nq = {model.nq}")
        self.model = model
        self._data = mujoco.MjData(model)
        self._geoms = _lowest_terms(model)

    def __getstate__(self) -> dict:
        return {"model": self.model}

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["model"])

    def clearance(self, xp, z, theta):
        """Height [m] of the airframe's lowest point above the ground with the centre of mass at
        altitude ``z`` [m] and pitch ``theta`` [rad] (negative: that far into it), written once
        (``xp``: floats or arrays)."""
        s, c = xp.sin(theta), xp.cos(theta)
        lowest = None
        for bx, bz, radius, half_axes in self._geoms:
            height = bx * s + bz * c - radius
            for hx, hz in half_axes:
                height = height - xp.abs(hx * s + hz * c)
            lowest = height if lowest is None else xp.minimum(lowest, height)
        return z + lowest

    def resting_altitude(self, theta: float) -> float:
        """The centre of mass's altitude [m] when the airframe at pitch ``theta`` [rad] touches the
        ground (its lowest point at z = 0)."""
        from tailsitter.envs.xp import FLOATS

        return -self.clearance(FLOATS, 0.0, theta)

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
