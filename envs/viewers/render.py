"""Off-screen rendering with MuJoCo's ``Renderer`` (EGL or OSMesa on a headless machine).

The GL backend is chosen by the ``MUJOCO_GL`` environment variable, which must be set before
``mujoco`` is first imported; ``import tailsitter`` sets it to ``egl`` when there is no display
and the variable is unset. On a machine without GPU, EGL runs Mesa's llvmpipe (software).

Camera ``"chase"`` is this renderer's tracking camera (:class:`ChaseCamera`): it looks at the
aircraft's centre of mass from behind and to the left, slightly above, so the wing is seen at an
angle and the aircraft stays centred over any distance flown (the MJCF's own ``chase`` camera is
a side view kept for other MuJoCo viewers). Any other name is a camera of the model (``"side"``).

Shadows are off by default: with Mesa's software renderer the 4096² shadow map of the model
costs ~4x the rest of a frame, and at cruise altitude the shadow is out of frame anyway.
``antialias=False`` drops the model's 4x multisampling (``offsamples``, set on the model before
the GL context is made), which makes a 640x360 frame ~3x cheaper in software (measured 32 vs 12 ms).

:class:`Overlay` carries what a frame shows on top of the model: arrows, polylines and points
(what :mod:`.flight_scene` and :mod:`.reference_geometry` describe), the status line and the
colour legend (drawn by :mod:`.frame_text`). This module draws what it is given and knows no task.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from tailsitter.envs.viewers.flight_scene import RGBA, Vec2, line_radius
from tailsitter.envs.viewers.frame_text import draw_legend, draw_status


@dataclass(frozen=True)
class ChaseCamera:
    """Tracking camera: looks at the centre of mass from ``distance`` [m] (None: 8 aircraft radii),
    ``azimuth_deg`` (MuJoCo's: 90 looks along +y, i.e. from the left side) and ``elevation_deg``
    (negative looks down)."""

    distance: float | None = None
    azimuth_deg: float = 60.0
    elevation_deg: float = -12.0

    def __post_init__(self) -> None:
        if self.distance is not None and not (math.isfinite(self.distance) and self.distance > 0):
            raise ValueError(f"ChaseCamera.distance must be a positive number of metres, got {self.distance}")
        for name in ("azimuth_deg", "elevation_deg"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"ChaseCamera.{name} must be finite")

    def distance_for(self, model: mujoco.MjModel) -> float:
        """The camera's distance [m] from the centre of mass for ``model``'s aircraft."""
        return self.distance if self.distance is not None else 8.0 * aircraft_radius(model)

    def eye_offset(self, distance: float) -> tuple[float, float, float]:
        """Camera position minus the point looked at, world (x, y, z) [m], for MuJoCo's free
        camera convention: it looks along (cos el cos az, cos el sin az, sin el)."""
        az, el = math.radians(self.azimuth_deg), math.radians(self.elevation_deg)
        forward = (math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el))
        return tuple(-distance * f for f in forward)  # type: ignore[return-value]


@dataclass
class Overlay:
    """Decorations of one frame, world (x, z) [m] in the flight plane y = 0.

    ``arrows``: (origin, vector, rgba); ``polylines``: (points, rgba); ``points``: (point, rgba);
    ``text``: the status line, top left; ``legend``: (label, rgba) rows and ``legend_footer``
    lines, top right under the status line.
    """

    arrows: list[tuple[Vec2, Vec2, RGBA]] = field(default_factory=list)
    polylines: list[tuple[list[Vec2], RGBA]] = field(default_factory=list)
    points: list[tuple[Vec2, RGBA]] = field(default_factory=list)
    text: str | None = None
    legend: list[tuple[str, RGBA]] = field(default_factory=list)
    legend_footer: tuple[str, ...] = ()


def aircraft_radius(model: mujoco.MjModel) -> float:
    """Radius [m] of the sphere about the body origin that holds the aircraft's geoms."""
    body = model.body("aircraft").id
    radii = [float(np.linalg.norm(model.geom_pos[i]) + model.geom_rbound[i])
             for i in range(model.ngeom) if model.geom_bodyid[i] == body]
    return max(radii) if radii else 1.0


def add_overlay_geoms(scene: mujoco.MjvScene, overlay: Overlay, line_width: float) -> None:
    """Add ``overlay``'s arrows, polylines and points to ``scene`` as decoration geoms (what the
    video and the live window draw): arrows ``2 line_width`` [m] thick, lines ``line_width``,
    points ``4 line_width`` in radius. Geoms beyond the scene's ``maxgeom`` are dropped."""
    w = line_width

    def add(gtype, a, b, rgba, width):
        if scene.ngeom >= scene.maxgeom:
            return
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(geom, gtype, np.zeros(3), np.zeros(3), np.eye(3).ravel(), np.asarray(rgba, dtype=np.float32))
        mujoco.mjv_connector(geom, gtype, width, np.array([a[0], 0.0, a[1]]), np.array([b[0], 0.0, b[1]]))
        geom.category = mujoco.mjtCatBit.mjCAT_DECOR
        scene.ngeom += 1

    for origin, vector, rgba in overlay.arrows:
        if math.hypot(*vector) > 1e-6:
            add(mujoco.mjtGeom.mjGEOM_ARROW, origin, (origin[0] + vector[0], origin[1] + vector[1]), rgba, 2 * w)
    for points, rgba in overlay.polylines:
        for a, b in zip(points[:-1], points[1:]):
            add(mujoco.mjtGeom.mjGEOM_CAPSULE, a, b, rgba, w)
    for point, rgba in overlay.points:
        if scene.ngeom < scene.maxgeom:
            geom = scene.geoms[scene.ngeom]
            mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_SPHERE, np.full(3, 4 * w), np.array([point[0], 0.0, point[1]]),
                                np.eye(3).ravel(), np.asarray(rgba, dtype=np.float32))
            geom.category = mujoco.mjtCatBit.mjCAT_DECOR
            scene.ngeom += 1


