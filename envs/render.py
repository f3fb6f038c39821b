"""Off-screen rendering with MuJoCo's ``Renderer`` (EGL or OSMesa on a headless machine).

The GL backend is chosen by the ``MUJOCO_GL`` environment variable, which must be set before
``mujoco`` is first imported; ``import tailsitter`` sets it to ``egl`` when there is no display
and the variable is unset.
"""

from __future__ import annotations

import mujoco
import numpy as np


class OffscreenRenderer:
    """Renders RGB frames (height, width, 3) uint8 from a named camera."""

    def __init__(self, model: mujoco.MjModel, width: int, height: int, camera: str = "chase"):
        if width <= 0 or height <= 0:
            raise ValueError(f"render size must be positive, got {width}x{height}")
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
            names = [model.camera(i).name for i in range(model.ncam)]
            raise ValueError(f"unknown camera {camera!r}; the model has {names}")
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
        self._renderer = mujoco.Renderer(model, height=height, width=width)
        self._camera = camera

    def render(self, data: mujoco.MjData) -> np.ndarray:
        self._renderer.update_scene(data, camera=self._camera)
        return self._renderer.render().copy()

    def close(self) -> None:
        self._renderer.close()
