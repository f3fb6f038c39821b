"""Rerun recording: written .rrd files read back with Rerun's own reader (rerun.chunk.RrdReader)."""

from __future__ import annotations

import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import tailsitter  # noqa: F401, I001  (first: selects EGL before mujoco is imported, when headless)
from tailsitter.controllers.base import Policy
from tailsitter.controllers.recorded_flights import record_rerun
from tailsitter.controllers.registry import make_policy
from tailsitter.envs.viewers.recording import (
    FlightLogger,
    RerunRecorder,
    maybe_record_rerun,
    mujoco_to_rerun_quaternion,
    pitch_quaternion_wxyz,
)

rerun_chunk = pytest.importorskip("rerun.chunk")


def read_rrd(path):
    """entity path -> {"static": [record batches], "rows": {column: list of values sorted by step},
    "records": [one dict per row, sorted by step]}."""
    reader = rerun_chunk.RrdReader(path)
    assert len(reader.recordings()) == 1
    out: dict[str, dict] = {}
    for chunk in reader.stream().collect().stream():
        entry = out.setdefault(chunk.entity_path, {"static": [], "batches": []})
        (entry["static"] if chunk.is_static else entry["batches"]).append(chunk.to_record_batch())
    for entry in out.values():
        rows: dict[str, list] = {}
        batches = entry.pop("batches")
        if batches:
            keyed = []
            for rb in batches:
                cols = {name: _values(rb.column(name)) for name in rb.column_names if not name.startswith("rerun.")}
                for i in range(rb.num_rows):
                    keyed.append({k: v[i] for k, v in cols.items()})
            keyed.sort(key=lambda r: r.get("step", 0))
            entry["records"] = keyed
            for r in keyed:
                for k, v in r.items():
                    rows.setdefault(k, []).append(v)
        entry["rows"] = rows
    return out, reader


def _values(column) -> list:
    """Python values of an Arrow column; durations (the episodes' timelines) as seconds."""
    import pyarrow as pa

    if pa.types.is_duration(column.type):
        return [None if v is None else v / 1e9 for v in column.cast(pa.int64()).to_pylist()]
    return column.to_pylist()


def fly(env, actions_fn, episodes, seed=0):
    """Fly open loop; returns the true states after each reset/step and the step count per episode."""
    states, counts = [], []
    for ep in range(episodes):
        env.reset(seed=seed + ep)
        states.append(env.unwrapped.state)
        n, done = 0, False
        while not done:
            _, _, terminated, truncated, _ = env.step(actions_fn(env, n))
            states.append(env.unwrapped.state)
            n += 1
            done = terminated or truncated
        counts.append(n)
    return states, counts


def hover_thrust(env, n):
    af = env.unwrapped.airframe
    return np.array([af.mass * af.gravity, 0.0])


def test_quaternion_conversion_matches_mujoco():
    env = gym.make("TailSitter/Hover-v0")
    env.reset(seed=0)
    sim = env.unwrapped.sim
    body = sim.model.body("aircraft").id
    for theta in (-3.0, -1.2, 0.0, 0.4, math.pi / 2, 2.9):
        sim.data.qpos[2] = theta
        mujoco.mj_forward(sim.model, sim.data)
        q = np.array(pitch_quaternion_wxyz(theta))
        assert np.allclose(q, sim.data.xquat[body], atol=1e-12) or np.allclose(-q, sim.data.xquat[body], atol=1e-12)
    assert mujoco_to_rerun_quaternion((1.0, 2.0, 3.0, 4.0)) == (2.0, 3.0, 4.0, 1.0)


