"""Test configuration: the tests' own modules (``reference_model``) are importable from every test,
and ``tailsitter`` is imported before any test module imports ``mujoco`` (so that off-screen
rendering gets MuJoCo's EGL backend on a machine without a display, whatever the test order)."""

import sys
from pathlib import Path

import tailsitter  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)

sys.path.insert(0, str(Path(__file__).parent))
