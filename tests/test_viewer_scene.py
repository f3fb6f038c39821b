"""What the viewers draw, before any viewer: arrows (flight_scene), the tasks' references
(each task's reference_geometry and reference_values, through the env) and unit labels (units)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import tailsitter  # noqa: F401, I001  (first: selects EGL before mujoco is imported, when headless)
from tailsitter.envs.viewers.flight_scene import COLORS, LEGEND, ArrowScales, arrow_kinds, flight_vectors, rgb8
from tailsitter.envs.tasks.reference import PATH_POINTS
from tailsitter.envs.units import NORMALISED, SI, unit_labels


def made(env_id, **kwargs):
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    return env.unwrapped


def test_arrows_are_the_simulators_forces_at_their_points():
    base = made("TailSitter/Hover-v0", wind={"type": "constant", "vx": -6.0})
    sim = base.sim
    for _ in range(5):
        base.step(np.array([0.8 * base.airframe.weight, 0.5]))
    scales = ArrowScales(force=0.01, velocity=0.1)
    arrows = flight_vectors(sim, scales)
    assert set(arrows) == set(arrow_kinds(base.airframe)) == {"thrust", "weight", "lift", "drag", "wind", "velocity"}
    x, z, th, vx, vz, _ = sim.state_tuple()
    nose = base.airframe.geometry.nose_x
    (origin, vector), = arrows["thrust"]
    assert np.allclose(origin, (x + nose * math.cos(th), z + nose * math.sin(th)))
    assert np.allclose(vector, (0.01 * sim.applied_thrust * math.cos(th), 0.01 * sim.applied_thrust * math.sin(th)))
    assert sim.applied_thrust > 0
    assert np.allclose(arrows["weight"][0][1], (0.0, -0.01 * base.airframe.weight))
    forces = sim.surface_forces()
    assert len(arrows["lift"]) == len(arrows["drag"]) == len(forces) == 2  # casau: wing and stabiliser
    for f, (lo, lv), (do, dv) in zip(forces, arrows["lift"], arrows["drag"]):
        assert lo == do == f.point
        assert np.allclose(lv, 0.01 * np.array(f.lift)) and np.allclose(dv, 0.01 * np.array(f.drag))
        assert abs(np.dot(lv, dv)) <= 1e-9 * (1 + np.linalg.norm(lv) * np.linalg.norm(dv))  # lift ⟂ drag
    assert np.allclose(arrows["wind"][0][1], (-0.6, 0.0))
    assert np.allclose(arrows["velocity"][0][1], (0.1 * vx, 0.1 * vz))
    # a velocity reference adds its arrow at the centre of mass
    with_ref = flight_vectors(sim, scales, {"vx": 3.0, "vz": -1.0})
    (origin, vector), = with_ref["reference"]
    assert origin == (x, z) and np.allclose(vector, (0.3, -0.1))


def test_pvtol_has_no_lift_or_drag_arrows():
    base = made("TailSitter/PathFollowing-v0")
    arrows = flight_vectors(base.sim, ArrowScales.for_airframe(base.airframe))
    assert arrows["lift"] == [] and arrows["drag"] == []
    assert arrow_kinds(base.airframe) == ["thrust", "weight", "wind", "velocity"]


def test_scales_defaults_and_bad_values():
    base = made("TailSitter/Transition-v0")
    af = base.airframe
    s = ArrowScales.for_airframe(af)
    length = max(af.geometry.fuselage_length, af.geometry.wing_span)
    assert s.force * af.weight == pytest.approx(length) and s.velocity * 10.0 == pytest.approx(length)
    assert ArrowScales.for_airframe(af, force=0.5).force == 0.5
    for bad in (0.0, -1.0, math.nan, math.inf, "1"):
        with pytest.raises(ValueError, match="force_scale"):
            ArrowScales(force=bad, velocity=1.0)
    with pytest.raises(ValueError, match="velocity_scale"):
        ArrowScales.for_airframe(af, velocity=-2.0)


def test_one_palette_with_a_legend_entry_per_colour():
    assert set(LEGEND) == set(COLORS)
    assert rgb8("thrust") == (255, 140, 0)
    assert all(len(c) == 4 and all(0.0 <= v <= 1.0 for v in c) for c in COLORS.values())


def test_hover_reference_is_the_target():
    base = made("TailSitter/Hover-v0")
    geometry = base.reference_geometry()
    assert geometry.points == (("target", tuple(float(v) for v in base.task.target)),) and geometry.polylines == ()
    assert base.reference_values() == {"theta": pytest.approx(math.pi / 2), "z": base.task.target[1]}


def test_transition_reference_covers_the_reference_distance():
    base = made("TailSitter/Transition-v0")  # pucci: ramp 2 m/s² to 20 m/s in 10 s, then 10 s at 20 m/s
    x0, z0 = base.sim.state_tuple()[:2]
    z_ref = base.episode["z_ref"]
    assert z_ref == z0
    (name, line), = base.reference_geometry().polylines
    assert name == "altitude" and line.shape == (2, 2)
    assert np.allclose(line[:, 1], z_ref) and line[0, 0] == x0
    assert line[1, 0] - x0 == pytest.approx(0.5 * 2.0 * 10.0**2 + 20.0 * 10.0, rel=2e-3)  # 300 m
    for _ in range(200):  # 4 s
        base.step(np.array([base.airframe.weight, 0.0]))
    assert base.reference_values() == pytest.approx({"vx": 8.0, "vz": 0.0, "z": z_ref})
    assert base.task.reference_values(15.0, base.episode)["vx"] == pytest.approx(20.0)


def test_path_reference_is_the_closed_path_in_the_world():
    base = made("TailSitter/PathFollowing-v0", path="cassini")
    task = base.task
    (name, line), = base.reference_geometry().polylines
    assert name == "path" and line.shape == (PATH_POINTS, 2)
    assert np.allclose(line[0], line[-1])
    origin = np.asarray(task.origin)
    for p in line[::40]:
        assert task.path.project(*(p - origin)).signed_distance == pytest.approx(0.0, abs=1e-6)
    assert base.reference_values() == {}


def test_recovery_reference_and_the_defaults_of_a_task_without_one():
    base = made("TailSitter/Recovery-v0")
    assert base.reference_geometry().points == ()
    assert base.reference_values() == {"theta": pytest.approx(math.pi / 2), "vx": 0.0, "vz": 0.0}
    from tailsitter.envs.tasks import Task

    task = Task.__new__(Task)  # the base class draws and plots nothing
    assert task.reference_geometry(None, {}, 0.02).polylines == () and task.reference_values(0.0, {}) == {}


def test_reference_values_before_the_first_reset_have_the_episode_names():
    env = gym.make("TailSitter/Transition-v0").unwrapped
    assert set(env.reference_values()) == {"vx", "vz", "z"}


def test_units_of_each_airframe():
    assert unit_labels(made("TailSitter/PathFollowing-v0").airframe) is NORMALISED
    for env_id in ("TailSitter/Hover-v0", "TailSitter/Transition-v0"):
        assert unit_labels(made(env_id).airframe) is SI
    assert SI.speed == "m/s" and SI.force == "N" and not SI.normalised
    assert NORMALISED.normalised and "g = 1" in NORMALISED.describe()