def test_transition_recording_round_trip(tmp_path):
    path = tmp_path / "flight.rrd"
    env = RerunRecorder(gym.make("TailSitter/Transition-v0", duration=0.5), path, flush_every=7)
    states, counts = fly(env, hover_thrust, episodes=2)
    env.close()
    assert counts == [25, 25]
    total_steps, episodes = sum(counts), len(counts)

    data, reader = read_rrd(path)
    assert reader.blueprints(), "the recording carries its default blueprint"
    expected = {
        "/world/aircraft", "/world/forces/thrust", "/world/forces/weight", "/world/forces/lift", "/world/forces/drag",
        "/world/wind", "/world/velocity", "/world/reference/velocity", "/world/reference/altitude", "/events",
        *(f"/plots/{g}" for g in ("angles_deg", "speed", "altitude", "thrust", "torque", "aero", "wind", "reward",
                                  "tracking_error")),
    }
    assert expected <= set(data), sorted(expected - set(data))
    model = env.unwrapped.sim.model
    body = model.body("aircraft").id
    geoms = {model.geom(i).name for i in range(model.ngeom) if model.geom_bodyid[i] == body}
    assert {f"/world/aircraft/geometry/{g}" for g in geoms} <= set(data)
    assert "/controller/mode" not in data  # no policy with modes was given

    # one pose per reset and per step; one scalar row per step
    pose = data["/world/aircraft"]["rows"]
    assert len(pose["Transform3D:translation"]) == total_steps + episodes
    assert pose["step"] == list(range(total_steps + episodes))
    for group in ("reward", "angles_deg", "thrust", "tracking_error"):
        assert len(data[f"/plots/{group}"]["rows"]["Scalars:scalars"]) == total_steps
    # poses are the flown states (float32 in the file)
    translations = np.array([t[0] for t in pose["Transform3D:translation"]])
    flown = np.array([[s["x"], 0.0, s["z"]] for s in states])
    assert np.allclose(translations, flown, atol=1e-4)
    quats = np.array([q[0] for q in pose["Transform3D:quaternion"]])
    expect_q = np.array([mujoco_to_rerun_quaternion(pitch_quaternion_wxyz(s["theta"])) for s in states])
    assert np.allclose(quats, expect_q, atol=1e-6)
    # one timeline per episode: its own time from its reset, 20 ms control steps; each row on one
    for k, n in enumerate(counts):
        times = np.array(pose[f"episode {k:03d}"])
        assert len(times) == n + 1 and times[0] == 0.0
        assert np.allclose(np.diff(times), 0.02, atol=1e-9) and times[-1] == pytest.approx(0.5, abs=1e-9)
    # thrust arrow: along the nose with length thrust x force_scale (thrust = weight here)
    thrust = data["/world/forces/thrust"]["rows"]["Arrows3D:vectors"]
    logger = env.logger
    th = states[5]["theta"]
    assert np.allclose(thrust[5][0], [logger.force_scale * logger.weight * math.cos(th), 0.0,
                                      logger.force_scale * logger.weight * math.sin(th)], rtol=1e-5)
    # events: a start and an end per episode, each on its episode's timeline, naming it
    events = data["/events"]["rows"]
    texts = [t[0] for t in events["TextLog:text"]]
    assert len(texts) == 2 * episodes
    assert texts[0].startswith("episode 0 starts") and "truncated" in texts[1] and texts[2].startswith("episode 1 starts")
    assert texts[1].startswith("episode 0 ends") and texts[3].startswith("episode 1 ends")
    assert events["episode 000"] == [0.0, pytest.approx(0.5)] and events["episode 001"] == [0.0, pytest.approx(0.5)]
    # the trail of episode 0 holds every position it flew
    chunks = [k for k in data if k.startswith("/world/trail/episode000/chunk")]
    points = np.array([p for k in sorted(chunks) for p in data[k]["rows"]["LineStrips3D:strips"][0][0]])
    assert len(chunks) == math.ceil(counts[0] / 7)  # one chunk per flush (every 7 steps and at the end)
    for s in states[: counts[0] + 1]:
        assert np.min(np.linalg.norm(points - [s["x"], 0.0, s["z"]], axis=1)) < 1e-4


class TwoModePolicy(Policy):
    """Hover thrust; ``mode`` switches from "a" to "b" at step 10."""

    MODES = ("a", "b")

    def __init__(self, env):
        af = env.unwrapped.airframe
        self.action = np.array([af.mass * af.gravity, 0.0])
        self.reset()

    def reset(self):
        self.n = 0
        self.mode = None

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        self.mode = "a" if self.n < 10 else "b"
        self.n += 1
        return self.action, state


