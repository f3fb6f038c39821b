"""Many aircraft stepped together by MuJoCo: fleets of aircraft bodies on ``mujoco.batch.Batch``.

``N`` aircraft live as ``nsim`` simulations of ``N / nsim`` aircraft bodies each
(:func:`tailsitter.envs.physics.model.build_fleet_spec`), stepped by one ``Batch.step`` on MuJoCo's C
thread pool: no Python per aircraft or per substep. Each aircraft has its own plugin instance,
state, inputs (``userdata``), wind and clock, so aircraft ``i`` flies exactly as a single
:class:`tailsitter.envs.physics.sim.Simulator` would with the same inputs: bit for bit in the air; in a
step with ground contact (a crash, which ends the episode), where MuJoCo's constraint solver
works on the whole simulation (its tolerances scale with the model's size), to about 1e-15.

Measured (``scripts/bench_scaling.py``): aircraft bodies in one model scale with their number only
if they are spread along y (the axis the planar dynamics never use), and two simulations on two
threads run about 1.7x one; hence the default: one simulation per thread.

Arrays are indexed by aircraft: ``(N, ...)``. Units SI, frames of :mod:`tailsitter.envs.frames`.
"""

from __future__ import annotations

import os

import mujoco
import mujoco.batch
import numpy as np

from tailsitter.envs.physics import native_aero
from tailsitter.envs.physics.airframes import Airframe
from tailsitter.envs.physics.model import build_fleet_model
from tailsitter.envs.physics.native_aero import Slots
from tailsitter.envs.physics.wrench import airframe_params

_MAX_VALUE = 1e10
"""|qpos|, |qvel| above this count as diverged (MuJoCo's mjMAXVAL)."""

_WINDOW = slice(Slots.TURBULENCE_T.start, Slots.TURBULENCE_1.stop)  # t0, t1, w0 (2), w1 (2)
assert (Slots.TURBULENCE_0.start, Slots.TURBULENCE_1.start) == (_WINDOW.start + 2, _WINDOW.start + 4)


MIN_AIRCRAFT_PER_SIM = 8
"""A second simulation (thread) is only worth it with this many aircraft in each. Measured on the
2-CPU machine (Hover, vector env step, 1 vs 2 threads, median of 5 interleaved trials): 2
threads took 1.04x the time of one at N = 2 and 1.13x at N = 4, 0.98-1.05x at N = 8-64, 0.83x at
256 and 0.74x at 1024; the fleet's step alone 0.73-0.84x from N = 16 on."""


