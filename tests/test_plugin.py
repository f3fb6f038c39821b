"""The compiled aerodynamics as a MuJoCo engine plugin: per model, no global state.

Another MuJoCo model stepped beside a tailsitter env behaves bit for bit as without tailsitter;
a callback the user installed is neither replaced nor called by our models' physics; the plugin
runs under ``mujoco.rollout`` and ``mujoco.batch.Batch`` (its thread pool) with the same result as
one ``MjData`` stepped in Python; copies of an ``MjData`` fly on; bad configurations fail with a
message.
"""

from __future__ import annotations

import copy
import ctypes

import gymnasium as gym
import mujoco
import mujoco.batch
import mujoco.rollout
import numpy as np
import pytest

import tailsitter  # noqa: F401
from tailsitter.envs.physics import native_aero
from tailsitter.envs.physics.airframes import CASAU, PUCCI
from tailsitter.envs.physics.model import build_model, build_spec
from tailsitter.envs.physics.native_aero import Slots

PENDULUM = """
<mujoco>
  <option timestep="0.002" integrator="RK4"/>
  <worldbody>
    <body name="pole" pos="0 0 1">
      <joint name="hinge" type="hinge" axis="0 1 0" damping="0.05"/>
      <geom type="capsule" fromto="0 0 0 0 0 -0.5" size="0.02" mass="0.5"/>
    </body>
  </worldbody>
  <actuator><motor joint="hinge" gear="1"/></actuator>
</mujoco>
"""


def _pendulum_trajectory(steps: int = 3000, beside=None) -> np.ndarray:
    m = mujoco.MjModel.from_xml_string(PENDULUM)
    d = mujoco.MjData(m)
    d.qpos[0] = 0.7
    out = []
    for i in range(steps):
        d.ctrl[0] = 0.1 * np.sin(0.01 * i)
        mujoco.mj_step(m, d)
        if beside is not None:
            beside()
        out.append((d.qpos[0], d.qvel[0]))
    return np.array(out)


def test_another_model_beside_an_env_is_bit_identical():
    alone = _pendulum_trajectory()
    env = gym.make("TailSitter/Hover-v0")
    env.reset(seed=0)
    action = np.array([CASAU.weight, 0.1], dtype=np.float32)

    def step_env():
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset(seed=1)

    beside = _pendulum_trajectory(beside=step_env)
    assert np.array_equal(alone, beside)
    assert mujoco.get_mjcb_control() is None and mujoco.get_mjcb_passive() is None  # we installed nothing


def test_a_users_callback_is_kept_and_sees_only_what_mujoco_gives_it():
    """A user's C passive callback stays installed and runs as MuJoCo runs it; the aircraft's own
    aerodynamics do not depend on it being there (they come from the plugin, not a callback)."""
    calls = ctypes.c_long(0)
    prototype = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)

    @prototype
    def count(m, d):  # a user's callback
        calls.value += 1

    env = gym.make("TailSitter/Transition-v0")
    env.reset(seed=0)
    action = np.array([0.9 * PUCCI.weight, 0.0], dtype=np.float32)
    without = [env.step(action)[0] for _ in range(20)]
    mujoco.set_mjcb_passive(count)
    try:
        env.reset(seed=0)
        with_callback = [env.step(action)[0] for _ in range(20)]
        assert mujoco.get_mjcb_passive() is not None
    finally:
        mujoco.set_mjcb_passive(None)
    sim = env.unwrapped.sim
    # MuJoCo calls a passive callback once per force evaluation: 4 RK4 stages x substeps, + reset
    assert calls.value == 20 * sim.frame_skip * 4 + 1
    assert all(np.array_equal(a, b) for a, b in zip(without, with_callback))


def _model_and_state(airframe=CASAU, dt=0.005):
    model = build_model(airframe, dt, "RK4")
    data = mujoco.MjData(model)
    data.qpos[:] = (0.0, 50.0, 0.3)
    data.qvel[:] = (12.0, -1.0, 0.5)
    adr = model.plugin_stateadr[0]
    data.plugin_state[adr + Slots.WIND.start] = 2.0  # a head wind... of +2 m/s along x
    gust = adr + Slots.GUST
    data.plugin_state[adr + Slots.NGUST] = 1
    data.plugin_state[gust : gust + 4] = (0.0, 5.0, 0.1, 0.3)
    data.userdata[:] = (6.0, 0.2)  # thrust [N], torque [N·m]
    mujoco.mj_forward(model, data)
    return model, data


def _step_alone(model, data, nstep):
    d = copy.copy(data)
    out = []
    for _ in range(nstep):
        mujoco.mj_step(model, d)
        out.append(np.concatenate([d.qpos, d.qvel]))
    return np.array(out), d