def test_mode_and_path_reference(tmp_path):
    path = tmp_path / "path.rrd"
    env = gym.make("TailSitter/PathFollowing-v0", duration=0.4)
    policy = TwoModePolicy(env)
    summaries = record_rerun(env, policy, path, episodes=1, seed=3)
    assert summaries[0]["steps"] == 20
    data, _ = read_rrd(path)
    # the mode by name, as state changes, at the instant the policy chose it: "a" at the reset
    # (frame 0, chosen for the first step), "b" at frame 10 (chosen for the 11th step), ended
    # with the episode
    mode = data["/controller/mode"]["rows"]
    assert [s[0] for s in mode["StateChange:state"]] == ["a", "b", ""]
    assert mode["step"] == [0, 10, 20]
    assert mode["episode 000"] == [0.0, pytest.approx(0.2), pytest.approx(0.4)]
    assert data["/controller/mode"]["static"], "the mode names are declared (StateConfiguration)"
    texts = [t[0] for t in data["/events/mode"]["rows"]["TextLog:text"]]
    assert texts == ["episode 0: mode -> a at t = 0.00 norm.", "episode 0: mode -> b at t = 0.20 norm."]
    strip = np.array(data["/world/reference/path"]["rows"]["LineStrips3D:strips"][0][0])
    task = env.unwrapped.task
    ox, oz = task.origin
    px, pz = task.path.point(0.0)
    assert np.allclose(strip[0], [px + ox, 0.0, pz + oz], atol=1e-5)
    assert np.allclose(strip[0], strip[-1], atol=1e-4)  # a closed path


def test_hover_target_and_casau_mode(tmp_path):
    path = tmp_path / "hover.rrd"
    env = gym.make("TailSitter/Hover-v0", duration=0.2)
    policy = make_policy("casau", env)
    record_rerun(env, policy, path, episodes=1, seed=0)
    data, _ = read_rrd(path)
    target = data["/world/reference/target"]["rows"]["Points3D:positions"][0][0]
    tx, tz = env.unwrapped.task.target
    assert np.allclose(target, [tx, 0.0, tz], atol=1e-5)
    states = [s[0] for s in data["/controller/mode"]["rows"]["StateChange:state"]]
    assert states[0] == "hover" and states[-1] == ""  # Casau's automaton, by name
    from tailsitter.controllers.casau import MODES

    assert set(states[:-1]) <= set(MODES)
    declared = [rb for rb in data["/controller/mode"]["static"] if "StateConfiguration:values" in rb.column_names]
    assert declared[0].column("StateConfiguration:values").to_pylist()[0] == list(MODES)
    assert any("hover" in t[0] for t in data["/events/mode"]["rows"]["TextLog:text"])


def test_disabled_is_a_pass_through(tmp_path):
    inner = gym.make("TailSitter/Hover-v0")
    env = RerunRecorder(inner, tmp_path / "never.rrd", enabled=False)
    assert env.logger is None and env.step == inner.step and env.reset == inner.reset
    env.reset(seed=0)
    env.step(inner.action_space.sample())
    env.close()
    assert not (tmp_path / "never.rrd").exists()
    assert maybe_record_rerun(inner) is inner


def test_bad_arguments():
    env = gym.make("TailSitter/Hover-v0")
    with pytest.raises(ValueError, match="sink"):
        FlightLogger(env)
    with pytest.raises(ValueError, match="flush_every"):
        RerunRecorder(env, "x.rrd", flush_every=0)
    with pytest.raises(ValueError, match="episodes"):
        record_rerun(env, make_policy("random", env), "x.rrd", episodes=0)


def test_registry_names_and_errors(tmp_path):
    env = gym.make("TailSitter/Hover-v0")
    a = make_policy("random", env, seed=4).predict(None)[0]
    b = make_policy("random", env, seed=4).predict(None)[0]
    assert np.array_equal(a, b) and env.action_space.contains(a)
    with pytest.raises(ValueError, match="random.*pucci.*casau.*consolini"):
        make_policy("nope", env)
    with pytest.raises(ValueError, match="no such agent"):
        make_policy(str(tmp_path / "missing.zip"), env)
    with pytest.raises(ValueError, match="path"):
        make_policy("consolini", env)


