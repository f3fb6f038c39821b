"""Test configuration: the tests' own modules (``reference_model``) are importable from every test,
and ``tailsitter`` is imported before any test module imports ``mujoco`` (so that off-screen
rendering gets MuJoCo's EGL backend on a machine without a display, whatever the test order);
``display``: a virtual X display (Xvfb) for the tests of ``render_mode="human"``."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import tailsitter  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)

sys.path.insert(0, str(Path(__file__).parent))

XVFB = shutil.which("Xvfb")


@pytest.fixture(scope="module")
def display():
    """The number of a fresh Xvfb display (1280x800, 24 bit), stopped after the module."""
    if XVFB is None:
        pytest.skip("no Xvfb on this machine (Debian package xvfb, installed by .ci/system-deps.sh)")
    read, write = os.pipe()
    server = subprocess.Popen([XVFB, "-displayfd", str(write), "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
                              pass_fds=(write,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write)
    with os.fdopen(read) as pipe:
        number = pipe.readline().strip()
    if not number:
        server.kill()
        pytest.skip("Xvfb did not start a display")
    yield f":{number}"
    server.terminate()
    server.wait(timeout=10)
