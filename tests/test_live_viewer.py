"""render_mode="human": MuJoCo's passive viewer on a virtual X display (Xvfb), screenshots read back.

The window runs in a subprocess with ``DISPLAY`` set to an Xvfb server of this test (the test
process itself renders off-screen with EGL). Skipped with a reason where no Xvfb can be started.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import gymnasium as gym
import numpy as np
import pytest

from tailsitter.envs.viewers.flight_scene import COLORS

FLY = textwrap.dedent("""
    import json, sys, time
    import gymnasium as gym
    import numpy as np
    import tailsitter
    from PIL import ImageGrab

    env = gym.make("TailSitter/Hover-v0", render_mode="human", wind="calm")
    obs, info = env.reset(seed=0)
    live = env.unwrapped._live
    weight = env.unwrapped.airframe.weight
    start = time.perf_counter()
    for _ in range(25):                                   # 0.5 s of flight at 20 ms
        obs, reward, terminated, truncated, info = env.step(np.array([1.3 * weight, 0.0]))
    wall = time.perf_counter() - start
    assert env.render() is None
    time.sleep(2.0)                                       # the window draws the last instant
    shot = np.asarray(ImageGrab.grab(xdisplay=sys.argv[1]).convert("RGB"))
    np.save(sys.argv[2], shot)
    running = live.is_running
    env.close()
    print(json.dumps({"wall": wall, "sim": env.unwrapped.time, "frames": live.frames, "running": running,
                      "closed": not live.is_running, "status": live.scene.status()}))
""")


def colour_pixels(image: np.ndarray, rgba, tolerance: int = 40) -> int:
    """Pixels within ``tolerance`` (per channel, 0-255) of ``rgba``'s colour."""
    target = np.array([round(255 * c) for c in rgba[:3]])
    return int(np.sum(np.all(np.abs(image.astype(int) - target) <= tolerance, axis=-1)))


def test_the_window_follows_the_flight_with_the_videos_arrows(display, tmp_path):
    shot = tmp_path / "shot.npy"
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    run = subprocess.run([sys.executable, "-c", FLY, display, str(shot)], env={**env, "DISPLAY": display},
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout.strip().splitlines()[-1])
    assert result["running"] and result["closed"], "the window was open, and env.close() closed it"
    assert result["sim"] == pytest.approx(0.5)
    assert result["wall"] >= 0.45, "real time: 0.5 s of flight took at least ~0.5 s"
    assert 2 <= result["frames"] <= 27, "drawn at the resets and steps, at most 60 per second"
    assert result["status"].startswith("episode 0   t  0.50 s")
    image = np.load(shot)
    h, w, _ = image.shape
    window = image[: 2 * h // 3, : 2 * w // 3]  # the viewer's window: 2/3 of the screen, top left
    assert window.std() > 10, "the window shows the scene"
    r, g, b = (window[..., i].astype(int) for i in range(3))
    yellow = (r > 120) & (g > 0.68 * r) & (g < 0.95 * r) & (b < 0.45 * r)
    centre = yellow[window.shape[0] // 4: 3 * window.shape[0] // 4, window.shape[1] // 4: 3 * window.shape[1] // 4]
    assert centre.sum() > 200, "the tracking camera keeps the aircraft's yellow wing in the middle"
    for kind in ("thrust", "reference"):  # the video's arrows and target point, in the video's colours
        assert colour_pixels(window, COLORS[kind]) > 30, kind
    assert colour_pixels(window, COLORS["weight"], tolerance=12) > 30, "weight"


def test_human_mode_without_a_display_says_what_is_missing(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    env = gym.make("TailSitter/Hover-v0", render_mode="human")
    assert env.unwrapped.render_mode == "human" and "human" in env.metadata["render_modes"]
    with pytest.raises(RuntimeError, match="DISPLAY is not set.*rgb_array"):
        env.reset(seed=0)
    with pytest.raises(ValueError, match="render_mode"):
        gym.make_vec("TailSitter/Hover-v0", num_envs=2, vectorization_mode="vector_entry_point", render_mode="human")