def test_record_script_end_to_end(tmp_path, capsys):
    from tailsitter.scripts.record import main

    rrd, mp4 = tmp_path / "r.rrd", tmp_path / "r.mp4"
    rc = main(["TailSitter/Hover-v0", "--policy", "random", "--episodes", "2", "--env-kwarg", "duration=0.2",
               "--wind", "calm", "--rrd", str(rrd), "--mp4", str(mp4), "--width", "160", "--height", "96", "--no-progress"])
    out = capsys.readouterr().out
    assert rc == 0 and "episode 0 (seed 0): 10 steps" in out and "episode 1 (seed 1): 10 steps" in out
    data, _ = read_rrd(rrd)
    assert len(data["/plots/reward"]["rows"]["Scalars:scalars"]) == 20
    assert mp4.stat().st_size > 0
    assert exit_status(main, ["TailSitter/Hover-v0", "--env-kwarg", "duration", "--no-progress"]) == 2
    assert exit_status(main, ["TailSitter/Hover-v0", "--policy", "nope", "--rrd", str(tmp_path / "x.rrd"),
                              "--no-progress"]) == 2


def exit_status(main, argv) -> int:
    """A CLI's status: what ``main`` returns, or the code it exits with (argparse's ``error``)."""
    try:
        return main(argv)
    except SystemExit as e:
        return e.code