def test_rollout_runs_the_plugin_exactly_as_mj_step_with_a_control_sequence():
    """Thrust and torque are userdata: mujoco.rollout feeds them per step (control_spec=USERDATA)."""
    model, data = _model_and_state()
    controls = np.column_stack([np.linspace(2.0, 12.0, 100), 0.3 * np.sin(np.arange(100) / 7.0)])
    d = copy.copy(data)
    alone = []
    for u in controls:
        d.userdata[:] = u
        mujoco.mj_step(model, d)
        alone.append(np.concatenate([d.qpos, d.qvel]))
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state0, spec)
    states, _ = mujoco.rollout.rollout(model, mujoco.MjData(model), state0[None], controls[None],
                                       control_spec=mujoco.mjtState.mjSTATE_USERDATA)
    nq, nv = model.nq, model.nv
    qpos_qvel = states[0][:, 1 : 1 + nq + nv]  # FULLPHYSICS = time, qpos, qvel, act, ..., plugin
    assert np.array_equal(qpos_qvel, np.array(alone))


@pytest.mark.parametrize("nthread", [1, 2])
def test_batch_runs_the_plugin_exactly_as_one_mjdata_each(nthread):
    model, data = _model_and_state()
    nsim = 8
    batch = mujoco.batch.Batch(model, nsim=nsim, nthread=nthread)
    qpos, qvel, inputs = batch.bind("qpos"), batch.bind("qvel"), batch.bind("userdata")
    plugin_state = batch.bind("plugin_state")
    rng = np.random.default_rng(0)
    starts = []
    for i in range(nsim):  # per-simulation state, controls and wind
        qpos[i] = data.qpos + rng.normal(0, [0.0, 1.0, 0.3])
        qvel[i] = data.qvel + rng.normal(0, [2.0, 1.0, 0.5])
        inputs[i] = data.userdata * (1 + 0.1 * i)
        plugin_state[i] = data.plugin_state
        plugin_state[i, Slots.WIND.start] = -i
        starts.append((qpos[i].copy(), qvel[i].copy(), inputs[i].copy(), plugin_state[i].copy()))
    batch.step(nstep=60)
    for i, (q0, v0, u, ps) in enumerate(starts):
        d = mujoco.MjData(model)
        d.qpos[:], d.qvel[:], d.userdata[:], d.plugin_state[:] = q0, v0, u, ps
        mujoco.mj_step(model, d, 60)
        assert np.array_equal(qpos[i], d.qpos) and np.array_equal(qvel[i], d.qvel), i
        assert np.array_equal(plugin_state[i], d.plugin_state), i


def test_a_copied_mjdata_flies_on_identically():
    model, data = _model_and_state()
    mujoco.mj_step(model, data, 10)
    clone = copy.deepcopy(data)
    mujoco.mj_step(model, data, 50)
    mujoco.mj_step(model, clone, 50)
    assert np.array_equal(data.qpos, clone.qpos) and np.array_equal(data.qvel, clone.qvel)


def test_two_airframes_in_one_process_keep_their_own_parameters():
    """Parameters live with each model: a casau and a pucci model stepped alternately fly as alone."""
    runs = {}
    for af in (CASAU, PUCCI):
        m, d = _model_and_state(af)
        runs[af.name] = _step_alone(m, d, 50)[0]
    (mc, dc), (mp, dp) = _model_and_state(CASAU), _model_and_state(PUCCI)
    both = {"casau": [], "pucci": []}
    for _ in range(50):
        for name, m, d in (("casau", mc, dc), ("pucci", mp, dp)):
            mujoco.mj_step(m, d)
            both[name].append(np.concatenate([d.qpos, d.qvel]))
    for name in both:
        assert np.array_equal(np.array(both[name]), runs[name])
    assert not np.allclose(runs["casau"], runs["pucci"])


def test_bad_plugin_configurations_fail_with_a_message():
    spec = build_spec(CASAU, 0.005)
    spec.plugins[0].config = {**spec.plugins[0].config, "params": "1 2 3"}
    with pytest.raises(Exception, match="tailsitter.aero.*parameter array"):
        mujoco.MjData(spec.compile())
    spec = build_spec(CASAU, 0.005)
    spec.plugins[0].config = {**spec.plugins[0].config, "userdata": "1"}  # (1, 2) is past nuserdata = 2
    with pytest.raises(Exception, match="'userdata' must be the index"):
        mujoco.MjData(spec.compile())
    spec = build_spec(CASAU, 0.005)
    spec.body("aircraft").ipos = [0.1, 0.0, 0.0]
    with pytest.raises(Exception, match="CoM at its origin"):
        mujoco.MjData(spec.compile())


def test_the_plugin_is_registered_under_its_name():
    spec = mujoco.MjSpec.from_string("<mujoco/>")
    spec.activate_plugin(native_aero.PLUGIN_NAME)  # raises if unknown
    assert native_aero.STATE_SIZE == build_model(CASAU, 0.005).npluginstate
