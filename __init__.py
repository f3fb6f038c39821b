"""tailsitter: MuJoCo simulation environments for tail-sitter VTOL aircraft.

``import tailsitter`` registers the Gymnasium ids ``TailSitter/Hover-v0``,
``TailSitter/Transition-v0``, ``TailSitter/Recovery-v0`` and ``TailSitter/PathFollowing-v0``.
"""

from tailsitter.envs import register_envs as _register_envs

__version__ = "0.1.0"

_register_envs()