def test_demo_flies_the_transition(tmp_path, capsys):
    from tailsitter.scripts.demo import main

    assert main(["--out", str(tmp_path), "--no-video", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "policy pucci" in out and "success              True" in out
    data, _ = read_rrd(tmp_path / "transition.rrd")
    # 20 s at 4 ms: 5000 steps, recorded at 50 Hz (every 5th step)
    assert len(data["/plots/reward"]["rows"]["Scalars:scalars"]) == 1000


# --- blueprint, episode breaks, units, flush at exit ------------------------------------------


def blueprint_views(reader) -> dict[str, dict]:
    """Display name -> the view's blueprint components (its own and its EyeControls3D's)."""
    by_id: dict[str, dict] = {}
    for chunk in reader.stream(store=reader.blueprints()[0]).collect().stream():
        parts = chunk.entity_path.strip("/").split("/")
        if parts[0] != "view":
            continue
        rb = chunk.to_record_batch()
        entry = by_id.setdefault(parts[1], {})
        for name in rb.column_names:
            if ":" in name and not name.startswith("rerun."):
                entry[name] = rb.column(name).to_pylist()[-1][0]
    return {v["ViewBlueprint:display_name"]: v for v in by_id.values() if "ViewBlueprint:display_name" in v}


def record_one(env_id, path, **env_kwargs):
    """One open-loop episode of ``env_id`` recorded to ``path``: (read_rrd's data, reader, env)."""
    env = RerunRecorder(gym.make(env_id, **env_kwargs), path)
    fly(env, hover_thrust, episodes=1)
    env.close()
    return (*read_rrd(path), env)


def test_blueprint_frames_the_aircraft_from_the_start(tmp_path):
    from tailsitter.envs.viewers.render import aircraft_radius
    from tailsitter.envs.viewers.rerun_blueprint import CHASE_RADII, RERUN_ORBIT_FACTOR, SIDE_RADII

    data, reader, env = record_one("TailSitter/Transition-v0", tmp_path / "framed.rrd", duration=0.1)
    start = np.array(data["/world/aircraft"]["rows"]["Transform3D:translation"][0][0])
    radius = aircraft_radius(env.unwrapped.sim.model)
    views = blueprint_views(reader)
    chase, side = views["chase (follows the aircraft)"], views["side-on (x right, z up)"]
    for view, radii in ((chase, CHASE_RADII), (side, SIDE_RADII)):
        look = np.array(view["EyeControls3D:look_target"])
        eye = np.array(view["EyeControls3D:position"])
        assert np.allclose(look, start, atol=1e-4), "the eye looks at the aircraft where it starts"
        distance = np.linalg.norm(eye - look)
        assert distance == pytest.approx(radii * radius, rel=1e-5) and distance < 10 * radius
        # the view tracks invisible points riding with the aircraft whose bounding sphere makes
        # Rerun orbit at that distance (1.5 x the sphere's radius)
        tracked = "/" + view["EyeControls3D:tracking_entity"]
        assert tracked.startswith("/world/aircraft/framing/")
        (points,) = [rb for rb in data[tracked]["static"] if "Points3D:positions" in rb.column_names]
        pts = np.array(points.column("Points3D:positions").to_pylist()[0])
        assert np.allclose(pts[:, [0, 2]], 0.0) and np.allclose(np.abs(pts[:, 1]), distance / RERUN_ORBIT_FACTOR, rtol=1e-5)
        assert points.column("Points3D:radii").to_pylist()[0] == [0.0]
    offset = np.array(side["EyeControls3D:position"]) - np.array(side["EyeControls3D:look_target"])
    assert offset[1] < 0 and np.allclose(offset[[0, 2]], 0.0, atol=1e-6), "side-on: looking along +y"
    assert "whole flight" in views


def test_plots_break_between_episodes(tmp_path):
    path = tmp_path / "breaks.rrd"
    env = RerunRecorder(gym.make("TailSitter/Hover-v0", duration=0.2, wind="calm"), path, flush_every=3)
    _, counts = fly(env, hover_thrust, episodes=3)
    env.close()
    data, _ = read_rrd(path)
    for group in ("reward", "speed", "tracking_error"):
        records = data[f"/plots/{group}"]["records"]
        clears = [r for r in records if "Clear:is_recursive" in r]
        assert len(clears) == 2  # one per reset after the first
        assert all(set(r) == {"step", "Clear:is_recursive"} for r in clears), "on the step timeline only"
        scalar_steps = np.array([r["step"] for r in records if "Scalars:scalars" in r])
        ends = np.cumsum(counts)
        for k, clear in enumerate(clears):
            # at the reset between the last step of episode k and the first step of episode k + 1
            assert scalar_steps[ends[k] - 1] < clear["step"] < scalar_steps[ends[k]]
    assert data["/plots/speed"]["static"], "the series names (static) outlive the clears"


def test_pvtol_labels_are_normalised_units(tmp_path):
    data, reader, _ = record_one("TailSitter/PathFollowing-v0", tmp_path / "pvtol.rrd", duration=0.1)
    titles = list(blueprint_views(reader))
    for title in ("speed [norm.]", "altitude [norm.]", "thrust [norm.]", "pitch torque [norm.]", "wind [norm.]"):
        assert title in titles
    assert not [t for t in titles if "m/s" in t or "[N" in t or "[m]" in t]
    start = data["/events"]["rows"]["TextLog:text"][0][0]
    assert "norm." in start and " m," not in start and "normalised units" in start
    # an SI airframe keeps SI labels
    titles = list(blueprint_views(record_one("TailSitter/Hover-v0", tmp_path / "si.rrd", duration=0.1)[1]))
    assert "speed [m/s]" in titles and "thrust [N]" in titles


NEVER_CLOSED = """
import tailsitter, gymnasium as gym, numpy as np, sys
from tailsitter.envs.viewers.recording import RerunRecorder
env = RerunRecorder(gym.make("TailSitter/Hover-v0", duration=10.0, wind="calm"), sys.argv[1], flush_every=1000)
env.reset(seed=0)
w = env.unwrapped.airframe.weight
for _ in range(30):
    env.step(np.array([w, 0.0]))
{ending}
"""


@pytest.mark.parametrize("ending", ["pass  # the interpreter exits with the recorder open",
                                    "del env; import gc; gc.collect(); open(sys.argv[1] + '.done', 'w').close()"])
def test_a_recorder_never_closed_writes_every_step(tmp_path, ending):
    import subprocess
    import sys

    path = tmp_path / "never_closed.rrd"
    run = subprocess.run([sys.executable, "-c", NEVER_CLOSED.format(ending=ending), str(path)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    data, _ = read_rrd(path)
    # 30 steps, fewer than flush_every and no episode end: all of them come from the exit/GC flush
    assert len(data["/world/aircraft"]["rows"]["Transform3D:translation"]) == 31
    assert len(data["/plots/reward"]["rows"]["Scalars:scalars"]) == 30


# --- reads at a glance: one timeline per episode, no spurious modes, units, whole flight ---------


def test_each_episode_has_its_own_timeline_and_no_stale_mode(tmp_path):
    """Episode 1 starts on its own timeline at t = 0; the policy's mode of the previous episode's
    end is not logged as a switch at the new episode's start."""
    path = tmp_path / "two.rrd"
    env = gym.make("TailSitter/Hover-v0", duration=0.4, wind="calm")
    policy = TwoModePolicy(env)
    record_rerun(env, policy, path, episodes=2, seed=0)
    data, reader = read_rrd(path)
    texts = [t[0] for t in data["/events/mode"]["rows"]["TextLog:text"]]
    assert texts == ["episode 0: mode -> a at t = 0.00 s", "episode 0: mode -> b at t = 0.20 s",
                     "episode 1: mode -> a at t = 0.00 s", "episode 1: mode -> b at t = 0.20 s"]
    events = [t[0] for t in data["/events"]["rows"]["TextLog:text"]]
    assert all(e.startswith(f"episode {k // 2} ") for k, e in enumerate(events)), events
    for k in (0, 1):
        times = [r[f"episode {k:03d}"] for r in data["/plots/reward"]["records"] if f"episode {k:03d}" in r]
        assert len(times) == 20 and times[0] == pytest.approx(0.02) and times[-1] == pytest.approx(0.4)
    assert blueprint_time_panel(reader) == "episode 000"


def blueprint_time_panel(reader) -> str:
    """The timeline the blueprint's time panel opens on."""
    for chunk in reader.stream(store=reader.blueprints()[0]).collect().stream():
        rb = chunk.to_record_batch()
        for name in rb.column_names:
            if name.endswith(":timeline") and "TimePanel" in name:
                return rb.column(name).to_pylist()[-1][0]
    raise AssertionError("no time panel timeline in the blueprint")


def test_every_plot_has_one_unit_the_tracking_errors_from_the_task(tmp_path):
    titles = {}
    for env_id in ("TailSitter/Transition-v0", "TailSitter/Hover-v0", "TailSitter/PathFollowing-v0"):
        _, reader, env = record_one(env_id, tmp_path / "t.rrd", duration=0.1)
        titles[env_id] = list(blueprint_views(reader))
    assert "velocity error [m/s]" in titles["TailSitter/Transition-v0"]
    assert "position error [m]" in titles["TailSitter/Hover-v0"]
    assert "distance to path [norm.]" in titles["TailSitter/PathFollowing-v0"]
    for names in titles.values():
        assert not [t for t in names if " or " in t], "one unit per plot"


def test_plots_leave_room_for_the_legend_left_of_the_episode(tmp_path):
    from tailsitter.envs.viewers.rerun_blueprint import LEGEND_MARGIN

    _, reader, env = record_one("TailSitter/Hover-v0", tmp_path / "legend.rrd", duration=0.2)
    found = 0
    for chunk in reader.stream(store=reader.blueprints()[0]).collect().stream():
        rb = chunk.to_record_batch()
        for name in rb.column_names:
            if "TimeAxis" in name and "view_range" in name:
                (start, end), = [(r["start"], r["end"]) for r in rb.column(name).to_pylist()[-1]]
                found += 1  # [ns] on the episode's timeline: 0.2 s episodes here
                assert start == pytest.approx(-LEGEND_MARGIN * 0.2e9, rel=1e-9) and end == pytest.approx(0.2e9)
    assert found >= 9, "every plot's time axis"


def test_whole_flight_shows_the_path_and_the_aircraft_at_intervals(tmp_path):
    from tailsitter.envs.viewers.rerun_logger import OVERVIEW_AIRCRAFT_FRACTION

    path = tmp_path / "whole.rrd"
    env = gym.make("TailSitter/Transition-v0", control_dt=0.004, duration=4.0)
    policy = make_policy("pucci", env)
    record_rerun(env, policy, path, episodes=1, seed=0, snapshots=4)
    data, reader = read_rrd(path)
    # recorded at 50 Hz: 1000 steps of 4 ms, every 5th (and the reset)
    assert len(data["/world/aircraft"]["rows"]["Transform3D:translation"]) == 201
    strips = data["/world/overview/episode000/path"]["rows"]["LineStrips3D:strips"]
    path_points = np.array(strips[-1][0])
    assert len(path_points) == 1001 and path_points[0][0] == pytest.approx(0.0, abs=1e-6)
    radii = data["/world/overview/episode000/path"]["rows"]["LineStrips3D:radii"][-1]
    assert radii[0] < 0, "the path's width is in UI points (negative radius): seen at any zoom"
    # the aircraft at t = 0, 1, 2, 3 s and the end, enlarged to 1/12 of the flight's extent
    boxes = data["/world/overview/episode000/aircraft/boxes"]["rows"]
    model = env.unwrapped.sim.model
    n_boxes = sum(1 for i in range(model.ngeom) if model.geom_bodyid[i] == model.body("aircraft").id
                  and model.geom_type[i] == mujoco.mjtGeom.mjGEOM_BOX)
    assert len(boxes["Boxes3D:centers"][-1]) == 5 * n_boxes
    extent = np.linalg.norm(path_points[:, [0, 2]].max(axis=0) - path_points[:, [0, 2]].min(axis=0))
    from tailsitter.envs.viewers.render import aircraft_radius

    scale = max(1.0, OVERVIEW_AIRCRAFT_FRACTION * extent / (2 * aircraft_radius(model)))  # never shrunk
    wing = model.geom("wing").id
    wing_half = np.sort(model.geom_size[wing])
    sizes = np.array([np.sort(h) for h in boxes["Boxes3D:half_sizes"][-1]])
    assert np.any(np.all(np.isclose(sizes, scale * wing_half, rtol=1e-4), axis=1)), "the wing, enlarged"
    # shown all through the episode: logged at its first instant
    rows = data["/world/overview/episode000/path"]["rows"]
    assert rows["episode 000"] == [0.0] * len(rows["episode 000"]) and set(rows["step"]) == {0}
    # the view orbits a sphere spanning the whole flight (centre of its box, side-on)
    from tailsitter.envs.viewers.rerun_blueprint import WHOLE_FLIGHT_FRAMING, WHOLE_FLIGHT_MARGIN

    framing = np.array(data["/" + WHOLE_FLIGHT_FRAMING]["rows"]["Points3D:positions"][-1])
    lo, hi = path_points[:, [0, 2]].min(axis=0), path_points[:, [0, 2]].max(axis=0)
    assert np.allclose(framing[:, [0, 2]], (lo + hi) / 2, atol=1e-6)
    pad = scale * aircraft_radius(model)
    assert np.allclose(np.abs(framing[:, 1]), WHOLE_FLIGHT_MARGIN * (np.linalg.norm(hi - lo) / 2 + pad), rtol=1e-6)
    views = blueprint_views(reader)
    whole = views["whole flight"]
    assert "/" + whole["EyeControls3D:tracking_entity"] == "/" + WHOLE_FLIGHT_FRAMING
    offset = np.array(whole["EyeControls3D:position"]) - np.array(whole["EyeControls3D:look_target"])
    assert offset[1] < 0 and np.allclose(offset[[0, 2]], 0.0, atol=1e-6), "side-on: looking along +y"


def test_snapshot_geometry_is_the_aircraft_posed_and_enlarged():
    from tailsitter.envs.viewers.rerun_geometry import snapshot_archetypes

    env = gym.make("TailSitter/Transition-v0")
    env.reset(seed=0)
    model, data = env.unwrapped.sim.model, env.unwrapped.sim.data
    x, z, theta, scale = 3.0, 12.0, 0.7, 4.0
    arch = snapshot_archetypes(model, [(x, z, theta)], scale)
    # MuJoCo's own placement of the wing at that pose, enlarged about the centre of mass
    data.qpos[:3] = (x, z, theta)
    mujoco.mj_forward(model, data)
    wing = model.geom("wing").id
    expected = np.array([x, 0.0, z]) + scale * (data.geom_xpos[wing] - np.array([x, 0.0, z]))
    boxes = arch["boxes"]
    centers = np.array(boxes.centers.as_arrow_array().to_pylist())
    assert np.min(np.linalg.norm(centers - expected, axis=1)) < 1e-5