def fleet_layout(n: int, nthread: int) -> tuple[int, int]:
    """``(nsim, per)``: the most simulations, at most ``nthread``, that split ``n`` aircraft evenly
    with at least :data:`MIN_AIRCRAFT_PER_SIM` in each (one simulation for fewer aircraft)."""
    if n < 1 or nthread < 1:
        raise ValueError(f"need n >= 1 aircraft and nthread >= 1, got {n}, {nthread}")
    nsim = max(d for d in range(1, min(n, nthread) + 1) if n % d == 0 and (d == 1 or n // d >= MIN_AIRCRAFT_PER_SIM))
    return nsim, n // nsim


def default_threads() -> int:
    """Threads for the fleet: the CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


class Fleet:
    """``n`` aircraft of one airframe, stepped ``frame_skip`` substeps per call.

    Args:
        airframe: the aircraft (every aircraft starts with its parameters; per-aircraft mass,
            inertia and aerodynamic scale can be changed at each reset).
        n: number of aircraft.
        physics_dt: MuJoCo timestep [s]; frame_skip: substeps per :meth:`step`.
        integrator: MuJoCo integrator name.
        nthread: threads of the batch (default: the usable CPUs).
    """

    def __init__(self, airframe: Airframe, n: int, physics_dt: float, frame_skip: int, integrator: str = "RK4",
                 nthread: int | None = None):
        self.n = int(n)
        self.nthread = default_threads() if nthread is None else int(nthread)
        self.nsim, self.per = fleet_layout(self.n, self.nthread)
        self.airframe = airframe
        self.frame_skip = int(frame_skip)
        self.physics_dt = float(physics_dt)
        self.model = build_fleet_model([airframe] * self.per, physics_dt, integrator)
        self._params = airframe_params(airframe)
        self._bodies = np.array([self.model.body(f"aircraft_{j}").id for j in range(self.per)])
        self.divergence_message = ""
        """MuJoCo's last divergence warning of the last :meth:`step` ('' when none)."""
        self._make_batch()
        self._states = self.states()

    _BATCH = ("batch", "_qpos", "_qvel", "_inputs", "_ps", "_time", "_mass", "_inertia")
    """What :meth:`__getstate__` leaves out: the batch (it cannot be pickled) and views into it."""

    def _make_batch(self) -> None:
        self.batch = mujoco.batch.Batch(self.model, nsim=self.nsim, nthread=min(self.nthread, self.nsim))
        self.batch.reset()
        b = self.batch
        self._qpos = b.bind("qpos").reshape(self.nsim, self.per, 3)
        self._qvel = b.bind("qvel").reshape(self.nsim, self.per, 3)
        self._inputs = b.bind("userdata").reshape(self.nsim, self.per, 2)
        self._ps = b.bind("plugin_state").reshape(self.nsim, self.per, native_aero.STATE_SIZE)
        self._time = b.bind("time")
        self._mass = None  # per-simulation body masses and inertias, expanded on first change
        self._inertia = None

    def __getstate__(self) -> dict:
        """Pickle and deepcopy: everything but the batch, and its state (positions, velocities,
        inputs, plugin states, clocks, per-aircraft masses and inertias) by value; the copy
        builds a batch of its own and flies on bit for bit."""
        state = {k: v for k, v in self.__dict__.items() if k not in self._BATCH}
        state["_batch_state"] = {"qpos": self._qpos.copy(), "qvel": self._qvel.copy(), "inputs": self._inputs.copy(),
                                 "plugin_state": self._ps.copy(), "time": self._time.copy(),
                                 "mass": None if self._mass is None else self._mass.copy(),
                                 "inertia": None if self._inertia is None else self._inertia.copy()}
        return state

    def __setstate__(self, state: dict) -> None:
        saved = state.pop("_batch_state")
        self.__dict__.update(state)
        self._make_batch()
        self._qpos[...], self._qvel[...], self._inputs[...] = saved["qpos"], saved["qvel"], saved["inputs"]
        self._ps[...], self._time[...] = saved["plugin_state"], saved["time"]
        if saved["mass"] is not None:
            self._mass, self._inertia = self.batch.expand("body_mass"), self.batch.expand("body_inertia")
            self._mass[...], self._inertia[...] = saved["mass"], saved["inertia"]
            self.batch.set_const(np.arange(self.nsim))

    # --- indexing ------------------------------------------------------------------------------

    def _where(self, ids) -> tuple[np.ndarray, np.ndarray]:
        ids = np.asarray(ids, dtype=np.intp)
        return ids // self.per, ids % self.per

    # --- state ---------------------------------------------------------------------------------

    def states(self) -> np.ndarray:
        """``(N, 6)`` = (x, z, theta, vx, vz, q), θ not wrapped (a copy)."""
        return np.concatenate([self._qpos.reshape(self.n, 3), self._qvel.reshape(self.n, 3)], axis=1)

    def plugin_state(self, ids=None) -> np.ndarray:
        """Plugin state blocks ``(N or len(ids), STATE_SIZE)`` (a copy)."""
        flat = self._ps.reshape(self.n, native_aero.STATE_SIZE)
        return flat.copy() if ids is None else flat[np.asarray(ids)]

    def local_times(self) -> np.ndarray:
        """Each aircraft's clock [s] (0 at its reset)."""
        return self._ps[..., Slots.LOCAL_TIME].reshape(self.n)

    def contact_speeds(self) -> np.ndarray:
        """Highest CoM speed [m/s] in ground contact during the last step, per aircraft."""
        return self._ps[..., Slots.CONTACT_SPEED].reshape(self.n)

    def outputs(self) -> np.ndarray:
        """``(N, 11)``: wind (wx, wz) [m/s], wrench (F_x, F_z, M) and the main wing's
        (alpha, airspeed, lift_x, lift_z, drag_x, drag_z), as the plugin computed them now."""
        start, stop = Slots.OUT_WIND.start, Slots.OUT_MAIN_SURFACE.stop
        return self._ps[..., start:stop].reshape(self.n, stop - start)

    def actuator_outputs(self) -> np.ndarray:
        """``(N, 2)``: what the actuators apply now, thrust [N] and the pitch input (a copy)."""
        return self._ps[..., Slots.OUT_ACTUATORS].reshape(self.n, 2).copy()

    # --- writing -------------------------------------------------------------------------------

    def reset_aircraft(self, ids, states: np.ndarray, plugin_writes=None) -> None:
        """Put aircraft ``ids`` at ``states`` ``(k, 6)`` with a fresh clock and zero inputs.

        ``plugin_writes(block)`` may then write the wind and scale slots of their plugin-state
        blocks ``(k, STATE_SIZE)`` (a copy, written back); the outputs are then recomputed at
        the new state with the plugin's own code.
        """
        s, j = self._where(ids)
        states = np.asarray(states, dtype=np.float64).reshape(len(s), 6)
        self._qpos[s, j] = states[:, :3]
        self._qvel[s, j] = states[:, 3:]
        self._inputs[s, j] = 0.0
        block = np.empty((len(s), native_aero.STATE_SIZE))
        native_aero.reset_states(block, self._time[s])  # as the plugin's reset, at its simulation's time
        if plugin_writes is not None:
            plugin_writes(block)
        native_aero.refresh_outputs(self._params, block, states[:, :3], states[:, 3:], np.zeros(len(s)))
        self._ps[s, j] = block

    def set_mass(self, ids, mass: np.ndarray, inertia_yy: np.ndarray) -> None:
        """Per-aircraft mass [kg] and pitch inertia [kg·m²] (MuJoCo's constants follow)."""
        if self._mass is None:
            self._mass = self.batch.expand("body_mass")
            self._inertia = self.batch.expand("body_inertia")
        s, j = self._where(ids)
        body = self._bodies[j]
        self._mass[s, body] = mass
        self._inertia[s, body] = np.asarray(inertia_yy)[:, None]
        self.batch.set_const(np.unique(s))

    def step(self, thrust: np.ndarray, torque: np.ndarray) -> np.ndarray:
        """One control step of every aircraft with ``thrust``, ``torque`` ``(N,)`` held; returns
        ``(N,)`` booleans: the aircraft whose state diverged (non-finite or beyond 1e10)."""
        self._inputs[..., 0] = np.reshape(thrust, (self.nsim, self.per))
        self._inputs[..., 1] = np.reshape(torque, (self.nsim, self.per))
        ps = self._ps
        ps[..., Slots.CONTACT_SPEED] = 0.0
        ps[..., Slots.OUTPUTS_AT] = ps[..., Slots.LOCAL_TIME] + self.frame_skip * self.physics_dt
        with native_aero.QuietDivergence() as quiet:  # no MUJOCO_LOG.TXT, no print: reported by the env
            self.batch.step(nstep=self.frame_skip)
        self.divergence_message = quiet.message
        self._states = self.states()
        # NaN fails every comparison: one test for non-finite and huge values
        return ~(np.abs(self._states) <= _MAX_VALUE).all(axis=1)

    @property
    def last_states(self) -> np.ndarray:
        """``states()`` right after the last :meth:`step` (not updated by resets since)."""
        return self._states

    def set_turbulence(self, ids, t0: np.ndarray, t1: np.ndarray, w0: np.ndarray, w1: np.ndarray) -> None:
        """The sampled-wind window of aircraft ``ids`` (``None``: all): ``w0`` ``(k, 2)`` at their
        time ``t0``, ``w1`` at ``t1`` [s], linear in between."""
        window = np.concatenate([t0[:, None], t1[:, None], w0, w1], axis=1)  # six contiguous slots, one write
        if ids is None:
            self._ps[..., _WINDOW] = window.reshape(self.nsim, self.per, 6)
        else:
            s, j = self._where(ids)
            self._ps[s, j, _WINDOW] = window

    def data_of(self, i: int) -> tuple[mujoco.MjModel, mujoco.MjData]:
        """One simulation materialised (model, data) holding aircraft ``i`` (for rendering)."""
        s = int(i) // self.per
        return self.batch.get_model(s), self.batch.get_data(s)

