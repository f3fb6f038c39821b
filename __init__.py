"""tailsitter: MuJoCo simulation environments for tail-sitter VTOL aircraft.

``import tailsitter`` registers the Gymnasium ids ``TailSitter/Hover-v0``,
``TailSitter/Transition-v0``, ``TailSitter/Recovery-v0``, ``TailSitter/PathFollowing-v0`` and
``TailSitter/Landing-v0``.
On a machine without a display it also selects MuJoCo's EGL backend for off-screen rendering
(``MUJOCO_GL=egl``) unless ``MUJOCO_GL`` is already set; import tailsitter before mujoco for that.
"""

import os as _os

if not _os.environ.get("DISPLAY") and "MUJOCO_GL" not in _os.environ:
    _os.environ["MUJOCO_GL"] = "egl"

from tailsitter.envs import register_envs as _register_envs  # noqa: E402

__version__ = "0.1.0"

_register_envs()
