"""Off-screen video: frame count, size and rate of the MP4, the aircraft in frame, RecordVideo."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tailsitter  # noqa: F401, I001  (first: selects EGL before mujoco is imported, when headless)
from tailsitter.controllers.registry import make_policy
from tailsitter.envs.viewers.render import OffscreenRenderer
from tailsitter.controllers.recorded_flights import record_video
from tailsitter.envs.viewers.video import VideoRecorder, real_time_frame_skip

imageio = pytest.importorskip("imageio.v2")

W, H = 160, 96


def wing_pixels(frame: np.ndarray, centre_fraction: float = 0.5) -> int:
    """Pixels of the wing's yellow (0.95, 0.78, 0.12) in the central part of the frame.

    Neither the sky (blue-white), the ground (green) nor the overlays (blue trail, magenta
    reference, orange thrust (green/red ratio 0.55), green, red and dark arrows) are this yellow
    (green/red ratio 0.82, little blue), lit or shaded.
    """
    h, w, _ = frame.shape
    dh, dw = int(h * centre_fraction / 2), int(w * centre_fraction / 2)
    crop = frame[h // 2 - dh: h // 2 + dh, w // 2 - dw: w // 2 + dw].astype(int)
    r, g, b = crop[..., 0], crop[..., 1], crop[..., 2]
    return int(np.sum((r > 120) & (g > 0.68 * r) & (g < 0.95 * r) & (b < 0.45 * r)))


def read_video(path):
    reader = imageio.get_reader(str(path))
    meta = reader.get_meta_data()
    frames = [f for f in reader]
    reader.close()
    return frames, meta


def hover(env):
    af = env.unwrapped.airframe
    return np.array([af.mass * af.gravity, 0.0])


def test_real_time_frame_skip():
    assert real_time_frame_skip(0.02, 30.0) == 2
    assert real_time_frame_skip(0.02, 50.0) == 1
    assert real_time_frame_skip(0.01, 30.0) == 4
    assert real_time_frame_skip(0.02, 1000.0) == 1
    for dt, fps in ((0.02, 30.0), (0.004, 24.0), (0.05, 10.0)):
        k = real_time_frame_skip(dt, fps)
        assert 1.0 / (k * dt) <= fps + 1e-9 and (k == 1 or 1.0 / ((k - 1) * dt) > fps)
    with pytest.raises(ValueError):
        real_time_frame_skip(0.0, 30.0)


def test_video_frames_size_rate_and_aircraft(tmp_path):
    path = tmp_path / "hover.mp4"
    env = VideoRecorder(gym.make("TailSitter/Hover-v0", duration=0.4, wind="calm"), path, width=W, height=H, max_fps=25.0)
    for seed in (0, 1):
        env.reset(seed=seed)
        done = False
        while not done:
            _, _, terminated, truncated, _ = env.step(hover(env))
            done = terminated or truncated
    env.close()
    # 20 steps per episode, a frame at the reset and every 2nd step: 11 frames per episode
    assert env.video.frame_skip == 2 and env.video.frames == 22
    frames, meta = read_video(path)
    assert len(frames) == 22
    assert frames[0].shape == (H, W, 3)
    assert meta["fps"] == pytest.approx(25.0)
    assert meta["duration"] == pytest.approx(22 / 25.0, abs=0.05)  # real time: 2 x 0.44 s of frames
    for frame in frames:
        assert frame.std() > 10.0  # not blank
        assert wing_pixels(frame) > 15, "the aircraft's yellow wing is in the middle of every frame"


def test_aircraft_visible_and_chase_camera_follows_over_a_long_flight():
    env = gym.make("TailSitter/Transition-v0", render_mode="rgb_array", width=W, height=H)
    for x, z in ((0.0, 100.0), (400.0, 120.0), (-50.0, 3.0)):
        env.reset(seed=0, options={"state": {"x": x, "z": z, "theta": 0.3}})
        frame = env.render()
        assert frame.shape == (H, W, 3) and frame.dtype == np.uint8
        assert wing_pixels(frame) > 15, f"aircraft not centred at x = {x} m, z = {z} m"
    # with the aircraft's geoms made invisible, the same frame has no wing pixels
    model = env.unwrapped.sim.model
    body = model.body("aircraft").id
    for i in range(model.ngeom):
        if model.geom_bodyid[i] == body:
            model.geom_matid[i] = -1
            model.geom_rgba[i, 3] = 0.0
    assert wing_pixels(env.render()) == 0
    env.close()


def test_model_camera_and_bad_arguments(tmp_path):
    env = gym.make("TailSitter/Hover-v0")
    env.reset(seed=0)
    sim = env.unwrapped.sim
    renderer = OffscreenRenderer(sim.model, W, H, camera="side")
    frame = renderer.render(sim.data)
    renderer.close()
    assert frame.shape == (H, W, 3) and frame.std() > 10.0
    with pytest.raises(ValueError, match="camera"):
        OffscreenRenderer(sim.model, W, H, camera="nope")
    with pytest.raises(ValueError, match="even"):
        VideoRecorder(env, tmp_path / "x.mp4", width=161, height=96)
    with pytest.raises(ValueError, match="path"):
        VideoRecorder(env, None)
    assert VideoRecorder(env, None, enabled=False).step == env.step


def test_record_video_with_a_policy(tmp_path):
    env = gym.make("TailSitter/Transition-v0", duration=0.2, control_dt=0.004)
    out = record_video(env, make_policy("pucci", env), tmp_path / "t.mp4", width=W, height=H)
    # 50 steps of 4 ms; 25 fps is a frame every 10 steps: the reset frame + 5
    assert out["steps"] == 50 and out["frames"] == 6 and out["fps"] == pytest.approx(25.0)
    frames, meta = read_video(tmp_path / "t.mp4")
    assert len(frames) == 6 and meta["fps"] == pytest.approx(25.0)


def test_gymnasium_record_video(tmp_path):
    pytest.importorskip("moviepy")
    from gymnasium.wrappers import RecordVideo

    env = gym.make("TailSitter/Hover-v0", duration=0.2, render_mode="rgb_array", width=W, height=H)
    env = RecordVideo(env, str(tmp_path / "videos"), episode_trigger=lambda e: True, disable_logger=True)
    env.reset(seed=0)
    steps, done = 0, False
    while not done:
        _, _, terminated, truncated, _ = env.step(hover(env))
        steps += 1
        done = terminated or truncated
    env.close()
    videos = sorted((tmp_path / "videos").glob("*.mp4"))
    assert len(videos) == 1
    frames, meta = read_video(videos[0])
    # RecordVideo takes the reset frame and one per step; moviepy's writer may drop the last one
    assert steps == 10 and len(frames) in (steps, steps + 1)
    assert frames[0].shape == (H, W, 3)
    assert meta["fps"] == pytest.approx(50.0)  # metadata render_fps = 1 / control_dt
    assert all(wing_pixels(f) > 15 for f in frames)


def exact_color_pixels(region: np.ndarray, rgba) -> int:
    rgb = np.array([round(255 * c) for c in rgba[:3]])
    return int(np.sum(np.all(region == rgb, axis=-1)))


def test_legend_names_every_arrow_colour(tmp_path):
    from tailsitter.envs.viewers.flight_scene import COLORS
    from tailsitter.envs.viewers.frame_text import font_size, legend_top
    from tailsitter.envs.viewers.video import FlightVideo

    w, h = 640, 360
    env = gym.make("TailSitter/Hover-v0", wind="calm")
    env.reset(seed=0)
    frames = {}
    for legend in (True, False):
        video = FlightVideo(env, tmp_path / f"legend_{legend}.mp4", width=w, height=h, legend=legend)
        video.on_reset()
        overlay = video.overlay()
        frames[legend] = video.renderer.render(video.sim.data, overlay)
        video.close()
        if legend:
            labels = [label for label, _ in overlay.legend]
    # casau hover: every arrow kind, the target point and the trail
    assert labels == ["thrust", "weight", "lift", "drag", "wind", "velocity", "reference", "path flown"]
    box = (slice(legend_top(h), h // 2 + 60), slice(w - 140, w))  # top right, under the status line
    swatch = font_size(h) ** 2
    for name in ("thrust", "weight", "lift", "drag", "wind", "velocity", "reference", "trail"):
        assert exact_color_pixels(frames[True][box], COLORS[name]) >= 0.8 * swatch, name
        assert exact_color_pixels(frames[False][box], COLORS[name]) < 0.1 * swatch, name
    white = np.all(frames[True][box] == 255, axis=-1).sum()
    assert white > 20 * swatch, "the legend's white background"


def test_legend_and_status_in_the_airframes_units(tmp_path):
    from tailsitter.envs.viewers.video import FlightVideo

    texts = {}
    for env_id in ("TailSitter/PathFollowing-v0", "TailSitter/Hover-v0"):
        env = gym.make(env_id)
        env.reset(seed=0)
        video = FlightVideo(env, tmp_path / "u.mp4", width=W, height=H)
        video.on_reset()
        overlay = video.overlay()
        texts[env_id] = (overlay.text, " ".join(overlay.legend_footer), [label for label, _ in overlay.legend])
        video.close()
    status, footer, labels = texts["TailSitter/PathFollowing-v0"]  # pvtol: Hauser's normalised units
    assert "norm." in status and "m/s" not in status and " s " not in status
    assert "normalised" in footer and " N " not in footer and "m/s" not in footer
    assert "lift" not in labels and "drag" not in labels  # no lifting surfaces, no such arrows
    status, footer, _ = texts["TailSitter/Hover-v0"]
    assert "m/s" in status and " N or" in footer and "m/s" in footer