class OffscreenRenderer:
    """Renders RGB frames (height, width, 3) uint8 from the chase camera or a named model camera."""

    def __init__(self, model: mujoco.MjModel, width: int, height: int, camera: str = "chase",
                 chase: ChaseCamera | None = None, shadows: bool = False, antialias: bool = True):
        if width <= 0 or height <= 0:
            raise ValueError(f"render size must be positive, got {width}x{height}")
        self._free: mujoco.MjvCamera | None = None
        if camera == "chase":
            chase = chase or ChaseCamera()
            self._free = mujoco.MjvCamera()
            self._free.type = mujoco.mjtCamera.mjCAMERA_FREE
            self._free.distance = chase.distance_for(model)
            self._free.azimuth = chase.azimuth_deg
            self._free.elevation = chase.elevation_deg
        elif mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
            names = ["chase"] + [model.camera(i).name for i in range(model.ncam) if model.camera(i).name != "chase"]
            raise ValueError(f"unknown camera {camera!r}; expected one of {names}")
        if not antialias:  # multisampling is ~2/3 of a frame's cost in Mesa's software renderer
            model.vis.quality.offsamples = 0
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
        try:
            self._renderer = mujoco.Renderer(model, height=height, width=width)
        except mujoco.FatalError as e:
            import os

            raise RuntimeError(
                f"MuJoCo could not create an OpenGL context (MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}): {e}. "
                "On a machine without display use MUJOCO_GL=egl (or osmesa), set before mujoco is first "
                "imported; `import tailsitter` before `import mujoco` does that. EGL needs the Debian "
                "packages of .ci/system-deps.sh."
            ) from e
        self._renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = bool(shadows)
        self._camera = camera
        self._qpos_adr = model.jnt_qposadr[model.joint("x").id], model.jnt_qposadr[model.joint("z").id]
        self._line_width = line_radius(aircraft_radius(model))
        self.width, self.height = width, height

    def render(self, data: mujoco.MjData, overlay: Overlay | None = None) -> np.ndarray:
        """The frame of ``data`` (height, width, 3) uint8, with ``overlay`` drawn on it."""
        if self._free is not None:
            self._free.lookat[:] = (data.qpos[self._qpos_adr[0]], 0.0, data.qpos[self._qpos_adr[1]])
            self._renderer.update_scene(data, camera=self._free)
        else:
            self._renderer.update_scene(data, camera=self._camera)
        if overlay is not None:
            self._decorate(overlay)
        frame = self._renderer.render().copy()
        if overlay is not None and overlay.text:
            frame = draw_status(frame, overlay.text)
        if overlay is not None and (overlay.legend or overlay.legend_footer):
            frame = draw_legend(frame, overlay.legend, overlay.legend_footer)
        return frame

    def _decorate(self, overlay: Overlay) -> None:
        add_overlay_geoms(self._renderer.scene, overlay, self._line_width)

    def close(self) -> None:
        """Free the GL context."""
        self._renderer.close()
