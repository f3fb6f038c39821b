"""The aircraft as Rerun sees it: MuJoCo's quaternions in Rerun's order, the pitch attitude,
and the airframe's MuJoCo geoms as Rerun archetypes (body frame, metres)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def mujoco_to_rerun_quaternion(wxyz) -> tuple[float, float, float, float]:
    """MuJoCo quaternion (w, x, y, z) -> Rerun's (x, y, z, w)."""
    w, x, y, z = (float(v) for v in wxyz)
    return x, y, z, w


def pitch_quaternion_wxyz(theta: float) -> tuple[float, float, float, float]:
    """Body orientation for pitch θ [rad] in MuJoCo's (w, x, y, z): the hinge turns about world -y."""
    half = 0.5 * theta
    return math.cos(half), 0.0, -math.sin(half), 0.0


def _geoms(model):
    """(name, type, size, body-frame position, body-frame quaternion wxyz, colour 0-255) of every
    visual geom of the ``aircraft`` body."""
    body = model.body("aircraft").id
    out = []
    for i in range(model.ngeom):
        if model.geom_bodyid[i] != body:
            continue
        matid = model.geom_matid[i]
        rgba = model.mat_rgba[matid] if matid >= 0 else model.geom_rgba[i]
        out.append((model.geom(i).name or f"geom{i}", int(model.geom_type[i]), model.geom_size[i].astype(float),
                    model.geom_pos[i].astype(float), model.geom_quat[i].astype(float),
                    [int(round(255 * float(c))) for c in rgba]))
    return out


def snapshot_archetypes(model, poses, scale: float = 1.0) -> dict[str, Any]:
    """The aircraft drawn at each of ``poses`` ((x, z, θ) [m, m, rad], world frame), enlarged
    ``scale`` times about its centre of mass, as one archetype per kind of shape (``boxes``,
    ``capsules``, ``cylinders``, ``ellipsoids``; every instance in world coordinates)."""
    import mujoco
    import rerun as rr

    gt = mujoco.mjtGeom
    kinds: dict[str, dict[str, list]] = {}
    geoms = _geoms(model)
    for x, z, theta in poses:
        body_q = np.array(pitch_quaternion_wxyz(theta))
        origin = np.array([x, 0.0, z])
        for _, gtype, size, pos, quat, color in geoms:
            q = np.zeros(4)
            mujoco.mju_mulQuat(q, body_q, quat)
            centre = np.zeros(3)
            mujoco.mju_rotVecQuat(centre, scale * pos, body_q)
            centre += origin
            entry = None
            if gtype == gt.mjGEOM_CAPSULE:
                axis = np.zeros(3)
                mujoco.mju_rotVecQuat(axis, np.array([0.0, 0.0, scale * size[1]]), q)
                entry = kinds.setdefault("capsules", {"translations": [], "lengths": [], "radii": [],
                                                      "quaternions": [], "colors": []})
                entry["translations"].append(centre - axis)
                entry["lengths"].append(2 * scale * size[1])
                entry["radii"].append(scale * size[0])
            elif gtype == gt.mjGEOM_BOX:
                entry = kinds.setdefault("boxes", {"centers": [], "half_sizes": [], "quaternions": [], "colors": []})
                entry["centers"].append(centre)
                entry["half_sizes"].append(scale * size)
            elif gtype == gt.mjGEOM_CYLINDER:
                entry = kinds.setdefault("cylinders", {"centers": [], "lengths": [], "radii": [], "quaternions": [],
                                                       "colors": []})
                entry["centers"].append(centre)
                entry["lengths"].append(2 * scale * size[1])
                entry["radii"].append(scale * size[0])
            elif gtype in (gt.mjGEOM_SPHERE, gt.mjGEOM_ELLIPSOID):
                entry = kinds.setdefault("ellipsoids", {"centers": [], "half_sizes": [], "quaternions": [],
                                                        "colors": []})
                entry["centers"].append(centre)
                entry["half_sizes"].append(scale * (np.full(3, size[0]) if gtype == gt.mjGEOM_SPHERE else size))
            if entry is not None:
                entry["quaternions"].append(mujoco_to_rerun_quaternion(q))
                entry["colors"].append(color)
    makers = {"boxes": rr.Boxes3D, "capsules": rr.Capsules3D, "cylinders": rr.Cylinders3D, "ellipsoids": rr.Ellipsoids3D}
    return {kind: makers[kind](**fields, fill_mode="solid") for kind, fields in kinds.items()}


def aircraft_geometry(model) -> list[tuple[str, Any]]:
    """Rerun archetypes of every geom of the ``aircraft`` body, in the body frame."""
    import mujoco
    import rerun as rr

    body = model.body("aircraft").id
    out = []
    gt = mujoco.mjtGeom
    for i in range(model.ngeom):
        if model.geom_bodyid[i] != body:
            continue
        name = model.geom(i).name or f"geom{i}"
        size = model.geom_size[i]
        pos = model.geom_pos[i].astype(float)
        quat = mujoco_to_rerun_quaternion(model.geom_quat[i])
        matid = model.geom_matid[i]
        rgba = model.mat_rgba[matid] if matid >= 0 else model.geom_rgba[i]
        color = [int(round(255 * float(c))) for c in rgba]
        gtype = model.geom_type[i]
        if gtype == gt.mjGEOM_CAPSULE:
            # Rerun's capsule starts at its translation and runs along local +z; MuJoCo's is centred.
            axis = np.zeros(3)
            mujoco.mju_rotVecQuat(axis, np.array([0.0, 0.0, float(size[1])]), model.geom_quat[i])
            arch = rr.Capsules3D(lengths=[2 * size[1]], radii=[size[0]], translations=[pos - axis],
                                 quaternions=[quat], colors=[color], fill_mode="solid")
        elif gtype == gt.mjGEOM_BOX:
            arch = rr.Boxes3D(half_sizes=[size], centers=[pos], quaternions=[quat], colors=[color], fill_mode="solid")
        elif gtype == gt.mjGEOM_CYLINDER:
            arch = rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], centers=[pos], quaternions=[quat],
                                  colors=[color], fill_mode="solid")
        elif gtype == gt.mjGEOM_SPHERE:
            arch = rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], centers=[pos], colors=[color], fill_mode="solid")
        elif gtype == gt.mjGEOM_ELLIPSOID:
            arch = rr.Ellipsoids3D(half_sizes=[size], centers=[pos], quaternions=[quat], colors=[color], fill_mode="solid")
        else:
            continue
        out.append((name, arch))
    return out
